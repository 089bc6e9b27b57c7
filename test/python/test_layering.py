"""The layering of the C++ areas, enforced: every #include of src/<area>/ and
include/cdpr_printer/<area>/ may only reach the areas below it, and the ROS-free areas include no
ROS header.

    core <- can <- sim;  core <- estimation;  core <- control <- referee;
    those <- closed_loop, lockstep (the lockstep runner);  all <- ros <- nodes, tools

A ROS header is one of a ROS package (the directory of <pkg/...> is a ROS package: listed below,
or it has /usr/share/<pkg>/package.xml) or a generated message or service of this package
(<cdpr_printer/CdprState.h>: a capitalised name directly under cdpr_printer/).
"""
import os
import re

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# What each area may include besides itself.
ALLOWED = {
    "core": set(),
    "can": {"core"},
    "sim": {"core", "can"},
    "estimation": {"core"},
    "control": {"core"},
    "referee": {"core", "control"},
    "closed_loop": {"core", "can", "sim", "estimation", "control", "referee"},
    "lockstep": {"core", "can", "sim", "estimation", "control", "referee"},
}
ALLOWED["ros"] = set(ALLOWED) - {"ros"}
ALLOWED["nodes"] = ALLOWED["tools"] = set(ALLOWED)
ROS_FREE = {"core", "can", "sim", "estimation", "control", "referee", "closed_loop", "lockstep"}
# Include directories of ROS packages whose name differs from the directory (roscpp: ros/) or
# that may be missing from /usr/share on another installation.
ROS_INCLUDE_DIRS = {
    "ros", "rosbag", "roscpp", "rosconsole", "rostime", "rosgraph_msgs", "std_msgs", "std_srvs",
    "geometry_msgs", "sensor_msgs", "nav_msgs", "visualization_msgs", "diagnostic_msgs",
    "diagnostic_updater", "tf", "tf2", "tf2_ros", "tf2_msgs", "tf2_geometry_msgs",
    "message_filters", "pluginlib", "class_loader", "actionlib", "xmlrpcpp", "XmlRpc", "rostest",
    "topic_tools", "nodelet", "dynamic_reconfigure", "roslib", "rosbag_storage",
}
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.MULTILINE)
SOURCE_EXTENSIONS = (".h", ".hpp", ".cpp", ".cc")


def is_ros_header(header, project="cdpr_printer"):
    top, _, rest = header.partition("/")
    if not rest:
        return top.startswith("XmlRpc")
    if top == project:
        return "/" not in rest and rest[:1].isupper()
    return top in ROS_INCLUDE_DIRS or os.path.exists(os.path.join("/usr/share", top, "package.xml"))


def area_files(root):
    """(area, path) of every C++ file of every area: src/<area>/ and include/cdpr_printer/<area>/."""
    for area in ALLOWED:
        for base in (os.path.join(root, "src", area), os.path.join(root, "include", "cdpr_printer", area)):
            for directory, _, names in os.walk(base):
                for name in sorted(names):
                    if name.endswith(SOURCE_EXTENSIONS):
                        yield area, os.path.join(directory, name)


def violations(root):
    """Every forbidden include, as 'file:line: what'."""
    found = []
    for area, path in area_files(root):
        with open(path, encoding="utf-8") as f:
            text = f.read()
        for match in INCLUDE.finditer(text):
            header = match.group(1)
            where = "%s:%d" % (os.path.relpath(path, root), text.count("\n", 0, match.start()) + 1)
            if area in ROS_FREE and is_ros_header(header):
                found.append("%s: ROS header <%s> in the ROS-free area %s" % (where, header, area))
                continue
            target = re.match(r"cdpr_printer/([a-z_]+)/", header)
            if target and target.group(1) != area and target.group(1) not in ALLOWED[area]:
                found.append("%s: %s includes %s (%s may include %s)" % (
                    where, area, header, area, ", ".join(sorted(ALLOWED[area])) or "nothing else"))
    return found


def test_no_forbidden_include_edge():
    found = violations(ROOT)
    assert not found, "forbidden includes:\n" + "\n".join(found)


def test_every_area_is_scanned():
    """An area renamed or added without its rule would escape the check."""
    areas = {a for a in os.listdir(os.path.join(ROOT, "src"))
             if os.path.isdir(os.path.join(ROOT, "src", a))}
    areas |= {a for a in os.listdir(os.path.join(ROOT, "include", "cdpr_printer"))
              if os.path.isdir(os.path.join(ROOT, "include", "cdpr_printer", a))}
    assert areas <= set(ALLOWED), "areas without a layering rule: %s" % sorted(areas - set(ALLOWED))
    assert sum(1 for _ in area_files(ROOT)) > 100


def write(root, path, text):
    full = os.path.join(root, path)
    os.makedirs(os.path.dirname(full), exist_ok=True)
    with open(full, "w", encoding="utf-8") as f:
        f.write(text)


@pytest.mark.parametrize("path, text, expected", [
    ("src/estimation/a.cpp", '#include "cdpr_printer/sim/plant.h"\n', "estimation includes cdpr_printer/sim/plant.h"),
    ("include/cdpr_printer/core/a.h", '#include "cdpr_printer/can/can_bus.h"\n', "core includes"),
    ("src/can/a.cpp", "#include <cdpr_printer/sim/plant.h>\n", "can includes"),
    ("src/control/a.cpp", "#include <ros/ros.h>\n", "ROS header <ros/ros.h>"),
    ("src/sim/a.cpp", "  #  include <std_msgs/Float64.h>\n", "ROS header <std_msgs/Float64.h>"),
    ("src/closed_loop/a.cpp", '#include "cdpr_printer/CdprState.h"\n', "ROS header <cdpr_printer/CdprState.h>"),
    ("src/closed_loop/a.cpp", '#include "cdpr_printer/ros/params.h"\n', "closed_loop includes"),
    ("src/ros/a.cpp", '#include "cdpr_printer/nodes/x.h"\n', "ros includes"),
])
def test_a_forbidden_edge_is_found(tmp_path, path, text, expected):
    write(str(tmp_path), path, text)
    found = violations(str(tmp_path))
    assert len(found) == 1 and expected in found[0], found
    assert found[0].startswith(path + ":")


def test_allowed_edges_pass(tmp_path):
    write(str(tmp_path), "src/sim/a.cpp", '#include "cdpr_printer/can/can_bus.h"\n#include <Eigen/Core>\n')
    write(str(tmp_path), "src/referee/a.cpp", '#include "cdpr_printer/control/trajectory.h"\n')
    write(str(tmp_path), "src/ros/a.cpp", "#include <ros/ros.h>\n#include <cdpr_printer/CdprState.h>\n")
    write(str(tmp_path), "src/nodes/a.cpp", '#include "cdpr_printer/ros/params.h"\n#include <tf2_ros/buffer.h>\n')
    write(str(tmp_path), "src/core/a.cpp", "#include <yaml.h>\n#include <pcl/point_types.h>\n")
    assert violations(str(tmp_path)) == []
