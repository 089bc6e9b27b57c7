"""The health of each part of the printer for the page, from /diagnostics (the nodes'
diagnostic_updater tasks, named "<node>: <task>") and, for the forward kinematics'
certificate, from /cdpr/state itself."""
import re

OK, WARN, ERROR, STALE = 0, 1, 2, 3  # diagnostic_msgs/DiagnosticStatus levels
LEVEL_WORDS = {OK: "ok", WARN: "warn", ERROR: "error", STALE: "stale"}

# (the page's name, node, task), in the page's order; the drives follow.
PARTS = [
    ("Lidar fixes (walls)", "wall_localizer", "localisation"),
    ("Lidar fixes (height)", "height_estimator", "height"),
    ("Slack detection", "slack_detector", "slack"),
    ("State estimator", "kinematics", "state"),
    ("CAN bus", "winch_driver", "bus"),
]
_DRIVE_TASK = re.compile(r"drive (\d+)")


def split_name(name):
    """("winch_driver", "drive 1") of "/ns/winch_driver: drive 1"."""
    node, _, task = name.partition(": ")
    return node.strip("/").split("/")[-1], task


class Health:
    """The latest status of every diagnostic task, with its wall-clock arrival; silent for
    longer than `stale_s`, a task shows as stale."""

    def __init__(self, stale_s=5.0):
        self.stale_s = stale_s
        self.tasks = {}  # (node, task) -> (level, message, wall_s)
        self.fk = None   # (certified, uncertified_count, status_text, wall_s)

    def on_diagnostics(self, statuses, wall_s):
        """`statuses`: [(name, level, message), ...] of one DiagnosticArray."""
        for name, level, message in statuses:
            self.tasks[split_name(name)] = (int(level), message, wall_s)

    def on_state(self, fk_certified, fk_uncertified_count, status_text, wall_s):
        self.fk = (bool(fk_certified), int(fk_uncertified_count), status_text, wall_s)

    def _part(self, label, key, wall_now_s):
        entry = self.tasks.get(key)
        if entry is None:
            return {"part": label, "level": "stale", "text": "no report yet"}
        level, message, wall_s = entry
        if wall_now_s - wall_s > self.stale_s:
            return {"part": label, "level": "stale", "text": "silent for %.0f s" % (wall_now_s - wall_s)}
        return {"part": label, "level": LEVEL_WORDS.get(level, "error"), "text": message}

    def _fk_part(self, wall_now_s):
        label = "Position (certified kinematics)"
        if self.fk is None or wall_now_s - self.fk[3] > self.stale_s:
            return {"part": label, "level": "stale", "text": "no state"}
        certified, uncertified, text, _ = self.fk
        if certified:
            return {"part": label, "level": "ok", "text": "certified"}
        return {"part": label, "level": "warn" if uncertified < 10 else "error",
                "text": "not certified for %d states%s" % (uncertified, ": " + text if text else "")}

    def parts(self, wall_now_s, drive_ids=()):
        """[{"part", "level", "text"}]: the fixed parts, the certificate, then every drive the
        driver reports (and those in `drive_ids` that it does not)."""
        out = [self._part(label, (node, task), wall_now_s) for label, node, task in PARTS]
        out.insert(3, self._fk_part(wall_now_s))
        drives = set(int(i) for i in drive_ids)
        for node, task in self.tasks:
            match = _DRIVE_TASK.fullmatch(task)
            if node == "winch_driver" and match:
                drives.add(int(match.group(1)))
        for i in sorted(drives):
            out.append(self._part("Drive %d" % i, ("winch_driver", "drive %d" % i), wall_now_s))
        return out
