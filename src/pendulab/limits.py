"""Upper bounds on the sizes that user options multiply.

A resampling rate times a recording's length, a run length over a step, a grid squared, a
population: each sets how much memory (or how many processes) a command takes. A size beyond
its bound is refused by :func:`check_size` with one clear line, before anything is allocated,
instead of growing until the kernel kills the process.
"""

from __future__ import annotations

import math

from .errors import OptionError

__all__ = ["MAX_SAMPLES", "MAX_RUNS", "MAX_POINTS", "MAX_POPSIZE", "MAX_WORKERS",
           "check_size"]

#: Time samples of one run, trajectory or recording (5e6: 83 min at 1 kHz; ~0.5 GB of columns).
MAX_SAMPLES = 5_000_000
#: Simulations of one command (a tuning budget, verification runs, sampled start states).
MAX_RUNS = 1_000_000
#: Sampled points of one estimate (e.g. the ellipsoid samples of najafi's ROA method).
MAX_POINTS = 10_000_000
#: Candidates of one CMA-ES generation.
MAX_POPSIZE = 10_000
#: Local worker processes.
MAX_WORKERS = 256


def check_size(size: float, limit: int, what: str, cause: str) -> int:
    """``size`` as an int, or :class:`OptionError` if it is not finite or above ``limit``.

    Parameters
    ----------
    size : the number of items the options give (may be a float product).
    limit : the largest accepted number.
    what : the items, plural, e.g. ``"samples"``.
    cause : the options responsible, e.g. ``"--fs 1e7 over 12.5 s"``.

    Returns
    -------
    int
        ``size`` rounded down.
    """
    if not math.isfinite(size) or size > limit:
        shown = f"{size:.3g}" if math.isfinite(size) else str(size)
        raise OptionError(f"{cause} gives {shown} {what}, more than the limit of {limit:,}")
    return int(size)
