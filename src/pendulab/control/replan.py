"""``replan-tvlqr``: a global policy for the v3 board, a supervisor that replans swing-ups.

Whenever the state is outside the balancing LQR's catch region (its cost-to-go
``e^T S e`` with the wrapped error to the upright above ``rho``), the supervisor plans a
short swing-up from the current state with pendulab's compiled iLQR (the cost of
``fast-tvlqr``'s preset, :class:`~pendulab.control.fast_swingup.FastSwingup`; the horizons of
``presets/replan_tvlqr.yml`` tried shortest first, the first whose end is within ``accept``
of the upright kept: a fast swing-up when the state allows one) and tracks it with TVLQR
(final cost the LQR's ``S``). Inside the region (with hysteresis: it leaves the LQR only
above ``rho_out``) the LQR balances: a replanned swing-up is caught as soon as it enters the
region (a switch; blending there cost 0.07 of v3 uptime on the acrobot's seed 0).
A plan is made again when

- the calls jump in time (the run was interrupted, e.g. by a v3 reset) outside the region,
- the plan has ended outside the catch region, or
- the state has left the plan: the TVLQR's cost-to-go to the nominal above ``track_max``.

From the hanging rest the plan is ``fast-tvlqr``'s own nominal (the sim-v2 task), run to its
end and handed over as ``fast-tvlqr`` does: the LQR's torque blended in over its window
(:func:`~.blend.blend_weight`).

The start state's angles are taken to the branch nearest the upright (``q1`` in
``[0, 2 pi)``, ``q2`` in ``[-pi, pi)``), so that the iLQR's unwrapped quadratic cost aims at
the nearest upright. The iLQR starts from the previous plan's remaining inputs when the
state is still near it, else from zero inputs.

Compute: a control step is an LQR or a TVLQR step (a few microseconds), but a step that
plans runs the iLQR once per horizon tried (tens of ms to seconds, ``planning_times``): this
controller is for simulation boards; on a rig the plan must be made beside the loop
(the supervisor keeps its attribute ``planning_times`` (s) so this can be measured).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..contracts import Controller
from ..dynamics.angles import HANGING, UPRIGHT, state_error
from ..errors import ConvergenceError, OptionError
from ..params import ModelParams
from ..trajopt import Trajectory, ilqr
from ..trajopt.ilqr import ILQROptions
from ..trajopt.problem import TrajOptProblem
from .blend import blend_weight
from .combinators import load_preset
from .fast_swingup import FAST_TIMING, TUNED_MODEL, FastSwingup, fast_nominal
from .registry import ControllerRecord, register_record
from .tvlqr import TVLQRController

__all__ = ["ReplanSupervisor", "REPLAN_ILQR", "REST_TOLERANCE", "nearest_branch",
           "plan_swingup"]

#: iLQR settings of a replan (fewer iterations than ``fast-tvlqr``'s offline nominal; a
#: looser rtol leaves plans short of the upright and halves the v3 score).
REPLAN_ILQR = ILQROptions(max_iter=300, rtol=1e-6)
#: From the hanging rest (within this of it, rad and rad/s) the plan is ``fast-tvlqr``'s
#: nominal (tuned on the sim-v2 score, computed once and cached on disk).
REST_TOLERANCE = 1e-3


def nearest_branch(x: ArrayLike) -> FloatArray:
    """``x`` (4,) with ``q1`` in ``[0, 2 pi)`` and ``q2`` in ``[-pi, pi)`` (rad).

    The same configuration, its angles closest to the upright ``(pi, 0)``.
    """
    x = np.array(x, dtype=np.float64)
    x[0] = np.mod(x[0], 2 * np.pi)
    x[1] = np.mod(x[1] + np.pi, 2 * np.pi) - np.pi
    return x


def plan_swingup(base: TrajOptProblem, x: ArrayLike, horizons: tuple[float, ...],
                 accept: float, S: FloatArray, options: ILQROptions,
                 U0: FloatArray | None = None) -> Trajectory:
    """The shortest iLQR swing-up of ``base`` from ``x`` (4,) that ends near the upright.

    The ``horizons`` (s) are tried in turn (shortest first); the first plan whose end has
    the LQR cost-to-go ``e^T S e`` (``S`` (4, 4)) below ``accept`` is returned, else the one
    ending closest. The start is taken to :func:`nearest_branch`; ``U0`` (k, 2) warm-starts
    the iLQR (cut or padded with zeros; a failed warm start is solved again from zeros).
    """
    best, best_cost = None, np.inf
    for horizon in horizons:
        problem = replace(base, x0=nearest_branch(x), N=max(2, int(round(horizon / base.dt))))
        U = None if U0 is None else np.vstack([U0, np.zeros((problem.N, 2))])[:problem.N]
        try:
            traj = ilqr(problem, U0=U, options=options)
        except ConvergenceError:
            if U is None:
                raise
            traj = ilqr(problem, options=options)
        e = state_error(traj.X[-1], UPRIGHT)
        cost = float(e @ S @ e)
        if cost < best_cost:
            best, best_cost = traj, cost
        if cost < accept:
            break
    if best is None:
        raise ConvergenceError("replan-tvlqr: no horizon gave a finite plan")
    return best


class ReplanSupervisor(Controller):
    """LQR in its catch region, else TVLQR along an iLQR swing-up replanned from the state.

    Parameters
    ----------
    params : ModelParams
        The design model.
    swingup : FastSwingup
        The iLQR cost, horizon and the LQR / TVLQR weights.
    dt : float
        The control step (s), also the plans' step.
    rho, rho_out : float
        The LQR acts once ``e^T S e < rho`` and until ``e^T S e > rho_out`` (>= rho).
    track_max : float
        Replan when the TVLQR's cost-to-go to its nominal exceeds it.
    horizons : tuple of float, optional
        The plans' horizons (s), tried shortest first; the first plan that ends with the
        LQR's cost-to-go below ``accept`` is tracked, else the one that ends closest.
        Default: the swing-up's horizon alone.
    accept : float
        See ``horizons``.
    catch : float, optional
        Once the tracked plan has ended, the LQR acts from ``e^T S e < catch`` on (default
        ``rho``).
    catch_torque : float, optional
        Before a plan's end, enter the LQR only where its unsaturated torque is within this
        share of the torque limit (default: anywhere in the region).
    options : ILQROptions, optional
        The replans' iLQR settings (default :data:`REPLAN_ILQR`).
    rest_tolerance : float or array_like, optional
        A plan made within this of the hanging rest (rad, rad, rad/s, rad/s; a number for
        all four) is ``fast-tvlqr``'s nominal (default :data:`REST_TOLERANCE`; on a rig the
        velocity readings' noise is far above it).
    torque_limit : float, optional
        The active joint's limit (N m); default the model's.
    """

    def __init__(self, params: ModelParams, swingup: FastSwingup, dt: float = FAST_TIMING.dt,
                 *, rho: float = 3.0, rho_out: float = 10.0, track_max: float = 50.0,
                 horizons: tuple[float, ...] | None = None, accept: float = 10.0,
                 catch: float | None = None, catch_torque: float | None = None,
                 options: ILQROptions | None = None,
                 torque_limit: ArrayLike | None = None,
                 rest_tolerance: ArrayLike | None = None) -> None:
        for name, value in (("rho", rho), ("rho_out", rho_out), ("track_max", track_max)):
            if not (np.isfinite(value) and value > 0):
                raise OptionError(f"{name} must be a positive number, got {value!r}")
        if rho_out < rho:
            raise OptionError(f"rho_out ({rho_out}) must be >= rho ({rho})")
        self.params, self.robot, self.swingup = params, params.robot, swingup
        self.dt, self.rho, self.rho_out, self.track_max = float(dt), rho, rho_out, track_max
        self.options = options or REPLAN_ILQR
        self.torque_limit = torque_limit
        self.lqr = swingup.lqr(params, torque_limit)
        self._base = swingup.problem(params, self.dt)
        self.horizons = tuple(sorted(float(h) for h in (horizons or (swingup.horizon,))))
        if not all(np.isfinite(h) and h > 0 for h in self.horizons):
            raise OptionError(f"horizons must be positive times (s), got {horizons!r}")
        self.accept = float(accept)
        self.catch = rho if catch is None else float(catch)
        self.catch_torque = None if catch_torque is None else float(catch_torque)
        if not (np.isfinite(self.catch) and self.catch >= rho):
            raise OptionError(f"catch must be a number >= rho ({rho}), got {catch!r}")
        tol = np.broadcast_to(np.asarray(REST_TOLERANCE if rest_tolerance is None
                                         else rest_tolerance, dtype=np.float64), (4,))
        if not np.all(np.isfinite(tol) & (tol > 0)):
            raise OptionError(f"rest_tolerance must be positive numbers (rad, rad/s), one or "
                              f"four, got {rest_tolerance!r}")
        self.rest_tolerance = tol.copy()
        self.planning_times: list[float] = []
        self.reset()

    def reset(self) -> None:
        """Forget the plan and the mode (the planning times are kept)."""
        self._plan: TVLQRController | None = None
        self._t_plan = 0.0
        self._t_last: float | None = None
        self._t_catch = 0.0
        self._balancing = self._from_rest = False

    def _replan(self, t: float, x: np.ndarray) -> TVLQRController:
        """A plan for ``x`` at ``t`` (s), kept as the plan; its TVLQR.

        From the hanging rest ``fast-tvlqr``'s nominal, else :meth:`_plan_at`'s.
        """
        start = time.perf_counter()
        self._from_rest = bool(np.all(np.abs(state_error(x, HANGING)) < self.rest_tolerance))
        if self._from_rest:  # fast-tvlqr's swing-up
            self._plan, self._t_plan = self._rest_plan(), t
        else:
            self._plan, self._t_plan = self._plan_at(t, x)
        self.planning_times.append(time.perf_counter() - start)
        return self._plan

    def _rest_plan(self) -> TVLQRController:
        """The TVLQR along ``fast-tvlqr``'s nominal (the plan from the hanging rest)."""
        return self._tvlqr(fast_nominal(self.params, self.swingup, self.dt))

    def _tvlqr(self, nominal: Trajectory) -> TVLQRController:
        """TVLQR (final cost the LQR's ``S``) along ``nominal``."""
        return TVLQRController(self.params, nominal, Q=self.swingup.tvlqr_Q,
                               R=self.swingup.tvlqr_R, Qf=self.lqr.S,
                               torque_limit=self.torque_limit)

    def _plan_at(self, t: float, x: np.ndarray) -> tuple[TVLQRController, float]:
        """An iLQR swing-up planned from ``x`` now: its TVLQR and its start time ``t`` (s)."""
        U0 = None
        if self._plan is not None:  # warm start: the rest of the previous plan
            nom = self._plan.nominal
            U0 = nom.U[min(nom.index(t - self._t_plan), nom.n - 1):]
        best = plan_swingup(self._base, x, self.horizons, self.accept, self.lqr.S,
                            self.options, U0)
        return self._tvlqr(best), t

    def _follow(self, plan: TVLQRController, tau: float, t: float, x: np.ndarray) -> FloatArray:
        """The torque (2,) N m along ``plan`` at its time ``tau`` (s), at ``t`` (s) in ``x``.

        Here its TVLQR; a subclass may track the plan otherwise.
        """
        return plan(tau, x)

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The torque (2,) N m at time ``t`` (s) and state ``x`` (4,)."""
        t = float(t)
        x = np.asarray(x, dtype=np.float64)
        if self._t_last is None or not (0 < t - self._t_last < 1.5 * self.dt):
            self._plan, self._balancing = None, False  # a jump in time: start again
        self._t_last = t
        plan = self._plan
        if (self._from_rest and plan is not None and not self._balancing
                and t - self._t_plan <= plan.nominal.t_end
                and plan.cost_to_go(t - self._t_plan, x) <= self.track_max):
            return plan(t - self._t_plan, x)  # fast-tvlqr's swing-up runs to its end
        e = state_error(x, UPRIGHT)
        cost = float(e @ self.lqr.S @ e)
        was_balancing = self._balancing
        ended = plan is not None and t - self._t_plan > plan.nominal.t_end
        self._balancing = cost < (self.rho_out if self._balancing
                                  else self.catch if ended else self.rho)
        if (self._balancing and not was_balancing and self.catch_torque is not None
                and not ended):
            self._balancing = bool(np.all(np.abs(self.lqr.K @ e)
                                          <= self.catch_torque * self.lqr.torque_limit))
        if not self._balancing:
            tau = t - self._t_plan
            if (plan is None or was_balancing or tau > plan.nominal.t_end
                    or plan.cost_to_go(tau, x) > self.track_max):
                plan = self._replan(t, x)
                tau = t - self._t_plan
            return self._follow(plan, tau, t, x)
        if not was_balancing:  # the catch: from the rest plan, blend into the LQR from now
            self._t_catch = t
        u = self.lqr(t, x)
        if plan is None or not self._from_rest:
            self._plan = None
            return u
        s = (blend_weight(t, self._t_catch, self.swingup.blend) if self.swingup.blend > 0
             else 1.0)
        if s >= 1.0:
            self._plan = None
            return u
        return (1.0 - s) * plan(t - self._t_plan, x) + s * u


def _factory(params: ModelParams, *, rho: float | None = None, rho_out: float | None = None,
             track_max: float | None = None, horizons: ArrayLike | None = None,
             accept: float | None = None, max_iter: int | None = None,
             rtol: float | None = None,
             torque_limit: ArrayLike | None = None) -> ReplanSupervisor:
    """Build replan-tvlqr for the design model ``params``.

    Its settings are ``presets/replan_tvlqr.yml`` of its robot and ``fast-tvlqr``'s preset
    for the cost; options override.
    """
    if params.robot not in ("acrobot", "pendubot"):
        raise OptionError(f"replan-tvlqr is for the acrobot or the pendubot, not "
                          f"{params.robot!r}")
    given: dict[str, Any] = {"rho": rho, "rho_out": rho_out, "track_max": track_max,
                             "horizons": horizons, "accept": accept}
    settings: dict[str, Any] = load_preset("replan_tvlqr", params.robot) | {
        k: v for k, v in given.items() if v is not None}
    settings["horizons"] = tuple(settings["horizons"])
    for key in ("rho", "rho_out", "track_max", "accept"):
        settings[key] = float(settings[key])
    options = REPLAN_ILQR
    if max_iter is not None:
        options = replace(options, max_iter=int(max_iter))
    if rtol is not None:
        options = replace(options, rtol=float(rtol))
    return ReplanSupervisor(params, FastSwingup.from_preset(params.robot), FAST_TIMING.dt,
                            options=options, torque_limit=torque_limit, **settings)


register_record(ControllerRecord(
    "replan-tvlqr", _factory,
    "LQR in its catch region, else TVLQR along an iLQR swing-up replanned from the state",
    timing=FAST_TIMING, presets=("replan_tvlqr", "fast_tvlqr"), model=TUNED_MODEL))
