# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""numba's compilation for the core's inner loops (core/qp_kernels.py, core/footprint_kernels.py).

A function is compiled at its first call and cached beside its module where that is writable
(else in numba's user cache, else not cached); the modules that use one import its kernel
module at their first use, so a process that never needs it never imports numba (0.4 s, about
60 MB). Each compiled function keeps its Python original as `.py_func`: the tests check that
both give the same results.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

Function = TypeVar('Function', bound=Callable[..., Any])


def compiled(function: Function) -> Function:
    """Return function compiled by numba (nogil), cached where it can write.

    The dispatcher is called as the function is.
    """
    try:
        out: Any = numba.njit(cache=True, nogil=True)(function)
    except RuntimeError:                          # no writable cache location: compile only
        out = numba.njit(nogil=True)(function)
    result: Function = out
    return result


__all__ = ['compiled']
