"""The HTML report: one self-contained file (figures embedded as PNG) per reproduction.

:func:`write_report` takes the :class:`~linmotor.report.base.PaperReport` objects that the
papers' ``reproduce`` functions return and writes ``report.html``: a summary table of every
record at the top, then per paper its sections (text, tables with the paper's numbers beside
ours, figures), and the assumptions made where the papers are silent (read from
the paper's section of the assumptions text shipped with the package, docs/assumptions.md). A small inline script marks each ``<img>``
``data-status="loaded"`` or ``"failed"`` after the page has loaded (the browser test reads it).
"""

from __future__ import annotations

import base64
import html as _h
import math
import os
import re
import time
from pathlib import Path

from ..files import atomic_write

__all__ = ["markdown_to_html", "write_report", "render_report", "find_assumptions"]

SUMMARY_COLUMNS = ("scenario", "controller", "paper", "e_max_um", "e_rms_um", "e_final_um", "e_rms_final_um",
                   "e_meas_max_um", "e_meas_rms_um", "u_rms", "u_peak", "u_unit", "saturated_fraction",
                   "duration_s", "sim_wall_s", "status", "warnings")

CSS = """
:root { --fg:#1d2330; --muted:#5b6475; --line:#d9dde5; --accent:#2c5d9e; --bg:#fff; --alt:#f5f7fa; }
* { box-sizing: border-box; }
body { font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif;
       color: var(--fg); background: var(--bg); margin: 0; }
main { max-width: 1400px; margin: 0 auto; padding: 24px 20px 64px; }
main > p, main > ul, main > ol, .assumptions, figcaption, h3 + p { max-width: 1100px; }
h1 { font-size: 26px; margin: 8px 0 4px; }
h2 { font-size: 21px; margin: 40px 0 8px; padding-bottom: 4px; border-bottom: 2px solid var(--accent); }
h3 { font-size: 17px; margin: 28px 0 8px; }
h4, h5, h6 { font-size: 15px; margin: 18px 0 6px; }
p.meta { color: var(--muted); margin: 0 0 16px; }
nav.toc { background: var(--alt); border: 1px solid var(--line); border-radius: 6px; padding: 8px 16px; }
nav.toc ul { margin: 4px 0; padding-left: 20px; }
a { color: var(--accent); }
table { border-collapse: collapse; margin: 8px 0 18px; font-size: 13px; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid var(--line); padding: 3px 8px; text-align: left; }
th { background: var(--alt); font-weight: 600; vertical-align: bottom; }
td.num { text-align: right; white-space: nowrap; }
table.data { font-size: 12px; }
table.data th, table.data td { padding: 3px 4px; }
table.data td { background: var(--bg); }
tbody tr:nth-child(even) td { background: #fafbfc; }
/* the first column (a run's name) stays in view when a wide table scrolls sideways */
table.data th:first-child, table.data td:first-child { position: sticky; left: 0; z-index: 1; }
table.data th:first-child { background: var(--alt); }
table.data td:first-child { white-space: nowrap; }
.table-wrap { overflow-x: auto; }
ul.warnings { font-size: 13px; margin-top: 0; }
ul.warnings li { margin: 2px 0; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 4px 0; color: var(--fg); }
figure { margin: 12px 0 24px; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { color: var(--muted); font-size: 13px; margin-top: 4px; }
code { background: var(--alt); padding: 0 3px; border-radius: 3px; font-size: 90%; }
pre { background: var(--alt); padding: 8px 12px; overflow-x: auto; border-radius: 4px; }
.assumptions { background: #fbfaf4; border-left: 4px solid #d8c56a; padding: 4px 16px; margin: 16px 0; }
.bad { color: #b00020; font-weight: 600; }
.missing { color: #b00020; }
"""

# marks every <img> loaded/failed after the page's load event (used by the browser test)
SCRIPT = """
(function () {
  function mark() {
    var imgs = document.querySelectorAll('img'), ok = 0, bad = 0;
    imgs.forEach(function (im) {
      var good = im.complete && im.naturalWidth > 0;
      im.setAttribute('data-status', good ? 'loaded' : 'failed');
      if (good) { ok++; } else { bad++; }
    });
    document.body.setAttribute('data-figures', imgs.length + ' total, ' + ok + ' loaded, ' + bad + ' failed');
    document.querySelectorAll('.table-wrap').forEach(function (w) {  // columns hidden behind a scroll bar
      w.setAttribute('data-overflow', w.scrollWidth > w.clientWidth + 1 ? 'yes' : 'no');
    });
  }
  if (document.readyState === 'complete') { mark(); } else { window.addEventListener('load', mark); }
})();
"""


# ---- a tiny markdown converter (headings, paragraphs, lists, tables, code, emphasis, links) ----

def _inline(text: str) -> str:
    parts = re.split(r"(`[^`]+`)", text)
    out = []
    for part in parts:
        if part.startswith("`") and part.endswith("`") and len(part) > 1:
            out.append(f"<code>{_h.escape(part[1:-1])}</code>")
            continue
        s = _h.escape(part, quote=False)
        s = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", lambda m: f'<a href="{_h.escape(m.group(2))}">{m.group(1)}</a>', s)
        s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
        s = re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])", r"<em>\1</em>", s)
        s = re.sub(r"(?<![\w_])_(?!\s)(.+?)(?<!\s)_(?![\w_])", r"<em>\1</em>", s)
        out.append(s)
    return "".join(out)


def _table_cells(line: str, n: int = 0) -> list:
    """Cells of a markdown table row; a | inside `code` or escaped as \\| stays in its cell.

    With ``n`` (the header's cell count), surplus | (e.g. a norm ||x|| in the last column) stay
    in the last cell.
    """
    s = line.strip()
    if s.startswith("|"):
        s = s[1:]
    if s.endswith("|") and not s.endswith("\\|"):
        s = s[:-1]
    cells, cur, in_code, i = [], "", False, 0
    while i < len(s):
        ch = s[i]
        if ch == "\\" and i + 1 < len(s) and s[i + 1] == "|":
            cur += "|"
            i += 2
            continue
        if ch == "`":
            in_code = not in_code
        if ch == "|" and not in_code and not (n and len(cells) == n - 1):
            cells.append(cur)
            cur = ""
        else:
            cur += ch
        i += 1
    cells.append(cur)
    return [c.strip() for c in cells]


_SEP = re.compile(r"^\s*\|?\s*:?-+:?\s*(\|\s*:?-+:?\s*)*\|?\s*$")
_ITEM = re.compile(r"^(\s*)([-*+]|\d+[.)])\s+(.*)$")


def markdown_to_html(text: str, shift: int = 0) -> str:
    """Convert simple markdown to HTML; ``shift`` demotes headings (# -> h(1+shift))."""
    lines = text.replace("\r\n", "\n").split("\n")
    out, para, i = [], [], 0

    def flush():
        if para:
            out.append(f"<p>{_inline(' '.join(x.strip() for x in para))}</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        st = line.strip()
        if not st:
            flush()
            i += 1
        elif st.startswith("```"):
            flush()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            out.append(f"<pre><code>{_h.escape(chr(10).join(lines[i + 1:j]))}</code></pre>")
            i = j + 1
        elif m := re.match(r"^(#{1,6})\s+(.*?)\s*#*$", st):
            flush()
            level = min(6, len(m.group(1)) + shift)
            out.append(f"<h{level}>{_inline(m.group(2))}</h{level}>")
            i += 1
        elif "|" in st and i + 1 < len(lines) and _SEP.match(lines[i + 1]):
            flush()
            head = _table_cells(st)
            rows = []
            j = i + 2
            while j < len(lines) and "|" in lines[j] and lines[j].strip():
                rows.append(_table_cells(lines[j], len(head)))
                j += 1
            h = "".join(f"<th>{_inline(c)}</th>" for c in head)
            b = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows)
            out.append(f'<div class="table-wrap"><table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table></div>')
            i = j
        elif _ITEM.match(line):
            flush()
            ordered = _ITEM.match(line).group(2)[0].isdigit()
            items: list = []
            while i < len(lines):
                m = _ITEM.match(lines[i])
                if m:
                    items.append(m.group(3))
                elif lines[i].strip() and items and lines[i].startswith((" ", "\t")):
                    items[-1] += " " + lines[i].strip()  # continuation line
                else:
                    break
                i += 1
            tag = "ol" if ordered else "ul"
            out.append(f"<{tag}>" + "".join(f"<li>{_inline(x)}</li>" for x in items) + f"</{tag}>")
        elif st.startswith(">"):
            flush()
            quote = []
            while i < len(lines) and lines[i].strip().startswith(">"):
                quote.append(lines[i].strip()[1:].strip())
                i += 1
            out.append(f"<blockquote>{markdown_to_html(chr(10).join(quote), shift)}</blockquote>")
        else:
            para.append(line)
            i += 1
    flush()
    return "\n".join(out)


# ---- pieces ---------------------------------------------------------------------------------

def _fmt(x) -> str:
    if isinstance(x, float):
        if not math.isfinite(x):
            return "–" if math.isnan(x) else ("∞" if x > 0 else "−∞")
        return f"{x:.4g}"
    return str(x)


def frame_html(frame, caption: str = "") -> str:
    """A pandas DataFrame as an HTML table: numbers right-aligned (4 significant digits), text left.

    A named or non-default index is shown as the first column(s); MultiIndex columns are joined.
    """
    import numbers

    import pandas as pd

    cap = f"<p><strong>{_inline(caption)}</strong></p>" if caption else ""
    if not isinstance(frame, pd.DataFrame):
        if isinstance(frame, pd.Series):
            frame = frame.to_frame()
        else:
            return f"{cap}<pre>{_h.escape(str(frame))}</pre>"
    if _plain_index(frame):
        df = frame
    else:
        names = [n if n is not None else ("" if i == 0 else f"level {i}") for i, n in enumerate(frame.index.names)]
        df = frame.rename_axis(names).reset_index()

    def label(c):
        if isinstance(c, tuple):
            return " ".join(str(x) for x in c if str(x) and not str(x).startswith("Unnamed"))
        return str(c)

    def cell(v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return '<td class="num">–</td>'
        if isinstance(v, bool):
            return f"<td>{v}</td>"
        if isinstance(v, numbers.Number):
            return f'<td class="num">{_h.escape(_fmt(float(v)) if isinstance(v, numbers.Real) else str(v))}</td>'
        if isinstance(v, (list, tuple)):
            return "<td>" + _h.escape(", ".join(_fmt(x) for x in v)) + "</td>"
        return f"<td>{_h.escape(str(v))}</td>"

    head = "".join(f"<th>{_h.escape(label(c))}</th>" for c in df.columns)
    rows = "".join("<tr>" + "".join(cell(v) for v in row) + "</tr>" for row in df.itertuples(index=False, name=None))
    return (f'{cap}<div class="table-wrap"><table class="data"><thead><tr>{head}</tr></thead>'
            f"<tbody>{rows}</tbody></table></div>")


def _plain_index(frame) -> bool:
    import pandas as pd

    idx = getattr(frame, "index", None)
    return isinstance(idx, pd.RangeIndex) and idx.name is None


def records_html(records: list) -> str:
    """The summary table of every record (:data:`SUMMARY_COLUMNS`, then the windowed metrics); a
    run's warnings by topic in the table and in full below it."""
    import pandas as pd

    from ..sim.run_warnings import topics

    if not records:
        return "<p>(no runs)</p>"
    cols = [c for c in SUMMARY_COLUMNS if any(c in r for r in records)]
    win = sorted({k for r in records for k in r if k.endswith(("_e_max_um", "_e_rms_um", "_e_meas_max_um")) and k not in cols})
    df = pd.DataFrame([{c: r.get(c) for c in cols + win} for r in records])
    failed = [r for r in records if r.get("status", "ok") not in ("ok", None)]
    if "status" in df and not failed:
        df = df.drop(columns="status")
    elif "status" in df:  # the table says how a run ended, the list below why
        df["status"] = [str(r.get("status") or "ok").split()[0].rstrip(":") for r in records]
    warned = [r for r in records if r.get("warnings")]
    if "warnings" in df:
        if warned:
            df["warnings"] = [topics(r.get("warnings")) for r in records]
            df = df[[c for c in df.columns if c != "warnings"] + ["warnings"]]
        else:
            df = df.drop(columns="warnings")
    stops = "".join(f"<li><strong>{_h.escape(str(r.get('scenario', '')))} {_h.escape(str(r.get('controller', '')))}"
                    f"</strong>: {_h.escape(str(r['status']))}</li>" for r in failed)
    notes = "".join(f"<li><strong>{_h.escape(str(r.get('scenario', '')))} {_h.escape(str(r.get('controller', '')))}"
                    f"</strong>: {_h.escape(w)}</li>" for r in warned for w in r["warnings"])
    return frame_html(df.rename(columns=_label)) + (
        f'<p class="bad">Runs that did not finish</p><ul class="warnings">{stops}</ul>' if stops else "") + (
        f'<p class="bad">Warnings: where a run\'s numbers may mislead</p><ul class="warnings">{notes}</ul>'
        if notes else "")


def _label(field: str) -> str:
    """A short column heading for a record field (spaces let headings wrap)."""
    for suffix, unit in (("_um", " [µm]"), ("_s", " [s]")):
        if field.endswith(suffix):
            return field[: -len(suffix)].replace("_", " ") + unit
    return {"u_rms": "u rms", "u_peak": "u peak", "u_unit": "u unit", "saturated_fraction": "saturated [fraction]"}.get(
        field, field.replace("_", " "))


def figure_html(fig, base: Path) -> str:
    """A figure embedded as base64 PNG, with a link to its SVG beside it."""
    png = Path(fig.png)
    caption = _inline(getattr(fig, "caption", "") or png.stem)
    svg = png.with_suffix(".svg")
    if png.is_file():
        data = base64.b64encode(png.read_bytes()).decode("ascii")
        src = f"data:image/png;base64,{data}"
    else:  # left as a (broken) link: the browser test reports it as failed
        src = _h.escape(_rel(png, base))
        caption += ' <span class="missing">(PNG file missing)</span>'
    links = f' <a href="{_h.escape(_rel(svg, base))}">SVG</a>' if svg.is_file() else ""
    alt = _h.escape(getattr(fig, "caption", "") or png.stem)
    return (f'<figure><img src="{src}" alt="{alt}" loading="eager">'
            f"<figcaption>{caption}{links}</figcaption></figure>")


def _rel(p: Path, base: Path) -> str:
    try:
        return os.path.relpath(Path(p).resolve(), Path(base).resolve()).replace(os.sep, "/")
    except ValueError:
        return Path(p).resolve().as_uri()


def find_assumptions(paper: str) -> str | None:
    """The paper's section of the assumptions text shipped with the package (docs/assumptions.md).

    The section is the ``## `` heading whose title starts with the paper's name (DCARC, PADOB).
    """
    from importlib import resources

    text = resources.files("linmotor.report").joinpath("assumptions.md").read_text(encoding="utf-8")
    for part in re.split(r"^(?=## )", text, flags=re.M):
        if part.lower().startswith(f"## {paper.lower()}"):
            return part
    return None


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"


def render_report(reports: list, base: Path, records: list | None = None, title: str | None = None) -> str:
    """The report's HTML text (figures embedded); ``base`` is the directory it is written to."""
    if records is None:
        records = [dict(r, paper=rep.paper) for rep in reports for r in rep.records]
    if not title:
        if len(reports) > 1:
            title = "linmotor: reproduction of " + " and ".join(rep.paper.upper() for rep in reports)
        else:
            title = f"linmotor: {reports[0].title}" if reports else "linmotor report"
    toc, body = [], []
    for rep in reports:
        pid = _slug(rep.paper)
        sub = []
        parts = [f'<h2 id="{pid}">{_inline(rep.title)}</h2>']
        for k, sec in enumerate(rep.sections):
            sid = f"{pid}-{k + 1}-{_slug(sec.title)}"
            sub.append(f'<li><a href="#{sid}">{_inline(sec.title)}</a></li>')
            parts.append(f'<h3 id="{sid}">{_inline(sec.title)}</h3>')
            if sec.text:
                parts.append(markdown_to_html(sec.text, shift=3))
            for t in sec.tables:
                parts.append(frame_html(t.frame, t.caption))
            for f in sec.figures:
                parts.append(figure_html(f, base))
        a = find_assumptions(rep.paper)
        aid = f"{pid}-assumptions"
        if a is not None:
            sub.append(f'<li><a href="#{aid}">Assumptions where the paper is silent</a></li>')
            parts.append(f'<h3 id="{aid}">Assumptions where the paper is silent</h3>'
                         f'<div class="assumptions">{markdown_to_html(a, shift=2)}</div>'
                         '<p class="meta">From docs/assumptions.md.</p>')
        elif rep.paper in ("dcarc", "padob"):
            parts.append(f'<p class="meta">No assumptions file (docs/assumptions.md, section {_h.escape(rep.paper)}) '
                         "was found beside this installation.</p>")
        toc.append(f'<li><a href="#{pid}">{_inline(rep.title)}</a><ul>{"".join(sub)}</ul></li>')
        body.append("\n".join(parts))
    n_fig = sum(len(s.figures) for rep in reports for s in rep.sections)
    stamp = time.strftime("%Y-%m-%d %H:%M:%S")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_h.escape(title)}</title>
<style>{CSS}</style>
</head>
<body>
<main>
<h1>{_h.escape(title)}</h1>
<p class="meta">Written by linmotor on {stamp}: {len(records)} runs, {n_fig} figures.
Errors in µm: e = x − y_d with the true position x, e_meas = y − y_d with the measured one;
inputs in the unit of each run (column u unit: V for an amplifier command, N for a force). Files beside this report:
metrics.json, metrics.csv and every figure as PNG and SVG.</p>
<nav class="toc"><strong>Contents</strong><ul><li><a href="#summary">Summary of all runs</a></li>{"".join(toc)}</ul></nav>
<h2 id="summary">Summary of all runs</h2>
{records_html(records)}
{"".join(body)}
</main>
<script>{SCRIPT}</script>
</body>
</html>
"""


def write_report(reports: list, path, records: list | None = None, title: str | None = None) -> Path:
    """Write the self-contained report to ``path`` (atomically) and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = render_report(reports, path.parent, records, title)
    with atomic_write(path) as f:
        f.write(text)
    return path
