"""``pendulab leaderboard``: controllers through the chosen boards, and boards from recordings.

Each entry (a controller on a robot) runs once per board (:data:`.boards.BOARDS`): a
performance or uptime board is one simulation, checkpointed in
``OUT/runs/<board>/<controller>_<robot>/`` (``tasks.jsonl`` keyed by the values that determine
the run, see :mod:`.checkpoint`, and the run's ``trajectory.csv``); a robustness board is a
study (:func:`.study.run_study`) in ``OUT/runs/<board>/``, each benchmark resumable in its own
folder. A real-hardware board comes from recorded runs (:func:`recording_entries`). The
result is one :class:`BoardTable` per board and robot, ranked by score.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm.auto import tqdm

from .. import __version__
from .. import params as P
from ..control.registry import controller_record
from ..errors import DataFormatError, OptionError
from ..interrupts import sigterm_as_interrupt
from ..parallel import SerialExecutor
from ..sim import SimResult, SimulationError
from .boards import BOARDS, PERFORMANCE_COLUMNS, REAL_BOARD, Board, check_boards
from .checkpoint import Checkpoint
from .lock import folder_lock
from .performance import (
    design_model,
    load_performance_protocol,
    run_performance,
    run_v3,
    task_controller,
)
from .protocol import load_protocol
from .recordings import load_scored_run, score_recordings
from .result import BenchmarkResult
from .study import prepare_nominals, run_study, study_specs
from .tasks import _source_digest

if TYPE_CHECKING:
    from .._typing import ControllerLike, FloatArray

__all__ = ["LeaderboardSpec", "BoardTable", "EntryData", "Leaderboard", "run_leaderboard",
           "board_columns", "recording_entries", "entry_slug", "ROBOTS", "simulated_run"]

ROBOTS = ("acrobot", "pendubot")
#: Uptime board columns (the 60 s run's criteria).
UPTIME_COLUMNS = ("uptime", "energy", "max_torque", "torque_cost", "torque_smoothness",
                  "velocity_cost")
#: Real-hardware board columns: the average score, the successes, then the best run's criteria.
REAL_COLUMNS = ("average", "successes", "runs", *PERFORMANCE_COLUMNS)


def simulated_run(ctrl: ControllerLike, robot: str, protocol: str, seed: int
                  ) -> tuple[float, dict[str, Any], SimResult, str | None]:
    """The single run of a performance or uptime board: ``(score, criteria, run, failed)``.

    ``protocol`` is the performance protocol (``v1``, ``v2``, ``v3`` or a pendulab
    variant); a run that ended early is scored on its part, ``failed`` says why.
    """
    spec = load_performance_protocol(protocol)
    run = run_v3 if spec.score == "v3" else run_performance
    out = run(ctrl, robot, protocol=spec, seed=seed)
    return out["score"], out["criteria"], out["result"], out.get("failed")


def entry_slug(controller: str, robot: str) -> str:
    """File-name stem of an entry: ``controller_robot``.

    A plug-in ``dir/f.py:make`` is named ``f.py_make``.
    """
    name = controller.replace("\\", "/").rsplit("/", 1)[-1]
    return f"{re.sub(r'[^A-Za-z0-9._-]', '_', name)}_{robot}"


@dataclass(frozen=True)
class LeaderboardSpec:
    """What to run.

    Parameters
    ----------
    boards : tuple of str
        Names of :data:`.boards.BOARDS`.
    robots : tuple of str
        ``acrobot`` and/or ``pendubot``.
    controllers : tuple of str
        Names, presets, plug-in specs.
    recordings : str, optional
        A folder of recorded runs (the real-hardware board).
    criteria : tuple of str, optional
        The columns shown (None: all).
    seed : int
        The root seed.
    """

    boards: tuple[str, ...] = ()
    robots: tuple[str, ...] = ROBOTS
    controllers: tuple[str, ...] = ()
    recordings: str | None = None
    criteria: tuple[str, ...] | None = None
    seed: int = 0

    def __post_init__(self) -> None:  # each name once, in order
        for key in ("boards", "robots", "controllers"):
            object.__setattr__(self, key, tuple(dict.fromkeys(getattr(self, key))))

    def check(self) -> list[Board]:
        """The boards, after refusing unknown boards, robots, controllers and criteria.

        Runs before any simulation, so a bad spec fails at once (:class:`OptionError`).
        """
        boards = check_boards(list(self.boards))
        bad = [r for r in self.robots if r not in ROBOTS]
        if bad or not self.robots:
            raise OptionError(f"unknown robot{'s' if len(bad) > 1 else ''} "
                              f"{', '.join(map(repr, bad))}; use acrobot and/or pendubot"
                              if bad else "no robot given; use acrobot and/or pendubot")
        if boards and not self.controllers:
            raise OptionError("--boards need --controllers: the entries to run")
        if self.controllers and not boards:
            raise OptionError("--controllers need --boards: where to run them")
        if not boards and self.recordings is None:
            raise OptionError("nothing to do: give --controllers and --boards, or "
                              "--recordings DIR")
        for name in self.controllers:  # unknown names and broken plug-ins fail here
            controller_record(name)
        slugs: dict[str, str] = {}
        for name in self.controllers:
            other = slugs.setdefault(entry_slug(name, ""), name)
            if other != name:
                raise OptionError(f"controllers {other!r} and {name!r} would share the folder "
                                  f"and page name {entry_slug(name, '').rstrip('_')!r}; "
                                  "rename one")
        if self.criteria is not None:
            known = dict.fromkeys(c for b in boards + ([REAL_BOARD] if self.recordings else [])
                                  for c in board_columns(b))
            bad = [c for c in self.criteria if c not in known]
            if bad:
                raise OptionError(f"unknown criterion {', '.join(map(repr, bad))} for the "
                                  f"boards asked for; known: {', '.join(known)}")
        return boards


def board_columns(board: Board) -> tuple[str, ...]:
    """The criteria columns of a board.

    For a robustness board: its categories, then the criteria that are not a category of
    their own.
    """
    if board.kind == "performance":
        return ("success", *PERFORMANCE_COLUMNS)
    if board.kind == "uptime":
        return UPTIME_COLUMNS
    if board.kind == "recordings":
        return REAL_COLUMNS
    protocol = load_protocol(board.protocol)
    cats = protocol.categories
    return (*cats, *(c.name for c in protocol.criteria if c.name not in cats))


@dataclass
class BoardTable:
    """One board for one robot.

    ``rows`` are ranked by score, each with ``rank``, ``entry``, ``slug``, ``score`` and
    ``values`` (by column).
    """

    board: Board
    robot: str
    columns: tuple[str, ...]
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def title(self) -> str:
        """``board robot``."""
        return f"{self.board.name} {self.robot}"

    def rank(self) -> None:
        """Order the rows by score (best first; ties by name) and number them (ties share)."""
        self.rows.sort(key=lambda r: (-r["score"], r["entry"]))
        for i, row in enumerate(self.rows):
            same = i and row["score"] == self.rows[i - 1]["score"]
            row["rank"] = self.rows[i - 1]["rank"] if same else i + 1

    def to_dict(self) -> dict[str, Any]:
        """The table as JSON-able data."""
        return {"board": self.board.name, "kind": self.board.kind,
                "protocol": self.board.protocol, "title": self.board.title,
                "robot": self.robot, "columns": list(self.columns), "rows": self.rows}


@dataclass
class EntryData:
    """What an entry's page shows.

    Its scores and criteria per board, its robustness results (for the figures) and one
    run (``t`` (n,) s, ``x`` (n, 4), ``u`` (n, 2) N m) with its ``params`` (for the
    animation).
    """

    name: str
    robot: str
    slug: str
    source: str  # "simulation" or "recordings"
    boards: dict[str, dict[str, Any]] = field(default_factory=dict)  # board -> score, values
    robustness: dict[str, BenchmarkResult] = field(default_factory=dict)
    run: tuple[FloatArray, FloatArray, FloatArray] | None = None
    run_label: str = ""
    params: P.ModelParams | None = None

    def to_dict(self) -> dict[str, Any]:
        """The entry as JSON-able data (without the run and the robustness results)."""
        return {"name": self.name, "robot": self.robot, "slug": self.slug,
                "source": self.source, "boards": self.boards, "run": self.run_label or None}


@dataclass
class Leaderboard:
    """The boards (:class:`BoardTable`), the entries by slug and the run's info."""

    tables: list[BoardTable]
    entries: dict[str, EntryData]
    info: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """The whole leaderboard as JSON-able data."""
        return {"command": "leaderboard", "software_version": __version__, **self.info,
                "boards": [t.to_dict() for t in self.tables],
                "entries": {k: e.to_dict() for k, e in self.entries.items()}}


# --- single-run boards (performance, uptime) ------------------------------------------------
@dataclass(frozen=True)
class _Job:
    board: Board
    robot: str
    controller: str
    seed: int

    @property
    def folder(self) -> str:
        return f"{self.board.name}/{entry_slug(self.controller, self.robot)}"

    def identity(self) -> dict[str, Any]:
        return {"board": self.board.name, "kind": self.board.kind,
                "protocol": self.board.protocol,
                "task": load_performance_protocol(self.board.protocol).to_dict(),
                "robot": self.robot,
                "model": design_model(self.robot,
                                      load_performance_protocol(self.board.protocol)).to_dict(),
                "controller": self.controller,
                "controller source": _source_digest(self.controller), "seed": int(self.seed),
                "software version": __version__}


def run_job(job: _Job) -> tuple[dict[str, Any], SimResult | None]:
    """Run one entry on a single-run board (in any process): ``(record, run)``.

    A run that ended early is scored on its part (the community's rule) with ``error``
    saying why; one that fails before any step (:class:`SimulationError`) scores 0 and has
    no run.
    """
    start = time.perf_counter()
    ctrl = task_controller(job.controller, job.robot, protocol=job.board.protocol)
    try:
        score, criteria, res, failed = simulated_run(ctrl, job.robot, job.board.protocol,
                                                     job.seed)
    except SimulationError as exc:
        return {"index": 0, "score": 0.0, "criteria": None, "error": f"{exc}",
                "wall_time": time.perf_counter() - start}, None
    return {"index": 0, "score": float(score), "criteria": criteria, "error": failed,
            "wall_time": time.perf_counter() - start}, res


def _parse(row: dict[str, Any]) -> dict[str, Any]:
    if set(row) != {"index", "score", "criteria", "error", "wall_time"} or row["index"] != 0:
        raise ValueError(f"fields {sorted(row)}")
    return row


def _read_job(runs: Path, job: _Job) -> tuple[dict[str, Any], SimResult | None] | None:
    """The checkpointed result of ``job`` (None if it has not run)."""
    folder = runs / job.folder
    ckpt = Checkpoint(folder / "tasks.jsonl", job.identity(), what="leaderboard run")
    rows, _ = ckpt.read(_parse)
    if not rows:
        return None
    csv = folder / "trajectory.csv"
    if rows[-1]["error"] is None and not csv.is_file():
        return None  # killed between the two files: run again
    return rows[-1], (SimResult.from_csv(csv) if rows[-1]["error"] is None else None)


def _save_job(runs: Path, job: _Job, record: dict[str, Any], res: SimResult | None) -> None:
    folder = runs / job.folder
    folder.mkdir(parents=True, exist_ok=True)
    if res is not None:  # the trajectory first: a record means its trajectory is there
        tmp = folder / "trajectory.csv.tmp"
        res.to_csv(tmp)
        tmp.replace(folder / "trajectory.csv")
    ckpt = Checkpoint(folder / "tasks.jsonl", job.identity(), what="leaderboard run")
    ckpt.append([record, {"session": {"wall_time": record["wall_time"], "tasks": 1,
                                      "workers": 1}}])
    ckpt.close()


def _run_jobs(jobs: list[_Job], runs: Path, executor: cf.Executor, progress: bool
              ) -> dict[_Job, tuple[dict[str, Any], SimResult | None]]:
    done: dict[_Job, tuple[dict[str, Any], SimResult | None]] = {}
    for job in jobs:
        found = _read_job(runs, job)
        if found is not None:
            done[job] = found
    pending = [j for j in jobs if j not in done]
    for name, robot in dict.fromkeys((j.controller, j.robot) for j in pending):
        task_controller(name, robot)  # a controller that cannot be built fails before any run
    bar = tqdm(total=len(jobs), initial=len(done), disable=not progress, unit="run",
               desc="single-run boards")
    futures: dict[cf.Future[tuple[dict[str, Any], SimResult | None]], _Job] = {}
    try:
        for job in pending:
            futures[executor.submit(run_job, job)] = job
        for fut in cf.as_completed(futures):
            job = futures[fut]
            record, res = fut.result()
            _save_job(runs, job, record, res)
            done[job] = (record, res)
            bar.update(1)
    finally:
        for fut in futures:
            fut.cancel()
        bar.close()
    return done


# --- recordings --------------------------------------------------------------------------------
def recording_entries(folder: str | os.PathLike[str]
                      ) -> dict[str, list[str | os.PathLike[str]]]:
    """The entries of a recordings folder: their recorded runs by entry name.

    Each sub-folder holding ``*.csv`` runs is one entry (named by the sub-folder); CSV files
    directly in ``folder`` are one entry named by ``folder``. Raises :class:`OptionError`
    for a missing folder or one without runs.
    """
    if str(folder) == "":
        raise OptionError("--recordings must name a directory, got an empty path")
    root = Path(folder)
    if not root.is_dir():
        raise OptionError(f"--recordings {root}: not a directory")
    entries: dict[str, list[str | os.PathLike[str]]] = {}
    own = sorted(root.glob("*.csv"))
    if own:
        entries[root.resolve().name] = list(own)
    for sub in sorted(p for p in root.iterdir() if p.is_dir()):
        runs = sorted(sub.glob("*.csv"))
        if runs:
            entries[sub.name] = list(runs)
    if not entries:
        raise OptionError(f"--recordings {root}: no runs (*.csv) in it or in its sub-folders")
    return entries


def _recordings(folder: str, params: str = "design_C.1/model_1.0"
                ) -> list[tuple[str, dict[str, Any]]]:
    out = []
    for name, paths in recording_entries(folder).items():
        board = score_recordings(paths, protocol=REAL_BOARD.protocol, params=params,
                                 normalisers="real")
        robots = sorted({r["robot"] for r in board["runs"]})
        if len(robots) > 1:
            raise DataFormatError(f"--recordings: the runs of {name} are of both robots "
                                  f"({', '.join(robots)}); one folder per entry and robot")
        out.append((name, board))
    return out


# --- the whole leaderboard -----------------------------------------------------------------
def run_leaderboard(spec: LeaderboardSpec, out: str | os.PathLike[str],
                    executor: cf.Executor | None = None, progress: bool = True
                    ) -> Leaderboard:
    """Run (or resume, from ``out/runs``) every entry through every board; build the tables.

    ``out`` is locked while it runs; a SIGTERM is handled like Ctrl-C.
    """
    boards = spec.check()
    out = Path(out)
    executor = executor or SerialExecutor()
    start = time.perf_counter()
    with sigterm_as_interrupt(), folder_lock(out):
        recorded = _recordings(spec.recordings) if spec.recordings is not None else []
        runs = out / "runs"
        single = [b for b in boards if b.kind in ("performance", "uptime")]
        robust = [b for b in boards if b.kind == "robustness"]
        # a protocol without a fixed model (the paper's) runs on M1, once
        specs = {b: study_specs(b.protocol, spec.controllers, spec.robots, models=("M1",),
                                seed=spec.seed) for b in robust}
        if specs:
            prepare_nominals([s for ss in specs.values() for s in ss])
        jobs = [_Job(b, r, c, spec.seed) for b in single for r in spec.robots
                for c in spec.controllers]
        done = _run_jobs(jobs, runs, executor, progress)
        studies = {b: run_study(runs / b.name, executor, specs=specs[b], progress=progress,
                                figures=False) for b in robust}
    board = _assemble(boards, spec, done, studies, recorded)
    board.info.update(wall_time=time.perf_counter() - start,
                      workers=getattr(executor, "_max_workers", 1))
    return board


def _entry(entries: dict[str, EntryData], name: str, robot: str, source: str) -> EntryData:
    slug = entry_slug(name, robot) if source == "simulation" else f"real_{entry_slug(name, robot)}"
    if slug not in entries:
        entries[slug] = EntryData(name, robot, slug, source)
    return entries[slug]


def _assemble(boards: list[Board], spec: LeaderboardSpec,
              done: dict[_Job, tuple[dict[str, Any], SimResult | None]],
              studies: dict[Board, list[BenchmarkResult]],
              recorded: list[tuple[str, dict[str, Any]]]) -> Leaderboard:
    entries: dict[str, EntryData] = {}
    tables = []
    for board in boards:
        for robot in spec.robots:
            table = BoardTable(board, robot, board_columns(board))
            for name in spec.controllers:
                entry = _entry(entries, name, robot, "simulation")
                if board.kind == "robustness":
                    res = next(r for r in studies[board] if r.info["controller"] == name
                               and r.info["robot"] == robot)
                    crit = res.criteria()
                    values: dict[str, Any] = {**res.category_scores(),
                              **{c: crit[c].score for c in table.columns if c in crit
                                 and c not in res.protocol.categories}}
                    score = res.score
                    entry.robustness[board.name] = res
                else:
                    record, run = done[_Job(board, robot, name, spec.seed)]
                    criteria = record["criteria"] or {}
                    values = {c: criteria.get(c) for c in table.columns}
                    score = record["score"]
                    if run is not None and entry.run is None:
                        entry.run = (run.t, run.x, run.u)
                        entry.run_label = f"{board.name} run"
                        entry.params = design_model(
                            robot, load_performance_protocol(board.protocol))
                table.rows.append({"entry": name, "slug": entry.slug, "score": score,
                                   "values": values})
                entry.boards[board.name] = {"score": score, "values": values,
                                            "columns": list(table.columns)}
            table.rank()
            tables.append(table)
    by_robot: dict[str, BoardTable] = {}
    for name, rec in recorded:
        robot = rec["runs"][0]["robot"]
        table = by_robot.setdefault(robot, BoardTable(REAL_BOARD, robot, REAL_COLUMNS))
        entry = _entry(entries, name, robot, "recordings")
        best = next(r for r in rec["runs"] if r["file"] == rec["best"]["file"])
        judged = best["judgement"]
        best_crit = {**(judged["criteria"] or {}),
                     "swingup_time": judged["community"]["swingup_time"]}
        values = {"average": rec["average"], "successes": rec["successes"],
                  "runs": rec["count"], **{c: best_crit.get(c) for c in PERFORMANCE_COLUMNS}}
        table.rows.append({"entry": name, "slug": entry.slug, "score": rec["best"]["score"],
                           "values": values})
        entry.boards[REAL_BOARD.name] = {"score": rec["best"]["score"], "values": values,
                                         "columns": list(REAL_COLUMNS),
                                         "runs": [{"name": r["name"], "score": r["score"]}
                                                  for r in rec["runs"]]}
        t, x, u, _ = load_scored_run(best["file"])
        entry.run, entry.run_label = (t, x, u), f"best recorded run ({best['name']})"
        entry.params = P.load(rec["params"], robot=robot)
    for table in by_robot.values():
        table.rank()
        tables.append(table)
    if spec.criteria is not None:
        for table in tables:
            table.columns = tuple(c for c in table.columns if c in spec.criteria)
    info = {"boards_run": [b.name for b in boards], "robots": list(spec.robots),
            "controllers": list(spec.controllers), "recordings": spec.recordings,
            "seed": spec.seed, "boards_known": list(BOARDS)}
    return Leaderboard(tables, entries, info)
