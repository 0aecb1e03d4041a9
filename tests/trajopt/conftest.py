"""Shared solutions of the paper problems (each solved once per session)."""

from __future__ import annotations

import functools

import pytest

from pendulab.trajopt import ilqr, paper_problem


@functools.cache
def solved(robot: str, model: str):
    """``(problem, trajectory)`` of the paper problem for ``robot`` on ``model``."""
    problem = paper_problem(robot, model)
    return problem, ilqr(problem)


@pytest.fixture(params=[("acrobot", "M1"), ("acrobot", "M2"), ("pendubot", "M1"),
                        ("pendubot", "M2")], ids=lambda p: f"{p[0]}-{p[1]}")
def paper_solution(request):
    return solved(*request.param)
