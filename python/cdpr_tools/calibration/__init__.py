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
from .fit import (DEFAULT_MAX_LEAN_RAD, DEFAULT_MAX_RESIDUAL_M, MAX_WINCH_AXIS_OFFSET_M,
                  Result, WallFit, _wrap, calibrate, fit_device, fit_wall, rot_z)
from .geometry_file import calibrated_document, geometry_text, output_header
from .measurements import (WALLS, Device, Marker, Measurements, WallMark,
                           parse_measurements, read_template)
from .report import report_lines
from .synthetic import (ANGLE_NOISE_RAD, EXAMPLE_SEED, RANGE_NOISE_M, canonical_geometry,
                        example_text, measurements_text, synthesize)
from .yaml_input import CalibrationError, read_yaml

__all__ = [
    "ANGLE_NOISE_RAD", "CalibrationError", "DEFAULT_MAX_LEAN_RAD", "DEFAULT_MAX_RESIDUAL_M",
    "Device", "EXAMPLE_SEED", "MAX_WINCH_AXIS_OFFSET_M", "Marker", "Measurements",
    "RANGE_NOISE_M", "Result", "WALLS", "WallFit", "WallMark", "_wrap", "calibrate",
    "calibrated_document", "canonical_geometry", "example_text", "fit_device", "fit_wall",
    "geometry_text", "measurements_text", "output_header", "parse_measurements", "read_template",
    "read_yaml", "report_lines", "rot_z", "synthesize",
]
