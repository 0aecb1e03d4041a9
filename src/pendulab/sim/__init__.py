"""Simulation: integrators, the step pipeline, realistic effects and ``simulate()``.

Names are loaded on first use (PEP 562), so low layers such as
:mod:`pendulab.trajopt` can import :mod:`pendulab.sim.integrators` without pulling in
the controllers and the hardware stack that ``simulate()`` and the emulator build on.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "effects": ("DELAY_MODES", "SimEffects"),
    "emulator": ("DriveEvent", "Fault", "MotorEmulator", "emulated_rig"),
    "integrators": ("INTEGRATORS", "ORDER", "step"),
    "perturbation": ("GaussianPulses",),
    "result": ("DEFAULT_EPS", "SUCCESS_RULES", "SimResult", "run_success"),
    "rig": ("SimulatedRig",),
    "simulation": ("SimulationError", "make_rng", "simulate", "whole_steps"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULE_OF)


def __getattr__(name: str):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
