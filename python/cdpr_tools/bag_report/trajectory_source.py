"""Which trajectory the report measures against: --trajectory, else the one the controller
recorded on /cdpr/parameters, else the package's default (and the report says which)."""
import os

from cdpr_tools import trajectory as trajectory_io

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
DEFAULT_TRAJECTORY = os.path.join(ROOT, "config", "trajectories", "default.yaml")


class ReportError(Exception):
    """Nothing to report (every bag bad, an unreadable trajectory): one line for the operator."""


def load_trajectory(path):
    try:
        return trajectory_io.load(path)
    except trajectory_io.TrajectoryError as error:
        raise ReportError("trajectory %s" % error)


def parameters_trajectory(text):
    """The trajectory recorded on /cdpr/parameters (YAML of the controller's parameters and the
    trajectory file's own text), or None."""
    import yaml

    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    if isinstance(document, dict) and isinstance(document.get("trajectory_file_text"), str) and \
            document["trajectory_file_text"].strip():
        return document["trajectory_file_text"], document.get("trajectory", "(recorded)")
    return None


def recorded_or_default(infos, out_dir):
    """(trajectory, its source, {index: bag opened for it}, {index: why a bag did not open}):
    the first trajectory recorded on /cdpr/parameters in the bags (in time order), else the
    default. The bag it was read from stays open for the full read."""
    import rosbag

    from .bags import why_unreadable

    opened, failed = {}, {}
    for index, info in enumerate(infos):
        if "/cdpr/parameters" not in info.counts:
            continue
        try:
            bag = rosbag.Bag(info.path, "r")
        except Exception as error:  # noqa: BLE001 - rosbag raises many kinds for a bad file
            failed[index] = why_unreadable(error)
            continue
        opened[index] = bag
        try:
            for _, msg, _ in bag.read_messages(topics=["/cdpr/parameters"]):
                recorded = parameters_trajectory(msg.data)
                if recorded:
                    text, name = recorded
                    path = os.path.join(out_dir, "recorded_trajectory.yaml")
                    with open(path, "w") as f:
                        f.write(text)
                    return (load_trajectory(path), "the controller's parameters recorded on"
                            " /cdpr/parameters (%s)" % name, opened, failed)
                break
        except ReportError:
            for b in opened.values():
                b.close()
            raise
        except Exception:  # noqa: BLE001 - a bad chunk: reported by the full read
            pass
        break
    return (load_trajectory(DEFAULT_TRAJECTORY),
            "the default (%s): no --trajectory, no recorded parameters" %
            os.path.relpath(DEFAULT_TRAJECTORY, ROOT), opened, failed)
