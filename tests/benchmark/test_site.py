"""The leaderboard's files and its HTML site, the site checked in a real (headless) Chromium.

The site is built from small synthetic results (no leaderboard run): three entries on a
performance board, two of them on a small robustness board, one with a short run.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import asdict

import numpy as np
import pytest

from pendulab import params as P
from pendulab.benchmark import Criterion, Protocol, RunSettings, TaskResult, make_tasks
from pendulab.benchmark.boards import BOARDS, Board
from pendulab.benchmark.leaderboard import (
    BoardTable,
    EntryData,
    Leaderboard,
    board_columns,
    entry_slug,
)
from pendulab.benchmark.result import BenchmarkResult
from pendulab.benchmark.site import format_value, write_leaderboard
from pendulab.io import staged

from .cdp import Browser, chromium

#: name -> (sim-v2 score, energy, robustness successes per task or None)
ENTRIES = {"alpha": (0.5, 30.0, 0.6), "beta": (0.8, 10.0, 0.9), "gamma": (0.2, 20.0, None)}


def tiny_protocol() -> Protocol:
    return Protocol("tiny", (
        Criterion("m2", "model", "model", (0.8, 0.9, 1.0, 1.1, 1.2), quantity="m2",
                  relative=True),
        Criterion("b1", "model", "model", (-0.1, 0.0, 0.1), quantity="b1"),
        Criterion("delay", "delay", "delay", (0.0, 0.01, 0.02, 0.03))),
        "final", (0.35, 0.35, 1.0, 1.0), run=RunSettings(1.0, 0.01),
        model="design_C.1/model_1.0")


def robustness_result(name: str, fraction: float) -> BenchmarkResult:
    """Tasks succeed where their (seeded) draw is below ``fraction``; costs grow away from
    the design values."""
    protocol = tiny_protocol()
    rng = np.random.default_rng(len(name))
    tasks = []
    for task in make_tasks(protocol):
        ok = task.criterion == "nominal" or bool(rng.uniform() < fraction)
        value = 1.0 if math.isnan(task.value) else task.value
        cost = 1.0 + abs(value - (1.0 if task.criterion == "m2" else 0.0)) * 5 if ok else None
        tasks.append(TaskResult(**asdict(task), success=ok, reached=ok, final=ok, cost=cost,
                                error=None, wall_time=0.01))
    info = {"robot": "acrobot", "model": "design_C.1/model_1.0", "controller": name}
    return BenchmarkResult(protocol, info, tasks)


def synthetic_leaderboard(tmp_path, run: bool = True) -> Leaderboard:
    path = tmp_path / "tiny.yml"
    tiny_protocol().to_yaml(path)
    perf, robust = BOARDS["sim-v2"], Board("robustness-tiny", "robustness", str(path), "tiny")
    tables = {b: BoardTable(b, "acrobot", board_columns(b)) for b in (perf, robust)}
    entries = {}
    for name, (score, energy, fraction) in ENTRIES.items():
        slug = entry_slug(name, "acrobot")
        entry = entries[slug] = EntryData(name, "acrobot", slug, "simulation")
        values = {c: None for c in tables[perf].columns} | {
            "success": score > 0, "energy": energy, "swingup_time": 10 * (1 - score)}
        tables[perf].rows.append({"entry": name, "slug": slug, "score": score, "values": values})
        entry.boards[perf.name] = {"score": score, "values": values,
                                   "columns": list(tables[perf].columns)}
        if fraction is not None:
            res = robustness_result(name, fraction)
            crit = res.criteria()
            values = {**res.category_scores(), "m2": crit["m2"].score, "b1": crit["b1"].score}
            tables[robust].rows.append({"entry": name, "slug": slug, "score": res.score,
                                        "values": values})
            entry.robustness[robust.name] = res
            entry.boards[robust.name] = {"score": res.score, "values": values,
                                         "columns": list(tables[robust].columns)}
    if run:  # a short swing for the time series and the animation (1 s)
        t = np.linspace(0.0, 1.0, 101)
        x = np.column_stack([np.pi * t, 0.3 * np.sin(6 * t), np.pi * np.ones_like(t),
                             1.8 * np.cos(6 * t)])
        u = np.column_stack([np.zeros_like(t), 2 * np.sin(4 * t)])
        alpha = entries["alpha_acrobot"]
        alpha.run, alpha.run_label = (t, x, u), "synthetic run"
        alpha.params = P.load("design_C.1/model_1.0", robot="acrobot")
    for table in tables.values():
        table.rank()
    return Leaderboard(list(tables.values()), entries, {"seed": 0})


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("site")
    board = synthetic_leaderboard(tmp)
    with staged(tmp / "site") as out:
        write_leaderboard(board, out)
    return tmp / "site", board


def test_tables_rank_by_score_and_share_ties():
    table = BoardTable(BOARDS["sim-v2"], "acrobot", ())
    table.rows = [{"entry": n, "score": s, "values": {}} for n, s in
                  (("c", 0.2), ("a", 0.5), ("b", 0.5), ("d", 0.0))]
    table.rank()
    assert [(r["entry"], r["rank"]) for r in table.rows] == [("a", 1), ("b", 1), ("c", 3),
                                                             ("d", 4)]


def test_markdown_csv_and_json_hold_every_row_and_criterion(site):
    folder, board = site
    rows = list(csv.DictReader(io.StringIO((folder / "leaderboard.csv").read_text())))
    assert [(r["board"], r["entry"], r["rank"]) for r in rows if r["board"] == "sim-v2"] == [
        ("sim-v2", "beta", "1"), ("sim-v2", "alpha", "2"), ("sim-v2", "gamma", "3")]
    robust = {r["entry"]: r for r in rows if r["board"] == "robustness-tiny"}
    assert set(robust) == {"alpha", "beta"}
    for name, res in ((n, robustness_result(n, ENTRIES[n][2])) for n in robust):
        assert float(robust[name]["score"]) == res.score
        assert float(robust[name]["delay"]) == res.category_scores()["delay"]
    md = (folder / "leaderboard.md").read_text()
    assert "## sim-v2 acrobot" in md and "## robustness-tiny acrobot" in md
    assert "| 1 | beta | 0.800 | yes |" in md
    data = json.loads((folder / "result.json").read_text())
    assert [t["board"] for t in data["boards"]] == ["sim-v2", "robustness-tiny"]
    assert data["boards"][1]["columns"] == ["model", "delay", "m2", "b1"]
    assert set(data["entries"]) == {"alpha_acrobot", "beta_acrobot", "gamma_acrobot"}
    assert set(data["pages"]["alpha_acrobot"]) == {
        "categories robustness-tiny", "relative costs robustness-tiny", "time series",
        "animation"}


def test_the_site_is_one_folder_without_outside_links(site):
    folder, _ = site
    pages = sorted(folder.glob("*.html"))
    assert [p.name for p in pages] == ["entry_alpha_acrobot.html", "entry_beta_acrobot.html",
                                       "entry_gamma_acrobot.html", "index.html"]
    for page in pages:
        text = page.read_text()
        assert "http://" not in text and "https://" not in text and "//cdn" not in text
        for ref in __import__("re").findall(r'(?:src|href)="([^"]+)"', text):
            assert (folder / ref).is_file(), f"{page.name} links {ref}, which is missing"


def test_cell_formats():
    assert [format_value(v) for v in (None, float("nan"), True, False, 3, 0.5, 0.01234,
                                      123.4567)] == ["-", "-", "yes", "no", "3", "0.500",
                                                     "0.01234", "123.457"]


# --- in a real browser ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def browser():
    executable = chromium()
    if executable is None:
        pytest.skip("Chromium is not installed (Debian: apt-get install -y chromium; "
                    ".ci/run installs it)")
    with Browser(executable) as b:
        yield b


_ROWS = ("Array.from(document.querySelectorAll('table.board')).map(t => [t.id, "
         "Array.from(t.tBodies[0].rows).map(r => r.cells[1].textContent)])")


def _click_header(browser: Browser, table: str, column: str) -> list[str]:
    """Click a column's header with the mouse; the entries in their new order."""
    rect = browser.evaluate(
        f"(() => {{ const th = Array.from(document.querySelectorAll('#{table} th'))"
        f".find(h => h.textContent === '{column}'); th.scrollIntoView(); "
        "const r = th.getBoundingClientRect(); "
        "return [r.x + r.width / 2, r.y + r.height / 2]; })()")
    for kind in ("mousePressed", "mouseReleased"):
        browser.send("Input.dispatchMouseEvent", {"type": kind, "x": rect[0], "y": rect[1],
                                                  "button": "left", "clickCount": 1})
    return browser.evaluate(f"Array.from(document.querySelector('#{table}').tBodies[0].rows)"
                            ".map(r => r.cells[1].textContent)")


def test_the_index_renders_and_sorts_in_chromium(site, browser, tmp_path):
    folder, _ = site
    browser.open(folder / "index.html")
    assert browser.evaluate(_ROWS) == [["t-sim-v2-acrobot", ["beta", "alpha", "gamma"]],
                                       ["t-robustness-tiny-acrobot", ["beta", "alpha"]]]
    table = "t-sim-v2-acrobot"
    assert _click_header(browser, table, "energy") == ["beta", "gamma", "alpha"]  # 10, 20, 30
    assert _click_header(browser, table, "energy") == ["alpha", "gamma", "beta"]
    assert _click_header(browser, table, "entry") == ["alpha", "beta", "gamma"]
    assert _click_header(browser, table, "score") == ["beta", "alpha", "gamma"]
    assert _click_header(browser, table, "swingup_time") == ["beta", "alpha", "gamma"]
    assert browser.evaluate("Array.from(document.images).every(i => i.complete && "
                            "i.naturalWidth > 0)")
    assert browser.errors() == []
    shot = browser.screenshot(tmp_path / "index.png")
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 10_000


def test_entry_pages_and_their_images_load_in_chromium(site, browser, tmp_path):
    folder, _ = site
    browser.open(folder / "index.html")
    links = browser.evaluate("Array.from(document.querySelectorAll('table.board a'))"
                             ".map(a => a.href)")
    assert len(set(links)) == 3
    for link in sorted(set(links)):
        browser.events.clear()
        browser.open(link.removeprefix("file://"))
        images = browser.evaluate("Array.from(document.images).map(i => [i.getAttribute('src'),"
                                  " i.complete && i.naturalWidth > 0])")
        assert all(ok for _, ok in images), images
        assert len(images) == {"alpha": 4, "beta": 2, "gamma": 0}[link.split("_")[-2]], images
        assert browser.errors() == [], link
        if "alpha" in link:
            assert {src.rsplit("_", 1)[-1] for src, _ in images} >= {
                "categories.png", "costs.png", "timeseries.png", "acrobot.gif"}
            browser.screenshot(tmp_path / "entry.png")


def test_the_browser_check_sees_a_missing_image(browser, tmp_path):
    page = tmp_path / "broken.html"
    page.write_text('<!DOCTYPE html><html><body><img src="missing.png">'
                    "<script>console.error('boom')</script></body></html>")
    browser.events.clear()
    browser.open(page)
    assert not browser.evaluate("document.images[0].naturalWidth > 0")
    errors = browser.errors()
    assert any("boom" in e for e in errors) and any("ERR_FILE_NOT_FOUND" in e for e in errors)
