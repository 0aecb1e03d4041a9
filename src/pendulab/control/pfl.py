"""Partial feedback linearisation with energy shaping (SPEC.md 4.4).

With ``a`` the active joint, ``p`` the passive one and ``h = -C dq + G - F`` (the bias of
:func:`pendulab.dynamics.equations.bias` at zero torque, so friction enters with its
correct sign), the equations of motion read

``M[p, :] ddq = h_p`` (passive row), ``M[a, :] ddq = h_a + u_a`` (active row).

A desired acceleration ``v`` of the *controlled* joint ``c`` fixes the other (eliminated)
joint's acceleration through the passive row, ``ddq_e = (h_p - M[p, c] v) / M[p, e]``, and
the active row gives the torque ``u_a = M[a, c] v + M[a, e] ddq_e - h_a``.

- collocated: ``c = a`` (acrobot: control q2 through u2; pendubot: q1 through u1);
- non-collocated: ``c = p`` (acrobot: q1 through u2; pendubot: q2 through u1); needs
  ``M12 != 0`` (strong inertial coupling).

The desired acceleration is PD plus energy shaping:
``v = -kp wrap(q_c - q_c*) - kd dq_c + ke (E - E*) dq_e``, with ``E*`` the energy of the goal.
At exact rest at the bottom both terms vanish: the controller then kicks with the full
torque limit (for as long as the state is exactly at rest, i.e. one control step).
The torque is saturated to the limit. Combine with LQR through :func:`pfl_with_lqr`.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from .._typing import ArrayLike, FloatArray
from ..contracts import CompiledPolicy, Controller, as_state
from ..dynamics import equations as eq
from ..dynamics.angles import UPRIGHT, wrap_to_pi
from ..errors import OptionError, check_choice
from ..params import PARAM_VECTOR_KEYS, ModelParams
from .combinators import (
    CostToGoBelow,
    SwitchingController,
    call_policy,
    load_preset,
    preset_models,
)
from .lqr import LQRController

__all__ = ["PFLController", "pfl_preset", "pfl_with_lqr", "PFL_METHODS", "PFL_START",
           "has_rotor_inertia"]

#: PFL variants.
PFL_METHODS = ("collocated", "noncollocated")
#: Start of PFL runs (SPEC.md 8): energy shaping cannot start from the exact rest.
PFL_START = (0.1, 0.0, 0.0, 0.0)
# data layout: the parameter vector, then active joint, controlled joint, kp, kd, ke, E*,
# goal (4), torque limit, rest tolerance
_OFF = len(PARAM_VECTOR_KEYS)
_A, _C, _KP, _KD, _KE, _ES, _GOAL, _LIM, _REST = (_OFF + i for i in (0, 1, 2, 3, 4, 5, 6, 10,
                                                                    11))
_SIZE = _OFF + 12


@numba.njit(cache=True)
def _mass_entry(m11, m12, m22, i, j):
    if i == 0 and j == 0:
        return m11
    if i == 1 and j == 1:
        return m22
    return m12


@numba.njit(cache=True)
def _pfl_policy(t, x, data):
    """The PFL torque ``(u1, u2)`` (N m).

    ``data`` = parameter vector (19) then the settings above.
    """
    a = int(data[_A])
    c = int(data[_C])
    p = 1 - a
    e = 1 - c
    lim = data[_LIM]
    rest = data[_REST]
    if (abs(x[0]) <= rest and abs(x[1]) <= rest and abs(x[2]) <= rest
            and abs(x[3]) <= rest):
        return (lim, 0.0) if a == 0 else (0.0, lim)
    m11, m12, m22 = eq.mass(data, x[1])
    h1, h2 = eq.bias(data, x[0], x[1], x[2], x[3], 0.0, 0.0)
    energy = eq.energy(data, x[0], x[1], x[2], x[3])
    qc = x[c] - data[_GOAL + c]
    dqc = x[2 + c] - data[_GOAL + 2 + c]
    v = (-data[_KP] * wrap_to_pi(qc) - data[_KD] * dqc
         + data[_KE] * (energy - data[_ES]) * x[2 + e])
    hp = h1 if p == 0 else h2
    ha = h1 if a == 0 else h2
    ddq_e = (hp - _mass_entry(m11, m12, m22, p, c) * v) / _mass_entry(m11, m12, m22, p, e)
    u = _mass_entry(m11, m12, m22, a, c) * v + _mass_entry(m11, m12, m22, a, e) * ddq_e - ha
    u = min(max(u, -lim), lim)
    return (u, 0.0) if a == 0 else (0.0, u)


class PFLController(Controller):
    """Energy-shaping PFL swing-up for the acrobot or the pendubot.

    ``params``: the design model (its actuation picks the robot; its friction and rotor
    inertia enter the linearisation). ``kp`` (1/s^2), ``kd`` (1/s), ``ke`` (1/(J s)): gains
    of the desired acceleration; ``method``: ``collocated`` or ``noncollocated``; ``goal``
    (4,) sets the controlled joint's target and ``E*``; ``torque_limit`` (N m) defaults to
    the active joint's; ``rest_tol`` (rad, rad/s): the state counts as exactly at rest below
    it (the kick).
    """

    def __init__(self, params: ModelParams, kp: float, kd: float, ke: float, *,
                 method: str = "collocated", goal: ArrayLike = UPRIGHT,
                 torque_limit: float | None = None,
                 rest_tol: float = 1e-9) -> None:
        if params.robot not in ("acrobot", "pendubot"):
            raise OptionError(f"PFL needs an acrobot or a pendubot, got actuation {params.robot!r}")
        check_choice(method, PFL_METHODS, "PFL method")
        self.params, self.robot, self.method = params, params.robot, method
        self.gains = (float(kp), float(kd), float(ke))
        if not all(np.isfinite(self.gains)):
            raise OptionError(f"PFL gains must be finite, got {self.gains}")
        active = params.active_joints[0]
        limit = params.torque_limit[active] if torque_limit is None else float(torque_limit)
        if not limit > 0:
            raise OptionError(f"the torque limit of the active joint {active + 1} is {limit}; "
                              "PFL cannot act (give a positive torque limit, --torque-limit)")
        controlled = active if method == "collocated" else 1 - active
        if method == "noncollocated" and params.m2 * params.l1 * params.r2 == 0:
            raise OptionError("non-collocated PFL needs inertial coupling (m2 l1 r2 > 0)")
        self.goal = as_state(goal, "goal")
        pv = params.as_array()
        e_goal = eq.energy(pv, *self.goal)
        self.goal_energy = float(e_goal)
        settings = [active, controlled, *self.gains, e_goal, *self.goal, limit, rest_tol]
        self._data = np.concatenate([pv, np.asarray(settings, dtype=np.float64)])
        assert self._data.size == _SIZE

    @property
    def torque_limit(self) -> float:
        """Limit of the active joint (N m)."""
        return float(self._data[_LIM])

    def energy(self, x: ArrayLike) -> float:
        """Total energy of the design model at ``x`` (4,) (J)."""
        x = as_state(x)
        return float(eq.energy(self._data, x[0], x[1], x[2], x[3]))

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The saturated PFL torques (2,) (N m) in the state ``x`` (4,)."""
        return call_policy(_pfl_policy, t, x, self._data)

    def compiled(self) -> CompiledPolicy:
        """The compiled PFL policy with this controller's settings."""
        return CompiledPolicy(_pfl_policy, self._data.copy())


def pfl_preset(robot: str, model: str, method: str = "collocated", *,
               tuned: bool = False, identified: bool = False) -> dict[str, Any]:
    """Shipped PFL + LQR settings (presets/pfl.yml) for ``robot`` on ``model`` (M1, M2).

    ``kp, kd, ke, cut, Q, R`` (LQR weights) and the provenance note ``source``.

    ``tuned=True`` selects the CMA-ES-tuned gains (faster, robust to nearby starts)
    instead of the paper's. ``identified=True`` (a design model with rotor inertia, see
    :func:`has_rotor_inertia`) selects the model's ``identified`` gains instead of the
    paper's where ``pfl.yml`` has them (acrobot M1), else the paper's.
    """
    key = f"{model}/{method}" + ("/tuned" if tuned else "")
    if identified and not tuned and f"{key}/identified" in preset_models("pfl", robot):
        key += "/identified"
    return load_preset("pfl", robot, key)


def has_rotor_inertia(params: ModelParams) -> bool:
    """Whether ``params`` models the motors' rotor inertia (``Ir > 0``).

    The paper's PFL gains were tuned on the ideal models (``Ir = b = cf = 0``); the
    identified models, and the friction-free variants a compensated run designs on, keep
    ``Ir`` (:func:`pfl_preset` ``identified``).
    """
    return params.Ir > 0.0


def pfl_with_lqr(params: ModelParams, kp: float, kd: float, ke: float, cut: float, *,
                 Q: ArrayLike = (0.97, 0.93, 0.39, 0.26), R: ArrayLike = 0.11,
                 method: str = "collocated",
                 torque_limit: float | None = None, latch: bool = False) -> SwitchingController:
    """PFL swing-up handing over to LQR at the upright when ``V(x) = e^T S e < cut``."""
    pfl = PFLController(params, kp, kd, ke, method=method, torque_limit=torque_limit)
    lqr = LQRController(params, Q=Q, R=R, torque_limit=pfl.torque_limit)
    return SwitchingController(pfl, lqr, CostToGoBelow(lqr, cut), latch=latch)
