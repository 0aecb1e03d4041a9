"""The online-filter contract: what the simulation's filter stage and the rig call.

An online filter is started with ``reset(x0)`` and then called once per control step with
the measurement and the torque applied over the last step: ``f(x_meas, u_prev) -> x_est``
(4,). A filter that is an affine system also has ``matrices()`` (a
:class:`~pendulab.filters.online.FilterMatrices`): ``simulate`` then runs it inside the
compiled loop; any other filter runs in the Python filter stage (the Python loop).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

from ..errors import OptionError

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["OnlineFilter", "is_affine", "check_filter"]


@runtime_checkable
class OnlineFilter(Protocol):
    """``reset(x0)``, then ``f(x_meas (4,), u_prev (2,) N m) -> x_est (4,)``."""

    def reset(self, x0: ArrayLike) -> None:
        """Start from the state ``x0`` (4,) (rad, rad/s)."""
        ...

    def __call__(self, x_meas: ArrayLike, u_prev: ArrayLike = (0.0, 0.0)) -> FloatArray:
        """The estimate (4,) from the measurement ``x_meas`` (4,) and last torque (2,)."""
        ...


def is_affine(f: OnlineFilter) -> bool:
    """Whether ``f`` has the affine (compiled) form ``matrices()``."""
    return callable(getattr(f, "matrices", None))


def check_filter(f: object) -> OnlineFilter:
    """``f`` if it is an online filter, else an :class:`OptionError`."""
    if not (callable(f) and callable(getattr(f, "reset", None))):
        raise OptionError(f"filter must be an online filter with reset(x0) and "
                          f"f(x_meas, u_prev), got {type(f).__name__}")
    return f  # type: ignore[return-value]
