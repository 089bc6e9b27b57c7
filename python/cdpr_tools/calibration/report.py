"""What tools/calibrate prints: the theodolite's place, every anchor with its marker
residuals, every wall with its point residuals and leans, and a summary."""
import math

import numpy as np

from .fit import MAX_WINCH_AXIS_OFFSET_M
from .geometry_file import _vec
from .measurements import WALLS


def report_lines(result, template_path):
    lines = []
    deg = math.degrees(result.yaw)
    t = result.translation
    lines.append("theodolite -> world: p_world = Rz(%.4f deg) p_theodolite + [%.4f, %.4f, %.4f] m"
                 % (deg, t[0], t[1], t[2]))
    lines.append("  (the theodolite stands at x %.4f, y %.4f m, %.4f m above the floor; its"
                 " x axis points %.2f deg from the world x axis)" % (t[0], t[1], t[2], deg))
    lines.append("")
    lines.append("anchors (world, m) and marker residuals (mm):")
    all_residuals = []
    for label, key, point, heading, residuals in result.devices:
        text = "  ".join("%s %5.2f" % (name, r) for name, r in residuals)
        lines.append("  %-22s %-3s %s  heading %7.2f deg   %s" % (
            label, key, _vec(point, 4), math.degrees(heading), text))
        all_residuals.extend((r, "%s.%s" % (label, name)) for name, r in residuals)
    lines.append("")
    lines.append("walls (world: normal into the room, d; point residuals mm; mark leans mrad):")
    wall_residuals = []
    for name in WALLS:
        normal, d, fit = result.walls[name]
        lines.append("  %-5s normal %s  d %8.4f m" % (name, _vec(normal, 7), d))
        by_mark = {}
        for label, k, distance in fit.residuals:
            by_mark.setdefault(label, []).append(1e3 * distance)
            wall_residuals.append((abs(1e3 * distance), "%s[%d]" % (label, k)))
        for label, lean, into_room, span in fit.leans:
            lines.append("    %-14s residuals %s   lean %4.2f mrad (%+.2f into the room) over %.2f m"
                         % (label.split(".", 1)[1], " ".join("%+5.2f" % r for r in by_mark[label]),
                            1e3 * float(np.linalg.norm(lean)), 1e3 * into_room, span))
    lines.append("")
    device_rms = math.sqrt(np.mean([r * r for r, _ in all_residuals]))
    worst = max(all_residuals)
    wall_rms = math.sqrt(np.mean([r * r for r, _ in wall_residuals]))
    wall_worst = max(wall_residuals)
    lean_worst = max((1e3 * float(np.linalg.norm(lean)), label)
                     for _, (_, _, fit) in result.walls.items() for label, lean, _, _ in fit.leans)
    east = result.walls["EAST"]
    width = -east[1] - result.walls["WEST"][1]
    lines.append("summary: %d device markers, residual %.2f mm RMS, %.2f mm max (%s);"
                 % (len(all_residuals), device_rms, worst[0], worst[1]))
    lines.append("         %d wall points, %.2f mm RMS off their planes, %.2f mm max (%s);"
                 " lean %.2f mrad max (%s)" % (len(wall_residuals), wall_rms, wall_worst[0],
                                               wall_worst[1], lean_worst[0], lean_worst[1]))
    angle_ew = math.degrees(math.acos(min(1.0, -float(east[0] @ result.walls["WEST"][0]))))
    angle_wn = math.degrees(math.acos(max(-1.0, min(1.0, float(result.walls["NORTH"][0]
                                                                 @ result.walls["WEST"][0])))))
    lines.append("         room: WEST-EAST %.4f m apart at y = 0, EAST %.3f deg from parallel,"
                 " NORTH %.3f deg from square" % (width, angle_ew, 90.0 - angle_wn))
    offsets = [(1e3 * float(np.linalg.norm(a[:2] - a0[:2])), name) for name, a, a0 in result.anchors]
    lines.append("         winches under their pulleys: %.2f mm max horizontal offset (%s; the core"
                 " allows %.1f)" % (max(offsets)[0], max(offsets)[1], 1e3 * MAX_WINCH_AXIS_OFFSET_M))
    lines.append("         origin at %.4f m from WEST and %.4f m from NORTH (the template's, %s)"
                 % (-result.walls["WEST"][1], -result.walls["NORTH"][1], template_path))
    return lines
