"""Progress, expected end and powder of the print, from the controller's status and the plan:
printing runs at the trajectory's speed, each layer after the first waits the supervisor's
between-layers hold, the drum loses powder_flow_kg_s while printing and asks for a refill
below refill_below_kg. Times are machine seconds; ClockRate turns them into wall seconds (the
simulator runs faster than the wall clock, the machine at 1)."""
import collections

from . import words


class ClockRate:
    """Machine seconds per wall second, from (machine, wall) pairs over the last `window_s`."""

    def __init__(self, window_s=10.0):
        self.window_s = window_s
        self.samples = collections.deque()

    def add(self, machine_s, wall_s):
        if self.samples and machine_s < self.samples[-1][0]:
            self.samples.clear()  # the clock went back (a new simulation): start again
        self.samples.append((machine_s, wall_s))
        while len(self.samples) > 2 and wall_s - self.samples[0][1] > self.window_s:
            self.samples.popleft()

    def rate(self):
        if len(self.samples) < 2:
            return 1.0
        (m0, w0), (m1, w1) = self.samples[0], self.samples[-1]
        if w1 - w0 < 1.0 or m1 <= m0:
            return 1.0
        return min(100.0, max(0.01, (m1 - m0) / (w1 - w0)))

    def machine_now(self, wall_now_s):
        """The machine clock now, extrapolated from the latest sample."""
        if not self.samples:
            return None
        m, w = self.samples[-1]
        return m + (wall_now_s - w) * self.rate()


def _layer_left_m(status):
    """Printing distance left on the current layer (m)."""
    length = status["curve_length_m"]
    if status["phase"] == words.BETWEEN_LAYERS:
        return 0.0
    if status["layer"] <= 0 or status["phase"] in (words.WAITING_FOR_POSE, words.IDLE):
        return length
    return min(length, max(0.0, length - status["arc_length_m"]))


def progress(status, plan_speed_m_s, supervisor):
    """{"layer_percent", "print_percent", "left_s"}: left_s the machine seconds of printing
    and holds to the end (0 when finished)."""
    length = max(1e-9, status["curve_length_m"])
    layers = max(1, status["layers"])
    layer = max(0, min(status["layer"], layers))
    if status["phase"] == words.FINISHED:
        return {"layer_percent": 100.0, "print_percent": 100.0, "left_s": 0.0}
    left_here_m = _layer_left_m(status)
    layer_fraction = 1.0 - left_here_m / length if layer > 0 else 0.0
    done_layers = max(0, layer - 1) + layer_fraction
    later_layers = layers - max(layer, 1) if layer > 0 else layers - 1
    left_s = (left_here_m + later_layers * length) / plan_speed_m_s + later_layers * supervisor.between_layers_s
    return {"layer_percent": round(100.0 * layer_fraction, 1),
            "print_percent": round(100.0 * done_layers / layers, 1),
            "left_s": left_s}


def refill_in(status, plan_speed_m_s, supervisor):
    """Machine seconds until the drum asks for powder (0: now; None: enough powder to finish)."""
    if status["phase"] == words.REFILLING:
        return 0.0
    if status["phase"] == words.FINISHED or supervisor.powder_flow_kg_s <= 0.0:
        return None
    printing_s = max(0.0, status["powder_kg"] - supervisor.refill_below_kg) / supervisor.powder_flow_kg_s
    length = max(1e-9, status["curve_length_m"])
    layers = max(1, status["layers"])
    here_s = _layer_left_m(status) / plan_speed_m_s
    later_layers = layers - max(status["layer"], 1) if status["layer"] > 0 else layers - 1
    if printing_s >= here_s + later_layers * length / plan_speed_m_s:
        return None
    if printing_s <= here_s:
        return printing_s
    # Each started later layer first waits the hold between layers.
    layer_s = length / plan_speed_m_s
    crossed = 1 + int((printing_s - here_s) // layer_s)
    return printing_s + crossed * supervisor.between_layers_s


def summary(status, plan_speed_m_s, supervisor, rate, wall_now_s):
    """Progress and powder for the page: percentages, expected end and refill as wall-clock
    epochs and in words."""
    p = progress(status, plan_speed_m_s, supervisor)
    r = refill_in(status, plan_speed_m_s, supervisor)
    held = status["phase"] in (words.PAUSED, words.STOPPED, words.REFILLING)
    left_wall_s = p["left_s"] / rate
    out = {
        "layer_percent": p["layer_percent"],
        "print_percent": p["print_percent"],
        "end_epoch": wall_now_s + left_wall_s if p["left_s"] > 0 else None,
        "end_words": ("finished" if p["left_s"] <= 0 else
                      ("in %s once it goes on" if held else "in %s") % words.duration_words(left_wall_s)),
        "powder_kg": round(status["powder_kg"], 2),
        "refill_epoch": None if r is None else wall_now_s + r / rate,
    }
    if r is None:
        out["refill_words"] = "enough powder to the end" if status["phase"] != words.FINISHED else "no refill needed"
    elif r <= 0.0:
        out["refill_words"] = "now"
    else:
        out["refill_words"] = ("in %s of printing" if held else "in %s") % words.duration_words(r / rate)
    return out
