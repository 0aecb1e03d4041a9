"""The animation: frames at the playback rate, both links in their colours, torque and ghost."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from pendulab.cli.first_run import compile_notice, uncached
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.viz import animate
from pendulab.viz.render import GHOST_COLOR, LINK_COLORS, TORQUE_COLOR, FrameRenderer


def _count(frame: np.ndarray, color: str, tol: int = 12) -> int:
    rgb = np.array(to_rgb(color)) * 255
    return int(np.sum(np.all(np.abs(frame.astype(int) - rgb) <= tol, axis=-1)))


def _has(frame: np.ndarray, color: str, tol: int = 12) -> bool:
    return _count(frame, color, tol) > 0


@pytest.fixture(scope="module")
def params():
    return load("M2.1")


def test_frame_shows_both_links_torque_and_ghost(params):
    r = FrameRenderer(params, (200, 200), ghost=True)
    x = np.array([0.6, 0.8, 0.0, 0.0])
    frame = r.frame(x, 1.0, np.array([0.0, 3.0]), x_ghost=np.array([-1.0, 0.5, 0, 0]))
    assert frame.shape == (200, 200, 3) and frame.dtype == np.uint8
    for color in (*LINK_COLORS, TORQUE_COLOR):
        assert _has(frame, color), color
    # no torque, no ghost: no arc and (nearly) no ghost pixels; the same canvas, same frame
    plain = r.frame(x, 1.0, np.zeros(2))
    assert not _has(plain, TORQUE_COLOR)
    assert _count(frame, GHOST_COLOR, 3) > 200 + 5 * _count(plain, GHOST_COLOR, 3)
    assert np.array_equal(plain, r.frame(x, 1.0, np.zeros(2)))


def test_gif_has_one_frame_per_tick_and_one_palette(params, tmp_path):
    t = np.linspace(0.0, 2.0, 1001)
    x = np.zeros((len(t), 4))
    x[:, 0] = np.pi * t / 2  # the shoulder turns half a turn
    u = np.column_stack([np.zeros_like(t), np.sin(t)])
    path = animate(params, t, x, tmp_path / "a.gif", u=u, x_des=x[::10], t_des=t[::10],
                   fps=10, size=120)
    with Image.open(path) as im:
        assert im.n_frames == 21  # 0, 0.1, ..., 2.0 s
        assert im.info["duration"] == 100
        im.seek(20)
        last = np.asarray(im.convert("RGB"))
    assert _has(last, LINK_COLORS[0], tol=30) and _has(last, LINK_COLORS[1], tol=30)


def test_bad_requests_are_one_clear_error(params, tmp_path):
    t, x = np.linspace(0, 1, 11), np.zeros((11, 4))
    with pytest.raises(OptionError, match=r"\.gif or \.mp4"):
        animate(params, t, x, tmp_path / "a.png")
    with pytest.raises(OptionError, match="fps"):
        animate(params, t, x, tmp_path / "a.gif", fps=0)
    with pytest.raises(OptionError, match="frame size"):
        FrameRenderer(params, (8, 8))


def test_first_run_notice_only_when_a_kernel_is_not_cached(tmp_path, monkeypatch, capsys):
    import importlib.util

    source = tmp_path / "fresh_kernel.py"  # a new source file: never cached before
    source.write_text("import numba\n\n@numba.njit(cache=True)\ndef twice(a):\n"
                      "    return 2 * a\n")
    spec = importlib.util.spec_from_file_location("fresh_kernel", source)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    twice = module.twice
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba" / "x"))  # the record's home

    assert uncached([twice]) == ["twice"]
    with compile_notice("job", [twice]) as cold:
        assert twice(2) == 4
    assert cold and "first run: compiling numba kernels" in capsys.readouterr().err
    assert (tmp_path / "numba" / "first-run-seconds.json").is_file()
    assert uncached([twice]) == []
    with compile_notice("job", [twice]) as cold:
        pass
    assert not cold and capsys.readouterr().err == ""
