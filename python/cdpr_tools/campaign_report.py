"""The report of a campaign: DIR/report.md and DIR/report.html (the same tables) with figures
beside them: the designs ranked (worst tracking over their seeds, then the structure's peak),
the spread over seeds, the README's comparison and ablation tables (mean / worst over seeds),
and tracking against each design's own scores (smallest radius of curvature, crossings)."""
import html
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from . import trajectory  # noqa: E402

VARIANT_LABELS = {"method": "the method", "constant-radius": "constant radius",
                  "no-slack-regulation": "no slack regulation",
                  "no-tilt-correction": "no tilt correction", "ideal-cables": "ideal cables"}


def value(row, *keys):
    """A number of a case's summary (None when missing or null)."""
    v = row.get("summary")
    for k in keys:
        if not isinstance(v, dict):
            return None
        v = v.get(k)
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def design_scores(path):
    """Name, length, smallest radius of curvature and crossings of a trajectory file (its
    design_trajectories scores when it has them)."""
    t = trajectory.load(path)
    scores = t.get("scores") if isinstance(t.get("scores"), dict) else {}
    curve = t["curve"]
    radius = scores.get("min_radius_m")
    crossings = scores.get("self_intersections")
    return {"name": str(t["name"]), "file": os.path.basename(path),
            "length_m": scores.get("length_m") or curve.length(),
            "min_radius_m": radius if radius is not None else float(curve.curvature_radius().min()),
            "crossings": crossings if crossings is not None else curve.self_intersections(2000)}


def _f(v, digits=2, sign=False):
    if v is None:
        return "–"
    return ("%+.*f" if sign else "%.*f") % (digits, v)


def _mean(values):
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def _worst(values, key=abs):
    values = [v for v in values if v is not None]
    return max(values, key=key) if values else None


def _std(values):
    values = [v for v in values if v is not None]
    if len(values) < 2:
        return None
    m = sum(values) / len(values)
    return math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1))


def _done(rows):
    return [r for r in rows if r["status"] == "done"]


def ranking(rows, scores):
    """Designs ranked on the method's cases (all cases when the method is not in the grid)."""
    base = [r for r in _done(rows) if r["variant"] == "method"] or _done(rows)
    by_design = {}
    for r in base:
        by_design.setdefault(r["trajectory"], []).append(r)
    table = []
    for path, runs in by_design.items():
        maxima = [value(r, "tracking", "max_mm") for r in runs]
        peaks = [value(r, "powder_peak_mm") for r in runs]
        table.append({"path": path, "runs": runs, "worst": _worst(maxima), "mean": _mean(maxima),
                      "peak": _worst(peaks), "passed": sum(r["result"] == "PASS" for r in runs),
                      "score": scores.get(path, {})})
    inf = float("inf")
    table.sort(key=lambda d: (d["worst"] if d["worst"] is not None else inf,
                              d["peak"] if d["peak"] is not None else inf))
    return table


ABLATION_COLUMNS = (
    ("tracking mean", ("tracking", "mean_mm"), 2, True),
    ("tracking max", ("tracking", "max_mm"), 2, False),
    ("speed (%)", ("speed", "error_percent"), 2, True),
    ("B estimate mean", ("b_estimate", "mean_mm"), 2, False),
    ("B estimate max", ("b_estimate", "max_mm"), 2, False),
    ("fix RMS", ("lidar_fix", "rms_mm"), 2, False),
    ("height max", ("height_fix", "max_mm"), 2, False),
    ("yaw max (°)", ("yaw_error_max_deg",), 3, False),
    ("slack identified (%)", ("slack_identified_fraction",), 3, False),
    ("radius RMS", ("drum_radius_error_rms_mm",), 3, False),
)


def ablation_table(rows, variants):
    header = ["run", "cases"] + [c[0] for c in ABLATION_COLUMNS]
    body = []
    for variant in variants:
        runs = [r for r in _done(rows) if r["variant"] == variant]
        if not runs:
            continue
        line = [VARIANT_LABELS.get(variant, variant), str(len(runs))]
        for _, keys, digits, sign in ABLATION_COLUMNS:
            values = [value(r, *keys) for r in runs]
            if keys == ("slack_identified_fraction",):
                values = [None if v is None else 100.0 * v for v in values]
                worst = _worst(values, key=lambda v: -v)
            else:
                worst = _worst(values)
            line.append("%s / %s" % (_f(_mean(values), digits, sign), _f(worst, digits, sign)))
        body.append(line)
    return header, body


def comparison_table(rows):
    """The method against the published machine (the README's first table)."""
    runs = [r for r in _done(rows) if r["variant"] == "method"]
    if not runs:
        return None
    lines = (
        ("tracking mean", "|mean| ≤ 2 mm", "−0.26 mm", ("tracking", "mean_mm"), " mm", True),
        ("tracking max", "≤ 2 cm", "48.2 mm (required 5 cm)", ("tracking", "max_mm"), " mm", False),
        ("speed", "within 0.3 %", "3.0168 cm/s", ("speed", "error_percent"), " %", True),
        ("static localisation (x, y)", "≤ 2 mm", "±2 mm", ("static_fix_error_mm",), " mm", False),
        ("localisation while moving (RMS)", "≤ 5 mm", "±2 cm", ("lidar_fix", "rms_mm"), " mm", False),
        ("localisation while moving (max)", "≤ 2 cm", "±2 cm", ("lidar_fix", "max_mm"), " mm", False),
        ("yaw", "≤ 0.2°", "—", ("yaw_error_max_deg",), "°", False),
        ("B estimate mean", "", "—", ("b_estimate", "mean_mm"), " mm", False),
        ("B estimate max", "≤ 1 cm", "—", ("b_estimate", "max_mm"), " mm", False),
        ("height fix", "≤ 5 mm", "—", ("height_fix", "max_mm"), " mm", False),
        ("FK time p99.9", "", "0.3 ms (mean)", ("fk", "p999_us"), " µs", False),
        ("FK certified", "", "", ("fk", "certified_fraction"), "", False),
    )
    header = ["quantity", "goal", "published machine", "mean of %d cases" % len(runs), "worst case"]
    body = []
    for label, goal, published, keys, unit, sign in lines:
        values = [value(r, *keys) for r in runs]
        digits = 4 if keys == ("fk", "certified_fraction") else (3 if unit == "°" else 2)
        worst = _worst(values, key=lambda v: -v) if keys == ("fk", "certified_fraction") else _worst(values)
        body.append([label, goal, published, _f(_mean(values), digits, sign) + unit,
                     _f(worst, digits, sign) + unit])
    passed = sum(r["result"] == "PASS" for r in runs)
    return header, body, "%d of %d cases PASS." % (passed, len(runs))


def spread_table(rows, scores):
    header = ["design", "variant", "seeds", "tracking max per seed (mm)", "min", "mean", "max", "std"]
    body = []
    groups = {}
    for r in _done(rows):
        groups.setdefault((r["trajectory"], r["variant"]), []).append(r)
    for (path, variant), runs in groups.items():
        maxima = [value(r, "tracking", "max_mm") for r in runs]
        known = [v for v in maxima if v is not None]
        body.append([scores.get(path, {}).get("file", os.path.basename(path)), variant,
                     str(len(runs)), ", ".join("%d: %s" % (r["seed"], _f(m)) for r, m in zip(runs, maxima)),
                     _f(min(known) if known else None), _f(_mean(known)),
                     _f(max(known) if known else None), _f(_std(known))])
    return header, body


def _figures(directory, ranked, rows, variants):
    names = []
    if ranked:
        fig, ax = plt.subplots(figsize=(max(5, 0.6 * len(ranked) + 2), 3.5))
        for i, d in enumerate(ranked):
            ys = [value(r, "tracking", "max_mm") for r in d["runs"]]
            ax.scatter([i] * len(ys), [y if y is not None else float("nan") for y in ys], s=12, color="k")
            if d["worst"] is not None:
                ax.bar(i, d["worst"], color="#88aadd")
        ax.set_xticks(range(len(ranked)))
        ax.set_xticklabels([d["score"].get("file", "?") for d in ranked], rotation=45, ha="right",
                           fontsize=7)
        ax.set_ylabel("tracking max (mm)")
        ax.set_title("designs ranked: worst over seeds (bar), each seed (dot)")
        fig.tight_layout()
        fig.savefig(os.path.join(directory, "designs.png"), dpi=100)
        plt.close(fig)
        names.append(("designs.png", "designs ranked"))
        fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), sharey=True)
        for ax, key, label in ((axes[0], "min_radius_m", "smallest radius of curvature (m)"),
                               (axes[1], "crossings", "self-intersections")):
            xs = [d["score"].get(key) for d in ranked]
            ax.scatter(xs, [d["worst"] if d["worst"] is not None else float("nan") for d in ranked])
            ax.set_xlabel(label)
        axes[0].set_ylabel("worst tracking max (mm)")
        fig.tight_layout()
        fig.savefig(os.path.join(directory, "tracking_vs_scores.png"), dpi=100)
        plt.close(fig)
        names.append(("tracking_vs_scores.png", "tracking against the design's scores"))
    present = [v for v in variants if any(r["variant"] == v for r in _done(rows))]
    if len(present) > 1:
        fig, ax = plt.subplots(figsize=(6, 3.2))
        for i, v in enumerate(present):
            ys = [value(r, "tracking", "max_mm") for r in _done(rows) if r["variant"] == v]
            ys = [y for y in ys if y is not None]
            if ys:
                ax.bar(i, max(ys), color="#ddaa88")
                ax.scatter([i] * len(ys), ys, s=12, color="k")
        ax.set_xticks(range(len(present)))
        ax.set_xticklabels([VARIANT_LABELS.get(v, v) for v in present], rotation=20, ha="right")
        ax.set_ylabel("tracking max (mm)")
        ax.set_title("ablations: worst (bar), each case (dot)")
        fig.tight_layout()
        fig.savefig(os.path.join(directory, "ablations.png"), dpi=100)
        plt.close(fig)
        names.append(("ablations.png", "ablations"))
    return names


def write_report(directory, campaign, rows, run_info):
    """Writes report.md, report.html and the figures; returns the two report paths."""
    scores = {}
    for path in campaign.trajectories:
        try:
            scores[path] = design_scores(path)
        except trajectory.TrajectoryError:
            scores[path] = {"file": os.path.basename(path)}
    ranked = ranking(rows, scores)
    sections = []  # (title, text, table or None)
    failed = [r for r in rows if r["status"] != "done"]
    overview = ["campaign \"%s\" (%s): %d cases, %d recorded, %d done, %d failed" % (
        campaign.name, campaign.path, len(campaign.cases), len(rows), len(rows) - len(failed),
        len(failed))]
    overview += ["%s: %s" % kv for kv in run_info]
    sections.append(("Campaign", overview, None))
    rank_header = ["rank", "design", "file", "cases", "PASS", "worst tracking max (mm)",
                   "mean tracking max (mm)", "structure peak (mm)", "smallest radius (m)",
                   "crossings"]
    rank_body = [[str(i + 1), str(d["score"].get("name", "?")), d["score"].get("file", "?"),
                  str(len(d["runs"])), str(d["passed"]), _f(d["worst"]), _f(d["mean"]),
                  _f(d["peak"], 1), _f(d["score"].get("min_radius_m"), 3),
                  str(d["score"].get("crossings", "–"))] for i, d in enumerate(ranked)]
    sections.append(("Designs ranked", ["by the worst tracking over their seeds, then the "
                                        "structure's peak (the tallest powder)"],
                     (rank_header, rank_body)))
    comparison = comparison_table(rows)
    if comparison:
        sections.append(("The method against the published machine", [comparison[2]],
                         comparison[:2]))
    sections.append(("Ablations", ["mean / worst over the cases of each variant; mm unless said"],
                     ablation_table(rows, campaign.variants)))
    sections.append(("Spread over seeds", [], spread_table(rows, scores)))
    if failed:
        sections.append(("Failed cases", [], (["case", "attempts", "reason"], [
            ["%s seed %s %s" % (os.path.basename(r["trajectory"]), r["seed"], r["variant"]),
             str(r["attempts"]), r["reason"] or ""] for r in failed])))
    figures = _figures(directory, ranked, rows, campaign.variants)
    md = os.path.join(directory, "report.md")
    with open(md, "w") as out:
        out.write(_markdown(campaign.name, sections, figures))
    page = os.path.join(directory, "report.html")
    with open(page, "w") as out:
        out.write(_html(campaign.name, sections, figures))
    return md, page


def _markdown(name, sections, figures):
    out = ["# Campaign: %s" % name, ""]
    for title, lines, table in sections:
        out += ["## " + title, ""] + ["%s  " % l for l in lines] + ([""] if lines else [])
        if table:
            header, body = table
            out.append("| " + " | ".join(header) + " |")
            out.append("|" + "---|" * len(header))
            out += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
            out.append("")
    if figures:
        out += ["## Figures", ""] + ["![%s](%s)" % (label, f) for f, label in figures] + [""]
    return "\n".join(out)


def _html(name, sections, figures):
    e = html.escape
    out = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\"><title>%s</title>" % e(name),
           "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
           "td,th{border:1px solid #999;padding:2px 6px;font-size:90%}</style></head><body>",
           "<h1>Campaign: %s</h1>" % e(name)]
    for title, lines, table in sections:
        out.append("<h2>%s</h2>" % e(title))
        out += ["<p>%s</p>" % e(l) for l in lines]
        if table:
            header, body = table
            out.append("<table><tr>" + "".join("<th>%s</th>" % e(h) for h in header) + "</tr>")
            out += ["<tr>" + "".join("<td>%s</td>" % e(c) for c in row) + "</tr>" for row in body]
            out.append("</table>")
    for f, label in figures:
        out.append("<h2>%s</h2><img src=\"%s\" alt=\"%s\">" % (e(label), e(f), e(label)))
    out.append("</body></html>")
    return "\n".join(out) + "\n"
