"""Geometry of the machine from theodolite measurements (tools/calibrate).

The theodolite stands levelled somewhere in the room at a known height above the floor and
gives every marker in its own frame: z up along its vertical axis, x along the zero of its
horizontal circle, y 90 deg counter-clockwise from x seen from above (right-handed), origin at
the instrument centre, metres. From that:

- each winch drum and each pulley frame carries two (or more) markers whose offsets to the
  anchor point (A0 on the winch, A on the pulley) are known in the device's own frame (z up,
  any heading): a rigid fit (position + heading about the vertical) gives the anchor;
- each usable wall carries two (or more) vertical marks (a plumb line or a vertical strip),
  each sighted at two (or more) heights: the vertical plane through them is the wall, the
  lean of each mark says whether the wall is vertical.

World frame (the controller's): z up with z = 0 on the floor (theodolite height below the
instrument centre); rotated about the vertical so that the WEST wall is parallel to the y axis
and x (the WEST wall's normal into the room) points to the EAST wall, y towards NORTH; the
origin is at the template's distances from the WEST and NORTH walls (-d of each wall in the
template, 2.60 m and 3.15 m for the reference): the template's world-frame values (workspace,
EAST window) keep their place relative to the walls.
"""
import datetime
import math
import re
import textwrap

import numpy as np
import yaml

DEFAULT_MAX_RESIDUAL_M = 0.005
DEFAULT_MAX_LEAN_RAD = 0.005
# The core's limit (core/config.h kMaxWinchAxisOffsetM): the winch-side run is modelled
# vertical, up the pulley's swivel axis.
MAX_WINCH_AXIS_OFFSET_M = 0.005
MIN_DEVICE_MARKER_SPREAD_M = 0.05
MIN_MARK_HEIGHT_SPAN_M = 0.5
MIN_WALL_MARK_SPREAD_M = 1.0
# The core refuses a wall normal farther than acos(0.9) from its nominal axis.
MIN_WALL_AXIS_COSINE = 0.9
WALLS = ("WEST", "EAST", "NORTH")


class CalibrationError(ValueError):
    """One line naming the input (file, key, marker or wall) and why."""


# ---------------------------------------------------------------------------------------------
# Strict YAML


class _StrictLoader(yaml.SafeLoader):
    pass


def _construct_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise CalibrationError("line %d: duplicate key %r" % (key_node.start_mark.line + 1, key))
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
# YAML 1.2 numbers such as 1e-3 (PyYAML's YAML 1.1 reads them as text; yaml-cpp, the core's
# reader, as numbers).
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def read_yaml(path):
    try:
        with open(path) as stream:
            text = stream.read()
    except OSError as error:
        raise CalibrationError("%s: cannot read: %s" % (path, error.strerror or error))
    try:
        return yaml.load(text, Loader=_StrictLoader), text
    except CalibrationError as error:
        raise CalibrationError("%s: %s" % (path, error))
    except yaml.YAMLError as error:
        where = getattr(error, "problem_mark", None)
        line = " line %d:" % (where.line + 1) if where is not None else ""
        raise CalibrationError("%s:%s not YAML: %s" % (path, line, getattr(error, "problem", error)))


class _Node:
    """A mapping of the input with its key path, for errors that name file, key and value."""

    def __init__(self, source, path, value):
        self.source = source
        self.path = path
        self.value = value

    def fail(self, key, why, value=None):
        where = self.key(key)
        shown = "" if value is None else " = %s" % _shown(value)
        raise CalibrationError("%s: %s%s: %s" % (self.source, where, shown, why))

    def key(self, key):
        if key is None:
            return self.path or "(top level)"
        if isinstance(key, int):
            return "%s[%d]" % (self.path, key)
        return "%s.%s" % (self.path, key) if self.path else str(key)

    def mapping(self, key=None, allowed=None, required=()):
        """This node (key None) or its child `key`, checked to be a mapping with only the
        `allowed` keys and every `required` one."""
        if key is None:
            node = self
        else:
            if key not in self.value:
                self.fail(key, "missing")
            node = _Node(self.source, self.key(key), self.value[key])
        if not isinstance(node.value, dict):
            raise CalibrationError("%s: %s = %s: must be a mapping" % (
                self.source, node.key(None), _shown(node.value)))
        for k in node.value:
            if not isinstance(k, str):
                node.fail(k, "keys must be names")
            if allowed is not None and k not in allowed:
                node.fail(k, "unknown key (allowed: %s)" % ", ".join(allowed))
        for k in required:
            if k not in node.value:
                node.fail(k, "missing")
        return node

    def child(self, key):
        return _Node(self.source, self.key(key), self.value[key])

    def number(self, key, low=-math.inf, high=math.inf):
        value = self.value.get(key)
        if key not in self.value:
            self.fail(key, "missing")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, "not a number (%s)" % type(value).__name__, value)
        if not math.isfinite(value):
            self.fail(key, "not a finite number", value)
        if not low <= value <= high:
            self.fail(key, "outside [%g, %g]" % (low, high), value)
        return float(value)

    def point(self, key):
        value = self.value.get(key) if isinstance(self.value, dict) else self.value[key]
        if isinstance(self.value, dict) and key not in self.value:
            self.fail(key, "missing")
        return _point(self, key, value)


def _point(node, key, value):
    if not isinstance(value, list) or len(value) != 3:
        node.fail(key, "must be [x, y, z] in m", value)
    for c in value:
        if isinstance(c, bool) or not isinstance(c, (int, float)):
            node.fail(key, "not a number: %s (a quoted number?)" % _shown(c), value)
        if not math.isfinite(c):
            node.fail(key, "not a finite number: %s" % _shown(c), value)
    return np.array(value, dtype=float)


def _shown(value):
    return yaml.safe_dump(value, default_flow_style=True, width=1000).strip().replace("\n...", "")


# ---------------------------------------------------------------------------------------------
# Measurements


class Marker:
    def __init__(self, name, position, offset):
        self.name = name
        self.position = position  # theodolite frame, m
        self.offset = offset  # marker -> anchor, device frame, m


class Device:
    """The markers of one winch drum or one pulley frame."""

    def __init__(self, label, markers):
        self.label = label  # "cables.cable1.winch"
        self.markers = markers


class WallMark:
    def __init__(self, label, points):
        self.label = label  # "walls.WEST.W1"
        self.points = points  # k x 3, theodolite frame, m


class Measurements:
    def __init__(self, source, height, description, cables, walls):
        self.source = source
        self.theodolite_height = height
        self.description = description
        self.cables = cables  # [(name, winch Device, pulley Device)] in the template's order
        self.walls = walls  # {"WEST": [WallMark, ...], ...}


def parse_measurements(document, source, cable_names):
    """Validates the measurement document; `cable_names` are the template's cables in order."""
    root = _Node(source, "", document if document is not None else {})
    if not isinstance(document, dict):
        raise CalibrationError("%s: must be a mapping with theodolite, cables, walls" % source)
    root.mapping(None, allowed=("description", "theodolite", "cables", "walls"),
                 required=("theodolite", "cables", "walls"))
    description = document.get("description", "")
    if not isinstance(description, str):
        root.fail("description", "must be text", description)
    theodolite = root.mapping("theodolite", allowed=("height",), required=("height",))
    height = theodolite.number("height", 0.05, 10.0)

    cables_node = root.mapping("cables")
    for name in cables_node.value:
        if name not in cable_names:
            cables_node.fail(name, "unknown cable (the template has %s)" % ", ".join(cable_names))
    cables = []
    for name in cable_names:
        if name not in cables_node.value:
            cables_node.fail(name, "missing (every cable of the template needs its winch and pulley)")
        cable = cables_node.mapping(name, allowed=("winch", "pulley"), required=("winch", "pulley"))
        devices = []
        for kind in ("winch", "pulley"):
            devices.append(_parse_device(cable.mapping(kind), "A0" if kind == "winch" else "A"))
        cables.append((name, devices[0], devices[1]))

    walls_node = root.mapping("walls", allowed=WALLS, required=WALLS)
    walls = {}
    for wall in WALLS:
        node = walls_node.mapping(wall)
        if len(node.value) < 2:
            node.fail(None, "%d mark(s): a wall needs two vertical marks (a missing marker?)"
                      % len(node.value))
        marks = []
        for mark in node.value:
            points_value = node.value[mark]
            if not isinstance(points_value, list) or len(points_value) < 2:
                node.fail(mark, "must be a list of at least 2 points [x, y, z] (m) sighted on the"
                          " mark at different heights", points_value)
            mark_node = _Node(source, node.key(mark), points_value)
            points = np.array([_point(mark_node, k, p) for k, p in enumerate(points_value)])
            span = np.ptp(points[:, 2])
            if span < MIN_MARK_HEIGHT_SPAN_M:
                mark_node.fail(None, "its points span %.3f m in height, at least %.2f m needed to"
                               " check the vertical" % (span, MIN_MARK_HEIGHT_SPAN_M))
            marks.append(WallMark(node.key(mark), points))
        walls[wall] = marks
    return Measurements(source, height, description, cables, walls)


def _parse_device(node, anchor):
    markers = []
    for name in node.value:
        marker = node.mapping(name, allowed=("position", "offset"), required=("position", "offset"))
        markers.append(Marker(name, marker.point("position"), marker.point("offset")))
    if len(markers) < 2:
        node.fail(None, "%d marker(s): two are needed (a missing marker?)" % len(markers))
    q = np.array([-m.offset for m in markers])
    spread = max(np.linalg.norm(a[:2] - b[:2]) for a in q for b in q)
    if spread < MIN_DEVICE_MARKER_SPREAD_M:
        node.fail(None, "its markers are %.3f m apart horizontally in the device's frame (offsets"
                  " to %s): at least %.2f m needed to find its heading"
                  % (spread, anchor, MIN_DEVICE_MARKER_SPREAD_M))
    return Device(node.path, markers)


# ---------------------------------------------------------------------------------------------
# Template


def read_template(path):
    document, text = read_yaml(path)
    root = _Node(path, "", document)
    if not isinstance(document, dict):
        raise CalibrationError("%s: not a geometry file (no mapping)" % path)
    root.mapping(None, required=("cables", "walls"))
    cables = document["cables"]
    if not isinstance(cables, list) or not cables:
        root.fail("cables", "must be a list of cables", cables)
    names = []
    for i, cable in enumerate(cables):
        if not isinstance(cable, dict) or not isinstance(cable.get("name"), str):
            root.fail("cables[%d]" % i, "needs a name")
        names.append(cable["name"])
    walls = root.mapping("walls", required=WALLS)
    distances = {}
    for wall in WALLS:
        node = walls.mapping(wall, required=("normal", "d"))
        normal = node.point("normal")
        norm = np.linalg.norm(normal)
        if not abs(norm - 1.0) < 0.01:
            node.fail("normal", "must be a unit vector", node.value["normal"])
        distances[wall] = -node.number("d") / norm
        if distances[wall] <= 0.0:
            node.fail("d", "the world origin must be inside the room (d < 0)", node.value["d"])
    return document, text, names, distances


# ---------------------------------------------------------------------------------------------
# Fits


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


# ---------------------------------------------------------------------------------------------
# Output geometry


def _num(value, digits):
    text = "%.*f" % (digits, value)
    if float(text) == 0.0:
        text = "%.*f" % (digits, 0.0)
    return text


def _vec(values, digits):
    return "[" + ", ".join(_num(v, digits) for v in values) + "]"


def _scalar(value):
    if isinstance(value, bool) or value is None or not isinstance(value, float):
        return _shown(value)
    text = repr(value)
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = mantissa + ".0e" + exponent
    return text


def _flow(value):
    if isinstance(value, dict):
        return "{" + ", ".join("%s: %s" % (k, _flow(v)) for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    return _scalar(value)


def _block(key, value):
    """A top-level section in the layout of config/geometry/reference.yaml."""
    if not isinstance(value, (dict, list)):
        return "%s: %s\n" % (key, _scalar(value))
    lines = ["%s:" % key]
    if isinstance(value, list):
        lines.extend("  - %s" % _flow(item) for item in value)
    else:
        lines.extend("  %s: %s" % (k, _flow(v)) for k, v in value.items())
    return "\n".join(lines) + "\n"


def calibrated_document(template, result):
    """The template with A, A0 and the three walls replaced, at the written precision."""
    document = dict(template)
    cables = []
    for cable, (_, a, a0) in zip(template["cables"], result.anchors):
        entry = dict(cable)
        entry["A"] = [float(_num(v, 4)) for v in a]
        entry["A0"] = [float(_num(v, 4)) for v in a0]
        cables.append(entry)
    document["cables"] = cables
    walls = dict(template["walls"])
    for name in WALLS:
        normal, d, _ = result.walls[name]
        walls[name] = {"normal": [float(_num(v, 7)) for v in normal], "d": float(_num(d, 4))}
    document["walls"] = walls
    return document


def _sections(text):
    """Top-level chunks of a block-mapping YAML text: [(key or None, comment lines, body)]."""
    chunks = []
    pending = []
    key, head, body = None, [], []
    for line in text.splitlines(keepends=True):
        match = re.match(r"^([A-Za-z_][\w-]*)\s*:", line)
        if match:
            chunks.append((key, head, body))
            key, head, body = match.group(1), pending, [line]
            pending = []
        elif line[:1] in (" ", "\t") and line.strip() and not line.lstrip().startswith("#"):
            body.extend(pending)
            body.append(line)
            pending = []
        else:
            pending.append(line)
    chunks.append((key, head, body + pending))
    return chunks


def geometry_text(template_text, template, result, header):
    """The calibrated geometry file: the template's unmeasured sections verbatim (with their
    comments), cables and walls rewritten, and a header saying where it comes from."""
    document = calibrated_document(template, result)
    walls = document["walls"]
    walls_text = ["walls:"]
    for name in WALLS:
        walls_text.append("  %s:%s{normal: %s, d: %s}" % (
            name, " " * (6 - len(name)), _vec(walls[name]["normal"], 7), _num(walls[name]["d"], 4)))
    for name, value in walls.items():
        if name not in WALLS:
            walls_text.append("  %s: %s  # from the template" % (name, _flow(value)))
    cable_lines = ["cables:"]
    for cable in document["cables"]:
        rest = {k: v for k, v in cable.items() if k not in ("name", "A", "A0")}
        extra = "".join(", %s: %s" % (k, _flow(v)) for k, v in rest.items())
        cable_lines.append("  - {name: %s, A: %s, A0: %s%s}" % (
            _flow(cable["name"]), _vec(cable["A"], 4), _vec(cable["A0"], 4), extra))
    generated = {"cables": "\n".join(cable_lines) + "\n", "walls": "\n".join(walls_text) + "\n"}
    out = ["".join("# %s\n" % line if line else "#\n" for line in header.splitlines())]
    chunks = _sections(template_text)
    keys = [key for key, _, _ in chunks if key is not None]
    if sorted(keys) == sorted(template.keys()) and len(keys) == len(set(keys)):
        first = True
        for key, head, body in chunks:
            if key is None:
                continue
            # The comments above the first key are the template's own header: replaced.
            out.append("" if first else "".join(head))
            first = False
            out.append(generated[key] if key in generated else "".join(body))
        text = "".join(out)
        if _loads_as(text, document):
            return text
    # A template laid out otherwise: every section written in the reference's layout.
    text = "".join(out[:1]) + "".join(
        generated[key] if key in generated else _block(key, value) for key, value in document.items())
    if not _loads_as(text, document):
        raise CalibrationError("internal error: the written geometry does not read back as computed")
    return text


def _loads_as(text, document):
    try:
        return yaml.safe_load(text) == document
    except yaml.YAMLError:
        return False


# ---------------------------------------------------------------------------------------------
# Report


def report_lines(result, template_path):
    lines = []
    deg = math.degrees(result.yaw)
    t = result.translation
    lines.append("theodolite -> world: p_world = Rz(%.4f deg) p_theodolite + [%.4f, %.4f, %.4f] m"
                 % (deg, t[0], t[1], t[2]))
    lines.append("  (the theodolite stands at x %.4f, y %.4f m, %.4f m above the floor; its"
                 " x axis points %.2f deg from the world x axis)" % (t[0], t[1], t[2], deg))
    lines.append("")
    lines.append("anchors (world, m) and marker residuals (mm):")
    all_residuals = []
    for label, key, point, heading, residuals in result.devices:
        text = "  ".join("%s %5.2f" % (name, r) for name, r in residuals)
        lines.append("  %-22s %-3s %s  heading %7.2f deg   %s" % (
            label, key, _vec(point, 4), math.degrees(heading), text))
        all_residuals.extend((r, "%s.%s" % (label, name)) for name, r in residuals)
    lines.append("")
    lines.append("walls (world: normal into the room, d; point residuals mm; mark leans mrad):")
    wall_residuals = []
    for name in WALLS:
        normal, d, fit = result.walls[name]
        lines.append("  %-5s normal %s  d %8.4f m" % (name, _vec(normal, 7), d))
        by_mark = {}
        for label, k, distance in fit.residuals:
            by_mark.setdefault(label, []).append(1e3 * distance)
            wall_residuals.append((abs(1e3 * distance), "%s[%d]" % (label, k)))
        for label, lean, into_room, span in fit.leans:
            lines.append("    %-14s residuals %s   lean %4.2f mrad (%+.2f into the room) over %.2f m"
                         % (label.split(".", 1)[1], " ".join("%+5.2f" % r for r in by_mark[label]),
                            1e3 * float(np.linalg.norm(lean)), 1e3 * into_room, span))
    lines.append("")
    device_rms = math.sqrt(np.mean([r * r for r, _ in all_residuals]))
    worst = max(all_residuals)
    wall_rms = math.sqrt(np.mean([r * r for r, _ in wall_residuals]))
    wall_worst = max(wall_residuals)
    lean_worst = max((1e3 * float(np.linalg.norm(lean)), label)
                     for _, (_, _, fit) in result.walls.items() for label, lean, _, _ in fit.leans)
    east = result.walls["EAST"]
    width = -east[1] - result.walls["WEST"][1]
    lines.append("summary: %d device markers, residual %.2f mm RMS, %.2f mm max (%s);"
                 % (len(all_residuals), device_rms, worst[0], worst[1]))
    lines.append("         %d wall points, %.2f mm RMS off their planes, %.2f mm max (%s);"
                 " lean %.2f mrad max (%s)" % (len(wall_residuals), wall_rms, wall_worst[0],
                                               wall_worst[1], lean_worst[0], lean_worst[1]))
    angle_ew = math.degrees(math.acos(min(1.0, -float(east[0] @ result.walls["WEST"][0]))))
    angle_wn = math.degrees(math.acos(max(-1.0, min(1.0, float(result.walls["NORTH"][0]
                                                                 @ result.walls["WEST"][0])))))
    lines.append("         room: WEST-EAST %.4f m apart at y = 0, EAST %.3f deg from parallel,"
                 " NORTH %.3f deg from square" % (width, angle_ew, 90.0 - angle_wn))
    offsets = [(1e3 * float(np.linalg.norm(a[:2] - a0[:2])), name) for name, a, a0 in result.anchors]
    lines.append("         winches under their pulleys: %.2f mm max horizontal offset (%s; the core"
                 " allows %.1f)" % (max(offsets)[0], max(offsets)[1], 1e3 * MAX_WINCH_AXIS_OFFSET_M))
    lines.append("         origin at %.4f m from WEST and %.4f m from NORTH (the template's, %s)"
                 % (-result.walls["WEST"][1], -result.walls["NORTH"][1], template_path))
    return lines


# ---------------------------------------------------------------------------------------------
# Synthetic measurements (the tests and the shipped example)

WINCH_MARKERS = {"W1": [0.15, 0.0, 0.12], "W2": [-0.15, 0.0, 0.12]}  # device frame, from A0
PULLEY_MARKERS = {"P1": [0.12, 0.06, 0.10], "P2": [-0.12, 0.06, 0.10]}  # device frame, from A
WALL_MARK_ALONG_M = (-2.2, 2.2)
WALL_MARK_HEIGHTS_M = (0.5, 2.5)


def canonical_geometry(template):
    """The template's anchors and walls expressed in the calibration's convention: turned
    about the origin so that the WEST normal is +x (the origin keeps its distances to every
    wall). Returns {"cables": [(name, A, A0)], "walls": {name: (normal, d)}}."""
    west = np.array(template["walls"]["WEST"]["normal"], dtype=float)
    rotation = rot_z(-math.atan2(west[1], west[0]))
    cables = [(c["name"], rotation @ np.array(c["A"], float), rotation @ np.array(c["A0"], float))
              for c in template["cables"]]
    walls = {}
    for name in WALLS:
        n = np.array(template["walls"][name]["normal"], dtype=float)
        norm = np.linalg.norm(n)
        walls[name] = (rotation @ (n / norm), template["walls"][name]["d"] / norm)
    return {"cables": cables, "walls": walls}


def synthesize(truth, theodolite_position, theodolite_yaw, noise_m, rng, device_headings=None,
               angle_noise_rad=0.0, range_noise_m=0.0):
    """A measurement document of the machine `truth` (canonical_geometry) seen by a theodolite
    at `theodolite_position` (world, z = its height above the floor) turned by
    `theodolite_yaw` (rad, its x axis from the world x axis). Noise: Gaussian, `noise_m` per
    coordinate, plus `range_noise_m` along the line of sight and `angle_noise_rad` on both
    angles (a total station's own errors). `device_headings` {label: rad} turn the devices'
    frames (default: random)."""
    c = np.asarray(theodolite_position, dtype=float)
    to_theodolite = rot_z(-theodolite_yaw)

    def seen(p):
        q = to_theodolite @ (p - c)
        distance = np.linalg.norm(q)
        azimuth = math.atan2(q[1], q[0]) + rng.normal(0.0, angle_noise_rad)
        elevation = math.asin(q[2] / distance) + rng.normal(0.0, angle_noise_rad)
        distance += rng.normal(0.0, range_noise_m)
        q = distance * np.array([math.cos(elevation) * math.cos(azimuth),
                                 math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])
        return [round(float(v), 4) for v in q + rng.normal(0.0, noise_m, 3)]

    cables = {}
    for name, a, a0 in truth["cables"]:
        entry = {}
        for kind, anchor, layout in (("winch", a0, WINCH_MARKERS), ("pulley", a, PULLEY_MARKERS)):
            label = "%s.%s" % (name, kind)
            heading = (device_headings or {}).get(label, rng.uniform(-math.pi, math.pi))
            turn = rot_z(heading)
            entry[kind] = {}
            for marker, q in layout.items():
                offset = -np.asarray(q, dtype=float)
                entry[kind][marker] = {"position": seen(anchor + turn @ np.asarray(q, float)),
                                       "offset": [round(float(v), 4) for v in offset]}
        cables[name] = entry
    walls = {}
    for name in WALLS:
        normal, d = truth["walls"][name]
        foot = d * normal
        along = np.array([-normal[1], normal[0], 0.0])
        walls[name] = {}
        for k, s in enumerate(WALL_MARK_ALONG_M):
            base = foot + s * along
            walls[name]["%s%d" % (name[0], k + 1)] = [
                seen(base + np.array([0.0, 0.0, h])) for h in WALL_MARK_HEIGHTS_M]
    return {"theodolite": {"height": round(float(c[2]), 4)}, "cables": cables, "walls": walls}


MEASUREMENTS_HEADER = """\
Theodolite measurements of the machine, input of `rosrun cdpr_printer calibrate`.
All lengths in metres. Every position is in the THEODOLITE'S OWN FRAME: the instrument
levelled, origin at its centre (where its axes cross), z up along its vertical axis, x along
the zero of its horizontal circle, y 90 deg counter-clockwise from x seen from above
(right-handed; a horizontal circle reading Hz clockwise is at azimuth -Hz from x). Where the
theodolite stands and how it is turned does not matter: calibrate finds both.

description: free text (who, when, which instrument); optional, copied into the output.
theodolite:
  height: height of the instrument centre above the floor (m, the tape measure's reading).
          The floor is z = 0 of the world.
cables: one entry per cable of the template geometry, by its name (cable1 ... cable4):
  winch:  the markers on that cable's winch drum frame, two (or more) by name, each
          {position: [x, y, z] as measured, offset: [dx, dy, dz]}; offset = the vector from
          the marker to A0 (the middle of the drum, closest to the wall) in the winch's own
          frame (z up, any heading: from its drawing). The markers must be at least 5 cm
          apart horizontally so that the winch's heading can be found.
  pulley: the same for the pulley frame; offset = from the marker to A (the point of the
          pulley's swivel axis at the height of the wheel's axis).
walls: WEST, EAST, NORTH (the usable walls; WEST defines the world's y axis): two (or more)
          vertical marks on each (a plumb line or a vertical strip on the wall, at least 1 m
          apart along the wall), each by name a list of points [x, y, z] sighted on the
          mark at two (or more) heights at least 0.5 m apart. The lean of each mark checks
          that the wall is vertical.
"""


def measurements_text(document, header=MEASUREMENTS_HEADER):
    lines = ["# " + line if line else "#" for line in header.rstrip("\n").splitlines()]
    if document.get("description"):
        lines.append("description: %s" % _shown(document["description"]))
    lines.append("theodolite:")
    lines.append("  height: %s          # m above the floor" % _num(document["theodolite"]["height"], 4))
    lines.append("cables:")
    for name, cable in document["cables"].items():
        lines.append("  %s:" % name)
        for kind in ("winch", "pulley"):
            anchor = "A0" if kind == "winch" else "A"
            lines.append("    %s:%s# offsets: marker -> %s, in the %s's frame" % (
                kind, " " * (8 - len(kind)), anchor, kind))
            for marker, entry in cable[kind].items():
                lines.append("      %s: {position: %s, offset: %s}" % (
                    marker, _vec(entry["position"], 4), _vec(entry["offset"], 4)))
    lines.append("walls:")
    for name, marks in document["walls"].items():
        lines.append("  %s:" % name)
        for mark, points in marks.items():
            lines.append("    %s: [%s]   # low, high" % (mark, ", ".join(_vec(p, 4) for p in points)))
    return "\n".join(lines) + "\n"


def output_header(measurements_path, template_path, description, result):
    today = datetime.date.today().isoformat()
    origin = textwrap.wrap(
        "Geometry of the machine calibrated by `calibrate` from theodolite measurements (%s,"
        " %s): %s A, A0 and the WEST, EAST and NORTH walls are measured; every other value is"
        " copied from the template %s." % (
            measurements_path, today,
            (description.strip() + ".") if description else "no description given.",
            template_path), 92)
    lines = origin + [
        "",
        "World frame: z up, z = 0 on the floor (the theodolite's height below its centre);",
        "x along the WEST wall's normal into the room (towards EAST), so that the WEST wall is",
        "parallel to y, y towards NORTH; the origin is on the floor at the template's",
        "distances from the WEST wall (%.4f m) and from the NORTH wall (%.4f m), so that the"
        % (-result.walls["WEST"][1], -result.walls["NORTH"][1]),
        "template's world-frame values (workspace, EAST window) stay where they were in the",
        "room. Units: SI (m, kg, s, rad).",
    ]
    return "\n".join(lines) + "\n"


# The shipped example: the reference machine seen by a total station standing near the middle
# of the room, 1 mm (1 sigma) on the distance and 5" on each angle.
EXAMPLE_SEED = 20240917
EXAMPLE_THEODOLITE = (0.35, 0.20, 1.452)  # world x, y (m) and height above the floor (m)
EXAMPLE_YAW_DEG = 123.4
RANGE_NOISE_M = 0.001
ANGLE_NOISE_RAD = math.radians(5.0 / 3600.0)


def example_text(template):
    rng = np.random.default_rng(EXAMPLE_SEED)
    document = synthesize(canonical_geometry(template), EXAMPLE_THEODOLITE,
                          math.radians(EXAMPLE_YAW_DEG), 0.0, rng,
                          angle_noise_rad=ANGLE_NOISE_RAD, range_noise_m=RANGE_NOISE_M)
    document = dict(description="example: the reference machine (config/geometry/reference.yaml)"
                    " seen by a total station at x 0.35, y 0.20 m, turned by 123.4 deg, with 1 mm"
                    " on the distance and 5 arc seconds on each angle", **document)
    header = MEASUREMENTS_HEADER + (
        "\nThis example was generated from the reference geometry (its positions rounded to"
        "\n0.1 mm like an instrument export):"
        "\n  /usr/bin/python3 -c 'import sys; sys.path.insert(0, \"python\"); from cdpr_tools import"
        "\n  calibration as c; print(c.example_text(c.read_template(sys.argv[1])[0]), end=\"\")'"
        "\n  config/geometry/reference.yaml > config/calibration/example_measurements.yaml\n")
    return measurements_text(document, header)
