"""The code style checks of CI: ruff (lint and docstrings) and mypy (types).

Both read their configuration from ``pyproject.toml``; see ``docs/contributing.md``.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(tool: str, *args: str, timeout: float) -> subprocess.CompletedProcess[str]:
    if importlib.util.find_spec(tool) is None:
        pytest.skip(f"{tool} is not installed (pip install -e '.[test]')")
    if not (ROOT / "pyproject.toml").is_file():
        pytest.skip("not run from a source checkout (no pyproject.toml)")
    return subprocess.run([sys.executable, "-m", tool, *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def test_ruff_is_clean():
    done = _run("ruff", "check", "--no-cache", "src", "tests", timeout=120)
    assert done.returncode == 0, f"ruff check src tests:\n{done.stdout}{done.stderr}"


def test_mypy_is_clean():
    # the files and per-module settings are in pyproject.toml ([tool.mypy])
    done = _run("mypy", "--config-file", "pyproject.toml", timeout=600)
    assert done.returncode == 0, f"mypy:\n{done.stdout}{done.stderr}"
    assert "Success" in done.stdout
