"""Controllers by name: one :class:`ControllerRecord` per controller.

A record holds what every command needs to know about a controller: its factory
``factory(params, **options) -> controller``, a one-line help, whether it tracks a nominal
trajectory, its start state, its run settings, its accepted options and its presets. The
package registers its controllers on import (:func:`register`); plug-ins come from the
entry-point group ``pendulab.controllers`` or from a spec ``package.module:attr`` /
``path/to/file.py:attr`` given wherever a controller name is accepted
(:func:`controller_record` resolves both; see ``docs/control.md``).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import inspect
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar, cast

from .._typing import ControllerLike
from ..dynamics.compensation import COMPENSATION_MODES
from ..errors import ControllerError, OptionError, PendulabError
from ..params import ModelParams

__all__ = ["ControllerRecord", "RunSettings", "RigSettings", "RIG_ESTIMATORS", "register",
           "register_record", "make_controller", "available_controllers", "controller_record",
           "registered_names", "ENTRY_POINT_GROUP", "HANGING_START", "DEFAULT_TIMING", "DEFAULT_DT"]

_Factory = TypeVar("_Factory", bound=Callable[..., Any])

#: Entry-point group of plug-in controllers.
ENTRY_POINT_GROUP = "pendulab.controllers"
#: Start state of a record that names none: hanging at rest.
HANGING_START = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RunSettings:
    """Length and step of the runs of one controller (s)."""

    t_final: float
    dt: float


#: Estimators a record's rig settings may name (``pendulab rig run --estimator``).
RIG_ESTIMATORS = ("none", "kalman")
#: The keywords of the estimator (:class:`~pendulab.control.estimation.UprightEstimator`).
_ESTIMATOR_KEYS = ("box", "R_meas", "Q_proc")


@dataclass(frozen=True)
class RigSettings:
    """How ``pendulab rig run`` runs a controller by default.

    These are the rig's settings, which no simulation command reads (the study, the
    benchmarks and ``simulate`` keep theirs).

    ``estimator``: ``"kalman"`` feeds the controller a Kalman estimate near the upright
    (:class:`~pendulab.control.estimation.UprightEstimator`), ``"none"`` the readings; or
    one of them per robot (``{"pendubot": "kalman"}``; a robot not named: ``"none"``);
    ``options``: controller options per robot (``{"pendubot": {"lqr_Q": ...}}``), under the
    user's ``--controller-options``; ``estimator_options``: the estimator's keywords per
    robot (e.g. ``Q_proc`` of :class:`~pendulab.control.estimation.UprightEstimator`).
    """

    estimator: str | Mapping[str, str] = "none"
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    estimator_options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        named = self.estimator.values() if isinstance(self.estimator, Mapping) \
            else [self.estimator]
        for name in named:
            if name not in RIG_ESTIMATORS:
                raise OptionError(f"rig estimator must be one of {', '.join(RIG_ESTIMATORS)}, "
                                  f"got {name!r}")
        bad = sorted({k for o in self.estimator_options.values() for k in o} - set(_ESTIMATOR_KEYS))
        if bad:
            raise OptionError(f"unknown estimator option(s) {', '.join(bad)}; known: "
                              f"{', '.join(_ESTIMATOR_KEYS)}")

    def estimator_for(self, robot: str) -> str:
        """The estimator on the rig for ``robot`` (one of :data:`RIG_ESTIMATORS`)."""
        if isinstance(self.estimator, Mapping):
            return str(self.estimator.get(robot, "none"))
        return self.estimator

    def options_for(self, robot: str) -> dict[str, Any]:
        """The controller options on the rig for ``robot`` (a copy)."""
        return dict(self.options.get(robot, {}))

    def estimator_options_for(self, robot: str) -> dict[str, Any]:
        """The estimator's keywords for ``robot`` (a copy)."""
        return dict(self.estimator_options.get(robot, {}))

    def to_dict(self) -> dict[str, Any]:
        """The settings as a JSON-ready mapping, for the run record."""
        return {"estimator": (dict(self.estimator) if isinstance(self.estimator, Mapping)
                              else self.estimator),
                "options": {r: dict(o) for r, o in self.options.items()},
                "estimator_options": {r: dict(o) for r, o in self.estimator_options.items()}}


#: Run settings of a record that names none, under protocols that time by controller.
DEFAULT_TIMING = RunSettings(10.0, 0.002)
#: Step of ``pendulab swingup`` for a record that names none (s).
DEFAULT_DT = 0.002


@dataclass(frozen=True)
class ControllerRecord:
    """Everything the commands need to know about one controller.

    Parameters
    ----------
    name : the name commands know it by (a plug-in's: its spec or entry-point name).
    factory : ``factory(params, **options) -> controller`` for the design model ``params``.
    help : one line for ``--help`` and the docs (default: the factory's first doc line).
    nominal : it tracks a nominal trajectory: the factory takes ``trajectory=`` (default
        the paper's iLQR swing-up), which ``pendulab swingup`` plots and the study computes
        once before its workers start.
    x0 : start state (4,) of its runs (benchmarks, ``swingup``, ``simulate``).
    timing : run length and step under protocols that time by controller (the paper's).
    dt : control step of ``pendulab swingup`` (s; the plant sub-stepped, at most 2 ms).
    options : accepted option names; ``None`` derives them from the factory's keyword
        parameters (a factory taking ``**options`` must declare them).
    presets : shipped preset files its defaults come from (``control/presets/<name>.yml``).
    friction_comp : the friction compensation it runs with under ``--friction-comp auto``
        (a mode of :data:`~pendulab.dynamics.compensation.COMPENSATION_MODES`; ``auto``:
        the paper's per robot).
    rig : :class:`RigSettings`, its defaults on a rig (``pendulab rig run`` only).
    model : the parameter set it is made for (a shipped trajectory's model), the default
        design model of ``pendulab check-controller``; ``None``: any model.
    compensated : options the commands (``swingup``, ``simulate``, ``rig run``) give the
        factory, under the user's, when the run compensates friction (the controller is then
        designed on the friction-free model and the plant differs from it by what the
        compensation leaves): :meth:`compensated_options`.
    """

    name: str
    factory: Callable
    help: str = ""
    nominal: bool = False
    x0: tuple[float, float, float, float] = HANGING_START
    timing: RunSettings = DEFAULT_TIMING
    dt: float = DEFAULT_DT
    options: tuple[str, ...] | None = None
    presets: tuple[str, ...] = ()
    friction_comp: str = "auto"
    rig: RigSettings = field(default_factory=RigSettings)
    model: str | None = None
    compensated: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not callable(self.factory):
            raise OptionError(f"controller {self.name!r}: the factory "
                              f"{type(self.factory).__name__} is not callable")
        x0 = tuple(float(v) for v in self.x0)
        if len(x0) != 4:
            raise OptionError(f"controller {self.name!r}: x0 must have 4 entries, got {len(x0)}")
        object.__setattr__(self, "x0", x0)
        if self.friction_comp not in COMPENSATION_MODES:
            raise OptionError(f"controller {self.name!r}: friction_comp must be one of "
                              f"{', '.join(COMPENSATION_MODES)}, got {self.friction_comp!r}")
        if not isinstance(self.rig, RigSettings):
            raise OptionError(f"controller {self.name!r}: rig must be a RigSettings, got "
                              f"{type(self.rig).__name__}")
        if not isinstance(self.timing, RunSettings):
            object.__setattr__(self, "timing", RunSettings(*self.timing))
        options = (_signature_options(self.name, self.factory) if self.options is None
                   else tuple(self.options))
        object.__setattr__(self, "options", options)
        unknown = sorted({k for o in self.rig.options.values() for k in o} - set(options))
        if unknown:
            raise OptionError(f"controller {self.name!r}: its rig settings name unknown "
                              f"option(s) {', '.join(unknown)}")
        unknown = sorted(set(self.compensated) - set(options))
        if unknown:
            raise OptionError(f"controller {self.name!r}: its compensated options name unknown "
                              f"option(s) {', '.join(unknown)}")
        if not self.help:
            doc = inspect.getdoc(self.factory) or ""
            object.__setattr__(self, "help", doc.strip().splitlines()[0] if doc.strip()
                               else "plug-in controller")

    def compensated_options(self, compensating: bool,
                            given: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The options a run adds to the ``given`` ones (the user's, which win).

        :attr:`compensated` without the ``given`` keys if ``compensating`` (the run compensates
        friction: ``FrictionCompensation.enabled``), else none.
        """
        given = given or {}
        return {k: v for k, v in self.compensated.items() if k not in given} if compensating \
            else {}

    def check_options(self, options: Mapping[str, Any]) -> None:
        """Raise :class:`OptionError` naming the known options if ``options`` has others."""
        known = cast(tuple[str, ...], self.options)  # never None after __post_init__
        unknown = [k for k in options if k not in known]
        if unknown:
            hint = (" (it tracks no nominal trajectory)" if "trajectory" in unknown
                    and not self.nominal else "")
            raise OptionError(f"controller {self.name!r} takes no option "
                              f"{', '.join(repr(k) for k in unknown)}{hint}; its options: "
                              f"{', '.join(known) or 'none'}")

    def build(self, params: ModelParams, **options: Any) -> ControllerLike:
        """The controller for the design model ``params`` (options checked first)."""
        self.check_options(options)
        try:
            controller = self.factory(params, **options)
        except PendulabError:
            raise
        except (TypeError, ValueError) as exc:  # bad option values
            raise OptionError(f"controller {self.name!r}: {type(exc).__name__}: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - a plug-in's code: one line, not a traceback
            raise ControllerError(f"controller {self.name!r}: the factory raised "
                                  f"{type(exc).__name__}: {exc}") from exc
        if not callable(controller) or isinstance(controller, (type, ControllerRecord)):
            raise ControllerError(f"controller {self.name!r}: the factory returned a "
                                  f"{type(controller).__name__}, not a controller (an object "
                                  "with reset() and __call__(t, x) -> u)")
        return controller


def _signature_options(name: str, factory: Callable) -> tuple[str, ...]:
    """The keyword parameters of ``factory`` after its first (the design model)."""
    try:
        params = list(inspect.signature(factory).parameters.values())
    except (TypeError, ValueError):
        raise OptionError(f"controller {name!r}: cannot read the factory's signature; declare "
                          "its options in the record (options=...)") from None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        raise OptionError(f"controller {name!r}: the factory takes **options; declare the "
                          "accepted names in its record (options=...)")
    keyword = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in params[1:] if p.kind in keyword)


_RECORDS: dict[str, ControllerRecord] = {}
_PLUGINS: dict[str, ControllerRecord] = {}  # spec strings and entry points already loaded
_ENTRY_POINTS: dict[str, importlib.metadata.EntryPoint] | None = None


def register_record(record: ControllerRecord) -> ControllerRecord:
    """Register ``record`` under its name (replacing a record of the same name)."""
    _RECORDS[record.name] = record
    return record


def register(name: str, help: str = "", **fields: Any) -> Callable[[_Factory], _Factory]:
    """Decorator registering ``factory(params, **options)`` under ``name``.

    ``fields`` are the other :class:`ControllerRecord` fields (``nominal``, ``x0``,
    ``timing``, ...). The factory is returned unchanged.
    """

    def deco(factory: _Factory) -> _Factory:
        register_record(ControllerRecord(name, factory, help, **fields))
        return factory

    return deco


def _entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    global _ENTRY_POINTS
    if _ENTRY_POINTS is None:
        _ENTRY_POINTS = {ep.name: ep for ep in
                         importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}
    return _ENTRY_POINTS


def registered_names() -> tuple[str, ...]:
    """Names of the package's controllers and of the installed plug-ins (entry points)."""
    _load_builtins()
    return tuple(sorted(set(_RECORDS) | set(_entry_points())))


def available_controllers() -> dict[str, str]:
    """Registered names and their one-line descriptions (plug-ins: where they come from)."""
    _load_builtins()
    out = {name: record.help for name, record in _RECORDS.items()}
    for name, ep in _entry_points().items():
        out.setdefault(name, _PLUGINS[name].help if name in _PLUGINS else f"plug-in {ep.value}")
    return dict(sorted(out.items()))


def controller_record(name: str) -> ControllerRecord:
    """The record of a registered name, an entry point, or a plug-in spec.

    A spec is ``package.module:attr`` / ``path/to/file.py:attr`` (``attr``: a
    :class:`ControllerRecord` or a factory, which gets a record with the defaults).
    """
    _load_builtins()
    if not isinstance(name, str) or not name:
        raise OptionError(f"a controller name must be a non-empty string, got {name!r}")
    if name in _RECORDS:
        return _RECORDS[name]
    if name in _PLUGINS:
        return _PLUGINS[name]
    ep = _entry_points().get(name)
    if ep is not None:
        where = f"entry point {ENTRY_POINT_GROUP} {name} = {ep.value}"
        try:
            target = ep.load()
        except Exception as exc:  # noqa: BLE001 - a plug-in's import: one line
            raise OptionError(f"controller {name!r} ({where}) cannot be loaded: "
                              f"{type(exc).__name__}: {exc}") from None
        record = _as_record(name, target, where)
    elif ":" in name:
        record = _as_record(name, _load_spec(name), name)
    else:
        raise OptionError(f"unknown controller {name!r}; available: "
                          f"{', '.join(registered_names())}, or a plug-in "
                          "'package.module:factory' or 'path/to/file.py:factory'")
    _PLUGINS[name] = record
    return record


def make_controller(name: str, params: ModelParams, **options: Any) -> ControllerLike:
    """Build the controller ``name`` (a registered name or a plug-in spec) for ``params``.

    ``params`` is the design model; unknown ``options`` are refused.
    """
    return controller_record(name).build(params, **options)


def _as_record(name: str, target: object, where: str) -> ControllerRecord:
    if isinstance(target, ControllerRecord):
        return replace(target, name=name)
    if not callable(target) or isinstance(target, type):
        raise OptionError(f"controller plug-in {where}: {type(target).__name__} "
                          f"{target!r} is neither a ControllerRecord nor a factory function")
    return ControllerRecord(name, target)


def _load_spec(spec: str) -> object:
    """The object ``attr`` of a spec ``module:attr`` or ``file.py:attr``."""
    source, _, attr = spec.rpartition(":")
    if not source or not attr:
        raise OptionError(f"controller plug-in {spec!r}: expected 'package.module:factory' "
                          "or 'path/to/file.py:factory'")
    is_file = source.endswith(".py") or "/" in source or "\\" in source
    try:
        module = _import_file(source) if is_file else importlib.import_module(source)
    except PendulabError:
        raise
    except ModuleNotFoundError as exc:
        if exc.name and source.startswith(exc.name):
            raise OptionError(f"controller plug-in {spec!r}: no module {source!r}") from None
        raise OptionError(f"controller plug-in {spec!r}: importing {source} failed: "
                          f"{type(exc).__name__}: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - a plug-in's import: one line
        raise OptionError(f"controller plug-in {spec!r}: importing {source} failed: "
                          f"{type(exc).__name__}: {exc}") from None
    target: object = module
    for part in attr.split("."):
        if not hasattr(target, part):
            raise OptionError(f"controller plug-in {spec!r}: {source} has no attribute {attr!r}")
        target = getattr(target, part)
    return target


def _import_file(source: str) -> ModuleType:
    path = Path(source).expanduser().resolve()
    if not path.is_file():
        raise OptionError(f"controller plug-in file {source} does not exist")
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:8]
    module_name = f"pendulab_plugin_{path.stem}_{digest}"
    if module_name in sys.modules:
        return sys.modules[module_name]
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:  # e.g. a file without the .py suffix
        raise OptionError(f"controller plug-in file {source} cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # so classes defined there pickle and numba caches
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[module_name]
        raise
    return module


def _load_builtins() -> None:
    from . import builtin, community, fast_swingup, library, replan, rti, swingup  # noqa: F401  (register on import)
