"""scripts/check_launch_args.py: a launch argument the file does not declare is refused."""
import os
import subprocess
import sys

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(TOP, "scripts", "check_launch_args.py")
DEMO = os.path.join(TOP, "launch", "demo.launch")


def run(*args):
    return subprocess.run([sys.executable, SCRIPT] + list(args), capture_output=True, text=True)


def test_declared_arguments_and_options_pass():
    r = run(DEMO, "layers:=2", "speedup:=10", "--screen")
    assert r.returncode == 0, r.stderr


def test_a_misspelt_argument_is_refused_with_the_known_names():
    r = run(DEMO, "layer:=3")
    assert r.returncode == 2
    assert "unknown argument layer;" in r.stderr
    assert "layers, speedup" in r.stderr


def test_several_unknown_arguments_are_all_named():
    r = run(DEMO, "layer:=3", "layers:=1", "sped:=2")
    assert r.returncode == 2
    assert "unknown arguments layer, sped;" in r.stderr


def test_only_the_top_level_arguments_count():
    # sim.launch (included by demo.launch) declares rviz; demo.launch does not pass it on.
    r = run(DEMO, "rviz:=true")
    assert r.returncode == 2


def test_an_unreadable_launch_file_is_an_error(tmp_path):
    bad = tmp_path / "bad.launch"
    bad.write_text("<launch><arg name=")
    assert run(str(bad)).returncode == 1
    assert run(str(tmp_path / "missing.launch")).returncode == 1
