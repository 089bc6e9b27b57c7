"""The shared trajectory module against the shipped default trajectory and hand-made curves."""
import io
import math
import os

import numpy as np
import pytest

from conftest import ROOT
from cdpr_tools import trajectory
from cdpr_tools.progress import Progress

DEFAULT = os.path.join(ROOT, "config", "trajectories", "default.yaml")


def test_default_trajectory_matches_its_comment():
    t = trajectory.load(DEFAULT)
    curve = t["curve"]
    assert abs(curve.length() - 27.73) < 0.02
    assert curve.self_intersections() == 9
    assert abs(np.min(curve.curvature_radius()) - 0.86) < 0.01


def test_circle_is_a_circle():
    angles = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
    curve = trajectory.Curve(np.c_[np.cos(angles), np.sin(angles)])
    assert abs(curve.length() - 2.0 * math.pi) < 2e-3
    radius = curve.curvature_radius()
    assert np.all(np.abs(radius - 1.0) < 1e-2)  # 24 knots: the cubic is within 0.6 %
    assert curve.self_intersections() == 0
    d, _ = curve.distance([[0.0, 0.0], [2.0, 0.0]])
    assert np.allclose(d, [1.0, 1.0], atol=1e-3)


def test_figure_eight_crosses_once():
    t = np.linspace(0.0, 2.0 * math.pi, 32, endpoint=False)
    curve = trajectory.Curve(np.c_[np.sin(t), np.sin(t) * np.cos(t)])
    assert curve.self_intersections() == 1


def test_dump_then_load_round_trips(tmp_path):
    points = trajectory.load(DEFAULT)["points"]
    path = str(tmp_path / "t.yaml")
    trajectory.dump(path, 'a "quoted" name', points, layers=3, comment="made by a test")
    again = trajectory.load(path)
    assert again["name"] == 'a "quoted" name' and again["layers"] == 3
    assert np.allclose(np.asarray(again["points"]), np.asarray(points), atol=5e-5)


@pytest.mark.parametrize("text, message", [
    ("nothing: 1\n", "no 'trajectory:' section"),
    ("trajectory: {name: a, points: [[0,0],[1,0],[1,1]], speed: 0.03, layers: 1,"
     " first_layer_height: 1.0, layer_rise: 0.0}\n", "at least 4 points"),
    ("trajectory: {name: a, points: [[0,0],[1,0],[1,1],[0,1]], speed: -1, layers: 1,"
     " first_layer_height: 1.0, layer_rise: 0.0}\n", "trajectory.speed = -1"),
    ("trajectory: {name: a, points: [[0,0],[1,0],[1,1],[0,1]], speed: 0.03, layers: 1.5,"
     " first_layer_height: 1.0, layer_rise: 0.0}\n", "trajectory.layers = 1.5"),
    ("trajectory: {name: a, points: [[0,0],[1,0],[1,1],[0,1]], speed: 0.03, layers: 1}\n",
     "trajectory.first_layer_height is missing"),
])
def test_bad_files_say_the_key_and_why(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(trajectory.TrajectoryError) as error:
        trajectory.load(str(path))
    assert message in str(error.value) and str(path) in str(error.value)


def test_progress_reports_each_tenth_when_not_a_terminal():
    out = io.StringIO()
    bar = Progress(200, "work", stream=out)
    for _ in range(200):
        bar.update()
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 11 and lines[0].startswith("work   0 %") and lines[-1].startswith("work 100 %")
