"""The printer's state in plain words for gallery attendants: a headline, a line of detail and a
level (ok, wait, stop, done, unknown) from the controller's status (the fields of
cdpr_printer/ControllerStatus as a dict), the light barrier as the page sees it and the winch
driver's own stop text."""
import re

# ControllerStatus.phase
IDLE, WAITING_FOR_POSE, MOVING_TO_START, PRINTING, BETWEEN_LAYERS, REFILLING, PAUSED, STOPPED, \
    FINISHED = range(9)
ACTIVE_PHASES = (MOVING_TO_START, PRINTING, BETWEEN_LAYERS, REFILLING)

# The controller's stop reasons (control::toString(StopReason)).
LIGHT_BARRIER = "light barrier"
STATE_FAULTS = ("stale state", "invalid state", "FK not certified")
OUTSIDE = "B outside the workspace"
CABLE_LENGTH = "cable length out of limits"
OPERATOR = "operator stop"
DRIVER = "winch driver stopped"

# The winch driver's stop texts (CanopenWinchMaster, RemoteNode) in plain words.
_DRIVER_TEXTS = [
    (re.compile(r"drive (\d+) stopped answering SYNC"), r"drive \1 did not answer"),
    (re.compile(r"drive (\d+) heartbeat lost"), r"drive \1 went silent"),
    (re.compile(r"drive (\d+) in CiA 402 fault \((.*)\)"), r"drive \1 reported a fault (\2)"),
    (re.compile(r"drive (\d+) EMCY 0x[0-9A-Fa-f]+ \((.*)\)"), r"drive \1 reported an error (\2)"),
    (re.compile(r"drive (\d+) restarted.*"), r"drive \1 restarted by itself"),
    (re.compile(r"drive (\d+) left NMT operational.*"), r"drive \1 left operation"),
    (re.compile(r"drive (\d+) did not start"), r"drive \1 did not start"),
    (re.compile(r"drive (\d+) fault reset failed"), r"drive \1 could not be reset"),
    (re.compile(r"CAN bus-off.*"), "the CAN bus failed (bus-off)"),
    (re.compile(r"CAN bus connection lost.*"), "the connection to the CAN bus was lost"),
]


def driver_words(text):
    """The winch driver's stop reason in plain words (the text itself when not known)."""
    text = (text or "").strip()
    for pattern, words in _DRIVER_TEXTS:
        match = pattern.fullmatch(text)
        if match:
            return match.expand(words)
    return text or "no reason given"


_PHASE_WORDS = ["not started", "waiting for the start-up check", "moving to the start", "printing",
                "between layers", "waiting for powder", "paused", "stopped", "finished"]


def describe_phase(phase):
    """The phase in two or three words."""
    return _PHASE_WORDS[phase] if 0 <= phase < len(_PHASE_WORDS) else "phase %d" % phase


def duration_words(seconds):
    """3 s, 2 min 5 s, 1 h 20 min, 2 days 3 h."""
    s = max(0, int(round(seconds)))
    if s < 60:
        return "%d s" % s
    if s < 3600:
        return "%d min %d s" % (s // 60, s % 60) if s < 600 and s % 60 else "%d min" % (s // 60)
    if s < 86400:
        return "%d h %d min" % (s // 3600, (s % 3600) // 60)
    days = s // 86400
    return "%d day%s %d h" % (days, "" if days == 1 else "s", (s % 86400) // 3600)


def reason_words(reason, stop_text=""):
    """A stop reason as a short phrase for the list of stops."""
    if reason == LIGHT_BARRIER:
        if "silent" in stop_text or "no light barrier" in stop_text:
            return "the light barrier did not report"
        return "someone crossed the light barrier"
    if reason in STATE_FAULTS:
        return "the position was uncertain (%s)" % reason
    if reason == OUTSIDE:
        return "the drum left its safe area"
    if reason == CABLE_LENGTH:
        return "a cable was too short or too long"
    if reason == OPERATOR:
        return "stopped by an attendant"
    if reason == DRIVER:
        return "the winch driver stopped"
    return reason or "unknown"


def _stop(reason, text, barrier, driver_text, settings, machine_now_s, rate):
    """(headline, detail) of a stop."""
    if reason == LIGHT_BARRIER:
        if barrier.silent(machine_now_s) or "silent" in text or "no light barrier" in text:
            return ("Stopped: the light barrier does not report",
                    "Check the barrier's cable and power: the printer cannot move without it.")
        if barrier.interrupted:
            after = ("it resumes by itself %s after the way is clear" % duration_words(
                settings.light_barrier_hold_s / rate) if settings.light_barrier_auto_resume
                else "then press Resume")
            return ("Stopped: someone crossed the light barrier",
                    "Keep the workspace clear: %s." % after)
        if settings.light_barrier_auto_resume:
            clear_s = barrier.clear_for(machine_now_s)
            left_s = (settings.light_barrier_hold_s - clear_s) / rate
            when = "in %s" % duration_words(left_s) if left_s >= 0.5 else "in a moment"
            return ("Stopped: someone crossed the light barrier: resumes by itself %s" % when,
                    "The barrier is clear again.")
        return ("Stopped: someone crossed the light barrier",
                "The barrier is clear again: press Resume to go on.")
    if reason == DRIVER:
        return ("Stopped: the winch driver stopped: %s" % driver_words(driver_text),
                "Once every drive is back and the barrier is clear: Recover, then Resume.")
    if reason in STATE_FAULTS:
        after = ("It resumes by itself once the position has been known again for %s." %
                 duration_words(settings.state_fault_hold_s / rate)
                 if settings.state_fault_auto_resume else "Press Resume once it is known again.")
        return ("Stopped: the printer is not sure where the drum is", after)
    if reason == OUTSIDE:
        return "Stopped: the drum left its safe area", "Call the team before resuming (%s)." % text
    if reason == CABLE_LENGTH:
        return "Stopped: a cable is too short or too long", "Call the team before resuming (%s)." % text
    if reason == OPERATOR:
        return "Stopped by an attendant", "Press Resume to go on."
    return "Stopped: %s" % (reason or "no reason given"), text or ""


def describe(status, barrier, driver_text, settings, machine_now_s, rate, status_age_s):
    """{"level", "headline", "detail"} for the page's banner. `barrier` a BarrierWatch,
    `rate` machine seconds per wall second, `status_age_s` wall seconds since the latest
    status (None: none yet)."""
    if status is None or status_age_s is None:
        return {"level": "unknown", "headline": "No news from the printer's controller yet",
                "detail": "Is the printer switched on?"}
    if status_age_s > 2.0:
        return {"level": "unknown", "headline": "No news from the printer's controller",
                "detail": "Nothing for %s: the view is out of date." % duration_words(status_age_s)}
    phase = status["phase"]
    layer, layers = status["layer"], status["layers"]
    if phase == PRINTING:
        return {"level": "ok", "headline": "Printing layer %d of %d" % (layer, layers), "detail": ""}
    if phase == BETWEEN_LAYERS:
        return {"level": "ok", "headline": "Between layers: layer %d of %d done" % (layer, layers),
                "detail": "The next layer starts in a few seconds."}
    if phase == MOVING_TO_START:
        return {"level": "ok", "headline": "Moving to the start of layer %d of %d" % (max(1, layer), layers),
                "detail": ""}
    if phase == REFILLING:
        return {"level": "wait", "headline": "Waiting: the drum needs powder",
                "detail": "Refill the drum, then press \u201cDrum refilled\u201d."}
    if phase == PAUSED:
        return {"level": "wait", "headline": "Paused", "detail": "Press Resume to go on."}
    if phase == STOPPED:
        headline, detail = _stop(status["stop_reason"], status["stop_text"], barrier, driver_text,
                                 settings, machine_now_s, rate)
        return {"level": "stop", "headline": headline, "detail": detail}
    if phase == FINISHED:
        return {"level": "done", "headline": "Finished: %d layers printed" % layers, "detail": ""}
    if phase == WAITING_FOR_POSE:
        return {"level": "wait", "headline": "Waiting for the start-up check",
                "detail": "The team must confirm the drum's position (laser measure) first."}
    return {"level": "wait", "headline": "Not started", "detail": "The print has not been started."}


class BarrierWatch:
    """The light barrier as /safety/light_barrier says it, on the machine clock."""

    def __init__(self, timeout_s):
        self.timeout_s = timeout_s  # silent longer than this: not reporting (the controller's limit)
        self.interrupted = False
        self.last_s = None
        self.clear_since_s = None

    def update(self, interrupted, machine_s):
        if interrupted:
            self.clear_since_s = None
        elif self.interrupted or self.clear_since_s is None:
            self.clear_since_s = machine_s
        self.interrupted = bool(interrupted)
        self.last_s = machine_s

    def silent(self, machine_now_s):
        return self.last_s is None or (self.timeout_s > 0 and machine_now_s - self.last_s > self.timeout_s)

    def clear(self, machine_now_s):
        return not self.interrupted and not self.silent(machine_now_s)

    def clear_for(self, machine_now_s):
        if self.interrupted or self.clear_since_s is None:
            return 0.0
        return max(0.0, machine_now_s - self.clear_since_s)
