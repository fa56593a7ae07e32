"""One self-contained ``report.html``: every table, every figure embedded as base64 PNG.

The page needs no network and no other file: styles are inline, images are ``data:`` URIs.

Layout: a table of contents (``<nav id="toc">``) links every section, table and figure; then one
``<section class="part" id="sec-...">`` per part of the reproduction (`SECTIONS`: the acceptance
targets, §4.1, §4.2, §4.3, the beyond-the-paper world robustness and real crust), each holding its
tables and, after them, the figures of the same part; a table or figure the plan does not name
goes with the one before it. References in the text ("Table 1", "Fig 13", "§4.2") link to their
anchors.

Each table is a ``<table class="result" id="<name>">`` (the paper's published rows have
``class="paper"``; a row with a FAIL cell has ``class="fail"``, a PASS row ``class="pass"``, and
the cell itself the same class, styled apart) and each figure a ``<figure id="<id>">`` holding
an ``<img class="figure">`` (``figure-<id>`` where a table has the same id, `figure_dom_ids`),
so a browser test can check that all are present and load.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from geomagnav.core import fileio
from geomagnav.experiments.tables import Table

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
table{border-collapse:collapse;margin:.6em 0 .3em;font-size:.88em}
th,td{border:1px solid #bbb;padding:.25em .55em;text-align:left}
th{background:#eef2f7} tr:nth-child(even) td{background:#fafafa}
tr.paper td{color:#555;font-style:italic;background:#f4f6f9}
table.result tr.fail td{background:#fdf0f0}
table.result tr.pass td{background:#f3faf4}
table.result tbody tr td.fail{background:#f6c9cc;color:#8a1c1c;font-weight:700}
table.result tbody tr td.pass{background:#cfeed6;color:#17612b;font-weight:700}
figure{margin:1.2em 0} img.figure{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444} p.note{font-size:.85em;color:#555;margin:.2em 0}
code{background:#f3f3f3;padding:0 .2em}
nav#toc{background:#f7f9fc;border:1px solid #dde3ec;padding:.4em 1.2em;margin:1em 0}
nav#toc ol{margin:.2em 0;padding-left:1.4em} nav#toc li{margin:.1em 0}
nav#toc ol ol{font-size:.92em}
section.part{border-top:2px solid #dde3ec;margin-top:1.6em}
[id]{scroll-margin-top:1em} :target{outline:2px solid #f0b429;outline-offset:2px}
a{color:#1a5fb4}
"""


@dataclass(frozen=True)
class Figure:
    """A PNG on disk and its caption."""

    id: str
    path: Path
    caption: str


@dataclass(frozen=True)
class Section:
    """A part of the report: a heading, a paragraph or two, its tables, then its figures."""

    id: str
    title: str
    tables: tuple[Table, ...] = ()
    figures: tuple[Figure, ...] = ()
    text: tuple[str, ...] = field(default=())


# The report's parts in order: (section id, heading, table names, figure ids).
SECTIONS: tuple[tuple[str, str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("sec-targets", "Acceptance targets", ("targets",), ()),
    ("sec-4-1", "§4.1: navigation free from geomagnetic anomalies (paper-clean)",
     ("table1", "table1-seeds"), ("fig6", "fig7", "attention-paper-clean")),
    ("sec-4-2", "§4.2: navigation under the geomagnetic anomaly (paper-anomaly)",
     ("table2", "table2-seeds"), ("fig9", "fig10", "fig11", "attention-paper-anomaly")),
    ("sec-4-3", "§4.3: multi-destination navigation (paper-multi)", ("multi",), ("fig12", "fig13")),
    ("sec-world", "Beyond the paper: world robustness",
     ("world-robustness", "world-robustness-fields", "world-robustness-placement"), ("world-robustness",)),
    ("sec-crust", "Beyond the paper: the real crust (WMMHR2025)",
     ("crust", "crust-gradients"), ("crust-gradients",)),
)
OTHER_SECTION = ("sec-other", "Other tables and figures")


def group_sections(tables: Sequence[Table], figures: Sequence[Figure]) -> list[Section]:
    """The `SECTIONS` that hold any of ``tables`` and ``figures``, in that order.

    A table or figure the plan does not name goes to the section of the one before it in its
    list, right after it (the first ones to a last section, "Other tables and figures"); within
    a section, tables and figures are in the plan's order.
    """
    order = [sid for sid, *_ in SECTIONS] + [OTHER_SECTION[0]]
    titles = {sid: title for sid, title, *_ in SECTIONS} | {OTHER_SECTION[0]: OTHER_SECTION[1]}
    of_table = {name: sid for sid, _, names, _ in SECTIONS for name in names}
    of_figure = {fid: sid for sid, _, _, fids in SECTIONS for fid in fids}

    def place(items, key, known) -> dict[str, list]:
        rank = {k: i for i, k in enumerate(known)}  # the plan's order, within a section
        out: dict[str, list] = {}
        last, last_rank = OTHER_SECTION[0], len(rank)
        ranked = []
        for item in items:
            if key(item) in known:
                last, last_rank = known[key(item)], rank[key(item)]
            ranked.append((last, last_rank, item))
        for sid, _, item in sorted(ranked, key=lambda x: x[1]):  # stable: unnamed after their predecessor
            out.setdefault(sid, []).append(item)
        return out

    t_in = place(tables, lambda t: t.name, of_table)
    f_in = place(figures, lambda f: f.id, of_figure)
    return [Section(sid, titles[sid], tuple(t_in.get(sid, ())), tuple(f_in.get(sid, ())))
            for sid in order if sid in t_in or sid in f_in]


_REF = re.compile(r"(?<![\w#/-])(Table|Fig|§)\s?(\d+(?:\.\d+)?)(?![\w.-]*\d)")


def reference_anchors(sections: Sequence[Section]) -> dict[str, str]:
    """Text → anchor for the references the report can link: "Table 1" → "table1", "Fig 13" →
    "fig13", "§4.2" → "sec-4-2" (only those whose target is on the page)."""
    anchors: dict[str, str] = {}
    dom = figure_dom_ids(sections)
    for s in sections:
        if s.id.startswith("sec-4-"):
            anchors[f"§4.{s.id[-1]}"] = s.id
        for t in s.tables:
            m = re.fullmatch(r"table(\d+)", t.name)
            if m:
                anchors[f"Table {m.group(1)}"] = t.name
        for f in s.figures:
            m = re.fullmatch(r"fig(\d+)", f.id)
            if m:
                anchors[f"Fig {m.group(1)}"] = dom[f.id]
    return anchors


def link_references(escaped: str, anchors: Mapping[str, str], self_id: str | None = None) -> str:
    """HTML text with each known reference ("Table 1", "Fig 6", "§4.1") made a link to its
    anchor (not to ``self_id``, the element the text belongs to)."""
    def sub(m: re.Match) -> str:
        kind, num = m.group(1), m.group(2)
        key = f"§{num}" if kind == "§" else f"{kind} {num}"
        target = anchors.get(key)
        if target is None or target == self_id:
            return m.group(0)
        return f'<a class="ref" href="#{html.escape(target)}">{m.group(0)}</a>'
    return _REF.sub(sub, escaped)


def _row_class(row: Sequence[str]) -> str:
    classes = ["paper"] if "paper" in row[:2] else []
    if "FAIL" in row:
        classes.append("fail")
    elif "PASS" in row:
        classes.append("pass")
    return f' class="{" ".join(classes)}"' if classes else ""


def _td(cell: str, anchors: Mapping[str, str], self_id: str) -> str:
    cls = {"PASS": ' class="pass"', "FAIL": ' class="fail"'}.get(cell, "")
    return f"<td{cls}>{link_references(html.escape(cell), anchors, self_id)}</td>"


def table_html(table: Table, anchors: Mapping[str, str] | None = None) -> str:
    """A table with its heading and notes; PASS/FAIL rows and cells carry classes ``pass`` and
    ``fail`` (styled apart, `CSS`); references in the cells and notes link to ``anchors``."""
    anchors = anchors or {}
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = "".join(f"<tr{_row_class(row)}>" + "".join(_td(c, anchors, table.name) for c in row) + "</tr>"
                   for row in table.rows)
    notes = "".join(f'<p class="note">{link_references(html.escape(n), anchors, table.name)}</p>'
                    for n in table.notes)
    return (f'<div class="table-block"><h3>{html.escape(table.title)}</h3>'
            f'<table class="result" id="{html.escape(table.name)}"><thead><tr>{head}</tr></thead>'
            f"<tbody>{body}</tbody></table>{notes}</div>")


def figure_dom_ids(sections: Sequence[Section]) -> dict[str, str]:
    """The HTML id of each figure: its own id, or ``figure-<id>`` where a table or section of the
    page already has that id (``world-robustness`` names both a table and a figure)."""
    taken = {s.id for s in sections} | {t.name for s in sections for t in s.tables}
    out: dict[str, str] = {}
    for s in sections:
        for f in s.figures:
            dom = f.id if f.id not in taken else f"figure-{f.id}"
            while dom in taken:
                dom = f"figure-{dom}"
            out[f.id] = dom
            taken.add(dom)
    return out


def figure_html(fig: Figure, anchors: Mapping[str, str] | None = None, dom_id: str | None = None) -> str:
    data = base64.b64encode(Path(fig.path).read_bytes()).decode("ascii")
    dom_id = dom_id or fig.id
    caption = link_references(html.escape(fig.caption), anchors or {}, dom_id)
    return (f'<figure id="{html.escape(dom_id)}"><img class="figure" alt="{html.escape(fig.caption)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{caption}'
            f"</figcaption></figure>")


def _short(text: str, limit: int = 110) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 1].rstrip() + "…"


def toc_html(sections: Sequence[Section]) -> str:
    """The table of contents: each section, and under it its tables and figures, as links."""
    dom = figure_dom_ids(sections)
    items = []
    for s in sections:
        sub = [f'<li><a href="#{html.escape(t.name)}">{html.escape(_short(t.title))}</a></li>'
               for t in s.tables]
        sub += [f'<li><a href="#{html.escape(dom[f.id])}">{html.escape(_short(f.caption))}</a></li>'
                for f in s.figures]
        items.append(f'<li><a href="#{html.escape(s.id)}">{html.escape(s.title)}</a>'
                     + (f"<ol>{''.join(sub)}</ol>" if sub else "") + "</li>")
    return f'<nav id="toc"><h2>Contents</h2><ol>{"".join(items)}</ol></nav>'


def section_html(section: Section, anchors: Mapping[str, str], dom: Mapping[str, str]) -> str:
    parts = [f'<section class="part" id="{html.escape(section.id)}"><h2>{html.escape(section.title)}</h2>']
    parts += [f"<p>{link_references(html.escape(p), anchors, section.id)}</p>" for p in section.text]
    parts += [table_html(t, anchors) for t in section.tables]
    parts += [figure_html(f, anchors, dom.get(f.id)) for f in section.figures]
    parts.append("</section>")
    return "\n".join(parts)


def write_report(path: str | Path, title: str, intro: Sequence[str], tables: Sequence[Table],
                 figures: Sequence[Figure], details: Sequence[tuple[str, str]] = (),
                 sections: Sequence[Section] | None = None) -> Path:
    """Write the report atomically; ``details`` are (label, value) lines of provenance.

    ``sections``: the parts of the page; by default `group_sections` of ``tables`` and
    ``figures`` (then only ``sections`` are written, ``tables`` and ``figures`` are ignored).
    """
    sections = list(sections) if sections is not None else group_sections(tables, figures)
    anchors = reference_anchors(sections)
    dom = figure_dom_ids(sections)
    parts = [f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
             f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>",
             f'<h1 id="top">{html.escape(title)}</h1>']
    parts += [f"<p>{link_references(html.escape(p), anchors)}</p>" for p in intro]
    if details:
        parts.append("<ul>" + "".join(f"<li><b>{html.escape(k)}:</b> <code>{html.escape(v)}</code></li>"
                                      for k, v in details) + "</ul>")
    parts.append(toc_html(sections))
    parts += [section_html(s, anchors, dom) for s in sections]
    parts.append("</body></html>\n")
    return fileio.atomic_write_text(path, "\n".join(parts))
