"""analyze(): the bags read as one stream in time order into an Analysis, then the report."""
import os

from cdpr_tools.core_tool import find_kinematics_tool
from cdpr_tools.progress import Progress

from .analysis import Analysis
from .bags import BagStream, inspect_bags, overlaps
from .page import write_report
from .taut_lengths import TautLengths
from .trajectory_source import ROOT, ReportError, load_trajectory, recorded_or_default

DEFAULT_GEOMETRY = os.path.join(ROOT, "config", "geometry", "reference.yaml")

TOPICS = ("/sim/truth", "/cdpr/state", "/cdpr/controller_status", "/cdpr/slack", "/drum/imu",
          "/safety/light_barrier", "/cdpr/structure", "/cdpr/fictive_height", "/diagnostics",
          "/cdpr/parameters", "/drum/valve/command")
STRUCTURE = "/cdpr/structure"


def _read(analysis, stream, bar):
    count = 0
    for stamp, topic, raw, _ in stream:
        count += 1
        if count % 2000 == 0:
            bar.update(2000)
        if topic == STRUCTURE:
            analysis.sensors.add_structure_raw(raw)
            continue
        if analysis.skip(topic, stamp):
            continue
        msg = raw[4]()
        try:
            msg.deserialize(raw[1])
        except Exception:  # noqa: BLE001 - genpy raises several kinds for bad bytes
            analysis.undecodable[topic] = analysis.undecodable.get(topic, 0) + 1
            continue
        analysis.add(topic, msg, stamp)
    analysis.finish()


def reading_notes(infos, stream):
    """Lines for the report: read stops, overlaps, messages out of order or read twice."""
    notes = []
    for info, problems in zip(infos, stream.problems):
        if problems.read_stopped:
            notes.append((info.path, problems.read_stopped))
        if problems.late:
            notes.append((info.path, "%d messages older than those already read (written out of"
                          " time order, or its clock jumped back): not used" % problems.late))
    read = [info for info, problems in zip(infos, stream.problems) if not problems.unreadable]
    for a, b, common in overlaps(read):
        both = stream.problems[infos.index(b)].duplicates + stream.problems[infos.index(a)].duplicates
        notes.append((b.path, "overlaps %s for %.1f s: %d messages in both were read once" %
                      (a.path, common, both)))
    return notes


def _trajectory(trajectory_path, infos, out_dir):
    """(trajectory, its source, bags opened for it, bags that did not open)."""
    if trajectory_path:
        return load_trajectory(trajectory_path), "--trajectory %s" % trajectory_path, {}, {}
    return recorded_or_default(infos, out_dir)


def _read_bags(infos, chosen, opened, failed, geometry, stream, use_kinematics, reorder_messages):
    """The Analysis of the bags and the stream that fed it (its problems)."""
    truth = all("/sim/truth" in b.counts for b in infos)
    span = sum(max(0.0, b.end - b.start) for b in infos)
    tool = find_kinematics_tool() if (use_kinematics and truth) else None
    taut = TautLengths(tool, geometry) if tool else None
    analysis = Analysis(infos, chosen["curve"], float(chosen["speed"]), truth, span, taut)
    merged = BagStream(infos, TOPICS, unordered=(STRUCTURE,), capacity=reorder_messages,
                       opened=opened, failed=failed)
    bar = Progress(sum(sum(b.counts.get(t, 0) for t in TOPICS) for b in infos), "reading bags",
                   stream=stream)
    try:
        _read(analysis, merged, bar)
    finally:
        bar.close()
        merged.close()
        if taut is not None:
            taut.close()
    return analysis, merged


def analyze(paths, out_dir, trajectory_path=None, geometry=DEFAULT_GEOMETRY, stream=None,
            use_kinematics=True, reorder_messages=None):
    """Reads the bags, writes out_dir/report.md, report.html and the figures. Returns a dict of
    the report's numbers. ReportError when nothing can be reported."""
    infos, bad = inspect_bags(paths, TOPICS)
    if not infos:
        raise ReportError("no readable bag: " + "; ".join("%s: %s" % b for b in bad))
    os.makedirs(out_dir, exist_ok=True)
    traj, trajectory_source, opened, failed = _trajectory(trajectory_path, infos, out_dir)
    analysis, merged = _read_bags(infos, traj, opened, failed, geometry, stream, use_kinematics,
                                  reorder_messages)
    read = [info for info, p in zip(infos, merged.problems) if not p.unreadable]
    bad += [(info.path, p.unreadable) for info, p in zip(infos, merged.problems) if p.unreadable]
    if not read:
        raise ReportError("no readable bag: " + "; ".join("%s: %s" % b for b in bad))
    trajectory_note = None
    length = traj["curve"].length()
    if analysis.curve_length_status and abs(analysis.curve_length_status - length) > 0.01:
        trajectory_note = ("the controller reported a curve of %.3f m, the trajectory used here is "
                           "%.3f m long: not the trajectory that was printed" %
                           (analysis.curve_length_status, length))
    notes = reading_notes(infos, merged) + analysis.clock.jump_notes()
    notes += [("(all bags)", "%d %s messages could not be decoded: not used" % (n, topic))
              for topic, n in sorted(analysis.undecodable.items())]
    return write_report(analysis, read, bad, notes, traj, trajectory_source, trajectory_note,
                        out_dir)
