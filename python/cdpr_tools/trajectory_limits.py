"""The trajectory contract shared with the controller's loader: config/trajectory_limits.yaml,
read by src/control/trajectory_limits.cpp (the C++ loader's TrajectoryChecks defaults) and
here (tools/design_trajectories designs within it)."""
import math
import os

import yaml

from cdpr_tools.text_input import TextInputError, read_utf8, yaml_problem

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# The C++ loader's configPath: $CDPR_PRINTER_CONFIG_DIR, else the package's config/.
CONFIG_DIR = os.environ.get("CDPR_PRINTER_CONFIG_DIR") or os.path.join(ROOT, "config")
SHIPPED = os.path.join(CONFIG_DIR, "trajectory_limits.yaml")
KEYS = ("workspace_margin_m", "min_radius_of_curvature_m", "min_parametric_speed",
        "min_self_intersections", "speed_m_s", "max_layers")


class TrajectoryLimitsError(ValueError):
    """One line: file, key, value, why."""


class TrajectoryLimits:
    def __init__(self, values, source):
        self.source = source
        self.workspace_margin_m = values["workspace_margin_m"]
        self.min_radius_of_curvature_m = values["min_radius_of_curvature_m"]
        self.min_parametric_speed = values["min_parametric_speed"]
        self.min_self_intersections = values["min_self_intersections"]
        self.speed_range_m_s = tuple(values["speed_m_s"])
        self.layers_range = (1, values["max_layers"])


def _number(value):
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def _check(path, values):
    def fail(key, why):
        raise TrajectoryLimitsError("%s: trajectory_limits.%s = %r: %s" % (path, key, values[key], why))

    for key, lo, hi in (("workspace_margin_m", 0.0, 1.0), ("min_radius_of_curvature_m", 1e-3, 10.0),
                        ("min_parametric_speed", 1e-6, 1.0)):
        if not _number(values[key]) or not lo <= values[key] <= hi:
            fail(key, "must be a number in [%g, %g]" % (lo, hi))
    for key, hi in (("min_self_intersections", 1000), ("max_layers", 10 ** 7)):
        if isinstance(values[key], bool) or not isinstance(values[key], int) or \
                not (0 if key == "min_self_intersections" else 1) <= values[key] <= hi:
            fail(key, "must be an integer in [%d, %d]" % (0 if key == "min_self_intersections" else 1, hi))
    speed = values["speed_m_s"]
    if not (isinstance(speed, list) and len(speed) == 2 and all(_number(v) for v in speed)
            and 0.0 < speed[0] < speed[1] <= 10.0):
        fail("speed_m_s", "must be [min, max] m/s with 0 < min < max <= 10")


def load(path=SHIPPED):
    try:
        document = yaml.safe_load(read_utf8(path))
    except TextInputError as error:
        raise TrajectoryLimitsError(str(error))
    except yaml.YAMLError as error:
        raise TrajectoryLimitsError("%s:%s (not YAML)" % (path, yaml_problem(error)))
    section = document.get("trajectory_limits") if isinstance(document, dict) else None
    if not isinstance(section, dict):
        raise TrajectoryLimitsError("%s: no 'trajectory_limits:' section" % path)
    for key in KEYS:
        if key not in section:
            raise TrajectoryLimitsError("%s: trajectory_limits.%s is missing" % (path, key))
    for key in section:
        if key not in KEYS:
            raise TrajectoryLimitsError("%s: trajectory_limits.%s: unknown key (known: %s)"
                                        % (path, key, ", ".join(KEYS)))
    _check(path, section)
    return TrajectoryLimits(section, path)
