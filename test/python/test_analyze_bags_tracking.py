"""The distance to the curve in analyze_bags: the closest point starts where printing starts
(a bag that starts at rest away from the curve and drives across another strand to the start
point), and keeps its branch at a crossing, on any machine's rounding."""
import math

import numpy as np
import pytest

pytest.importorskip("rosbag")
from bag_writer import ControllerStatus, write_path_bag  # noqa: E402
from cdpr_tools import bag_report, trajectory  # noqa: E402

SPEED = 0.03
OFFSET = 0.010  # B prints 10 mm to the right of the curve
BOTTOM_Y, TOP_Y = 0.75, 1.05  # the two straight strands of the racetrack, 0.30 m apart


def racetrack(path):
    """Two straight strands 2 m long joined by half circles, counter-clockwise from the middle
    of the lower strand (travel +x there)."""
    r = 0.5 * (TOP_Y - BOTTOM_Y)
    bottom = [(x, BOTTOM_Y) for x in np.arange(0.0, 1.0, 0.1)]
    right = [(1.0 + r * math.sin(a), 0.9 - r * math.cos(a)) for a in np.linspace(0.0, math.pi, 9)[:-1]]
    top = [(x, TOP_Y) for x in np.arange(1.0, -1.0, -0.1)]
    left = [(-1.0 - r * math.sin(a), 0.9 + r * math.cos(a)) for a in np.linspace(0.0, math.pi, 9)[:-1]]
    back = [(x, BOTTOM_Y) for x in np.arange(-1.0, 0.0, 0.1)]
    trajectory.dump(path, "racetrack", np.array(bottom + right + top + left + back), speed=SPEED,
                    layers=1)
    return path


def drive_to_start_then_print(print_s=20.0):
    """At rest 0.25 m beyond the upper strand for 2 s, then straight down across it at 3 cm/s
    to the start point (the middle of the lower strand), then printing along the lower strand."""
    moving = ControllerStatus.PHASE_MOVING_TO_START
    printing = ControllerStatus.PHASE_PRINTING
    rest = (0.0, TOP_Y + 0.25)
    start = (0.0, BOTTOM_Y - OFFSET)
    drive_s = (rest[1] - start[1]) / SPEED
    samples = [(0.01 * n, rest, moving, 0.0) for n in range(200)]
    for n in range(int(round(drive_s * 100))):
        samples.append((2.0 + 0.01 * n, (0.0, rest[1] - SPEED * 0.01 * n), moving, 0.0))
    t_print = 2.0 + round(drive_s * 100) * 0.01
    for n in range(int(round(print_s * 100)) + 1):
        samples.append((t_print + 0.01 * n, (SPEED * 0.01 * n, start[1]), printing, SPEED))
    return samples


@pytest.mark.parametrize("status, valve", [(True, False), (False, True)],
                         ids=["controller status", "valve command only"])
def test_tracking_starts_where_printing_starts(tmp_path, status, valve):
    curve = racetrack(str(tmp_path / "racetrack.yaml"))
    bag = str(tmp_path / "start.bag")
    write_path_bag(bag, 1.7e9, drive_to_start_then_print(), status=status, valve=valve)
    r = bag_report.analyze([bag], str(tmp_path / "report"), curve, stream=open("/dev/null", "w"),
                           use_kinematics=False)
    assert r["tracking_samples"] in (2000, 2001)  # the status may follow the first sample
    # to the right of travel (+x on the lower strand): negative, 10 mm throughout
    assert abs(r["tracking_mean_m"] + OFFSET) < 2e-4, r["tracking_mean_m"]
    assert abs(r["tracking_max_m"] - OFFSET) < 2e-4, r["tracking_max_m"]
    assert abs(r["speed_mean_m_s"] - SPEED) < 1e-4, r["speed_mean_m_s"]
    md = open(str(tmp_path / "report" / "report.md")).read()
    assert ("Printing is known from %s" % ("the controller's status" if status else
                                           "the valve command")) in md


def figure_eight(points=None):
    t = np.linspace(0.0, 2.0 * math.pi, 64, endpoint=False)
    return trajectory.Curve(np.c_[np.sin(t), np.sin(t) * np.cos(t)] if points is None else points)


def walk(curve, samples, offset=1e-4):
    """B along the curve (1e-4 m to the side), tracked from its first sample; returns the
    errors and the unwrapped arc lengths."""
    tracker = bag_report.PathTracker(curve)
    errors, unwrapped = [], []
    for p in samples:
        e, _, u = tracker.update(p[0] + offset, p[1])
        errors.append(e)
        unwrapped.append(u)
    return np.array(errors), np.array(unwrapped)


def test_closest_point_keeps_its_branch_at_a_crossing():
    # From a start away from the crossing at the origin, along the curve through it twice.
    curve = figure_eight()
    _, xy = curve.sample(4000)
    errors, unwrapped = walk(curve, np.roll(xy, -100, axis=0)[:4100 - 100:5])
    assert np.max(np.abs(errors)) < 2e-3
    steps = np.diff(unwrapped)
    assert np.all((steps >= 0.0) & (steps < 0.02))  # never jumps to the other branch


def test_a_start_on_the_crossing_takes_the_branch_b_follows():
    # At the crossing B is equally close to both branches (to 1e-21 m^2): which one the
    # nearest segment is depends on the last bit of the spline (a 1-ulp change of one point
    # flips it in 19 of 256 cases; numpy's sin and cos differ by CPU). The tracker keeps both
    # until B leaves one: from the second sample on it is on B's branch, whatever the rounding.
    t = np.linspace(0.0, 2.0 * math.pi, 64, endpoint=False)
    base = np.c_[np.sin(t), np.sin(t) * np.cos(t)]
    inputs = [base]
    for k in range(0, 64, 4):
        for c in range(2):
            moved = base.copy()
            moved[k, c] = np.nextafter(moved[k, c], np.inf)
            inputs.append(moved)
    for points in inputs:
        curve = figure_eight(points)
        _, xy = curve.sample(4000)
        errors, unwrapped = walk(curve, xy[:2100:5])
        assert np.max(np.abs(errors)) < 2e-3
        steps = np.diff(unwrapped[1:])
        assert np.all((steps >= 0.0) & (steps < 0.02)) and unwrapped[1] < 0.02 and unwrapped[-1] > 3.0
