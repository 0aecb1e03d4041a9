"""``library-tvlqr``: ``replan-tvlqr`` with its swing-ups planned ahead of the run.

``replan-tvlqr`` plans with the iLQR inside the control call (tens of ms to seconds): over
the rig's budget (median < 0.5 ms, p99 < 1 ms at 500 Hz). Here the plans are made when the
controller is built, a :class:`PlanLibrary` of swing-ups (the same iLQR, cost, horizons and
acceptance as ``replan-tvlqr``'s, :func:`~.replan.plan_swingup`) from a set of start states,
each with its TVLQR (gains precomputed). A control call that would replan looks up instead
the knot of all the plans nearest the state in the TVLQR's metric (``e^T S_k e``, wrapped
angle errors; one compiled pass over the knots) and tracks that plan from that knot on
(joining it part-way: a shorter way up). So a call is a lookup and a gain product.

Start states: where the v3 board's reset leaves the balancing pendulum. A reset is 0.2 s of
a PID (kp 10, ki 0.1, kd 1, gravity compensation, 6 N m on both joints) to a random
configuration; it starts, most of the time, from the upright at rest (the controller
balances most of the run), and ends still moving (up to 10 rad/s). The library's starts are
the ends of that reset from the upright towards a ``grid`` x ``grid`` of targets over
``[-pi, pi)^2`` (simulated on the design model with both motors), and the mirror images of
the plans (``q -> -q``, ``u -> -u``: the model is symmetric about the vertical) are kept
beside them, so only half the grid is solved. From the hanging rest the plan is
``fast-tvlqr``'s (as ``replan-tvlqr``'s).

Each plan is cached on disk by value (:func:`~.swingup.cache_dir` ``library``: a hash of
the iLQR problem, horizons, acceptance and solver settings) and each TVLQR design beside the
other designs (``cache_dir("tvlqr")``, :func:`~.tvlqr.tvlqr_design`): a first build solves
the plans (about half a minute per robot), later builds read them.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import asdict, replace
from typing import Any

import numba
import numpy as np

from .._typing import ArrayLike, FloatArray
from ..dynamics.angles import UPRIGHT, is_up, wrap_to_pi
from ..errors import OptionError
from ..params import ModelParams
from ..trajopt import Trajectory
from .combinators import load_preset
from .fast_swingup import FAST_TIMING, TUNED_MODEL, FastSwingup
from .registry import ControllerRecord, register_record
from .replan import REPLAN_ILQR, ReplanSupervisor, nearest_branch, plan_swingup
from .reset import ResetPID, reset_end
from .tvlqr import TVLQRController

__all__ = ["PlanLibrary", "LibrarySupervisor", "reset_ends", "upright_starts", "nearest_knot",
           "mirror", "library_settings", "library_preset", "time_down"]


def reset_ends(params: ModelParams, grid: int, gains: ArrayLike = (10.0, 0.1, 1.0),
               length: float = 0.2, limit: float = 6.0, dt: float = FAST_TIMING.dt,
               start: ArrayLike = UPRIGHT) -> FloatArray:
    """Where the v3 reset leaves ``start`` (4,): (n, 4) for the half grid of targets.

    The targets are ``(a_i, a_j)``, ``a = -pi + 2 pi k / grid``, those with ``(i, j)``
    before their mirror ``(-a_i, -a_j)`` in row-major order (the mirror's end is the
    :func:`mirror`). The reset is the board's PID (``gains`` kp, ki, kd; ``length`` s,
    ``limit`` N m on both joints, gravity compensation) on ``params`` with both motors.
    """
    if grid < 1:
        raise OptionError(f"grid must be a positive number of targets per angle, got {grid}")
    a = -np.pi + 2 * np.pi * np.arange(grid) / grid
    gain = tuple(float(g) for g in np.asarray(gains, dtype=np.float64).reshape(-1))
    plant = params.replace(actuation="full", tl1=limit, tl2=limit)
    ends, seen = [], set()
    for i in range(grid):
        for j in range(grid):
            key = (round(float(wrap_to_pi(a[i])), 9), round(float(wrap_to_pi(a[j])), 9))
            twin = (round(float(wrap_to_pi(-a[i])), 9), round(float(wrap_to_pi(-a[j])), 9))
            if twin in seen and twin != key:
                continue
            seen.add(key)
            ends.append(reset_end(plant, ResetPID((a[i], a[j]), gain, plant, dt, limit),
                                  start, length))
    return np.array(ends)


def upright_starts(speeds: ArrayLike) -> FloatArray:
    """Upright states moving at the speeds ``(v1, v2)`` of a grid (n, 4), half of it.

    ``speeds`` (k,) rad/s per joint; the zero speed and one of each mirrored pair
    ``(v1, v2)``, ``(-v1, -v2)`` are left out (the library keeps mirror images).
    """
    v = np.asarray(speeds, dtype=np.float64).reshape(-1)
    pairs = [(a, b) for a in v for b in v if (a, b) > (-a, -b)]
    return np.array([[np.pi, 0.0, a, b] for a, b in pairs]).reshape(-1, 4)


def mirror(traj: Any) -> Trajectory:
    """The mirror image of a swing-up about the vertical: ``q -> -q``, ``u -> -u``.

    ``traj``: a :class:`~pendulab.trajopt.Trajectory` or any object with ``t``, ``X``,
    ``U`` (and optionally the gains ``K``, ``k``: ``K`` is kept, ``k`` negated).

    The first angle is taken about the upright of the plan's branch (``q1 -> 2 pi - q1``,
    so a plan to ``pi`` stays a plan to ``pi``).
    """
    X = -traj.X
    X[:, 0] += 2 * np.pi
    K, k = getattr(traj, "K", None), getattr(traj, "k", None)
    K = None if K is None else K.copy()
    k = None if k is None else -k
    return Trajectory(t=traj.t.copy(), X=X, U=-traj.U, K=K, k=k)


@numba.njit(cache=True)
def nearest_knot(x: FloatArray, X: FloatArray, R: FloatArray, bias: FloatArray
                 ) -> tuple[int, float]:
    """Index of the knot that scores lowest for ``x`` (4,): argmin of ``bias_k + |R_k e_k|^2``.

    ``X`` (M, 4) the knots, ``R`` (M, 4, 4) upper-triangular factors of their metrics
    (``S_k = R_k^T R_k``, so the distance is ``e_k^T S_k e_k``); ``e_k = x - X_k`` with the
    angle differences wrapped; ``bias`` (M,) >= 0, a score added to each knot's distance
    (zeros: the nearest knot). A knot is left as soon as its partial sum exceeds the best.
    Returns the index and its score.
    """
    best, best_d = 0, np.inf
    e = np.empty(4)
    for k in range(X.shape[0]):
        d = bias[k]
        if d >= best_d:
            continue
        for c in range(4):
            e[c] = x[c] - X[k, c]
        e[0] = wrap_to_pi(e[0])
        e[1] = wrap_to_pi(e[1])
        for r in range(4):
            row = 0.0
            for c in range(r, 4):
                row += R[k, r, c] * e[c]
            d += row * row
            if d >= best_d:
                break
        if d < best_d:
            best, best_d = k, d
    return best, best_d


def time_down(nominal: Any, l1: float, l2: float, miss: float = 1.0) -> FloatArray:
    """For each knot of ``nominal``, the time (s) its plan spends not "up" from there on.

    ``nominal``: a plan with knot times ``t`` (n,) (s) and states ``X`` (n, 4) (a
    :class:`~pendulab.trajopt.Trajectory` or a TVLQR's nominal). "Up" is the leaderboards'
    rule (SPEC.md 9: the end-effector height above ``0.9 (l1 + l2)``, links ``l1``, ``l2``
    in m; :func:`~pendulab.dynamics.angles.is_up`); as in the board's uptime, each knot
    after ``k`` counts for the step before it. A plan that ends not up is charged ``miss``
    (s) more (the pendulum must still be brought up from its end). Returns (n,) s.
    """
    up = is_up(nominal.X, l1, l2)
    down = np.diff(nominal.t, prepend=nominal.t[0]) * ~up
    after = np.cumsum(down[::-1])[::-1] - down  # the steps after each knot
    return np.asarray(after + (0.0 if up[-1] else float(miss)), dtype=np.float64)


def _plan_path(base_key: str, settings: dict[str, Any]) -> os.PathLike:
    from .swingup import cache_dir

    digest = hashlib.sha256(json.dumps({"problem": base_key} | settings, sort_keys=True,
                                       default=str).encode()).hexdigest()[:16]
    return cache_dir("library") / f"plan-{digest}.csv"


class PlanLibrary:
    """Swing-ups from ``starts`` (and their mirror images), each with its TVLQR.

    Parameters
    ----------
    supervisor : ReplanSupervisor
        Gives the iLQR problem, horizons, acceptance, solver settings and the TVLQR.
    starts : array_like
        (n, 4) start states (rad, rad/s).
    mirrored : bool
        Also keep each plan's :func:`mirror`.
    stride : int
        Every ``stride``-th knot of each plan is a place to join it ...
    min_left : float
        ... at least ``min_left`` (s) before its end (0: the last knot too; joining a plan's
        end tracks a state that is no equilibrium).
    cache : bool
        Read / write the plans in ``cache_dir("library")`` and the designs in
        ``cache_dir("tvlqr")``.
    time_weight : float
        A lookup scores a knot by its distance ``e^T S_k e`` plus ``time_weight`` (1/s)
        times its plan's :func:`time_down` from there (0: the nearest knot; > 0 prefers,
        among near knots, those whose plan loses the least uptime).

    Attributes ``plans`` (list of TVLQRController), ``X`` (M, 4), ``S`` (M, 4, 4) (and its
    factor ``R``, :func:`nearest_knot`) of the M knots where a plan can be joined,
    ``plan_of`` (M,) and ``knot_of`` (M,) (the plan and knot of each), ``time_down`` (M,)
    (s, :func:`time_down` of each) and ``bias`` (M,) (``time_weight * time_down``).
    """

    def __init__(self, supervisor: ReplanSupervisor, starts: ArrayLike, *,
                 mirrored: bool = True, stride: int = 1, min_left: float = 0.0,
                 cache: bool = True, time_weight: float = 0.0) -> None:
        from .swingup import _problem_key, cache_dir, cached_trajectory

        starts = np.atleast_2d(np.asarray(starts, dtype=np.float64))
        if starts.ndim != 2 or starts.shape[1] != 4 or not np.all(np.isfinite(starts)):
            raise OptionError(f"library starts must be finite (n, 4) states, got shape "
                              f"{starts.shape}")
        if int(stride) < 1:
            raise OptionError(f"stride must be a whole number of knots >= 1, got {stride!r}")
        if not (np.isfinite(time_weight) and time_weight >= 0):
            raise OptionError(f"time_weight must be a number >= 0 (1/s), got {time_weight!r}")
        sup = supervisor
        settings = {"horizons": list(sup.horizons), "accept": sup.accept,
                    "options": asdict(sup.options)}
        designs = cache_dir("tvlqr") if cache else None
        self.plans: list[TVLQRController] = []
        for x in starts:
            path = (_plan_path(_problem_key(replace(sup._base, x0=nearest_branch(x))),
                               settings) if cache else None)
            traj = cached_trajectory(path, functools.partial(
                plan_swingup, sup._base, x, sup.horizons, sup.accept, sup.lqr.S, sup.options))
            for nominal in (traj, mirror(traj)) if mirrored else (traj,):
                self.plans.append(TVLQRController(
                    sup.params, nominal, Q=sup.swingup.tvlqr_Q, R=sup.swingup.tvlqr_R,
                    Qf=sup.lqr.S, torque_limit=sup.torque_limit, cache=designs))
        knots = [np.arange(0, p.nominal.n, int(stride)) for p in self.plans]
        if min_left > 0:
            knots = [k[p.nominal.t[k] <= p.nominal.t_end - min_left]
                     for p, k in zip(self.plans, knots)]
        else:
            knots = [np.unique(np.r_[k, p.nominal.n - 1]) for p, k in zip(self.plans, knots)]
        self.X = np.ascontiguousarray(np.concatenate([p.nominal.X[k]
                                                      for p, k in zip(self.plans, knots)]))
        self.S = np.ascontiguousarray(np.concatenate([p.S[k]
                                                      for p, k in zip(self.plans, knots)]))
        # S_k = R_k^T R_k (S_k is positive definite: the Riccati recursion's cost-to-go)
        self.R = np.ascontiguousarray(np.swapaxes(np.linalg.cholesky(self.S), 1, 2))
        self.plan_of = np.concatenate([np.full(k.size, i) for i, k in enumerate(knots)])
        self.knot_of = np.concatenate(knots)
        params = sup.params
        self.time_down = np.concatenate([time_down(p.nominal, params.l1, params.l2)[k]
                                         for p, k in zip(self.plans, knots)])
        self.bias = np.ascontiguousarray(float(time_weight) * self.time_down)

    def nearest(self, x: ArrayLike) -> tuple[int, int, float]:
        """The plan, knot and score of the knot that scores lowest for ``x`` (4,).

        The score is ``e^T S_k e + bias_k`` (:func:`nearest_knot`; with ``time_weight`` 0
        the distance of the nearest knot).
        """
        k, d = nearest_knot(np.asarray(x, dtype=np.float64), self.X, self.R, self.bias)
        return int(self.plan_of[k]), int(self.knot_of[k]), float(d)


class LibrarySupervisor(ReplanSupervisor):
    """:class:`~.replan.ReplanSupervisor` that joins a precomputed plan instead of planning.

    ``starts`` (n, 4): the library's start states (:class:`PlanLibrary`, mirrored);
    ``plan_R``: the plans' iLQR input weight (default the swing-up's ``R``; the plan from the
    hanging rest keeps ``fast-tvlqr``'s); ``time_weight`` (1/s): the lookup's weight on the
    knots' time not "up" (:class:`PlanLibrary`); the other parameters are the supervisor's.
    ``planning_times`` keeps the lookups' times.
    """

    def __init__(self, params: ModelParams, swingup: FastSwingup, dt: float = FAST_TIMING.dt,
                 *, starts: ArrayLike, stride: int = 1, min_left: float = 0.0,
                 cache: bool = True, plan_R: float | None = None, time_weight: float = 0.0,
                 **options: Any) -> None:
        super().__init__(params, swingup, dt, **options)
        if plan_R is not None:
            self._base = replace(swingup, R=float(plan_R)).problem(params, self.dt)
        self.library = PlanLibrary(self, starts, stride=stride, min_left=min_left,
                                   cache=cache, time_weight=float(time_weight))
        self._rest = super()._rest_plan()

    def _rest_plan(self) -> TVLQRController:
        """``fast-tvlqr``'s plan from the hanging rest, built with the library."""
        return self._rest

    def _plan_at(self, t: float, x: np.ndarray) -> tuple[TVLQRController, float]:
        """The nearest knot's plan and the time (s) it would have started to be there now."""
        p, k, _ = self.library.nearest(x)
        plan = self.library.plans[p]
        return plan, t - float(plan.nominal.t[k])


def library_preset(robot: str) -> dict[str, Any]:
    """``library-tvlqr``'s preset settings of ``robot`` (acrobot or pendubot), as read.

    ``presets/library_tvlqr.yml`` over ``presets/replan_tvlqr.yml``.
    """
    return load_preset("replan_tvlqr", robot) | load_preset("library_tvlqr", robot)


def library_settings(params: ModelParams, name: str, given: dict[str, Any]
                     ) -> tuple[dict[str, Any], FloatArray, FastSwingup]:
    """The supervisor's settings, the library's starts (n, 4) and the swing-up problem.

    From ``presets/library_tvlqr.yml`` of the robot over ``presets/replan_tvlqr.yml``'s
    (and ``fast_tvlqr.yml``'s cost and weights); the ``given`` options (``None``: the
    preset's) override. ``name`` is the entry's, for the error on another robot. The
    settings are :class:`LibrarySupervisor`'s keywords (``options``, ``torque_limit`` aside).
    """
    if params.robot not in ("acrobot", "pendubot"):
        raise OptionError(f"{name} is for the acrobot or the pendubot, not {params.robot!r}")
    settings: dict[str, Any] = (library_preset(params.robot)
                                | {k: v for k, v in given.items() if v is not None})
    settings["horizons"] = tuple(float(h) for h in settings["horizons"])
    for key in ("rho", "rho_out", "track_max", "accept", "catch"):
        settings[key] = float(settings[key])
    starts = reset_ends(params, int(settings.pop("grid")), settings.pop("reset_gains"),
                        float(settings.pop("reset_length")), float(settings.pop("reset_limit")),
                        FAST_TIMING.dt)
    speeds = settings.pop("upright_speeds", None)
    if speeds is not None and np.size(speeds):
        starts = np.vstack([starts, upright_starts(speeds)])
    swingup = FastSwingup.from_preset(params.robot, tvlqr_Q=settings.pop("tvlqr_Q", None),
                                      tvlqr_R=settings.pop("tvlqr_R", None),
                                      lqr_Q=settings.pop("lqr_Q", None),
                                      lqr_R=settings.pop("lqr_R", None))
    settings["stride"] = int(settings["stride"])
    settings["min_left"] = float(settings["min_left"])
    settings["time_weight"] = float(settings.get("time_weight", 0.0))
    return settings, starts, swingup


def _factory(params: ModelParams, *, grid: int | None = None, stride: int | None = None,
             min_left: float | None = None, rho: float | None = None,
             rho_out: float | None = None, track_max: float | None = None,
             catch: float | None = None, catch_torque: float | None = None,
             horizons: ArrayLike | None = None, accept: float | None = None,
             tvlqr_Q: ArrayLike | None = None, tvlqr_R: float | None = None,
             upright_speeds: ArrayLike | None = None, time_weight: float | None = None,
             torque_limit: ArrayLike | None = None) -> LibrarySupervisor:
    """Build library-tvlqr for the design model ``params``.

    Settings: ``presets/library_tvlqr.yml`` of its robot over ``presets/replan_tvlqr.yml``'s
    (and ``fast_tvlqr.yml``'s cost and weights); options override.
    """
    given: dict[str, Any] = {"grid": grid, "stride": stride, "min_left": min_left,
                             "rho": rho, "rho_out": rho_out, "track_max": track_max,
                             "catch": catch, "catch_torque": catch_torque,
                             "horizons": horizons, "accept": accept, "tvlqr_Q": tvlqr_Q,
                             "tvlqr_R": tvlqr_R, "upright_speeds": upright_speeds,
                             "time_weight": time_weight}
    settings, starts, swingup = library_settings(params, "library-tvlqr", given)
    return LibrarySupervisor(params, swingup, FAST_TIMING.dt, starts=starts,
                             options=REPLAN_ILQR, torque_limit=torque_limit, **settings)


register_record(ControllerRecord(
    "library-tvlqr", _factory,
    "replan-tvlqr's supervisor joining swing-ups planned ahead (a library), not in the call",
    timing=FAST_TIMING, presets=("library_tvlqr", "replan_tvlqr", "fast_tvlqr"),
    model=TUNED_MODEL))
