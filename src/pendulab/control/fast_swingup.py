"""``fast-tvlqr``: a short, score-shaped iLQR swing-up, stabilised by TVLQR, then LQR.

The nominal is pendulab's iLQR (:func:`pendulab.trajopt.ilqr`) on the design model over a
short horizon ``T`` (1.5 to 2 s) at the controller's own step (2 ms), with the full torque
limit and a quadratic cost whose weights (:class:`FastSwingup`: stage ``Q``, ``R``, final
``Qf``, diagonals) were tuned by CMA-ES on the community's simulation v2 score itself
(:mod:`pendulab.tune.leaderboard`, ``pendulab tune --controller fast-tvlqr --objective
sim-v2``): a short swing-up with little torque, smooth, ending where the balancing LQR
continues it without a torque spike. TVLQR (final cost the LQR's cost-to-go ``S``) tracks
the nominal; the handover to the LQR happens once, when the nominal has ended
(``AfterTime(T)``), or over a short window after it, the two torques blended
(:class:`~pendulab.control.blend.BlendedHandover`, ``blend`` s). The weights per robot are
``presets/fast_tvlqr.yml``; the nominal is computed when the controller is built (about
0.5 s) and cached on disk by a hash of the problem, as the paper's nominal is
(:func:`pendulab.control.swingup.cache_dir`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._typing import ArrayLike, ControllerLike
from ..errors import OptionError
from ..params import ModelParams
from ..trajopt import Trajectory
from ..trajopt.ilqr import ILQROptions
from ..trajopt.problem import QuadraticCost, TrajOptProblem
from .blend import BlendedHandover
from .combinators import AfterTime, SwitchingController, load_preset
from .community import COMMUNITY_MODEL, COMMUNITY_TIMING
from .lqr import LQRController
from .registry import ControllerRecord, register_record

__all__ = ["FastSwingup", "fast_nominal", "fast_tvlqr", "FAST_TIMING", "FAST_ILQR", "TUNED_MODEL"]

#: The leaderboards' task: 10 s at 2 ms (the nominal is built at this step).
FAST_TIMING = COMMUNITY_TIMING
#: The model its presets were tuned on (the leaderboards' plant): check-controller's default.
TUNED_MODEL = COMMUNITY_MODEL
#: iLQR settings of the nominal (converged further than the default: the end state must be
#: close to the upright for a spike-free handover).
FAST_ILQR = ILQROptions(max_iter=1000, rtol=1e-6)


def _diag(value: ArrayLike, name: str) -> tuple[float, ...]:
    v = tuple(float(x) for x in np.asarray(value, dtype=np.float64).reshape(-1))
    if len(v) != 4 or not all(np.isfinite(x) and x >= 0 for x in v):
        raise OptionError(f"{name} must be 4 finite numbers >= 0, got {value!r}")
    return v


@dataclass(frozen=True)
class FastSwingup:
    """The swing-up problem of ``fast-tvlqr``.

    ``horizon`` T (s); the iLQR weights ``Q`` (4,), ``R`` (active input), ``Qf`` (4,)
    (diagonals; cost of :class:`~pendulab.trajopt.problem.QuadraticCost`); ``lqr_Q`` (4,),
    ``lqr_R``: the balancing LQR's; ``tvlqr_Q`` (4,), ``tvlqr_R``: the stabilising TVLQR's;
    ``blend``: the window (s) after the nominal's end over which the TVLQR's torque is
    blended into the LQR's (0: switch at once); ``estimator``: the velocity measurement
    variance ((rad/s)^2) of a Kalman estimate of the state switched in near the upright
    (:class:`~pendulab.control.estimation.UprightEstimator`, the rig's process noise; 0:
    none, the controller sees the readings); ``predictor``: the largest measurement delay
    (s) the controller identifies online and predicts over
    (:class:`~pendulab.control.predictor.DelayPredictor`, on the readings; 0: none).
    """

    horizon: float
    Q: tuple[float, ...]
    R: float
    Qf: tuple[float, ...]
    lqr_Q: tuple[float, ...] = (0.97, 0.93, 0.39, 0.26)
    lqr_R: float = 0.11
    tvlqr_Q: tuple[float, ...] = (1.0, 1.0, 0.1, 0.1)
    tvlqr_R: float = 1.0
    blend: float = 0.0
    estimator: float = 0.0
    predictor: float = 0.0

    def __post_init__(self) -> None:
        for key in ("Q", "Qf", "lqr_Q", "tvlqr_Q"):
            object.__setattr__(self, key, _diag(getattr(self, key), key))
        if not (np.isfinite(self.blend) and self.blend >= 0):
            raise OptionError(f"blend must be a window >= 0 s, got {self.blend!r}")
        object.__setattr__(self, "blend", float(self.blend))
        if not (np.isfinite(self.estimator) and self.estimator >= 0):
            raise OptionError(f"estimator must be a variance >= 0 (rad/s)^2, got "
                              f"{self.estimator!r}")
        object.__setattr__(self, "estimator", float(self.estimator))
        if not (np.isfinite(self.predictor) and self.predictor >= 0):
            raise OptionError(f"predictor must be a delay >= 0 s, got {self.predictor!r}")
        object.__setattr__(self, "predictor", float(self.predictor))
        for key in ("horizon", "R", "lqr_R", "tvlqr_R"):
            value = float(getattr(self, key))
            if not (np.isfinite(value) and value > 0):
                raise OptionError(f"{key} must be a positive number, got {value!r}")
            object.__setattr__(self, key, value)

    @classmethod
    def from_preset(cls, robot: str, preset: str = "fast_tvlqr", **changes: Any) -> FastSwingup:
        """The shipped problem of ``robot`` (``presets/<preset>.yml``), with ``changes``.

        ``preset``: ``fast_tvlqr`` or ``robust_tvlqr``; ``None`` values keep the preset's.
        """
        entry = load_preset(preset, robot)
        entry.pop("source", None)
        return cls(**(entry | {k: v for k, v in changes.items() if v is not None}))

    def to_dict(self) -> dict[str, Any]:
        """The problem as a JSON-ready mapping (weights as lists)."""
        return {"horizon": self.horizon, "Q": list(self.Q), "R": self.R, "Qf": list(self.Qf),
                "lqr_Q": list(self.lqr_Q), "lqr_R": self.lqr_R, "tvlqr_Q": list(self.tvlqr_Q),
                "tvlqr_R": self.tvlqr_R, "blend": self.blend, "estimator": self.estimator,
                "predictor": self.predictor}

    def problem(self, design: ModelParams, dt: float) -> TrajOptProblem:
        """The iLQR problem on ``design`` at step ``dt`` (``round(T / dt)`` steps)."""
        cost = QuadraticCost.from_weights(self.Q, self.R, self.Qf, selection=design.selection)
        return TrajOptProblem(design, cost, max(2, int(round(self.horizon / dt))), dt)

    def lqr(self, design: ModelParams, torque_limit: ArrayLike | None = None) -> LQRController:
        """The balancing LQR at the upright."""
        return LQRController(design, Q=self.lqr_Q, R=self.lqr_R, torque_limit=torque_limit)


def fast_nominal(design: ModelParams, swingup: FastSwingup, dt: float = FAST_TIMING.dt,
                 cache: bool = True) -> Trajectory:
    """The iLQR swing-up of ``swingup`` on ``design`` (cached on disk when ``cache``).

    Raises :class:`~pendulab.errors.ConvergenceError` when it ends outside
    :data:`~pendulab.control.swingup.END_TOLERANCE` of the upright.
    """
    from .swingup import _problem_key, cache_dir, cached_swingup

    problem = swingup.problem(design, dt)
    path = cache_dir() / f"fast-{design.robot}-{_problem_key(problem)}.csv" if cache else None
    return cached_swingup(problem, path, what="fast-tvlqr's iLQR", options=FAST_ILQR)


def fast_tvlqr(design: ModelParams, swingup: FastSwingup, dt: float = FAST_TIMING.dt, *,
               torque_limit: ArrayLike | None = None,
               cache: bool = True) -> ControllerLike:
    """TVLQR (final cost the LQR's ``S``) along :func:`fast_nominal`, then the balancing LQR.

    The LQR takes over once the nominal has ended (blended in over ``swingup.blend`` s);
    with ``swingup.estimator`` both see the Kalman estimate near the upright, with
    ``swingup.predictor`` of the readings predicted over the delay identified online.
    """
    from .estimation import RIG_R_MEAS, UprightEstimator
    from .predictor import DelayPredictor
    from .tvlqr import TVLQRController

    lqr = swingup.lqr(design, torque_limit)
    nominal = fast_nominal(design, swingup, dt, cache=cache)
    tv = TVLQRController(design, nominal, Q=swingup.tvlqr_Q, R=swingup.tvlqr_R, Qf=lqr.S,
                         torque_limit=torque_limit)
    ctrl: ControllerLike = (
        BlendedHandover(tv, lqr, nominal.t[-1], swingup.blend) if swingup.blend > 0
        else SwitchingController(tv, lqr, AfterTime(nominal.t[-1])))
    if swingup.estimator > 0:
        v = swingup.estimator
        ctrl = UprightEstimator(ctrl, design, dt, R_meas=(*RIG_R_MEAS[:2], v, v))
    if swingup.predictor > 0:
        ctrl = DelayPredictor(ctrl, design, dt, swingup.predictor)
    return ctrl


def _from_preset(preset: str, name: str, params: ModelParams, torque_limit: ArrayLike | None,
                 **changes: Any) -> ControllerLike:
    """The controller of ``presets/<preset>.yml`` for ``params`` (``changes`` override it)."""
    if params.robot not in ("acrobot", "pendubot"):
        raise OptionError(f"{name} is for the acrobot or the pendubot, not {params.robot!r}")
    swingup = FastSwingup.from_preset(params.robot, preset, **changes)
    return fast_tvlqr(params, swingup, FAST_TIMING.dt, torque_limit=torque_limit)


def _factory(params: ModelParams, *, horizon: float | None = None, Q: ArrayLike | None = None,
             R: float | None = None, Qf: ArrayLike | None = None,
             lqr_Q: ArrayLike | None = None, lqr_R: float | None = None,
             tvlqr_Q: ArrayLike | None = None, tvlqr_R: float | None = None,
             blend: float | None = None, estimator: float | None = None,
             predictor: float | None = None,
             torque_limit: ArrayLike | None = None) -> ControllerLike:
    """fast-tvlqr for the design model ``params`` (preset of its robot, options override)."""
    return _from_preset("fast_tvlqr", "fast-tvlqr", params, torque_limit, horizon=horizon, Q=Q,
                        R=R, Qf=Qf, lqr_Q=lqr_Q, lqr_R=lqr_R, tvlqr_Q=tvlqr_Q,
                        tvlqr_R=tvlqr_R, blend=blend, estimator=estimator,
                        predictor=predictor)


def _robust_factory(params: ModelParams, *, horizon: float | None = None,
                    Q: ArrayLike | None = None, R: float | None = None,
                    Qf: ArrayLike | None = None, lqr_Q: ArrayLike | None = None,
                    lqr_R: float | None = None, tvlqr_Q: ArrayLike | None = None,
                    tvlqr_R: float | None = None, blend: float | None = None,
                    estimator: float | None = None, predictor: float | None = None,
                    torque_limit: ArrayLike | None = None) -> ControllerLike:
    """robust-tvlqr for the design model ``params`` (preset of its robot, options override)."""
    return _from_preset("robust_tvlqr", "robust-tvlqr", params, torque_limit, horizon=horizon,
                        Q=Q, R=R, Qf=Qf, lqr_Q=lqr_Q, lqr_R=lqr_R, tvlqr_Q=tvlqr_Q,
                        tvlqr_R=tvlqr_R, blend=blend, estimator=estimator,
                        predictor=predictor)


register_record(ControllerRecord(
    "fast-tvlqr", _factory,
    "a short iLQR swing-up with weights tuned on the sim v2 score, TVLQR, then LQR",
    timing=FAST_TIMING, presets=("fast_tvlqr",), model=TUNED_MODEL))
register_record(ControllerRecord(
    "robust-tvlqr", _robust_factory,
    "fast-tvlqr's swing-up, TVLQR and LQR with weights tuned on the robustness v2 score",
    timing=FAST_TIMING, presets=("robust_tvlqr",), model=TUNED_MODEL))
