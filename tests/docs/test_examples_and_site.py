"""Every example runs (a smoke run) and ends in a figure; the site builds in strict mode.

The examples' figures go to one folder for the session, which the docs build then uses for
its gallery (so each example runs once). Wall times: ``pytest --durations=0``.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
import gallery  # noqa: E402

EXAMPLES = gallery.examples()
#: Examples whose smoke run is a test of their own (not run twice).
OWN_TESTS = {"train_sac_pendubot": "tests/gym/test_sac_example.py"}


@pytest.fixture(scope="session")
def gallery_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("gallery")


def test_there_are_examples():
    assert {"simulate_effects", "swingup", "roa_slices", "sysid_fit", "benchmark_small",
            "virtual_rig"} <= {p.stem for p in EXAMPLES}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_smoke_run_ends_in_a_figure(path, gallery_dir, request, monkeypatch):
    missing = gallery.missing_requirement(path.stem)
    if missing:
        pytest.skip(f"example {path.stem} needs {missing}")
    if path.stem in OWN_TESTS:
        pytest.skip(f"example {path.stem} has its own smoke test: {OWN_TESTS[path.stem]}")
    if path.stem == "sysid_fit":  # the real recordings (skips with the reason if absent)
        monkeypatch.setenv("PENDULAB_SHARED_DATA", str(request.getfixturevalue("shared_data")))
    run = gallery.run(path, gallery_dir / path.stem, fast=True)
    assert run.figures, f"{path.name} wrote no PNG into --out"
    assert all(f.stat().st_size > 5000 for f in run.figures)


def test_site_builds_in_strict_mode(gallery_dir, tmp_path):
    for module in ("mkdocs", "material", "mkdocstrings_handlers.python"):
        if importlib.util.find_spec(module.split(".")[0]) is None:
            pytest.skip(f"{module} is not installed (pip install -e '.[docs]')")
    env = dict(os.environ, PENDULAB_GALLERY_DIR=str(gallery_dir), PENDULAB_EXAMPLES_FAST="1",
               NO_MKDOCS_2_WARNING="1")
    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
                           str(ROOT / "mkdocs.yml"), "-d", str(site)], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-4000:]
    swingup = (site / "commands" / "swingup" / "index.html").read_text()
    assert "--no-animation" in swingup  # generated from the parser
    assert "Write an animation of the pendulum" in (site / "api" / "viz" / "index.html"
                                                     ).read_text()
    page = (site / "gallery" / "swingup" / "index.html").read_text()
    if list((gallery_dir / "swingup").glob("*.png")):  # the example ran in this session
        assert "swingup-swingup.png" in page
        assert (site / "gallery" / "swingup-swingup.png").is_file()
    else:  # run alone (-k): the page says the example was not run
        assert "was not run for this build" in page


def test_strict_build_fails_on_a_broken_reference(tmp_path):
    """The strictness the site relies on: a link to a missing page fails the build."""
    if importlib.util.find_spec("mkdocs") is None:
        pytest.skip("mkdocs is not installed (pip install -e '.[docs]')")
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "index.md").write_text("# x\n\nSee [the missing page](missing.md).\n")
    (tmp_path / "mkdocs.yml").write_text("site_name: x\n")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d",
                           str(tmp_path / "site")], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode != 0 and "missing.md" in proc.stderr
