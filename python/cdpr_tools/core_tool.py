"""The package's `cdpr_kinematics`: the C++ core's geometry loader and kinematics behind a
JSON-lines interface, used by the tools that must agree with the controller (calibrate reads
its output back with it, analyze_bags asks it for the IK of the taut cables)."""
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = "cdpr_kinematics"


def kinematics_tool_candidates():
    """Where a build of this package puts the tool, in the order searched: $CDPR_BUILD_DIR,
    every prefix of $CMAKE_PREFIX_PATH (a sourced devel space), this tree's build/, then
    catkin's workspaces."""
    prefixes = []
    if os.environ.get("CDPR_BUILD_DIR"):
        prefixes.append(os.path.join(os.environ["CDPR_BUILD_DIR"], "devel"))
    prefixes.extend(p for p in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep) if p)
    prefixes.append(os.path.join(ROOT, "build", "devel"))
    candidates = [os.path.join(prefix, "lib", "cdpr_printer", TOOL) for prefix in prefixes]
    try:
        from catkin.find_in_workspaces import find_in_workspaces
        candidates += find_in_workspaces(["libexec"], project="cdpr_printer", path=TOOL)
    except Exception:  # noqa: BLE001 - catkin absent or no workspace: the other candidates
        pass
    return candidates


def find_kinematics_tool():
    """The first executable candidate, None without a build."""
    for path in kinematics_tool_candidates():
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    return None
