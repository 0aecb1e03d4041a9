"""YAML reading and number formatting for pendulab's configuration files.

It lives here as ``params`` may import nothing else of the package; presets read through
it too.

One strict loader serves every YAML file the package reads (parameter sets, presets):

- numbers in exponent form without a decimal point (``6e-05``, as Python's ``repr``
  writes them) are floats, as in YAML 1.2; PyYAML's YAML 1.1 rules would read a string;
- a key given twice in one mapping is an error (the later value would silently win);
- undecodable bytes and syntax errors raise :class:`~pendulab.errors.DataFormatError`.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from ..errors import DataFormatError

__all__ = ["parse_yaml", "yaml_float"]

_BASE = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _StrictLoader(_BASE):  # type: ignore[misc,valid-type]  # base chosen at import
    """Safe loader with YAML 1.2 floats that refuses duplicate keys."""

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # <<: merged keys may be overridden
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                twice = key in seen
            except TypeError:  # e.g. a list as a key
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found an unhashable key {key!r}", key_node.start_mark) from None
            if twice:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found the key {key!r} twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                              _StrictLoader.construct_mapping)
# integers with an exponent (1e-05, 2E3): floats, checked after PyYAML's own int/float rules
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float",
                                    re.compile(r"^[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+$"),
                                    list("-+0123456789"))


def parse_yaml(data: bytes | str, source: str) -> Any:
    """Parse YAML ``data`` (bytes are decoded as UTF-8); ``source`` names it in errors."""
    try:
        text = data.decode("utf-8") if isinstance(data, bytes) else data
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a safe loader
    except UnicodeDecodeError as exc:
        raise DataFormatError(f"{source} is not UTF-8 text: {exc}") from None
    except yaml.YAMLError as exc:
        raise DataFormatError(f"{source} is not valid YAML: {_one_line(exc)}") from None


def _one_line(exc: yaml.YAMLError) -> str:
    """PyYAML's multi-line message as one line: the problem and where it is."""
    problem = getattr(exc, "problem", None)
    mark = getattr(exc, "problem_mark", None)
    if problem is None:
        return " ".join(str(exc).split())
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    context = getattr(exc, "context", None)
    return f"{problem}{where}" + (f" ({context})" if context else "")


def yaml_float(value: float) -> str:
    """``value`` as a YAML float that any YAML reader reads back exactly (``1.0e-05``)."""
    return yaml.safe_dump(float(value), default_flow_style=True).splitlines()[0]
