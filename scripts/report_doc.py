"""A small document model for the reproduce report, rendered twice: to Markdown (report.md)
and to one self-contained HTML page (report.html: figures inline as base64 PNG, no external
resources, no JavaScript).

Inline text is a string or a list of strings and spans made by em(), strong(), code(), link().
"""
import base64
import html
import os
import re


class Span:
    def __init__(self, kind, text, href=None):
        self.kind, self.text, self.href = kind, text, href


def em(t):
    return Span("em", t)


def strong(t):
    return Span("strong", t)


def code(t):
    return Span("code", t)


def link(t, href):
    return Span("link", t, href)


def _parts(x):
    if x is None:
        return []
    if isinstance(x, (str, Span)):
        return [x]
    return list(x)


def md_inline(x, cell=False):
    out = []
    for p in _parts(x):
        if isinstance(p, str):
            out.append(p)
        elif p.kind == "em":
            out.append(f"*{p.text}*")
        elif p.kind == "strong":
            out.append(f"**{p.text}**")
        elif p.kind == "code":
            out.append(f"`{p.text}`")
        elif p.kind == "link":
            out.append(f"[{p.text}]({p.href})")
    s = "".join(out)
    return s.replace("|", "\\|").replace("\n", " ") if cell else s


def html_inline(x):
    out = []
    for p in _parts(x):
        if isinstance(p, str):
            out.append(html.escape(p))
        elif p.kind == "link":
            out.append(f'<a href="{html.escape(p.href)}">{html.escape(p.text)}</a>')
        else:
            tag = {"em": "em", "strong": "strong", "code": "code"}[p.kind]
            out.append(f"<{tag}>{html.escape(p.text)}</{tag}>")
    return "".join(out)


def plain(x):
    return "".join(p if isinstance(p, str) else p.text for p in _parts(x))


def slug(text):
    s = re.sub(r"[^a-z0-9]+", "-", plain(text).lower()).strip("-")
    return s or "section"


VERDICT_CLASS = {
    "confirmed": "ok",
    "confirmed approximately": "ok",
    "mostly": "partly",
    "partly": "partly",
    "not reproduced": "bad",
    "finding": "finding",
    "not measured": "na",
}


class Doc:
    def __init__(self, title):
        self.title = title
        self.blocks = []
        self._ids = set()

    def _id(self, text):
        base = slug(text)
        i, s = 1, base
        while s in self._ids:
            i += 1
            s = f"{base}-{i}"
        self._ids.add(s)
        return s

    def heading(self, level, text):
        self.blocks.append(("h", level, text, self._id(text)))

    def para(self, text):
        self.blocks.append(("p", text))

    def bullets(self, items):
        self.blocks.append(("ul", list(items)))

    def table(self, header, rows, italic_rows=(), caption=None):
        """rows: lists of inline cells; rows whose index is in italic_rows are a reference."""
        self.blocks.append(("table", header, rows, set(italic_rows), caption))

    def claims(self, claims):
        """claims: (claim, measured, verdict word, verdict detail)."""
        self.blocks.append(("claims", list(claims)))

    def figure(self, name, caption, alt, d, short=None):
        self.blocks.append(("fig", name, caption, alt, d, short or name))

    def meta(self, rows):
        """A two-column table of settings: (name, inline value)."""
        self.blocks.append(("meta", list(rows)))

    # ---- Markdown ----

    def markdown(self):
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            k = b[0]
            if k == "h":
                out += ["#" * b[1] + " " + md_inline(b[2]), ""]
            elif k == "p":
                out += [md_inline(b[1]), ""]
            elif k == "ul":
                out += [f"* {md_inline(i)}" for i in b[1]] + [""]
            elif k == "table":
                _, header, rows, italic, caption = b
                if caption:
                    out += [md_inline(caption), ""]
                out.append("| " + " | ".join(md_inline(h, True) for h in header) + " |")
                out.append("|" + "---|" * len(header))
                for i, r in enumerate(rows):
                    cells = [md_inline(c, True) for c in r]
                    if i in italic:
                        cells = [f"*{c}*" if c else c for c in cells]
                    out.append("| " + " | ".join(cells) + " |")
                out.append("")
            elif k == "claims":
                out.append("| paper says | we measured | verdict |")
                out.append("|---|---|---|")
                for claim, measured, word, detail in b[1]:
                    v = f"**{word}**" + (f": {md_inline(detail, True)}" if detail else "")
                    out.append(f"| {md_inline(claim, True)} | {md_inline(measured, True)} | {v} |")
                out.append("")
            elif k == "meta":
                out += ["| setting | value |", "|---|---|"]
                out += [f"| {md_inline(n, True)} | {md_inline(v, True)} |" for n, v in b[1]]
                out.append("")
            elif k == "fig":
                _, name, caption, alt, d, short = b
                out += [f"### {md_inline(short)}", "", md_inline(caption), "", f"![{md_inline(alt, True)}]({name}.png)", "",
                        f"(vector: [{name}.svg]({name}.svg))", ""]
        return "\n".join(out).rstrip("\n") + "\n"

    # ---- HTML ----

    def html(self):
        toc = []
        fig_no = 0
        for b in self.blocks:
            if b[0] == "h" and b[1] <= 3:
                toc.append((b[1], b[3], b[2]))
            elif b[0] == "fig":
                fig_no += 1
                toc.append((3, b[1], f"Figure {fig_no}: {plain(b[5])}"))
        body = []
        fig_no = 0
        for b in self.blocks:
            k = b[0]
            if k == "h":
                lvl = min(b[1] + 0, 6)
                body.append(f'<h{lvl} id="{b[3]}">{html_inline(b[2])}</h{lvl}>')
            elif k == "p":
                body.append(f"<p>{html_inline(b[1])}</p>")
            elif k == "ul":
                body.append("<ul>" + "".join(f"<li>{html_inline(i)}</li>" for i in b[1]) + "</ul>")
            elif k == "table":
                _, header, rows, italic, caption = b
                t = ['<div class="scroll"><table>']
                if caption:
                    t.append(f"<caption>{html_inline(caption)}</caption>")
                t.append("<thead><tr>" + "".join(f'<th scope="col">{html_inline(h)}</th>' for h in header) + "</tr></thead><tbody>")
                for i, r in enumerate(rows):
                    cls = ' class="ref"' if i in italic else ""
                    t.append(f"<tr{cls}>" + "".join(f"<td>{html_inline(c)}</td>" for c in r) + "</tr>")
                t.append("</tbody></table></div>")
                body.append("".join(t))
            elif k == "claims":
                t = ['<div class="scroll"><table class="claims"><thead><tr><th scope="col">paper says</th>'
                     '<th scope="col">we measured</th><th scope="col">verdict</th></tr></thead><tbody>']
                for claim, measured, word, detail in b[1]:
                    cls = VERDICT_CLASS.get(word, "na")
                    v = f'<span class="verdict {cls}">{html.escape(word)}</span>'
                    if detail:
                        v += f"<br>{html_inline(detail)}"
                    t.append(f'<tr class="claim"><td>{html_inline(claim)}</td><td>{html_inline(measured)}</td>'
                             f"<td>{v}</td></tr>")
                t.append("</tbody></table></div>")
                body.append("".join(t))
            elif k == "meta":
                body.append('<table class="meta"><tbody>' + "".join(
                    f'<tr><th scope="row">{html_inline(n)}</th><td>{html_inline(v)}</td></tr>' for n, v in b[1]) +
                    "</tbody></table>")
            elif k == "fig":
                _, name, caption, alt, d, short = b
                fig_no += 1
                with open(os.path.join(d, name + ".png"), "rb") as f:
                    data = base64.b64encode(f.read()).decode("ascii")
                body.append(
                    f'<figure id="{name}"><img src="data:image/png;base64,{data}" alt="{html.escape(plain(alt), quote=True)}">'
                    f"<figcaption><strong>Figure {fig_no}: {html_inline(short)}.</strong> {html_inline(caption)} "
                    f'(<a href="{name}.svg">SVG</a>, <a href="{name}.png">PNG</a>)</figcaption></figure>')
        toc_html = "".join(f'<li class="l{lvl}"><a href="#{ident}">{html_inline(text)}</a></li>' for lvl, ident, text in toc)
        return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{html.escape(self.title)}</title>
<style>
body {{ font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; font-size: 16px; line-height: 1.45;
       color: #111; background: #fff; max-width: 1200px; margin: 0 auto; padding: 1em 1.5em 4em; }}
h1 {{ font-size: 1.7em; }} h2 {{ font-size: 1.35em; border-bottom: 1px solid #ccc; margin-top: 2em; }}
h3 {{ font-size: 1.1em; }}
table {{ border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 0.95em; }}
th, td {{ border: 1px solid #bbb; padding: 0.3em 0.55em; vertical-align: top; text-align: left; }}
thead th {{ background: #eef1f5; }}
caption {{ caption-side: top; text-align: left; padding-bottom: 0.3em; }}
tr.ref td {{ font-style: italic; color: #333; background: #fafafa; }}
.scroll {{ overflow-x: auto; }}
table.claims {{ width: 100%; }} table.claims td:nth-child(1) {{ width: 22%; }}
table.claims td:nth-child(2) {{ width: 42%; }}
table.meta th {{ background: #f6f7f9; font-weight: normal; }}
.verdict {{ font-weight: bold; padding: 0 0.3em; border-radius: 3px; }}
.verdict.ok {{ background: #d9f2dd; color: #0b4d16; }}
.verdict.partly {{ background: #fff1c7; color: #5c4300; }}
.verdict.bad {{ background: #fbd9d9; color: #6d0c0c; }}
.verdict.finding {{ background: #dce8fb; color: #0d356e; }}
.verdict.na {{ background: #eee; color: #333; }}
figure {{ margin: 1.5em 0; }}
figure img {{ max-width: 100%; height: auto; border: 1px solid #ddd; }}
figcaption {{ margin-top: 0.4em; }}
nav.toc {{ background: #f6f7f9; border: 1px solid #ddd; padding: 0.5em 1em; }}
nav.toc ul {{ margin: 0.2em 0; padding-left: 1.2em; }} nav.toc li.l3 {{ margin-left: 1.2em; font-size: 0.95em; }}
code {{ font-family: "DejaVu Sans Mono", monospace; font-size: 0.92em; background: #f3f3f3; padding: 0 0.2em; }}
a {{ color: #0645ad; }}
</style>
</head>
<body>
<header><h1 id="top">{html.escape(self.title)}</h1></header>
<nav class="toc" aria-label="Contents"><h2 id="contents">Contents</h2><ul>{toc_html}</ul></nav>
<main>
{chr(10).join(body)}
</main>
</body>
</html>
"""
