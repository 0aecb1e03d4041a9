"""A griffe extension: the Sphinx roles of pendulab's docstrings as mkdocs cross-references.

``:func:`~pendulab.sim.simulate``` becomes ``[`simulate`][pendulab.sim.simulate]`` (autorefs
checks it: a broken reference fails the strict build); a role whose target is relative
(``:meth:`compiled```) or private is kept as code, since autorefs cannot resolve it.
"""

from __future__ import annotations

import re

import griffe

_ROLE = re.compile(r":(?:func|meth|class|mod|attr|data|obj|exc|const):`(~?)([\w.]+)`")


def _replace(match: re.Match) -> str:
    tilde, target = match.groups()
    shown = target.rsplit(".", 1)[-1] if tilde else target
    if not target.startswith("pendulab.") or any(p.startswith("_") for p in target.split(".")):
        return f"`{shown}`"
    return f"[`{shown}`][{target}]"


class SphinxRoles(griffe.Extension):
    """Rewrite the roles in every docstring as it is loaded."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:  # noqa: D102
        if obj.docstring is not None:
            obj.docstring.value = _ROLE.sub(_replace, obj.docstring.value)
