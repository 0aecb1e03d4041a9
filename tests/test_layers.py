"""The import rules of the package's layers (docs/architecture.md), read from the sources.

Every ``import`` and ``from ... import`` of every module, at module level and inside
functions, is mapped to the unit it names (a subpackage such as ``sim``, a top-level module
such as ``contracts``, or the root package ``pendulab`` itself). A unit may import only
units of a strictly lower layer in :data:`LAYERS`; units of one layer never import each
other. A new subpackage must be placed in the table before its tests pass.
"""

from __future__ import annotations

import ast
import graphlib
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import pendulab

#: The layers, lowest first: a unit may import only units of a lower number.
LAYERS: dict[str, float] = {
    "errors": 0, "_typing": 0, "limits": 0.5,  # limits: bounds of user sizes (errors only)
    "params": 1, "io": 1, "parallel": 1, "contracts": 1, "interrupts": 1,
    "pendulab": 2, "dynamics": 2,  # "pendulab": the root package (curated API, __version__)
    "filters": 3, "trajopt": 3,
    "control": 4, "sim": 4, "hardware": 4,
    "roa": 5, "sysid": 5,
    "design": 6, "viz": 6,
    "gym": 6.5,  # gym renders through viz
    "benchmark": 7,
    "tune": 8,
    "cli": 9,
    "__main__": 10,  # ``python -m pendulab``: the command
}
#: Third-party packages only these units may import (anywhere in their modules).
ONLY_IN = {"matplotlib": {"viz", "cli"}}
#: Optional extras: imported inside functions or through ``errors.require``, never at module
#: level, so that ``import pendulab.x`` works without them.
EXTRAS = {"pydrake", "can", "dask", "distributed", "gymnasium", "stable_baselines3", "torch"}
#: Units whose function-level imports of other units need no ``# lazy:`` comment (the CLI
#: defers its imports so that ``pendulab --help`` and each command start fast).
LAZY_FREE = {"cli"}

SRC = Path(pendulab.__file__).resolve().parent
UNITS = {p.stem for p in SRC.glob("*.py") if p.stem != "__init__"} | {
    p.name for p in SRC.iterdir() if (p / "__init__.py").is_file()}


@dataclass(frozen=True)
class Import:
    """One imported module: its dotted name, line, and whether inside a function."""

    target: str
    line: int
    in_function: bool
    lazy_comment: bool


def module_name(path: Path) -> str:
    """The dotted module name of a source file under :data:`SRC`."""
    parts = path.resolve().relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def unit_of(module: str) -> str | None:
    """The unit of a dotted module name (``None`` outside the package)."""
    parts = module.split(".")
    if parts[0] != "pendulab":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in UNITS else "pendulab"


def _type_checking_only(node: ast.AST) -> bool:
    """Whether ``node`` is an ``if TYPE_CHECKING:`` block (its ``else`` runs as usual)."""
    if not isinstance(node, ast.If):
        return False
    test = node.test
    name = test.id if isinstance(test, ast.Name) else getattr(test, "attr", None)
    return name == "TYPE_CHECKING"


def imports_of(module: str, source: str, is_package: bool = False) -> list[Import]:
    """Every import in ``source`` of ``module``, relative ones resolved to absolute names."""
    package = module if is_package else module.rpartition(".")[0]
    lines = source.splitlines()
    found: list[Import] = []

    def add(target: str, node: ast.stmt, in_function: bool) -> None:
        near = lines[max(node.lineno - 2, 0):node.lineno]
        found.append(Import(target, node.lineno, in_function, any("# lazy:" in x for x in near)))

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if _type_checking_only(child):  # annotations only: never imported at run time
                visit(ast.Module(body=child.orelse, type_ignores=[]), in_function)
                continue
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.Import):
                for alias in child.names:
                    add(alias.name, child, in_function)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[:len(package.split(".")) - child.level + 1]
                    base_name = ".".join(base)
                    if child.module:
                        add(f"{base_name}.{child.module}", child, in_function)
                    else:  # from .. import a, b: each name may be a module
                        for alias in child.names:
                            add(f"{base_name}.{alias.name}", child, in_function)
                elif child.module == "pendulab":
                    for alias in child.names:
                        add(f"pendulab.{alias.name}", child, in_function)
                else:
                    add(child.module or "", child, in_function)
            visit(child, inner)

    visit(ast.parse(source), False)
    return found


def violations(module: str, source: str, filename: str, is_package: bool = False) -> list[str]:
    """The broken import rules of one module, one message each (file, line, rule)."""
    me = unit_of(module)
    out = []
    if me not in LAYERS:
        return [f"{filename}:1: unit {me!r} has no layer: add it to LAYERS in "
                f"tests/test_layers.py (and to docs/architecture.md)"]
    for imp in imports_of(module, source, is_package):
        top = imp.target.split(".")[0]
        where = f"{filename}:{imp.line}:"
        if top in ONLY_IN and me not in ONLY_IN[top]:
            out.append(f"{where} {top} may be imported only in {sorted(ONLY_IN[top])}, "
                       f"not in {me}")
        if top in EXTRAS and not imp.in_function:
            out.append(f"{where} the optional extra {top} is imported at module level; "
                       f"import it inside the function (or with errors.require)")
        them = unit_of(imp.target)
        if them is None or them == me:
            continue
        if them not in LAYERS:
            out.append(f"{where} {imp.target}: unit {them!r} has no layer in LAYERS")
        elif LAYERS[them] >= LAYERS[me]:
            out.append(f"{where} {me} (layer {LAYERS[me]}) imports {imp.target} "
                       f"({them}, layer {LAYERS[them]}): a unit may import only lower layers")
        elif imp.in_function and me not in LAZY_FREE and not imp.lazy_comment:
            out.append(f"{where} {imp.target} is imported inside a function: import it at "
                       f"module level, or say why not in a '# lazy: reason' comment")
    return out


def unit_graph(sources: dict[str, tuple[str, bool]]) -> dict[str, set[str]]:
    """Which units each unit imports, from ``{module: (source, is_package)}``."""
    graph: dict[str, set[str]] = {}
    for module, (source, is_package) in sources.items():
        me = unit_of(module)
        deps = graph.setdefault(me, set())
        for imp in imports_of(module, source, is_package):
            them = unit_of(imp.target)
            if them is not None and them != me:
                deps.add(them)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the graph ``{unit: imported units}`` (first node repeated), or ``None``."""
    try:
        tuple(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as exc:
        return list(exc.args[1])
    return None


def _package_sources() -> dict[str, tuple[str, bool]]:
    return {module_name(p): (p.read_text(encoding="utf-8"), p.name == "__init__.py")
            for p in sorted(SRC.rglob("*.py"))}


# -- the package obeys the rules --------------------------------------------------------------


def test_every_unit_has_a_layer():
    assert UNITS | {"pendulab"} == set(LAYERS), "LAYERS must list exactly the package's units"


def test_no_module_imports_a_higher_layer():
    found = []
    for path in sorted(SRC.rglob("*.py")):
        found += violations(module_name(path), path.read_text(encoding="utf-8"),
                            str(path.relative_to(SRC.parent.parent)), path.name == "__init__.py")
    assert not found, "\n".join(found)


def test_no_cycle_between_units():
    cycle = find_cycle(unit_graph(_package_sources()))
    assert cycle is None, f"import cycle between units: {' -> '.join(cycle)}"


def test_contracts_import_only_numpy_and_errors():
    source = (SRC / "contracts.py").read_text(encoding="utf-8")
    outside = {imp.target.split(".")[0] for imp in imports_of("pendulab.contracts", source)
               if unit_of(imp.target) is None} - set(sys.stdlib_module_names) - {"__future__"}
    inside = {unit_of(imp.target) for imp in imports_of("pendulab.contracts", source)} - {None}
    assert outside == {"numpy"} and inside == {"errors"}


# -- the checker catches what it should (synthetic modules) -----------------------------------


def test_relative_and_absolute_imports_resolve():
    source = ("from ..sim import simulate\nfrom . import lqr\nimport pendulab.hardware.codec\n"
              "from .. import __version__, params\nfrom pendulab import viz\n")
    targets = [i.target for i in imports_of("pendulab.control.fake", source)]
    assert targets == ["pendulab.sim", "pendulab.control.lqr", "pendulab.hardware.codec",
                       "pendulab.__version__", "pendulab.params", "pendulab.viz"]
    assert [unit_of(t) for t in targets] == ["sim", "control", "hardware", "pendulab", "params",
                                             "viz"]
    in_package = imports_of("pendulab.control", "from .lqr import x\n", is_package=True)
    assert in_package[0].target == "pendulab.control.lqr"


@pytest.mark.parametrize("module, source, expected", [
    ("pendulab.trajopt.fake", "import numpy\nfrom ..sim import simulate\n",
     "fake.py:2: trajopt (layer 3) imports pendulab.sim (sim, layer 4)"),
    ("pendulab.sim.fake", "from ..hardware.codec import encode_reply\n",
     "fake.py:1: sim (layer 4) imports pendulab.hardware.codec (hardware, layer 4)"),
    ("pendulab.control.fake", "def f():\n    import pendulab.tune\n",
     "fake.py:2: control (layer 4) imports pendulab.tune (tune, layer 8)"),
    ("pendulab.dynamics.fake", "class A:\n    def f(self):\n        from pendulab import cli\n",
     "fake.py:3: dynamics (layer 2) imports pendulab.cli (cli, layer 9)"),
    ("pendulab.params.fake", "from .. import __version__\n",
     "fake.py:1: params (layer 1) imports pendulab.__version__ (pendulab, layer 2)"),
    ("pendulab.benchmark.fake", "def f():\n    from ..viz import plot_result\n",
     "fake.py:2: pendulab.viz is imported inside a function"),
    ("pendulab.sim.fake", "import matplotlib.pyplot as plt\n",
     "fake.py:1: matplotlib may be imported only in ['cli', 'viz'], not in sim"),
    ("pendulab.hardware.fake", "import can\n",
     "fake.py:1: the optional extra can is imported at module level"),
    ("pendulab.viz.fake", "if TYPE_CHECKING:\n    pass\nelse:\n    from ..cli import main\n",
     "fake.py:4: viz (layer 6) imports pendulab.cli (cli, layer 9)"),
])
def test_a_planted_violation_is_reported(module, source, expected):
    found = violations(module, source, "fake.py")
    assert len(found) == 1 and expected in found[0], found


def test_a_unit_without_a_layer_is_reported(monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "UNITS", UNITS | {"newpkg"})
    assert violations("pendulab.newpkg.fake", "import numpy\n", "fake.py") == [
        "fake.py:1: unit 'newpkg' has no layer: add it to LAYERS in tests/test_layers.py "
        "(and to docs/architecture.md)"]
    found = violations("pendulab.sim.fake", "from ..newpkg import x\n", "fake.py")
    assert found == ["fake.py:1: pendulab.newpkg: unit 'newpkg' has no layer in LAYERS"]


@pytest.mark.parametrize("module, source", [
    ("pendulab.benchmark.fake", "def f():\n    # lazy: matplotlib only for figures\n"
                                "    from ..viz import plot_result\n"),
    ("pendulab.cli.fake", "def f():\n    from ..viz import plot_result\n"),
    ("pendulab.roa.fake", "def f():\n    from pydrake.solvers import MathematicalProgram\n"),
    ("pendulab.control.fake", "from ..contracts import Controller\nfrom .lqr import lqr\n"),
    ("pendulab.viz.fake", "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                          "    from ..benchmark.result import BenchmarkResult\n"),
])
def test_allowed_imports_pass(module, source):
    assert violations(module, source, "fake.py") == []


def test_a_planted_cycle_is_found():
    cycle = find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}})
    assert cycle[0] == cycle[-1] and sorted(cycle[1:]) == ["a", "b", "c"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None
    sources = {"pendulab.sim.x": ("from ..hardware import y\n", False),
               "pendulab.hardware.y": ("from ..sim import x\n", False)}
    assert set(find_cycle(unit_graph(sources))) == {"sim", "hardware"}
