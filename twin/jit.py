"""The twin's glue between the engines compiled with numba: once per process, cached on disk,
and only when first used (a process that never steps a robot never imports numba)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

_COMPILED: dict[Callable[..., Any], Callable[..., Any]] = {}


def compiled(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` compiled (``numba.njit(cache=True)``); the plain function stays the reference
    the tests compare it with."""
    out = _COMPILED.get(fn)
    if out is None:
        import numba

        out = _COMPILED[fn] = numba.njit(cache=True)(fn)
    return out
