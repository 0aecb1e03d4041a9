"""Type aliases of the package's annotations.

``FloatArray`` is what functions return (float64 arrays; shapes are in the docstrings);
arguments that accept anything array-like (lists, tuples, scalars) are ``ArrayLike``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

__all__ = ["ArrayLike", "FloatArray", "PathLike", "SeedLike"]

ArrayLike: TypeAlias = npt.ArrayLike
FloatArray: TypeAlias = npt.NDArray[np.float64]
PathLike: TypeAlias = "str | os.PathLike[str]"
#: What ``numpy.random.SeedSequence`` accepts, or the sequence itself (None: fresh entropy).
SeedLike: TypeAlias = "int | Sequence[int] | np.random.SeedSequence | None"
