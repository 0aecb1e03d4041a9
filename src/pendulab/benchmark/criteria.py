"""Criterion kinds: what a robustness sweep varies, one registered object per kind.

A :class:`CriterionKind` checks the criteria of its kind (when the protocol is built), lists
the values a criterion sweeps and turns one task into the plant and the effects of its run.
The shipped kinds are ``model``, ``meas_noise_vel``, ``torque_noise``, ``torque_response``,
``delay`` and ``perturbation``; :func:`register_kind` adds one (docs/benchmark.md).
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import OptionError
from ..params import FILE_KEYS, ModelParams
from ..sim.perturbation import GaussianPulses

if TYPE_CHECKING:
    from .._typing import FloatArray
    from .protocol import Criterion, Protocol

__all__ = ["CriterionKind", "RunContext", "register_kind", "get_kind", "available_kinds"]


@dataclass(frozen=True)
class RunContext:
    """What a kind may use to build one run.

    Parameters
    ----------
    protocol : Protocol
        The protocol of the benchmark.
    nominal : ModelParams
        The nominal model (the controller's design model).
    rng : numpy.random.Generator
        The task's own generator for random profiles (perturbations).
    t_final : float
        Run length (s).
    """

    protocol: Protocol
    nominal: ModelParams
    rng: np.random.Generator
    t_final: float


class CriterionKind:
    """Base of the criterion kinds: a sweep over ``values``, each run ``repetitions`` times.

    Subclasses set :attr:`name` and :attr:`help` and implement :meth:`apply`; a kind whose
    runs are random profiles rather than values sets ``sweeps_values = False`` (its runs
    count one by one, a sweep's count per value).
    """

    name: str = ""
    help: str = ""
    sweeps_values: bool = True
    #: lowest allowed value and whether it is allowed itself (None: any finite value)
    lower: float | None = None
    lower_inclusive: bool = True
    uses_quantity: bool = False

    def check(self, crit: Criterion) -> None:
        """Raise :class:`OptionError` when this kind cannot run ``crit``."""
        if not self.uses_quantity and (crit.quantity or crit.relative):
            raise OptionError(f"criterion {crit.name!r}: quantity and relative apply to kind "
                              f"'model' only, not {self.name!r}")
        if not self.sweeps_values:
            if crit.values:
                raise OptionError(f"criterion {crit.name!r}: kind {self.name!r} takes no "
                                  "values (its runs are random profiles: set repetitions)")
            return
        if not crit.values:
            raise OptionError(f"criterion {crit.name!r}: kind {self.name!r} needs values")
        for v in crit.values:
            low = self.lower
            bad = not math.isfinite(v) or (low is not None and (
                v < low if self.lower_inclusive else v <= low))
            if bad:
                bound = "" if low is None else \
                    f" {'>=' if self.lower_inclusive else '>'} {low:g}"
                raise OptionError(f"criterion {crit.name!r}: values of kind {self.name!r} must "
                                  f"be finite{bound}, got {v}")

    def check_protocol(self, protocol: Protocol) -> None:
        """Raise :class:`OptionError` when the protocol lacks what this kind needs."""

    def values(self, crit: Criterion) -> tuple[float, ...]:
        """The values a criterion's tasks take (one ``nan`` for a kind without values)."""
        return crit.values if self.sweeps_values else (float("nan"),)

    def apply(self, crit: Criterion, value: float,
              ctx: RunContext) -> tuple[ModelParams, dict[str, Any]]:
        """``(plant, effect options of SimEffects)`` of one run at ``value``."""
        raise NotImplementedError


_KINDS: dict[str, CriterionKind] = {}


def register_kind(kind: CriterionKind, *, replace: bool = False) -> CriterionKind:
    """Add a criterion kind to the registry (an existing name needs ``replace=True``)."""
    if not isinstance(kind, CriterionKind) or not kind.name:
        raise OptionError("a criterion kind is a named CriterionKind instance")
    if kind.name in _KINDS and not replace:
        raise OptionError(f"criterion kind {kind.name!r} is already registered")
    _KINDS[kind.name] = kind
    return kind


def get_kind(name: str) -> CriterionKind:
    """The registered kind ``name``, or an :class:`OptionError` naming the known kinds."""
    try:
        return _KINDS[name]
    except (KeyError, TypeError):
        raise OptionError(f"unknown criterion kind {name!r}; known: "
                          f"{', '.join(available_kinds())}") from None


def available_kinds() -> tuple[str, ...]:
    """Names of the registered criterion kinds."""
    return tuple(_KINDS)


# --- the shipped kinds ------------------------------------------------------------------
class _Model(CriterionKind):
    name = "model"
    help = "a parameter of the plant: quantity, relative to the nominal or absolute"
    uses_quantity = True

    def check(self, crit: Criterion) -> None:
        super().check(crit)
        if crit.quantity not in FILE_KEYS:
            raise OptionError(f"criterion {crit.name!r}: quantity {crit.quantity!r} is not a "
                              f"model parameter; known: {', '.join(FILE_KEYS)}")

    def apply(self, crit: Criterion, value: float,
              ctx: RunContext) -> tuple[ModelParams, dict[str, Any]]:
        base = getattr(ctx.nominal, crit.quantity)
        return ctx.nominal.replace(**{crit.quantity: base * value if crit.relative
                                      else value}), {}


class _Effect(CriterionKind):
    """A kind that sets one effect of the simulation from the value."""

    def __init__(self, name: str, help: str, effect: str, lower: float,
                 lower_inclusive: bool = True) -> None:
        self.name, self.help, self.effect = name, help, effect
        self.lower, self.lower_inclusive = lower, lower_inclusive

    def effect_value(self, value: float, nominal: ModelParams) -> Any:
        """The effect option's value for the sweep value ``value``."""
        return value

    def apply(self, crit: Criterion, value: float,
              ctx: RunContext) -> tuple[ModelParams, dict[str, Any]]:
        return ctx.nominal, {self.effect: self.effect_value(value, ctx.nominal)}


class _VelocityNoise(_Effect):
    def effect_value(self, value: float, nominal: ModelParams) -> list[float]:
        return [0.0, 0.0, value, value]


class _TorqueNoise(_Effect):
    def effect_value(self, value: float, nominal: ModelParams) -> FloatArray:
        return nominal.selection * value


class _Perturbation(CriterionKind):
    name = "perturbation"
    help = ("random Gaussian torque pulses (protocol.perturbation, on protocol.perturbed_joints)"
            ", repetitions profiles")
    sweeps_values = False

    def check_protocol(self, protocol: Protocol) -> None:
        sig = inspect.signature(GaussianPulses.random)
        known = [p for p in sig.parameters if p not in ("cls", "rng", "t_final")]
        unknown = sorted(set(protocol.perturbation) - set(known))
        if unknown:
            raise OptionError(f"protocol {protocol.name}: unknown perturbation options "
                              f"{unknown}; known: {', '.join(known)}")
        try:  # the types and ranges, on a run long enough for any spacing
            GaussianPulses.random(np.random.default_rng(0), 1e6, **protocol.perturbation)
        except (TypeError, ValueError) as exc:
            raise OptionError(f"protocol {protocol.name}: bad perturbation options "
                              f"{protocol.perturbation}: {exc}") from None

    def apply(self, crit: Criterion, value: float,
              ctx: RunContext) -> tuple[ModelParams, dict[str, Any]]:
        pulses = GaussianPulses.random(ctx.rng, ctx.t_final, **ctx.protocol.perturbation)
        if ctx.protocol.perturbed_joints == "actuated":  # through B: never the passive joint
            pulses = pulses.through(ctx.nominal.selection)
        return ctx.nominal, {"perturbation": pulses}


for _kind in (_Model(),
              _VelocityNoise("meas_noise_vel", "std of the velocity measurement noise (rad/s)",
                             "meas_noise", 0.0),
              _TorqueNoise("torque_noise", "std of the torque noise on the active joint (N m)",
                           "torque_noise", 0.0),
              _Effect("torque_response", "k_resp of the torque response (1 = ideal)",
                      "torque_response", 0.0, lower_inclusive=False),
              _Effect("delay", "measurement delay of the full state (s)", "delay", 0.0),
              _Perturbation()):
    register_kind(_kind)
