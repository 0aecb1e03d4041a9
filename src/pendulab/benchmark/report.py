"""Writing a benchmark's (or a study's) result files."""

from __future__ import annotations

import os

from ..io import OutputFolder, staged
from .result import BenchmarkResult, success_table, table_csv, table_markdown

__all__ = ["write_benchmark_outputs", "write_tables"]


def write_tables(results: list[BenchmarkResult], out: OutputFolder, stem: str = "table"
                 ) -> dict[str, str]:
    """Write ``table.csv`` and ``table.md``: success counts per criterion plus totals.

    Returns
    -------
    dict
        The files' final paths, by ``table_csv`` and ``table_md``.
    """
    header, rows = success_table(results)
    out.file(f"{stem}.csv").write_text(table_csv(header, rows))
    out.file(f"{stem}.md").write_text(table_markdown(header, rows))
    return {"table_csv": out.final(out.file(f"{stem}.csv")),
            "table_md": out.final(out.file(f"{stem}.md"))}


def write_benchmark_outputs(result: BenchmarkResult, out: str | os.PathLike[str],
                            figures: bool = True) -> dict[str, str]:
    """Write ``result.json``, the tables and (optionally) the figures of one benchmark.

    They replace those of an earlier run together (see :func:`pendulab.io.staged`).

    Returns
    -------
    dict
        The files' final paths by name (``result``, ``table_csv``, ...).
    """
    with staged(out) as folder:
        files = {"result": folder.final(result.to_json(folder.file("result.json")))}
        files |= write_tables([result], folder)
        if figures:
            # lazy: matplotlib loads only when figures are drawn (not in the task workers)
            from ..viz.benchmark import plot_category_scores, plot_relative_costs

            plot_category_scores([result], folder.file("category_scores.png"))
            plot_relative_costs(result, folder.file("relative_costs.png"))
            files |= {"category_scores": folder.final(folder.file("category_scores.png")),
                      "relative_costs": folder.final(folder.file("relative_costs.png"))}
        else:  # figures of an earlier run would not show this result
            folder.discard("category_scores.png", "relative_costs.png")
    return files
