"""The controller contract: ``reset()`` and ``__call__(t, x) -> u``.

A controller that can also run inside compiled loops returns a :class:`CompiledPolicy`
from :meth:`Controller.compiled`: a numba function ``fn(t, x, data) -> (u1, u2)`` (``x`` a
4-tuple) and the float64 array ``data`` it reads and may update (its internal state).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ControllerError, OptionError, ShapeError

__all__ = ["Controller", "CompiledPolicy", "as_torque", "as_state", "check_controller"]


@dataclass
class CompiledPolicy:
    """A numba-compiled form of a controller: ``fn(t, x_tuple, data) -> (u1, u2)``."""

    fn: object
    data: np.ndarray


class Controller:
    """Base class of controllers (subclassing is optional: any callable with ``reset`` works)."""

    #: Actuation this controller was designed for (``None``: any).
    robot: str | None = None

    def reset(self) -> None:
        """Forget internal state before a new run."""

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def compiled(self) -> CompiledPolicy | None:
        """The compiled form, or ``None`` when the controller is Python only."""
        return None


def as_state(x, name: str = "x") -> np.ndarray:
    """Return ``x`` as a float array of shape (4,), or raise :class:`ShapeError`."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != (4,):
        raise ShapeError(f"{name} must have shape (4,) [q1, q2, dq1, dq2], got {arr.shape}")
    return arr


def as_torque(u, source: str = "controller") -> np.ndarray:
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


def check_controller(controller, params, target: str = "the plant") -> None:
    """Refuse a controller that is not callable or was designed for another robot (one that
    drives a joint ``params`` do not actuate: an acrobot controller on the pendubot; on
    both joints actuated it may run).

    Parameters
    ----------
    controller : the controller; its ``robot`` attribute (if any) names its actuation.
    params : the :class:`~pendulab.params.ModelParams` it will drive (None: not checked).
    target : what ``params`` describe, for the message (``"the plant"``, ``"the rig"``).
    """
    from ..params import Actuation

    if not callable(controller):
        raise OptionError(f"the controller must be callable as u = controller(t, x), "
                          f"got {type(controller).__name__}")
    robot = getattr(controller, "robot", None)
    if robot is None or params is None:
        return
    designed = Actuation.parse(robot)
    if any(d and not p for d, p in zip(designed.selection, params.actuation.selection,
                                       strict=True)):
        raise OptionError(f"the controller {type(controller).__name__} was designed for the "
                          f"{designed.value}, but {target} is set up as "
                          f"{params.robot}; rebuild the controller for {params.robot}")
