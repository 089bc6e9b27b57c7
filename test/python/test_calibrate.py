"""calibrate: the reference machine measured by a simulated theodolite (1 mm on the distance,
5" on the angles), turned and shifted, is recovered in the world frame; inconsistent input is
refused with one line naming what is wrong; the output loads in the C++ core, and the output
file is replaced only by a geometry the core has read back (its mode kept, symlinks written
through, anything but a regular file refused)."""
import copy
import json
import math
import os
import shutil
import stat
import subprocess
import sys

import numpy as np
import pytest
import yaml

from conftest import ROOT, TOOLS_DIR
from cdpr_tools import calibration

TOOL = os.path.join(TOOLS_DIR, "calibrate")
REFERENCE = os.path.join(ROOT, "config", "geometry", "reference.yaml")
EXAMPLE = os.path.join(ROOT, "config", "calibration", "example_measurements.yaml")


def template():
    return calibration.read_template(REFERENCE)


def truth():
    return calibration.canonical_geometry(template()[0])


def measure(yaw_deg, position, seed, **noise):
    noise.setdefault("range_noise_m", calibration.RANGE_NOISE_M)
    noise.setdefault("angle_noise_rad", calibration.ANGLE_NOISE_RAD)
    return calibration.synthesize(truth(), position, math.radians(yaw_deg), 0.0,
                                  np.random.default_rng(seed), **noise)


def run_tool(*args):
    return subprocess.run([sys.executable, TOOL] + list(args), capture_output=True, text=True,
                          timeout=120)


def write(tmp_path, document, name="m.yaml"):
    path = str(tmp_path / name)
    with open(path, "w") as stream:
        stream.write(calibration.measurements_text(document))
    return path


def dump(tmp_path, document):
    """Any document, as it is (the writer of measurement files keeps only known keys)."""
    path = str(tmp_path / "m.yaml")
    with open(path, "w") as stream:
        yaml.safe_dump(document, stream, default_flow_style=None)
    return path


def core_tool():
    build = os.environ.get("CDPR_BUILD_DIR") or os.path.join(ROOT, "build")
    path = os.path.join(build, "devel", "lib", "cdpr_printer", "cdpr_kinematics")
    assert os.access(path, os.X_OK), "cdpr_kinematics not built: %s (set CDPR_BUILD_DIR)" % path
    return path


def anchor_errors(result, expected):
    errors = []
    for (name, a, a0), (true_name, true_a, true_a0) in zip(result.anchors, expected["cables"]):
        assert name == true_name
        errors.extend([np.linalg.norm(a - true_a), np.linalg.norm(a0 - true_a0)])
    return np.array(errors)


def check_recovered(result, expected):
    errors = anchor_errors(result, expected)
    # Each anchor is the mean of two sightings (0.7 mm along the line of sight) in a frame
    # known to +-0.25 mrad: over random set-ups the worst of the 8 anchors exceeds 2 mm in
    # about 1 in 5 (README); their RMS stays well under it.
    assert math.sqrt(np.mean(errors ** 2)) < 0.002, errors
    assert np.max(errors) < 0.003, errors
    for name in calibration.WALLS:
        normal, d, _ = result.walls[name]
        true_normal, true_d = expected["walls"][name]
        assert abs(d - true_d) < 0.002, (name, d, true_d)
        assert math.acos(min(1.0, float(normal @ true_normal))) < 0.001, (name, normal)


@pytest.mark.parametrize("yaw_deg, position, seed", [
    (0.0, (0.0, 0.0, 1.50), 1),
    (35.0, (0.8, -0.6, 1.35), 2),
    (95.0, (-0.7, 0.9, 1.62), 3),
    (180.0, (0.3, 1.2, 1.45), 4),
    (-120.0, (-1.1, -0.4, 1.28), 5),
    (250.0, (1.0, 0.5, 1.70), 6),
])
def test_turned_and_shifted_measurements_recover_the_reference(yaw_deg, position, seed):
    _, _, names, distances = template()
    document = measure(yaw_deg, position, seed)
    result = calibration.calibrate(calibration.parse_measurements(document, "m.yaml", names),
                                   distances)
    check_recovered(result, truth())
    # The theodolite is found where it stood, turned as it was.
    assert np.linalg.norm(result.translation - np.array(position)) < 0.002
    assert abs(calibration._wrap(result.yaw - math.radians(yaw_deg))) < 0.001


def test_without_noise_only_the_rounding_remains():
    _, _, names, distances = template()
    document = measure(140.0, (0.4, -0.3, 1.5), 7, range_noise_m=0.0, angle_noise_rad=0.0)
    result = calibration.calibrate(calibration.parse_measurements(document, "m.yaml", names),
                                   distances)
    assert np.max(anchor_errors(result, truth())) < 2e-4


def test_reference_in_the_calibration_frame_is_only_turned():
    # The reference's WEST normal has a y component (0.0015): its canonical form is the same
    # machine turned about the origin, every wall at the same distance from it.
    reference = template()[0]
    canonical = truth()
    assert np.allclose(canonical["walls"]["WEST"][0], [1.0, 0.0, 0.0], atol=1e-12)
    for name in calibration.WALLS:
        assert canonical["walls"][name][1] == pytest.approx(reference["walls"][name]["d"], abs=1e-5)
    turn = math.atan2(0.0015, 1.0)
    for (_, a, _), cable in zip(canonical["cables"], reference["cables"]):
        assert np.linalg.norm(a[:2]) == pytest.approx(np.linalg.norm(cable["A"][:2]), abs=1e-12)
        assert np.linalg.norm(a - np.array(cable["A"])) == pytest.approx(
            turn * np.linalg.norm(cable["A"][:2]), rel=1e-3)


def test_example_round_trips_and_loads_in_the_core(tmp_path):
    out = str(tmp_path / "geometry.yaml")
    run = run_tool(EXAMPLE, "-o", out)
    assert run.returncode == 0, run.stderr
    assert "read back by the core's loader" in run.stdout and ": OK" in run.stdout
    assert "summary:" in run.stdout and "residual" in run.stdout
    written = yaml.safe_load(open(out))
    reference = yaml.safe_load(open(REFERENCE))
    # Same keys, same order; every unmeasured value copied.
    assert list(written) == list(reference)
    for key in reference:
        if key not in ("cables", "walls"):
            assert written[key] == reference[key], key
    assert written["walls"]["EAST_window"] == reference["walls"]["EAST_window"]
    assert [c["name"] for c in written["cables"]] == [c["name"] for c in reference["cables"]]
    expected = truth()
    for cable, (_, a, a0) in zip(written["cables"], expected["cables"]):
        assert np.linalg.norm(np.array(cable["A"]) - a) < 0.002, cable
        assert np.linalg.norm(np.array(cable["A0"]) - a0) < 0.002, cable
    for name in calibration.WALLS:
        normal, d = expected["walls"][name]
        assert abs(written["walls"][name]["d"] - d) < 0.002
        assert math.acos(min(1.0, float(np.dot(written["walls"][name]["normal"], normal)))) < 0.001
    # The core answers an IK request with the calibrated geometry.
    answer = subprocess.run([core_tool(), "--config", out], capture_output=True, text=True,
                            input=json.dumps({"op": "ik", "pose": [0.0, 0.3, 1.0], "mass": 35.0})
                            + "\n", timeout=60)
    assert answer.returncode == 0, answer.stderr
    reply = json.loads(answer.stdout.splitlines()[0])
    assert "error" not in reply and len(reply["solutions"]) >= 1, reply


def test_example_is_what_its_header_says():
    # The shipped file is the generator's output (same seed, same noise), comments included.
    with open(EXAMPLE) as stream:
        assert stream.read() == calibration.example_text(template()[0])


def test_help():
    run = run_tool("--help")
    assert run.returncode == 0
    assert "usage: calibrate" in run.stdout and "--template" in run.stdout


def test_template_laid_out_otherwise_and_its_distances_place_the_origin(tmp_path):
    reference = yaml.safe_load(open(REFERENCE))
    moved = copy.deepcopy(reference)
    # The same room, the origin 0.30 m farther from the WEST wall: everything moves by -0.30 in x.
    moved["walls"]["WEST"] = {"normal": [1.0, 0.0, 0.0], "d": -2.90}
    path = str(tmp_path / "template.yaml")
    with open(path, "w") as stream:
        yaml.safe_dump(moved, stream, default_flow_style=False)
    out = str(tmp_path / "geometry.yaml")
    run = run_tool(write(tmp_path, measure(60.0, (0.2, 0.1, 1.5), 8)), "-o", out,
                   "--template", path)
    assert run.returncode == 0, run.stderr
    written = yaml.safe_load(open(out))
    assert written["walls"]["WEST"]["d"] == pytest.approx(-2.90, abs=1e-9)
    assert written["workspace"] == reference["workspace"]
    for cable, (_, a, _) in zip(written["cables"], truth()["cables"]):
        assert np.linalg.norm(np.array(cable["A"]) - (a - [0.30, 0.0, 0.0])) < 0.003


def mutated(change):
    document = measure(150.0, (0.5, -0.2, 1.4), 9)
    change(document)
    return document


def lift(points, dz):
    return [[p[0], p[1], p[2] + dz] for p in points]


def _swap_winch_and_pulley(d):
    cable = d["cables"]["cable3"]
    cable["winch"], cable["pulley"] = cable["pulley"], cable["winch"]


def _shift_winch(d, dx):
    for marker in d["cables"]["cable1"]["winch"].values():
        marker["position"][0] += dx


def _set(d, path, value):
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


ERROR_CASES = {
    "wall_not_vertical": (
        lambda d: d["walls"]["EAST"]["E2"][1].__setitem__(0, d["walls"]["EAST"]["E2"][1][0] + 0.02),
        "walls.EAST.E2: not vertical: leans"),
    "pulley_below_winch": (_swap_winch_and_pulley, "cables.cable3: the pulley (A at z ="),
    "missing_marker": (lambda d: d["cables"]["cable2"]["pulley"].pop("P2"),
                       "cables.cable2.pulley: 1 marker(s): two are needed"),
    "missing_wall": (lambda d: d["walls"].pop("NORTH"), "walls.NORTH: missing"),
    "missing_wall_mark": (lambda d: d["walls"]["WEST"].pop("W2"), "walls.WEST: 1 mark(s)"),
    "missing_cable": (lambda d: d["cables"].pop("cable4"), "cables.cable4: missing"),
    "missing_offset": (lambda d: d["cables"]["cable1"]["winch"]["W1"].pop("offset"),
                       "cables.cable1.winch.W1.offset: missing"),
    # Two markers fix a device's heading: an error across the line between them turns the
    # device (and is caught by the A-A0 alignment); along it or in height it is a residual.
    "marker_measured_wrong": (
        lambda d: d["cables"]["cable1"]["pulley"]["P1"]["position"].__setitem__(
            2, d["cables"]["cable1"]["pulley"]["P1"]["position"][2] + 0.02),
        "cables.cable1.pulley.P"),
    "winch_not_under_pulley": (lambda d: _shift_winch(d, 0.012),
                               "cables.cable1: the winch (A0) is 1"),
    "walls_swapped": (
        lambda d: d["walls"].update(EAST=d["walls"]["NORTH"], NORTH=d["walls"]["EAST"]),
        "walls.EAST: its normal is 90."),
    "unknown_key": (lambda d: _set(d, ["theodolite", "heigth"], 1.5),
                    "theodolite.heigth: unknown key"),
    "unknown_cable": (lambda d: _set(d, ["cables", "cable5"], d["cables"]["cable1"]),
                      "cables.cable5: unknown cable"),
    "unknown_wall": (lambda d: _set(d, ["walls", "SOUTH"], d["walls"]["WEST"]),
                     "walls.SOUTH: unknown key"),
    "quoted_number": (lambda d: _set(d, ["theodolite", "height"], "1.45"),
                      "theodolite.height = '1.45': not a number"),
    "not_a_number_in_a_point": (
        lambda d: d["cables"]["cable2"]["winch"]["W1"]["position"].__setitem__(2, "x"),
        "cables.cable2.winch.W1.position = ["),
    "short_point": (lambda d: _set(d, ["cables", "cable2", "winch", "W1", "offset"], [0.1, 0.2]),
                    "cables.cable2.winch.W1.offset = [0.1, 0.2]: must be [x, y, z] in m"),
    "height_out_of_range": (lambda d: _set(d, ["theodolite", "height"], -1.0),
                            "theodolite.height = -1.0: outside"),
    "mark_too_short": (lambda d: _set(d, ["walls", "NORTH", "N1"],
                                      [d["walls"]["NORTH"]["N1"][0],
                                       lift([d["walls"]["NORTH"]["N1"][0]], 0.2)[0]]),
                       "walls.NORTH.N1: its points span 0.200 m in height"),
}


@pytest.mark.parametrize("case", sorted(ERROR_CASES))
def test_inconsistent_input_is_refused_in_one_line(tmp_path, case):
    change, message = ERROR_CASES[case]
    path = dump(tmp_path, mutated(change))
    out = str(tmp_path / "geometry.yaml")
    run = run_tool(path, "-o", out)
    assert run.returncode == 2, (run.stdout, run.stderr)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("calibrate: %s: " % path), lines[0]
    assert message in lines[0], lines[0]
    assert not os.path.exists(out)
    if case == "marker_measured_wrong":
        assert ": residual 10." in lines[0] and "more than 5.0 mm" in lines[0], lines[0]
    if case == "not_a_number_in_a_point":
        assert "not a number: x" in lines[0], lines[0]


@pytest.mark.parametrize("text, message", [
    ("theodolite: {height: 1.5}\ntheodolite: {height: 1.6}\ncables: {}\nwalls: {}\n",
     "line 2: duplicate key 'theodolite'"),
    ("theodolite: {height: .nan}\ncables: {}\nwalls: {}\n", "theodolite.height = .nan: not a finite"),
    ("theodolite: [1.5\n", "not YAML"),
    ("- 1\n- 2\n", "must be a mapping"),
])
def test_malformed_files_are_refused_in_one_line(tmp_path, text, message):
    path = str(tmp_path / "bad.yaml")
    with open(path, "w") as stream:
        stream.write(text)
    run = run_tool(path, "-o", str(tmp_path / "out.yaml"))
    assert run.returncode == 2
    assert len(run.stderr.strip().splitlines()) == 1 and message in run.stderr, run.stderr


def test_missing_file_and_bad_options(tmp_path):
    run = run_tool(str(tmp_path / "none.yaml"), "-o", str(tmp_path / "out.yaml"))
    assert run.returncode == 2 and "none.yaml: cannot read" in run.stderr
    run = run_tool(EXAMPLE, "-o", str(tmp_path / "out.yaml"), "--max-residual", "-1")
    assert run.returncode == 2 and "--max-residual must be > 0" in run.stderr
    run = run_tool(EXAMPLE)
    assert run.returncode == 2 and "-o/--output" in run.stderr


def test_tighter_tolerance_catches_a_small_error(tmp_path):
    document = mutated(lambda d: d["cables"]["cable4"]["winch"]["W2"]["position"].__setitem__(
        2, d["cables"]["cable4"]["winch"]["W2"]["position"][2] + 0.006))
    path = write(tmp_path, document)
    assert run_tool(path, "-o", str(tmp_path / "a.yaml")).returncode == 0
    run = run_tool(path, "-o", str(tmp_path / "b.yaml"), "--max-residual", "2")
    assert run.returncode == 2 and "cables.cable4.winch.W" in run.stderr, run.stderr


def test_numbers_in_exponent_form_are_numbers(tmp_path):
    # 1e-3 is a number for the core's YAML reader: so it is here, quoted or not a number is not.
    path = write(tmp_path, measure(20.0, (0.0, 0.2, 1.5), 10))
    text = open(path).read().replace("height: 1.5000", "height: 15e-1")
    assert "height: 15e-1" in text
    with open(path, "w") as stream:
        stream.write(text)
    assert run_tool(path, "-o", str(tmp_path / "out.yaml")).returncode == 0


def tree_without_a_build(tmp_path):
    """A copy of the tools and their module, as a clone that was never built."""
    root = tmp_path / "clone"
    (root / "tools").mkdir(parents=True)
    shutil.copy(TOOL, str(root / "tools" / "calibrate"))
    shutil.copytree(os.path.join(ROOT, "python"), str(root / "python"))
    shutil.copytree(os.path.join(ROOT, "config"), str(root / "config"))
    return root


def test_without_a_build_the_output_is_not_replaced(tmp_path):
    # The core cannot read the result back: a good geometry must not be overwritten by a file
    # nobody checked (exit 1, the old file kept, no temporary file beside it).
    root = tree_without_a_build(tmp_path)
    out = tmp_path / "geometry.yaml"
    shutil.copy(REFERENCE, str(out))
    before = out.read_bytes()
    run = subprocess.run([sys.executable, str(root / "tools" / "calibrate"), EXAMPLE, "-o", str(out)],
                         capture_output=True, text=True, timeout=120,
                         env={k: v for k, v in os.environ.items()
                              if k not in ("CDPR_BUILD_DIR", "CMAKE_PREFIX_PATH")})
    assert run.returncode == 1, (run.stdout, run.stderr)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("calibrate: %s not written: no cdpr_kinematics" % out)
    assert out.read_bytes() == before
    assert sorted(os.listdir(str(tmp_path))) == ["clone", "geometry.yaml"]


def test_a_result_the_core_refuses_keeps_the_old_file(tmp_path):
    core_tool()
    reference = yaml.safe_load(open(REFERENCE))
    reference["winch"]["capacity"] = 5.0  # shorter than any cable: the core refuses
    template_path = str(tmp_path / "template.yaml")
    with open(template_path, "w") as stream:
        yaml.safe_dump(reference, stream, default_flow_style=False)
    out = tmp_path / "geometry.yaml"
    shutil.copy(REFERENCE, str(out))
    before = out.read_bytes()
    run = run_tool(EXAMPLE, "-o", str(out), "--template", template_path)
    assert run.returncode == 1, (run.stdout, run.stderr)
    assert "not written: the core refuses the result" in run.stderr and "capacity" in run.stderr
    assert out.read_bytes() == before
    assert sorted(os.listdir(str(tmp_path))) == ["geometry.yaml", "template.yaml"]


def test_the_replaced_file_keeps_its_mode_and_a_symlink_is_written_through(tmp_path):
    core_tool()
    real = tmp_path / "real.yaml"
    real.write_text("old\n")
    os.chmod(str(real), 0o644)
    run = run_tool(EXAMPLE, "-o", str(real))
    assert run.returncode == 0, run.stderr
    assert stat.S_IMODE(os.stat(str(real)).st_mode) == 0o644
    os.chmod(str(real), 0o640)
    link = tmp_path / "link.yaml"
    os.symlink("real.yaml", str(link))
    real.write_text("old\n")
    run = run_tool(EXAMPLE, "-o", str(link))
    assert run.returncode == 0, run.stderr
    assert os.path.islink(str(link)) and os.readlink(str(link)) == "real.yaml"
    assert real.read_text().startswith("# Geometry of the machine calibrated")
    assert stat.S_IMODE(os.stat(str(real)).st_mode) == 0o640
    new = tmp_path / "new.yaml"
    run = subprocess.run([sys.executable, TOOL, EXAMPLE, "-o", str(new)], capture_output=True,
                         text=True, timeout=120, preexec_fn=lambda: os.umask(0o027))
    assert run.returncode == 0, run.stderr
    assert stat.S_IMODE(os.stat(str(new)).st_mode) == 0o640  # a new file: as the umask says
    assert sorted(os.listdir(str(tmp_path))) == ["link.yaml", "new.yaml", "real.yaml"]


def test_a_directory_or_a_pipe_as_output_is_one_line_and_exit_2(tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    pipe = tmp_path / "pipe"
    os.mkfifo(str(pipe))
    loop = tmp_path / "loop.yaml"
    os.symlink("loop.yaml", str(loop))
    for target, why in ((folder, "a directory"), (pipe, "a named pipe"), (loop, "a loop")):
        run = run_tool(EXAMPLE, "-o", str(target))
        assert run.returncode == 2, (target, run.stdout, run.stderr)
        lines = run.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("calibrate: -o %s" % target), lines
        assert why in lines[0], lines[0]
        assert run.stdout == ""
    assert stat.S_ISFIFO(os.lstat(str(pipe)).st_mode) and os.path.islink(str(loop))
    assert sorted(os.listdir(str(tmp_path))) == ["folder", "loop.yaml", "pipe"]
    assert os.listdir(str(folder)) == []


@pytest.mark.parametrize("content, message", [
    ("theodolite: {height: %s}\ncables: {}\nwalls: {}\n" % ("9" * 400),
     "theodolite.height = 9999"),
    ("cables: {}\nwalls: {}\ntheodolite: {height: 1.5}\n".encode("utf-16"),
     "UTF-16 text (its byte-order mark): save it as UTF-8"),
    ("description: caf\xe9\ntheodolite: {height: 1.5}\n".encode("latin-1"),
     "not UTF-8 text (byte 0xe9 at offset 16"),
    (b"\xfc\x00\x13garbage" * 50, "not UTF-8 text (byte 0xfc at offset 0"),
], ids=["400-digit integer", "UTF-16", "Latin-1", "random bytes"])
def test_unreadable_numbers_and_encodings_are_one_line_and_exit_2(tmp_path, content, message):
    path = tmp_path / "m.yaml"
    if isinstance(content, str):
        path.write_text(content)
    else:
        path.write_bytes(content)
    run = run_tool(str(path), "-o", str(tmp_path / "out.yaml"))
    assert run.returncode == 2, (run.stdout, run.stderr)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("calibrate: %s: " % path), run.stderr
    assert message in lines[0] and len(lines[0]) < 300, lines[0]
    if "9999" in message:
        assert "not a finite number" in lines[0]


def test_a_huge_integer_in_a_point_is_refused(tmp_path):
    document = measure(10.0, (0.1, 0.1, 1.5), 11)
    document["cables"]["cable1"]["winch"]["W1"]["position"][0] = 10 ** 400
    run = run_tool(dump(tmp_path, document), "-o", str(tmp_path / "out.yaml"))
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert "cables.cable1.winch.W1.position" in run.stderr and "not a finite number" in run.stderr
