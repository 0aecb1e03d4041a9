"""Robustness protocols as declarative, versioned specifications (SPEC.md 8).

A :class:`Protocol` lists :class:`Criterion` sweeps; a criterion says *what* varies (a model
parameter, an effect of the simulation), over which values, how often each value is
repeated, in which variants (e.g. with and without a filter) and which category it counts
for. Nothing here runs a simulation: :mod:`.tasks` turns a protocol into tasks. The version
is a hash of the whole specification, so any change to a protocol changes its version.

Criteria are checked against the registry of criterion kinds (:mod:`.criteria`) and their
variants against the filter registry when they are built. A protocol is data: its
:meth:`Protocol.to_dict` form is also its YAML file (:meth:`Protocol.from_yaml`,
:func:`load_protocol`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..control.registry import RunSettings, controller_record
from ..errors import OptionError, check_choice
from ..filters import available_filters
from ..sim import INTEGRATORS
from ..sim.result import SUCCESS_RULES
from .criteria import get_kind
from .spec import VersionedSpec

__all__ = ["Criterion", "Protocol", "RunSettings", "PROTOCOLS", "PERTURBED_JOINTS",
           "get_protocol", "load_protocol"]

#: Which joints the perturbation pulses act on: ``actuated`` (the torque profile times the
#: actuation matrix B, as the community's simulator adds every torque: the passive joint is
#: never perturbed) or ``both`` (an external push, as with a stick, acts on both joints).
PERTURBED_JOINTS = ("both", "actuated")

#: Model-parameter criteria of the paper: (name, parameter, relative?, low, high).
_MODEL = (("m1r1", "r1", True, 0.75, 1.25), ("m2r2", "r2", True, 0.75, 1.25),
          ("m2", "m2", True, 0.75, 1.25), ("I1", "I1", True, 0.75, 1.25),
          ("I2", "I2", True, 0.75, 1.25), ("Ir", "Ir", False, 0.0, 1e-4),
          ("b1", "b1", False, -0.1, 0.1), ("b2", "b2", False, -0.1, 0.1),
          ("cf1", "cf1", False, -0.2, 0.2), ("cf2", "cf2", False, -0.2, 0.2))


@dataclass(frozen=True)
class Criterion:
    """One robustness sweep.

    Parameters
    ----------
    name, category : str
        The criterion's name and the category it counts for.
    kind : str
        A registered criterion kind (:func:`.criteria.available_kinds`): ``model`` (vary
        ``quantity`` of the plant, ``relative`` to nominal or absolute), ``meas_noise_vel``
        (std on dq, rad/s), ``torque_noise`` (std on the active joint, N m),
        ``torque_response`` (k_resp), ``delay`` (s, full state) or ``perturbation``
        (``repetitions`` random pulse profiles, no values).
    values : tuple of float
        The swept values (in the kind's unit).
    quantity : str
        The model parameter of kind ``model``.
    relative : bool
        Kind ``model``: values are factors of the nominal value, else absolute.
    repetitions : int
        Runs per value (and variant).
    variants : tuple of str
        Registered filter names applied per value (``none``, ``lowpass``, ...); scores
        pool them.

    Raises
    ------
    OptionError
        For an unknown kind or variant, or a criterion its kind cannot run (missing values,
        a quantity that is no model parameter, ...).
    """

    name: str
    category: str
    kind: str
    values: tuple[float, ...] = ()
    quantity: str = ""
    relative: bool = False
    repetitions: int = 1
    variants: tuple[str, ...] = ("none",)

    def __post_init__(self) -> None:
        for key in ("name", "category"):
            if not isinstance(getattr(self, key), str) or not getattr(self, key):
                raise OptionError(f"criterion {key} must be a non-empty string, "
                                  f"got {getattr(self, key)!r}")
        reps = self.repetitions
        if isinstance(reps, bool) or not isinstance(reps, (int, np.integer)) or reps < 1:
            raise OptionError(f"criterion {self.name!r}: repetitions must be a positive "
                              f"integer, got {reps!r}")
        if not self.variants or len(set(self.variants)) != len(self.variants):
            raise OptionError(f"criterion {self.name!r}: variants must be distinct filter "
                              f"names, got {self.variants!r}")
        unknown = [v for v in self.variants if v not in available_filters()]
        if unknown:
            raise OptionError(f"criterion {self.name!r}: unknown variant(s) {unknown}; "
                              f"known filters: {', '.join(available_filters())}")
        try:
            get_kind(self.kind).check(self)
        except OptionError as exc:
            if str(exc).startswith("criterion "):
                raise
            raise OptionError(f"criterion {self.name!r}: {exc}") from None

    @property
    def sweep(self) -> tuple[float, ...]:
        """The values its tasks take (one ``nan`` for a kind without values)."""
        return get_kind(self.kind).values(self)

    @property
    def n_runs(self) -> int:
        """The number of its tasks: values x repetitions x variants."""
        return len(self.sweep) * self.repetitions * len(self.variants)


@dataclass(frozen=True)
class Protocol(VersionedSpec):
    """A robustness protocol: nominal model, criteria, success rule, run settings.

    ``perturbed_joints`` (one of :data:`PERTURBED_JOINTS`) says where the perturbation
    pulses act. Data round trips (``to_dict``, ``from_dict``, ``from_yaml``, ``to_yaml``)
    and ``version`` come from :class:`~.spec.VersionedSpec`.
    """

    LATE_FIELDS = ("perturbed_joints",)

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
    perturbed_joints: str = "both"

    def __post_init__(self) -> None:
        if self.perturbed_joints not in PERTURBED_JOINTS:
            raise OptionError(f"protocol {self.name}: perturbed_joints must be one of "
                              f"{', '.join(PERTURBED_JOINTS)}, got {self.perturbed_joints!r}")
        check_choice(self.success_rule, SUCCESS_RULES, "success rule")
        if self.integrator not in INTEGRATORS:
            raise OptionError(f"protocol {self.name}: unknown integrator {self.integrator!r}; "
                              f"known: {', '.join(INTEGRATORS)}")
        if self.nominal_variant not in (0, 1, 2):
            raise OptionError(f"protocol {self.name}: nominal_variant must be 0, 1 or 2, got "
                              f"{self.nominal_variant!r}")
        names = [c.name for c in self.criteria]
        if len(set(names)) != len(names):
            raise OptionError(f"protocol {self.name}: duplicate criterion names")
        if "nominal" in names:
            raise OptionError(f"protocol {self.name}: 'nominal' is the name of the "
                              "unperturbed run, not of a criterion")
        for kind in dict.fromkeys(c.kind for c in self.criteria):
            get_kind(kind).check_protocol(self)

    @property
    def categories(self) -> tuple[str, ...]:
        """The criteria's categories, each once, in order."""
        seen: list[str] = []
        for c in self.criteria:
            if c.category not in seen:
                seen.append(c.category)
        return tuple(seen)

    @property
    def n_runs(self) -> int:
        """The number of tasks of all criteria (without the nominal run)."""
        return sum(c.n_runs for c in self.criteria)

    def settings_for(self, controller: str) -> RunSettings:
        """Run length and step of the controller ``controller`` (a name or plug-in spec).

        The protocol's own, or (``run=None``) the timing of the controller's record.
        """
        if self.run is not None:
            return self.run
        return controller_record(controller).timing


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


def _leaderboard(version: int, perturbed_joints: str = "actuated") -> Protocol:
    """The leaderboards' robustness protocols ``v1``, ``v2`` and ``v2-push``.

    ``v2`` perturbs through the actuation matrix as the community's simulator does,
    ``v2-push`` (``perturbed_joints="both"``) is pendulab's variant: the pulses act on both
    joints (SPEC.md 3), as a push with a stick.
    """
    crit = _model_criteria() + (
        Criterion("velocity_noise", "velocity_noise", "meas_noise_vel", _lin(0.0, 0.5),
                  repetitions=10),
        Criterion("torque_noise", "torque_noise", "torque_noise", _lin(0.0, 1.1), repetitions=10),
        Criterion("torque_response", "torque_response", "torque_response", _lin(0.1, 2.0)),
        Criterion("delay", "delay", "delay", _lin(0.0, 0.04)),
    )
    if version == 2:
        crit += (Criterion("perturbation", "perturbation", "perturbation", repetitions=50),)
        name = "v2" if perturbed_joints == "actuated" else "v2-push"
        return Protocol(name, crit, "final", (0.35, 0.35, 1.0, 1.0),
                        run=RunSettings(10.0, 0.002), model="design_C.1/model_1.0",
                        perturbation={"n_per_joint": 3, "min_dist": 1.0, "s_range": (0.05, 0.1),
                                      "a_range": (0.5, 5.0)}, perturbed_joints=perturbed_joints)
    return Protocol("v1", crit, "reached", (0.1, 0.1, 0.5, 0.5), run=RunSettings(10.0, 0.002),
                    model="design_C.1/model_1.0")


PROTOCOLS = {"paper": _paper(), "v1": _leaderboard(1), "v2": _leaderboard(2),
             "v2-push": _leaderboard(2, "both")}


def get_protocol(name: str) -> Protocol:
    """A shipped protocol by name (``paper``, ``v1``, ``v2``, ``v2-push``)."""
    if name not in PROTOCOLS:
        raise OptionError(f"unknown protocol {name!r}; available: {', '.join(PROTOCOLS)}")
    return PROTOCOLS[name]


def load_protocol(name_or_path: str | os.PathLike[str] | Protocol) -> Protocol:
    """A shipped protocol by name, or the protocol of a YAML file (``.yml``/``.yaml``)."""
    if isinstance(name_or_path, Protocol):
        return name_or_path
    text = os.fspath(name_or_path)
    if text in PROTOCOLS:
        return PROTOCOLS[text]
    if text.endswith((".yml", ".yaml")) or Path(text).is_file():
        return Protocol.from_yaml(text)
    raise OptionError(f"unknown protocol {text!r}; available: {', '.join(PROTOCOLS)}, "
                      "or a YAML file")
