"""The layer graph of the C++ areas (scripts/check_layers.py): the tree passes, and the checker
catches each kind of forbidden edge on a small tree of its own."""
import importlib.util
import os

from conftest import ROOT

spec = importlib.util.spec_from_file_location("check_layers", os.path.join(ROOT, "scripts", "check_layers.py"))
check_layers = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check_layers)


def write(root, rel, text):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def test_the_tree_has_no_forbidden_include_edge():
    assert check_layers.check(ROOT) == []


def test_allowed_edges_pass(tmp_path):
    write(tmp_path, "src/sim/a.cpp", '#include "cdpr_printer/can/bus.h"\n#include "cdpr_printer/core/x.h"\n')
    write(tmp_path, "src/nodes/n.cpp", '#include <ros/ros.h>\n#include "cdpr_printer/ros/p.h"\n')
    write(tmp_path, "src/%s/l.cpp" % check_layers.LOCKSTEP, '#include "cdpr_printer/estimation/e.h"\n#include <Eigen/Core>\n')
    assert check_layers.check(str(tmp_path)) == []


def test_each_kind_of_forbidden_edge_is_named(tmp_path):
    write(tmp_path, "src/estimation/e.cpp", '#include "cdpr_printer/can/bus.h"\n')
    write(tmp_path, "include/cdpr_printer/core/c.h", '// x\n#include <ros/time.h>\n')
    write(tmp_path, "src/control/k.cpp", '#include <cdpr_printer/WinchState.h>\n')
    write(tmp_path, "src/can/b.cpp", '#include "cdpr_printer/sim/plant.h"\n')
    write(tmp_path, "src/ros/r.cpp", '#include "cdpr_printer/nodes/x.h"\n')
    write(tmp_path, "src/gadgets/g.cpp", '#include "cdpr_printer/core/x.h"\n')
    problems = check_layers.check(str(tmp_path))
    text = "\n".join(problems)
    assert len(problems) == 6, text
    assert "src/estimation/e.cpp:1: estimation -> can" in text
    assert "include/cdpr_printer/core/c.h:2: core includes <ros/time.h>" in text
    assert "control includes <cdpr_printer/WinchState.h>" in text
    assert "can -> sim" in text
    assert "ros -> nodes" in text
    assert "area 'gadgets' is not in the layer graph" in text
