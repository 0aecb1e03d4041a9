"""Writing a benchmark's (or a study's) result files."""

from __future__ import annotations

from pathlib import Path

from ..io import discard
from .result import BenchmarkResult, success_table, table_csv, table_markdown

__all__ = ["write_benchmark_outputs", "write_tables"]


def write_tables(results: list[BenchmarkResult], out: Path, stem: str = "table") -> dict:
    """``table.csv`` and ``table.md``: success counts per criterion plus totals."""
    header, rows = success_table(results)
    (out / f"{stem}.csv").write_text(table_csv(header, rows))
    (out / f"{stem}.md").write_text(table_markdown(header, rows))
    return {"table_csv": str(out / f"{stem}.csv"), "table_md": str(out / f"{stem}.md")}


def write_benchmark_outputs(result: BenchmarkResult, out: Path, figures: bool = True) -> dict:
    """``result.json``, the tables and (optionally) the figures of one benchmark."""
    files = {"result": str(result.to_json(out / "result.json"))}
    files |= write_tables([result], out)
    if figures:
        # lazy: matplotlib loads only when figures are drawn (not in the task workers)
        from ..viz.benchmark import plot_category_scores, plot_relative_costs

        plot_category_scores([result], out / "category_scores.png")
        plot_relative_costs(result, out / "relative_costs.png")
        files |= {"category_scores": str(out / "category_scores.png"),
                  "relative_costs": str(out / "relative_costs.png")}
    else:  # figures of an earlier run would not show this result
        discard(out, "category_scores.png", "relative_costs.png")
    return files
