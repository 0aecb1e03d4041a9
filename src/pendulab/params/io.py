"""Flat-YAML load/save of parameters and the shipped parameter sets."""

from __future__ import annotations

import functools
import os
import re
from importlib import resources
from importlib.abc import Traversable
from pathlib import Path
from typing import Any

from ..errors import DataFormatError, ParameterError
from .model import FILE_KEYS, PHYSICAL_KEYS, ModelParams
from .yaml_format import parse_yaml, yaml_float

__all__ = ["load", "from_dict", "to_yaml", "yaml_text", "available", "design_model", "ALIASES"]

#: Short names of the paper's models.
ALIASES = {"M1": "design_A.0/model_2.0", "M2": "design_C.0/model_3.0"}
_VARIANT = re.compile(r"^(?P<base>.+/model_\d+)\.(?P<v>[012])$")
_DEFAULTS = {"Ir": 0.0, "gr": 6.0, "b1": 0.0, "b2": 0.0, "cf1": 0.0, "cf2": 0.0, "g": 9.81,
             "tl1": 6.0, "tl2": 6.0}


def from_dict(data: dict, *, name: str = "", robot: str | None = None,
              strict: bool = True) -> ModelParams:
    """Build parameters from a flat mapping with the keys of :data:`FILE_KEYS`.

    The 8 geometric/mass keys are required; the others default to an ideal motor model
    (``Ir = b = cf = 0``, ``gr = 6``, ``g = 9.81``, limits 6 N m). An ``actuation`` key is
    allowed. ``strict`` rejects unknown keys (typos would otherwise be silently ignored).
    """
    if not isinstance(data, dict):
        raise DataFormatError(f"parameters {name!r}: expected a mapping of keys to numbers, "
                              f"got {type(data).__name__}")
    data = dict(data)
    actuation = data.pop("actuation", "full")
    unknown = sorted(set(data) - set(FILE_KEYS))
    if unknown and strict:
        raise ParameterError(f"parameters {name!r}: unknown keys {unknown}; "
                             f"expected keys {' '.join(FILE_KEYS)}")
    required = [k for k in PHYSICAL_KEYS if k not in _DEFAULTS]
    missing = [k for k in required if k not in data]
    if missing:
        raise ParameterError(f"parameters {name!r}: missing keys {missing}")
    values: dict[str, Any] = {k: data.get(k, _DEFAULTS.get(k)) for k in FILE_KEYS}
    params = ModelParams(**values, actuation=actuation, name=name)
    return params.with_robot(robot) if robot is not None else params


def _read_yaml(path: Path) -> dict:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file {path}: {exc.strerror}") from None
    return parse_yaml(data, f"parameter file {path}")


def _shipped_dir() -> Traversable:
    return resources.files("pendulab.params") / "sets"


def available() -> list[str]:
    """Names of the shipped parameter sets (with the ``.1``/``.2`` variants and aliases)."""
    names = []
    root = _shipped_dir()
    for design in sorted(p.name for p in root.iterdir() if p.is_dir()):
        for f in sorted(q.name for q in (root / design).iterdir() if q.name.endswith(".yml")):
            base = f"{design}/{f[:-4]}"
            names.append(base)
            stem = base.rsplit(".", 1)[0]
            names += [f"{stem}.1", f"{stem}.2"]
    return sorted(ALIASES) + names


def load(name_or_path: str | os.PathLike, robot: str | None = None, *,
         variant: int | None = None, torque_limit: float | None = None) -> ModelParams:
    """Load a shipped parameter set or a flat-YAML file.

    Parameters
    ----------
    name_or_path : str or path
        ``"M1"``, ``"M2"``, ``"M1.1"``, ``"design_C.1/model_1.0"``,
        ``"design_A.0/model_2.1"``, ... or the path of a YAML file.
    robot : {"acrobot", "pendubot", "full"}, optional
        Sets the actuation and the passive joint's torque limit to 0.
    variant : {0, 1, 2}, optional
        1 for ``Ir = b = cf = 0``, 2 for ``Ir = cf = 0`` (overrides the name's).
    torque_limit : float, optional
        Limit of the active joint(s) in N m (default: the file's).

    Returns
    -------
    ModelParams
        Validated parameters; :class:`ParameterError` for an unknown set or a bad file.
    """
    text = os.fspath(name_or_path)
    path = Path(text)
    if path.suffix in (".yml", ".yaml") or path.is_file():
        if not path.is_file():
            raise ParameterError(f"parameter file {path} does not exist")
        params = from_dict(_read_yaml(path), name=path.stem)
        if variant is not None:
            params = _apply_variant(params, int(variant))
    else:
        params = _load_shipped(text, None if variant is None else int(variant))
    if robot is not None:
        params = params.with_robot(robot, torque_limit)
    elif torque_limit is not None:
        params = params.replace(tl1=torque_limit, tl2=torque_limit)
    return params


def _apply_variant(params: ModelParams, variant: int) -> ModelParams:
    if variant == 0:
        return params
    if variant == 1:
        return params.ideal()
    if variant == 2:
        return params.without_coulomb()
    raise ParameterError(f"unknown parameter variant {variant}; expected 0, 1 or 2")


def _load_shipped(name: str, override: int | None = None) -> ModelParams:
    """A shipped set by name; ``override`` replaces the name's variant (``M1.1`` -> ``.2``)."""
    key, variant, stated = name, 0, False  # stated: the name ends in its variant
    alias, _, suffix = name.partition(".")
    if alias in ALIASES:
        key = ALIASES[alias]
        if suffix:
            if suffix not in ("0", "1", "2"):
                raise ParameterError(f"unknown variant .{suffix} of {alias}; use .0, .1 or .2")
            variant, stated = int(suffix), True
    else:
        match = _VARIANT.match(name)
        if match:
            key, variant, stated = f"{match['base']}.0", int(match["v"]), True
    if override is not None and override != variant:  # the name states the variant it holds
        variant = override
        name = f"{name[:-1]}{override}" if stated else f"{name}.{override}"
    params = from_dict(_shipped_values(key, name), name=name)
    return _apply_variant(params, variant)


@functools.cache
def _shipped_values_cached(key: str) -> dict | None:
    resource = _shipped_dir() / f"{key}.yml"
    if not resource.is_file():
        return None
    return parse_yaml(resource.read_bytes(), f"shipped parameter set {key}")


def _shipped_values(key: str, name: str) -> dict:
    """The values of a shipped set (parsed once per process)."""
    values = _shipped_values_cached(key)
    if values is None:
        raise ParameterError(f"unknown parameter set {name!r}; available: {', '.join(available())}")
    return dict(values)


def yaml_text(params: ModelParams) -> str:
    """``params`` as flat YAML text (the community's layout plus ``actuation``).

    Floats are written so that any YAML reader reads them back exactly.
    """
    lines = [f"{k}: {yaml_float(getattr(params, k))}" for k in FILE_KEYS]
    lines.append(f"actuation: {params.robot}")
    return "\n".join(lines) + "\n"


def to_yaml(params: ModelParams, path: str | os.PathLike) -> Path:
    """Write ``params`` as a flat YAML file (see :func:`yaml_text`)."""
    path = Path(path)
    path.write_text(yaml_text(params))
    return path


def design_model(l1: float, l2: float, robot: str = "acrobot", mass: float = 0.6,
                 torque_limit: float = 6.0) -> ModelParams:
    """The design-study model of SPEC.md 7: point masses ``r = l``, ``I = m l^2``, ideal motors.

    Parameters
    ----------
    l1, l2 : float
        Link lengths (m).
    robot : {"acrobot", "pendubot", "full"}
        The actuation.
    mass : float
        Mass of each link (kg).
    torque_limit : float
        Limit of the active joint(s) (N m).
    """
    params = ModelParams(m1=mass, m2=mass, l1=l1, l2=l2, r1=l1, r2=l2, I1=mass * l1 ** 2,
                         I2=mass * l2 ** 2, Ir=0.0, tl1=torque_limit, tl2=torque_limit,
                         name=f"design(l1={l1:.3g}, l2={l2:.3g})")
    return params.with_robot(robot)

