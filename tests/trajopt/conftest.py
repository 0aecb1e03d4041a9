"""Shared solutions of the paper problems (each solved once per session)."""

from __future__ import annotations

import functools

import pytest

from pendulab.trajopt import ILQROptions, ilqr, paper_problem


@functools.cache
def solved(robot: str, model: str, rtol: float | None = None):
    """``(problem, trajectory)`` of the paper problem for ``robot`` on ``model`` (default
    options, or a tighter relative tolerance ``rtol``)."""
    problem = paper_problem(robot, model)
    options = ILQROptions() if rtol is None else ILQROptions(rtol=rtol, max_iter=1000)
    return problem, ilqr(problem, options=options)


def handover_ready(robot: str, model: str):
    """A solution whose end is close enough to the upright for a 5 N m LQR: the acrobot on
    M1 stops at the default tolerance about 0.03 rad short, so it is converged further."""
    return solved(robot, model, 1e-5 if (robot, model) == ("acrobot", "M1") else None)


@pytest.fixture(params=[("acrobot", "M1"), ("acrobot", "M2"), ("pendubot", "M1"),
                        ("pendubot", "M2")], ids=lambda p: f"{p[0]}-{p[1]}")
def paper_solution(request):
    return solved(*request.param)
