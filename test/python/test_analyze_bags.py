"""analyze_bags on small bags written here with the rosbag API and the package's messages, with
known content: B on a circle 10 mm outside the trajectory at 3 cm/s, a light-barrier stop, a
slack cable with a known extra length, a structure heap; two bags a day apart are one run; a
truncated copy and a garbage file are reported and skipped."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

pytest.importorskip("rosbag")
from bag_writer import (ANALYZE, BUMP_AT_S, Ik, KINEMATICS, OFFSET, RADIUS, SLACK_EXTRA,  # noqa: E402
                        SPEED, STOP, write_bag, write_circle)
from cdpr_tools import bag_report  # noqa: E402


@pytest.fixture(scope="module")
def circle(tmp_path_factory):
    return write_circle(str(tmp_path_factory.mktemp("traj") / "circle.yaml"))


@pytest.fixture(scope="module")
def two_days(tmp_path_factory):
    """Day 1: 20 s with a 2 s light-barrier stop and a 25 mm bump; day 2 (a day later): 20 s
    more ending the layer."""
    d = tmp_path_factory.mktemp("bags")
    ik = Ik() if os.access(KINEMATICS, os.X_OK) else None
    day1, day2 = str(d / "day1.bag"), str(d / "day2.bag")
    try:
        write_bag(day1, 1.7e9, 0.0, 20.0, ik=ik, stop=STOP, bump=True)
        write_bag(day2, 1.7e9 + 86400.0, 20.0, 20.0, moved0=18.0, ik=ik, last_layer=True)
    finally:
        if ik:
            ik.close()
    return day1, day2, ik is not None


def expected_arc(run_moving_s):
    return run_moving_s * SPEED * RADIUS / (RADIUS + OFFSET)


def test_two_bags_a_day_apart_are_one_run(two_days, circle, tmp_path):
    day1, day2, have_ik = two_days
    r = bag_report.analyze([day2, day1], str(tmp_path / "report"), circle)  # any order
    assert r["source"].startswith("truth")
    assert r["bags"] == [day1, day2]
    assert r["skipped"] == []
    assert abs(r["run_s"] - 40.0) < 0.05                  # the day between is not counted
    moving = 40.0 - (STOP[1] - STOP[0])
    assert abs(r["motion_s"] - moving) <= 1.5             # 1 s windows at both ends of the stop
    assert abs(r["distance_m"] - SPEED * moving) < 0.03
    assert r["layers"] == 1
    assert abs(r["powder_kg"] - 0.040) < 1e-3             # truth: 1 g/s over the run
    assert abs(r["powder_model_kg"] - 0.080) < 1e-3       # the controller's model: 2 g/s
    assert r["light_barrier_stops"] == 1 and r["barrier_interruptions"] == 1
    # B runs 10 mm outside a counter-clockwise circle: to the right, negative
    assert abs(r["tracking_mean_m"] + OFFSET) < 2e-4
    assert r["tracking_var_m2"] < (1e-3) ** 2
    assert abs(r["tracking_max_m"] - (OFFSET + 0.015)) < 2e-4
    assert abs(r["tracking_max_at_s_m"] - expected_arc(BUMP_AT_S - (STOP[1] - STOP[0]))) < 0.005
    assert abs(r["speed_mean_m_s"] - SPEED * RADIUS / (RADIUS + OFFSET)) < 2e-5
    assert r["speed_var"] < (1e-5) ** 2
    # cable 0 slack from 15 s to 25 s of motion (10 s, with the stop: 3 s + 7 s of samples),
    # cable 3 for the rest
    taut = r["taut_fraction"]
    assert taut[1] == 1.0 and taut[2] == 1.0
    assert abs(taut[0] - (1.0 - 1001 / 4002)) < 1e-9 and abs(taut[3] - 1001 / 4002) < 1e-9
    assert r["fk_source"] == "state" and abs(r["fk_mean_us"] - (1001 * 10.0 + 1000 * 100.0) / 2001) < 1e-9
    assert r["height_source"].startswith("/cdpr/structure")
    assert abs(r["height_max"][0] - 0.05) < 1e-6 and abs(r["height_max"][1] - 0.30) < 0.02
    if have_ik:
        assert r["dl0_source"].startswith("truth")
        slack, taut = r["dl0_median_slack_m"], r["dl0_median_taut_m"]
        assert abs(slack[0] - SLACK_EXTRA) < 1e-4 and abs(slack[3] - SLACK_EXTRA) < 1e-4
        assert math.isnan(slack[1]) and math.isnan(slack[2])
        assert all(abs(v) < 1e-4 for v in taut)
    out = tmp_path / "report"
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    for name in ("drum_yaw_tilt.png", "gamma_per_cable.png", "gamma_error_vs_dl0.png",
                 "tracking_error_map.png", "structure_height_map.png", "fk_time.png"):
        assert (out / name).stat().st_size > 5000, name
        assert "(%s)" % name in md and 'src="%s"' % name in page
    row = "| hours of motion | %.3f h (%.0f s) | truth (/sim/truth) |" % (r["motion_s"] / 3600.0, r["motion_s"])
    assert row in md
    assert "<td>%s</td>" % "</td><td>".join(c.strip() for c in row.strip("| ").split(" | ")) in page


def test_truncated_and_garbage_bags_are_reported_and_skipped(two_days, circle, tmp_path):
    day1, day2, _ = two_days
    cut = str(tmp_path / "cut.bag")
    with open(day1, "rb") as f:
        data = f.read()
    with open(cut, "wb") as f:
        f.write(data[:len(data) // 2])
    garbage = str(tmp_path / "garbage.bag")
    with open(garbage, "wb") as f:
        f.write(np.random.default_rng(3).bytes(50000))
    out = str(tmp_path / "report")
    run = subprocess.run([ANALYZE, day1, cut, garbage, day2, "-o", out, "--trajectory", circle],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "skipped %s: unindexed" % cut in run.stderr
    assert "skipped %s: " % garbage in run.stderr
    assert "2 bag(s), 2 skipped" in run.stdout
    md = open(os.path.join(out, "report.md")).read()
    assert "## Bags skipped" in md and "- %s: unindexed" % cut in md
    ref = bag_report.analyze([day1, day2], str(tmp_path / "ref"), circle, stream=open(os.devnull, "w"))
    assert "| distance travelled | %.2f m |" % ref["distance_m"] in md


def test_every_bag_bad_exits_2_with_the_reason(tmp_path):
    garbage = tmp_path / "g.bag"
    garbage.write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 100)
    run = subprocess.run([ANALYZE, str(garbage), str(tmp_path / "missing.bag"), "-o",
                          str(tmp_path / "r")], capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("analyze_bags: no readable bag: ")
    assert str(garbage) in lines[0] and "missing.bag: no such file" in lines[0]


def test_bad_trajectory_exits_2_naming_it(two_days, tmp_path):
    bad = tmp_path / "t.yaml"
    bad.write_text("trajectory: {name: a}\n")
    run = subprocess.run([ANALYZE, two_days[0], "-o", str(tmp_path / "r"), "--trajectory", str(bad)],
                         capture_output=True, text=True)
    assert run.returncode == 2 and str(bad) in run.stderr and "points is missing" in run.stderr


def test_without_truth_the_numbers_come_from_the_estimate(circle, tmp_path):
    bag = str(tmp_path / "est.bag")
    write_bag(bag, 1.7e9, 0.0, 10.0, truth=False, estimate_offset=0.010, last_layer=True,
              structure=False)
    r = bag_report.analyze([bag], str(tmp_path / "report"), circle, stream=open(os.devnull, "w"))
    assert r["source"].startswith("estimate")
    assert abs(r["tracking_mean_m"] + OFFSET + 0.010) < 2e-4   # the estimate is 10 mm further out
    assert abs(r["powder_kg"] - 0.020) < 1e-3                   # the controller's model
    assert r["taut_fraction"][3] == 0.0
    assert r["dl0_source"].startswith("estimate")
    assert abs(r["dl0_median_slack_m"][3] - SLACK_EXTRA) < 1e-9
    assert r["height_source"] is None
    md = open(str(tmp_path / "report" / "report.md")).read()
    assert "| distance travelled | %.2f m | estimate (/cdpr/state) |" % r["distance_m"] in md
    assert abs(r["distance_m"] - 10.0 * SPEED * (RADIUS + 2 * OFFSET) / (RADIUS + OFFSET)) < 2e-3
    assert "powder model" in md and "truth" not in md


def test_fk_time_from_diagnostics_without_state(circle, tmp_path):
    bag = str(tmp_path / "diag.bag")
    write_bag(bag, 1.7e9, 0.0, 4.0, state=False, diagnostics=True, structure=False)
    r = bag_report.analyze([bag], str(tmp_path / "report"), circle, stream=open(os.devnull, "w"))
    assert r["fk_source"] == "diagnostics" and abs(r["fk_mean_us"] - 28.0) < 1e-9  # 20,40,20,40,20


def test_trajectory_recorded_in_the_bag_is_used(circle, tmp_path):
    bag = str(tmp_path / "p.bag")
    text = open(circle).read()
    write_bag(bag, 1.7e9, 0.0, 3.0, structure=False,
              parameters="trajectory: /elsewhere/circle.yaml\ntrajectory_file_text: %s\n" % json.dumps(text))
    r = bag_report.analyze([bag], str(tmp_path / "report"), None, stream=open(os.devnull, "w"))
    assert "recorded on /cdpr/parameters (/elsewhere/circle.yaml)" in r["trajectory_source"]
    assert r["trajectory_note"] is None and abs(r["tracking_mean_m"] + OFFSET) < 2e-4
    # without it, the default trajectory: not the printed curve, and the report says so
    bag2 = str(tmp_path / "q.bag")
    write_bag(bag2, 1.7e9, 0.0, 3.0, structure=False)
    r = bag_report.analyze([bag2], str(tmp_path / "report2"), None, stream=open(os.devnull, "w"))
    assert r["trajectory_source"].startswith("the default")
    assert "not the trajectory that was printed" in r["trajectory_note"]


def test_fk_times_all_zero_leave_the_rest_of_the_report(circle, tmp_path):
    # States that carry no FK time (0: not measured): the report says so, without its figure,
    # and every other number and figure is there.
    bag = str(tmp_path / "nofk.bag")
    write_bag(bag, 1.7e9, 0.0, 6.0, fk_time_us=0.0, last_layer=True)
    r = bag_report.analyze([bag], str(tmp_path / "report"), circle, stream=open(os.devnull, "w"))
    assert r["fk_source"] is None and r["figures_failed"] == []
    assert "fk_time.png" not in r["figures"] and "tracking_error_map.png" in r["figures"]
    md = open(str(tmp_path / "report" / "report.md")).read()
    assert "| FK time | n/a: no FK times (all 601 states carry fk_time_us 0: not measured) |" in md
    assert abs(r["tracking_mean_m"] + OFFSET) < 2e-4 and r["layers"] == 1
