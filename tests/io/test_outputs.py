import os

import pytest

from pendulab.errors import OptionError
from pendulab.io import staged
from pendulab.io.outputs import STAGING_PREFIX


def _files(folder):
    return {p.name: p.read_text() for p in folder.iterdir() if p.is_file()}


def test_a_successful_run_replaces_its_files_and_keeps_the_others(tmp_path):
    (tmp_path / "result.json").write_text("old")
    (tmp_path / "animation.gif").write_text("old")
    (tmp_path / "tasks.jsonl").write_text("checkpoint")
    with staged(tmp_path) as out:
        out.file("result.json").write_text("new")
        assert _files(tmp_path)["result.json"] == "old"  # nothing moves before the end
        out.discard("animation.gif", "result.json")  # written again: kept
        assert out.final(out.file("result.json")) == str(tmp_path / "result.json")
    assert _files(tmp_path) == {"result.json": "new", "tasks.jsonl": "checkpoint"}


def test_a_failed_run_leaves_the_previous_files(tmp_path):
    (tmp_path / "result.json").write_text("old")
    with pytest.raises(RuntimeError), staged(tmp_path) as out:
        out.file("result.json").write_text("new")
        out.file("figure.png").write_text("new")
        raise RuntimeError("boom")
    assert _files(tmp_path) == {"result.json": "old"}


def test_a_failed_run_leaves_no_new_folders(tmp_path):
    with pytest.raises(KeyboardInterrupt), staged(tmp_path / "a" / "b") as out:
        out.file("x").write_text("partial")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_keep_on_error_commits_what_was_recorded(tmp_path):
    with pytest.raises(RuntimeError), staged(tmp_path, keep_on_error=True) as out:
        out.file("experiment.csv").write_text("cycles")
        raise RuntimeError("after the run")
    assert _files(tmp_path) == {"experiment.csv": "cycles"}


def test_unusable_folders_are_refused_before_any_work(tmp_path):
    (tmp_path / "file").write_text("x")
    for path, message in ((tmp_path / "file", "exists and is not a directory"),
                          (tmp_path / "file" / "sub", "cannot create the directory"),
                          ("/proc", "the directory is not writable"), ("", "empty path")):
        with pytest.raises(OptionError, match=message), staged(path):
            pytest.fail("the block must not run")


def test_staging_folders_of_killed_processes_are_removed(tmp_path):
    dead = tmp_path / f"{STAGING_PREFIX}999999999-abc"
    mine = tmp_path / f"{STAGING_PREFIX}{os.getpid()}-abc"
    dead.mkdir()
    mine.mkdir()
    with staged(tmp_path):
        pass
    assert not dead.exists() and mine.exists()
