"""analyze_bags on small bags written here with the rosbag API and the package's messages, with
known content: B on a circle 10 mm outside the trajectory at 3 cm/s, a light-barrier stop, a
slack cable with a known extra length, a structure heap; two bags a day apart are one run; a
truncated copy and a garbage file are reported and skipped."""
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, TOOLS_DIR

BUILD = os.environ.get("CDPR_BUILD_DIR") or os.path.join(ROOT, "build")
sys.path.insert(0, os.path.join(BUILD, "devel", "lib", "python3", "dist-packages"))

rosbag = pytest.importorskip("rosbag")
import rospy  # noqa: E402
from cdpr_printer.msg import CdprState, ControllerStatus, SimTruth, SlackState  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from sensor_msgs.msg import Imu, PointCloud2, PointField  # noqa: E402
from std_msgs.msg import Bool, String  # noqa: E402

from cdpr_tools import bag_report, trajectory  # noqa: E402

CENTRE = np.array([0.0, 0.9])
RADIUS = 0.6
OFFSET = 0.010          # true B runs 10 mm outside the curve: to the right of counter-clockwise travel
SPEED = 0.03            # of B on its own circle
Z = 1.0
MASS = 20.0
SLACK_EXTRA = 0.010     # the slack cable's extra unstrained length
BUMP_AT_S = 12.0        # one sample 25 mm outside
STOP = (8.0, 10.0)      # light barrier in the first bag: B stands still
KINEMATICS = os.path.join(BUILD, "devel", "lib", "cdpr_printer", "cdpr_kinematics")
GEOMETRY = os.path.join(ROOT, "config", "geometry", "reference.yaml")
ANALYZE = os.path.join(TOOLS_DIR, "analyze_bags")


def stamp(t):
    return rospy.Time.from_sec(t)


@pytest.fixture(scope="module")
def circle(tmp_path_factory):
    a = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False) - math.pi / 2.0
    path = str(tmp_path_factory.mktemp("traj") / "circle.yaml")
    trajectory.dump(path, "test circle", CENTRE + RADIUS * np.c_[np.cos(a), np.sin(a)], speed=0.03,
                    layers=1)
    return path


class Ik:
    """The package's IK (the same tool the report uses, here to write consistent truth)."""

    def __init__(self):
        self.proc = subprocess.Popen([KINEMATICS, "--config", GEOMETRY], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)

    def lengths(self, b, slack):
        """L0 of the three taut cables from their triplet, the slack one SLACK_EXTRA longer than
        it would be taut."""
        self.proc.stdin.write(json.dumps({"op": "ik", "pose": list(b), "mass": MASS}) + "\n")
        self.proc.stdin.flush()
        solutions = json.loads(self.proc.stdout.readline())["solutions"]
        l0 = [None] * 4
        for sol in solutions:
            if slack not in sol["taut"]:
                for j, k in enumerate(sol["taut"]):
                    l0[k] = sol["L0"][j]
        for sol in solutions:
            if slack in sol["taut"]:
                l0[slack] = sol["L0"][sol["taut"].index(slack)] + SLACK_EXTRA
                break
        assert None not in l0, "IK at %s without and with cable %d" % (b, slack)
        return l0

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def cloud(points):
    msg = PointCloud2()
    msg.header.frame_id = "world"
    msg.height, msg.width = 1, len(points)
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate("xyz")]
    msg.point_step, msg.row_step = 12, 12 * len(points)
    msg.is_dense = True
    msg.data = np.asarray(points, dtype="<f4").tobytes()
    return msg


def write_bag(path, t0, run0, duration, moved0=None, truth=True, state=True, ik=None, stop=None, bump=False,
              last_layer=False, estimate_offset=0.004, structure=True, diagnostics=False,
              parameters=None):
    """`duration` s at 100 Hz from bag time t0; run0: run time at its start, moved0: the time B
    had been moving (B's phase on the circle continues across bags)."""
    radius = RADIUS + OFFSET
    omega = SPEED / radius
    with rosbag.Bag(path, "w") as bag:
        if parameters is not None:
            bag.write("/cdpr/parameters", String(data=parameters), stamp(t0))
        for n in range(int(round(duration * 100)) + 1):
            local = n * 0.01
            t = t0 + local
            stopped = stop is not None and stop[0] <= local <= stop[1] + 1e-9  # B still at 10.00
            moved = (run0 if moved0 is None else moved0) + local - (
                0.0 if stop is None else max(0.0, min(local, stop[1]) - stop[0]))
            theta = -math.pi / 2.0 + omega * moved
            r = radius + (0.015 if bump and abs(local - BUMP_AT_S) < 0.005 else 0.0)
            b = (CENTRE[0] + r * math.cos(theta), CENTRE[1] + r * math.sin(theta), Z)
            slack = 0 if 15.0 <= moved < 25.0 else 3  # both feasible there (the IK's triplets)
            status = ControllerStatus()
            status.header.stamp = stamp(t)
            finished = last_layer and n == int(round(duration * 100))
            status.phase = ControllerStatus.PHASE_STOPPED if stopped else (
                ControllerStatus.PHASE_BETWEEN_LAYERS if finished else ControllerStatus.PHASE_PRINTING)
            status.layer, status.layers = 1, 1
            status.speed_m_s = 0.0 if stopped or finished else 0.03
            status.curve_length_m = 2.0 * math.pi * RADIUS
            status.stop_reason = "light barrier" if stopped else ""
            status.powder_kg = 40.0 - 0.002 * (run0 + local)
            bag.write("/cdpr/controller_status", status, stamp(t))
            if truth:
                m = SimTruth()
                m.header.stamp = stamp(t)
                m.b.x, m.b.y, m.b.z = b
                yaw = 0.01 * math.sin(0.5 * (run0 + local))
                m.drum_orientation.z, m.drum_orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
                m.slack = [i == slack for i in range(4)]
                m.slack_cable = slack
                m.load_mass_kg = MASS
                m.deposited_mass_kg = 0.001 * (run0 + local)
                m.free_length_m = ik.lengths(b, slack) if (ik and n % 10 == 0) else [4.0] * 4
                bag.write("/sim/truth", m, stamp(t))
            if state:
                s = CdprState()
                s.header.stamp = stamp(t)
                s.valid = True
                re = radius + estimate_offset
                s.b.x, s.b.y, s.b.z = CENTRE[0] + re * math.cos(theta), CENTRE[1] + re * math.sin(theta), Z
                s.slack_cable = slack
                s.yaw_rad = 0.0
                s.fk_certified = n % 100 != 0
                s.fk_time_us = 10.0 if n % 2 == 0 else 100.0
                bag.write("/cdpr/state", s, stamp(t))
            if n % 10 == 0:
                sl = SlackState()
                sl.header.stamp = stamp(t)
                sl.slack_cable = slack
                sl.sensor_ok = [True] * 4
                sl.gamma_t_rad = [0.5] * 4
                sl.gamma_m_rad = [0.5 - (0.2 if i == slack else 0.0) for i in range(4)]
                sl.slack_extra_length_m = SLACK_EXTRA
                bag.write("/cdpr/slack", sl, stamp(t))
                imu = Imu()
                imu.header.stamp = stamp(t)
                imu.linear_acceleration.z = 9.81
                bag.write("/drum/imu", imu, stamp(t))
                bag.write("/safety/light_barrier", Bool(data=stopped), stamp(t))
            if diagnostics and n % 100 == 0:
                d = DiagnosticArray()
                d.header.stamp = stamp(t)
                d.status = [DiagnosticStatus(name="kinematics: state", values=[
                    KeyValue(key="FK time last (us)", value="%.1f" % (20.0 if n % 200 == 0 else 40.0))])]
                bag.write("/diagnostics", d, stamp(t))
        if structure:
            gx, gy = np.meshgrid(np.arange(-0.2, 0.2, 0.01), np.arange(0.7, 1.1, 0.01))
            floor = np.c_[gx.ravel(), gy.ravel(), np.zeros(gx.size)]
            # a heap 5 cm high (one low point in its cell) and a stray point 20 cm up over the
            # floor: each cell is its median, so the map's top is the heap
            heap = [[0.305, 0.905, 0.05], [0.307, 0.905, 0.05], [0.305, 0.907, 0.01],
                    [0.005, 0.905, 0.20]]
            bag.write("/cdpr/structure", cloud(floor[:10]), stamp(t0 + 1.0))
            bag.write("/cdpr/structure", cloud(np.vstack([floor, heap])), stamp(t0 + 2.0))


@pytest.fixture(scope="module")
def two_days(tmp_path_factory):
    """Day 1: 20 s with a 2 s light-barrier stop and a 25 mm bump; day 2 (a day later): 20 s
    more ending the layer."""
    d = tmp_path_factory.mktemp("bags")
    ik = Ik() if os.access(KINEMATICS, os.X_OK) else None
    day1, day2 = str(d / "day1.bag"), str(d / "day2.bag")
    try:
        write_bag(day1, 1.7e9, 0.0, 20.0, ik=ik, stop=STOP, bump=True)
        write_bag(day2, 1.7e9 + 86400.0, 20.0, 20.0, moved0=18.0, ik=ik, last_layer=True)
    finally:
        if ik:
            ik.close()
    return day1, day2, ik is not None


def expected_arc(run_moving_s):
    return run_moving_s * SPEED * RADIUS / (RADIUS + OFFSET)


def test_two_bags_a_day_apart_are_one_run(two_days, circle, tmp_path):
    day1, day2, have_ik = two_days
    r = bag_report.analyze([day2, day1], str(tmp_path / "report"), circle)  # any order
    assert r["source"].startswith("truth")
    assert r["bags"] == [day1, day2]
    assert r["skipped"] == []
    assert abs(r["run_s"] - 40.0) < 0.05                  # the day between is not counted
    moving = 40.0 - (STOP[1] - STOP[0])
    assert abs(r["motion_s"] - moving) <= 1.5             # 1 s windows at both ends of the stop
    assert abs(r["distance_m"] - SPEED * moving) < 0.03
    assert r["layers"] == 1
    assert abs(r["powder_kg"] - 0.040) < 1e-3             # truth: 1 g/s over the run
    assert abs(r["powder_model_kg"] - 0.080) < 1e-3       # the controller's model: 2 g/s
    assert r["light_barrier_stops"] == 1 and r["barrier_interruptions"] == 1
    # B runs 10 mm outside a counter-clockwise circle: to the right, negative
    assert abs(r["tracking_mean_m"] + OFFSET) < 2e-4
    assert r["tracking_var_m2"] < (1e-3) ** 2
    assert abs(r["tracking_max_m"] - (OFFSET + 0.015)) < 2e-4
    assert abs(r["tracking_max_at_s_m"] - expected_arc(BUMP_AT_S - (STOP[1] - STOP[0]))) < 0.005
    assert abs(r["speed_mean_m_s"] - SPEED * RADIUS / (RADIUS + OFFSET)) < 2e-5
    assert r["speed_var"] < (1e-5) ** 2
    # cable 0 slack from 15 s to 25 s of motion (10 s, with the stop: 3 s + 7 s of samples),
    # cable 3 for the rest
    taut = r["taut_fraction"]
    assert taut[1] == 1.0 and taut[2] == 1.0
    assert abs(taut[0] - (1.0 - 1001 / 4002)) < 1e-9 and abs(taut[3] - 1001 / 4002) < 1e-9
    assert r["fk_source"] == "state" and abs(r["fk_mean_us"] - (1001 * 10.0 + 1000 * 100.0) / 2001) < 1e-9
    assert r["height_source"].startswith("/cdpr/structure")
    assert abs(r["height_max"][0] - 0.05) < 1e-6 and abs(r["height_max"][1] - 0.30) < 0.02
    if have_ik:
        assert r["dl0_source"].startswith("truth")
        slack, taut = r["dl0_median_slack_m"], r["dl0_median_taut_m"]
        assert abs(slack[0] - SLACK_EXTRA) < 1e-4 and abs(slack[3] - SLACK_EXTRA) < 1e-4
        assert math.isnan(slack[1]) and math.isnan(slack[2])
        assert all(abs(v) < 1e-4 for v in taut)
    out = tmp_path / "report"
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    for name in ("drum_yaw_tilt.png", "gamma_per_cable.png", "gamma_error_vs_dl0.png",
                 "tracking_error_map.png", "structure_height_map.png", "fk_time.png"):
        assert (out / name).stat().st_size > 5000, name
        assert "(%s)" % name in md and 'src="%s"' % name in page
    row = "| hours of motion | %.3f h (%.0f s) | truth (/sim/truth) |" % (r["motion_s"] / 3600.0, r["motion_s"])
    assert row in md
    assert "<td>%s</td>" % "</td><td>".join(c.strip() for c in row.strip("| ").split(" | ")) in page


def test_truncated_and_garbage_bags_are_reported_and_skipped(two_days, circle, tmp_path):
    day1, day2, _ = two_days
    cut = str(tmp_path / "cut.bag")
    with open(day1, "rb") as f:
        data = f.read()
    with open(cut, "wb") as f:
        f.write(data[:len(data) // 2])
    garbage = str(tmp_path / "garbage.bag")
    with open(garbage, "wb") as f:
        f.write(np.random.default_rng(3).bytes(50000))
    out = str(tmp_path / "report")
    run = subprocess.run([ANALYZE, day1, cut, garbage, day2, "-o", out, "--trajectory", circle],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "skipped %s: unindexed" % cut in run.stderr
    assert "skipped %s: " % garbage in run.stderr
    assert "2 bag(s), 2 skipped" in run.stdout
    md = open(os.path.join(out, "report.md")).read()
    assert "## Bags skipped or cut short" in md and "- %s: unindexed" % cut in md
    ref = bag_report.analyze([day1, day2], str(tmp_path / "ref"), circle, stream=open(os.devnull, "w"))
    assert "| distance travelled | %.2f m |" % ref["distance_m"] in md


def test_every_bag_bad_exits_2_with_the_reason(tmp_path):
    garbage = tmp_path / "g.bag"
    garbage.write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 100)
    run = subprocess.run([ANALYZE, str(garbage), str(tmp_path / "missing.bag"), "-o",
                          str(tmp_path / "r")], capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("analyze_bags: no readable bag: ")
    assert str(garbage) in lines[0] and "missing.bag: no such file" in lines[0]


def test_bad_trajectory_exits_2_naming_it(two_days, tmp_path):
    bad = tmp_path / "t.yaml"
    bad.write_text("trajectory: {name: a}\n")
    run = subprocess.run([ANALYZE, two_days[0], "-o", str(tmp_path / "r"), "--trajectory", str(bad)],
                         capture_output=True, text=True)
    assert run.returncode == 2 and str(bad) in run.stderr and "points is missing" in run.stderr


def test_without_truth_the_numbers_come_from_the_estimate(circle, tmp_path):
    bag = str(tmp_path / "est.bag")
    write_bag(bag, 1.7e9, 0.0, 10.0, truth=False, estimate_offset=0.010, last_layer=True,
              structure=False)
    r = bag_report.analyze([bag], str(tmp_path / "report"), circle, stream=open(os.devnull, "w"))
    assert r["source"].startswith("estimate")
    assert abs(r["tracking_mean_m"] + OFFSET + 0.010) < 2e-4   # the estimate is 10 mm further out
    assert abs(r["powder_kg"] - 0.020) < 1e-3                   # the controller's model
    assert r["taut_fraction"][3] == 0.0
    assert r["dl0_source"].startswith("estimate")
    assert abs(r["dl0_median_slack_m"][3] - SLACK_EXTRA) < 1e-9
    assert r["height_source"] is None
    md = open(str(tmp_path / "report" / "report.md")).read()
    assert "| distance travelled | %.2f m | estimate (/cdpr/state) |" % r["distance_m"] in md
    assert abs(r["distance_m"] - 10.0 * SPEED * (RADIUS + 2 * OFFSET) / (RADIUS + OFFSET)) < 2e-3
    assert "powder model" in md and "truth" not in md


def test_fk_time_from_diagnostics_without_state(circle, tmp_path):
    bag = str(tmp_path / "diag.bag")
    write_bag(bag, 1.7e9, 0.0, 4.0, state=False, diagnostics=True, structure=False)
    r = bag_report.analyze([bag], str(tmp_path / "report"), circle, stream=open(os.devnull, "w"))
    assert r["fk_source"] == "diagnostics" and abs(r["fk_mean_us"] - 28.0) < 1e-9  # 20,40,20,40,20


def test_trajectory_recorded_in_the_bag_is_used(circle, tmp_path):
    bag = str(tmp_path / "p.bag")
    text = open(circle).read()
    write_bag(bag, 1.7e9, 0.0, 3.0, structure=False,
              parameters="trajectory: /elsewhere/circle.yaml\ntrajectory_file_text: %s\n" % json.dumps(text))
    r = bag_report.analyze([bag], str(tmp_path / "report"), None, stream=open(os.devnull, "w"))
    assert "recorded on /cdpr/parameters (/elsewhere/circle.yaml)" in r["trajectory_source"]
    assert r["trajectory_note"] is None and abs(r["tracking_mean_m"] + OFFSET) < 2e-4
    # without it, the default trajectory: not the printed curve, and the report says so
    bag2 = str(tmp_path / "q.bag")
    write_bag(bag2, 1.7e9, 0.0, 3.0, structure=False)
    r = bag_report.analyze([bag2], str(tmp_path / "report2"), None, stream=open(os.devnull, "w"))
    assert r["trajectory_source"].startswith("the default")
    assert "not the trajectory that was printed" in r["trajectory_note"]


def test_closest_point_keeps_its_branch_at_a_crossing():
    t = np.linspace(0.0, 2.0 * math.pi, 64, endpoint=False)
    curve = trajectory.Curve(np.c_[np.sin(t), np.sin(t) * np.cos(t)])
    tracker = bag_report.PathTracker(curve)
    u, xy = curve.sample(4000)
    last = None
    for p in xy[:2100:5]:  # along the curve through the crossing at the origin (twice)
        e, s, unwrapped = tracker.update(p[0] + 1e-4, p[1])
        assert abs(e) < 2e-3
        if last is not None:
            assert 0.0 <= unwrapped - last < 0.02  # never jumps to the other branch
        last = unwrapped
