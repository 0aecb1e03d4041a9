"""Friction identification from constant-velocity segments (SPEC.md 6).

Where a joint moves at constant speed its inertia terms vanish, so what the rigid-body
model (without friction) does not explain is friction. Per joint, the mean velocity and
mean friction torque of every constant-velocity segment are fitted with the smooth
Coulomb model of SPEC.md 2.1, ``tau_f = b dq + cf atan(100 dq)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import lsq_linear

from ..dynamics import inverse_dynamics
from ..dynamics.equations import K_COULOMB
from ..errors import DataFormatError, OptionError
from ..params import ModelParams
from .preprocess import SysIdData

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["FrictionFit", "constant_velocity_segments", "fit_friction_curve",
           "identify_friction"]


@dataclass(frozen=True)
class FrictionFit:
    """Friction of each joint, with standard errors and the segment means it was fitted to.

    ``b`` (2,) N m s/rad, ``cf`` (2,) N m, ``rmse`` (2,) N m of the segment means, and the
    segment means themselves (``velocity[j]``, ``torque[j]``, arrays of rad/s and N m).
    Joints that were not identified hold NaN.
    """

    b: FloatArray
    cf: FloatArray
    std_error_b: FloatArray
    std_error_cf: FloatArray
    rmse: FloatArray
    velocity: tuple[FloatArray, FloatArray]
    torque: tuple[FloatArray, FloatArray]

    def values(self) -> dict[str, float]:
        """The identified ``b1, b2, cf1, cf2`` (joints that were identified)."""
        out: dict[str, float] = {}
        for j in range(2):
            if np.isfinite(self.b[j]):
                out[f"b{j + 1}"], out[f"cf{j + 1}"] = float(self.b[j]), float(self.cf[j])
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"b": self.b, "cf": self.cf, "std_error_b": self.std_error_b,
                "std_error_cf": self.std_error_cf, "rmse": self.rmse,
                "segments": [{"velocity": v, "torque": t}
                             for v, t in zip(self.velocity, self.torque, strict=True)]}


def constant_velocity_segments(dq: ArrayLike, ddq: ArrayLike, fs: float, *,
                               min_speed: float = 0.1, max_acc: float = 0.5,
                               min_duration: float = 0.5,
                               boundaries: ArrayLike | None = None) -> list[slice]:
    """Runs of samples of one joint at constant velocity.

    The runs have ``|dq| >= min_speed`` rad/s, ``|ddq| <= max_acc`` rad/s^2 and a constant
    sign of ``dq`` and are at least ``min_duration`` s long (``dq``, ``ddq``: (n,) arrays
    sampled at ``fs`` Hz). ``boundaries`` (n,) integer labels (e.g. the recording index)
    also split runs.
    """
    for name, value in (("min_speed", min_speed), ("max_acc", max_acc),
                        ("min_duration", min_duration)):
        if not (np.isfinite(value) and value >= 0):
            raise OptionError(f"{name} must be a finite number >= 0, got {value}")
    v, acc = np.asarray(dq, dtype=np.float64), np.asarray(ddq, dtype=np.float64)
    good = (np.abs(v) >= min_speed) & (np.abs(acc) <= max_acc)
    label = np.sign(v) * good
    if boundaries is not None:
        label = label + 4 * np.asarray(boundaries)
    change = np.flatnonzero(np.diff(label) != 0) + 1
    starts, ends = np.r_[0, change], np.r_[change, v.size]
    n_min = max(2, int(np.ceil(min_duration * fs)))
    return [slice(a, b) for a, b in zip(starts, ends, strict=True)
            if good[a] and b - a >= n_min]


def fit_friction_curve(velocity: ArrayLike, torque: ArrayLike
                       ) -> tuple[float, float, float, float, float]:
    """Fit ``torque = b velocity + cf atan(100 velocity)`` with ``b, cf >= 0``.

    ``velocity`` (m,) in rad/s, ``torque`` (m,) in N m (segment means).

    Returns ``(b, cf, std_error_b, std_error_cf, rmse)``; needs at least 3 points at two
    or more different speeds.
    """
    v, tau = np.asarray(velocity, dtype=np.float64), np.asarray(torque, dtype=np.float64)
    if v.size < 3 or np.ptp(np.abs(v)) < 1e-9:
        raise DataFormatError(f"friction fit needs at least 3 constant-velocity segments at "
                              f"two or more speeds, got {v.size}")
    A = np.column_stack([v, np.arctan(K_COULOMB * v)])
    sol = lsq_linear(A, tau, bounds=(0.0, np.inf), method="bvls")
    res = tau - A @ sol.x
    dof = max(v.size - 2, 1)
    cov = np.linalg.pinv(A.T @ A) * (res @ res) / dof
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return float(sol.x[0]), float(sol.x[1]), float(se[0]), float(se[1]), \
        float(np.sqrt(np.mean(res ** 2)))


def identify_friction(data: SysIdData, base: ModelParams, joints: tuple[int, ...] = (0, 1),
                      **segment_options: Any) -> FrictionFit:
    """Identify ``b`` and ``cf`` of ``joints`` from the constant-velocity parts of ``data``.

    The friction torque is the measured torque minus the inverse dynamics of ``base``
    without friction; ``segment_options`` go to :func:`constant_velocity_segments`.
    """
    chosen = tuple(joints)
    if not chosen or any(j not in (0, 1) for j in chosen):
        raise OptionError(f"joints must be a subset of (0, 1), got {chosen}")
    rigid = base.replace(b1=0.0, b2=0.0, cf1=0.0, cf2=0.0)
    tau_f = data.tau - inverse_dynamics(rigid, data.x, data.ddq)
    nan2 = lambda: np.full(2, np.nan)  # noqa: E731
    b, cf, se_b, se_cf, rmse = nan2(), nan2(), nan2(), nan2(), nan2()
    velocity, torque = [np.zeros(0), np.zeros(0)], [np.zeros(0), np.zeros(0)]
    for j in chosen:
        segs = constant_velocity_segments(data.x[:, 2 + j], data.ddq[:, j], data.fs,
                                          boundaries=data.segment, **segment_options)
        velocity[j] = np.array([data.x[s, 2 + j].mean() for s in segs])
        torque[j] = np.array([tau_f[s, j].mean() for s in segs])
        try:
            b[j], cf[j], se_b[j], se_cf[j], rmse[j] = fit_friction_curve(velocity[j], torque[j])
        except DataFormatError as exc:
            raise DataFormatError(f"joint {j + 1}: {exc}") from None
    return FrictionFit(b, cf, se_b, se_cf, rmse, (velocity[0], velocity[1]),
                       (torque[0], torque[1]))
