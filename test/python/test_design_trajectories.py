"""tools/design_trajectories: every curve it writes passes the controller's checks, the same seed
gives the same curves, bad arguments give one clear line and exit 2, never an endless loop."""
import csv
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from conftest import ROOT, TOOLS_DIR
from cdpr_tools import design, trajectory

TOOL = os.path.join(TOOLS_DIR, "design_trajectories")
GEOMETRY = os.path.join(ROOT, "config", "geometry", "reference.yaml")
# The files the C++ gtest test_control_generated_trajectories loads, and how they were made.
GENERATED = os.path.join(ROOT, "test", "data", "generated_trajectories")
GENERATED_ARGS = ["--count", "6", "--seed", "2026", "--no-previews"]


def run(*args, timeout=120):
    return subprocess.run([sys.executable, TOOL] + list(args), capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("designs")
    result = run("--count", "5", "--seed", "11", "-o", str(out))
    assert result.returncode == 0, result.stderr
    return out, result


def test_help_names_every_option():
    result = run("--help")
    assert result.returncode == 0
    for option in ("--count", "--seed", "--output", "--length", "--geometry", "--speed",
                   "--layers", "--min-radius"):
        assert option in result.stdout


def test_every_written_file_passes_the_checks(small_run):
    out, result = small_run
    workspace = design.load_workspace(GEOMETRY)
    files = sorted(f for f in os.listdir(out) if f.endswith(".yaml"))
    assert files == ["trajectory_%03d.yaml" % k for k in range(1, 6)]
    for name in files:
        t = trajectory.load(os.path.join(out, name))
        curve = t["curve"]
        assert abs(curve.length() - 28.0) <= design.LENGTH_TOLERANCE_M
        assert curve.self_intersections() >= 2
        assert np.min(curve.curvature_radius()) >= design.DEFAULT_MIN_RADIUS_M
        assert curve.min_speed() >= design.LOADER_MIN_PARAMETRIC_SPEED
        _, xy = curve.sample(20000)
        assert np.all(xy[:, 0] >= workspace.x[0] + design.WORKSPACE_MARGIN_M)
        assert np.all(xy[:, 0] <= workspace.x[1] - design.WORKSPACE_MARGIN_M)
        assert np.all(xy[:, 1] >= workspace.y[0] + design.WORKSPACE_MARGIN_M)
        assert np.all(xy[:, 1] <= workspace.y[1] - design.WORKSPACE_MARGIN_M)
        assert t["speed"] == 0.03 and t["layers"] == 146
        assert t["first_layer_height"] == 1.0 and t["layer_rise"] == 0.0
        # The scores in the file are the curve's, recomputed independently here.
        scores = t["scores"]
        assert scores["self_intersections"] == curve.self_intersections()
        assert abs(scores["length_m"] - curve.length()) < 1e-3
        assert abs(scores["min_radius_m"] - np.min(curve.curvature_radius())) < 1e-3
        assert abs(scores["time_per_layer_s"] - curve.length() / 0.03) < 0.1
        assert os.path.getsize(os.path.join(out, name.replace(".yaml", ".png"))) > 10000
    with open(os.path.join(out, "scores.csv")) as stream:
        rows = list(csv.DictReader(stream))
    assert [r["file"] for r in rows] == files
    assert all(int(r["self_intersections"]) >= 2 for r in rows)
    assert os.path.getsize(os.path.join(out, "contact_sheet.png")) > 10000
    assert "5 curves of 28.00 m" in result.stdout and "contact sheet:" in result.stdout


def test_same_seed_same_curves_and_prefix_stable(tmp_path, small_run):
    out, _ = small_run
    again = tmp_path / "again"
    assert run("--count", "3", "--seed", "11", "--no-previews", "-o", str(again)).returncode == 0
    for k in range(1, 4):
        name = "trajectory_%03d.yaml" % k
        assert (again / name).read_text() == (out / name).read_text()
    other = tmp_path / "other"
    assert run("--count", "3", "--seed", "12", "--no-previews", "-o", str(other)).returncode == 0
    assert (other / "trajectory_001.yaml").read_text() != (out / "trajectory_001.yaml").read_text()


def test_the_cpp_gtest_data_is_what_the_tool_writes(tmp_path):
    # test_control_generated_trajectories loads these files in the controller's validation: they
    # must be the tool's current output, or that gtest checks an old generator.
    result = run(*(GENERATED_ARGS + ["-o", str(tmp_path)]))
    assert result.returncode == 0, result.stderr
    committed = sorted(f for f in os.listdir(GENERATED) if f.endswith((".yaml", ".csv")))
    assert len(committed) == 7
    for name in committed:
        assert (tmp_path / name).read_text() == open(os.path.join(GENERATED, name)).read(), (
            "regenerate: tools/design_trajectories %s -o test/data/generated_trajectories"
            % " ".join(GENERATED_ARGS))


@pytest.mark.parametrize("args, message", [
    (["--count", "0"], "--count 0: must be between 1 and 10000"),
    (["--count", "x"], "argument --count: invalid int value: 'x'"),
    (["--length", "-3"], "--length -3: must be > 0"),
    (["--speed", "0.5"], "--speed 0.5: the controller accepts speeds in [0.001, 0.2] m/s"),
    (["--layers", "0"], "--layers 0: the controller accepts 1 to 100000 layers"),
    (["--min-radius", "0.05"], "--min-radius 0.05: below 0.10 m the controller's loader"),
    (["--geometry", "/nonexistent.yaml"], "/nonexistent.yaml: cannot read the geometry"),
])
def test_bad_arguments_say_which_and_why(tmp_path, args, message):
    result = run(*(args + ["-o", str(tmp_path / "out")]))
    assert result.returncode == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_missing_output_is_an_error():
    result = run("--count", "1")
    assert result.returncode == 2 and "-o/--output" in result.stderr


def test_bad_workspace_names_file_key_and_value(tmp_path):
    bad = tmp_path / "g.yaml"
    bad.write_text("workspace: {x: [1.0, -1.0], y: [-1, 1], z: [0.5, 1.5]}\n")
    result = run("--geometry", str(bad), "-o", str(tmp_path / "out"))
    assert result.returncode == 2
    assert "%s: workspace.x = [1.0, -1.0]: min must be below max" % bad in result.stderr


@pytest.mark.parametrize("length, reason", [(200.0, "too large for the workspace"),
                                            (3.0, "turn tighter than the minimum radius")])
def test_impossible_length_is_a_clear_error_not_an_endless_loop(tmp_path, length, reason):
    result = run("--length", str(length), "--count", "2", "-o", str(tmp_path), timeout=60)
    assert result.returncode == 2
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith("design_trajectories: error: --length %g: no curve after" % length)
    assert reason in line and "workspace x [-1.8, 1.8] y [-1.8, 2.2]" in line
    # It says which lengths would work.
    lo, hi = (float(v) for v in re.search(r"lengths from ([\d.]+) to ([\d.]+) m", line).groups())
    assert lo < 28.0 < hi


def test_a_smaller_room_gives_curves_that_fit_it(tmp_path):
    geometry = tmp_path / "small.yaml"
    geometry.write_text("workspace: {x: [0.0, 2.5], y: [0.0, 2.0], z: [0.6, 1.8],"
                        " nominal_height: 0.9}\n")
    result = run("--geometry", str(geometry), "--length", "14", "--count", "2",
                 "--min-radius", "0.2", "--no-previews", "-o", str(tmp_path / "out"))
    assert result.returncode == 0, result.stderr
    for k in (1, 2):
        t = trajectory.load(str(tmp_path / "out" / ("trajectory_%03d.yaml" % k)))
        _, xy = t["curve"].sample(20000)
        assert xy[:, 0].min() >= 0.05 and xy[:, 0].max() <= 2.45
        assert xy[:, 1].min() >= 0.05 and xy[:, 1].max() <= 1.95
        assert abs(t["curve"].length() - 14.0) <= design.LENGTH_TOLERANCE_M
        assert np.min(t["curve"].curvature_radius()) >= 0.2
        assert t["first_layer_height"] == 0.9


def test_margin_and_cusp_bound_are_the_controllers():
    header = open(os.path.join(ROOT, "include", "cdpr_printer", "control", "trajectory.h")).read()
    margin = float(re.search(r"workspace_margin_m = ([\d.]+);", header).group(1))
    radius = float(re.search(r"min_radius_of_curvature_m = ([\d.]+);", header).group(1))
    crossings = int(re.search(r"min_self_intersections = (\d+);", header).group(1))
    assert (margin, radius, crossings) == (design.WORKSPACE_MARGIN_M, design.LOADER_MIN_RADIUS_M,
                                           design.MIN_SELF_INTERSECTIONS)


def test_fast_crossings_match_the_reference_search():
    rng = np.random.default_rng(3)
    curves = [trajectory.load(os.path.join(ROOT, "config", "trajectories", "default.yaml"))["curve"]]
    for _ in range(4):
        t = np.linspace(0.0, 2.0 * math.pi, 40, endpoint=False)
        z = sum(rng.normal() * np.exp(1j * (n * t + rng.uniform(0, 6.3))) / abs(n)
                for n in (-3, -2, 1, 2, 4))
        curves.append(trajectory.Curve(np.c_[z.real, z.imag]))
    for curve in curves:
        _, xy = curve.sample(1500)
        closed = np.vstack([xy, xy[:1]])
        pairs, points, angles = trajectory.crossings(closed)
        assert [tuple(p) for p in pairs.tolist()] == trajectory.polyline_crossings(closed)
        assert len(points) == len(angles) and np.all((angles >= 0) & (angles <= 90))


def test_extra_keys_are_written_on_one_line(tmp_path):
    path = str(tmp_path / "t.yaml")
    extra = {"scores": {"key_%02d" % k: 1.0 / (k + 1) for k in range(12)}}
    angles = np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)
    trajectory.dump(path, "x", np.c_[np.cos(angles), np.sin(angles)], extra=extra)
    lines = open(path).read().splitlines()
    assert lines[-1].startswith("  scores: {key_00: 1.0,") and lines[-1].endswith("}")
    assert yaml.safe_load(open(path))["trajectory"]["scores"] == extra["scores"]
