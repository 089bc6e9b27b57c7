"""The report's document — a list of (kind, ...) items: h1, h2, p, ul, table, img — rendered
as Markdown and as one HTML page with the same content."""
import html


def render_markdown(doc):
    out = []
    for item in doc:
        kind = item[0]
        if kind == "h1":
            out.append("# " + item[1])
        elif kind == "h2":
            out.append("## " + item[1])
        elif kind == "p":
            out.append(item[1])
        elif kind == "ul":
            out.append("\n".join("- " + line for line in item[1]))
        elif kind == "table":
            header, rows = item[1], item[2]
            lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
            out.append("\n".join(lines))
        elif kind == "img":
            out.append("![%s](%s)\n\n*%s*" % (item[2], item[1], item[2]))
    return "\n\n".join(out) + "\n"


def _inline_html(text):
    escaped = html.escape(text)
    parts = escaped.split("**")
    return "".join(("<strong>%s</strong>" % p) if i % 2 else p for i, p in enumerate(parts))


def render_html(doc, title):
    out = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\"><title>%s</title>" % html.escape(title),
           "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
           "table{border-collapse:collapse}td,th{border:1px solid #aaa;padding:3px 8px;text-align:left}"
           "img{max-width:100%}</style></head><body>"]
    for item in doc:
        kind = item[0]
        if kind in ("h1", "h2"):
            out.append("<%s>%s</%s>" % (kind, _inline_html(item[1]), kind))
        elif kind == "p":
            out.append("<p>%s</p>" % _inline_html(item[1]))
        elif kind == "ul":
            out.append("<ul>%s</ul>" % "".join("<li>%s</li>" % _inline_html(line) for line in item[1]))
        elif kind == "table":
            header, rows = item[1], item[2]
            out.append("<table><tr>%s</tr>%s</table>" % (
                "".join("<th>%s</th>" % html.escape(h) for h in header),
                "".join("<tr>%s</tr>" % "".join("<td>%s</td>" % _inline_html(c) for c in row)
                        for row in rows)))
        elif kind == "img":
            out.append("<figure><img src=\"%s\" alt=\"%s\"><figcaption>%s</figcaption></figure>" %
                       (html.escape(item[1]), html.escape(item[2]), html.escape(item[2])))
    out.append("</body></html>")
    return "\n".join(out) + "\n"
