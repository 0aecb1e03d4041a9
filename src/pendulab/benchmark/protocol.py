"""Robustness protocols as declarative, versioned specifications (SPEC.md 8).

A :class:`Protocol` lists :class:`Criterion` sweeps; a criterion says *what* varies (a model
parameter, an effect of the simulation), over which values, how often each value is
repeated, in which variants (e.g. with and without a filter) and which category it counts
for. Nothing here runs a simulation: :mod:`.tasks` turns a protocol into tasks. The version
is a hash of the whole specification, so any change to a protocol changes its version.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..control.registry import RunSettings, controller_record
from ..errors import OptionError
from ..sim.result import SUCCESS_RULES

__all__ = ["Criterion", "Protocol", "RunSettings", "PROTOCOLS", "get_protocol"]

#: Model-parameter criteria of the paper: (name, parameter, relative?, low, high).
_MODEL = (("m1r1", "r1", True, 0.75, 1.25), ("m2r2", "r2", True, 0.75, 1.25),
          ("m2", "m2", True, 0.75, 1.25), ("I1", "I1", True, 0.75, 1.25),
          ("I2", "I2", True, 0.75, 1.25), ("Ir", "Ir", False, 0.0, 1e-4),
          ("b1", "b1", False, -0.1, 0.1), ("b2", "b2", False, -0.1, 0.1),
          ("cf1", "cf1", False, -0.2, 0.2), ("cf2", "cf2", False, -0.2, 0.2))


@dataclass(frozen=True)
class Criterion:
    """One robustness sweep.

    kind : ``model`` (vary ``quantity`` of the plant, ``relative`` to nominal or absolute),
        ``meas_noise_vel`` (std on dq), ``torque_noise`` (std on the active joint),
        ``torque_response`` (k_resp), ``delay`` (s, full state) or ``perturbation``
        (``repetitions`` random pulse profiles, no values).
    variants : filter names applied per value (``none``, ``lowpass``); scores pool them.
    """

    name: str
    category: str
    kind: str
    values: tuple[float, ...] = ()
    quantity: str = ""
    relative: bool = False
    repetitions: int = 1
    variants: tuple[str, ...] = ("none",)

    @property
    def n_runs(self) -> int:
        n_values = len(self.values) if self.kind != "perturbation" else 1
        return n_values * self.repetitions * len(self.variants)


@dataclass(frozen=True)
class Protocol:
    """A robustness protocol: nominal model, criteria, success rule, run settings."""

    name: str
    criteria: tuple[Criterion, ...]
    success_rule: str  # one of SUCCESS_RULES: "reached" (any time) or "final" (the last state)
    eps: tuple[float, float, float, float]
    nominal_variant: int = 1  # the .1 model: Ir = b = cf = 0
    torque_limit: float = 6.0
    integrator: str = "rk4"
    run: RunSettings | None = None  # None: by controller (its record's timing)
    noise_majority: float = 0.5  # a noise level counts when > this fraction of runs succeed
    lowpass_alpha: tuple[float, float, float, float] = (1.0, 1.0, 0.3, 0.3)
    cost_Q: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    cost_R: float = 1.0
    cost_Qf: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    model: str | None = None  # fixed nominal model (leaderboards), else chosen per benchmark
    perturbation: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.success_rule not in SUCCESS_RULES:
            raise OptionError(f"unknown success rule {self.success_rule!r}; expected one of "
                              f"{', '.join(SUCCESS_RULES)}")
        names = [c.name for c in self.criteria]
        if len(set(names)) != len(names):
            raise OptionError(f"protocol {self.name}: duplicate criterion names")

    @property
    def categories(self) -> tuple[str, ...]:
        seen: list[str] = []
        for c in self.criteria:
            if c.category not in seen:
                seen.append(c.category)
        return tuple(seen)

    @property
    def n_runs(self) -> int:
        return sum(c.n_runs for c in self.criteria)

    def settings_for(self, controller: str) -> RunSettings:
        """Run length and step of the controller ``controller`` (a name or plug-in spec):
        the protocol's own, or (``run=None``) the timing of the controller's record."""
        if self.run is not None:
            return self.run
        return controller_record(controller).timing

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Protocol:
        """The protocol of :meth:`to_dict` (also after a JSON round trip: lists become the
        tuples they were, so the version is the same)."""
        def tuples(d: dict, names) -> dict:
            return {k: (tuple(v) if k in names and v is not None else v) for k, v in d.items()}

        d = tuples(dict(data), ("eps", "lowpass_alpha", "cost_Q", "cost_Qf"))
        d["criteria"] = tuple(Criterion(**tuples(c, ("values", "variants")))
                              for c in d["criteria"])
        d["run"] = None if d.get("run") is None else RunSettings(**d["run"])
        return cls(**d)

    @property
    def version(self) -> str:
        """``name-<hash>``: changes whenever anything in the specification changes."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=float)
        return f"{self.name}-{hashlib.sha256(text.encode()).hexdigest()[:12]}"

    def with_changes(self, **changes) -> Protocol:
        return replace(self, **changes)


def _lin(lo: float, hi: float, n: int = 21) -> tuple[float, ...]:
    return tuple(float(v) for v in np.linspace(lo, hi, n))


def _model_criteria() -> tuple[Criterion, ...]:
    return tuple(Criterion(name, "model", "model", _lin(lo, hi), quantity=q, relative=rel)
                 for name, q, rel, lo, hi in _MODEL)


def _paper() -> Protocol:
    crit = _model_criteria() + (
        Criterion("velocity_noise", "velocity_noise", "meas_noise_vel", _lin(0.0, 0.5),
                  repetitions=10, variants=("none", "lowpass")),
        Criterion("torque_noise", "torque_noise", "torque_noise", _lin(0.0, 2.0), repetitions=10),
        Criterion("torque_response", "torque_response", "torque_response", _lin(0.1, 2.1)),
        Criterion("delay", "delay", "delay", _lin(0.0, 0.04)),
    )
    return Protocol("paper", crit, "reached", (0.1, 0.1, 0.5, 0.5))


def _leaderboard(version: int) -> Protocol:
    crit = _model_criteria() + (
        Criterion("velocity_noise", "velocity_noise", "meas_noise_vel", _lin(0.0, 0.5),
                  repetitions=10),
        Criterion("torque_noise", "torque_noise", "torque_noise", _lin(0.0, 1.1), repetitions=10),
        Criterion("torque_response", "torque_response", "torque_response", _lin(0.1, 2.0)),
        Criterion("delay", "delay", "delay", _lin(0.0, 0.04)),
    )
    if version == 2:
        crit += (Criterion("perturbation", "perturbation", "perturbation", repetitions=50),)
        return Protocol("v2", crit, "final", (0.35, 0.35, 1.0, 1.0), run=RunSettings(10.0, 0.002),
                        model="design_C.1/model_1.0",
                        perturbation={"n_per_joint": 3, "min_dist": 1.0, "s_range": (0.05, 0.1),
                                      "a_range": (0.5, 5.0)})
    return Protocol("v1", crit, "reached", (0.1, 0.1, 0.5, 0.5), run=RunSettings(10.0, 0.002),
                    model="design_C.1/model_1.0")


PROTOCOLS = {"paper": _paper(), "v1": _leaderboard(1), "v2": _leaderboard(2)}


def get_protocol(name: str) -> Protocol:
    """A shipped protocol by name (``paper``, ``v1``, ``v2``)."""
    if name not in PROTOCOLS:
        raise OptionError(f"unknown protocol {name!r}; available: {', '.join(PROTOCOLS)}")
    return PROTOCOLS[name]
