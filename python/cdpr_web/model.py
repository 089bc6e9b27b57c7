"""Everything the page shows, gathered from the printer's topics (given as plain values: the
node converts the messages) and turned into one JSON-ready snapshot. Also decides which
actions the page offers, and whether the recovery of a latched winch stop may be done.
Thread-safe: the ROS callbacks feed it while the server reads it."""
import threading

from . import health, stops, timeline, topview, words

WINCH_STOPPED = 3  # WinchState.SAFETY_STOPPED
NMT_NOT_HEARD = 255
ACTIONS = ("pause", "resume", "stop", "refilled", "recover")


class PrinterView:
    def __init__(self, supervisor, plan, floor, drive_ids=(), winch_stale_s=2.0, presence_s=1.0):
        self.supervisor = supervisor
        self.plan = plan
        self.floor = floor
        self.drive_ids = tuple(drive_ids)
        self.winch_stale_s = winch_stale_s
        self.lock = threading.Lock()
        self.status = None
        self.status_wall_s = None
        self.clock = timeline.ClockRate()
        self.barrier = words.BarrierWatch(supervisor.light_barrier_timeout_s)
        self.barrier_wall_s = None
        self.winch = None
        self.winch_wall_s = None
        self.heard = {}  # node id -> (rx frames, wall time they last grew; None: not seen growing yet)
        self.presence_s = presence_s
        self.health = health.Health()
        self.stops = stops.StopHistory()
        self.trail = topview.Trail()
        self.height_map = topview.HeightMap(floor)
        self.b = None

    # --- inputs -----------------------------------------------------------------------
    def on_status(self, status, machine_s, wall_s):
        with self.lock:
            self.status = status
            self.status_wall_s = wall_s
            self.clock.add(machine_s, wall_s)
            self.stops.on_status(status["phase"], status["stop_reason"], status["stop_text"], wall_s)

    def on_barrier(self, interrupted, machine_s, wall_s):
        with self.lock:
            self.barrier.update(interrupted, machine_s)
            self.barrier_wall_s = wall_s

    def on_winch(self, winch, wall_s):
        """`winch`: {"safety", "safety_text", "stop_reason", "drives": [{"node_id",
        "nmt_state", "rx_frames"}]}. A drive is present while frames keep coming from it
        (its heartbeats even when the driver has stopped it)."""
        with self.lock:
            for d in winch["drives"]:
                last = self.heard.get(d["node_id"])
                if last is None or d["rx_frames"] != last[0]:
                    self.heard[d["node_id"]] = (d["rx_frames"], wall_s if last is not None else None)
            self.winch = winch
            self.winch_wall_s = wall_s

    def on_diagnostics(self, statuses, wall_s):
        with self.lock:
            self.health.on_diagnostics(statuses, wall_s)

    def on_state(self, x, y, fk_certified, fk_uncertified_count, status_text, machine_s, wall_s):
        with self.lock:
            self.health.on_state(fk_certified, fk_uncertified_count, status_text, wall_s)
            self.b = (round(x, 4), round(y, 4))
            distance = self.status["distance_to_curve_m"] if self.status else float("nan")
            if self.status is not None and self.status["phase"] in (words.PRINTING, words.BETWEEN_LAYERS):
                self.trail.add(x, y, distance, machine_s)

    def on_structure(self, points):
        with self.lock:
            return self.height_map.add(points)

    def note_action(self, user, action, success, wall_s):
        with self.lock:
            self.stops.note_action(user, action, success, wall_s)

    # --- decisions --------------------------------------------------------------------
    def _machine_now(self, wall_s):
        now = self.clock.machine_now(wall_s)
        if now is None:
            return self.barrier.last_s if self.barrier.last_s is not None else 0.0
        return now

    def _recovery(self, wall_s):
        """(may recover, why not)."""
        w = self.winch
        if w is None or wall_s - self.winch_wall_s > self.winch_stale_s:
            return False, "no news from the winch driver"
        if w["safety"] != WINCH_STOPPED:
            return False, "the winch driver has not stopped the drives"
        if not self.barrier.clear(self._machine_now(wall_s)):
            return False, ("the light barrier is interrupted" if self.barrier.interrupted
                           else "the light barrier does not report")
        absent = []
        for d in w["drives"]:
            _, grew_s = self.heard.get(d["node_id"], (0, None))
            if d["nmt_state"] == NMT_NOT_HEARD or grew_s is None or wall_s - grew_s > self.presence_s:
                absent.append(d["node_id"])
        if absent or not w["drives"]:
            return False, "drive %s not answering" % ", ".join(str(i) for i in absent) if absent \
                else "the driver reports no drive"
        return True, ""

    def recovery(self, wall_s):
        with self.lock:
            return self._recovery(wall_s)

    def _actions(self, wall_s):
        phase = self.status["phase"] if self.status else None
        fresh = self.status is not None and wall_s - self.status_wall_s <= 2.0
        out = {}
        pausable = fresh and phase in words.ACTIVE_PHASES
        out["pause"] = (pausable, "" if pausable else "nothing to pause")
        resumable = fresh and phase in (words.PAUSED, words.STOPPED)
        out["resume"] = (resumable, "" if resumable else "nothing to resume")
        stoppable = fresh and (phase in words.ACTIVE_PHASES or phase == words.PAUSED)
        out["stop"] = (stoppable, "" if stoppable else "nothing to stop")
        out["refilled"] = (fresh, "" if fresh else "no news from the controller")
        out["recover"] = self._recovery(wall_s)
        return {name: {"offered": bool(ok), "why": why} for name, (ok, why) in out.items()}

    def change_key(self):
        """What, when it changes, is pushed to the pages at once."""
        with self.lock:
            s = self.status
            return (s["phase"] if s else None, s["stop_reason"] if s else None, s["layer"] if s else None,
                    self.barrier.interrupted, self.winch["safety"] if self.winch else None)

    # --- output -----------------------------------------------------------------------
    def _barrier_view(self, machine_now):
        if self.barrier.silent(machine_now):
            return {"state": "silent", "text": "not reporting"}
        if self.barrier.interrupted:
            return {"state": "interrupted", "text": "interrupted: someone is in the workspace"}
        return {"state": "clear", "text": "clear"}

    def snapshot(self, wall_s, trail_since=0):
        with self.lock:
            machine_now = self._machine_now(wall_s)
            rate = self.clock.rate()
            s = self.status
            age = None if s is None else wall_s - self.status_wall_s
            driver_text = self.winch["stop_reason"] if self.winch else ""
            out = {
                "type": "status",
                "server_time": wall_s,
                "status_stamp": None if s is None else self.clock.samples[-1][0],
                "status_age_s": age,
                "banner": words.describe(s, self.barrier, driver_text, self.supervisor, machine_now, rate, age),
                "barrier": self._barrier_view(machine_now),
                "health": self.health.parts(wall_s, [d["node_id"] for d in self.winch["drives"]]
                                            if self.winch else self.drive_ids),
                "stops": self.stops.listing(),
                "actions": self._actions(wall_s),
                "b": self.b,
                "trail": self.trail.since(trail_since),
                "trail_seq": self.trail.seq,
                "map_version": self.height_map.version,
                "time_rate": round(rate, 3),
            }
            if s is not None:
                out.update(phase=s["phase"], state=s["state"], layer=s["layer"], layers=s["layers"],
                           distance_to_curve_m=round(s["distance_to_curve_m"], 4), stops_count=s["stops"],
                           progress=timeline.summary(s, self.plan.speed_m_s, self.supervisor, rate, wall_s))
            if self.winch is not None:
                out["winch"] = {"safety": self.winch["safety"], "text": self.winch["safety_text"]}
            return out

    def plan_message(self):
        """Sent once to each new page: the curve, the floor and the whole trail."""
        with self.lock:
            (x0, x1), (y0, y1) = self.floor
            return {"type": "plan", "name": self.plan.name, "curve": self.plan.polyline,
                    "floor": [x0, x1, y0, y1], "trail": self.trail.since(0), "trail_seq": self.trail.seq}

    def map_message(self):
        with self.lock:
            out = self.height_map.encoded()
        out["type"] = "map"
        return out
