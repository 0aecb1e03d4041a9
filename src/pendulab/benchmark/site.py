"""The leaderboard's outputs: ``leaderboard.md``, ``leaderboard.csv``, ``result.json``, a site.

The static HTML site has ``index.html`` with one sortable table per board and
``entry_<slug>.html`` per entry with its criteria, robustness figures, time series and
animation. The site is one flat folder of files that opens from disk: the CSS and the sorting script
are inline, images are relative links, nothing is fetched from elsewhere.
"""

from __future__ import annotations

import concurrent.futures as cf
import html
import math
from pathlib import Path
from typing import Any

from .. import __version__
from ..io import OutputFolder, write_json
from ..parallel import SerialExecutor
from .leaderboard import BoardTable, EntryData, Leaderboard

__all__ = ["write_leaderboard", "format_value", "ANIMATION_FPS"]

#: Frames per second and size (pixels, square) of the entry animations (GIF): 10 s of run
#: in 100 frames of 280 x 280 pixels.
ANIMATION_FPS = 10
ANIMATION_SIZE = 280

_CSS = """
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
td.entry, th.entry { text-align: left; }
th { background: #eef; cursor: pointer; user-select: none; white-space: nowrap; }
th[aria-sort=ascending]::after { content: " \\25B2"; }
th[aria-sort=descending]::after { content: " \\25BC"; }
tr:nth-child(even) td { background: #f8f8f8; }
.scroll { overflow-x: auto; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }
.note { color: #666; font-size: 0.85em; }
"""

# Sorting: a click on a header orders the rows by that column's data-value (numbers as
# numbers, empty cells last), a second click reverses the order.
_JS = """
function sortTable(th) {
  const table = th.closest('table'), body = table.tBodies[0];
  const col = Array.prototype.indexOf.call(th.parentNode.children, th);
  const numeric = th.dataset.type === 'num';
  const dir = th.getAttribute('aria-sort') === 'descending' ? 1 : -1;
  const initial = th.dataset.first === 'asc' && !th.hasAttribute('aria-sort') ? 1 : dir;
  for (const other of th.parentNode.children) other.removeAttribute('aria-sort');
  th.setAttribute('aria-sort', initial === 1 ? 'ascending' : 'descending');
  const key = (row) => row.children[col].dataset.value;
  const rows = Array.from(body.rows);
  rows.sort((a, b) => {
    const x = key(a), y = key(b);
    if (x === '' || y === '') return (x === '') - (y === '');
    const c = numeric ? Number(x) - Number(y) : x.localeCompare(y);
    return initial * c;
  });
  for (const row of rows) body.appendChild(row);
}
document.querySelectorAll('table.board th').forEach(
  (th) => th.addEventListener('click', () => sortTable(th)));
"""

#: Columns where smaller is better (a first click sorts them ascending).
_ASCENDING = {"rank", "entry", "swingup_time", "energy", "max_torque", "integrated_torque",
              "torque_cost", "torque_smoothness", "velocity_cost"}


def format_value(value: Any) -> str:
    """A cell's text.

    ``yes``/``no`` for booleans, integers as they are, numbers to 3 decimals (4 significant
    digits below 0.1), ``-`` for none.
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.4g}" if 0 < abs(value) < 0.1 else f"{value:.3f}"
    return str(value)


def _sort_value(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, bool):
        return str(int(value))
    return html.escape(str(value), quote=True)


def _cell(value: Any, cls: str = "", content: str | None = None) -> str:
    attr = f' class="{cls}"' if cls else ""
    text = html.escape(format_value(value)) if content is None else content
    return f'<td{attr} data-value="{_sort_value(value)}">{text}</td>'


def _page(title: str, body: str) -> str:
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">\n'
            f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style></head>\n"
            f"<body>\n{body}\n</body></html>\n")


def _table_html(table: BoardTable) -> str:
    ident = f"{table.board.name}-{table.robot}"
    head = "".join(f'<th class="{"entry" if c == "entry" else ""}" data-type='
                   f'"{"text" if c == "entry" else "num"}" data-first='
                   f'"{"asc" if c in _ASCENDING else "desc"}">{html.escape(c)}</th>'
                   for c in ("rank", "entry", "score", *table.columns))
    rows = []
    for row in table.rows:
        link = (f'<a href="entry_{html.escape(row["slug"])}.html">'
                f'{html.escape(row["entry"])}</a>')
        cells = [_cell(row["rank"]), _cell(row["entry"], "entry", link), _cell(row["score"])]
        cells += [_cell(row["values"].get(c)) for c in table.columns]
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return (f'<section id="{html.escape(ident)}"><h2>{html.escape(table.title)}</h2>\n'
            f'<p class="note">{html.escape(table.board.title)}</p>\n<div class="scroll">'
            f'<table class="board" id="t-{html.escape(ident)}"><thead><tr>{head}</tr></thead>'
            f'\n<tbody>\n' + "\n".join(rows) + "\n</tbody></table></div>")


def _markdown(board: Leaderboard) -> str:
    lines = ["# pendulab leaderboard", ""]
    for t in board.tables:
        header = ["rank", "entry", "score", *t.columns]
        lines += [f"## {t.title}", "", t.board.title, "",
                  "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for r in t.rows:
            cells = [r["rank"], r["entry"], r["score"], *(r["values"].get(c) for c in t.columns)]
            lines.append("| " + " | ".join(format_value(c) for c in cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _csv(board: Leaderboard) -> str:
    columns = list(dict.fromkeys(c for t in board.tables for c in t.columns))
    lines = [",".join(["board", "robot", "rank", "entry", "score", *columns])]
    for t in board.tables:
        for r in t.rows:
            values = ["" if r["values"].get(c) is None or c not in t.columns
                      else str(r["values"][c]) for c in columns]
            entry = r["entry"].replace('"', '""')
            lines.append(",".join([t.board.name, t.robot, str(r["rank"]), f'"{entry}"',
                                   repr(float(r["score"])), *values]))
    return "\n".join(lines) + "\n"


def _entry_figures(entry: EntryData, stage: Path, animation: bool) -> dict[str, str]:
    """Draw an entry's figures into the folder ``stage`` (in any process).

    Returns the file names by what they show.
    """
    # lazy: matplotlib loads only when figures are drawn
    from ..viz import animate, plot_category_scores, plot_relative_costs, plot_timeseries

    files: dict[str, str] = {}
    for name, res in entry.robustness.items():
        files[f"categories {name}"] = f"{entry.slug}_{name}_categories.png"
        plot_category_scores([res], stage / files[f"categories {name}"])
        files[f"relative costs {name}"] = f"{entry.slug}_{name}_relative_costs.png"
        plot_relative_costs(res, stage / files[f"relative costs {name}"])
    if entry.run is not None:
        t, x, u = entry.run
        files["time series"] = f"{entry.slug}_timeseries.png"
        plot_timeseries(t, x, u, title=f"{entry.name} ({entry.robot}): {entry.run_label}",
                        path=stage / files["time series"])
        if animation and entry.params is not None:
            files["animation"] = f"{entry.slug}.gif"
            animate(entry.params, t, x, stage / files["animation"], u=u, fps=ANIMATION_FPS,
                    size=ANIMATION_SIZE, title=f"{entry.name} ({entry.robot})")
    return files


def _entry_html(entry: EntryData, files: dict[str, str]) -> str:
    parts = ['<p><a href="index.html">&larr; all boards</a></p>',
             f"<h1>{html.escape(entry.name)} ({html.escape(entry.robot)})</h1>"]
    for name, data in entry.boards.items():
        rows = [f'<tr><td class="entry">score</td>{_cell(data["score"])}</tr>']
        rows += [f'<tr><td class="entry">{html.escape(c)}</td>{_cell(data["values"].get(c))}'
                 "</tr>" for c in data["columns"]]
        parts.append(f"<h2>{html.escape(name)}</h2>\n<table class=\"criteria\">"
                     f"<tbody>{''.join(rows)}</tbody></table>")
        if "runs" in data:
            runs = "".join(f'<tr><td class="entry">{html.escape(r["name"])}</td>'
                           f'{_cell(r["score"])}</tr>' for r in data["runs"])
            parts.append(f'<table class="runs"><thead><tr><th class="entry">run</th>'
                         f"<th>score</th></tr></thead><tbody>{runs}</tbody></table>")
        for what in ("categories", "relative costs"):
            if f"{what} {name}" in files:
                parts.append(f'<img src="{html.escape(files[f"{what} {name}"])}" '
                             f'alt="{what} of {html.escape(name)}">')
    if "time series" in files:
        parts.append(f"<h2>time series</h2>\n<p class=\"note\">{html.escape(entry.run_label)}"
                     f'</p>\n<img src="{html.escape(files["time series"])}" alt="time series">')
    if "animation" in files:
        parts.append(f'<h2>animation</h2>\n<img src="{html.escape(files["animation"])}" '
                     'alt="animation">')
    return _page(f"{entry.name} ({entry.robot})", "\n".join(parts))


def write_leaderboard(board: Leaderboard, folder: OutputFolder, figures: bool = True,
                      animation: bool = True, executor: cf.Executor | None = None
                      ) -> dict[str, str]:
    """Write the tables, ``result.json`` and the site into ``folder``.

    ``figures=False`` leaves out every image (``animation=False`` only the animations).
    ``executor`` (local processes: they write into ``folder``) draws the entries' figures in
    parallel. Returns the main files' final paths by name.
    """
    folder.file("leaderboard.md").write_text(_markdown(board))
    folder.file("leaderboard.csv").write_text(_csv(board))
    executor = executor or SerialExecutor()
    drawn = {slug: executor.submit(_entry_figures, entry, folder.stage, animation)
             for slug, entry in board.entries.items()} if figures else {}
    pages = {}
    for slug, entry in board.entries.items():
        files = drawn[slug].result() if figures else {}
        pages[slug] = files
        folder.file(f"entry_{slug}.html").write_text(_entry_html(entry, files))
    overview = {}
    if figures:
        # lazy: matplotlib loads only when figures are drawn
        from ..viz import plot_category_scores

        for name in dict.fromkeys(t.board.name for t in board.tables
                                  if t.board.kind == "robustness"):
            results = [e.robustness[name] for e in board.entries.values()
                       if name in e.robustness]
            overview[name] = f"{name}_categories.png"
            plot_category_scores(results, folder.file(overview[name]))
    info = board.info
    body = ["<h1>pendulab leaderboard</h1>",
            f'<p class="note">pendulab {html.escape(__version__)}; seed '
            f"{html.escape(str(info.get('seed')))}; click a column to sort by it.</p>"]
    last = {t.board.name: t for t in board.tables}  # the overview follows a board's last table
    for table in board.tables:
        body.append(_table_html(table))
        if table.board.name in overview and last[table.board.name] is table:
            body.append(f'<img src="{overview[table.board.name]}" '
                        f'alt="category scores of {html.escape(table.board.name)}">')
        body.append("</section>")
    body.append(f"<script>{_JS}</script>")
    folder.file("index.html").write_text(_page("pendulab leaderboard", "\n".join(body)))
    write_json(folder.file("result.json"), dict(board.to_dict(), pages=pages))
    return {name: folder.final(folder.file(name))
            for name in ("index.html", "leaderboard.md", "leaderboard.csv", "result.json")}
