"""``BenchmarkResult``: aggregation of task results into counts, scores and tables."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..errors import DataFormatError
from ..io import read_json, write_json
from .criteria import get_kind
from .protocol import Criterion, Protocol, get_protocol
from .tasks import TaskResult

__all__ = ["BenchmarkResult", "CriterionSummary", "success_table", "table_markdown",
           "table_csv"]


@dataclass
class CriterionSummary:
    """One criterion's outcome: per value (and variant) success counts and mean costs.

    ``level_success`` says whether a value counts as a success (all its runs, or more than
    the protocol's ``noise_majority`` of them for repeated values); ``relative_cost`` is the
    mean cost over the nominal run's cost; ``score`` is ``count / total``.
    """

    name: str
    category: str
    values: list[float]
    variants: list[str]
    successes: dict[str, list[int]]  # variant -> successful runs per value
    runs: int  # repetitions per value
    level_success: dict[str, list[bool]]
    mean_cost: dict[str, list[float | None]]
    relative_cost: dict[str, list[float | None]]
    count: int  # values (x variants) that count as a success
    total: int
    score: float


def _summarise(crit: Criterion, rows: list[TaskResult], majority: float,
               nominal_cost: float | None) -> CriterionSummary:
    per_run = not get_kind(crit.kind).sweeps_values  # random profiles count run by run
    values = list(crit.sweep)
    succ: dict[str, list[int]] = {}
    level: dict[str, list[bool]] = {}
    cost: dict[str, list[float | None]] = {}
    rel: dict[str, list[float | None]] = {}
    for variant in crit.variants:
        succ[variant], level[variant], cost[variant], rel[variant] = [], [], [], []
        for vi in range(len(values)):
            mine = [r for r in rows if r.variant == variant and r.value_index == vi]
            n_ok = sum(r.success for r in mine)
            succ[variant].append(n_ok)
            if crit.repetitions > 1 and not per_run:
                level[variant].append(n_ok > majority * len(mine))
            else:
                level[variant].append(n_ok == len(mine) and len(mine) > 0)
            costs = [r.cost for r in mine if r.cost is not None]
            c = float(np.mean(costs)) if costs else None
            cost[variant].append(c)
            rel[variant].append(None if c is None or not nominal_cost else c / nominal_cost)
    if per_run:
        count = sum(succ[v][0] for v in crit.variants)
        total = crit.repetitions * len(crit.variants)
    else:
        count = sum(sum(map(int, level[v])) for v in crit.variants)
        total = len(values) * len(crit.variants)
    return CriterionSummary(crit.name, crit.category, values, list(crit.variants), succ,
                            crit.repetitions, level, cost, rel, count, total,
                            count / total if total else 0.0)


@dataclass
class BenchmarkResult:
    """All tasks of one benchmark with their aggregation.

    Parameters
    ----------
    protocol : Protocol
        The robustness protocol run.
    info : dict
        Robot, model, controller, seed, version, timings.
    tasks : list of TaskResult
        The finished tasks, by index.
    """

    protocol: Protocol
    info: dict[str, Any]  # robot, model, controller, seed, version, timings
    tasks: list[TaskResult] = field(default_factory=list)

    @property
    def nominal(self) -> TaskResult | None:
        """The nominal (unperturbed) run's result, if it ran."""
        return next((t for t in self.tasks if t.criterion == "nominal"), None)

    def criteria(self) -> dict[str, CriterionSummary]:
        """The summary of each criterion, by name."""
        nominal = self.nominal
        nominal_cost = nominal.cost if nominal is not None else None
        return {c.name: _summarise(c, [t for t in self.tasks if t.criterion == c.name],
                                   self.protocol.noise_majority, nominal_cost)
                for c in self.protocol.criteria}

    def category_scores(self) -> dict[str, float]:
        """Per category, the successes of its criteria over their totals."""
        crit = self.criteria()
        out = {}
        for cat in self.protocol.categories:
            members = [s for s in crit.values() if s.category == cat]
            out[cat] = sum(s.count for s in members) / sum(s.total for s in members)
        return out

    @property
    def score(self) -> float:
        """Mean of the category scores."""
        cats = self.category_scores()
        return float(np.mean(list(cats.values()))) if cats else 0.0

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: protocol, info, summaries, scores and every task."""
        crit = self.criteria()
        return {
            "protocol": self.protocol.name, "protocol_version": self.protocol.version,
            "protocol_spec": self.protocol.to_dict(),
            "software_version": __version__, **self.info,
            "n_simulations": sum(1 for t in self.tasks if t.criterion != "nominal"),
            "nominal": None if self.nominal is None else self.nominal.to_dict(),
            "criteria": {name: vars(s) for name, s in crit.items()},
            "counts": {name: s.count for name, s in crit.items()},
            "totals": {name: s.total for name, s in crit.items()},
            "category_scores": self.category_scores(), "score": self.score,
            "failures": [t.to_dict() for t in self.tasks if t.error],
            "tasks": [t.to_dict() for t in self.tasks],
        }

    def to_json(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_dict` as JSON to ``path`` and return the path."""
        return write_json(path, self.to_dict())

    @classmethod
    def from_json(cls, path: str | os.PathLike[str]) -> BenchmarkResult:
        """Read a result written by :meth:`to_json`.

        Raises
        ------
        DataFormatError
            If its protocol cannot be rebuilt with the version it was run with.
        """
        data = read_json(path)
        if "protocol_spec" in data:
            try:
                protocol = Protocol.from_dict(data["protocol_spec"], f"{path} protocol_spec")
            except (TypeError, KeyError, ValueError) as exc:
                raise DataFormatError(f"{path}: unreadable protocol specification ({exc})") \
                    from None
        else:  # written before results kept the specification: the shipped one, if it is
            protocol = get_protocol(data["protocol"])
        if protocol.version != data["protocol_version"]:
            raise DataFormatError(f"{path}: protocol {data['protocol_version']} is not "
                                  f"{protocol.version}, the protocol it can be rebuilt with")
        fields_ = ("robot", "model", "controller", "controller_options", "seed", "wall_time",
                   "workers", "wall_time_total", "sessions", "task_time", "complete")
        info = {k: data[k] for k in fields_ if k in data}
        rows: list[dict[str, Any]] = [
            {k: (float("nan") if (k == "value" and v is None) else v) for k, v in t.items()}
            for t in data["tasks"]]
        tasks = [TaskResult(**row) for row in rows]
        return cls(protocol, info, tasks)


def success_table(results: list[BenchmarkResult]) -> tuple[list[str], list[list[Any]]]:
    """``(header, rows)``: per benchmark, its criteria's success counts, total and score."""
    if not results:
        return [], []
    names = [c.name for c in results[0].protocol.criteria]
    header = ["controller", "robot", "model", *names, "total", "score"]
    rows = []
    for r in results:
        counts = r.to_dict()["counts"]
        totals = r.to_dict()["totals"]
        rows.append([r.info.get("controller"), r.info.get("robot"), r.info.get("model"),
                     *[counts.get(n, "") for n in names],
                     f"{sum(counts.values())}/{sum(totals.values())}", round(r.score, 3)])
    return header, rows


def table_markdown(header: Sequence[Any], rows: Sequence[Sequence[Any]]) -> str:
    """The table as Markdown text."""
    lines = ["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(map(str, row)) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def table_csv(header: Sequence[Any], rows: Sequence[Sequence[Any]]) -> str:
    """The table as CSV text (no quoting: the cells are names and numbers)."""
    return "\n".join(",".join(map(str, r)) for r in [header, *rows]) + "\n"
