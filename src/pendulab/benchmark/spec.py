"""Versioned specifications: a frozen dataclass that is data (dict, JSON, YAML) with a version.

:class:`VersionedSpec` gives the robustness protocols (:mod:`.protocol`) and the performance
protocols (:mod:`.performance`) one implementation of ``to_dict``/``from_dict``, the YAML
round trip and ``version`` (``name-<hash of the whole specification>``). Fields added to a
specification after protocols were published are listed in ``LATE_FIELDS``: they are written
only when they differ from their default, so the versions of the protocols from before them
stay what they were.
"""

from __future__ import annotations

import hashlib
import json
import os
import types
import typing
from dataclasses import MISSING, Field, asdict, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import yaml

from ..errors import OptionError
from ..params.yaml_format import parse_yaml

__all__ = ["VersionedSpec", "build_from_data"]

S = TypeVar("S", bound="VersionedSpec")


class VersionedSpec:
    """Mixin of a frozen dataclass with a ``name`` field: data round trips and a version."""

    #: Fields written by :meth:`to_dict` only when they differ from their default.
    LATE_FIELDS: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict[str, Any]:
        """The specification as plain data (the late fields only when not default)."""
        data: dict[str, Any] = asdict(self)  # type: ignore[call-overload]
        for f in fields(self):  # type: ignore[arg-type]
            if f.name in self.LATE_FIELDS and data[f.name] == _default(f):
                del data[f.name]
        return data

    @classmethod
    def from_dict(cls: type[S], data: dict[str, Any], source: str = "protocol") -> S:
        """The specification of :meth:`to_dict`.

        Also after a JSON or YAML round trip: lists become the tuples they were, so the
        version is the same. ``source`` names the data in messages.

        Raises
        ------
        OptionError
            Naming the key (``source: criteria[2].kind: ...``) for unknown or missing keys,
            wrong types and values the specification refuses.
        """
        return build_from_data(cls, data, source)

    @classmethod
    def from_yaml(cls: type[S], path: str | os.PathLike[str]) -> S:
        """The specification of a YAML file in the :meth:`to_dict` layout."""
        path = Path(path)
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise OptionError(f"cannot read protocol file {path}: {exc.strerror}") from None
        return cls.from_dict(parse_yaml(data, str(path)), str(path))

    def to_yaml(self, path: str | os.PathLike[str] | None = None) -> str:
        """The specification as YAML text, written to ``path`` if given.

        :meth:`from_yaml` reads it back with the same version.
        """
        text = yaml.safe_dump(json.loads(json.dumps(self.to_dict())), sort_keys=False,
                              default_flow_style=None, width=100)
        if path is not None:
            Path(path).write_text(text)
        return text

    @property
    def version(self) -> str:
        """``name-<hash>``: changes whenever anything in the specification changes."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=float)
        return f"{self.name}-{hashlib.sha256(text.encode()).hexdigest()[:12]}"  # type: ignore[attr-defined]

    def with_changes(self: S, **changes: Any) -> S:
        """A copy with the fields ``changes`` replaced (and checked again)."""
        return replace(self, **changes)  # type: ignore[type-var]


def _default(f: Field[Any]) -> Any:
    return f.default_factory() if f.default_factory is not MISSING else f.default


# --- building the dataclasses from plain data (JSON, YAML), by their field types ---------
def build_from_data(cls: Any, data: Any, source: str, path: str = "") -> Any:
    """``cls(**data)`` for a dataclass ``cls``, each value converted to its field's type.

    Raises
    ------
    OptionError
        For unknown, missing and ill-typed keys, naming them (``source: path: ...``).
    """
    where = f"{source}: {path}" if path else source
    if not isinstance(data, dict):
        raise OptionError(f"{where}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in fields(cls)]
    unknown = [k for k in data if k not in names]
    if unknown:
        raise OptionError(f"{where}: unknown key(s) {unknown}; known: {', '.join(names)}")
    missing = [f.name for f in fields(cls) if f.name not in data
               and f.default is MISSING and f.default_factory is MISSING]
    if missing:
        raise OptionError(f"{where}: missing key(s) {missing}")
    kwargs = {k: _convert(v, hints[k], source, f"{path}.{k}" if path else k)
              for k, v in data.items()}
    try:
        return cls(**kwargs)
    except OptionError as exc:
        raise OptionError(f"{where}: {exc}") from None


def _convert(value: Any, hint: Any, source: str, path: str) -> Any:
    """``value`` as the type ``hint``, or an :class:`OptionError` naming ``path``.

    The types: float, int, bool, str, dict, tuples, optionals and dataclasses.
    """
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _convert(value, inner, source, path)
    if is_dataclass(hint):
        return build_from_data(hint, value, source, path)
    where = f"{source}: {path}"
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise OptionError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            args = (args[0],) * len(value)
        elif len(value) != len(args):
            raise OptionError(f"{where}: expected {len(args)} entries, got {len(value)}")
        return tuple(_convert(v, a, source, f"{path}[{i}]")
                     for i, (v, a) in enumerate(zip(value, args)))
    if hint not in _SCALARS:
        raise TypeError(f"{where}: no conversion to {hint}")  # a field type to add here
    expected, ok = _SCALARS[hint]
    if not ok(value):
        raise OptionError(f"{where}: expected {expected}, got {value!r}")
    return float(value) if hint is float else value


#: Field types read from plain data: (what the error says, the test of a value).
_SCALARS = {float: ("a number", lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)),
            int: ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
            bool: ("true or false", lambda v: isinstance(v, bool)),
            str: ("a string", lambda v: isinstance(v, str)),
            dict: ("a mapping", lambda v: isinstance(v, dict))}
