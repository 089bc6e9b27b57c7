"""What the attendant's page says: plain words, progress and end, powder and refill, health,
the list of stops and the top view's data (cdpr_web, ROS-free)."""
import base64
import os

import numpy as np
import pytest

from conftest import ROOT
from cdpr_web import health, model, settings, stops, timeline, topview, words

SUP = settings.SupervisorSettings(light_barrier_hold_s=5.0, between_layers_s=5.0,
                                  powder_flow_kg_s=0.005, refill_below_kg=1.0)


def status(**kw):
    s = {"phase": words.PRINTING, "state": "printing", "layer": 3, "layers": 10, "arc_length_m": 7.0,
         "curve_length_m": 28.0, "distance_to_curve_m": 0.004, "powder_kg": 20.0, "stop_reason": "",
         "last_stop_reason": "", "stop_text": "", "stops": 0}
    s.update(kw)
    return s


def barrier(interrupted=False, last_s=100.0, clear_since_s=None):
    b = words.BarrierWatch(0.5)
    if clear_since_s is not None:
        b.update(True, clear_since_s - 0.1)
        b.update(False, clear_since_s)
    b.update(interrupted, last_s)
    return b


def describe(s, b=None, driver="", now=100.0, rate=1.0, age=0.1, sup=SUP):
    return words.describe(s, b or barrier(), driver, sup, now, rate, age)


def test_printing_names_the_layer():
    d = describe(status())
    assert d == {"level": "ok", "headline": "Printing layer 3 of 10", "detail": ""}


def test_light_barrier_interrupted_then_counts_down_on_the_wall_clock():
    s = status(phase=words.STOPPED, stop_reason="light barrier", stop_text="light barrier interrupted")
    d = describe(s, barrier(interrupted=True))
    assert d["level"] == "stop"
    assert d["headline"] == "Stopped: someone crossed the light barrier"
    assert "resumes by itself 5 s after the way is clear" in d["detail"]
    # Clear for 2 s of machine time at a 2x simulation: 3 s of hold left, 1.5 s of wall time.
    d = describe(s, barrier(last_s=100.0, clear_since_s=98.0), rate=2.0)
    assert d["headline"] == "Stopped: someone crossed the light barrier: resumes by itself in 2 s"
    d = describe(s, barrier(last_s=100.0, clear_since_s=98.0), rate=1.0)
    assert d["headline"].endswith("resumes by itself in 3 s")
    d = describe(s, barrier(last_s=100.0, clear_since_s=90.0))
    assert d["headline"].endswith("resumes by itself in a moment")
    manual = settings.SupervisorSettings(light_barrier_auto_resume=False)
    d = describe(s, barrier(last_s=100.0, clear_since_s=98.0), sup=manual)
    assert "press Resume" in d["detail"]


def test_a_silent_light_barrier_is_not_a_person():
    s = status(phase=words.STOPPED, stop_reason="light barrier",
               stop_text="light barrier silent for 0.61 s (limit 0.50 s)")
    d = describe(s, barrier(last_s=99.0), now=100.0)
    assert d["headline"] == "Stopped: the light barrier does not report"


def test_the_drivers_stop_in_plain_words():
    s = status(phase=words.STOPPED, stop_reason="winch driver stopped")
    d = describe(s, driver="drive 2 stopped answering SYNC")
    assert d["headline"] == "Stopped: the winch driver stopped: drive 2 did not answer"
    assert words.driver_words("drive 3 in CiA 402 fault (overcurrent)") == "drive 3 reported a fault (overcurrent)"
    assert words.driver_words("CAN bus-off (controller)") == "the CAN bus failed (bus-off)"
    assert words.driver_words("something new") == "something new"
    assert words.driver_words("") == "no reason given"


@pytest.mark.parametrize("phase, level, headline", [
    (words.PAUSED, "wait", "Paused"),
    (words.REFILLING, "wait", "Waiting: the drum needs powder"),
    (words.FINISHED, "done", "Finished: 10 layers printed"),
    (words.BETWEEN_LAYERS, "ok", "Between layers: layer 3 of 10 done"),
    (words.MOVING_TO_START, "ok", "Moving to the start of layer 3 of 10"),
    (words.WAITING_FOR_POSE, "wait", "Waiting for the start-up check"),
    (words.IDLE, "wait", "Not started"),
])
def test_every_phase_has_its_words(phase, level, headline):
    d = describe(status(phase=phase))
    assert (d["level"], d["headline"]) == (level, headline)


def test_other_stops_and_a_silent_controller():
    for reason, headline in [("stale state", "Stopped: the printer is not sure where the drum is"),
                             ("B outside the workspace", "Stopped: the drum left its safe area"),
                             ("cable length out of limits", "Stopped: a cable is too short or too long"),
                             ("operator stop", "Stopped by an attendant")]:
        assert describe(status(phase=words.STOPPED, stop_reason=reason))["headline"] == headline
    assert describe(status(), age=2.5)["level"] == "unknown"
    assert "2 s" in describe(status(), age=2.5)["detail"]
    assert describe(None, age=None)["headline"] == "No news from the printer's controller yet"


def test_durations():
    assert [words.duration_words(s) for s in (0.4, 59, 61, 600, 3 * 3600 + 20 * 60, 86400 + 7200, 2 * 86400 + 3600)] == \
        ["0 s", "59 s", "1 min 1 s", "10 min", "3 h 20 min", "1 day 2 h", "2 days 1 h"]


def test_progress_and_the_time_left():
    s = status(layer=3, layers=10, arc_length_m=7.0, curve_length_m=28.0)
    p = timeline.progress(s, 0.03, SUP)
    assert p["layer_percent"] == 25.0
    assert p["print_percent"] == 22.5
    # 21 m of this layer and 7 more layers of 28 m at 3 cm/s, 7 holds of 5 s.
    assert p["left_s"] == pytest.approx((21.0 + 7 * 28.0) / 0.03 + 35.0)
    between = timeline.progress(status(phase=words.BETWEEN_LAYERS, layer=3, arc_length_m=28.0), 0.03, SUP)
    assert between["layer_percent"] == 100.0 and between["print_percent"] == 30.0
    done = timeline.progress(status(phase=words.FINISHED, layer=10), 0.03, SUP)
    assert done == {"layer_percent": 100.0, "print_percent": 100.0, "left_s": 0.0}
    before = timeline.progress(status(phase=words.WAITING_FOR_POSE, layer=0, arc_length_m=0.0), 0.03, SUP)
    assert before["print_percent"] == 0.0
    assert before["left_s"] == pytest.approx(10 * 28.0 / 0.03 + 9 * 5.0)


def test_the_next_refill_counts_the_holds_between_layers():
    # 19 kg above the limit at 5 g/s: 3800 s of printing; this layer has 700 s left, then
    # layers of 933.3 s: the refill comes in layer 7, after 4 holds.
    s = status(layer=3, layers=10, arc_length_m=7.0, curve_length_m=28.0, powder_kg=20.0)
    assert timeline.refill_in(s, 0.03, SUP) == pytest.approx(3800.0 + 4 * 5.0)
    assert timeline.refill_in(status(powder_kg=1.5), 0.03, SUP) == pytest.approx(100.0)
    assert timeline.refill_in(status(phase=words.REFILLING), 0.03, SUP) == 0.0
    assert timeline.refill_in(status(layer=10, powder_kg=40.0), 0.03, SUP) is None
    words_now = timeline.summary(status(phase=words.REFILLING), 0.03, SUP, 1.0, 1000.0)
    assert words_now["refill_words"] == "now"
    at_2x = timeline.summary(status(powder_kg=1.5), 0.03, SUP, 2.0, 1000.0)
    assert at_2x["refill_epoch"] == pytest.approx(1050.0)
    assert at_2x["refill_words"] == "in 50 s"
    paused = timeline.summary(status(phase=words.PAUSED), 0.03, SUP, 1.0, 0.0)
    assert paused["end_words"].endswith("once it goes on")


def test_the_clock_rate_follows_the_simulation():
    c = timeline.ClockRate(window_s=10.0)
    assert c.rate() == 1.0 and c.machine_now(5.0) is None
    for k in range(30):
        c.add(100.0 + 2.0 * 0.1 * k, 50.0 + 0.1 * k)
    assert c.rate() == pytest.approx(2.0)
    assert c.machine_now(50.0 + 2.9 + 1.0) == pytest.approx(100.0 + 5.8 + 2.0)
    c.add(1.0, 60.0)  # a new simulation from 0: start again
    assert c.rate() == 1.0


def test_health_of_the_parts_with_stale_ones():
    h = health.Health(stale_s=5.0)
    h.on_diagnostics([("wall_localizer: localisation", 0, "tracking"),
                      ("/winch_driver: drive 1", 0, "operation enabled"),
                      ("winch_driver: drive 2", 2, "fault"),
                      ("slack_detector: slack", 1, "cable 2 sensor silent")], 100.0)
    h.on_state(False, 3, "lidar silent", 100.0)
    parts = {p["part"]: p for p in h.parts(103.0, drive_ids=[1, 2, 3, 4])}
    assert parts["Lidar fixes (walls)"]["level"] == "ok"
    assert parts["Slack detection"] == {"part": "Slack detection", "level": "warn", "text": "cable 2 sensor silent"}
    assert parts["Drive 2"]["level"] == "error"
    assert parts["Drive 3"] == {"part": "Drive 3", "level": "stale", "text": "no report yet"}
    assert parts["Position (certified kinematics)"]["level"] == "warn"
    assert "not certified for 3 states" in parts["Position (certified kinematics)"]["text"]
    later = {p["part"]: p for p in h.parts(106.0)}
    assert later["Lidar fixes (walls)"]["level"] == "stale"
    assert later["Position (certified kinematics)"]["level"] == "stale"
    assert [p["part"] for p in h.parts(100.0)][-2:] == ["Drive 1", "Drive 2"]


def test_the_list_of_stops_says_how_each_ended():
    history = stops.StopHistory()
    history.on_status(words.PRINTING, "", "", 10.0)
    history.on_status(words.STOPPED, "light barrier", "light barrier interrupted", 11.0)
    history.on_status(words.STOPPED, "light barrier", "light barrier interrupted", 12.0)
    history.on_status(words.PRINTING, "", "", 18.0)
    history.note_action("ana", "stop", True, 30.0)
    history.on_status(words.STOPPED, "operator stop", "stopped by the operator", 30.5)
    listing = history.listing()
    assert listing[0]["reason"] == "stopped by ana" and listing[0]["ended"] == "still stopped"
    assert listing[1]["reason"] == "someone crossed the light barrier"
    assert listing[1]["ended"] == "resumed by itself after 7 s"
    history.note_action("ben", "resume", True, 40.0)
    history.on_status(words.PRINTING, "", "", 40.2)
    assert history.listing()[0]["ended"] == "resumed by ben after 10 s"
    history.on_status(words.STOPPED, "stale state", "state 0.2 s old", 50.0)
    history.on_status(words.STOPPED, "winch driver stopped", "the winch driver stopped the drives", 50.1)
    assert history.listing()[0]["reason"] == "the position was uncertain (stale state); then the winch driver stopped"


def test_the_trail_and_the_height_map():
    t = topview.Trail(spacing_s=0.5, keep=3)
    assert t.add(0.0, 0.3, 0.001, 10.0)
    assert not t.add(0.01, 0.3, 0.001, 10.2)
    assert not t.add(float("nan"), 0.3, 0.0, 11.0)
    for k in range(4):
        t.add(0.1 * k, 0.3, 0.002, 11.0 + k)
    assert t.seq == 5 and len(t.points) == 3
    assert t.since(3) == [[0.2, 0.3, 0.002], [0.3, 0.3, 0.002]]
    m = topview.HeightMap(((-1.0, 1.0), (0.0, 1.0)), cell_m=0.5)
    assert (m.nx, m.ny) == (4, 2)
    assert m.encoded()["data"] == ""
    assert not m.add([[5.0, 5.0, 1.0]])
    assert not m.add([[0.5, 0.5, 0.004]])  # the floor
    assert m.add([[-0.9, 0.1, 0.01], [-0.8, 0.2, 0.03], [0.6, 0.9, 0.05], [np.nan, 0.1, 1.0], [0.1, 0.1, 0.002]])
    e = m.encoded()
    codes = np.frombuffer(base64.b64decode(e["data"]), dtype=np.uint8)
    assert (e["z_lo"], e["z_hi"]) == (0.03, 0.05)
    assert list(codes) == [1, 0, 0, 0, 0, 0, 0, 255]


def test_a_point_cloud_is_read_as_published():
    cloud = np.array([(1.0, 2.0, 3.0, 7.0), (4.0, 5.0, 6.0, 7.0)], dtype="<f4")
    points = topview.cloud_points(cloud.tobytes(), 16, [0, 4, 8], 2)
    assert points.tolist() == [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]


def test_the_shipped_configuration_loads_and_a_bad_one_fails_with_its_key(tmp_path):
    sup = settings.load_supervisor(os.path.join(ROOT, "config", "controller.yaml"))
    assert sup.light_barrier_hold_s == 5.0 and sup.powder_flow_kg_s == 0.0056
    plan = settings.load_plan(os.path.join(ROOT, "config", "trajectories", "default.yaml"))
    assert plan.length_m == pytest.approx(27.7, abs=0.2) and plan.speed_m_s == 0.03
    assert settings.load_floor(os.path.join(ROOT, "config", "geometry", "reference.yaml")) == \
        ((-1.8, 1.8), (-1.8, 2.2))
    bad = tmp_path / "c.yaml"
    bad.write_text("supervisor:\n  light_barrier_hold_s: -1\n")
    with pytest.raises(settings.SettingsError, match=r"c.yaml: supervisor.light_barrier_hold_s = -1: outside"):
        settings.load_supervisor(str(bad))
    bad.write_text("supervisor:\n  light_barrier_auto_resume: 3\n")
    with pytest.raises(settings.SettingsError, match="not true or false"):
        settings.load_supervisor(str(bad))
    bad.write_text("workspace:\n  x: [1, -1]\n  y: [0, 1]\n")
    with pytest.raises(settings.SettingsError, match=r"workspace.x = \[1, -1\]: min must be < max"):
        settings.load_floor(str(bad))


def test_recovery_is_offered_only_with_the_barrier_clear_and_every_drive_present():
    plan = settings.PrintPlan("t", 0.03, 1, [[0, 0], [1, 0], [1, 1]], 3.0)
    view = model.PrinterView(SUP, plan, ((-1, 1), (-1, 1)))
    assert view.recovery(10.0) == (False, "no news from the winch driver")
    def winch(safety, frames, wall_s, stop_reason=""):
        view.on_winch({"safety": safety, "safety_text": "", "stop_reason": stop_reason,
                       "drives": [{"node_id": i, "nmt_state": 5, "rx_frames": n} for i, n in zip((1, 2, 3, 4), frames)]},
                      wall_s)
        if wall_s > 10.0:
            view.on_barrier(False, 40.0 + wall_s, wall_s)  # the barrier keeps reporting
    view.on_status(status(phase=words.STOPPED, stop_reason="winch driver stopped"), 50.0, 10.0)
    winch(2, [100] * 4, 9.0)
    winch(2, [110] * 4, 10.0)
    assert view.recovery(10.0) == (False, "the winch driver has not stopped the drives")
    winch(3, [120] * 4, 10.0, "drive 2 heartbeat lost")
    view.on_barrier(True, 50.0, 10.0)
    assert view.recovery(10.0) == (False, "the light barrier is interrupted")
    view.on_barrier(False, 50.0, 10.0)
    assert view.recovery(10.0) == (True, "")
    assert view.recovery(10.0 + 3.0) == (False, "no news from the winch driver")
    # Drive 2 heard nothing for 1.5 s: absent; the others' heartbeats keep coming.
    winch(3, [130, 120, 130, 130], 11.0)
    winch(3, [140, 120, 140, 140], 11.5)
    assert view.recovery(11.5) == (False, "drive 2 not answering")
    winch(3, [150, 121, 150, 150], 11.6)
    assert view.recovery(11.6) == (True, "")
    fresh_view = model.PrinterView(SUP, plan, ((-1, 1), (-1, 1)))
    fresh_view.on_barrier(False, 50.0, 10.0)
    fresh_view.on_winch({"safety": 3, "safety_text": "", "stop_reason": "",
                         "drives": [{"node_id": 1, "nmt_state": 5, "rx_frames": 7}]}, 10.0)
    assert fresh_view.recovery(10.0) == (False, "drive 1 not answering")  # not yet seen growing
    winch(3, [160, 121, 160, 160], 12.7)
    view.on_status(status(phase=words.STOPPED, stop_reason="winch driver stopped"), 52.7, 12.7)
    snap = view.snapshot(12.7)
    assert snap["actions"]["recover"] == {"offered": False, "why": "drive 2 not answering"}
    assert snap["actions"]["resume"]["offered"] and not snap["actions"]["pause"]["offered"]
    assert snap["banner"]["headline"] == "Stopped: the winch driver stopped: no reason given"
