"""Synthetic theodolite measurements of a known machine (the tests and the shipped example
config/calibration/example_measurements.yaml)."""
import math

import numpy as np

from .fit import rot_z
from .geometry_file import _num, _vec
from .measurements import WALLS
from .yaml_input import _shown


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
