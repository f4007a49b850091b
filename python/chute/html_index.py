"""index.html: every figure and the summary table in one page that opens from
the file system (relative links only, no script, no server). Every string
that comes from the results (names, paths, spec values, messages) is escaped."""
from __future__ import annotations

from html import escape

STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 110em; }
img { max-width: 100%; border: 1px solid #ddd; }
table { border-collapse: collapse; font-size: 0.8em; }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: right; white-space: nowrap; }
th { background: #f4f4f4; position: sticky; top: 0; }
.problems li { color: #a00; }
"""


def page(title: str, figures: list[tuple[str, str]], skipped: list[tuple[str, str]],
         problems: list[str], header: list[str], body: list[list[str]], inputs: list[str]) -> str:
    e = escape
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{e(title)}</title><style>{STYLE}</style></head><body>",
        f"<h1>{e(title)}</h1>",
        f"<p>{len(body)} result directories from: {e(', '.join(inputs))}. "
        'The table is also in <a href="summary.csv">summary.csv</a>.</p>',
    ]
    if problems:
        parts.append('<h2>Not read</h2><ul class="problems">')
        parts += [f"<li>{e(p)}</li>" for p in problems]
        parts.append("</ul>")
    if skipped:
        parts.append("<h2>Figures not made</h2><ul>")
        parts += [f"<li>{e(t)}: {e(why)}</li>" for t, why in skipped]
        parts.append("</ul>")
    for stem, t in figures:
        parts.append(f'<h2>{e(t)}</h2><p><img src="{e(stem)}.png" alt="{e(t)}"></p>'
                     f'<p><a href="{e(stem)}.svg">SVG</a> · <a href="{e(stem)}.png">PNG</a></p>')
    parts.append("<h2>Summary</h2><div style=\"overflow:auto\"><table><tr>")
    parts += [f"<th>{e(h)}</th>" for h in header]
    parts.append("</tr>")
    for row in body:
        parts.append("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>")
    parts.append("</table></div></body></html>\n")
    return "\n".join(parts)
