#!/usr/bin/python3
"""Checks the include graph between the areas of cdpr_printer (DESIGN.md, "Architecture").

    check_layers.py [ROOT]

Areas are the folders under src/ and include/cdpr_printer/. An area may include only the
areas listed for it below; the ROS-free areas may include no ROS header. Prints one line per
forbidden edge (file:line, the edge, why) and exits 1 when there is one, 0 otherwise."""
import os
import re
import sys

# What each area may include (itself always): core <- can <- sim; core <- estimation;
# core <- control; those <- lockstep; all of them <- ros <- nodes, tools.
# The lockstep runner's area is src/closed_loop (the whole printer scheduled in one process).
LOCKSTEP = "closed_loop"
ALLOWED = {
    "core": set(),
    "can": {"core"},
    "sim": {"core", "can"},
    "estimation": {"core"},
    "control": {"core"},
    LOCKSTEP: {"core", "can", "sim", "estimation", "control"},
    "ros": {"core", "can", "sim", "estimation", "control", LOCKSTEP},
    "nodes": {"core", "can", "sim", "estimation", "control", LOCKSTEP, "ros"},
    "tools": {"core", "can", "sim", "estimation", "control", LOCKSTEP, "ros"},
}
ROS_FREE = {"core", "can", "sim", "estimation", "control", LOCKSTEP}
# Headers of ROS itself, of its messages and of this package's generated messages.
ROS_HEADER = re.compile(
    r'^(ros|rosbag|tf2_ros|tf2|tf2_geometry_msgs|nodelet|pluginlib|diagnostic_updater|'
    r'laser_geometry|rviz|[a-z_]+_msgs|std_srvs)/|^cdpr_printer/[A-Z]')
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')
PACKAGE_AREA = re.compile(r'^cdpr_printer/([a-z_]+)/')


def area_files(root):
    """(area, path) of every C++ file of an area."""
    for base in (os.path.join(root, "src"), os.path.join(root, "include", "cdpr_printer")):
        if not os.path.isdir(base):
            continue
        for area in sorted(os.listdir(base)):
            folder = os.path.join(base, area)
            if not os.path.isdir(folder):
                continue
            for dirpath, _dirs, files in os.walk(folder):
                for name in sorted(files):
                    if name.endswith((".h", ".hpp", ".cpp", ".cc")):
                        yield area, os.path.join(dirpath, name)


def check(root):
    """The list of violations, each a line of text."""
    problems = []
    for area, path in area_files(root):
        rel = os.path.relpath(path, root)
        if area not in ALLOWED:
            problems.append("%s: area '%s' is not in the layer graph (scripts/check_layers.py)" % (rel, area))
            continue
        with open(path, encoding="utf-8", errors="replace") as f:
            for number, line in enumerate(f, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                header = m.group(1)
                if area in ROS_FREE and ROS_HEADER.match(header):
                    problems.append("%s:%d: %s includes <%s>: the area is ROS-free" % (rel, number, area, header))
                    continue
                target = PACKAGE_AREA.match(header)
                if target and target.group(1) != area and target.group(1) not in ALLOWED[area]:
                    problems.append("%s:%d: %s -> %s (%s): not allowed by the layer graph" % (
                        rel, number, area, target.group(1), header))
    return problems


def main(argv):
    root = argv[1] if len(argv) > 1 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    problems = check(root)
    for p in problems:
        print(p)
    print("check_layers: %d forbidden include edge(s)" % len(problems))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
