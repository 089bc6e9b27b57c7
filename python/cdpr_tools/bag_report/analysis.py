"""What the report counts of B and the controller, fed one message at a time in time order:
motion (hours, distance), the distance to the curve and the speed while printing, taut time,
layers, powder, stops and the light barrier. The drum's and the sensors' records are in
sensors.py."""
import math

from .clock import RunClock
from .sensors import SensorRecords
from .stats import Series, Stat
from .tracker import FOLLOW, GLOBAL, RESUME, PathTracker

STATUS_MAX_AGE_S = 0.1  # a B sample further from the last controller status: phase unknown

PHASE_PRINTING = 3
PHASE_BETWEEN_LAYERS = 4
PHASE_FINISHED = 8

GAP_S = 1.0             # samples further apart than this: a break (between bags, a dropout)
MOTION_WINDOW_S = 1.0   # distance and motion time from chords of B over about 1 s
MOTION_MIN_SPEED = 0.005  # m/s over a window: below it B is at rest (lidar fixes step the estimate)
SPEED_WINDOW_S = 1.0    # the speed's variance over 1 s windows, as the main job's summary
SERIES_POINTS = 4000    # bins of a time series in a figure


def _hypot3(a, b):
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


class Analysis:
    """Everything the report needs. Printing is known from the controller's status when the
    bags have it, else from the valve command (open: printing)."""

    def __init__(self, infos, curve, speed_m_s, truth_source, run_span_s, taut_lengths=None):
        self.curve = curve
        self.speed_m_s = speed_m_s
        self.truth = truth_source
        self.source = "truth (/sim/truth)" if truth_source else "estimate (/cdpr/state)"
        self.has_status = any("/cdpr/controller_status" in b.counts for b in infos)
        self.printing_source = ("the controller's status" if self.has_status else
                                "the valve command (/drum/valve/command open)")
        self.clock = RunClock(infos)
        self.bin_s = max(0.01, run_span_s / SERIES_POINTS)
        self.sensors = SensorRecords(self, run_span_s, self.bin_s, taut_lengths)
        self.tracker = PathTracker(curve)
        self._init_motion(run_span_s)
        self._init_status()

    def _init_motion(self, run_span_s):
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
        self.last_unwrapped = None  # None: the next printing sample starts the tracker again
        self.tracking_starts = 0
        self.track_points = Series(max(0.05, run_span_s / 20000.0), 3)

    def _init_status(self):
        self.phase = None
        self.status_stamp = None
        self.status_speed = 0.0
        self.layers_completed = 0
        self.last_layer = 0
        self.layers_requested = 0
        self.curve_length_status = None
        self.stops = {}
        self.last_stop_reason = ""
        self.powder_model_kg = 0.0
        self.last_powder_left = None
        self.valve_open = False
        self.deposited_kg = 0.0  # truth only
        self.last_deposited = None
        self.barrier_interruptions = 0
        self.barrier_state = False
        self.barrier_messages = 0
        self.parameters = None
        self.undecodable = {}  # topic -> messages whose bytes did not deserialize

    @property
    def run_s(self):
        return self.clock.elapsed

    def run_time(self, stamp):
        return self.clock.run_time(stamp)

    # ---- the stream
    def add(self, topic, msg, stamp):
        """One message at its time `stamp` (never older than the previous one)."""
        if self.clock.advance(stamp):
            self._after_break()
        handler = self._handlers.get(topic)
        if handler is not None:
            handler(self, msg, stamp)
        else:
            self.sensors.add(topic, msg, stamp)

    def skip(self, topic, stamp):
        return self.sensors.skip(topic, stamp)

    def finish(self):
        self._close_window()
        self.sensors.finish()

    def _after_break(self):
        """A silence in the recording: what was going on before it is not known to go on."""
        self.barrier_state = False
        self.status_stamp = None

    # ---- B
    def _on_truth(self, msg, stamp):
        self.sensors.last_truth = msg
        if self.last_deposited is not None and msg.deposited_mass_kg >= self.last_deposited:
            self.deposited_kg += msg.deposited_mass_kg - self.last_deposited
        self.last_deposited = msg.deposited_mass_kg
        self.sensors.add_truth_orientation(msg, stamp)
        if self.truth:
            self._on_b(stamp, (msg.b.x, msg.b.y, msg.b.z), [not s for s in msg.slack])

    def _on_state(self, msg, stamp):
        valid = msg.valid and msg.status != 2
        self.sensors.add_state(msg, valid)
        if not self.truth and valid:
            taut = [msg.slack_cable != i for i in range(4)]
            self._on_b(stamp, (msg.b.x, msg.b.y, msg.b.z), taut)

    def printing(self, stamp):
        if self.has_status:
            return self.phase == PHASE_PRINTING and self.status_stamp is not None and \
                abs(stamp - self.status_stamp) <= STATUS_MAX_AGE_S
        return self.valve_open

    def _on_b(self, stamp, b, taut):
        if self.last_stamp is not None and stamp <= self.last_stamp:
            return  # a repeat: each stamp once
        gap = self.last_stamp is None or stamp - self.last_stamp > GAP_S
        dt = 0.0 if gap else stamp - self.last_stamp
        self.last_stamp = stamp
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
        if gap:
            self.last_unwrapped = None
        if self.printing(stamp):
            self._track(stamp, b, dt)
        else:
            self.last_unwrapped = None
        self.last_b = b
        self.last_window_end = (stamp, b)

    def _track(self, stamp, b, dt):
        """The distance to the curve and the speed along it while printing. Where printing
        starts (or goes on after a gap) B is on the curve, wherever it came from: the closest
        point is found there, then followed (at a crossing it keeps its branch)."""
        if self.last_unwrapped is None:
            self.tracking_starts += 1
            search = GLOBAL if self.tracking_starts == 1 else RESUME
        else:
            search = FOLLOW
        error, s, unwrapped = self.tracker.update(b[0], b[1], search)
        stepped = search == FOLLOW and not self.tracker.switched
        ds = unwrapped - self.last_unwrapped if stepped else 0.0
        self.last_unwrapped = unwrapped
        run_t = self.run_time(stamp)
        if self.worst is None or abs(error) > self.worst[0]:
            self.worst = (abs(error), s, b[0], b[1], run_t)
        self.tracking.add(error)
        self.track_points.add(run_t, (b[0], b[1], error))
        at_speed = self.status_speed >= 0.999 * self.speed_m_s if self.has_status else True
        if at_speed and 0.0 < dt < 0.1 and stepped:
            self.printed_ds += ds
            self.printed_dt += dt
            self.win_ds += ds
            self.win_dt += dt
            if self.win_dt >= SPEED_WINDOW_S:
                self.speed_windows.add(self.win_ds / self.win_dt)
                self.win_ds = self.win_dt = 0.0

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

    # ---- the controller and the machine
    def _on_status(self, msg, stamp):
        if self.phase == PHASE_PRINTING and msg.phase in (PHASE_BETWEEN_LAYERS, PHASE_FINISHED):
            self.layers_completed += 1
        self.phase = msg.phase
        self.status_stamp = stamp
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

    def _on_valve(self, msg, stamp):
        self.valve_open = math.isfinite(msg.data) and msg.data > 0.0

    def _on_barrier(self, msg, stamp):
        self.barrier_messages += 1
        if msg.data and not self.barrier_state:
            self.barrier_interruptions += 1
        self.barrier_state = bool(msg.data)

    def _on_parameters(self, msg, stamp):
        self.parameters = msg.data

    _handlers = {"/sim/truth": _on_truth, "/cdpr/state": _on_state,
                 "/cdpr/controller_status": _on_status, "/drum/valve/command": _on_valve,
                 "/safety/light_barrier": _on_barrier, "/cdpr/parameters": _on_parameters}
