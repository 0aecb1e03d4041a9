"""Robustness benchmarks, performance protocols and their scores.

The robustness benchmarks follow the paper's protocol and leaderboard v1/v2; the
performance protocols and scores are those of leaderboard v1/v2/v3, in the community's and
pendulab's strict variants.
"""

from .criteria import CriterionKind, RunContext, available_kinds, get_kind, register_kind
from .performance import (
                          PERFORMANCE_PROTOCOLS,
                          PerformanceProtocol,
                          load_performance_protocol,
                          run_performance,
                          run_v3,
)
from .protocol import PROTOCOLS, Criterion, Protocol, RunSettings, get_protocol, load_protocol
from .result import BenchmarkResult, success_table, table_csv, table_markdown
from .runner import load_checkpoint, run_benchmark
from .scores import Criteria, performance_criteria, score_v1, score_v2, score_v3
from .tasks import BenchmarkSpec, ControllerSpec, Task, TaskResult, make_tasks, run_task

__all__ = ["PERFORMANCE_PROTOCOLS", "PROTOCOLS", "BenchmarkResult", "BenchmarkSpec",
           "ControllerSpec", "Criteria", "Criterion", "CriterionKind", "PerformanceProtocol",
           "Protocol", "RunContext", "RunSettings", "Task", "TaskResult", "available_kinds",
           "get_kind", "get_protocol", "load_checkpoint", "load_performance_protocol",
           "load_protocol", "make_tasks", "performance_criteria", "register_kind",
           "run_benchmark", "run_performance", "run_task", "run_v3", "score_v1", "score_v2",
           "score_v3", "success_table", "table_csv", "table_markdown"]
