"""The last stops of the printer as the page lists them: when, why (in plain words, every cause
the controller named while stopped) and how each ended (resumed by itself, by an attendant,
stopped again...), from the sequence of controller statuses and the attendants' actions."""
import collections

from . import words

# An attendant's action this close before a change is taken as its cause (wall s).
_ACTION_WINDOW_S = 10.0


class StopHistory:
    def __init__(self, keep=10):
        self.entries = collections.deque(maxlen=keep)
        self.current = None
        self.last_phase = None
        self.actions = collections.deque(maxlen=20)  # (wall_s, user, action)

    def note_action(self, user, action, success, wall_s):
        if success:
            self.actions.append((wall_s, user, action))

    def _recent(self, action, wall_s):
        for t, user, a in reversed(self.actions):
            if a == action and wall_s - t <= _ACTION_WINDOW_S:
                return user
        return None

    def on_status(self, phase, stop_reason, stop_text, wall_s):
        if phase == words.STOPPED:
            reason = words.reason_words(stop_reason, stop_text)
            if self.current is None:
                by = self._recent("stop", wall_s) if stop_reason == words.OPERATOR else None
                self.current = {"time": wall_s, "reasons": [reason], "text": stop_text,
                                "by": by, "ended": None, "end_time": None,
                                "seen_from_start": self.last_phase is not None}
                self.entries.appendleft(self.current)
            elif reason != self.current["reasons"][-1]:
                self.current["reasons"].append(reason)
                self.current["text"] = stop_text
        elif self.current is not None:
            lasted = words.duration_words(wall_s - self.current["time"])
            user = self._recent("resume", wall_s) or self._recent("recover", wall_s)
            if user:
                ended = "resumed by %s after %s" % (user, lasted)
            elif phase in words.ACTIVE_PHASES:
                ended = "resumed by itself after %s" % lasted
            else:
                ended = "%s after %s" % (words.describe_phase(phase), lasted)
            self.current["ended"] = ended
            self.current["end_time"] = wall_s
            self.current = None
        self.last_phase = phase

    def listing(self):
        """Newest first: [{"time", "reason", "text", "ended"}] (ended None: still stopped)."""
        out = []
        for e in self.entries:
            reason = "; then ".join(e["reasons"])
            if e["by"]:
                reason = "stopped by %s" % e["by"]
            out.append({"time": e["time"], "reason": reason, "text": e["text"],
                        "ended": e["ended"] if e["ended"] else "still stopped"})
        return out
