"""Compiled kernels of the 1 kHz control tick.

A control tick is a few hundred operations on 3- to 33-element arrays; in NumPy each
costs a call (about 1 us on the machines here): a tick in NumPy takes ~560 us.
The arithmetic of the hot paths (model terms, base estimation, compliances, the cQP's
assembly, the null-space projection) is therefore written as numba kernels that live
next to the concept they implement — each is the single implementation of it, the
NumPy paths are for the general (non-diagonal, non-tick) cases only.

``kernel`` is ``numba.njit`` with an on-disk cache (compiled once per machine, in the
package's ``__pycache__``) and ``nogil``. Set ``NUMBA_DISABLE_JIT=1`` to run the kernels
as plain Python (for debugging; slow).
"""

from __future__ import annotations

from typing import Callable, TypeVar

import numba

__all__ = ["kernel", "inline_kernel"]

F = TypeVar("F", bound=Callable)


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (nopython, cached, nogil; IEEE arithmetic: no fastmath)."""
    return numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")(fn)


def inline_kernel(fn: F) -> F:
    """:func:`kernel` for small helpers called from other kernels: numba inlines them at
    the call site (``inline="always"``), so the caller's loops stay one compiled body."""
    return numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy", inline="always")(fn)
