"""The filter registry: online filters by name, each with its declared options.

An entry is a factory (a class or a function) with a one-line help. Its keyword parameters
other than ``dt`` (the filter step, s) and ``params`` (the model) are its options, with
their defaults; ``make_filter`` passes ``dt`` and ``params`` when the factory takes them
and refuses options it does not declare. :func:`register_filter` adds one
(docs/filters.md).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import OptionError, PendulabError
from .base import OnlineFilter, check_filter
from .online import Butterworth, KalmanFilter, LowPass, NoFilter
from .ukf import UnscentedKalmanFilter

if TYPE_CHECKING:
    from ..params import ModelParams

__all__ = ["FilterEntry", "register_filter", "filter_entry", "available_filters",
           "make_filter", "FILTERS"]

_CONTEXT = ("dt", "params")  # what make_filter supplies; every other parameter is an option


@dataclass(frozen=True)
class FilterEntry:
    """A registered filter: ``factory(dt=..., params=..., **options)`` and a help line."""

    name: str
    factory: Callable[..., OnlineFilter]
    help: str

    @property
    def _signature(self) -> inspect.Signature:
        return inspect.signature(self.factory)

    @property
    def options(self) -> dict[str, object]:
        """Option names and defaults (``inspect.Parameter.empty``: required)."""
        return {n: p.default for n, p in self._signature.parameters.items()
                if n not in _CONTEXT and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}

    @property
    def needs_params(self) -> bool:
        """Whether the filter is built on the model (``params`` without a default)."""
        p = self._signature.parameters.get("params")
        return p is not None and p.default is p.empty

    def build(self, dt: float, params: ModelParams | None,
              options: dict[str, Any]) -> OnlineFilter:
        """The filter for the step ``dt`` (s) on ``params`` with ``options``.

        Raises :class:`OptionError` for undeclared or bad options, or a missing model.
        """
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            known = f"known: {', '.join(self.options)}" if self.options else "it takes none"
            raise OptionError(f"unknown option(s) {unknown} of filter {self.name!r}; {known}")
        if self.needs_params and params is None:
            raise OptionError(f"the {self.name} filter needs the model parameters")
        takes = self._signature.parameters
        context = {k: v for k, v in (("dt", dt), ("params", params)) if k in takes}
        try:
            return check_filter(self.factory(**context, **options))
        except PendulabError:
            raise
        except (TypeError, ValueError) as exc:  # e.g. a string where numbers belong
            raise OptionError(f"bad options {options} of filter {self.name!r}: {exc}") from None


_REGISTRY: dict[str, FilterEntry] = {}


def register_filter(name: str, factory: Callable[..., OnlineFilter], help: str | None = None,
                    *, replace: bool = False) -> FilterEntry:
    """Register ``factory`` as the filter ``name`` (help: its docstring's first paragraph)."""
    key = name.lower()
    if key in _REGISTRY and not replace:
        raise OptionError(f"filter {name!r} is already registered")
    doc = " ".join((inspect.getdoc(factory) or "").split("\n\n")[0].split())
    entry = FilterEntry(key, factory, help or doc or key)
    _REGISTRY[key] = entry
    return entry


def filter_entry(name: str | None) -> FilterEntry:
    """The entry of ``name`` (``None``: ``none``), or an error naming the known filters."""
    key = "none" if name is None else str(name).lower()
    if key not in _REGISTRY:
        raise OptionError(f"unknown filter {name!r}; expected one of "
                          f"{', '.join(available_filters())}")
    return _REGISTRY[key]


def available_filters() -> tuple[str, ...]:
    """Names of the registered filters."""
    return tuple(_REGISTRY)


def make_filter(name: str | None, *, dt: float, params: ModelParams | None = None,
                **options: Any) -> OnlineFilter:
    """Build the registered filter ``name`` for the step ``dt`` (s) on the model ``params``.

    ``options`` are the filter's own (``alpha`` of ``lowpass``, ``cutoff`` and ``order`` of
    ``butterworth``, ``R_meas`` and ``Q_proc`` of ``kalman`` and ``ukf``, ...); an unknown
    one is an :class:`OptionError` naming the known ones.
    """
    return filter_entry(name).build(dt, params, options)


def _butterworth(dt: float, cutoff: float | None = None, order: int = 2,
                 components: tuple[int, ...] = (2, 3)) -> Butterworth:
    """Causal Butterworth low-pass of the velocities.

    ``cutoff`` in Hz, default a tenth of the sampling rate; ``components`` the state
    entries filtered.
    """
    return Butterworth(cutoff=cutoff or 0.1 / dt, dt=dt, order=order, components=components)


for _name, _factory in (("none", NoFilter), ("lowpass", LowPass), ("butterworth", _butterworth),
                        ("kalman", KalmanFilter), ("ukf", UnscentedKalmanFilter)):
    register_filter(_name, _factory)

#: The built-in filter names.
FILTERS = available_filters()
