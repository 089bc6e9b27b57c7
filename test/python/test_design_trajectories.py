"""tools/design_trajectories: every curve it writes passes the controller's checks, the same seed
gives the same curves, bad arguments give one clear line and exit 2, never an endless loop, an
output directory holds exactly one run.

The written curves are checked with this file's own math: the periodic cubic spline through
the file's points by chord length solved here, its length, curvature and crossings computed
here, the limits and the workspace read from their YAML files; not with the generator's
module (cdpr_tools.design, cdpr_tools.trajectory)."""
import csv
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml

from conftest import ROOT, TOOLS_DIR
from cdpr_tools import design, trajectory

TOOL = os.path.join(TOOLS_DIR, "design_trajectories")
GEOMETRY = os.path.join(ROOT, "config", "geometry", "reference.yaml")
LIMITS_FILE = os.path.join(ROOT, "config", "trajectory_limits.yaml")
# The files the C++ gtest test_control_generated_trajectories loads, and how they were made.
GENERATED = os.path.join(ROOT, "test", "data", "generated_trajectories")
GENERATED_ARGS = ["--count", "6", "--seed", "2026", "--no-previews"]


def run(*args, timeout=120):
    return subprocess.run([sys.executable, TOOL] + list(args), capture_output=True, text=True,
                          timeout=timeout)


def limits(path=LIMITS_FILE):
    with open(path) as stream:
        return yaml.safe_load(stream)["trajectory_limits"]


def workspace_of(path):
    with open(path) as stream:
        return yaml.safe_load(stream)["workspace"]


class Spline:
    """The periodic cubic spline through p_0 .. p_{n-1} (and back to p_0) with knots at the
    cumulative chord lengths: C2, so the second derivatives M_i solve the cyclic system
    h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1}), d_i the slope
    of chord i; solved here densely."""

    def __init__(self, points):
        p = np.asarray(points, dtype=float)
        n = len(p)
        chord = np.roll(p, -1, axis=0) - p
        h = np.linalg.norm(chord, axis=1)
        slope = chord / h[:, None]
        a = np.zeros((n, n))
        for i in range(n):
            a[i, (i - 1) % n] += h[i - 1]
            a[i, i] += 2.0 * (h[i - 1] + h[i])
            a[i, (i + 1) % n] += h[i]
        self.m = np.linalg.solve(a, 6.0 * (slope - np.roll(slope, 1, axis=0)))
        self.p, self.h = p, h
        self.knots = np.concatenate([[0.0], np.cumsum(h)])
        self.period = self.knots[-1]

    def at(self, count):
        """Position, first and second derivative at `count` parameters evenly spread."""
        t = np.linspace(0.0, self.period, count, endpoint=False)
        i = np.minimum(np.searchsorted(self.knots, t, side="right") - 1, len(self.p) - 1)
        j = (i + 1) % len(self.p)
        h = self.h[i][:, None]
        u = (t - self.knots[i])[:, None]
        w = h - u
        mi, mj, pi, pj = self.m[i], self.m[j], self.p[i], self.p[j]
        ci, cj = pi / h - mi * h / 6.0, pj / h - mj * h / 6.0
        pos = mi * w ** 3 / (6.0 * h) + mj * u ** 3 / (6.0 * h) + ci * w + cj * u
        d1 = -mi * w ** 2 / (2.0 * h) + mj * u ** 2 / (2.0 * h) - ci + cj
        d2 = mi * w / h + mj * u / h
        return pos, d1, d2


def polyline_length(xy):
    return float(np.sum(np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1)))


def crossings(xy):
    """Proper crossings of the closed polyline through xy: every pair of non-adjacent segments
    (no grid, no pruning)."""
    a, b = xy, np.roll(xy, -1, axis=0)
    n = len(a)
    count = 0
    for i in range(n - 2):
        j = np.arange(i + 2, n if i > 0 else n - 1)
        d, e, w = b[i] - a[i], b[j] - a[j], a[j] - a[i]
        den = d[0] * e[:, 1] - d[1] * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
            t = (w[:, 0] * d[1] - w[:, 1] * d[0]) / den
        count += int(np.sum((den != 0.0) & (s >= 0) & (s < 1) & (t >= 0) & (t < 1)))
    return count


def measured(path):
    """The file's section and its curve measured here: length, smallest radius of curvature,
    smallest |dC/du|, crossings, and the dense curve."""
    with open(path) as stream:
        section = yaml.safe_load(stream)["trajectory"]
    spline = Spline(section["points"])
    pos, d1, d2 = spline.at(20000)
    speed = np.linalg.norm(d1, axis=1)
    cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    with np.errstate(divide="ignore"):
        radius = np.where(cross > 0.0, speed ** 3 / cross, np.inf)
    coarse, _, _ = spline.at(2000)
    return section, {"length_m": polyline_length(pos), "min_radius_m": float(np.min(radius)),
                     "min_parametric_speed": float(np.min(speed)),
                     "self_intersections": crossings(coarse), "xy": pos}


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


def test_the_own_spline_is_a_circle_on_a_circle():
    # The test's math checked on a known curve: 24 points of a unit circle.
    angles = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
    pos, d1, d2 = Spline(np.c_[np.cos(angles), np.sin(angles)]).at(20000)
    assert abs(polyline_length(pos) - 2.0 * math.pi) < 2e-3
    assert np.all(np.abs(np.linalg.norm(pos, axis=1) - 1.0) < 1e-3)
    radius = np.linalg.norm(d1, axis=1) ** 3 / np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    assert np.all(np.abs(radius - 1.0) < 1e-2)
    t = np.linspace(0.0, 2.0 * math.pi, 64, endpoint=False)
    eight, _, _ = Spline(np.c_[np.sin(t), np.sin(t) * np.cos(t)]).at(2000)
    assert crossings(pos[::10]) == 0 and crossings(eight) == 1


def test_every_written_file_passes_the_checks(small_run):
    out, result = small_run
    ws = workspace_of(GEOMETRY)
    lim = limits()
    margin = lim["workspace_margin_m"]
    files = sorted(f for f in os.listdir(out) if f.endswith(".yaml"))
    assert files == ["trajectory_%03d.yaml" % k for k in range(1, 6)]
    for name in files:
        section, m = measured(os.path.join(out, name))
        assert abs(m["length_m"] - 28.0) <= 0.01
        assert m["self_intersections"] >= max(2, lim["min_self_intersections"])
        assert m["min_radius_m"] >= 0.30 - 1e-3  # the tool's default --min-radius
        assert m["min_parametric_speed"] >= lim["min_parametric_speed"]
        xy = m["xy"]
        assert np.all(xy[:, 0] >= ws["x"][0] + margin) and np.all(xy[:, 0] <= ws["x"][1] - margin)
        assert np.all(xy[:, 1] >= ws["y"][0] + margin) and np.all(xy[:, 1] <= ws["y"][1] - margin)
        assert section["speed"] == 0.03 and section["layers"] == 146
        assert section["first_layer_height"] == 1.0 and section["layer_rise"] == 0.0
        # The scores in the file are the curve's, recomputed here.
        scores = section["scores"]
        assert scores["self_intersections"] == m["self_intersections"]
        assert abs(scores["length_m"] - m["length_m"]) < 1e-3
        assert abs(scores["min_radius_m"] - m["min_radius_m"]) < 1e-3
        assert abs(scores["time_per_layer_s"] - m["length_m"] / 0.03) < 0.1
        border = min(np.min(xy[:, 0] - ws["x"][0]), np.min(ws["x"][1] - xy[:, 0]),
                     np.min(xy[:, 1] - ws["y"][0]), np.min(ws["y"][1] - xy[:, 1]))
        assert abs(scores["border_distance_m"] - border) < 1e-3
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
        section, m = measured(str(tmp_path / "out" / ("trajectory_%03d.yaml" % k)))
        xy = m["xy"]
        assert xy[:, 0].min() >= 0.05 and xy[:, 0].max() <= 2.45
        assert xy[:, 1].min() >= 0.05 and xy[:, 1].max() <= 1.95
        assert abs(m["length_m"] - 14.0) <= 0.01
        assert m["min_radius_m"] >= 0.2 - 1e-3
        assert section["first_layer_height"] == 0.9


def test_the_limits_are_the_file_the_controllers_loader_reads():
    # config/trajectory_limits.yaml is read by the C++ loader too (its TrajectoryChecks
    # defaults: test_control_trajectory_limits checks them against this file).
    lim = limits()
    assert design.WORKSPACE_MARGIN_M == lim["workspace_margin_m"]
    assert design.LOADER_MIN_RADIUS_M == lim["min_radius_of_curvature_m"]
    assert design.LOADER_MIN_PARAMETRIC_SPEED == lim["min_parametric_speed"]
    assert design.MIN_SELF_INTERSECTIONS == lim["min_self_intersections"]
    assert design.SPEED_RANGE_M_S == tuple(lim["speed_m_s"])
    assert design.LAYERS_RANGE == (1, lim["max_layers"])


def test_the_tool_follows_the_limits_file(tmp_path):
    # The limits file of another configuration directory (as the controller's loader finds it
    # through CDPR_PRINTER_CONFIG_DIR): a wider margin is kept, a bad value is one line.
    config = tmp_path / "config"
    config.mkdir()
    text = open(LIMITS_FILE).read()
    assert "workspace_margin_m: 0.05 " in text
    (config / "trajectory_limits.yaml").write_text(text.replace("workspace_margin_m: 0.05 ",
                                                                "workspace_margin_m: 0.25 "))
    env = dict(os.environ, CDPR_PRINTER_CONFIG_DIR=str(config))
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, TOOL, "--count", "2", "--seed", "4", "--no-previews",
                             "-o", str(out)], capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0, result.stderr
    assert "margin 0.25 m" in result.stdout
    ws = workspace_of(GEOMETRY)
    for k in (1, 2):
        xy = measured(str(out / ("trajectory_%03d.yaml" % k)))[1]["xy"]
        assert np.all(xy[:, 0] >= ws["x"][0] + 0.25) and np.all(xy[:, 0] <= ws["x"][1] - 0.25)
        assert np.all(xy[:, 1] >= ws["y"][0] + 0.25) and np.all(xy[:, 1] <= ws["y"][1] - 0.25)
    (config / "trajectory_limits.yaml").write_text(text.replace("max_layers: 100000", "max_layers: 0"))
    result = subprocess.run([sys.executable, TOOL, "-o", str(tmp_path / "bad")], capture_output=True,
                            text=True, timeout=120, env=env)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "trajectory_limits.max_layers = 0: must be an integer" in lines[0]
    assert str(config / "trajectory_limits.yaml") in lines[0]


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


def test_an_earlier_run_is_replaced_only_with_force(tmp_path):
    out = tmp_path / "run"
    assert run("--count", "3", "--seed", "5", "-o", str(out)).returncode == 0
    edited = out / "trajectory_001.yaml"
    edited.write_text(edited.read_text() + "# the artist's note\n")
    before = {f: (out / f).read_bytes() for f in os.listdir(out)}
    result = run("--count", "2", "--seed", "6", "--no-previews", "-o", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("design_trajectories: error: -o %s: holds an"
                                                   " earlier run (8 files" % out), lines
    assert "--force replaces it" in lines[0]
    assert {f: (out / f).read_bytes() for f in os.listdir(out)} == before
    result = run("--count", "2", "--seed", "6", "--no-previews", "--force", "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert sorted(os.listdir(out)) == ["contact_sheet.png", "scores.csv", "trajectory_001.yaml",
                                       "trajectory_002.yaml"]
    with open(str(out / "scores.csv")) as stream:
        assert [r["file"] for r in csv.DictReader(stream)] == ["trajectory_001.yaml",
                                                               "trajectory_002.yaml"]
    assert "the artist's note" not in edited.read_text() and "seed 6" in edited.read_text()


def test_a_directory_holding_other_files_is_refused_even_with_force(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me\n")
    (out / "trajectory_001.yaml").write_text("an earlier curve\n")
    for extra in ([], ["--force"]):
        result = run(*(["--count", "1", "--no-previews", "-o", str(out)] + extra))
        assert result.returncode == 2
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and "-o %s: holds notes.txt, which a run of design_trajectories" \
            " does not write" % out in lines[0], lines
    assert sorted(os.listdir(out)) == ["notes.txt", "trajectory_001.yaml"]
    # A failed design (an impossible length) leaves an earlier run as it was.
    shutil.rmtree(str(out))
    assert run("--count", "1", "--no-previews", "-o", str(out)).returncode == 0
    before = sorted(os.listdir(out))
    assert run("--length", "200", "--count", "1", "--force", "-o", str(out),
               timeout=300).returncode == 2
    assert sorted(os.listdir(out)) == before
