"""``simulate()``: one closed-loop run with the step pipeline of SPEC.md 3."""

from __future__ import annotations

import time as _time
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ..contracts import as_state, as_torque, check_fits_plant
from ..dynamics.compensation import NO_COMPENSATION, FrictionCompensation
from ..dynamics.integrators import method_id
from ..errors import OptionError, PendulabError
from ..filters import LinearFilter, NoFilter, OnlineFilter, check_filter, is_affine
from ..limits import MAX_SAMPLES, check_size
from ..params import ModelParams
from .effects import SimEffects
from .pipeline import actuate_and_advance, run_compiled, sense_and_filter
from .result import SimResult

if TYPE_CHECKING:
    from .._typing import ArrayLike, ControllerLike, SeedLike

__all__ = ["simulate", "SimulationError", "make_rng", "whole_steps", "plant_step",
           "MAX_PLANT_DT"]

#: Longest plant step (s) of :func:`plant_step`: RK4's stability bound there, 2.78 / dt =
#: 1390 1/s, is above the steepest dynamics of the shipped models, the Coulomb term
#: ``cf atan(100 dq)`` at rest (``100 cf`` over the joint's effective inertia: 600 to
#: 850 1/s on design_C.1), which a 5 ms step (bound 556 1/s) integrates unstably.
MAX_PLANT_DT = 0.002


class SimulationError(PendulabError, RuntimeError):
    """The run failed (controller error, divergence); ``partial`` holds the run up to there."""

    def __init__(self, message: str, partial: SimResult | None = None) -> None:
        super().__init__(message)
        self.partial = partial


def make_rng(seed: SeedLike | np.random.Generator) -> np.random.Generator:
    """A Generator from an int, a SeedSequence, a Generator (used as is) or None."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def whole_steps(duration: float, dt: float, what: str) -> int:
    """``duration / dt`` as a whole number, or raise :class:`OptionError`."""
    n = duration / dt
    k = int(round(n))
    if abs(n - k) > 1e-6 * max(1.0, n):
        raise OptionError(f"{what} ({duration:g} s) must be a whole multiple of dt ({dt:g} s)")
    return k


def plant_step(control_dt: float, max_dt: float = MAX_PLANT_DT) -> float:
    """The plant step for a control period: ``control_dt`` in the fewest whole sub-steps.

    Parameters
    ----------
    control_dt : float
        The controller's period (s), positive.
    max_dt : float
        The longest plant step (s), default :data:`MAX_PLANT_DT`.

    Returns
    -------
    float
        ``control_dt / n`` (s) for the smallest whole ``n`` with a step of at most
        ``max_dt``: ``control_dt`` itself when it is short enough (2 ms: 2 ms; 5 ms: three
        steps of 1.667 ms). :func:`simulate` with ``dt`` this and ``control_dt`` holds the
        controller's torque over its period (zero-order hold).
    """
    n = max(1, int(np.ceil(control_dt / max_dt - 1e-9)))
    return control_dt / n


def _check_options(t_final: float, dt: float, control_dt: float | None) -> tuple[int, int]:
    for name, value in (("t_final", t_final), ("dt", dt)):
        if not np.isfinite(value) or value <= 0:
            raise OptionError(f"{name} must be a positive number of seconds, got {value}")
    check_size(t_final / dt, MAX_SAMPLES, "steps", f"t_final {t_final:g} s at dt {dt:g} s")
    n_steps = whole_steps(t_final, dt, "t_final")
    if control_dt is None:
        return n_steps, 1
    if not np.isfinite(control_dt) or control_dt <= 0:
        raise OptionError(f"control_dt must be positive, got {control_dt}")
    # a period beyond the run is one control at the start (and fits the compiled loop's ints)
    return n_steps, max(1, min(whole_steps(control_dt, dt, "the control period"), n_steps + 1))


def simulate(params: ModelParams, controller: ControllerLike,
             x0: ArrayLike, t_final: float, dt: float, *,
             integrator: str = "rk4", control_dt: float | None = None,
             effects: SimEffects | None = None, filter: OnlineFilter | None = None,
             seed: SeedLike | np.random.Generator = None, compiled: bool | None = None,
             t0: float = 0.0, reset_controller: bool = True,
             friction_comp: FrictionCompensation = NO_COMPENSATION,
             **effect_options: Any) -> SimResult:
    """Simulate the closed loop of ``controller`` on the plant ``params``.

    Parameters
    ----------
    params : ModelParams
        The plant (its actuation selects the driven joints, its limits clip torques).
    controller : callable
        ``controller(t, x) -> u`` (2,) (N m), with an optional ``reset()``; one with a
        compiled form (:meth:`Controller.compiled`) runs entirely compiled unless
        ``compiled=False``.
    x0 : array_like, shape (4,)
        Initial state (rad, rad/s).
    t_final, dt : float
        Run length and integration step (s).
    integrator : str
        ``rk4`` (default), ``euler`` or ``midpoint``.
    control_dt : float, optional
        Control period (s), a whole multiple of ``dt`` (default ``dt``).
    effects : SimEffects, optional
        The realistic effects, or its fields as keyword options ``**effect_options``
        (``meas_noise=[0, 0, 0.05, 0.05]``, ``delay=0.01``, ...).
    filter : OnlineFilter, optional
        Online filter between measurement and controller: an affine one (``matrices()``)
        runs in the compiled stage, any other (``reset(x0)`` + ``f(x_meas, u_prev) ->
        x_est``, e.g. the UKF) in the Python loop's filter stage.
    seed : int, SeedSequence, Generator or None
        Seed of all noise; the same seed gives the same run.
    compiled : bool, optional
        True requires the compiled loop, False forbids it, None uses it when possible.
    t0 : float
        Start time (s).
    reset_controller : bool
        Call ``controller.reset()`` first (default); False continues a controller across
        chained runs.
    friction_comp : FrictionCompensation
        The motors' friction compensation (default none), at the estimated velocity of
        each control step, added to the controller's torque; recorded in
        :attr:`SimResult.u_fric` (``tau_fric``) when enabled.

    Returns
    -------
    SimResult
        The run, ``round(t_final / dt) + 1`` samples.

    Raises
    ------
    OptionError
        If an option is invalid (or ``compiled=True`` cannot be honoured).
    SimulationError
        With ``.partial``, when the controller or the filter raises, the controller
        returns a non-finite torque, or the state diverges.
    """
    if effects is None:
        effects = SimEffects.from_options(**effect_options)
    elif effect_options:
        raise OptionError("pass either effects= or effect keyword options, not both")
    if not isinstance(params, ModelParams):
        raise OptionError(f"params must be a ModelParams, got {type(params).__name__}")
    check_fits_plant(controller, params)
    x0 = as_state(x0, "x0")
    if not np.all(np.isfinite(x0)):
        raise OptionError(f"x0 must be finite, got {x0}")
    n_steps, n_ctrl = _check_options(t_final, dt, control_dt)
    method = method_id(integrator)
    if not isinstance(friction_comp, FrictionCompensation):
        raise OptionError(f"friction_comp must be a FrictionCompensation, got "
                          f"{type(friction_comp).__name__}")
    comp = friction_comp.vector() if friction_comp.enabled else np.zeros(0)
    filt = check_filter(filter) if filter is not None else NoFilter()
    filter_name = getattr(filt, "name", type(filt).__name__)
    py_filter = not is_affine(filt)  # the Python filter stage: the compiled one passes through
    # an affine filter has matrices() and initial_state(), as LinearFilter
    stage = NoFilter() if py_filter else cast(LinearFilter, filt)
    fm = stage.matrices()

    rng = make_rng(seed)
    r_meas, r_tau, r_proc = rng.spawn(3)
    rows = n_steps + 1
    meas = (r_meas.normal(0.0, 1.0, (rows, 4)) * effects.meas_noise
            if np.any(effects.meas_noise) else np.zeros((0, 4)))
    tau_noise = (r_tau.normal(0.0, 1.0, (rows, 2)) * effects.torque_noise
                 if np.any(effects.torque_noise) else np.zeros((0, 2)))
    proc = (r_proc.normal(0.0, 1.0, (n_steps, 4)) * effects.process_noise
            if np.any(effects.process_noise) else np.zeros((0, 4)))
    t = t0 + dt * np.arange(rows)
    pert = effects.perturbation(t) if effects.perturbation is not None else np.zeros((0, 2))
    delay_steps = int(min(np.floor(effects.delay / dt + 1e-9), rows))  # beyond the run: x0

    X = np.zeros((rows, 4))
    X[0] = x0
    Xm, Xe = np.zeros((rows, 4)), np.zeros((rows, 4))
    Ucon, U = np.zeros((rows, 2)), np.zeros((rows, 2))
    Ufric = np.zeros((rows if comp.size else 0, 2))
    z = np.concatenate([stage.initial_state(x0), np.zeros(fm.nz)])  # state + work area
    if py_filter:
        filt.reset(x0)
    # both joints take torque in the plant: _actuate zeroes the passive joint's motor torque,
    # the perturbation acts on both (SPEC.md 3); a tuple keeps the constants in registers
    pv = tuple(params.plant_array())
    limit, sel = params.torque_limit, params.selection
    vel_only = effects.delay_mode == "vel"
    if reset_controller and hasattr(controller, "reset"):
        controller.reset()

    policy = controller.compiled() if (compiled is not False and not py_filter and
                                       hasattr(controller, "compiled")) else None
    if compiled and policy is None:
        what = (f"the filter {filter_name} is not affine" if py_filter
                else f"{type(controller).__name__} has no compiled form")
        raise OptionError(f"cannot run compiled: {what}")
    start = _time.perf_counter()
    failure, cause = None, None
    if policy is not None:
        last = run_compiled(policy.fn, policy.data, t0, dt, n_ctrl, X, Xm, Xe, Ucon, Ufric, U,
                            delay_steps, vel_only, meas, fm.A, fm.B, fm.C, fm.D, fm.e_z,
                            fm.e_y, fm.center, z, effects.torque_response, tau_noise, limit,
                            sel, comp, pert, proc, pv, method)
        if last < 0:
            k = -last - 1
            failure = ("the compiled controller returned a non-finite torque or the state "
                       f"diverged at t = {t[min(k, n_steps)]:.6g} s", k)
    else:
        u_prev = np.zeros(2)
        name = type(controller).__name__
        for k in range(0, rows, n_ctrl):
            sense_and_filter(k, X, delay_steps, vel_only, meas, Xm, fm.A, fm.B, fm.C, fm.D,
                             fm.e_z, fm.e_y, fm.center, z, u_prev, Xe)
            if py_filter:
                try:
                    Xe[k] = as_state(filt(Xm[k].copy(), u_prev.copy()), "the filter's estimate")
                except Exception as exc:  # the filter may be user code: keep the run
                    failure = (f"filter {filter_name} failed at t = {t[k]:.6g} s: "
                               f"{type(exc).__name__}: {exc}", k)
                    cause = exc
                    break
            try:
                u_des = as_torque(controller(t[k], Xe[k].copy()), name)
            except Exception as exc:  # the controller is user code: keep the run
                failure = (f"controller {name} failed at t = {t[k]:.6g} s: "
                           f"{type(exc).__name__}: {exc}", k)
                cause = exc
                break
            last = actuate_and_advance(k, n_ctrl, u_des, u_prev, effects.torque_response,
                                       tau_noise, limit, sel, comp, X, Xm, Xe, Ucon, Ufric, U,
                                       pert, proc, pv, method, dt)
            if last < 0:
                j = -last - 1
                failure = (f"the state diverged (non-finite) at t = {t[j]:.6g} s; "
                           "reduce dt or check the parameters", j)
                break
    wall = _time.perf_counter() - start

    meta = {"dt": dt, "control_dt": dt * n_ctrl, "integrator": integrator,
            "params": params.name, "robot": params.robot, "controller": type(controller).__name__,
            "compiled": policy is not None, "seed": seed if isinstance(seed, int) else None,
            "effects": effects.to_dict(), "filter": filter_name,
            "friction_comp": friction_comp.to_dict(),
            "wall_time": wall, "steps": n_steps}
    pert_full = pert if pert.shape[0] else np.zeros((rows, 2))
    if failure is not None:
        msg, k = failure
        end = max(k, 1)
        partial = SimResult(t[:end], X[:end], U[:end], Ucon[:end], pert_full[:end], Xm[:end],
                            Xe[:end], meta | {"failed": msg},
                            Ufric[:end] if comp.size else None)
        err = SimulationError(msg, partial)
        raise err from cause
    return SimResult(t, X, U, Ucon, pert_full, Xm, Xe, meta, Ufric if comp.size else None)

