"""The contracts every layer builds on: the controller and the rig (DESIGN.md principles 4, 9).

A controller is ``reset()`` and ``__call__(t, x) -> u``. A controller that can also run
inside compiled loops returns a :class:`CompiledPolicy` from :meth:`Controller.compiled`: a
numba function ``fn(t, x, data) -> (u1, u2)`` (``x`` a 4-tuple) and the float64 array
``data`` it reads and may update (its internal state).

A rig (:class:`Rig`) is the two motors behind one interface, in the joint frame, that the
real-time loop drives: the CAN motor rig (:class:`~pendulab.hardware.can_rig.CanRig`) and
the simulated rig (:class:`~pendulab.hardware.simulated.SimulatedRig`) implement it, so the
same loop runs on both.

This module imports only numpy and :mod:`pendulab.errors`, so that the controllers, the
simulator and the hardware stack can all depend on it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from .errors import ControllerError, OptionError, ShapeError

if TYPE_CHECKING:
    from ._typing import ArrayLike, FloatArray
    from .params import ModelParams

__all__ = ["Controller", "CompiledPolicy", "as_torque", "as_state", "check_fits_plant", "Rig",
           "RigState", "RigRanges", "command_array"]


# -- the controller contract -------------------------------------------------------------


@dataclass
class CompiledPolicy:
    """A numba-compiled form of a controller: ``fn(t, x_tuple, data) -> (u1, u2)``.

    Attributes
    ----------
    fn : numba dispatcher
        ``fn(t, x, data)`` with ``t`` in s, ``x`` the state 4-tuple ``(q1, q2, dq1, dq2)``
        (rad, rad/s); returns the torques ``(u1, u2)`` (N m).
    data : ndarray, shape (n,)
        The float64 array ``fn`` reads and may update (the controller's internal state).
    """

    fn: Callable[..., tuple[float, float]]
    data: FloatArray


class Controller:
    """Base class of controllers (subclassing is optional: any callable with ``reset`` works)."""

    #: Actuation this controller was designed for (``None``: any).
    robot: str | None = None

    def reset(self) -> None:
        """Forget internal state before a new run."""

    def __call__(self, t: float, x: FloatArray) -> FloatArray:  # pragma: no cover - abstract
        """The torques ``u`` (2,) (N m) at time ``t`` (s) in the state ``x`` (4,)."""
        raise NotImplementedError

    def compiled(self) -> CompiledPolicy | None:
        """The compiled form, or ``None`` when the controller is Python only."""
        return None


def as_state(x: ArrayLike, name: str = "x") -> FloatArray:
    """Return ``x`` as a float array of shape (4,), or raise :class:`ShapeError`."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != (4,):
        raise ShapeError(f"{name} must have shape (4,) [q1, q2, dq1, dq2], got {arr.shape}")
    return arr


def as_torque(u: object, source: str = "controller") -> FloatArray:
    """Check a controller output: finite, shape (2,). Raises :class:`ControllerError`."""
    try:
        arr = np.asarray(u, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ControllerError(f"{source} returned {u!r}, not a torque vector") from exc
    if arr.shape != (2,):
        raise ControllerError(f"{source} returned a torque of shape {arr.shape}, expected (2,)")
    if not np.all(np.isfinite(arr)):
        raise ControllerError(f"{source} returned a non-finite torque {arr}")
    return arr


#: The joints each actuation drives (as ``Actuation.selection`` in :mod:`pendulab.params`).
_DRIVES = {"full": (True, True), "pendubot": (True, False), "acrobot": (False, True)}


def check_fits_plant(controller: object, params: ModelParams | None,
                     target: str = "the plant") -> None:
    """Refuse a controller that is not callable or was designed for another robot.

    A controller designed for another robot drives a joint that ``params`` do not actuate
    (an acrobot controller on the pendubot); one designed for fewer joints may run.

    Parameters
    ----------
    controller : callable
        The controller; its ``robot`` attribute (if any) names its actuation.
    params : ModelParams or None
        The model it will drive (None: not checked).
    target : str
        What ``params`` describe, for the message (``"the plant"``, ``"the rig"``).

    Raises
    ------
    OptionError
        If the controller is not callable, names an unknown robot or drives a joint that
        ``params`` do not actuate.
    """
    if not callable(controller):
        raise OptionError(f"the controller must be callable as u = controller(t, x), "
                          f"got {type(controller).__name__}")
    robot = getattr(controller, "robot", None)
    if robot is None or params is None:
        return
    designed = _DRIVES.get(str(robot).strip().lower())
    if designed is None:
        raise OptionError(f"the controller {type(controller).__name__} names an unknown robot "
                          f"{robot!r}; expected one of {', '.join(_DRIVES)}")
    plant_robot = str(params.robot)
    if any(d and not p for d, p in zip(designed, _DRIVES[plant_robot])):
        raise OptionError(f"the controller {type(controller).__name__} was designed for the "
                          f"{robot}, but {target} is set up as {plant_robot}; rebuild the "
                          f"controller for {plant_robot}")


# -- the rig contract ---------------------------------------------------------------------


@dataclass(frozen=True)
class RigState:
    """One reading of both motors (joint frame).

    ``x`` (4,) ``[q1, q2, dq1, dq2]`` (rad, rad/s); ``tau`` (2,) measured torque (N m);
    ``stamp`` (2,) time each motor's latest reading arrived, on the rig's clock (s);
    ``sampled`` (2,) the earliest time that reading can have been taken (when the frame it
    answers was sent; equal to ``stamp`` for a simulated rig); ``age`` (2,) seconds since
    each motor's latest reading arrived, taken when the state was read;
    ``error`` the motors' error codes (0: none); ``temperature`` (2,) deg C, NaN where the
    firmware does not report it.
    """

    # (float arrays; typed np.ndarray until hardware/safety.py narrows its optional
    # previous reading, which FloatArray's stricter operators would flag)
    x: np.ndarray
    tau: np.ndarray
    stamp: np.ndarray
    sampled: np.ndarray
    age: np.ndarray = field(default_factory=lambda: np.zeros(2))
    error: tuple[int, int] = (0, 0)
    temperature: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))


@dataclass(frozen=True)
class RigRanges:
    """The largest |position|, |velocity|, |torque| per joint that a rig can handle.

    ``position`` (rad), ``velocity`` (rad/s), ``torque`` (N m): what the rig can measure or
    apply, ``inf`` where it has no bound. Safety limits must lie inside.
    """

    position: tuple[float, float] = (np.inf, np.inf)
    velocity: tuple[float, float] = (np.inf, np.inf)
    torque: tuple[float, float] = (np.inf, np.inf)


@runtime_checkable
class Rig(Protocol):
    """Two motors in the joint frame.

    ``start()`` enables the motors and returns the first reading; ``read()`` returns the
    latest reading (no waiting); ``command(tau, kp, kd, q_des, dq_des)`` applies the
    impedance law ``tau_j = kp (q_des - q) + kd (dq_des - dq) + tau`` on each joint (pure
    torque with the default gains) and collects the new readings; ``stop()`` sends zero
    torque and disables the motors (idempotent, never raises for a silent motor).
    """

    def start(self) -> RigState:
        """Enable the motors; the first reading."""
        ...

    def read(self) -> RigState:
        """The latest reading (no waiting)."""
        ...

    def command(self, tau: ArrayLike, kp: ArrayLike = 0.0, kd: ArrayLike = 0.0,
                q_des: ArrayLike = 0.0, dq_des: ArrayLike = 0.0) -> None:
        """Apply the impedance law (scalars or (2,): N m, N m/rad, N m s/rad, rad, rad/s)."""
        ...

    def stop(self) -> None:
        """Send zero torque and disable the motors (idempotent)."""
        ...

    def ranges(self) -> RigRanges:
        """What the rig can measure or apply."""
        ...

    def describe(self) -> dict[str, Any]:
        """Free-form facts about the rig (interface, motors, firmware), for run records."""
        ...


def command_array(tau: ArrayLike, kp: ArrayLike = 0.0, kd: ArrayLike = 0.0,
                  q_des: ArrayLike = 0.0, dq_des: ArrayLike = 0.0) -> FloatArray:
    """The rows ``[tau, kp, kd, q_des, dq_des]`` as a (5, 2) float array (broadcast).

    Units: N m, N m/rad, N m s/rad, rad, rad/s; each a scalar or a (2,) array.

    Raises :class:`OptionError` for non-finite values or negative gains.
    """
    try:
        out = np.array([np.broadcast_to(np.asarray(v, dtype=np.float64), (2,))
                        for v in (tau, kp, kd, q_des, dq_des)])
    except (TypeError, ValueError) as exc:
        raise OptionError(f"command values must be scalars or length-2 arrays ({exc})") from None
    if not np.all(np.isfinite(out)):
        raise OptionError(f"command values must be finite, got {out.tolist()}")
    if np.any(out[1:3] < 0):
        raise OptionError(f"gains kp, kd must be non-negative, got kp={out[1]}, kd={out[2]}")
    return out
