"""Vectorised dynamics: every function takes a leading batch axis (``...``).

``params`` is a :class:`~pendulab.params.ModelParams` or its parameter vector
(:meth:`ModelParams.as_array`). States ``x`` have shape (..., 4) ``[q1, q2, dq1, dq2]``,
torques ``u`` shape (..., 2) in N m, positions ``q`` shape (..., 2).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TypeAlias

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..errors import ShapeError
from ..params import ModelParams
from . import equations as eq

__all__ = [
    "param_vector", "mass_matrix", "coriolis_matrix", "coriolis_vector", "gravity_vector",
    "friction_torque", "forward_dynamics", "state_derivative", "inverse_dynamics",
    "kinetic_energy", "potential_energy", "energy", "forward_kinematics", "linearize",
    "regressor", "REGRESSOR_KEYS", "composed_parameters",
]

#: A parameter object or its vector (19,) (:meth:`ModelParams.as_array`).
Params: TypeAlias = "ModelParams | ArrayLike"

#: Names of the 10 composed parameters of the regressor (SPEC.md 2.2).
REGRESSOR_KEYS = ("m1r1", "m2r2", "m2", "I1", "I2", "Ir", "b1", "b2", "cf1", "cf2")


def param_vector(params: Params) -> FloatArray:
    """The float64 parameter vector of ``params`` (see :data:`PARAM_VECTOR_KEYS`)."""
    if isinstance(params, ModelParams):
        return params.as_array()
    pv = np.asarray(params, dtype=np.float64)
    if pv.shape != (19,):
        raise ShapeError(f"parameter vector must have shape (19,), got {pv.shape}")
    return pv


def _split(arr: ArrayLike, n: int, name: str) -> tuple[FloatArray, ...]:
    a = np.asarray(arr, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != n:
        raise ShapeError(f"{name} must have shape (..., {n}), got {a.shape}")
    return tuple(a[..., i] for i in range(n))


def _stack(parts: Iterable[ArrayLike], shape: tuple[int, ...] | None = None) -> FloatArray:
    out = np.stack(np.broadcast_arrays(*parts), axis=-1)
    return out if shape is None else out.reshape(out.shape[:-1] + shape)


def _angles(q: ArrayLike, name: str = "q") -> FloatArray:
    """``q`` (..., 2) or a full state (..., 4) as an array (its first two entries are used)."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 0 or q.shape[-1] not in (2, 4):
        raise ShapeError(f"{name} must have shape (..., 2) or (..., 4), got {q.shape}")
    return q


def mass_matrix(params: Params, q: ArrayLike) -> FloatArray:
    """Mass matrix ``M(q)``, shape (..., 2, 2), kg m^2. ``q`` may also be a full state."""
    q = _angles(q)
    m11, m12, m22 = eq.mass(param_vector(params), q[..., 1])
    return _stack((m11, m12, m12, m22), (2, 2))


def coriolis_matrix(params: Params, x: ArrayLike) -> FloatArray:
    """Coriolis matrix ``C(q, dq)`` of SPEC.md 2.1, shape (..., 2, 2)."""
    pv = param_vector(params)
    _, q2, dq1, dq2 = _split(x, 4, "x")
    h = pv[eq.M2] * pv[eq.L1] * pv[eq.R2] * np.sin(q2)
    return _stack((-2 * h * dq2, -h * dq2, h * dq1, 0 * h), (2, 2))


def coriolis_vector(params: Params, x: ArrayLike) -> FloatArray:
    """``C(q, dq) dq``, shape (..., 2), N m."""
    _, q2, dq1, dq2 = _split(x, 4, "x")
    return _stack(eq.coriolis(param_vector(params), q2, dq1, dq2))


def gravity_vector(params: Params, q: ArrayLike) -> FloatArray:
    """``G(q)``, shape (..., 2), N m (enters as ``M ddq = ... + G``). ``q`` may be a state."""
    q = _angles(q)
    return _stack(eq.gravity(param_vector(params), q[..., 0], q[..., 1]))


def friction_torque(params: Params, dq: ArrayLike) -> FloatArray:
    """``F(dq) = b dq + cf atan(100 dq)``, shape (..., 2), N m."""
    dq1, dq2 = _split(dq, 2, "dq")
    return _stack(eq.friction(param_vector(params), dq1, dq2))


def forward_dynamics(params: Params, x: ArrayLike, u: ArrayLike) -> FloatArray:
    """Joint accelerations ``ddq`` for state ``x`` and motor torque ``u``.

    Parameters
    ----------
    params : ModelParams or array_like, shape (19,)
        The model; its actuation matrix ``D`` selects the driven joints.
    x : array_like, shape (..., 4)
        States ``[q1, q2, dq1, dq2]`` (rad, rad/s).
    u : array_like, shape (..., 2)
        Motor torques (N m), broadcast against ``x``.

    Returns
    -------
    ndarray, shape (..., 2)
        ``ddq = M^-1 (D u - C dq + G - F)`` (rad/s^2).
    """
    return _stack(eq.acceleration(param_vector(params), *_split(x, 4, "x"), *_split(u, 2, "u")))


def state_derivative(params: Params, x: ArrayLike, u: ArrayLike) -> FloatArray:
    """The vector field ``dx/dt``, shape (..., 4)."""
    return _stack(eq.state_derivative(param_vector(params), *_split(x, 4, "x"),
                                      *_split(u, 2, "u")))


def inverse_dynamics(params: Params, x: ArrayLike, ddq: ArrayLike) -> FloatArray:
    """Joint torques ``M ddq + C dq - G + F`` (..., 2) in N m (before the actuation matrix)."""
    return _stack(eq.joint_torque(param_vector(params), *_split(x, 4, "x"),
                                  *_split(ddq, 2, "ddq")))


def kinetic_energy(params: Params, x: ArrayLike) -> FloatArray:
    """Kinetic energy (...,) in J, rotors included."""
    _, q2, dq1, dq2 = _split(x, 4, "x")
    return np.asarray(eq.kinetic(param_vector(params), q2, dq1, dq2))


def potential_energy(params: Params, x: ArrayLike) -> FloatArray:
    """Potential energy (...,) in J, zero at the shoulder height. ``x`` may be ``q``."""
    x = _angles(x, "x")
    return np.asarray(eq.potential(param_vector(params), x[..., 0], x[..., 1]))


def energy(params: Params, x: ArrayLike) -> FloatArray:
    """Total energy ``T + V`` (...,) in J."""
    return np.asarray(eq.energy(param_vector(params), *_split(x, 4, "x")))


def forward_kinematics(params: Params, q: ArrayLike) -> FloatArray:
    """Positions of the elbow and the tip, shape (..., 2, 2): ``[[x1, y1], [x2, y2]]`` (m).

    ``q`` (..., 2) may also be a state (..., 4).
    """
    pv = param_vector(params)
    q = _angles(q)
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    x1, y1 = pv[eq.L1] * np.sin(q1), -pv[eq.L1] * np.cos(q1)
    x2, y2 = x1 + pv[eq.L2] * np.sin(q12), y1 - pv[eq.L2] * np.cos(q12)
    return _stack((x1, y1, x2, y2), (2, 2))


def linearize(params: Params, x: ArrayLike, u: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Analytic Jacobians of the vector field: ``A`` (..., 4, 4) and ``B`` (..., 4, 2)."""
    pv = param_vector(params)
    x_parts, u_parts = _split(x, 4, "x"), _split(u, 2, "u")
    j = np.broadcast_arrays(*eq.jacobian(pv, *x_parts, *u_parts))
    shape = j[0].shape
    A = np.zeros(shape + (4, 4))
    B = np.zeros(shape + (4, 2))
    A[..., 0, 2] = 1.0
    A[..., 1, 3] = 1.0
    for row in range(2):
        for col in range(4):
            A[..., 2 + row, col] = j[6 * row + col]
        for col in range(2):
            B[..., 2 + row, col] = j[6 * row + 4 + col]
    return A, B


def regressor(params: Params, x: ArrayLike, ddq: ArrayLike) -> FloatArray:
    """The sys-id regressor ``Y`` (..., 2, 10): ``inverse_dynamics = Y @ composed_parameters``."""
    return _stack(eq.regressor(param_vector(params), *_split(x, 4, "x"),
                               *_split(ddq, 2, "ddq")), (2, 10))


def composed_parameters(params: ModelParams) -> FloatArray:
    """``p = [m1 r1, m2 r2, m2, I1, I2, Ir, b1, b2, cf1, cf2]`` of ``params``, shape (10,)."""
    p = params
    return np.array([p.m1 * p.r1, p.m2 * p.r2, p.m2, p.I1, p.I2, p.Ir, p.b1, p.b2, p.cf1, p.cf2])
