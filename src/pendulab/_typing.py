"""Type aliases of the package's annotations.

``FloatArray`` is what functions return (float64 arrays; shapes are in the docstrings);
arguments that accept anything array-like (lists, tuples, scalars) are ``ArrayLike``.
``ControllerLike`` is what runs a closed loop: ``controller(t, x) -> u`` (a
:class:`~pendulab.contracts.Controller` or any callable; ``reset()`` and ``compiled()``
are optional).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

__all__ = ["ArrayLike", "ControllerLike", "FloatArray", "PathLike", "SeedLike"]

ArrayLike: TypeAlias = npt.ArrayLike
FloatArray: TypeAlias = npt.NDArray[np.float64]
PathLike: TypeAlias = "str | os.PathLike[str]"
#: What ``numpy.random.SeedSequence`` accepts, or the sequence itself (None: fresh entropy).
SeedLike: TypeAlias = "int | Sequence[int] | np.random.SeedSequence | None"
#: A controller: time (s) and state (4,) (rad, rad/s) to the torques (2,) (N m).
ControllerLike: TypeAlias = Callable[[float, FloatArray], ArrayLike]
