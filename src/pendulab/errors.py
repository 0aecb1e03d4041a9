"""Exception hierarchy of pendulab.

Every error raised on purpose by the package derives from :class:`PendulabError`, so a
caller (and the CLI) can catch one type and print one clear message.
"""

from __future__ import annotations

from collections.abc import Collection
from types import ModuleType

__all__ = [
    "PendulabError",
    "ParameterError",
    "ShapeError",
    "DataFormatError",
    "OptionError",
    "ControllerError",
    "SafetyError",
    "ConvergenceError",
    "MissingExtraError",
    "check_choice",
]


class PendulabError(Exception):
    """Base class of all pendulab errors."""


class ParameterError(PendulabError, ValueError):
    """Invalid, missing or unknown model parameters or parameter sets."""


class ShapeError(PendulabError, ValueError):
    """An array has the wrong shape."""


class DataFormatError(PendulabError, ValueError):
    """A file (CSV, YAML, JSON) is malformed or misses required content."""


class OptionError(PendulabError, ValueError):
    """An option has an impossible or nonsensical value (e.g. ``dt <= 0``)."""


class ControllerError(PendulabError, RuntimeError):
    """A controller raised, or returned a non-finite or wrongly shaped torque."""


class SafetyError(PendulabError, RuntimeError):
    """A safety limit was violated on the rig (or the simulated rig)."""


class ConvergenceError(PendulabError, RuntimeError):
    """A numerical method did not converge where convergence was required."""


class MissingExtraError(PendulabError, ImportError):
    """An optional dependency is missing; the message names the install command."""

    def __init__(self, package: str, extra: str, purpose: str) -> None:
        super().__init__(
            f"{purpose} needs the optional package '{package}'. "
            f'Install it with: pip install "pendulab[{extra}]"'
        )


def check_choice(value: object, choices: Collection[str], what: str) -> None:
    """Raise :class:`OptionError` unless ``value`` is one of ``choices``.

    The message is ``unknown <what> <value>; expected one of <choices>`` (``choices``: names,
    or a mapping whose keys are the names).
    """
    if value not in choices:
        raise OptionError(f"unknown {what} {value!r}; expected one of {', '.join(choices)}")


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import and return an optional module, or raise :class:`MissingExtraError`."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError(module.split(".")[0], extra, purpose) from exc
