"""One entry point for the three estimators: :func:`estimate`."""

from __future__ import annotations

from typing import Any

from .._typing import ArrayLike
from ..errors import OptionError
from ..params import ModelParams
from .closed_loop import ClosedLoop, lqr_closed_loop
from .result import METHODS, ROAEstimate
from .sampling import najafi, simulation

__all__ = ["estimate"]


def estimate(system: ModelParams | ClosedLoop, method: str = "najafi", *,
             Q: ArrayLike = (1.0, 1.0, 1.0, 1.0), R: ArrayLike = 1.0, **options: Any
             ) -> ROAEstimate:
    """Estimate the ROA of a saturated LQR closed loop with ``method`` (:data:`METHODS`).

    ``system`` is a closed loop, or a parameter set whose upright LQR (weights ``Q``, ``R``
    for the active input) is built by :func:`lqr_closed_loop`. ``options`` go to
    :func:`~pendulab.roa.sampling.najafi`, :func:`~pendulab.roa.sampling.simulation` or
    :func:`~pendulab.roa.sos.sos` (``seed``, ``n_samples``, ``solver``, ``form``, ...).
    """
    loop = system if isinstance(system, ClosedLoop) else lqr_closed_loop(system, Q=Q, R=R)
    if method == "najafi":
        return najafi(loop, **options)
    if method == "simulation":
        return simulation(loop, **options)
    if method == "sos":
        from .sos import sos

        return sos(loop, **options)
    raise OptionError(f"unknown ROA method {method!r}; expected one of {', '.join(METHODS)}")
