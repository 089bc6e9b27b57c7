"""The exhibition report from the printer's bags (tools/analyze_bags): one pass over the bags in
start-time order, streamed message by message, into running statistics, decimated series for
the figures and a height grid; then a Markdown and an HTML page with the same content.

Each number names its source: ground truth (/sim/truth) when every readable bag has it,
otherwise the estimate (/cdpr/state, the controller's status, the slack detector)."""
import bisect
import html
import json
import math
import os
import subprocess

import numpy as np

from cdpr_tools import trajectory as trajectory_io
from cdpr_tools.progress import Progress

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_TRAJECTORY = os.path.join(ROOT, "config", "trajectories", "default.yaml")
DEFAULT_GEOMETRY = os.path.join(ROOT, "config", "geometry", "reference.yaml")

TOPICS = ("/sim/truth", "/cdpr/state", "/cdpr/controller_status", "/cdpr/slack", "/drum/imu",
          "/safety/light_barrier", "/cdpr/structure", "/cdpr/fictive_height", "/diagnostics",
          "/cdpr/parameters")

THROTTLED = ("/drum/imu", "/cdpr/slack")  # only for figures: a few messages per bin
STATUS_MAX_AGE_S = 0.1  # a B sample further from the last controller status: phase unknown

PHASE_PRINTING = 3
PHASE_BETWEEN_LAYERS = 4
PHASE_FINISHED = 8

GAP_S = 1.0             # samples further apart than this: a break (between bags, a dropout)
MOTION_WINDOW_S = 1.0   # distance and motion time from chords of B over about 1 s
MOTION_MIN_SPEED = 0.005  # m/s over a window: below it B is at rest (lidar fixes step the estimate)
SPEED_WINDOW_S = 1.0    # the speed's variance over 1 s windows, as the main job's summary
TRACK_WINDOW_M = 0.15   # the closest point is searched within this arc length of the last one
SERIES_POINTS = 4000    # bins of a time series in a figure
HEIGHT_CELL_M = 0.02


class ReportError(Exception):
    """Nothing to report (every bag bad, an unreadable trajectory): one line for the operator."""


def _hypot3(a, b):
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


class Stat:
    """Running mean, variance, extremes (Welford)."""

    def __init__(self):
        self.n = 0
        self.mean = 0.0
        self.m2 = 0.0
        self.max_abs = 0.0

    def add(self, value):
        self.n += 1
        delta = value - self.mean
        self.mean += delta / self.n
        self.m2 += delta * (value - self.mean)
        self.max_abs = max(self.max_abs, abs(value))

    @property
    def variance(self):
        return self.m2 / (self.n - 1) if self.n > 1 else 0.0


class LogHistogram:
    """A distribution of positive values in log-spaced bins: quantiles to 2 % without keeping
    the samples (a week of 100 Hz states)."""

    def __init__(self, lo=0.1, hi=1e7, bins=1000):
        self.edges = np.geomspace(lo, hi, bins + 1)
        self.counts = np.zeros(bins + 2, dtype=np.int64)  # under, bins..., over
        self.stat = Stat()
        self.max = 0.0
        self._pending = []

    def add(self, value):
        if math.isfinite(value) and value >= 0.0:
            self._pending.append(value)
            self.stat.add(value)
            self.max = max(self.max, value)
            if len(self._pending) >= 20000:
                self.flush()

    def flush(self):
        if self._pending:
            k = np.searchsorted(self.edges, np.asarray(self._pending), side="right")
            self.counts += np.bincount(k, minlength=len(self.counts))
            self._pending = []

    def quantile(self, q):
        self.flush()
        total = self.counts.sum()
        if total == 0:
            return float("nan")
        k = int(np.searchsorted(np.cumsum(self.counts), q * total))
        k = min(max(k, 1), len(self.edges) - 1)
        return min(self.max, float(math.sqrt(self.edges[k - 1] * self.edges[k])))


class Series:
    """A time series reduced to fixed bins of run time: mean, min and max per bin (channels)."""

    def __init__(self, bin_s, channels=1):
        self.bin_s = bin_s
        self.channels = channels
        self.rows = []  # [t_mean, n, sum..., min..., max...]
        self._key = None
        self._acc = None

    def add(self, run_t, values):
        key = int(run_t // self.bin_s)
        if key != self._key:
            self._close()
            self._key = key
            self._acc = [0.0, 0, [0.0] * self.channels, list(values), list(values)]
        acc = self._acc
        acc[0] += run_t
        acc[1] += 1
        for i, v in enumerate(values):
            acc[2][i] += v
            acc[3][i] = min(acc[3][i], v)
            acc[4][i] = max(acc[4][i], v)

    def _close(self):
        if self._acc is not None and self._acc[1] > 0:
            n = self._acc[1]
            self.rows.append([self._acc[0] / n] + [s / n for s in self._acc[2]] + self._acc[3] +
                             self._acc[4])
        self._acc = None

    def arrays(self):
        """(t, mean, min, max), each channel a column; empty arrays without samples."""
        self._close()
        self._key = None
        if not self.rows:
            empty = np.zeros((0, self.channels))
            return np.zeros(0), empty, empty, empty
        a = np.asarray(self.rows)
        c = self.channels
        return a[:, 0], a[:, 1:1 + c], a[:, 1 + c:1 + 2 * c], a[:, 1 + 2 * c:1 + 3 * c]


class PathTracker:
    """Closest point on the trajectory by following the arc length within +-15 cm of the last
    one (as the controller and the main job's referee do): at a self-intersection it keeps its
    branch. Coarse on a dense polyline of the controller's spline, then Newton on the spline
    itself (its own cubic pieces, evaluated by hand: this runs for every sample of a week)."""

    def __init__(self, curve, spacing_m=0.005):
        count = max(200, int(math.ceil(curve.length() / spacing_m)))
        u, xy = curve.sample(count)
        self.du = curve.period / count
        self.period = curve.period
        self.xy = xy
        seg = np.diff(np.vstack([xy, xy[:1]]), axis=0)
        self.seg = seg
        self.seg_len = np.linalg.norm(seg, axis=1)
        self.s_at = np.concatenate([[0.0], np.cumsum(self.seg_len)[:-1]])
        self.length = float(np.sum(self.seg_len))
        self.n = len(xy)
        self.window = int(math.ceil(TRACK_WINDOW_M / (self.length / self.n))) + 1
        self.knots = curve.knots.tolist()
        c = curve.spline.c  # (4, pieces, 2): highest power first
        self.coef = [[tuple(c[p, i, d] for p in range(4)) for d in range(2)] for i in range(c.shape[1])]
        self.k = None
        self.turns = 0

    def reset(self):
        self.k = None

    def _eval(self, u):
        """C(u), C'(u), C''(u) as (x, y) tuples."""
        i = min(max(bisect.bisect_right(self.knots, u) - 1, 0), len(self.coef) - 1)
        h = u - self.knots[i]
        out = []
        for a, b, c, d in self.coef[i]:
            out.append((((a * h + b) * h + c) * h + d, (3 * a * h + 2 * b) * h + c, 6 * a * h + 2 * b))
        (x, dx, ddx), (y, dy, ddy) = out
        return (x, y), (dx, dy), (ddx, ddy)

    def update(self, x, y):
        """(signed lateral error m, positive to the left of travel; arc length s m; unwrapped s)."""
        p = np.array([x, y])
        if self.k is None:
            idx = np.arange(self.n)
        else:
            idx = np.arange(self.k - self.window, self.k + self.window + 1) % self.n
        a = self.xy[idx]
        d = self.seg[idx]
        w = p[None, :] - a
        t = np.clip(np.sum(w * d, axis=1) / np.maximum(self.seg_len[idx] ** 2, 1e-18), 0.0, 1.0)
        foot = a + t[:, None] * d
        j = int(np.argmin(np.sum((p[None, :] - foot) ** 2, axis=1)))
        k = int(idx[j])
        if self.k is not None:
            step = k - self.k
            if step < -self.n // 2:
                self.turns += 1
            elif step > self.n // 2:
                self.turns -= 1
        self.k = k
        # Newton on the spline parameter, kept within the polyline's neighbouring segments
        u0 = (k + float(t[j])) * self.du
        u = u0
        for _ in range(4):
            c, c1, c2 = self._eval(u % self.period)
            rx, ry = c[0] - x, c[1] - y
            f = rx * c1[0] + ry * c1[1]
            df = c1[0] * c1[0] + c1[1] * c1[1] + rx * c2[0] + ry * c2[1]
            if df <= 0.0:
                break
            u = min(max(u - f / df, u0 - self.du), u0 + self.du)
        c, c1, _ = self._eval(u % self.period)
        rx, ry = x - c[0], y - c[1]
        cross = c1[0] * ry - c1[1] * rx
        error = math.copysign(math.hypot(rx, ry), cross) if cross != 0.0 else 0.0
        fu = u / self.du
        base = math.floor(fu)
        s = self.s_at[base % self.n] + (fu - base) * self.seg_len[base % self.n]
        unwrapped = s + (self.turns + (base // self.n)) * self.length
        return error, s % self.length, unwrapped


def _quaternion_yaw_tilt(q):
    """Drum yaw (the drum x axis projected on the floor) and tilt (its axis from vertical)."""
    w, x, y, z = q.w, q.x, q.y, q.z
    norm = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    xx, xy_ = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z)
    zz = 1 - 2 * (x * x + y * y)
    return math.atan2(xy_, xx), math.acos(max(-1.0, min(1.0, zz)))


def find_kinematics_tool():
    """The package's `cdpr_kinematics` (the cable model of the controller, for the IK of dL0)."""
    candidates = []
    for build in (os.environ.get("CDPR_BUILD_DIR"), os.path.join(ROOT, "build")):
        if build:
            candidates.append(os.path.join(build, "devel", "lib", "cdpr_printer", "cdpr_kinematics"))
    try:
        from catkin.find_in_workspaces import find_in_workspaces
        candidates += find_in_workspaces(["libexec"], project="cdpr_printer", path="cdpr_kinematics")
    except Exception:  # noqa: BLE001 - catkin absent or no workspace: the other candidates
        pass
    for path in candidates:
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    return None


class TautLengths:
    """Unstrained length of each cable if it were taut at B (IK of a triplet holding it), from
    the package's kinematics tool: dL0 = L0 - that length. Requests go in batches (one round
    trip per batch, not per sample); a tool that dies leaves NaN, never an exception."""

    BATCH = 64

    def __init__(self, tool, geometry):
        self.proc = subprocess.Popen([tool, "--config", geometry], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.pending = []
        self.failed = False

    def queue(self, b, mass_kg, free_length, slack_cable, done):
        """done(extra[4]) is called when the batch is answered (at the latest by flush())."""
        self.pending.append(((b[0], b[1], b[2]), mass_kg, tuple(free_length), slack_cable, done))
        if len(self.pending) >= self.BATCH:
            self.flush()

    def flush(self):
        pending, self.pending = self.pending, []
        answers = [{}] * len(pending)
        if pending and not self.failed:
            try:
                self.proc.stdin.write("".join(json.dumps({"op": "ik", "pose": list(p[0]), "mass": p[1]}) + "\n"
                                              for p in pending))
                self.proc.stdin.flush()
                answers = [json.loads(self.proc.stdout.readline() or "{}") for _ in pending]
            except (OSError, ValueError):
                self.failed = True
        for (_, _, free_length, slack_cable, done), answer in zip(pending, answers):
            done(self._extra(answer.get("solutions") or [], free_length, slack_cable))

    @staticmethod
    def _extra(solutions, free_length, slack_cable):
        out = [float("nan")] * 4
        for cable in range(4):
            # The slack cable against any triplet that holds it; a taut one against the triplet
            # without the slack cable (the one the machine is on).
            for sol in solutions:
                taut = sol["taut"]
                if cable in taut and (cable == slack_cable or slack_cable not in taut):
                    out[cable] = free_length[cable] - sol["L0"][taut.index(cable)]
                    break
        return out

    def close(self):
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except Exception:  # noqa: BLE001 - the process may be gone already
            self.proc.kill()


class BagInfo:
    def __init__(self, path, start, end, counts):
        self.path = path
        self.start = start
        self.end = end
        self.counts = counts  # topic -> messages


def inspect_bags(paths):
    """Opens every bag (its index): (readable BagInfo sorted by start time, [(path, why)])."""
    import rosbag

    good, bad = [], []
    for path in paths:
        if not os.path.isfile(path):
            bad.append((path, "no such file"))
            continue
        try:
            # Chunk records only (start, end, counts): the index is read once, in the full pass.
            with rosbag.Bag(path, "r", skip_index=True) as bag:
                info = bag.get_type_and_topic_info()
                counts = {t: v.message_count for t, v in info.topics.items()}
                if sum(counts.values()) == 0:
                    bad.append((path, "no messages"))
                    continue
                if not any(t in counts for t in TOPICS):
                    bad.append((path, "none of the printer's topics (%s)" % ", ".join(sorted(counts)[:4])))
                    continue
                good.append(BagInfo(path, bag.get_start_time(), bag.get_end_time(), counts))
        except Exception as error:  # noqa: BLE001 - rosbag raises many kinds for a bad file
            bad.append((path, _why(error)))
    good.sort(key=lambda b: b.start)
    return good, bad


def _why(error):
    text = str(error).strip().splitlines()
    text = text[0] if text else ""
    name = type(error).__name__
    if name == "ROSBagUnindexedException":
        return "unindexed: truncated or not closed (rosbag reindex may recover it)"
    return "%s: %s" % (name, text) if text else name


class Analysis:
    """Everything the report needs, fed one message at a time."""

    def __init__(self, bags, curve, speed_m_s, truth_source, run_span_s, taut_lengths=None):
        self.bags = bags
        self.curve = curve
        self.speed_m_s = speed_m_s
        self.truth = truth_source
        self.source = "truth (/sim/truth)" if truth_source else "estimate (/cdpr/state)"
        self.tracker = PathTracker(curve)
        bin_s = max(0.01, run_span_s / SERIES_POINTS)
        self.bin_s = bin_s
        self.taut_lengths = taut_lengths
        self.read_problems = []
        # run clock
        self.offset = 0.0
        self.bag_start = 0.0
        self.bag_edges = []
        # source samples
        self.last_stamp = None
        self.last_b = None
        self.window_t0 = None
        self.window_b0 = None
        self.last_window_end = (None, None)
        self.motion_s = 0.0
        self.distance_m = 0.0
        self.samples = 0
        self.taut_counts = [0] * 4
        self.tracking = Stat()
        self.worst = None  # (|e|, s, x, y, run_t)
        self.printed_ds = 0.0
        self.printed_dt = 0.0
        self.win_ds = 0.0
        self.win_dt = 0.0
        self.speed_windows = Stat()
        self.last_unwrapped = None
        self.track_points = Series(max(0.05, run_span_s / 20000.0), 3)
        # controller status
        self.phase = None
        self.status_speed = 0.0
        self.layers_completed = 0
        self.last_layer = 0
        self.layers_requested = 0
        self.curve_length_status = None
        self.stops = {}
        self.last_stop_reason = ""
        self.powder_model_kg = 0.0
        self.last_powder_left = None
        # truth-only
        self.deposited_kg = 0.0
        self.last_deposited = None
        # light barrier
        self.barrier_interruptions = 0
        self.barrier_state = False
        self.barrier_messages = 0
        # drum
        self.yaw_tilt = Series(bin_s, 2)
        self.yaw_tilt_estimate = Series(bin_s, 2)
        self.last_state_yaw = None
        # slack
        self.gamma = Series(bin_s, 8)
        self.gamma_vs_dl0 = []  # (cable, dL0, gamma_t - gamma_m, 1 when the slack cable)
        self.scatter_bin_s = max(0.1, run_span_s / 5000.0)
        self.last_scatter_t = -1e30
        self.dl0_source = None
        self.last_truth = None
        self.slack_messages = 0
        # FK
        self.fk = LogHistogram()
        self.fk_source = None
        self.fk_certified = 0
        self.fk_states = 0
        self.fk_diag = LogHistogram()
        # structure
        self.height_cells = {}
        self.height_source = None
        self.structure_raw = None
        self.structure_points = 0
        self.fictive_cells = {}
        self.parameters = None
        self.state_count = 0
        self.throttle = {}
        self.status_stamp = None

    # ---- run clock: bags back to back, gaps between them removed
    def start_bag(self, info):
        if self.bag_edges:
            self._finish_structure()
        self.bag_start = info.start
        self.bag_edges.append((self.offset, info.path))
        self.last_stamp = None
        self.window_t0 = None
        self.last_window_end = (None, None)
        self.tracker.reset()
        self.last_unwrapped = None
        self.barrier_state = False
        self.status_stamp = None
        self.throttle = {}

    def end_bag(self, info):
        if self.taut_lengths is not None:
            self.taut_lengths.flush()
        self._close_window()
        self._finish_structure()
        self.offset += max(0.0, info.end - info.start)

    def run_time(self, stamp):
        return self.offset + max(0.0, stamp - self.bag_start)

    # ---- dispatch
    def skip(self, topic, bag_t):
        """True for a message of a 100 Hz figure-only topic not needed: a few per figure bin."""
        if topic not in THROTTLED:
            return False
        run_t = self.run_time(bag_t)
        if run_t - self.throttle.get(topic, -1e30) < self.bin_s / 4.0:
            return True
        self.throttle[topic] = run_t
        return False

    def add(self, topic, msg, bag_t):
        handler = self._handlers.get(topic)
        if handler is not None:
            handler(self, msg, bag_t)

    def _on_truth(self, msg, bag_t):
        self.last_truth = msg
        if self.last_deposited is not None and msg.deposited_mass_kg >= self.last_deposited:
            self.deposited_kg += msg.deposited_mass_kg - self.last_deposited
        self.last_deposited = msg.deposited_mass_kg
        yaw, tilt = _quaternion_yaw_tilt(msg.drum_orientation)
        self.yaw_tilt.add(self.run_time(msg.header.stamp.to_sec()), (yaw, tilt))
        if self.truth:
            self._on_b(msg.header.stamp.to_sec(), (msg.b.x, msg.b.y, msg.b.z),
                       [not s for s in msg.slack])

    def _on_state(self, msg, bag_t):
        self.state_count += 1
        self.fk_states += 1
        self.fk_certified += 1 if msg.fk_certified else 0
        self.fk.add(msg.fk_time_us)
        valid = msg.valid and msg.status != 2
        if valid:
            self.last_state_yaw = msg.yaw_rad
        if not self.truth and valid:
            taut = [msg.slack_cable != i for i in range(4)]
            self._on_b(msg.header.stamp.to_sec(), (msg.b.x, msg.b.y, msg.b.z), taut)

    def _on_b(self, stamp, b, taut):
        if self.last_stamp is not None and stamp <= self.last_stamp:
            return  # a repeat or out of order (overlapping bags): each stamp once
        gap = self.last_stamp is None or stamp - self.last_stamp > GAP_S
        dt = 0.0 if gap else stamp - self.last_stamp
        self.last_stamp = stamp
        run_t = self.run_time(stamp)
        self.samples += 1
        for i in range(4):
            self.taut_counts[i] += 1 if taut[i] else 0
        # motion: chords of about 1 s, gaps never counted
        if gap:
            self._close_window()
            self.window_t0, self.window_b0 = stamp, b
        elif stamp - self.window_t0 >= MOTION_WINDOW_S:
            self._close_window(stamp, b)
            self.window_t0, self.window_b0 = stamp, b
        # tracking: the tracker follows B at every sample, judged while printing
        if gap:
            self.tracker.reset()
            self.last_unwrapped = None
        error, s, unwrapped = self.tracker.update(b[0], b[1])
        ds = unwrapped - self.last_unwrapped if self.last_unwrapped is not None else 0.0
        self.last_unwrapped = unwrapped
        printing = self.phase == PHASE_PRINTING and self.status_stamp is not None and \
            abs(stamp - self.status_stamp) <= STATUS_MAX_AGE_S
        if printing:
            if self.worst is None or abs(error) > self.worst[0]:
                self.worst = (abs(error), s, b[0], b[1], run_t)
            self.tracking.add(error)
            self.track_points.add(run_t, (b[0], b[1], error))
            if self.status_speed >= 0.999 * self.speed_m_s and 0.0 < dt < 0.1:
                self.printed_ds += ds
                self.printed_dt += dt
                self.win_ds += ds
                self.win_dt += dt
                if self.win_dt >= SPEED_WINDOW_S:
                    self.speed_windows.add(self.win_ds / self.win_dt)
                    self.win_ds = self.win_dt = 0.0
        self.last_b = b
        self.last_window_end = (stamp, b)

    def _close_window(self, stamp=None, b=None):
        """Counts the chord from the window's start to (stamp, b), default the last sample."""
        if stamp is None:
            stamp, b = self.last_window_end
        if self.window_t0 is None or stamp is None or stamp <= self.window_t0:
            return
        span = stamp - self.window_t0
        chord = _hypot3(b, self.window_b0)
        if chord / span >= MOTION_MIN_SPEED:
            self.motion_s += span
            self.distance_m += chord
        self.window_t0 = None

    def _on_status(self, msg, bag_t):
        if self.phase == PHASE_PRINTING and msg.phase in (PHASE_BETWEEN_LAYERS, PHASE_FINISHED):
            self.layers_completed += 1
        self.phase = msg.phase
        self.status_stamp = msg.header.stamp.to_sec() or bag_t
        self.status_speed = msg.speed_m_s
        self.last_layer = max(self.last_layer, msg.layer)
        self.layers_requested = max(self.layers_requested, msg.layers)
        self.curve_length_status = msg.curve_length_m
        if msg.stop_reason and msg.stop_reason != self.last_stop_reason:
            self.stops[msg.stop_reason] = self.stops.get(msg.stop_reason, 0) + 1
        self.last_stop_reason = msg.stop_reason
        if self.last_powder_left is not None and msg.powder_kg < self.last_powder_left:
            self.powder_model_kg += self.last_powder_left - msg.powder_kg
        self.last_powder_left = msg.powder_kg

    def _on_slack(self, msg, bag_t):
        self.slack_messages += 1
        stamp = msg.header.stamp.to_sec()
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

    def _on_imu(self, msg, bag_t):
        a = msg.linear_acceleration
        norm = math.sqrt(a.x * a.x + a.y * a.y + a.z * a.z)
        if not (norm > 1e-6) or self.last_state_yaw is None:
            return
        tilt = math.acos(max(-1.0, min(1.0, a.z / norm)))
        self.yaw_tilt_estimate.add(self.run_time(msg.header.stamp.to_sec()),
                                   (self.last_state_yaw, tilt))

    def _on_barrier(self, msg, bag_t):
        self.barrier_messages += 1
        if msg.data and not self.barrier_state:
            self.barrier_interruptions += 1
        self.barrier_state = bool(msg.data)

    def _on_structure_raw(self, raw):
        """Raw /cdpr/structure: the latest cloud of a layer holds the whole layer; a smaller
        one means a new layer began, so the previous one is final."""
        data = raw[1]
        if self.structure_raw is not None and len(data) < len(self.structure_raw[1]):
            self._finish_structure()
        self.structure_raw = raw

    def _finish_structure(self):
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
        _grid_max(self.height_cells, xyz)

    def _on_fictive(self, msg, bag_t):
        if msg.valid and self.last_b is not None and math.isfinite(msg.height_m):
            _grid_max(self.fictive_cells, np.array([[self.last_b[0], self.last_b[1], msg.height_m]]))

    def _on_diagnostics(self, msg, bag_t):
        for status in msg.status:
            if "kinematics" not in status.name:
                continue
            for kv in status.values:
                if kv.key == "FK time last (us)":
                    try:
                        self.fk_diag.add(float(kv.value))
                    except ValueError:
                        pass

    def _on_parameters(self, msg, bag_t):
        self.parameters = msg.data

    _handlers = {"/sim/truth": _on_truth, "/cdpr/state": _on_state,
                 "/cdpr/controller_status": _on_status, "/cdpr/slack": _on_slack,
                 "/drum/imu": _on_imu, "/safety/light_barrier": _on_barrier,
                 "/cdpr/fictive_height": _on_fictive, "/diagnostics": _on_diagnostics,
                 "/cdpr/parameters": _on_parameters}


def cloud_xyz(msg):
    """x, y, z of a PointCloud2 (float32 fields) as an N x 3 array; None without them."""
    fields = {f.name: f for f in msg.fields}
    if not all(k in fields and fields[k].datatype == 7 for k in "xyz"):
        return None
    n = msg.width * msg.height
    if n == 0:
        return np.zeros((0, 3))
    dtype = np.dtype({"names": ["x", "y", "z"], "formats": ["<f4" if not msg.is_bigendian else ">f4"] * 3,
                      "offsets": [fields[k].offset for k in "xyz"], "itemsize": msg.point_step})
    points = np.frombuffer(bytes(msg.data[:n * msg.point_step]), dtype=dtype, count=n)
    xyz = np.c_[points["x"], points["y"], points["z"]].astype(float)
    return xyz[np.all(np.isfinite(xyz), axis=1)]


def _grid_max(cells, xyz):
    """Each cell's median z in this cloud (the surface without the noise's upper tail); a cell
    keeps the highest of its values over the clouds (the layers)."""
    ij = np.floor(xyz[:, :2] / HEIGHT_CELL_M).astype(np.int64)
    order = np.lexsort((xyz[:, 2], ij[:, 1], ij[:, 0]))
    ij, z = ij[order], xyz[order, 2]
    first = np.ones(len(z), dtype=bool)
    first[1:] = np.any(ij[1:] != ij[:-1], axis=1)
    starts = np.flatnonzero(first)
    counts = np.diff(np.r_[starts, len(z)])
    middle = starts + (counts - 1) // 2
    medians = 0.5 * (z[middle] + z[starts + counts // 2])
    for (i, j), value in zip(ij[starts].tolist(), medians.tolist()):
        if value > cells.get((i, j), -math.inf):
            cells[(i, j)] = value


def parameters_trajectory(text):
    """The trajectory recorded on /cdpr/parameters (YAML of the controller's parameters and the
    trajectory file's own text), or None."""
    import yaml

    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    if isinstance(document, dict) and isinstance(document.get("trajectory_file_text"), str) and \
            document["trajectory_file_text"].strip():
        return document["trajectory_file_text"], document.get("trajectory", "(recorded)")
    return None


def analyze(paths, out_dir, trajectory_path=None, geometry=DEFAULT_GEOMETRY, stream=None,
            use_kinematics=True):
    """Reads the bags, writes out_dir/report.md, report.html and the figures. Returns a dict of
    the report's numbers. ReportError when nothing can be reported."""
    import rosbag

    good, bad = inspect_bags(paths)
    if not good:
        raise ReportError("no readable bag: " + "; ".join("%s: %s" % b for b in bad))
    truth = all("/sim/truth" in b.counts for b in good)
    span = sum(max(0.0, b.end - b.start) for b in good)
    if trajectory_path:
        chosen = (_load_trajectory(trajectory_path), "--trajectory %s" % trajectory_path)
    else:
        chosen = None  # from the first bag's /cdpr/parameters, once it is open

    taut = None
    tool = find_kinematics_tool() if (use_kinematics and truth) else None
    if tool:
        taut = TautLengths(tool, geometry)
    analysis = None
    read_bags = []
    wanted = list(TOPICS)
    total = sum(sum(b.counts.get(t, 0) for t in wanted) for b in good)
    bar = Progress(total, "reading bags", stream=stream)
    try:
        for info in good:
            try:
                bag = rosbag.Bag(info.path, "r")  # reads the index: the first full check
            except Exception as error:  # noqa: BLE001 - rosbag raises many kinds for a bad file
                bad.append((info.path, _why(error)))
                bar.update(sum(info.counts.get(t, 0) for t in wanted))
                continue
            with bag:
                if chosen is None:
                    chosen = _recorded_or_default_trajectory(bag, out_dir)
                if analysis is None:
                    analysis = Analysis(good, chosen[0]["curve"], float(chosen[0]["speed"]), truth,
                                        span, taut)
                read_bags.append(info)
                analysis.start_bag(info)
                read = 0
                try:
                    for topic, raw, t in bag.read_messages(topics=wanted, raw=True):
                        read += 1
                        if read % 2000 == 0:
                            bar.update(2000)
                        if topic == "/cdpr/structure":
                            analysis._on_structure_raw(raw)
                            continue
                        if analysis.skip(topic, t.to_sec()):
                            continue
                        msg = raw[4]()
                        msg.deserialize(raw[1])
                        analysis.add(topic, msg, t.to_sec())
                except Exception as error:  # noqa: BLE001 - a bad chunk: keep what was read
                    analysis.read_problems.append(
                        (info.path, "read stopped after %d messages: %s" % (read, _why(error))))
                bar.update(read % 2000)
                analysis.end_bag(info)
    finally:
        bar.close()
        if taut is not None:
            taut.close()
    if analysis is None:
        raise ReportError("no readable bag: " + "; ".join("%s: %s" % b for b in bad))
    traj, trajectory_source = chosen
    curve = traj["curve"]
    trajectory_note = None
    if analysis.curve_length_status and abs(analysis.curve_length_status - curve.length()) > 0.01:
        trajectory_note = ("the controller reported a curve of %.3f m, the trajectory used here is "
                           "%.3f m long: not the trajectory that was printed" %
                           (analysis.curve_length_status, curve.length()))
    return write_report(analysis, read_bags, bad, traj, trajectory_source, trajectory_note, out_dir)


def _recorded_or_default_trajectory(bag, out_dir):
    """(trajectory, its source): the one recorded on /cdpr/parameters, else the default."""
    try:
        for _, msg, _ in bag.read_messages(topics=["/cdpr/parameters"]):
            recorded = parameters_trajectory(msg.data)
            if recorded:
                text, name = recorded
                path = os.path.join(out_dir, "recorded_trajectory.yaml")
                os.makedirs(out_dir, exist_ok=True)
                with open(path, "w") as f:
                    f.write(text)
                return (_load_trajectory(path),
                        "the controller's parameters recorded on /cdpr/parameters (%s)" % name)
            break
    except ReportError:
        raise
    except Exception:  # noqa: BLE001 - a bad chunk: reported by the full read
        pass
    return (_load_trajectory(DEFAULT_TRAJECTORY),
            "the default (%s): no --trajectory, no recorded parameters" %
            os.path.relpath(DEFAULT_TRAJECTORY, ROOT))


def _load_trajectory(path):
    try:
        return trajectory_io.load(path)
    except trajectory_io.TrajectoryError as error:
        raise ReportError("trajectory %s" % error)


# ---------------------------------------------------------------- the report

def _fmt(value, spec, unit=""):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return (spec % value) + unit


def write_report(a, good, bad, traj, trajectory_source, trajectory_note, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    src = a.source
    doc = []  # (kind, ...) rendered to Markdown and to HTML
    first, last = good[0].start, good[-1].end
    doc.append(("h1", "Exhibition report: \"%s\"" % traj["name"]))
    recorded = "%.2f h" % (a.offset / 3600.0) if a.offset >= 3600.0 else "%.1f min" % (a.offset / 60.0)
    doc.append(("p", "%d bag(s), %s recorded between %s and %s (gaps between bags are not "
                     "counted). Numbers from %s unless the line says otherwise." %
                (len(good), recorded, _date(first), _date(last), src)))
    doc.append(("p", "Trajectory: %s, %.2f m, %.1f cm/s." %
                (trajectory_source, a.curve.length(), 100.0 * a.speed_m_s)))
    if trajectory_note:
        doc.append(("p", "**Warning**: " + trajectory_note + "."))
    problems = [(p, why) for p, why in bad] + a.read_problems
    if problems:
        doc.append(("h2", "Bags skipped or cut short"))
        doc.append(("ul", ["%s: %s" % (p, why) for p, why in problems]))

    speed_mean = a.printed_ds / a.printed_dt if a.printed_dt > 0 else float("nan")
    speed_dev = 100.0 * (speed_mean - a.speed_m_s) / a.speed_m_s if a.printed_dt > 0 else float("nan")
    status_src = "controller status (/cdpr/controller_status)"
    has_status = a.phase is not None
    rows = [
        ("hours of motion", _fmt(a.motion_s / 3600.0, "%.3f", " h") +
         " (%s)" % _fmt(a.motion_s, "%.0f", " s"), src),
        ("distance travelled", _fmt(a.distance_m, "%.2f", " m"), src),
        ("layers", ("%d completed (last layer %d of %d)" %
                    (a.layers_completed, a.last_layer, a.layers_requested)) if has_status else "n/a",
         status_src),
    ]
    if a.truth:
        rows.append(("powder deposited", _fmt(a.deposited_kg, "%.3f", " kg"), "truth (/sim/truth)"))
        if has_status:
            rows.append(("powder deposited (controller's powder model)",
                         _fmt(a.powder_model_kg, "%.3f", " kg"), status_src))
    else:
        rows.append(("powder deposited", _fmt(a.powder_model_kg, "%.3f", " kg") if has_status else "n/a",
                     "estimate: the controller's powder model (%s)" % status_src))
    lb_stops = a.stops.get("light barrier", 0)
    rows.append(("light-barrier stops", "%d" % lb_stops if has_status else "n/a", status_src))
    rows.append(("light-barrier interruptions",
                 "%d" % a.barrier_interruptions if a.barrier_messages else "n/a",
                 "/safety/light_barrier"))
    other = ", ".join("%s x%d" % kv for kv in sorted(a.stops.items()) if kv[0] != "light barrier")
    rows.append(("other stops", other or "none", status_src))
    t = a.tracking
    if t.n:
        rows.append(("distance B-curve, mean", "%.2f mm (signed, + left of travel)" % (1e3 * t.mean), src))
        rows.append(("distance B-curve, variance", "%.3f mm² (std %.2f mm)" %
                     (1e6 * t.variance, 1e3 * math.sqrt(t.variance)), src))
        rows.append(("distance B-curve, max", "%.2f mm at s = %.2f m (%.3f, %.3f), %.1f min into the run" %
                     (1e3 * a.worst[0], a.worst[1], a.worst[2], a.worst[3], a.worst[4] / 60.0), src))
    else:
        rows.append(("distance B-curve", "n/a (no sample while printing)", src))
    rows.append(("speed along the curve, mean", _fmt(100.0 * speed_mean, "%.3f", " cm/s") +
                 (" (%+.2f %% of %.1f cm/s)" % (speed_dev, 100 * a.speed_m_s) if a.printed_dt else ""), src))
    rows.append(("speed along the curve, variance",
                 ("%.4g (mm/s)² over 1 s windows (std %.3f mm/s, %d windows)" %
                  (1e6 * a.speed_windows.variance, 1e3 * math.sqrt(a.speed_windows.variance),
                   a.speed_windows.n)) if a.speed_windows.n else "n/a", src))
    taut_src = "truth (/sim/truth slack flags)" if a.truth else "estimate (/cdpr/state slack cable)"
    rows.append(("taut time per cable", ", ".join(
        "%d: %.1f %%" % (i, 100.0 * c / a.samples) for i, c in enumerate(a.taut_counts))
        if a.samples else "n/a", taut_src))
    a.fk.flush()
    if a.fk.stat.n:
        fk = a.fk
        rows.append(("FK time", "%.1f µs mean, p50 %.1f, p90 %.1f, p99 %.1f, max %.1f µs; %.2f %% certified (%d states)" %
                     (fk.stat.mean, fk.quantile(0.5), fk.quantile(0.9), fk.quantile(0.99), fk.max,
                      100.0 * a.fk_certified / a.fk_states, a.fk_states),
                     "/cdpr/state fk_time_us"))
    elif a.fk_diag.stat.n:
        fk = a.fk_diag
        rows.append(("FK time", "%.1f µs mean, p50 %.1f, p99 %.1f, max %.1f µs (%d diagnostics samples)" %
                     (fk.stat.mean, fk.quantile(0.5), fk.quantile(0.99), fk.max, fk.stat.n),
                     "/diagnostics (kinematics: FK time last)"))
    else:
        rows.append(("FK time", "n/a", "no /cdpr/state, no kinematics diagnostics"))
    doc.append(("h2", "Numbers"))
    doc.append(("table", ("quantity", "value", "source"), rows))

    figures = make_figures(a, out_dir)
    doc.append(("h2", "Figures"))
    for name, caption in figures:
        doc.append(("img", name, caption))
    doc.append(("h2", "Bags"))
    doc.append(("table", ("bag", "start", "duration", "messages"),
                [(os.path.basename(b.path), _date(b.start), "%.1f s" % (b.end - b.start),
                  "%d" % sum(b.counts.values())) for b in good]))

    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write(render_markdown(doc))
    with open(os.path.join(out_dir, "report.html"), "w") as f:
        f.write(render_html(doc, traj["name"]))
    return {
        "source": src, "bags": [b.path for b in good], "skipped": problems,
        "motion_s": a.motion_s, "distance_m": a.distance_m, "layers": a.layers_completed,
        "powder_kg": a.deposited_kg if a.truth else a.powder_model_kg,
        "powder_model_kg": a.powder_model_kg,
        "light_barrier_stops": lb_stops, "barrier_interruptions": a.barrier_interruptions,
        "stops": dict(a.stops),
        "tracking_mean_m": t.mean, "tracking_var_m2": t.variance,
        "tracking_max_m": a.worst[0] if a.worst else float("nan"),
        "tracking_max_at_s_m": a.worst[1] if a.worst else float("nan"),
        "tracking_samples": t.n,
        "speed_mean_m_s": speed_mean, "speed_var": a.speed_windows.variance,
        "taut_fraction": [c / a.samples if a.samples else float("nan") for c in a.taut_counts],
        "fk_mean_us": a.fk.stat.mean if a.fk.stat.n else a.fk_diag.stat.mean,
        "fk_source": "state" if a.fk.stat.n else ("diagnostics" if a.fk_diag.stat.n else None),
        "run_s": a.offset, "figures": [f for f, _ in figures], "height_source": a.height_source,
        "dl0_source": a.dl0_source,
        "dl0_median_slack_m": _dl0_medians(a.gamma_vs_dl0, 1.0),
        "dl0_median_taut_m": _dl0_medians(a.gamma_vs_dl0, 0.0),
        "height_max": _height_max(a), "trajectory_source": trajectory_source,
        "trajectory_note": trajectory_note,
    }


def _dl0_medians(points, slack):
    """Median dL0 of each cable while it was (slack = 1) or was not (0) the slack cable."""
    g = np.asarray(points).reshape(-1, 4)
    out = []
    for i in range(4):
        sel = (g[:, 0] == i) & (g[:, 3] == slack)
        out.append(float(np.median(g[sel, 1])) if np.any(sel) else float("nan"))
    return out


def _height_max(a):
    """(z, x, y) of the highest cell of the height map (cell centre), None without one."""
    cells = a.height_cells or a.fictive_cells
    if not cells:
        return None
    (i, j), z = max(cells.items(), key=lambda kv: kv[1])
    return (z, (i + 0.5) * HEIGHT_CELL_M, (j + 0.5) * HEIGHT_CELL_M)


def _date(stamp):
    import datetime

    return datetime.datetime.fromtimestamp(stamp, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def render_markdown(doc):
    out = []
    for item in doc:
        kind = item[0]
        if kind == "h1":
            out.append("# " + item[1])
        elif kind == "h2":
            out.append("## " + item[1])
        elif kind == "p":
            out.append(item[1])
        elif kind == "ul":
            out.append("\n".join("- " + line for line in item[1]))
        elif kind == "table":
            header, rows = item[1], item[2]
            lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
            out.append("\n".join(lines))
        elif kind == "img":
            out.append("![%s](%s)\n\n*%s*" % (item[2], item[1], item[2]))
    return "\n\n".join(out) + "\n"


def _inline_html(text):
    escaped = html.escape(text)
    parts = escaped.split("**")
    return "".join(("<strong>%s</strong>" % p) if i % 2 else p for i, p in enumerate(parts))


def render_html(doc, title):
    out = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\"><title>%s</title>" % html.escape(title),
           "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
           "table{border-collapse:collapse}td,th{border:1px solid #aaa;padding:3px 8px;text-align:left}"
           "img{max-width:100%}</style></head><body>"]
    for item in doc:
        kind = item[0]
        if kind in ("h1", "h2"):
            out.append("<%s>%s</%s>" % (kind, _inline_html(item[1]), kind))
        elif kind == "p":
            out.append("<p>%s</p>" % _inline_html(item[1]))
        elif kind == "ul":
            out.append("<ul>%s</ul>" % "".join("<li>%s</li>" % _inline_html(line) for line in item[1]))
        elif kind == "table":
            header, rows = item[1], item[2]
            out.append("<table><tr>%s</tr>%s</table>" % (
                "".join("<th>%s</th>" % html.escape(h) for h in header),
                "".join("<tr>%s</tr>" % "".join("<td>%s</td>" % _inline_html(c) for c in row)
                        for row in rows)))
        elif kind == "img":
            out.append("<figure><img src=\"%s\" alt=\"%s\"><figcaption>%s</figcaption></figure>" %
                       (html.escape(item[1]), html.escape(item[2]), html.escape(item[2])))
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------- figures

def _time_axis(t_s):
    return (t_s / 3600.0, "run time (h, gaps between bags removed)") if t_s.size and t_s[-1] > 7200 \
        else (t_s / 60.0, "run time (min, gaps between bags removed)")


def _bag_lines(ax, a, scale):
    for offset, _ in a.bag_edges[1:]:
        ax.axvline(offset / scale, color="0.6", lw=0.8, ls=":")


def make_figures(a, out_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figures = []

    def save(fig, name, caption):
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, name), dpi=100)
        plt.close(fig)
        figures.append((name, caption))

    # drum yaw and tilt
    t, mean, lo, hi = a.yaw_tilt.arrays() if a.truth else a.yaw_tilt_estimate.arrays()
    te, me, _, _ = a.yaw_tilt_estimate.arrays() if a.truth else (np.zeros(0),) * 4
    if t.size:
        x, label = _time_axis(t)
        scale = 3600.0 if "h," in label else 60.0
        fig, axes = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
        for k, (ax, name) in enumerate(zip(axes, ("yaw (deg)", "tilt (deg)"))):
            ax.fill_between(x, np.degrees(lo[:, k]), np.degrees(hi[:, k]), color="C0", alpha=0.3, lw=0)
            ax.plot(x, np.degrees(mean[:, k]), color="C0", lw=0.8,
                    label="truth" if a.truth else ("estimate (state yaw)" if k == 0 else "estimate (IMU)"))
            if te.size:
                ax.plot(te / scale, np.degrees(me[:, k]), color="C1", lw=0.6,
                        label="estimate (state yaw)" if k == 0 else "estimate (IMU)")
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
            _bag_lines(ax, a, scale)
            ax.legend(loc="upper right", fontsize=8)
        axes[-1].set_xlabel(label)
        save(fig, "drum_yaw_tilt.png", "Drum yaw and tilt against time (%s; band: min-max of each bin)" %
             ("truth, estimate overlaid" if a.truth else "estimate"))

    # gamma_t and gamma_m per cable
    t, mean, _, _ = a.gamma.arrays()
    if t.size:
        x, label = _time_axis(t)
        scale = 3600.0 if "h," in label else 60.0
        fig, axes = plt.subplots(4, 1, figsize=(10, 8), sharex=True)
        for i, ax in enumerate(axes):
            ax.plot(x, np.degrees(mean[:, i]), lw=0.8, label="γ_t (model, taut)")
            ax.plot(x, np.degrees(mean[:, 4 + i]), lw=0.8, label="γ_m (accelerometer)")
            ax.set_ylabel("cable %d (deg)" % i)
            ax.grid(alpha=0.3)
            _bag_lines(ax, a, scale)
        axes[0].legend(loc="upper right", fontsize=8)
        axes[-1].set_xlabel(label)
        save(fig, "gamma_per_cable.png", "γ_t and γ_m against time per cable (slack detector, /cdpr/slack)")

    # gamma error against dL0
    if a.gamma_vs_dl0:
        g = np.asarray(a.gamma_vs_dl0)
        fig, ax = plt.subplots(figsize=(7, 5))
        for i in range(4):
            sel = g[:, 0] == i
            if np.any(sel):
                ax.scatter(1e3 * g[sel, 1], np.degrees(g[sel, 2]), s=4, label="cable %d" % i)
        # A few samples far out (the IK's other branch at a stop) would squash the plot.
        lo, hi = np.percentile(1e3 * g[:, 1], [0.5, 99.5])
        pad = 0.1 * max(hi - lo, 1.0)
        outside = int(np.sum((1e3 * g[:, 1] < lo - pad) | (1e3 * g[:, 1] > hi + pad)))
        ax.set_xlim(lo - pad, hi + pad)
        if outside:
            ax.text(0.98, 0.02, "%d of %d samples outside the axis" % (outside, len(g)),
                    transform=ax.transAxes, ha="right", va="bottom", fontsize=8)
        ax.set_xlabel("dL0: extra unstrained length (mm)")
        ax.set_ylabel("γ_t − γ_m (deg)")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
        save(fig, "gamma_error_vs_dl0.png", "γ_t − γ_m against dL0; dL0 from %s" % a.dl0_source)

    # tracking error along the path
    t, mean, _, _ = a.track_points.arrays()
    if t.size:
        fig, ax = plt.subplots(figsize=(8, 7))
        _, curve = a.curve.sample(3000)
        ax.plot(np.r_[curve[:, 0], curve[:1, 0]], np.r_[curve[:, 1], curve[:1, 1]], color="0.7", lw=3,
                zorder=1, label="trajectory")
        err = 1e3 * mean[:, 2]
        lim = max(1e-3, float(np.max(np.abs(err))))
        sc = ax.scatter(mean[:, 0], mean[:, 1], c=err, cmap="coolwarm", vmin=-lim, vmax=lim, s=4, zorder=2)
        if a.worst:
            ax.plot(a.worst[2], a.worst[3], "kx", ms=10, label="max |error|")
        fig.colorbar(sc, ax=ax, label="distance B-curve (mm, + left of travel)")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="upper right", fontsize=8)
        save(fig, "tracking_error_map.png", "Tracking error along the path while printing, B from %s" % a.source)

    # structure height map
    cells = a.height_cells
    source = a.height_source
    if not cells and a.fictive_cells:
        cells = a.fictive_cells
        source = "/cdpr/fictive_height under B (estimate)"
        a.height_source = source
    if cells:
        ij = np.array(list(cells.keys()))
        z = np.array(list(cells.values()))
        i0, j0 = ij.min(axis=0)
        grid = np.full(tuple(ij.max(axis=0) - ij.min(axis=0) + 1), np.nan)
        grid[ij[:, 0] - i0, ij[:, 1] - j0] = z
        fig, ax = plt.subplots(figsize=(8, 7))
        extent = [i0 * HEIGHT_CELL_M, (i0 + grid.shape[0]) * HEIGHT_CELL_M,
                  j0 * HEIGHT_CELL_M, (j0 + grid.shape[1]) * HEIGHT_CELL_M]
        ax.set_facecolor("0.85")  # cells without a point
        im = ax.imshow(1e3 * grid.T, origin="lower", extent=extent, cmap="viridis")
        _, curve = a.curve.sample(3000)
        ax.plot(np.r_[curve[:, 0], curve[:1, 0]], np.r_[curve[:, 1], curve[:1, 1]], color="k",
                lw=0.6, alpha=0.6, label="trajectory")
        ax.legend(loc="upper right", fontsize=8)
        fig.colorbar(im, ax=ax, label="height (mm)")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        save(fig, "structure_height_map.png", "Structure height map: median height per %.0f cm cell, the highest over the layers, from %s" %
             (100 * HEIGHT_CELL_M, source))

    # FK time distribution
    fk = a.fk if a.fk.stat.n else a.fk_diag
    fk.flush()
    if fk.stat.n:
        counts = fk.counts[1:-1]
        nz = np.nonzero(counts)[0]
        lo_k, hi_k = nz[0], nz[-1] + 1
        fig, ax = plt.subplots(figsize=(7, 4))
        edges = fk.edges[lo_k:hi_k + 1]
        ax.stairs(counts[lo_k:hi_k], edges, fill=True)
        ax.set_xscale("log")
        ax.set_xlabel("FK time (µs)")
        ax.set_ylabel("states")
        ax.grid(alpha=0.3)
        save(fig, "fk_time.png", "FK time distribution (%s)" %
             ("/cdpr/state fk_time_us" if a.fk.stat.n else "kinematics diagnostics"))
    return figures
