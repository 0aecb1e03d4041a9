"""pendulab: the dual-purpose acrobot/pendubot double pendulum platform.

Subpackages: :mod:`~pendulab.params` (model parameters), :mod:`~pendulab.dynamics`
(equations of motion), :mod:`~pendulab.sim` (simulation), :mod:`~pendulab.filters`,
:mod:`~pendulab.control`, :mod:`~pendulab.trajopt`, :mod:`~pendulab.roa`,
:mod:`~pendulab.sysid`, :mod:`~pendulab.design`, :mod:`~pendulab.benchmark`,
:mod:`~pendulab.hardware`, :mod:`~pendulab.io`, :mod:`~pendulab.viz`.
"""

import hashlib as _hashlib
import os as _os
import sys as _sys
from pathlib import Path as _Path


def _configure_numba_cache() -> None:
    """Point numba's on-disk cache at a folder keyed by this package's sources.

    numba checks only the file of the outermost compiled function; kernels inline functions
    from other modules (the equations, the integrators), and a stale cache after an edit
    there can crash. Keying the folder by every source file's size and time avoids that.
    An explicit ``NUMBA_CACHE_DIR`` wins.
    """
    if "NUMBA_CACHE_DIR" in _os.environ:
        return
    root = _Path(__file__).resolve().parent
    digest = _hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        st = path.stat()
        digest.update(f"{path.relative_to(root)}:{st.st_size}:{st.st_mtime_ns};".encode())
    base = _Path(_os.environ.get("PENDULAB_CACHE", _Path.home() / ".cache" / "pendulab"))
    folder = base / "numba" / digest.hexdigest()[:16]
    if not folder.exists():
        _prune_old_caches(folder.parent)
    _os.environ["NUMBA_CACHE_DIR"] = str(folder)
    if "numba" in _sys.modules:  # numba read its settings at import: make it read them again
        _sys.modules["numba"].core.config.reload_config()


def _prune_old_caches(parent: _Path, max_age_s: float = 86400.0) -> None:
    """Remove cache folders of other source versions unused for a day (best effort)."""
    import shutil
    import time

    if not parent.is_dir():
        return
    for old in parent.iterdir():
        try:
            if time.time() - old.stat().st_mtime > max_age_s:
                shutil.rmtree(old, ignore_errors=True)
        except OSError:
            pass


_configure_numba_cache()

from .errors import PendulabError  # noqa: E402
from .params import ModelParams, load  # noqa: E402

__version__ = "0.1.0"
__all__ = ["ModelParams", "PendulabError", "load", "__version__"]
