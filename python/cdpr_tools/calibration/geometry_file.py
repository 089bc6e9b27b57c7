"""The calibrated geometry file: the template's text with its cables and walls rewritten (its
other sections and their comments kept verbatim), and the header saying where it comes from."""
import datetime
import re
import textwrap

import yaml

from .measurements import WALLS
from .yaml_input import CalibrationError, _shown


def _num(value, digits):
    text = "%.*f" % (digits, value)
    if float(text) == 0.0:
        text = "%.*f" % (digits, 0.0)
    return text


def _vec(values, digits):
    return "[" + ", ".join(_num(v, digits) for v in values) + "]"


def _scalar(value):
    if isinstance(value, bool) or value is None or not isinstance(value, float):
        return _shown(value)
    text = repr(value)
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = mantissa + ".0e" + exponent
    return text


def _flow(value):
    if isinstance(value, dict):
        return "{" + ", ".join("%s: %s" % (k, _flow(v)) for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    return _scalar(value)


def _block(key, value):
    """A top-level section in the layout of config/geometry/reference.yaml."""
    if not isinstance(value, (dict, list)):
        return "%s: %s\n" % (key, _scalar(value))
    lines = ["%s:" % key]
    if isinstance(value, list):
        lines.extend("  - %s" % _flow(item) for item in value)
    else:
        lines.extend("  %s: %s" % (k, _flow(v)) for k, v in value.items())
    return "\n".join(lines) + "\n"


def calibrated_document(template, result):
    """The template with A, A0 and the three walls replaced, at the written precision."""
    document = dict(template)
    cables = []
    for cable, (_, a, a0) in zip(template["cables"], result.anchors):
        entry = dict(cable)
        entry["A"] = [float(_num(v, 4)) for v in a]
        entry["A0"] = [float(_num(v, 4)) for v in a0]
        cables.append(entry)
    document["cables"] = cables
    walls = dict(template["walls"])
    for name in WALLS:
        normal, d, _ = result.walls[name]
        walls[name] = {"normal": [float(_num(v, 7)) for v in normal], "d": float(_num(d, 4))}
    document["walls"] = walls
    return document


def _sections(text):
    """Top-level chunks of a block-mapping YAML text: [(key or None, comment lines, body)]."""
    chunks = []
    pending = []
    key, head, body = None, [], []
    for line in text.splitlines(keepends=True):
        match = re.match(r"^([A-Za-z_][\w-]*)\s*:", line)
        if match:
            chunks.append((key, head, body))
            key, head, body = match.group(1), pending, [line]
            pending = []
        elif line[:1] in (" ", "\t") and line.strip() and not line.lstrip().startswith("#"):
            body.extend(pending)
            body.append(line)
            pending = []
        else:
            pending.append(line)
    chunks.append((key, head, body + pending))
    return chunks


def geometry_text(template_text, template, result, header):
    """The calibrated geometry file: the template's unmeasured sections verbatim (with their
    comments), cables and walls rewritten, and a header saying where it comes from."""
    document = calibrated_document(template, result)
    walls = document["walls"]
    walls_text = ["walls:"]
    for name in WALLS:
        walls_text.append("  %s:%s{normal: %s, d: %s}" % (
            name, " " * (6 - len(name)), _vec(walls[name]["normal"], 7), _num(walls[name]["d"], 4)))
    for name, value in walls.items():
        if name not in WALLS:
            walls_text.append("  %s: %s  # from the template" % (name, _flow(value)))
    cable_lines = ["cables:"]
    for cable in document["cables"]:
        rest = {k: v for k, v in cable.items() if k not in ("name", "A", "A0")}
        extra = "".join(", %s: %s" % (k, _flow(v)) for k, v in rest.items())
        cable_lines.append("  - {name: %s, A: %s, A0: %s%s}" % (
            _flow(cable["name"]), _vec(cable["A"], 4), _vec(cable["A0"], 4), extra))
    generated = {"cables": "\n".join(cable_lines) + "\n", "walls": "\n".join(walls_text) + "\n"}
    out = ["".join("# %s\n" % line if line else "#\n" for line in header.splitlines())]
    chunks = _sections(template_text)
    keys = [key for key, _, _ in chunks if key is not None]
    if sorted(keys) == sorted(template.keys()) and len(keys) == len(set(keys)):
        first = True
        for key, head, body in chunks:
            if key is None:
                continue
            # The comments above the first key are the template's own header: replaced.
            out.append("" if first else "".join(head))
            first = False
            out.append(generated[key] if key in generated else "".join(body))
        text = "".join(out)
        if _loads_as(text, document):
            return text
    # A template laid out otherwise: every section written in the reference's layout.
    text = "".join(out[:1]) + "".join(
        generated[key] if key in generated else _block(key, value) for key, value in document.items())
    if not _loads_as(text, document):
        raise CalibrationError("internal error: the written geometry does not read back as computed")
    return text


def _loads_as(text, document):
    try:
        return yaml.safe_load(text) == document
    except yaml.YAMLError:
        return False


def output_header(measurements_path, template_path, description, result):
    today = datetime.date.today().isoformat()
    origin = textwrap.wrap(
        "Geometry of the machine calibrated by `calibrate` from theodolite measurements (%s,"
        " %s): %s A, A0 and the WEST, EAST and NORTH walls are measured; every other value is"
        " copied from the template %s." % (
            measurements_path, today,
            (description.strip() + ".") if description else "no description given.",
            template_path), 92)
    lines = origin + [
        "",
        "World frame: z up, z = 0 on the floor (the theodolite's height below its centre);",
        "x along the WEST wall's normal into the room (towards EAST), so that the WEST wall is",
        "parallel to y, y towards NORTH; the origin is on the floor at the template's",
        "distances from the WEST wall (%.4f m) and from the NORTH wall (%.4f m), so that the"
        % (-result.walls["WEST"][1], -result.walls["NORTH"][1]),
        "template's world-frame values (workspace, EAST window) stay where they were in the",
        "room. Units: SI (m, kg, s, rad).",
    ]
    return "\n".join(lines) + "\n"

