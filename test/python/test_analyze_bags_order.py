"""analyze_bags reads the bags' messages in time order, each once: the same bag twice, a copy,
overlapping bags, a bag written in shuffled or reversed order, a clock jump inside a bag; and
anything that is not a bag is one line naming it and why."""
import os
import random
import shutil
import subprocess

import pytest

pytest.importorskip("rosbag")
from bag_writer import ANALYZE, messages, rewrite, stamp, write_bag, write_circle  # noqa: E402
from cdpr_tools import bag_report  # noqa: E402

T0 = 1.7e9
DAY_S = 86400.0
KEYS = ("run_s", "motion_s", "distance_m", "powder_kg", "powder_model_kg", "tracking_mean_m",
        "tracking_max_m", "tracking_samples", "speed_mean_m_s", "light_barrier_stops",
        "barrier_interruptions", "layers", "taut_fraction")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """A 20 s bag with a light-barrier stop, and its report."""
    d = tmp_path_factory.mktemp("order")
    circle = write_circle(str(d / "circle.yaml"))
    bag = str(d / "run.bag")
    write_bag(bag, T0, 0.0, 20.0, stop=(8.0, 10.0), last_layer=True, structure=False)
    r = analyze([bag], str(d / "report"), circle)
    return circle, bag, r


def analyze(bags, out, circle, **options):
    return bag_report.analyze(bags, out, circle, stream=open(os.devnull, "w"),
                              use_kinematics=False, **options)


def same_numbers(r, ref, skip=()):
    for key in set(KEYS) - set(skip):
        assert r[key] == pytest.approx(ref[key], rel=1e-9, abs=1e-12), key


def test_the_same_bag_twice_or_a_copy_is_counted_once(reference, tmp_path):
    circle, bag, ref = reference
    assert ref["powder_model_kg"] == pytest.approx(0.002 * 20.0, abs=1e-6)
    copy = str(tmp_path / "copy.bag")
    shutil.copy(bag, copy)
    r = analyze([bag, bag, copy], str(tmp_path / "r"), circle)
    same_numbers(r, ref)
    assert r["skipped"] == [(bag, "the same file as %s: read once" % bag)]
    assert any(path == copy and "overlaps %s for 20.0 s" % bag in why and "read once" in why
               for path, why in r["notes"]), r["notes"]


def test_overlapping_bags_of_one_run_are_read_once(reference, tmp_path):
    # The run recorded twice, once split at 12 s, once whole: the overlap is read once.
    circle, bag, ref = reference
    entries = messages(bag)
    first, second = str(tmp_path / "a.bag"), str(tmp_path / "b.bag")
    rewrite(first, [e for e in entries if e[2].to_sec() < T0 + 12.0])
    rewrite(second, [e for e in entries if e[2].to_sec() >= T0 + 6.0])
    r = analyze([second, bag, first], str(tmp_path / "r"), circle)
    same_numbers(r, ref)


@pytest.mark.parametrize("order", ["shuffled", "reversed"])
def test_messages_written_out_of_order_are_read_in_time_order(reference, tmp_path, order):
    # The messages written in another order, each at the time it was written (record times
    # that say nothing of the message): read by their own stamps, the run is the same.
    circle, bag, ref = reference
    entries = messages(bag)
    if order == "shuffled":
        random.Random(5).shuffle(entries)
    else:
        entries.reverse()
    out = str(tmp_path / ("%s.bag" % order))
    rewrite(out, entries, [T0 + 1e-3 * k for k in range(len(entries))])
    r = analyze([out], str(tmp_path / "r"), circle)
    # Headerless messages (light barrier) have only their record time: their count differs.
    same_numbers(r, ref, skip=("barrier_interruptions",))


def test_a_reorder_buffer_too_small_is_reported_not_guessed(reference, tmp_path):
    circle, bag, ref = reference
    entries = messages(bag)
    entries.reverse()
    out = str(tmp_path / "reversed.bag")
    rewrite(out, entries, [T0 + 1e-3 * k for k in range(len(entries))])
    r = analyze([out], str(tmp_path / "r"), circle, reorder_messages=100)
    assert any(path == out and "older than those already read" in why and "not used" in why
               for path, why in r["notes"]), r["notes"]
    assert r["motion_s"] < 0.5 * ref["motion_s"]


def test_a_clock_jump_inside_a_bag_is_reported_and_not_counted(reference, tmp_path):
    circle, bag, ref = reference
    jumped = []
    for topic, msg, t in messages(bag):
        if t.to_sec() > T0 + 15.0:  # the recording computer's clock jumps 10 days
            t = stamp(t.to_sec() + 10 * DAY_S)
            if hasattr(msg, "header"):
                msg.header.stamp = t
        jumped.append((topic, msg, t))
    out = str(tmp_path / "jump.bag")
    rewrite(out, jumped)
    r = analyze([out], str(tmp_path / "r"), circle)
    assert r["run_s"] == pytest.approx(ref["run_s"] - 0.01, abs=1e-6)  # one 10 ms step lost
    assert r["motion_s"] == pytest.approx(ref["motion_s"], abs=1.0)
    assert r["powder_model_kg"] == pytest.approx(ref["powder_model_kg"], abs=1e-3)
    assert any(path == out and "clock jumps +864000.0 s" in why and "not counted" in why
               for path, why in r["notes"]), r["notes"]
    md = open(str(tmp_path / "r" / "report.md")).read()
    assert "0.3 min recorded" in md


def test_what_is_not_a_bag_is_one_line_naming_it(tmp_path):
    noise = tmp_path / "noise.bag"
    noise.write_bytes(bytes(random.Random(7).getrandbits(8) for _ in range(20000)))
    folder = tmp_path / "bags"
    folder.mkdir()
    empty = tmp_path / "empty.bag"
    empty.write_bytes(b"")
    run = subprocess.run([ANALYZE, str(noise), str(folder), str(empty), "-o", str(tmp_path / "r")],
                         capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("analyze_bags: no readable bag: "), lines
    assert "%s: not a rosbag (it does not start with '#ROSBAG V')" % noise in lines[0]
    assert "%s: a directory, not a bag" % folder in lines[0]
    assert "%s: empty file" % empty in lines[0]
    assert "Error" not in lines[0]


def test_an_unreadable_trajectory_is_one_line(reference, tmp_path):
    _, bag, _ = reference
    three = tmp_path / "three.yaml"
    three.write_text("trajectory:\n  name: three\n  points:\n    - [0.0, 0.0]\n    - [1.0, 0.0]\n"
                     "    - [1.0, 1.0]\n  speed: 0.03\n  layers: 1\n  first_layer_height: 1.0\n"
                     "  layer_rise: 0.0\n")
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("trajectory: {name: caf\xe9}\n".encode("latin-1"))
    broken = tmp_path / "broken.yaml"
    broken.write_text("trajectory: {name: a, points: [[0, 0], [1, 0]\n")
    quoted = tmp_path / "quoted.yaml"
    quoted.write_text(three.read_text().replace("- [1.0, 0.0]", "- ['1.0', 0.0]\n    - [2.0, 2.0]"))
    for path, why in ((three, "trajectory.points: 3 points: a closed curve needs at least 4"),
                      (latin, "not UTF-8 text (byte 0xe9 at offset 22"),
                      (broken, "line 2: expected ',' or ']', but got '<stream end>' (not YAML)"),
                      (quoted, "trajectory.points: [1] = ['1.0', 0.0]: must be [x, y], two finite")):
        run = subprocess.run([ANALYZE, bag, "-o", str(tmp_path / "r"), "--trajectory", str(path)],
                             capture_output=True, text=True)
        assert run.returncode == 2, run.stderr
        lines = run.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("analyze_bags: trajectory %s: " % path), lines
        assert why in lines[0], lines[0]


def test_bags_one_after_the_other_are_open_one_at_a_time(reference, tmp_path, monkeypatch):
    # A bag's index is in memory while it is open: bags that do not overlap are read one
    # after the other (a week of hourly bags never holds every index at once).
    import rosbag

    circle, bag, ref = reference
    entries = messages(bag)
    paths = []
    for k in range(4):
        path = str(tmp_path / ("hour%d.bag" % k))
        end = T0 + (5.0 * (k + 1) if k < 3 else 30.0)
        rewrite(path, [e for e in entries if T0 + 5.0 * k <= e[2].to_sec() < end])
        paths.append(path)
    counts = {"open": 0, "most": 0}

    class Counted(rosbag.Bag):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            counts["open"] += 1
            counts["most"] = max(counts["most"], counts["open"])

        def close(self):
            if self._file is not None:
                counts["open"] -= 1
            super().close()

    monkeypatch.setattr(rosbag, "Bag", Counted)
    r = analyze(paths[::-1], str(tmp_path / "r"), circle)
    assert counts["most"] == 1 and counts["open"] == 0
    assert r["bags"] == paths
    assert r["distance_m"] == pytest.approx(ref["distance_m"], abs=1e-9)
