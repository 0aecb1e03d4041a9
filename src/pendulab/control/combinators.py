"""Combinators and small controllers (SPEC.md 4.5).

Switching, saturation, compensation, filtering, PID, feed-forward playback and random
exploration.

Wrappers take a controller and return one (``reset()``, ``__call__(t, x) -> (2,)``). Where
all parts have a compiled form (:meth:`Controller.compiled`), the wrapper has one too, so
e.g. ``SwitchingController(PFLController(...), LQRController(...), CostToGoBelow(...))``
runs entirely compiled in :func:`pendulab.sim.simulate`.

Conditions (``condition(t, x) -> bool``) have the same optional ``compiled()`` returning a
:class:`CompiledPolicy` whose ``fn(t, x, data)`` returns a bool.

Nominal trajectories (:class:`Nominal`) are looked up by time: the knot ``i`` with
``t_i <= t < t_{i+1}`` (t clamped to the trajectory), inputs and gains held over the step
(zero-order hold), states interpolated linearly.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numba
import numpy as np
from numba.extending import register_jitable

from .._typing import ArrayLike, ControllerLike, FloatArray, SeedLike
from ..contracts import CompiledPolicy, Controller, as_state, as_torque
from ..dynamics import equations as eq
from ..dynamics import gravity_vector
from ..dynamics.angles import UPRIGHT, state_error, wrap_to_pi
from ..dynamics.kernels import CONDITION_TYPE, POLICY_TYPE
from ..errors import DataFormatError, OptionError, ShapeError
from ..filters.base import OnlineFilter, check_filter
from ..filters.kernels import filter_step
from ..filters.online import LinearFilter
from ..io.csv import check_time
from ..params import ModelParams
from ..params.yaml_format import parse_yaml
from .firstclass import bind_parts

#: A switching condition: time (s) and state (4,) to whether it holds.
_ConditionLike = Callable[[float, FloatArray], object]
#: A compiled policy's function: ``fn(t, x_tuple, data) -> (u1, u2)``.
_Policy = Callable[..., tuple[float, float]]

__all__ = [
    "Nominal", "load_preset", "preset_models", "call_policy",
    "SwitchingController", "CostToGoBelow", "StateInBox", "AfterTime",
    "Saturated", "FrictionCompensated", "GravityCompensation", "Filtered",
    "PointPID", "TrajectoryPID", "FeedForward", "RandomExploration",
]


# --- helpers ------------------------------------------------------------------------------
def call_policy(fn: _Policy, t: float, x: ArrayLike,
                data: np.ndarray) -> FloatArray:
    """Evaluate a compiled policy ``fn(t, x_tuple, data) -> (u1, u2)`` from Python: (2,)."""
    x = as_state(x)
    u = fn(float(t), (x[0], x[1], x[2], x[3]), data)
    return np.array((u[0], u[1]))


def _pair(value: ArrayLike, name: str) -> np.ndarray:
    """A per-joint quantity as a float array (2,) (a scalar applies to both joints)."""
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (2,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=np.float64)
    if arr.shape != (2,):
        raise ShapeError(f"{name} must be a scalar or have shape (2,), got {arr.shape}")
    return arr.copy()


def _robot_preset(file: str, robot: str) -> dict[str, Any]:
    """The entry of ``robot`` in ``presets/<file>.yml`` (a copy, ``models`` included)."""
    path = resources.files("pendulab.control") / "presets" / f"{file}.yml"
    try:
        data = parse_yaml(path.read_bytes(), f"preset file {file}.yml")
    except OSError as exc:
        raise DataFormatError(f"cannot read preset file {file}.yml: {exc}") from None
    if robot not in data:
        raise OptionError(f"no {file} preset for robot {robot!r}; available: "
                          f"{', '.join(sorted(data))}")
    return dict(data[robot])


def preset_models(file: str, robot: str) -> tuple[str, ...]:
    """The per-model keys of ``robot`` in ``presets/<file>.yml`` (e.g. ``M1/collocated``)."""
    return tuple(_robot_preset(file, robot).get("models", {}) or {})


def load_preset(file: str, robot: str, model: str | None = None) -> dict[str, Any]:
    """Read the shipped preset ``presets/<file>.yml`` for ``robot`` (and ``model``, e.g. M1).

    The file maps robot names to settings; a robot's ``models`` mapping holds per-model
    settings, merged over the robot's own. Raises :class:`OptionError` for unknown names.
    """
    entry = _robot_preset(file, robot)
    models = entry.pop("models", {}) or {}
    if model is not None:
        if model not in models:
            raise OptionError(f"no {file} preset for the {robot} on model {model!r}; "
                              f"available: {', '.join(sorted(models))}")
        entry.update(models[model])
    return entry


# --- nominal trajectories -----------------------------------------------------------------
#: Relative tolerance on equal time steps (community files print about 6 digits).
_UNIFORM_RTOL = 1e-3


@dataclass(frozen=True)
class Nominal:
    """A nominal trajectory on a uniform time grid, for lookups by time.

    ``t`` (n,) s, ``X`` (n, 4) states, ``U`` (n, 2) N m; ``U[i]`` acts on ``[t_i, t_i+1)``.
    Build it with :meth:`of` from a :class:`pendulab.trajopt.Trajectory` (any object with
    ``t``, ``X``, ``U``) or from arrays (``U`` may have n - 1 rows: the last is repeated).
    """

    t: np.ndarray
    X: np.ndarray
    U: np.ndarray

    @classmethod
    def of(cls, trajectory: Any, X: ArrayLike | None = None,
           U: ArrayLike | None = None) -> Nominal:
        """``Nominal.of(traj)`` or ``Nominal.of(t, X, U)``; ``U=None`` means zero input.

        ``traj`` is any object with ``t``, ``X``, ``U`` (duck-typed, hence ``Any``); ``t``
        (n,) s, ``X`` (n, 4), ``U`` (n, 2) or (n - 1, 2) N m.
        """
        if X is None and hasattr(trajectory, "X"):
            t, X, U = trajectory.t, trajectory.X, trajectory.U if U is None else U
        else:
            t = trajectory
        t = np.array(t, dtype=np.float64).reshape(-1)
        check_time(t, "nominal trajectory", uniform=True, rtol=_UNIFORM_RTOL)
        n = t.size
        X = np.array(X, dtype=np.float64)
        if X.shape != (n, 4):
            raise ShapeError(f"nominal states X must have shape ({n}, 4) for {n} times, "
                             f"got {X.shape}")
        U = np.zeros((n, 2)) if U is None else np.array(U, dtype=np.float64)
        if U.shape == (n - 1, 2):
            U = np.vstack([U, U[-1:]])
        if U.shape != (n, 2):
            raise ShapeError(f"nominal inputs U must have shape ({n}, 2) or ({n - 1}, 2), "
                             f"got {U.shape}")
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(U))):
            raise DataFormatError("nominal trajectory contains non-finite values")
        return cls(t, X, U)

    @property
    def n(self) -> int:
        """Number of knots."""
        return self.t.size

    @property
    def dt(self) -> float:
        """Time step (s)."""
        return float((self.t[-1] - self.t[0]) / (self.n - 1))

    @property
    def t_end(self) -> float:
        """Time of the last knot (s)."""
        return float(self.t[-1])

    def header(self) -> np.ndarray:
        """``[n, t0, dt]``: the lookup data for :func:`knot` in compiled code."""
        return np.array([self.n, self.t[0], self.dt])

    def index(self, t: float) -> int:
        """Knot index of time ``t`` (clamped)."""
        return knot(self.header(), t)[0]

    def state(self, t: float) -> np.ndarray:
        """Nominal state at ``t`` (linear interpolation, clamped), (4,)."""
        i, frac = knot(self.header(), t)
        j = min(i + 1, self.n - 1)
        return self.X[i] + frac * (self.X[j] - self.X[i])

    def input(self, t: float) -> np.ndarray:
        """Nominal input at ``t`` (held over the step, clamped), (2,)."""
        return self.U[self.index(t)].copy()


@register_jitable
def knot(header, t):
    """``(i, frac)``: knot index and fraction of ``t`` in ``[t_i, t_i+1)`` (clamped).

    ``header = [n, t0, dt]``; ``frac`` is 0 before the start and after the end.
    """
    n = int(header[0])
    s = (t - header[1]) / header[2]
    i = int(np.floor(s + 1e-9))
    if i < 0:
        return 0, 0.0
    if i >= n - 1:
        return n - 1, 0.0
    return i, max(s - i, 0.0)


# --- switching ----------------------------------------------------------------------------
def _check_part(part: Any, name: str) -> Any:
    if not callable(part):
        raise OptionError(f"{name} must be a controller (callable with reset()), "
                          f"got {type(part).__name__}")
    return part


class SwitchingController(Controller):
    """Use ``primary`` until ``condition(t, x)`` holds, then ``fallback``.

    With ``latch=True`` the switch is permanent until :meth:`reset` (the usual handover to
    a stabilising LQR); otherwise the condition is checked at every call. ``switch_time``
    (s) is the time of the first switch (``None`` before); it is also recorded from a
    compiled run. Compiled when ``primary``, ``fallback`` and ``condition`` all are.
    """

    def __init__(self, primary: ControllerLike, fallback: ControllerLike,
                 condition: _ConditionLike, latch: bool = True) -> None:
        self.primary = _check_part(primary, "primary")
        self.fallback = _check_part(fallback, "fallback")
        self.condition = _check_part(condition, "condition")
        self.latch = bool(latch)
        robots = {getattr(c, "robot", None) for c in (primary, fallback)} - {None}
        self.robot = robots.pop() if len(robots) == 1 else None
        self.reset()

    def reset(self) -> None:
        """Back to the primary; reset the parts."""
        self._switched = False
        self._switch_time: float | None = None
        self._data: np.ndarray | None = None
        for part in (self.primary, self.fallback, self.condition):
            if hasattr(part, "reset"):
                part.reset()

    @property
    def switch_time(self) -> float | None:
        """Time (s) of the first switch to the fallback, or ``None``."""
        if self._data is not None and self._data[_SW_TIME] >= 0.0:
            return float(self._data[_SW_TIME])
        return self._switch_time

    @property
    def active(self) -> str:
        """``"primary"`` or ``"fallback"`` (Python loop only)."""
        return "fallback" if self._switched else "primary"

    def __call__(self, t: float, x: FloatArray) -> FloatArray:
        """The active part's torques (2,) (N m) at ``t`` (s) in the state ``x`` (4,)."""
        if not (self.latch and self._switched):
            self._switched = bool(self.condition(t, x))
            if self._switched and self._switch_time is None:
                self._switch_time = float(t)
        part = self.fallback if self._switched else self.primary
        return as_torque(part(t, x), type(part).__name__)

    def compiled(self) -> CompiledPolicy | None:
        """The compiled switch, or ``None`` unless the three parts are compiled."""
        first, second, cond = (getattr(p, "compiled", lambda: None)() for p in
                               (self.primary, self.fallback, self.condition))
        if first is None or second is None or cond is None:
            return None
        head = np.array([float(self.latch), 0.0, -1.0, first.data.size, second.data.size])
        self._data = np.concatenate([head] + [p.data for p in (first, second, cond)])
        return CompiledPolicy(_switch_fn(first.fn, second.fn, cond.fn), self._data)


# layout of the switching data header
_SW_LATCH, _SW_ON, _SW_TIME, _SW_NP, _SW_NF = range(5)
_SW_HEAD = 5


@register_jitable
def _switch(t, x, data, primary, fallback, condition):
    """The switching policy over the compiled ``primary``, ``fallback`` and ``condition``."""
    a = _SW_HEAD
    b = a + int(data[_SW_NP])
    c = b + int(data[_SW_NF])
    if not (data[_SW_LATCH] > 0.5 and data[_SW_ON] > 0.5):
        on = condition(t, x, data[c:])
        data[_SW_ON] = 1.0 if on else 0.0
        if on and data[_SW_TIME] < 0.0:
            data[_SW_TIME] = t
    if data[_SW_ON] > 0.5:
        return fallback(t, x, data[b:c])
    return primary(t, x, data[a:b])


def _switch_fn(primary: _Policy, fallback: _Policy,
               condition: Callable[..., bool]) -> _Policy:
    """Compiled switching policy over three compiled functions.

    :func:`_switch` bound to the parts (:func:`~.firstclass.bind_parts`): compiled once over
    first-class functions and cached on disk, the process compiling only the binding.
    """
    return bind_parts(_switch, (primary, fallback, condition),
                      (POLICY_TYPE, POLICY_TYPE, CONDITION_TYPE))


class _Condition:
    """Base of switching conditions: ``condition(t, x) -> bool`` through a compiled kernel."""

    # the kernel fn(t, x_tuple, data) -> bool, each subclass's (a staticmethod); Any: its
    # CompiledPolicy's fn is typed for policies, (u1, u2)
    fn: Callable[..., Any]
    data: np.ndarray

    def reset(self) -> None:
        """Conditions are stateless."""

    def __call__(self, t: float, x: ArrayLike) -> bool:
        """Whether the condition holds at ``t`` (s) in the state ``x`` (4,)."""
        x = as_state(x)
        return bool(self.fn(float(t), (x[0], x[1], x[2], x[3]), self.data))

    def compiled(self) -> CompiledPolicy:
        """The compiled kernel with this condition's data (the ``fn`` returns a bool)."""
        return CompiledPolicy(self.fn, self.data.copy())


@numba.njit(cache=True)
def _ctg_below(t, x, data):
    """``e^T S e < cut``; data = [S (16, row-major), goal (4), cut]."""
    e0 = wrap_to_pi(x[0] - data[16])
    e1 = wrap_to_pi(x[1] - data[17])
    e = (e0, e1, x[2] - data[18], x[3] - data[19])
    v = 0.0
    for i in range(4):
        for j in range(4):
            v += e[i] * data[4 * i + j] * e[j]
    return v < data[20]


class CostToGoBelow(_Condition):
    """``V(x) = e^T S e < cut`` for an LQR (anything with ``S`` (4, 4) and ``goal`` (4,))."""

    fn = staticmethod(_ctg_below)

    def __init__(self, lqr: object, cut: float) -> None:
        S = np.asarray(getattr(lqr, "S", None), dtype=np.float64)
        if S.shape != (4, 4):
            raise OptionError(f"CostToGoBelow needs an LQR with S of shape (4, 4), got {S.shape}")
        if not np.isfinite(cut) or cut <= 0:
            raise OptionError(f"cut must be a positive number, got {cut}")
        self.S, self.goal, self.cut = S, as_state(getattr(lqr, "goal", UPRIGHT), "goal"), cut
        self.data = np.concatenate([S.reshape(-1), self.goal, [cut]])


@numba.njit(cache=True)
def _in_box(t, x, data):
    """``|wrap(x - goal)| < box`` elementwise; data = [goal (4), box (4)]."""
    for j in range(4):
        e = x[j] - data[j]
        if j < 2:
            e = wrap_to_pi(e)
        if not abs(e) < data[4 + j]:
            return False
    return True


class StateInBox(_Condition):
    """``|wrapped x - goal| < box`` elementwise (default box [0.25, 0.25, 1.5, 1.5])."""

    fn = staticmethod(_in_box)

    def __init__(self, goal: ArrayLike = UPRIGHT,
                 box: ArrayLike = (0.25, 0.25, 1.5, 1.5)) -> None:
        self.goal, self.box = as_state(goal, "goal"), as_state(box, "box")
        if np.any(self.box <= 0):
            raise OptionError(f"box must be positive, got {self.box}")
        self.data = np.concatenate([self.goal, self.box])


@numba.njit(cache=True)
def _after(t, x, data):
    return t >= data[0]


class AfterTime(_Condition):
    """``t >= t_switch`` (s): e.g. hand over at the end of a nominal trajectory."""

    fn = staticmethod(_after)

    def __init__(self, t_switch: float) -> None:
        self.t_switch = float(t_switch)
        self.data = np.array([self.t_switch])


# --- saturation and compensation ----------------------------------------------------------
class Saturated(Controller):
    """``clip(controller(t, x), -limit, limit)``; ``limit`` (N m) scalar or (2,)."""

    def __init__(self, controller: ControllerLike, limit: ArrayLike) -> None:
        self.controller = _check_part(controller, "controller")
        self.limit = _pair(limit, "limit")
        if np.any(self.limit < 0):
            raise OptionError(f"limit must be non-negative, got {self.limit}")
        self.robot = getattr(controller, "robot", None)

    def reset(self) -> None:
        """Reset the wrapped controller."""
        if hasattr(self.controller, "reset"):
            self.controller.reset()

    def __call__(self, t: float, x: FloatArray) -> FloatArray:
        """The wrapped controller's torques (2,) (N m), clipped to ``limit``."""
        u = as_torque(self.controller(t, x), type(self.controller).__name__)
        return np.clip(u, -self.limit, self.limit)

    def compiled(self) -> CompiledPolicy | None:
        """The compiled clip of the compiled controller, or ``None`` without one."""
        inner = getattr(self.controller, "compiled", lambda: None)()
        if inner is None:
            return None
        return CompiledPolicy(_saturated_fn(inner.fn), np.concatenate([self.limit, inner.data]))


@functools.cache
def _saturated_fn(inner: _Policy) -> _Policy:
    @numba.njit
    def saturated(t, x, data):
        u1, u2 = inner(t, x, data[2:])
        return min(max(u1, -data[0]), data[0]), min(max(u2, -data[1]), data[1])

    return saturated


class FrictionCompensated(Controller):
    """Adds ``u_fc = b dq + cf atan(100 dq)`` of the model ``params`` on chosen joints.

    ``joints``: indices (0 shoulder, 1 elbow) to compensate. On a joint that ``params``
    declares passive, the compensation is clipped to ``passive_limit`` (N m; the passive
    motor may only overcome its own friction). ``controller=None`` compensates alone.
    """

    def __init__(self, controller: ControllerLike | None, params: ModelParams,
                 joints: Sequence[int] = (0, 1), passive_limit: float = 0.5) -> None:
        self.controller = None if controller is None else _check_part(controller, "controller")
        self.params = params
        self.pv = params.as_array()
        self.mask = np.zeros(2)
        for j in joints:
            if j not in (0, 1):
                raise OptionError(f"joints must be 0 (shoulder) and/or 1 (elbow), got {j}")
            self.mask[j] = 1.0
        active = params.selection > 0
        self.limit = np.where(active, np.inf, float(passive_limit))
        self.robot = getattr(controller, "robot", None) or params.robot

    def reset(self) -> None:
        """Reset the wrapped controller, if any."""
        if self.controller is not None and hasattr(self.controller, "reset"):
            self.controller.reset()

    def compensation(self, x: ArrayLike) -> np.ndarray:
        """The compensation torque (2,) (N m) at state ``x`` (4,)."""
        x = as_state(x)
        f = np.array(eq.friction(self.pv, x[2], x[3])) * self.mask
        return np.clip(f, -self.limit, self.limit)

    def __call__(self, t: float, x: FloatArray) -> FloatArray:
        """The controller's torques (2,) (N m; zero without one) plus the compensation."""
        u = np.zeros(2) if self.controller is None else \
            as_torque(self.controller(t, x), type(self.controller).__name__)
        return u + self.compensation(x)


class GravityCompensation(Controller):
    """Adds ``-G(q)`` of the model ``params`` on its active joints.

    It holds a fully actuated pendulum at rest anywhere; ``controller=None`` compensates
    alone.
    """

    def __init__(self, params: ModelParams, controller: ControllerLike | None = None) -> None:
        self.params = params
        self.controller = None if controller is None else _check_part(controller, "controller")
        self.robot = params.robot

    def reset(self) -> None:
        """Reset the wrapped controller, if any."""
        if self.controller is not None and hasattr(self.controller, "reset"):
            self.controller.reset()

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The controller's torques (2,) (N m; zero without one) minus ``G(q)`` (active joints)."""
        x = as_state(x)
        u = np.zeros(2) if self.controller is None else \
            as_torque(self.controller(t, x), type(self.controller).__name__)
        return u - gravity_vector(self.params, x[:2]) * self.params.selection


# --- state estimation ---------------------------------------------------------------------
class Filtered(Controller):
    """``controller(t, x_est)`` with ``x_est = filter(x_meas, u_prev)`` of an online filter.

    The filter is one of :mod:`pendulab.filters`: the filter stage of the simulation
    (SPEC.md 3) for loops without one, such as the rig's (``pendulab rig run --filter``).

    The filter starts in its steady state at the first measurement of a run (as the
    simulation's starts at ``x0``), or, with a condition ``start(t, x) -> bool``, at the
    first measurement where it holds (the controller sees the readings until then), and
    stays on; ``u_prev`` (2,) is the controller's previous torque (N m; zero at the first
    call), the torque the plant receives unless the rig clips it at its safety limit.
    :attr:`estimate` holds the last estimate (4,) (``None`` before the filter starts, and
    in a compiled run), :attr:`switch_time` when it started (s). Compiled when the
    controller is, the filter affine (a :class:`~pendulab.filters.online.LinearFilter`) and
    the start condition, if any, is compiled (:class:`AfterTime`, ...).
    """

    def __init__(self, controller: ControllerLike, filter: OnlineFilter,
                 start: _ConditionLike | None = None) -> None:
        self.controller = _check_part(controller, "controller")
        self.filter = check_filter(filter)
        self.start = start
        self.robot = getattr(controller, "robot", None)
        self.reset()

    def reset(self) -> None:
        """Reset the controller; the filter starts again at the next start."""
        if hasattr(self.controller, "reset"):
            self.controller.reset()
        self._u_prev = np.zeros(2)
        self.estimate: np.ndarray | None = None
        self._switch_time: float | None = None
        self._data: np.ndarray | None = None

    @property
    def switch_time(self) -> float | None:
        """Time (s) the filter started (also from a compiled run), or ``None``."""
        if self._data is not None and self._data[_FI_ON] > 0.5:
            return float(self._data[_FI_TIME])
        return self._switch_time

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The controller's torques (2,) (N m) on the estimate (once started) of ``x`` (4,)."""
        x = as_state(x)
        if self._switch_time is None and (self.start is None or self.start(t, x)):
            self.filter.reset(x)
            self._switch_time = float(t)
        if self._switch_time is not None:
            self.estimate = self.filter(x, self._u_prev)
            x = self.estimate.copy()
        u = as_torque(self.controller(t, x), type(self.controller).__name__)
        self._u_prev = u
        return u

    def compiled(self) -> CompiledPolicy | None:
        """The compiled filter stage and controller, or ``None`` (see the class)."""
        inner = getattr(self.controller, "compiled", lambda: None)()
        start = AfterTime(-np.inf) if self.start is None else self.start
        cond = getattr(start, "compiled", lambda: None)()
        if inner is None or not isinstance(self.filter, LinearFilter) or cond is None:
            return None
        m = self.filter.matrices()
        nz = m.nz
        z0 = np.asarray(self.filter.initial_state(np.zeros(4)), dtype=np.float64)
        init = np.column_stack([np.asarray(self.filter.initial_state(e), dtype=np.float64) - z0
                                for e in np.eye(4)]) if nz else np.zeros((0, 4))
        body = [m.A, m.B, m.C, m.D, m.e_z, m.e_y, m.center, init, z0, np.zeros(2 * nz)]
        head = np.array([0.0, -1.0, nz, cond.data.size, inner.data.size, 0.0, 0.0])
        self._data = np.concatenate([head] + [np.ravel(np.asarray(b, dtype=np.float64))
                                              for b in body] + [cond.data, inner.data])
        if isinstance(self.controller, (SwitchingController, Filtered)):
            # its switch time is read from its data: point it at the part the run updates
            self.controller._data = self._data[self._data.size - inner.data.size:]
        return CompiledPolicy(_filtered_fn(inner.fn, cond.fn), self._data)

    def describe(self) -> dict[str, Any]:
        """The filter and the wrapped controller (for run metadata)."""
        inner = getattr(self.controller, "describe", None)
        return {"filter": getattr(self.filter, "name", type(self.filter).__name__),
                "controller": type(self.controller).__qualname__,
                **({"details": inner()} if callable(inner) else {})}


# layout of the compiled filter's data: started, start time, nz, sizes of the condition's
# and the controller's data, the previous torque (2); then A, B, C, D, e_z, e_y, centre, the
# initial state's map x -> init x + z0, the state z and its work area (2 nz), the parts' data
_FI_ON, _FI_TIME, _FI_NZ, _FI_NC, _FI_NI, _FI_U = 0, 1, 2, 3, 4, 5
_FI_HEAD = 7


@functools.cache
def _filtered_fn(inner: _Policy, condition: Callable[..., bool]) -> _Policy:
    """Compiled :class:`Filtered` over a compiled controller and start condition."""

    @numba.njit
    def filtered(t, x, data):
        nz = int(data[_FI_NZ])
        a = _FI_HEAD
        A = data[a:a + nz * nz].reshape((nz, nz))
        a += nz * nz
        B = data[a:a + 6 * nz].reshape((nz, 6))
        a += 6 * nz
        C = data[a:a + 4 * nz].reshape((4, nz))
        a += 4 * nz
        D = data[a:a + 24].reshape((4, 6))
        a += 24
        e_z = data[a:a + nz]
        e_y = data[a + nz:a + nz + 4]
        center = data[a + nz + 4:a + nz + 8]
        a += nz + 8
        init = data[a:a + 4 * nz].reshape((nz, 4))
        z0 = data[a + 4 * nz:a + 5 * nz]
        a += 5 * nz
        z = data[a:a + 2 * nz]
        c = a + 2 * nz
        b = c + int(data[_FI_NC])
        if data[_FI_ON] < 0.5 and condition(t, x, data[c:b]):
            data[_FI_ON] = 1.0
            data[_FI_TIME] = t
            for i in range(nz):
                acc = z0[i]
                for j in range(4):
                    acc += init[i, j] * x[j]
                z[i] = acc
        y = x
        if data[_FI_ON] > 0.5:
            xm = np.empty((1, 4))
            xe = np.empty((1, 4))
            for j in range(4):
                xm[0, j] = x[j]
            filter_step(0, A, B, C, D, e_z, e_y, center, z, xm, data[_FI_U:_FI_U + 2], xe)
            y = (xe[0, 0], xe[0, 1], xe[0, 2], xe[0, 3])
        u1, u2 = inner(t, y, data[b:])
        data[_FI_U] = u1
        data[_FI_U + 1] = u2
        return u1, u2

    return filtered


# --- PID ----------------------------------------------------------------------------------
class _PID(Controller):
    """``u = u_ff - kp e - kd de - ki int(e) dt`` per joint, e = wrapped position error."""

    def __init__(self, kp: ArrayLike, kd: ArrayLike, ki: ArrayLike = 0.0,
                 torque_limit: ArrayLike | None = None) -> None:
        self.kp, self.kd, self.ki = _pair(kp, "kp"), _pair(kd, "kd"), _pair(ki, "ki")
        self.torque_limit = None if torque_limit is None else _pair(torque_limit, "torque_limit")
        self.reset()

    def reset(self) -> None:
        """Clear the integral."""
        self._integral = np.zeros(2)
        self._t_last: float | None = None

    def _reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The PID torques (2,) (N m) at ``t`` (s) in the state ``x`` (4,)."""
        x_ref, u_ff = self._reference(t)
        e = state_error(as_state(x), x_ref)
        if self._t_last is not None and t > self._t_last:
            self._integral += e[:2] * (t - self._t_last)
        self._t_last = float(t)
        u = u_ff - self.kp * e[:2] - self.kd * e[2:] - self.ki * self._integral
        if self.torque_limit is not None:
            u = np.clip(u, -self.torque_limit, self.torque_limit)
        return u


class PointPID(_PID):
    """PID to a fixed state ``goal`` (4,).

    Gains per joint (scalar or (2,)), N m per rad, N m s / rad, N m / (rad s). Optional
    ``torque_limit`` (N m).
    """

    def __init__(self, goal: ArrayLike, kp: ArrayLike, kd: ArrayLike, ki: ArrayLike = 0.0,
                 torque_limit: ArrayLike | None = None) -> None:
        self.goal = as_state(goal, "goal")
        super().__init__(kp, kd, ki, torque_limit)

    def _reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.goal, np.zeros(2)


class TrajectoryPID(_PID):
    """PD (plus optional I) tracking with feed-forward along a trajectory.

    ``TrajectoryPID(t, X, U_ff, kp, kd, ki=0)`` with ``t`` (n,), ``X`` (n, 4), ``U_ff``
    (n, 2) or (n-1, 2) or None, or ``TrajectoryPID(traj, kp=..., kd=...)`` with a
    :class:`pendulab.trajopt.Trajectory`. Time is clamped to the trajectory.
    """

    def __init__(self, t: Any, X: ArrayLike | None = None, U_ff: ArrayLike | None = None,
                 kp: ArrayLike = 0.0, kd: ArrayLike = 0.0, ki: ArrayLike = 0.0,
                 torque_limit: ArrayLike | None = None) -> None:
        self.nominal = Nominal.of(t, X, U_ff)
        super().__init__(kp, kd, ki, torque_limit)

    def _reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.nominal.state(t), self.nominal.input(t)


class FeedForward(Controller):
    """Open-loop playback of ``U`` (n, 2) at times ``t`` (n,), or of a trajectory's ``U``.

    Each input is held over its step, the last one after the end.
    """

    def __init__(self, t: Any, U: ArrayLike | None = None) -> None:
        if U is None and hasattr(t, "U"):
            self.nominal = Nominal.of(t)
        else:
            U = np.asarray(U, dtype=np.float64)
            times = np.asarray(t, dtype=np.float64).reshape(-1)
            self.nominal = Nominal.of(times, np.zeros((times.size, 4)), U)

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The input (2,) (N m) at ``t`` (s), whatever ``x``."""
        return self.nominal.input(t)


# --- exploration --------------------------------------------------------------------------
class RandomExploration(Controller):
    """Smooth, seeded random torques for data collection.

    Per joint, ``u(t) = amplitude * sum_i a_i sin(2 pi f_i t + phi_i) / sum_i |a_i|`` with
    ``n_components`` frequencies uniform in ``[0.1, max_frequency]`` Hz, weights ``a_i`` and
    phases from ``seed``; minus ``damping * dq`` (N m s / rad) to bound the speed; clipped to
    ``amplitude``. A pure function of ``t`` and ``x``: the same seed gives the same torques.
    """

    def __init__(self, amplitude: ArrayLike = 1.0, max_frequency: float = 2.0,
                 n_components: int = 8, damping: ArrayLike = 0.0, seed: SeedLike = None) -> None:
        self.amplitude = _pair(amplitude, "amplitude")
        self.damping = _pair(damping, "damping")
        if max_frequency <= 0.1 or n_components < 1:
            raise OptionError("need max_frequency > 0.1 Hz and n_components >= 1, got "
                              f"{max_frequency} Hz and {n_components}")
        rng = np.random.default_rng(seed)
        self.seed = seed
        self.freq = rng.uniform(0.1, max_frequency, (2, n_components))
        self.phase = rng.uniform(0.0, 2.0 * np.pi, (2, n_components))
        weights = rng.normal(0.0, 1.0, (2, n_components))
        self.weights = weights / np.sum(np.abs(weights), axis=1, keepdims=True)

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The random torques (2,) (N m) at ``t`` (s), damped by the velocities of ``x`` (4,)."""
        x = as_state(x)
        s = np.sum(self.weights * np.sin(2.0 * np.pi * self.freq * t + self.phase), axis=1)
        u = self.amplitude * s - self.damping * x[2:]
        return np.clip(u, -self.amplitude, self.amplitude)
