"""mkdocs hooks: the pages generated at build time, so they never go stale.

- ``commands/``: one page per ``pendulab`` command, from its argparse parser;
- ``api/``: one page per subpackage, its docstrings rendered by mkdocstrings (numpy style);
- ``gallery/``: one page per script in ``examples/`` with its code, printed output and
  figure. The figures come from ``PENDULAB_GALLERY_DIR/<example>/`` when an earlier run left
  them there (the tests' smoke runs do), else the hook runs the example (a smoke run unless
  ``PENDULAB_EXAMPLES_FAST=0``).
"""

from __future__ import annotations

import argparse
import functools
import logging
import os
import sys
import tempfile
from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT / "tools")]

import gallery  # noqa: E402

#: Subpackages in the API reference, in layer order.
API = ("contracts", "errors", "limits", "interrupts", "parallel", "params", "dynamics", "sim",
       "filters", "control", "trajopt", "roa", "sysid", "design", "benchmark", "tune",
       "hardware", "gym", "io", "viz")


class _DocstringStyle(logging.Filter):
    """Report griffe's docstring-style remarks as INFO.

    Strict mode fails on broken references and everything else mkdocs warns about, not on
    prose that the numpy parser cannot place.
    """

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno == logging.WARNING and "griffe" in record.name:
            record.levelno, record.levelname = logging.INFO, "INFO"
        return True


@functools.cache
def _subparsers() -> dict[str, argparse.ArgumentParser]:
    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal: fix it for the page
    from pendulab.cli.main import build_parser

    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: action.choices[a.dest] for a in action._choices_actions}


def _command_page(name: str, parser: argparse.ArgumentParser) -> str:
    rows = []
    for act in parser._actions:
        if isinstance(act, argparse._HelpAction):
            continue
        names = ", ".join(f"`{s}`" for s in act.option_strings) or f"`{act.dest}`"
        default = ("" if act.default in (None, argparse.SUPPRESS) or act.option_strings == []
                   else f"`{act.default}`")
        text = (act.help or "").replace("%(default)s", str(act.default)).replace("|", "\\|")
        if act.choices is not None and not isinstance(act, argparse._SubParsersAction):
            text += " (one of " + ", ".join(f"`{c}`" for c in act.choices) + ")"
        rows.append(f"| {names} | {default} | {text} |")
    table = "\n".join(["| option | default | meaning |", "| --- | --- | --- |", *rows])
    return (f"# pendulab {name}\n\n{parser.description or ''}\n\n"
            f"```text\n{parser.format_usage().strip()}\n```\n\n{table}\n\n"
            f"Generated from the parser at build time; `pendulab {name} --help` prints the "
            "same.\n")


def _gallery_runs(config) -> dict[str, gallery.Run | str]:
    """Each example's run, or why it has none.

    With ``PENDULAB_GALLERY_DIR`` the figures are taken from there (an example without one
    is shown without); otherwise each example runs here, as a smoke run unless
    ``PENDULAB_EXAMPLES_FAST=0``.
    """
    given = os.environ.get("PENDULAB_GALLERY_DIR")
    base = Path(given) if given else Path(tempfile.mkdtemp(prefix="pendulab-gallery-"))
    fast = os.environ.get("PENDULAB_EXAMPLES_FAST", "1") != "0"
    runs: dict[str, gallery.Run | str] = {}
    for path in gallery.examples():
        out = base / path.stem
        missing = gallery.missing_requirement(path.stem)
        if sorted(out.glob("*.png")):
            text = (out / "output.txt").read_text() if (out / "output.txt").is_file() else ""
            runs[path.stem] = gallery.Run(path.stem, sorted(out.glob("*.png")), text, 0.0)
        elif missing:
            runs[path.stem] = f"needs `{missing}` (not installed where these docs were built)"
        elif given:
            runs[path.stem] = "was not run for this build (`python examples/" + path.name + "`)"
        else:
            runs[path.stem] = gallery.run(path, out, fast=fast)
    return runs


def _example_page(path: Path, run: gallery.Run | str) -> str:
    import ast

    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    head, _, body = doc.partition("\n")
    parts = [f"# {head.strip()}\n", body.strip(), "",
             f"```bash\npython examples/{path.name}\n```\n"]
    if isinstance(run, str):
        parts.append(f"!!! note\n    No figure: this example {run}.\n")
    else:
        parts += [f"![{fig.stem}]({path.stem}-{fig.name})\n" for fig in run.figures]
        if run.output.strip():
            parts.append(f"```text\n{run.output.strip()}\n```\n")
    parts.append(f"```python\n{path.read_text().rstrip()}\n```\n")
    return "\n".join(parts)


def on_config(config):
    """Put the generated pages into the navigation (and demote griffe's style remarks)."""
    for handler in logging.getLogger("mkdocs").handlers:
        if not any(isinstance(f, _DocstringStyle) for f in handler.filters):
            handler.addFilter(_DocstringStyle())
    commands = [{"All commands": "commands/index.md"},
                *({name: f"commands/{name}.md"} for name in _subparsers())]
    examples = [{"Gallery": "gallery/index.md"},
                *({gallery.title(p): f"gallery/{p.stem}.md"} for p in gallery.examples())]
    api = [{f"pendulab.{sub}": f"api/{sub}.md"} for sub in API]
    generated = {"Commands": commands, "Examples": examples, "API reference": api}
    config["nav"] = [{k: generated.get(k, v)} if isinstance(v, str) and v.endswith("/")
                     else item for item in config["nav"] for k, v in item.items()]
    return config


def on_files(files: Files, config) -> Files:
    """Add the command, API and gallery pages (and the gallery's figures)."""
    def page(uri: str, text: str | bytes) -> None:
        files.append(File.generated(config, uri, content=text))

    parsers = _subparsers()
    for name, parser in parsers.items():
        page(f"commands/{name}.md", _command_page(name, parser))
    page("commands/index.md", "# Commands\n\n" + "\n".join(
        f"- [`pendulab {n}`]({n}.md): {p.description.split('.')[0] if p.description else ''}"
        for n, p in parsers.items()) + "\n")
    for sub in API:
        page(f"api/{sub}.md", f"# pendulab.{sub}\n\n::: pendulab.{sub}\n")
    runs = _gallery_runs(config)
    lines = ["# Examples\n", "Short scripts under `examples/`, each ending in a figure or a "
             "table; CI runs every one (a smoke run) and builds this gallery from them.\n"]
    for path in gallery.examples():
        run = runs[path.stem]
        page(f"gallery/{path.stem}.md", _example_page(path, run))
        lines.append(f"- [{gallery.title(path)}]({path.stem}.md)")
        if not isinstance(run, str):
            for fig in run.figures:
                page(f"gallery/{path.stem}-{fig.name}", fig.read_bytes())
    page("gallery/index.md", "\n".join(lines) + "\n")
    return files
