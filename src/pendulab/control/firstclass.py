"""Compiled combinators over first-class policies: compiled once, cached on disk.

A combinator's kernel ``kernel(t, x, data, *parts)`` (a
:func:`numba.extending.register_jitable` function) evaluates its compiled parts, policies
``(t, x, data) -> (u1, u2)`` or conditions ``(t, x, data) -> bool``
(:data:`~pendulab.dynamics.kernels.POLICY_TYPE`, ``CONDITION_TYPE``). Compiled with the parts
typed as first-class functions, the kernel is the same machine code for any parts, so numba
caches it on disk (``NUMBA_CACHE_DIR``) and every later process loads it; a process compiles
only a small closure binding the parts (:func:`bind_parts`). The switching controller and
the blended handover are built this way.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numba
from numba.core.errors import NumbaError

from ..dynamics.kernels import POLICY_TYPE

__all__ = ["typed_kernel", "bind_parts"]

#: A compiled policy's function: ``fn(t, x_tuple, data) -> (u1, u2)``.
_Policy = Callable[..., tuple[float, float]]


@functools.cache
def typed_kernel(kernel: Callable[..., Any], part_types: tuple[Any, ...]) -> Any:
    """``kernel`` compiled (or loaded from numba's disk cache) for first-class parts.

    Parameters
    ----------
    kernel : callable
        ``kernel(t, x, data, *parts) -> (u1, u2)``, a ``register_jitable`` function.
    part_types : tuple of numba FunctionType
        The type of each part (``POLICY_TYPE``, ``CONDITION_TYPE``).

    Returns
    -------
    numba dispatcher
        Compiled for ``POLICY_TYPE``'s arguments followed by the parts, ``cache=True``.
    """
    sig = POLICY_TYPE.signature
    return numba.njit(sig.return_type(*sig.args, *part_types), cache=True)(kernel)


@functools.cache
def bind_parts(kernel: Callable[..., Any], parts: tuple[Callable[..., Any], ...],
               part_types: tuple[Any, ...]) -> _Policy:
    """The compiled policy ``(t, x, data) -> kernel(t, x, data, *parts)`` (one per parts).

    Parameters
    ----------
    kernel : callable
        As :func:`typed_kernel`'s.
    parts : tuple of compiled functions
        One to three: the compiled parts (numba dispatchers).
    part_types : tuple of numba FunctionType
        Their types, as :func:`typed_kernel`'s.

    Returns
    -------
    callable
        A small closure over the cached :func:`typed_kernel` when the parts fit their
        types (the process compiles only the closure); else ``kernel`` specialised on the
        parts (compiled in each process, the same results).

    Raises
    ------
    ValueError
        If ``parts`` is not one to three functions, or its length is not ``part_types``'.
    """
    if len(parts) != len(part_types) or len(parts) not in (1, 2, 3):
        raise ValueError(f"bind_parts binds one to three parts with their types, got "
                         f"{len(parts)} parts and {len(part_types)} types")
    typed = typed_kernel(kernel, part_types)
    if len(parts) == 1:
        only, = parts

        @numba.njit
        def bound1(t, x, data):
            return typed(t, x, data, only)

        @numba.njit
        def specialised1(t, x, data):
            return kernel(t, x, data, only)

        bound, specialised = bound1, specialised1
    elif len(parts) == 2:
        first, second = parts

        @numba.njit
        def bound2(t, x, data):
            return typed(t, x, data, first, second)

        @numba.njit
        def specialised2(t, x, data):
            return kernel(t, x, data, first, second)

        bound, specialised = bound2, specialised2
    else:
        first, second, third = parts

        @numba.njit
        def bound3(t, x, data):
            return typed(t, x, data, first, second, third)

        @numba.njit
        def specialised3(t, x, data):
            return kernel(t, x, data, first, second, third)

        bound, specialised = bound3, specialised3
    try:
        bound.compile(POLICY_TYPE.signature.args)
        return bound  # type: ignore[no-any-return]
    except NumbaError:
        return specialised  # type: ignore[no-any-return]
