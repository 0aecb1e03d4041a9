"""Friction compensation: the run setting shared by the simulation and the rig loop.

The motors add ``tau_fric = b dq + cf atan(100 dq)`` of the controller's own model (the
friction law of SPEC.md 2.1, :func:`pendulab.dynamics.equations.friction`) to the
controller's torque ``tau_con``, at the velocity the controller sees; a passive joint's
motor applies its compensation alone, limited to a small torque (the leaderboard task
allows 0.5 N m). The plant receives the sum within its limits, and the run records
``tau_con`` and ``tau_fric`` (SPEC.md 11).

:func:`compensation_torque` is the one implementation of the torque: the compiled
simulation kernels (:mod:`pendulab.sim.pipeline`), the rig loop
(:mod:`pendulab.hardware.loop`) and :meth:`FrictionCompensation.torque` all call it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba.extending import register_jitable

from .._typing import ArrayLike, FloatArray
from ..errors import OptionError, check_choice
from ..params import ModelParams
from . import equations as eq

__all__ = ["FrictionCompensation", "COMPENSATION_MODES", "PASSIVE_LIMIT", "NO_COMPENSATION",
           "compensation_torque", "friction_free", "plan_compensation", "LIMIT", "ON"]

#: ``auto``: the paper's choice per robot (acrobot and fully actuated: both motors,
#: pendubot: the passive elbow); ``none``; or the named joints.
COMPENSATION_MODES = ("auto", "none", "both", "shoulder", "elbow")
#: Default bound of a passive joint's compensation (N m, the leaderboard task's).
PASSIVE_LIMIT = 0.5
_JOINTS = {"none": (), "both": (0, 1), "shoulder": (0,), "elbow": (1,)}
_AUTO = {"acrobot": (0, 1), "pendubot": (1,), "full": (0, 1)}
#: Indices in :meth:`FrictionCompensation.vector` after the 19 entries of the parameter
#: layout (only b1, b2, cf1, cf2 set): the two bounds, then the two on/off flags.
LIMIT, ON = 19, 21


@register_jitable
def compensation_torque(cv: FloatArray, dq1: Any, dq2: Any) -> tuple[Any, Any]:
    """The compensation ``(tau_fric1, tau_fric2)`` (N m) at the velocities ``dq1, dq2``.

    ``cv`` is :meth:`FrictionCompensation.vector` (23,). Elementwise: floats give floats,
    arrays broadcast, and compiled code calls the same source.
    """
    f1, f2 = eq.friction(cv, dq1, dq2)
    f1 = np.minimum(np.maximum(f1, -cv[LIMIT]), cv[LIMIT])
    f2 = np.minimum(np.maximum(f2, -cv[LIMIT + 1]), cv[LIMIT + 1])
    return f1, f2


def friction_free(params: ModelParams) -> ModelParams:
    """``params`` with ``b = cf = 0`` on both joints, ``Ir`` kept (SPEC.md 2.1).

    The model a compensated run designs its controller on.
    """
    if not (params.b1 or params.b2 or params.cf1 or params.cf2):
        return params
    name = f"{params.name} (b = cf = 0)" if params.name else "(b = cf = 0)"
    return params.replace(b1=0.0, b2=0.0, cf1=0.0, cf2=0.0, name=name)


@dataclass(frozen=True)
class FrictionCompensation:
    """Which motors compensate which friction, and how much a passive motor may give.

    Parameters
    ----------
    joints : compensated joints (0 shoulder, 1 elbow), sorted; ``()`` compensates nothing.
    b, cf : viscous (N m s/rad) and Coulomb (N m) coefficients per joint, the model's.
    limit : bound of each joint's compensation (N m; ``inf`` on active joints, whose sum
        with the controller's torque the plant's limit clips).
    mode : how it was chosen (one of :data:`COMPENSATION_MODES`, for the records).

    Build it with :meth:`for_model`; :data:`NO_COMPENSATION` is the default of every run.
    """

    joints: tuple[int, ...] = ()
    b: tuple[float, float] = (0.0, 0.0)
    cf: tuple[float, float] = (0.0, 0.0)
    limit: tuple[float, float] = (math.inf, math.inf)
    mode: str = "none"

    def __post_init__(self) -> None:
        joints = tuple(sorted(set(int(j) for j in self.joints)))
        if any(j not in (0, 1) for j in joints):
            raise OptionError(f"compensated joints must be 0 (shoulder) and/or 1 (elbow), "
                              f"got {list(self.joints)}")
        object.__setattr__(self, "joints", joints)
        for name in ("b", "cf", "limit"):
            pair = tuple(float(v) for v in np.broadcast_to(getattr(self, name), (2,)))
            if any(math.isnan(v) for v in pair) or (name != "limit" and
                                                   not all(map(math.isfinite, pair))):
                raise OptionError(f"friction compensation {name} must be finite numbers, "
                                  f"got {list(pair)}")
            object.__setattr__(self, name, pair)
        if any(v < 0 for v in self.limit):
            raise OptionError(f"friction compensation limit must be >= 0 N m, got "
                              f"{list(self.limit)}")
        check_choice(self.mode, COMPENSATION_MODES, "friction compensation")

    @classmethod
    def for_model(cls, params: ModelParams, mode: str = "auto",
                  passive_limit: float = PASSIVE_LIMIT) -> FrictionCompensation:
        """The compensation ``mode`` with the friction of the controller's model ``params``.

        Parameters
        ----------
        params : the controller's model (its ``b``, ``cf``; its actuation says which joint
            is passive and picks the ``auto`` joints).
        mode : one of :data:`COMPENSATION_MODES`.
        passive_limit : bound of a passive joint's compensation (N m, finite, >= 0).

        A joint without friction in ``params`` (``b = cf = 0``) is not compensated: a
        friction-free model compensates nothing, and its runs are those without.
        """
        check_choice(mode, COMPENSATION_MODES, "friction compensation")
        if not (math.isfinite(passive_limit) and passive_limit >= 0):
            raise OptionError(f"the passive joint's compensation limit must be a finite "
                              f"torque >= 0 N m, got {passive_limit}")
        b, cf = (params.b1, params.b2), (params.cf1, params.cf2)
        wanted = _AUTO[params.robot] if mode == "auto" else _JOINTS[mode]
        joints = tuple(j for j in wanted if b[j] != 0.0 or cf[j] != 0.0)
        sel = params.selection
        limit = (math.inf if sel[0] else float(passive_limit),
                 math.inf if sel[1] else float(passive_limit))
        return cls(joints, b, cf, limit, mode)

    @property
    def enabled(self) -> bool:
        """Some joint is compensated."""
        return bool(self.joints)

    def vector(self) -> FloatArray:
        """The form :func:`compensation_torque` takes, (23,).

        The parameter layout (19,) with only ``b1 b2 cf1 cf2`` of the compensated joints
        set, then the bounds (2,) and the on/off flags (2,).
        """
        cv = np.zeros(23)
        for j in self.joints:
            cv[eq.B1 + j], cv[eq.CF1 + j], cv[ON + j] = self.b[j], self.cf[j], 1.0
        cv[LIMIT:LIMIT + 2] = self.limit
        return cv

    def torque(self, dq: ArrayLike) -> FloatArray:
        """The compensation (..., 2) (N m) at joint velocities ``dq`` (..., 2) (rad/s)."""
        dq = np.asarray(dq, dtype=np.float64)
        f1, f2 = compensation_torque(self.vector(), dq[..., 0], dq[..., 1])
        return np.stack(np.broadcast_arrays(f1, f2), axis=-1)

    def motor_limits(self, torque_limit: ArrayLike) -> tuple[float, float]:
        """The torque each motor may give (N m).

        ``torque_limit`` (2,), the plant's, raised to the bound of a compensated passive
        joint (whose plant limit is 0).
        """
        tl = np.broadcast_to(np.asarray(torque_limit, dtype=np.float64), (2,))
        out = [max(float(tl[j]), self.limit[j]) if j in self.joints
               and math.isfinite(self.limit[j]) else float(tl[j]) for j in range(2)]
        return out[0], out[1]

    def to_dict(self) -> dict:
        """JSON-ready description (joint names, coefficients, bounds; ``null`` for none)."""
        names = ("shoulder", "elbow")
        return {"mode": self.mode, "joints": [names[j] for j in self.joints],
                "b": list(self.b), "cf": list(self.cf),
                "limit": [None if math.isinf(v) else v for v in self.limit]}


def plan_compensation(params: ModelParams, mode: str = "auto",
                      passive_limit: float = PASSIVE_LIMIT
                      ) -> tuple[ModelParams, FrictionCompensation]:
    """``(design, compensation)`` of a run whose controller's model is ``params``.

    The compensation is :meth:`FrictionCompensation.for_model`; when it compensates any
    joint, the controller is designed on :func:`friction_free` ``(params)`` (the paper's
    way: the motors cancel the friction, the controller sees none), otherwise on
    ``params``.
    """
    comp = FrictionCompensation.for_model(params, mode, passive_limit)
    return (friction_free(params) if comp.enabled else params), comp


#: No compensation (the default of :func:`pendulab.sim.simulate` and the rig loop).
NO_COMPENSATION = FrictionCompensation()
