"""Robustness benchmarks (the paper's protocol, leaderboard v1/v2) and performance scores."""

from .protocol import PROTOCOLS, Criterion, Protocol, RunSettings, get_protocol
from .result import BenchmarkResult, success_table, table_csv, table_markdown
from .runner import load_checkpoint, run_benchmark
from .scores import Criteria, performance_criteria, score_v1, score_v2, score_v3
from .tasks import BenchmarkSpec, ControllerSpec, Task, TaskResult, make_tasks, run_task

__all__ = ["PROTOCOLS", "BenchmarkResult", "BenchmarkSpec", "ControllerSpec", "Criteria",
           "Criterion", "Protocol", "RunSettings", "Task", "TaskResult", "get_protocol",
           "load_checkpoint", "make_tasks", "performance_criteria", "run_benchmark", "run_task",
           "score_v1", "score_v2", "score_v3", "success_table", "table_csv", "table_markdown"]
