"""Controllers by name, for the CLI, the benchmark and the rig: ``make_controller(name, params)``.

A factory takes the design model and keyword options and returns a controller. Modules
register their controllers with :func:`register`; built-ins are registered on import.
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import OptionError
from ..params import ModelParams

__all__ = ["register", "make_controller", "available_controllers"]

_FACTORIES: dict[str, tuple[Callable, str]] = {}


def register(name: str, help: str = ""):
    """Decorator registering ``factory(params, **options) -> controller`` under ``name``."""

    def deco(factory):
        _FACTORIES[name] = (factory, help)
        return factory

    return deco


def available_controllers() -> dict[str, str]:
    """Registered names and their one-line descriptions."""
    _load_builtins()
    return {name: help for name, (_, help) in sorted(_FACTORIES.items())}


def make_controller(name: str, params: ModelParams, **options):
    """Build the controller ``name`` for the design model ``params``."""
    _load_builtins()
    if name not in _FACTORIES:
        raise OptionError(f"unknown controller {name!r}; available: "
                          f"{', '.join(sorted(_FACTORIES))}")
    factory, _ = _FACTORIES[name]
    try:
        return factory(params, **options)
    except TypeError as exc:
        raise OptionError(f"controller {name!r}: {exc}") from None


def _load_builtins() -> None:
    from . import builtin, swingup  # noqa: F401  (register on import)
