"""The files of a design_trajectories run: each curve in the controller's trajectory format
(scores as extra keys and in the header comment), its preview, the contact sheet of all of
them and scores.csv; and the output directory, which holds exactly one run."""
import csv
import math
import os
import re

import numpy as np

from cdpr_tools import trajectory
from cdpr_tools.design import WORKSPACE_MARGIN_M, DesignError

# The names a run writes: any other entry in the directory is not an earlier run's.
RUN_FILE = re.compile(r"^(trajectory_\d{3,}\.(yaml|png)|scores\.csv|contact_sheet\.png)$")


def earlier_run(directory, force):
    """The files of an earlier run in `directory` that a new run replaces (checked before any
    curve is designed): none for a missing or empty directory; with `force`, the earlier
    run's files; DesignError (one line) for a directory that holds an earlier run without
    `force`, or anything a run does not write (never removed, even with --force)."""
    if not os.path.lexists(directory):
        return []
    if not os.path.isdir(directory):
        raise DesignError("-o %s: exists and is not a directory" % directory)
    try:
        entries = sorted(os.listdir(directory))
    except OSError as error:
        raise DesignError("-o %s: cannot read the directory: %s" % (directory, error.strerror))
    foreign = [e for e in entries if not (RUN_FILE.match(e) and os.path.isfile(os.path.join(directory, e))
                                          and not os.path.islink(os.path.join(directory, e)))]
    if foreign:
        raise DesignError("-o %s: holds %s, which a run of design_trajectories does not write: choose an"
                          " empty or new directory" % (directory, ", ".join(foreign[:3]) +
                                                         (" and %d more" % (len(foreign) - 3)
                                                          if len(foreign) > 3 else "")))
    if entries and not force:
        raise DesignError("-o %s: holds an earlier run (%d files: %s): --force replaces it, or choose"
                          " an empty or new directory" % (directory, len(entries),
                                                          ", ".join(entries[:2]) +
                                                          (", ..." if len(entries) > 2 else "")))
    return [os.path.join(directory, e) for e in entries]


def replace_earlier_run(directory, files):
    """Removes the earlier run's files (earlier_run), creates a missing directory."""
    try:
        for path in files:
            os.unlink(path)
        os.makedirs(directory, exist_ok=True)
    except OSError as error:
        raise DesignError("-o %s: %s: %s" % (directory, error.filename or directory, error.strerror))


CSV_COLUMNS = ("index", "file", "family", "parameters", "points", "length_m", "min_radius_m",
               "self_intersections", "min_crossing_angle_deg", "crossing_separation_m",
               "border_distance_m",
               "time_per_layer_s", "print_time_h")


def _score_row(d):
    s = d.scores
    return {
        "index": d.index, "file": d.stem + ".yaml", "family": d.family,
        "parameters": d.parameters, "points": len(d.points),
        "length_m": round(s["length_m"], 4), "min_radius_m": round(s["min_radius_m"], 4),
        "self_intersections": s["self_intersections"],
        "min_crossing_angle_deg": round(s["min_crossing_angle_deg"], 1),
        "crossing_separation_m": round(s["crossing_separation_m"], 4),
        "border_distance_m": round(s["border_distance_m"], 4),
        "time_per_layer_s": round(s["time_per_layer_s"], 1),
        "print_time_h": round(s["print_time_h"], 2),
    }


def write_trajectory(directory, d, seed, workspace, speed, layers):
    row = _score_row(d)
    comment = (
        "Made by design_trajectories (seed %d, curve %d): %s, %s.\n"
        "Length %.3f m, smallest radius of curvature %.3f m, %d self-intersections (flattest\n"
        "%.0f deg, %.2f m apart at least), %.3f m from the workspace border of %s,\n"
        "%.1f min per layer at %g m/s.\n"
        "The curve is the periodic cubic spline through these points, parameterised by\n"
        "cumulative chord length." % (
            seed, d.index, d.family, d.parameters, row["length_m"], row["min_radius_m"],
            row["self_intersections"], row["min_crossing_angle_deg"],
            row["crossing_separation_m"], row["border_distance_m"],
            os.path.basename(workspace.source), row["time_per_layer_s"] / 60.0, speed))
    scores = {k: row[k] for k in ("length_m", "min_radius_m", "self_intersections",
                                  "min_crossing_angle_deg", "crossing_separation_m",
                                  "border_distance_m",
                                  "time_per_layer_s", "print_time_h")}
    path = os.path.join(directory, d.stem + ".yaml")
    trajectory.dump(path, "%s %d (seed %d)" % (d.family, d.index, seed), d.points, speed=speed,
                    layers=layers, first_layer_height=workspace.nominal_height, layer_rise=0.0,
                    comment=comment,
                    extra={"scores": scores,
                           "generator": {"tool": "design_trajectories", "seed": seed,
                                         "index": d.index, "family": d.family}})
    return path


def write_scores(directory, designs):
    path = os.path.join(directory, "scores.csv")
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        for d in designs:
            writer.writerow(_score_row(d))
    return path


def _draw_workspace(axes, workspace, offset=(0.0, 0.0), linewidth=0.8):
    ox, oy = offset
    x0, x1 = workspace.x
    y0, y1 = workspace.y
    axes.plot([x0 + ox, x1 + ox, x1 + ox, x0 + ox, x0 + ox],
              [y0 + oy, y0 + oy, y1 + oy, y1 + oy, y0 + oy], color="0.3", lw=linewidth)


def write_preview(directory, d, workspace):
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot

    s = d.scores
    figure, axes = pyplot.subplots(figsize=(6.0, 6.6), dpi=100)
    _draw_workspace(axes, workspace, linewidth=1.2)
    ix, iy = workspace.inner_x, workspace.inner_y
    axes.plot([ix[0], ix[1], ix[1], ix[0], ix[0]], [iy[0], iy[0], iy[1], iy[1], iy[0]],
              color="0.6", lw=0.8, ls="--", label="loader margin %.2f m" % WORKSPACE_MARGIN_M)
    _, xy = d.curve.sample(4000)
    axes.plot(np.append(xy[:, 0], xy[0, 0]), np.append(xy[:, 1], xy[0, 1]), color="tab:blue",
              lw=1.4)
    axes.plot(d.points[:, 0], d.points[:, 1], ".", color="tab:blue", ms=2.5, label="points")
    c = s["crossings"]
    axes.plot(c[:, 0], c[:, 1], "x", color="tab:red", ms=7, mew=1.6,
              label="%d crossings" % len(c))
    start = d.curve.at(0.0)
    ahead = d.curve.at(0.25)
    axes.annotate("", xy=ahead, xytext=start,
                  arrowprops=dict(arrowstyle="->", color="tab:green", lw=2.0))
    axes.plot([start[0]], [start[1]], "o", color="tab:green", ms=6, label="start, direction")
    axes.text(np.mean(workspace.x), workspace.y[1] + 0.05, "NORTH", ha="center", va="bottom",
              fontsize=8, color="0.3")
    axes.text(np.mean(workspace.x), workspace.y[0] - 0.05, "SOUTH (public)", ha="center",
              va="top", fontsize=8, color="0.3")
    axes.set_aspect("equal")
    axes.set_xlim(workspace.x[0] - 0.25, workspace.x[1] + 0.25)
    axes.set_ylim(workspace.y[0] - 0.3, workspace.y[1] + 0.3)
    axes.set_xlabel("x (m, towards EAST)")
    axes.set_ylabel("y (m, towards NORTH)")
    axes.legend(loc="lower right", fontsize=7, framealpha=0.8)
    axes.set_title("%s: %s (%s)\nL %.2f m, r_min %.2f m, %d crossings, border %.2f m, "
                   "%.1f min/layer" % (d.stem, d.family, d.parameters, s["length_m"],
                                       s["min_radius_m"], s["self_intersections"],
                                       s["border_distance_m"], s["time_per_layer_s"] / 60.0),
                   fontsize=8.5)
    figure.tight_layout()
    path = os.path.join(directory, d.stem + ".png")
    figure.savefig(path)
    pyplot.close(figure)
    return path


def write_contact_sheet(path, designs, workspace, title):
    """All curves in one PNG: numbered thumbnails drawn in one axes (fast for hundreds)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot

    count = len(designs)
    columns = max(1, int(math.ceil(math.sqrt(count * 1.1))))
    rows = int(math.ceil(count / columns))
    width = workspace.x[1] - workspace.x[0]
    height = workspace.y[1] - workspace.y[0]
    pitch_x = width * 1.12
    pitch_y = height * 1.22
    cell_in = 1.25
    # Two lines of title on top, at least 5 inches wide so that they fit.
    figure_w = max(5.0, columns * cell_in * pitch_x / pitch_y + 0.4)
    figure_h = rows * cell_in + 0.75
    figure = pyplot.figure(figsize=(figure_w, figure_h), dpi=100)
    axes = figure.add_axes([0.01, 0.01, 0.98, 0.98 - 0.6 / figure_h])
    for k, d in enumerate(designs):
        col, row = k % columns, k // columns
        offset = (col * pitch_x - workspace.x[0], -row * pitch_y - workspace.y[0])
        _draw_workspace(axes, workspace, offset, linewidth=0.5)
        _, xy = d.curve.sample(1500)
        axes.plot(np.append(xy[:, 0], xy[0, 0]) + offset[0],
                  np.append(xy[:, 1], xy[0, 1]) + offset[1], color="tab:blue", lw=0.6)
        c = d.scores["crossings"]
        axes.plot(c[:, 0] + offset[0], c[:, 1] + offset[1], ".", color="tab:red", ms=1.5)
        axes.text(offset[0] + workspace.x[0], offset[1] + workspace.y[1] + 0.04,
                  "%d  r%.2f  x%d" % (d.index, d.scores["min_radius_m"],
                                      d.scores["self_intersections"]),
                  fontsize=6.5, va="bottom", ha="left")
    axes.set_aspect("equal", anchor="N")
    axes.set_xlim(-0.05 * width, columns * pitch_x)
    axes.set_ylim(-(rows - 1) * pitch_y - 0.05 * height, height * 1.18)
    axes.axis("off")
    figure.suptitle(title, fontsize=9, y=1.0 - 0.08 / figure_h, va="top")
    figure.savefig(path)
    pyplot.close(figure)
    return path
