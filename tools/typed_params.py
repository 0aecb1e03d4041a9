"""Count annotated parameters and return types of the public functions under ``src/pendulab``.

Issue 16 item 4 tracks this figure: ``python3 tools/typed_params.py [PACKAGE ...]`` prints, per
package, the public functions' parameters with an annotation (``self``/``cls`` excluded) and
the functions with a return annotation. A function is public when neither its name nor an
enclosing class's or module's name starts with ``_`` (dunder methods count as public).
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "pendulab"


def _public(name: str) -> bool:
    return not name.startswith("_") or (name.startswith("__") and name.endswith("__"))


def _count(tree: ast.AST, counts: Counter[str]) -> None:
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.ClassDef) and _public(node.name):
            _count(node, counts)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _public(node.name):
            a = node.args
            params = [*a.posonlyargs, *a.args, *a.kwonlyargs, *filter(None, [a.vararg, a.kwarg])]
            params = [p for p in params if p.arg not in ("self", "cls")]
            counts["params"] += len(params)
            counts["params typed"] += sum(p.annotation is not None for p in params)
            counts["functions"] += 1
            counts["returns typed"] += node.returns is not None


def main(packages: list[str]) -> None:
    """Print the counts per top-level package (or module) of ``pendulab``, then the total."""
    per: dict[str, Counter[str]] = {}
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        if any(not _public(part.removesuffix(".py")) for part in rel.parts[:-1]):
            continue
        key = rel.parts[0].removesuffix(".py")
        if packages and key not in packages:
            continue
        _count(ast.parse(path.read_text()), per.setdefault(key, Counter()))
    total: Counter[str] = sum(per.values(), Counter())
    for key, c in [*sorted(per.items()), ("TOTAL", total)]:
        print(f"{key:12s} params typed {c['params typed']:4d}/{c['params']:4d}   "
              f"returns typed {c['returns typed']:4d}/{c['functions']:4d}")


if __name__ == "__main__":
    main(sys.argv[1:])
