"""Bags for the analyze_bags tests, written with the rosbag API and the package's messages:
B on a circle 10 mm outside a circular trajectory at 3 cm/s, with the controller's status,
ground truth, the estimate, slack, IMU, light barrier, diagnostics and structure clouds."""
import json
import math
import os
import subprocess
import sys

import numpy as np

from conftest import ROOT, TOOLS_DIR

BUILD = os.environ.get("CDPR_BUILD_DIR") or os.path.join(ROOT, "build")
sys.path.insert(0, os.path.join(BUILD, "devel", "lib", "python3", "dist-packages"))

import rosbag  # noqa: E402
import rospy  # noqa: E402
from cdpr_printer.msg import CdprState, ControllerStatus, SimTruth, SlackState  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from sensor_msgs.msg import Imu, PointCloud2, PointField  # noqa: E402
from std_msgs.msg import Bool, Float64, String  # noqa: E402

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
              parameters=None, fk_time_us=None):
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
                s.fk_time_us = (10.0 if n % 2 == 0 else 100.0) if fk_time_us is None else fk_time_us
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




def write_circle(path):
    """The circular trajectory B runs around (counter-clockwise from its lowest point)."""
    from cdpr_tools import trajectory

    a = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False) - math.pi / 2.0
    trajectory.dump(path, "test circle", CENTRE + RADIUS * np.c_[np.cos(a), np.sin(a)], speed=0.03,
                    layers=1)
    return path


def messages(path):
    """Every (topic, message, record time) of a bag, in record-time order."""
    with rosbag.Bag(path) as bag:
        return list(bag.read_messages())


def rewrite(path, entries, record_times=None):
    """A bag of the given (topic, message, record time) in this order; record_times, when
    given, replace the record times (one per entry)."""
    with rosbag.Bag(path, "w") as bag:
        for k, (topic, msg, t) in enumerate(entries):
            bag.write(topic, msg, t if record_times is None else stamp(record_times[k]))


def write_path_bag(path, t0, samples, status=True, valve=False):
    """B at the given samples (time from t0 s, (x, y), controller phase, set speed m/s), at
    100 Hz: ground truth, and the controller's status and/or the valve command (open while
    printing, published when it changes)."""
    with rosbag.Bag(path, "w") as bag:
        opened = None
        for local, (x, y), phase, speed in samples:
            t = stamp(t0 + local)
            m = SimTruth()
            m.header.stamp = t
            m.b.x, m.b.y, m.b.z = x, y, Z
            m.drum_orientation.w = 1.0
            m.slack = [False] * 4
            m.load_mass_kg = MASS
            m.free_length_m = [4.0] * 4
            bag.write("/sim/truth", m, t)
            if status:
                s = ControllerStatus()
                s.header.stamp = t
                s.phase, s.layer, s.layers = phase, 1, 1
                s.speed_m_s = speed
                s.powder_kg = 40.0
                bag.write("/cdpr/controller_status", s, t)
            printing = phase == ControllerStatus.PHASE_PRINTING
            if valve and printing != opened:
                bag.write("/drum/valve/command", Float64(data=1.0 if printing else 0.0), t)
                opened = printing
