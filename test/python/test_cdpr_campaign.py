"""cdpr_campaign on a LocalCluster of 2 workers: 2 short trajectories x 2 seeds x 2 variants
with 15 s of machine time each, the results and the report; an interrupted campaign
resumed gives the same table with no case run twice; a worker killed mid-case; bad campaign
files. Needs cdpr_simulate built (build/devel/lib/cdpr_printer/ or $CDPR_SIMULATE)."""
import csv
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time

import pytest

from conftest import ROOT, TOOLS_DIR

from cdpr_tools import campaign as campaign_mod
from cdpr_tools import campaign_run

TOOL = os.path.join(TOOLS_DIR, "cdpr_campaign")
DATA = os.path.join(ROOT, "test", "data")
SIMULATE = campaign_run.find_simulate()
needs_simulate = pytest.mark.skipif(SIMULATE is None, reason="cdpr_simulate is not built")
# The columns that depend on the run, not on the case (times measured by the CPU's clock).
RUN_COLUMNS = {"wall_time_s", "worker", "sim_wall_time_s", "rss_end_mb", "attempts",
               "fk_p999_us", "fk_max_us"}


def write_campaign(directory, duration_s=15, **extra):
    lines = ["campaign:", '  name: "two short curves"',
             "  trajectories: [%s, %s]" % (os.path.join(DATA, "controller_circle.yaml"),
                                          os.path.join(DATA, "controller_figure_eight.yaml")),
             "  seeds: [1, 2]", "  variants: [method, constant-radius]", "  layers: 1",
             "  duration_s: %g" % duration_s, "  light_barrier_rate: 0",
             "  min_self_intersections: 0"]
    lines += ["  %s: %s" % kv for kv in extra.items()]
    path = os.path.join(str(directory), "campaign.yaml")
    with open(path, "w") as out:
        out.write("\n".join(lines) + "\n")
    return path


def run_tool(*args, timeout=600):
    return subprocess.run([sys.executable, TOOL] + list(args), capture_output=True, text=True,
                          timeout=timeout)


def case_table(directory):
    with open(os.path.join(str(directory), "results.csv")) as stream:
        rows = list(csv.DictReader(stream))
    return sorted(({k: v for k, v in r.items() if k not in RUN_COLUMNS} for r in rows),
                  key=lambda r: r["case_id"])


def attempts(directory):
    db = sqlite3.connect("file:%s?mode=ro" % os.path.join(str(directory), "results.sqlite"), uri=True)
    rows = db.execute("SELECT case_id, attempt, outcome FROM attempts").fetchall()
    db.close()
    return rows


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    """The campaign run once, uninterrupted: the reference of the other tests."""
    directory = tmp_path_factory.mktemp("campaign_full")
    path = write_campaign(directory)
    result = run_tool(path, "-o", str(directory / "out"), "--workers", "2")
    return path, directory / "out", result


@needs_simulate
def test_a_campaign_runs_every_case_and_writes_results_and_report(full_run):
    _, out, result = full_run
    assert result.returncode == 0, result.stdout + result.stderr
    table = case_table(out)
    assert len(table) == 8
    assert {(os.path.basename(r["trajectory"]), r["seed"], r["variant"]) for r in table} == {
        (t, s, v) for t in ("controller_circle.yaml", "controller_figure_eight.yaml")
        for s in ("1", "2") for v in ("method", "constant-radius")}
    for r in table:
        assert r["status"] == "done" and r["result"] == "FAIL"  # 15 s: not finished
        assert float(r["machine_time_s"]) == pytest.approx(15.0, abs=0.05)
        assert r["layers_requested"] == "1"
    db = sqlite3.connect(str(out / "results.sqlite"))
    (count, workers), = db.execute("SELECT COUNT(*), COUNT(DISTINCT worker) FROM cases")
    summaries = [row[0] for row in db.execute("SELECT summary_json FROM cases")]
    db.close()
    assert count == 8 and workers == 2  # both workers ran cases
    assert all('"layers_requested": 1' in s for s in summaries)
    for name in ("report.md", "report.html", "designs.png", "ablations.png"):
        assert os.path.getsize(str(out / name)) > 0, name
    report = open(str(out / "report.md")).read()
    for heading in ("## Designs ranked", "## Ablations", "## Spread over seeds",
                    "## The method against the published machine", "scheduler overhead per case"):
        assert heading in report
    # Run again: everything is recorded, nothing runs.
    again = run_tool(full_run[0], "-o", str(out), "--workers", "2")
    assert again.returncode == 0, again.stderr
    assert "0 to run, 8 recorded" in again.stdout
    assert len(attempts(out)) == 8


@needs_simulate
def test_an_interrupted_campaign_resumed_gives_the_same_table(full_run, tmp_path):
    path, reference, _ = full_run
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, TOOL, path, "-o", str(out), "--workers", "2"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:  # stop it once some cases are recorded, not all
        try:
            if sum(1 for a in attempts(out) if a[2] == "done") >= 2:
                break
        except sqlite3.OperationalError:  # not created yet
            pass
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    stdout, _ = process.communicate(timeout=120)
    recorded = [a for a in attempts(out) if a[2] == "done"]
    assert 2 <= len(recorded) < 8, stdout
    assert process.returncode == 1, stdout
    resumed = run_tool(path, "-o", str(out), "--workers", "2")
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert "%d to run, %d recorded" % (8 - len(recorded), len(recorded)) in resumed.stdout
    assert case_table(out) == case_table(reference)
    done = [a[0] for a in attempts(out) if a[2] == "done"]
    assert sorted(done) == sorted(set(done)) and len(done) == 8  # no case ran twice


def test_an_interrupt_is_not_swallowed_while_a_case_timeout_is_computed(tmp_path, monkeypatch):
    # SIGTERM arriving while the trajectory is read used to end in `except Exception` there:
    # the campaign ran on to its end instead of stopping.
    from cdpr_tools import trajectory

    def interrupted(path):
        raise campaign_run.Interrupted()
    monkeypatch.setattr(trajectory, "load", interrupted)
    campaign = campaign_mod.load_campaign(write_campaign(tmp_path))
    campaign.timeout_s = None
    with pytest.raises(campaign_run.Interrupted):
        campaign_run._case_timeout(campaign.cases[0], campaign)


@needs_simulate
def test_a_case_whose_worker_is_killed_runs_once_more(tmp_path):
    path = write_campaign(tmp_path, duration_s=15)
    campaign = campaign_mod.load_campaign(path)
    campaign.cases = campaign.cases[:3]
    store = campaign_mod.Store(str(tmp_path))
    cluster, client = campaign_run.start_cluster(2)
    killed = {}
    marker = tmp_path / "killed_tasks"

    def kill_if_running(dask_worker=None):
        # On the worker: dies only while a case runs there, after writing which one (a check
        # from the client could see a case that ends before the kill arrives).
        keys = [ts.key for ts in dask_worker.state.executing]
        if keys:
            marker.write_text("\n".join(keys))
            os.kill(os.getpid(), signal.SIGKILL)
        return keys

    def kill_one():
        while not killed:
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                time.sleep(0.2)  # mid-case
                try:
                    client.run(kill_if_running, workers=[busy[0]])
                except Exception:  # the worker died answering: the kill went through
                    pass
                if marker.exists():
                    killed["tasks"] = set(marker.read_text().split())
            time.sleep(0.05)

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    # And on the same cluster: a case that outlives its timeout, twice.
    slow_dir = tmp_path / "slow"
    slow_dir.mkdir()
    slow = campaign_mod.load_campaign(write_campaign(slow_dir, duration_s=3600, timeout_s=3))
    slow.cases = slow.cases[:1]
    slow_store = campaign_mod.Store(str(slow_dir))
    try:
        campaign_run.Runner(campaign, store, client, SIMULATE, report=lambda text: None).run()
        campaign_run.Runner(slow, slow_store, client, SIMULATE, report=lambda text: None).run()
    finally:
        client.close()
        cluster.close()
    (timed_out,) = slow_store.rows(slow)
    slow_store.close()
    assert timed_out["status"] == "failed" and timed_out["attempts"] == 2
    assert timed_out["reason"] == "timed out after 3 s"
    assert timed_out["summary"]["stopped_by"] == "SIGTERM"  # its summary so far is kept
    rows = store.rows(campaign)
    tries = store.attempts()
    store.close()
    assert killed
    assert [r["status"] for r in rows] == ["done"] * 3
    retried = [r for r in rows if r["attempts"] == 2]
    assert len(retried) == 1
    assert "cdpr-case-%s-1" % retried[0]["case_id"] in killed["tasks"]
    first = [a for a in tries if a["case_id"] == retried[0]["case_id"]]
    assert [a["outcome"] for a in first] == ["failed", "done"]
    assert first[0]["reason"].startswith("worker died")
    # The killed worker's simulation did not run on (it dies with its worker).
    time.sleep(1.0)
    leftover = subprocess.run(["pgrep", "-f", "cdpr_simulate --trajectory " + DATA],
                              capture_output=True, text=True)
    assert leftover.stdout.strip() == ""


@pytest.mark.parametrize("edit, expected", [
    (("  seeds: [1, 2]", "  seeds: [1, 1]"), "campaign.seeds = [1, 1]: lists an entry twice"),
    (("  variants: [method, constant-radius]", "  variants: [method, no-such-idea]"),
     'campaign.variants = "no-such-idea": each variant must be one of method'),
    (("  layers: 1", "  layers: 1.5"), "campaign.layers = 1.5: must be an integer"),
    (("  duration_s: 15", "  duration_s: -1"), "campaign.duration_s = -1"),
    (("  light_barrier_rate: 0\n", ""), "campaign.light_barrier_rate is missing"),
    (("trajectories: [", "trajectories: [/nonexistent/x.yaml, "),
     'campaign.trajectories = "/nonexistent/x.yaml": no such file'),
    (("campaign:", "campaign: &a\n  x: *a\ny:"), "aliases are not allowed"),
    (("campaign:", "- campaign:"), "no 'campaign:' section"),
])
def test_a_bad_campaign_file_is_one_line_and_exit_2(tmp_path, edit, expected):
    path = write_campaign(tmp_path)
    text = open(path).read()
    assert edit[0] in text
    with open(path, "w") as out:
        out.write(text.replace(edit[0], edit[1], 1))
    result = run_tool(path, "-o", str(tmp_path / "out"), timeout=30)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and expected in result.stderr, result.stderr
    assert path in result.stderr
    assert not os.path.exists(str(tmp_path / "out"))


def test_help_says_what_it_does():
    result = run_tool("--help", timeout=30)
    assert result.returncode == 0
    for text in ("CAMPAIGN.yaml", "--scheduler", "--workers", "results.sqlite", "LocalCluster"):
        assert text in result.stdout, text


def test_bad_command_lines_are_one_line_and_exit_2(tmp_path):
    path = write_campaign(tmp_path)
    for args, expected in ((["/nonexistent/campaign.yaml", "-o", str(tmp_path / "o")], "cannot read"),
                           ([str(tmp_path), "-o", str(tmp_path / "o")], "is a directory"),
                           ([path], "-o"), ([path, "-o", str(tmp_path / "o"), "--workers", "0"],
                                            "--workers 0"),
                           ([path, "-o", path], "is not a directory")):
        result = run_tool(*args, timeout=30)
        assert result.returncode == 2, args
        assert result.stderr.count("\n") == 1 and expected in result.stderr, (args, result.stderr)
