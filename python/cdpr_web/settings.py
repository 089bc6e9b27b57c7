"""What the page needs from the printer's configuration: the supervisor's hold times and powder
model (config/controller.yaml), the trajectory (its curve, speed and layers) and the
workspace's floor rectangle (the geometry file). Every value checked; a bad file fails with
file, key, value and why."""
import math
from dataclasses import dataclass

import yaml

from cdpr_tools import trajectory as trajectory_file


class SettingsError(ValueError):
    pass


@dataclass
class SupervisorSettings:
    light_barrier_auto_resume: bool = True
    light_barrier_hold_s: float = 5.0
    light_barrier_timeout_s: float = 0.5
    state_fault_auto_resume: bool = True
    state_fault_hold_s: float = 2.0
    between_layers_s: float = 5.0
    powder_flow_kg_s: float = 0.0045
    refill_below_kg: float = 1.0


# key: (low, high) for numbers, None for booleans (the controller's own limits)
_SUPERVISOR_KEYS = {
    "light_barrier_auto_resume": None,
    "light_barrier_hold_s": (0.0, 600.0),
    "light_barrier_timeout_s": (0.0, 10.0),
    "state_fault_auto_resume": None,
    "state_fault_hold_s": (0.0, 600.0),
    "between_layers_s": (0.0, 3600.0),
    "powder_flow_kg_s": (0.0, 1.0),
    "refill_below_kg": (0.0, 100.0),
}


def _read_yaml(path):
    try:
        with open(path) as stream:
            return yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise SettingsError("%s: cannot read: %s" % (path, error))


def _number(path, key, value, low, high):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SettingsError("%s: %s = %r: not a finite number" % (path, key, value))
    if not low <= value <= high:
        raise SettingsError("%s: %s = %r: outside [%g, %g]" % (path, key, value, low, high))
    return float(value)


def load_supervisor(path):
    """The supervisor's settings of a controller file (the keys this page uses; the
    controller itself checks the others)."""
    document = _read_yaml(path)
    settings = SupervisorSettings()
    if document is None:
        return settings
    if not isinstance(document, dict):
        raise SettingsError("%s: not a mapping" % path)
    section = document.get("supervisor", {})
    if not isinstance(section, dict):
        raise SettingsError("%s: supervisor = %r: not a mapping" % (path, section))
    for key, limits in _SUPERVISOR_KEYS.items():
        if key not in section:
            continue
        value = section[key]
        if limits is None:
            if not isinstance(value, bool):
                raise SettingsError("%s: supervisor.%s = %r: not true or false" % (path, key, value))
            setattr(settings, key, value)
        else:
            setattr(settings, key, _number(path, "supervisor." + key, value, *limits))
    return settings


@dataclass
class PrintPlan:
    name: str
    speed_m_s: float
    layers: int
    polyline: list   # [[x, y], ...] the curve sampled every ~2 cm, m
    length_m: float


def load_plan(path, samples=1400):
    """The trajectory file (validated by cdpr_tools.trajectory) as the page draws it."""
    try:
        t = trajectory_file.load(path)
    except trajectory_file.TrajectoryError as error:
        raise SettingsError(str(error))
    _, xy = t["curve"].sample(samples)
    return PrintPlan(name=str(t["name"]), speed_m_s=float(t["speed"]), layers=int(t["layers"]),
                     polyline=[[round(float(x), 4), round(float(y), 4)] for x, y in xy],
                     length_m=t["curve"].length())


def load_floor(path):
    """The workspace's x and y ranges of the geometry file: ((x_min, x_max), (y_min, y_max))."""
    document = _read_yaml(path)
    workspace = document.get("workspace") if isinstance(document, dict) else None
    if not isinstance(workspace, dict):
        raise SettingsError("%s: no 'workspace:' section" % path)
    ranges = []
    for axis in ("x", "y"):
        value = workspace.get(axis)
        if not (isinstance(value, list) and len(value) == 2):
            raise SettingsError("%s: workspace.%s = %r: not [min, max]" % (path, axis, value))
        low = _number(path, "workspace.%s[0]" % axis, value[0], -1e3, 1e3)
        high = _number(path, "workspace.%s[1]" % axis, value[1], -1e3, 1e3)
        if not low < high:
            raise SettingsError("%s: workspace.%s = %r: min must be < max" % (path, axis, value))
        ranges.append((low, high))
    return tuple(ranges)
