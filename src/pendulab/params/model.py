"""The parameter object: 15 physical parameters, torque limits and an explicit actuation."""

from __future__ import annotations

import dataclasses
import enum
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError

__all__ = ["Actuation", "ModelParams", "PHYSICAL_KEYS", "FILE_KEYS", "PARAM_VECTOR_KEYS"]

#: The 15 physical parameters, in the order of SPEC.md section 2.
PHYSICAL_KEYS = ("m1", "m2", "l1", "l2", "r1", "r2", "I1", "I2", "Ir", "gr",
                 "b1", "b2", "cf1", "cf2", "g")
#: Keys of a flat parameter YAML file (the community's layout).
FILE_KEYS = PHYSICAL_KEYS + ("tl1", "tl2")
#: Layout of :meth:`ModelParams.as_array` (used by the compiled kernels).
PARAM_VECTOR_KEYS = FILE_KEYS + ("d1", "d2")

_POSITIVE = ("m1", "m2", "l1", "l2")
_NONNEGATIVE = ("I1", "I2", "Ir", "g", "gr", "tl1", "tl2")


class Actuation(str, enum.Enum):
    """Which motors drive the pendulum.

    ``full``: both joints (D = I); ``pendubot``: the shoulder only (D = diag(1, 0));
    ``acrobot``: the elbow only (D = diag(0, 1)).
    """

    FULL = "full"
    PENDUBOT = "pendubot"
    ACROBOT = "acrobot"

    @classmethod
    def parse(cls, value: str | Actuation) -> Actuation:
        """Return the actuation named by ``value`` (case-insensitive)."""
        if isinstance(value, Actuation):
            return value
        try:
            return cls(str(value).strip().lower())
        except ValueError:
            names = ", ".join(a.value for a in cls)
            raise ParameterError(
                f"unknown robot/actuation {value!r}; expected one of {names}") from None

    @property
    def selection(self) -> tuple[float, float]:
        """Diagonal of the actuation matrix D."""
        return {"full": (1.0, 1.0), "pendubot": (1.0, 0.0), "acrobot": (0.0, 1.0)}[self.value]

    @property
    def active_joints(self) -> tuple[int, ...]:
        """Indices (0 = shoulder, 1 = elbow) of the driven joints."""
        return tuple(i for i, d in enumerate(self.selection) if d)


@dataclass(frozen=True)
class ModelParams:
    """Physical parameters of the double pendulum (SI units, SPEC.md section 2).

    ``I1``, ``I2`` are link inertias about their own joint axis. ``tl1``, ``tl2`` are the
    torque limits (N m); the ``actuation`` says which joints are driven and is never
    inferred from a zero limit. Vary a parameter with ``dataclasses.replace`` or
    :meth:`replace`; every instance is validated.
    """

    m1: float
    m2: float
    l1: float
    l2: float
    r1: float
    r2: float
    I1: float
    I2: float
    Ir: float = 0.0
    gr: float = 6.0
    b1: float = 0.0
    b2: float = 0.0
    cf1: float = 0.0
    cf2: float = 0.0
    g: float = 9.81
    tl1: float = 6.0
    tl2: float = 6.0
    actuation: Actuation = Actuation.FULL
    name: str = dataclasses.field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "actuation", Actuation.parse(self.actuation))
        for key in FILE_KEYS:
            value = getattr(self, key)
            real = isinstance(value, (int, float, np.floating, np.integer))
            if isinstance(value, bool) or not real:
                raise ParameterError(f"parameter {key} must be a real number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ParameterError(f"parameter {key} must be finite, got {value}")
            object.__setattr__(self, key, value)
        for key in _POSITIVE:
            if getattr(self, key) <= 0:
                raise ParameterError(f"parameter {key} must be positive, got {getattr(self, key)}")
        for key in _NONNEGATIVE:
            if getattr(self, key) < 0:
                raise ParameterError(
                    f"parameter {key} must be non-negative, got {getattr(self, key)}")
        # The mass matrix must be positive definite at every elbow angle, otherwise the
        # forward dynamics is undefined (and would silently give inf/NaN).
        a = self.m2 * self.l1 * self.r2
        rotor = self.gr ** 2 * self.Ir
        for c2 in (-1.0, 1.0):
            m11 = self.I1 + self.I2 + self.m2 * self.l1 ** 2 + 2 * a * c2 + rotor + self.Ir
            m12 = self.I2 + a * c2 - self.gr * self.Ir
            m22 = self.I2 + rotor
            if not (m22 > 0 and m11 > 0 and m11 * m22 - m12 ** 2 > 0):
                raise ParameterError(
                    "parameters give a mass matrix that is not positive definite "
                    f"(at cos q2 = {c2:+.0f}: M11 = {m11:.4g}, M12 = {m12:.4g}, M22 = {m22:.4g}); "
                    "check I1, I2 (inertias about the joint axes), m2, l1, r2")

    # --- derived quantities -------------------------------------------------------------
    @property
    def robot(self) -> str:
        """The actuation mode as a string (``full``, ``acrobot``, ``pendubot``)."""
        return self.actuation.value

    @property
    def torque_limit(self) -> np.ndarray:
        """Torque limits ``[tl1, tl2]`` in N m, shape (2,)."""
        return np.array([self.tl1, self.tl2])

    @property
    def selection(self) -> np.ndarray:
        """Diagonal of the actuation matrix D, shape (2,)."""
        return np.array(self.actuation.selection)

    @property
    def D(self) -> np.ndarray:
        """Actuation matrix, shape (2, 2)."""
        return np.diag(self.selection)

    @property
    def active_joints(self) -> tuple[int, ...]:
        """Indices of the driven joints."""
        return self.actuation.active_joints

    @property
    def goal_energy(self) -> float:
        """Total energy at the upright goal, ``E* = m1 g r1 + m2 g (l1 + r2)`` (J)."""
        return self.m1 * self.g * self.r1 + self.m2 * self.g * (self.l1 + self.r2)

    def as_array(self) -> np.ndarray:
        """Parameters as a float64 vector in the order :data:`PARAM_VECTOR_KEYS`."""
        values = [getattr(self, k) for k in FILE_KEYS] + list(self.actuation.selection)
        return np.array(values, dtype=np.float64)

    def plant_array(self) -> np.ndarray:
        """:meth:`as_array` with both joints driven (``D = I``): the simulated plant's vector.

        Simulators zero the passive joint's motor torque themselves, so external torques
        (perturbations, a drive's law) still act on that joint.
        """
        return dataclasses.replace(self, actuation=Actuation.FULL).as_array()

    def to_dict(self) -> dict[str, float]:
        """The flat file layout: the 17 keys of :data:`FILE_KEYS`."""
        return {k: float(getattr(self, k)) for k in FILE_KEYS}

    def to_yaml(self, path: str | os.PathLike) -> Path:
        """Write the flat parameter YAML (see :func:`pendulab.params.to_yaml`)."""
        from .io import to_yaml

        return to_yaml(self, path)

    # --- variations ---------------------------------------------------------------------
    def replace(self, **changes: Any) -> ModelParams:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)

    def with_robot(self, robot: str | Actuation, torque_limit: float | None = None) -> ModelParams:
        """Set the actuation; the passive joint's torque limit becomes 0.

        ``torque_limit`` (N m) optionally sets the active joints' limit.
        """
        act = Actuation.parse(robot)
        tl = [self.tl1, self.tl2]
        for j, d in enumerate(act.selection):
            if not d:
                tl[j] = 0.0
            elif torque_limit is not None:
                tl[j] = float(torque_limit)
            elif tl[j] == 0.0:
                raise ParameterError(
                    f"joint {j + 1} is active for the {act.value} but its torque limit is 0; "
                    "give a torque limit (--torque-limit on the command line)")
        return dataclasses.replace(self, actuation=act, tl1=tl[0], tl2=tl[1])

    def ideal(self) -> ModelParams:
        """The ``.1`` variant: ``Ir = b = cf = 0`` (the model controllers use)."""
        return dataclasses.replace(self, Ir=0.0, b1=0.0, b2=0.0, cf1=0.0, cf2=0.0)

    def without_coulomb(self) -> ModelParams:
        """The ``.2`` variant: ``cf = Ir = 0``, viscous friction kept."""
        return dataclasses.replace(self, Ir=0.0, cf1=0.0, cf2=0.0)

    def __str__(self) -> str:
        head = f"ModelParams {self.name or '(unnamed)'} [{self.robot}]"
        body = "\n".join(f"  {k:>3} = {getattr(self, k):.10g}" for k in FILE_KEYS)
        return f"{head}\n{body}"
