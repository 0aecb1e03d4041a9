"""Controllers: ``reset()`` and ``__call__(t, x) -> u`` (DESIGN.md principle 4)."""

from .base import CompiledPolicy, Controller, as_state, as_torque
from .lqr import LQRController, dlqr, lqr, riccati_residual

__all__ = ["CompiledPolicy", "Controller", "LQRController", "as_state", "as_torque", "dlqr",
           "lqr", "riccati_residual"]
