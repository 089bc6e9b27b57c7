"""The fits of tools/calibrate: each device's anchor from its markers (a rigid fit about the
vertical), each wall's vertical plane from its marks, and the world frame from the walls."""
import math

import numpy as np

from .measurements import WALLS
from .yaml_input import CalibrationError

DEFAULT_MAX_RESIDUAL_M = 0.005
DEFAULT_MAX_LEAN_RAD = 0.005
# The core's limit (core/config.h kMaxWinchAxisOffsetM): the winch-side run is modelled
# vertical, up the pulley's swivel axis.
MAX_WINCH_AXIS_OFFSET_M = 0.005
MIN_WALL_MARK_SPREAD_M = 1.0
# The core refuses a wall normal farther than acos(0.9) from its nominal axis.
MIN_WALL_AXIS_COSINE = 0.9


def rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def fit_device(device):
    """Anchor (theodolite frame), heading of the device frame (rad) and residual vectors (m):
    marker = anchor + Rz(heading) (-offset), least squares over the markers."""
    m = np.array([marker.position for marker in device.markers])
    q = np.array([-marker.offset for marker in device.markers])
    mc = m[:, :2] - m[:, :2].mean(axis=0)
    qc = q[:, :2] - q[:, :2].mean(axis=0)
    heading = math.atan2(np.sum(mc[:, 1] * qc[:, 0] - mc[:, 0] * qc[:, 1]),
                         np.sum(mc[:, 0] * qc[:, 0] + mc[:, 1] * qc[:, 1]))
    r = rot_z(heading)
    anchor = np.mean(m - q @ r.T, axis=0)
    residuals = m - (anchor + q @ r.T)
    return anchor, heading, residuals


class WallFit:
    def __init__(self, normal, d, residuals, leans):
        self.normal = normal  # horizontal unit vector into the room (theodolite frame)
        self.d = d  # plane normal . p = d
        self.residuals = residuals  # [(mark label, point index, signed distance m)]
        self.leans = leans  # [(mark label, lean vector (2,) rad, lean into the room rad, span m)]


def fit_wall(name, marks):
    points = np.vstack([mark.points for mark in marks])
    xy = points[:, :2]
    centre = xy.mean(axis=0)
    _, _, vt = np.linalg.svd(xy - centre)
    direction = vt[0]
    normal = np.array([-direction[1], direction[0], 0.0])
    d = float(normal[:2] @ centre)
    # The theodolite (its origin) stands inside the room: on the positive side.
    if d > 0.0:
        normal, d = -normal, -d
    spread = np.ptp([np.mean(((mark.points[:, :2] - centre) @ direction)) for mark in marks])
    if spread < MIN_WALL_MARK_SPREAD_M:
        raise CalibrationError("walls.%s: its marks are %.2f m apart along the wall, at least %.1f m"
                               " needed for its direction" % (name, spread, MIN_WALL_MARK_SPREAD_M))
    residuals = []
    leans = []
    for mark in marks:
        for k, p in enumerate(mark.points):
            residuals.append((mark.label, k, float(normal[:2] @ p[:2] - d)))
        z = mark.points[:, 2] - mark.points[:, 2].mean()
        slope = (z @ (mark.points[:, :2] - mark.points[:, :2].mean(axis=0))) / (z @ z)
        # Positive when the mark leans into the room going up.
        leans.append((mark.label, slope, float(slope @ normal[:2]), float(np.ptp(mark.points[:, 2]))))
    return WallFit(normal, d, residuals, leans)


class Result:
    """Everything `calibrate` prints and writes."""

    def __init__(self):
        self.rotation = None  # theodolite -> world, 3x3
        self.yaw = None  # rad, rotation about z from the theodolite frame to the world
        self.translation = None  # world position of the theodolite centre, m
        self.anchors = []  # [(cable name, A world, A0 world)]
        self.devices = []  # [(label, anchor key, anchor world, heading world rad, [(marker, residual mm)])]
        self.walls = {}  # name -> (normal world, d world, WallFit)


def calibrate(measurements, template_distances, max_residual_m=DEFAULT_MAX_RESIDUAL_M,
              max_lean_rad=DEFAULT_MAX_LEAN_RAD):
    """The world frame, anchors and walls; CalibrationError (naming the measurement file and
    the marker, device or wall) for inconsistent input."""
    try:
        return _calibrate(measurements, template_distances, max_residual_m, max_lean_rad)
    except CalibrationError as error:
        raise CalibrationError("%s: %s" % (measurements.source, error))


def _calibrate(measurements, template_distances, max_residual_m, max_lean_rad):
    fits = {name: fit_wall(name, marks) for name, marks in measurements.walls.items()}
    for name, fit in fits.items():
        for label, lean, into_room, span in fit.leans:
            size = float(np.linalg.norm(lean))
            if size > max_lean_rad:
                raise CalibrationError(
                    "%s: not vertical: leans %.1f mrad (%.1f mrad %s the room) over %.2f m, more"
                    " than %.1f mrad: the wall leans or the mark was sighted wrong"
                    % (label, 1e3 * size, 1e3 * abs(into_room),
                       "into" if into_room >= 0.0 else "out of", span, 1e3 * max_lean_rad))
        for label, k, distance in fit.residuals:
            if abs(distance) > max_residual_m:
                raise CalibrationError(
                    "%s: point %d is %.1f mm off the wall's plane, more than %.1f mm: a marker"
                    " measured wrong?" % (label, k, 1e3 * abs(distance), 1e3 * max_residual_m))

    west, north = fits["WEST"], fits["NORTH"]
    result = Result()
    result.yaw = -math.atan2(west.normal[1], west.normal[0])
    rotation = rot_z(result.yaw)
    result.rotation = rotation
    nominal = {"WEST": np.array([1.0, 0.0]), "EAST": np.array([-1.0, 0.0]),
               "NORTH": np.array([0.0, -1.0])}
    for name in WALLS:
        cosine = float((rotation @ fits[name].normal)[:2] @ nominal[name])
        if cosine < MIN_WALL_AXIS_COSINE:
            raise CalibrationError(
                "walls.%s: its normal is %.1f deg from the %s axis (the WEST wall defines x, y"
                " towards NORTH): the wrong wall, or walls swapped?"
                % (name, math.degrees(math.acos(max(-1.0, min(1.0, cosine)))),
                   {"WEST": "+x", "EAST": "-x", "NORTH": "-y"}[name]))
    # The origin o (theodolite frame) at the template's distances from WEST and NORTH.
    lhs = np.array([west.normal[:2], north.normal[:2]])
    rhs = np.array([west.d + template_distances["WEST"], north.d + template_distances["NORTH"]])
    origin = np.linalg.solve(lhs, rhs)
    translation = -rotation[:2, :2] @ origin
    result.translation = np.array([translation[0], translation[1], measurements.theodolite_height])

    def to_world(p):
        return rotation @ p + result.translation

    for name in WALLS:
        fit = fits[name]
        normal = rotation @ fit.normal
        result.walls[name] = (normal, fit.d + float(normal @ result.translation), fit)

    for name, winch, pulley in measurements.cables:
        world = {}
        for device, key in ((winch, "A0"), (pulley, "A")):
            anchor, heading, residuals = fit_device(device)
            errors = np.linalg.norm(residuals, axis=1)
            worst = int(np.argmax(errors))
            if errors[worst] > max_residual_m:
                others = ", ".join(m.name for m in device.markers)
                raise CalibrationError(
                    "%s.%s: residual %.1f mm, more than %.1f mm: a marker measured wrong or a"
                    " wrong offset (markers %s disagree)" % (
                        device.label, device.markers[worst].name, 1e3 * errors[worst],
                        1e3 * max_residual_m, others))
            world[key] = to_world(anchor)
            result.devices.append((device.label, key, world[key],
                                   _wrap(heading + result.yaw),
                                   [(m.name, 1e3 * e) for m, e in zip(device.markers, errors)]))
        a, a0 = world["A"], world["A0"]
        if not a[2] > a0[2]:
            raise CalibrationError(
                "cables.%s: the pulley (A at z = %.3f m) is not above its winch (A0 at z = %.3f m):"
                " pulley and winch markers swapped?" % (name, a[2], a0[2]))
        offset = float(np.linalg.norm(a[:2] - a0[:2]))
        if offset > MAX_WINCH_AXIS_OFFSET_M:
            raise CalibrationError(
                "cables.%s: the winch (A0) is %.1f mm horizontally from the pulley's swivel axis"
                " (A), more than %.1f mm: the cable must run up the swivel axis"
                % (name, 1e3 * offset, 1e3 * MAX_WINCH_AXIS_OFFSET_M))
        result.anchors.append((name, a, a0))
    return result


def _wrap(angle):
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
