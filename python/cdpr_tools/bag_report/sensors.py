"""The report's records of the drum and the sensors, fed by the Analysis: drum yaw and tilt,
γ_t and γ_m per cable with dL0, the FK times, and the structure's height map."""
import math

import numpy as np

from .height_map import cloud_xyz, grid_max
from .stats import LogHistogram, Series

THROTTLED = ("/drum/imu", "/cdpr/slack")  # only for figures: a few messages per bin


def quaternion_yaw_tilt(q):
    """Drum yaw (the drum x axis projected on the floor) and tilt (its axis from vertical)."""
    w, x, y, z = q.w, q.x, q.y, q.z
    norm = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    xx, xy_ = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z)
    zz = 1 - 2 * (x * x + y * y)
    return math.atan2(xy_, xx), math.acos(max(-1.0, min(1.0, zz)))


class SensorRecords:
    def __init__(self, analysis, run_span_s, bin_s, taut_lengths):
        self.analysis = analysis  # its run clock and B
        self.bin_s = bin_s
        self.taut_lengths = taut_lengths
        self.throttle = {}
        self.yaw_tilt = Series(bin_s, 2)
        self.yaw_tilt_estimate = Series(bin_s, 2)
        self.last_state_yaw = None
        self.last_truth = None
        self.gamma = Series(bin_s, 8)
        self.gamma_vs_dl0 = []  # (cable, dL0, gamma_t - gamma_m, 1 when the slack cable)
        self.scatter_bin_s = max(0.1, run_span_s / 5000.0)
        self.last_scatter_t = -1e30
        self.dl0_source = None
        self.slack_messages = 0
        self.fk = LogHistogram()
        self.fk_unmeasured = 0  # states whose fk_time_us is 0 (not measured)
        self.fk_certified = 0
        self.fk_states = 0
        self.fk_diag = LogHistogram()
        self.height_cells = {}
        self.height_source = None
        self.structure_raw = None
        self.structure_points = 0
        self.fictive_cells = {}

    def run_time(self, stamp):
        return self.analysis.run_time(stamp)

    def skip(self, topic, stamp):
        """True for a message of a 100 Hz figure-only topic not needed: a few per figure bin."""
        if topic not in THROTTLED:
            return False
        run_t = self.run_time(stamp)
        if run_t - self.throttle.get(topic, -1e30) < self.bin_s / 4.0:
            return True
        self.throttle[topic] = run_t
        return False

    def add(self, topic, msg, stamp):
        handler = self._handlers.get(topic)
        if handler is not None:
            handler(self, msg, stamp)

    def finish(self):
        if self.taut_lengths is not None:
            self.taut_lengths.flush()
        self.finish_structure()

    # ---- fed by the Analysis
    def add_truth_orientation(self, msg, stamp):
        self.yaw_tilt.add(self.run_time(stamp), quaternion_yaw_tilt(msg.drum_orientation))

    def add_state(self, msg, valid):
        self.fk_states += 1
        self.fk_certified += 1 if msg.fk_certified else 0
        if msg.fk_time_us > 0.0:
            self.fk.add(msg.fk_time_us)
        else:
            self.fk_unmeasured += 1
        if valid:
            self.last_state_yaw = msg.yaw_rad

    # ---- slack: γ per cable, γ_t − γ_m against dL0
    def _on_slack(self, msg, stamp):
        self.slack_messages += 1
        run_t = self.run_time(stamp)
        self.gamma.add(run_t, tuple(msg.gamma_t_rad) + tuple(msg.gamma_m_rad))
        if run_t - self.last_scatter_t < self.scatter_bin_s:
            return
        self.last_scatter_t = run_t
        errors = [msg.gamma_t_rad[i] - msg.gamma_m_rad[i] for i in range(4)]
        ok = list(msg.sensor_ok)
        truth = self.last_truth
        if self.taut_lengths is not None and truth is not None and \
                abs(truth.header.stamp.to_sec() - stamp) < 0.05:
            slack = truth.slack_cable
            self.taut_lengths.queue((truth.b.x, truth.b.y, truth.b.z), truth.load_mass_kg,
                                    truth.free_length_m, slack,
                                    lambda extra: self._add_scatter(extra, errors, ok, slack))
            self.dl0_source = "truth (/sim/truth L0 against the IK of the taut cable at true B)"
        elif self.taut_lengths is None or truth is None:
            k = msg.slack_cable
            self._add_scatter([msg.slack_extra_length_m if i == k else float("nan") for i in range(4)],
                              errors, ok, k)
            self.dl0_source = "estimate (/cdpr/slack dL0 of the slack cable)"

    def _add_scatter(self, extra, errors, ok, slack):
        for i in range(4):
            if ok[i] and math.isfinite(extra[i]) and math.isfinite(errors[i]):
                self.gamma_vs_dl0.append((i, extra[i], errors[i], 1.0 if i == slack else 0.0))

    def dl0_medians(self, slack):
        """Median dL0 of each cable while it was (slack = 1) or was not (0) the slack cable."""
        g = np.asarray(self.gamma_vs_dl0).reshape(-1, 4)
        out = []
        for i in range(4):
            sel = (g[:, 0] == i) & (g[:, 3] == slack)
            out.append(float(np.median(g[sel, 1])) if np.any(sel) else float("nan"))
        return out

    # ---- drum
    def _on_imu(self, msg, stamp):
        a = msg.linear_acceleration
        norm = math.sqrt(a.x * a.x + a.y * a.y + a.z * a.z)
        if not (norm > 1e-6) or self.last_state_yaw is None:
            return
        tilt = math.acos(max(-1.0, min(1.0, a.z / norm)))
        self.yaw_tilt_estimate.add(self.run_time(stamp), (self.last_state_yaw, tilt))

    # ---- FK
    def _on_diagnostics(self, msg, stamp):
        for status in msg.status:
            if "kinematics" not in status.name:
                continue
            for kv in status.values:
                if kv.key == "FK time last (us)":
                    try:
                        value = float(kv.value)
                    except ValueError:
                        continue
                    if value > 0.0:
                        self.fk_diag.add(value)

    # ---- structure
    def add_structure_raw(self, raw):
        """Raw /cdpr/structure: the latest cloud of a layer holds the whole layer; a smaller
        one means a new layer began, so the previous one is final."""
        data = raw[1]
        if self.structure_raw is not None and len(data) < len(self.structure_raw[1]):
            self.finish_structure()
        self.structure_raw = raw

    def finish_structure(self):
        if self.structure_raw is None:
            return
        pytype = self.structure_raw[4]
        msg = pytype()
        msg.deserialize(self.structure_raw[1])
        self.structure_raw = None
        xyz = cloud_xyz(msg)
        if xyz is None or len(xyz) == 0:
            return
        self.structure_points += len(xyz)
        self.height_source = "/cdpr/structure (PointCloud2)"
        grid_max(self.height_cells, xyz)

    def height_map(self):
        """(cells, their source): the structure clouds, else the fictive height under B."""
        if self.height_cells:
            return self.height_cells, self.height_source
        if self.fictive_cells:
            return self.fictive_cells, "/cdpr/fictive_height under B (estimate)"
        return {}, None

    def _on_fictive(self, msg, stamp):
        b = self.analysis.last_b
        if msg.valid and b is not None and math.isfinite(msg.height_m):
            grid_max(self.fictive_cells, np.array([[b[0], b[1], msg.height_m]]))

    _handlers = {"/cdpr/slack": _on_slack, "/drum/imu": _on_imu,
                 "/cdpr/fictive_height": _on_fictive, "/diagnostics": _on_diagnostics}
