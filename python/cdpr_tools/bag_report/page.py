"""The report's content: its header, the table of numbers (each with its source), the
figures and the bags, written as report.md and report.html; and the same numbers as a dict
(what analyze() returns)."""
import math
import os

from .clock import utc
from .figures import make_figures
from .height_map import HEIGHT_CELL_M, highest_cell
from .render import render_html, render_markdown

STATUS_SOURCE = "controller status (/cdpr/controller_status)"


def _fmt(value, spec, unit=""):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return (spec % value) + unit


def _speed(a):
    """(mean speed along the curve while printing at the set speed, % off the set speed)."""
    if not a.printed_dt > 0:
        return float("nan"), float("nan")
    mean = a.printed_ds / a.printed_dt
    return mean, 100.0 * (mean - a.speed_m_s) / a.speed_m_s


def _header(a, infos, bad, notes, traj, trajectory_source, trajectory_note):
    doc = [("h1", "Exhibition report: \"%s\"" % traj["name"])]
    run = a.run_s
    recorded = "%.2f h" % (run / 3600.0) if run >= 3600.0 else "%.1f min" % (run / 60.0)
    doc.append(("p", "%d bag(s), %s recorded between %s and %s (gaps between bags and clock jumps"
                     " are not counted). Numbers from %s unless the line says otherwise." %
                (len(infos), recorded, utc(infos[0].start), utc(max(b.end for b in infos)), a.source)))
    doc.append(("p", "Trajectory: %s, %.2f m, %.1f cm/s. Printing is known from %s." %
                (trajectory_source, a.curve.length(), 100.0 * a.speed_m_s, a.printing_source)))
    if trajectory_note:
        doc.append(("p", "**Warning**: " + trajectory_note + "."))
    if bad:
        doc.append(("h2", "Bags skipped"))
        doc.append(("ul", ["%s: %s" % (p, why) for p, why in bad]))
    if notes:
        doc.append(("h2", "Bags cut short, overlapping or out of order"))
        doc.append(("ul", ["%s: %s" % (p, why) for p, why in notes]))
    return doc


def _run_rows(a):
    src = a.source
    has_status = a.phase is not None
    rows = [
        ("hours of motion", _fmt(a.motion_s / 3600.0, "%.3f", " h") +
         " (%s)" % _fmt(a.motion_s, "%.0f", " s"), src),
        ("distance travelled", _fmt(a.distance_m, "%.2f", " m"), src),
        ("layers", ("%d completed (last layer %d of %d)" %
                    (a.layers_completed, a.last_layer, a.layers_requested)) if has_status else "n/a",
         STATUS_SOURCE),
    ]
    if a.truth:
        rows.append(("powder deposited", _fmt(a.deposited_kg, "%.3f", " kg"), "truth (/sim/truth)"))
        if has_status:
            rows.append(("powder deposited (controller's powder model)",
                         _fmt(a.powder_model_kg, "%.3f", " kg"), STATUS_SOURCE))
    else:
        rows.append(("powder deposited", _fmt(a.powder_model_kg, "%.3f", " kg") if has_status else "n/a",
                     "estimate: the controller's powder model (%s)" % STATUS_SOURCE))
    rows.append(("light-barrier stops", "%d" % a.stops.get("light barrier", 0) if has_status else "n/a",
                 STATUS_SOURCE))
    rows.append(("light-barrier interruptions",
                 "%d" % a.barrier_interruptions if a.barrier_messages else "n/a",
                 "/safety/light_barrier"))
    other = ", ".join("%s x%d" % kv for kv in sorted(a.stops.items()) if kv[0] != "light barrier")
    rows.append(("other stops", other or "none", STATUS_SOURCE))
    return rows


def _tracking_rows(a):
    src = a.source
    t = a.tracking
    rows = []
    if t.n:
        rows.append(("distance B-curve, mean", "%.2f mm (signed, + left of travel)" % (1e3 * t.mean), src))
        rows.append(("distance B-curve, variance", "%.3f mm² (std %.2f mm)" %
                     (1e6 * t.variance, 1e3 * math.sqrt(t.variance)), src))
        rows.append(("distance B-curve, max", "%.2f mm at s = %.2f m (%.3f, %.3f), %.1f min into the run" %
                     (1e3 * a.worst[0], a.worst[1], a.worst[2], a.worst[3], a.worst[4] / 60.0), src))
    else:
        rows.append(("distance B-curve", "n/a (no sample while printing)", src))
    speed_mean, speed_dev = _speed(a)
    rows.append(("speed along the curve, mean", _fmt(100.0 * speed_mean, "%.3f", " cm/s") +
                 (" (%+.2f %% of %.1f cm/s)" % (speed_dev, 100 * a.speed_m_s) if a.printed_dt else ""), src))
    rows.append(("speed along the curve, variance",
                 ("%.4g (mm/s)² over 1 s windows (std %.3f mm/s, %d windows)" %
                  (1e6 * a.speed_windows.variance, 1e3 * math.sqrt(a.speed_windows.variance),
                   a.speed_windows.n)) if a.speed_windows.n else "n/a", src))
    taut_src = "truth (/sim/truth slack flags)" if a.truth else "estimate (/cdpr/state slack cable)"
    rows.append(("taut time per cable", ", ".join(
        "%d: %.1f %%" % (i, 100.0 * c / a.samples) for i, c in enumerate(a.taut_counts))
        if a.samples else "n/a", taut_src))
    return rows


def _fk_row(sensors):
    fk, diag = sensors.fk, sensors.fk_diag
    fk.flush()
    diag.flush()
    if fk.stat.n:
        unmeasured = ("; %d without an FK time (0) left out" % sensors.fk_unmeasured
                      if sensors.fk_unmeasured else "")
        return ("FK time", "%.1f µs mean, p50 %.1f, p90 %.1f, p99 %.1f, max %.1f µs; %.2f %% certified"
                " (%d states%s)" % (fk.stat.mean, fk.quantile(0.5), fk.quantile(0.9), fk.quantile(0.99),
                                    fk.max, 100.0 * sensors.fk_certified / sensors.fk_states,
                                    sensors.fk_states, unmeasured), "/cdpr/state fk_time_us")
    if diag.stat.n:
        return ("FK time", "%.1f µs mean, p50 %.1f, p99 %.1f, max %.1f µs (%d diagnostics samples)" %
                (diag.stat.mean, diag.quantile(0.5), diag.quantile(0.99), diag.max, diag.stat.n),
                "/diagnostics (kinematics: FK time last)")
    if sensors.fk_unmeasured:
        return ("FK time", "n/a: no FK times (all %d states carry fk_time_us 0: not measured)"
                % sensors.fk_unmeasured, "/cdpr/state fk_time_us")
    return ("FK time", "n/a", "no /cdpr/state, no kinematics diagnostics")


def write_report(a, infos, bad, notes, traj, trajectory_source, trajectory_note, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    doc = _header(a, infos, bad, notes, traj, trajectory_source, trajectory_note)
    rows = _run_rows(a) + _tracking_rows(a) + [_fk_row(a.sensors)]
    doc.append(("h2", "Numbers"))
    doc.append(("table", ("quantity", "value", "source"), rows))
    figures, failed = make_figures(a, out_dir)
    doc.append(("h2", "Figures"))
    for name, caption in figures:
        doc.append(("img", name, caption))
    if failed:
        doc.append(("ul", ["%s: not drawn (%s)" % kv for kv in failed]))
    doc.append(("h2", "Bags"))
    doc.append(("table", ("bag", "start", "duration", "messages"),
                [(os.path.basename(b.path), utc(b.start), "%.1f s" % (b.end - b.start),
                  "%d" % sum(b.counts.values())) for b in infos]))
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write(render_markdown(doc))
    with open(os.path.join(out_dir, "report.html"), "w") as f:
        f.write(render_html(doc, traj["name"]))
    result = numbers(a, infos, bad, notes, figures, trajectory_source, trajectory_note)
    result["figures_failed"] = failed
    return result


def numbers(a, infos, bad, notes, figures, trajectory_source, trajectory_note):
    """The report's numbers, as analyze() returns them."""
    t, s = a.tracking, a.sensors
    speed_mean, _ = _speed(a)
    cells, height_source = s.height_map()
    return {
        "source": a.source, "bags": [b.path for b in infos], "skipped": bad, "notes": notes,
        "motion_s": a.motion_s, "distance_m": a.distance_m, "layers": a.layers_completed,
        "powder_kg": a.deposited_kg if a.truth else a.powder_model_kg,
        "powder_model_kg": a.powder_model_kg,
        "light_barrier_stops": a.stops.get("light barrier", 0),
        "barrier_interruptions": a.barrier_interruptions, "stops": dict(a.stops),
        "tracking_mean_m": t.mean, "tracking_var_m2": t.variance,
        "tracking_max_m": a.worst[0] if a.worst else float("nan"),
        "tracking_max_at_s_m": a.worst[1] if a.worst else float("nan"),
        "tracking_samples": t.n,
        "speed_mean_m_s": speed_mean, "speed_var": a.speed_windows.variance,
        "taut_fraction": [c / a.samples if a.samples else float("nan") for c in a.taut_counts],
        "fk_mean_us": s.fk.stat.mean if s.fk.stat.n else s.fk_diag.stat.mean,
        "fk_source": "state" if s.fk.stat.n else ("diagnostics" if s.fk_diag.stat.n else None),
        "run_s": a.run_s, "figures": [f for f, _ in figures], "height_source": height_source,
        "dl0_source": s.dl0_source,
        "dl0_median_slack_m": s.dl0_medians(1.0),
        "dl0_median_taut_m": s.dl0_medians(0.0),
        "height_max": highest_cell(cells), "height_cell_m": HEIGHT_CELL_M,
        "trajectory_source": trajectory_source, "trajectory_note": trajectory_note,
    }
