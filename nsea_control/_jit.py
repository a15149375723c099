"""numba, configured for this package, and the tuple helpers of its compiled code.

Every compiled function is cached on disk, in a folder named by a hash of the compiled sources:
numba invalidates a cached function when its own file changes, not when a function it calls
(and inlines) changes in another file; a cache keyed by all the kernel sources together can
never serve machine code built from older sources. The folder is ``$NUMBA_CACHE_DIR/nsea-<hash>``
or, without that variable, ``~/.cache/nsea-control/numba/nsea-<hash>`` (``$XDG_CACHE_HOME``
respected). Import :data:`njit` from here, never from numba.

Hot-path conventions (they are what lets the generic integrator run near a hand-written kernel):
parameters, states and signals travel as tuples of floats (values: no reference counting), the
shared tables as their address (:func:`table_get`), small functions are inlined
(``njit(inline="always")``: :data:`njit_inline`), the floating-point error model is numpy's (no
Python exceptions on a division), and arrays appear only where a result is stored.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
from pathlib import Path

import numba
from llvmlite import ir
from numba import types
from numba.cpython.unsafe.tuple import tuple_setitem
from numba.extending import intrinsic

__all__ = [
    "add",
    "axpy",
    "cache_dir",
    "call_io_function",
    "clip",
    "njit",
    "njit_inline",
    "padded_tuple",
    "prange",
    "prune_stale_caches",
    "rk4_combine",
    "row_tuple",
    "state_template",
    "table_get",
    "tables_address",
    "tuple_from",
    "tuple_setitem",
    "zeros_like",
]

_PACKAGE = Path(__file__).resolve().parent
_KERNEL_FILES = ("_jit.py",)
_KERNEL_PACKAGES = ("model", "controllers", "sim")


def _sources_hash() -> str:
    h = hashlib.sha256()
    paths = [_PACKAGE / f for f in _KERNEL_FILES]
    for pkg in _KERNEL_PACKAGES:
        paths += sorted((_PACKAGE / pkg).glob("*.py"))
    for path in paths:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    h.update(numba.__version__.encode())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Folder of this package's compiled-code cache."""
    base = os.environ.get("NUMBA_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base = str(Path(xdg) / "nsea-control" / "numba")
    return Path(base) / f"nsea-{_sources_hash()}"


STALE_DAYS = 30
"""A cache folder of other sources (an older version) unused for this many days is removed."""


def prune_stale_caches(folder: Path, max_age_days: float = STALE_DAYS) -> list[Path]:
    """Mark ``folder`` as used now and remove its sibling ``nsea-*`` folders unused for more
    than ``max_age_days`` (each upgrade compiles into a new folder; without this the old ones
    stay forever). Never raises: a read-only or shared cache is left as it is.

    Returns
    -------
    list of Path
        The folders removed.
    """
    import shutil
    import time

    removed = []
    try:
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)
        limit = time.time() - 86400.0 * max_age_days
        for other in folder.parent.glob("nsea-*"):
            if other != folder and other.is_dir() and other.stat().st_mtime < limit:
                shutil.rmtree(other, ignore_errors=True)
                removed.append(other)
    except OSError:
        pass
    return removed


numba.config.CACHE_DIR = str(cache_dir())
prune_stale_caches(Path(numba.config.CACHE_DIR))
njit = functools.partial(numba.njit, cache=True, error_model="numpy")
"""``numba.njit`` with ``cache=True`` into :func:`cache_dir` and numpy's error model."""
njit_inline = functools.partial(njit, inline="always")
""":data:`njit` for small hot-path functions, inlined into their callers."""
prange = numba.prange


@njit_inline
def tuple_from(a, template):
    """The tuple of ``len(template)`` floats ``a[0], a[1], ...`` (``a`` an array)."""
    out = template
    for i in range(len(template)):
        out = tuple_setitem(out, i, a[i])
    return out


@njit_inline
def axpy(s, h, k):
    """``s + h k`` of two tuples of floats."""
    out = s
    for i in range(len(s)):
        out = tuple_setitem(out, i, s[i] + h * k[i])
    return out


@njit_inline
def clip(x, limit):
    """``x`` clipped to ``[-limit, limit]``; without a limit (``inf``) ``x`` itself, the same
    value (NaN included) without the two comparisons on the hot path's chain of dependencies:
    the paper's kernel, whose limits are constants, leaves them out of its code."""
    if limit == math.inf:
        return x
    return min(max(x, -limit), limit)


@njit_inline
def add(a, b):
    """``a + b`` of two tuples of floats."""
    out = a
    for i in range(len(a)):
        out = tuple_setitem(out, i, a[i] + b[i])
    return out


@njit_inline
def rk4_combine(s, h6, k1, k23, k4):
    """``s + h/6 (k1 + 2 (k2 + k3) + k4)`` of tuples of floats (``h6 = h/6``, ``k23 = k2 +
    k3``)."""
    out = s
    for i in range(len(s)):
        out = tuple_setitem(out, i, s[i] + h6 * (k1[i] + 2.0 * k23[i] + k4[i]))
    return out


STATE_SIZES = (4, 8, 16)
"""Lengths of the stacked state tuple (plant states, then the last two for the controller); the
compiled code is specialised per length, the smallest that holds the model is used."""


def state_template(n_plant: int) -> tuple[float, ...]:
    """The zero state tuple for a model of ``n_plant`` states."""
    for size in STATE_SIZES:
        if n_plant + 2 <= size:
            return (0.0,) * size
    raise ValueError(f"a model of {n_plant} states exceeds the largest state tuple")


@njit_inline
def padded_tuple(a, n, template):
    """``template`` with its first ``n`` entries taken from the array ``a``."""
    out = template
    for i in range(n):
        out = tuple_setitem(out, i, a[i])
    return out


@njit_inline
def zeros_like(s, zero=0.0):
    """A tuple of zeros of the type of ``s`` (``zero=-0.0``: negative zeros, the identity of a
    floating-point sum to the last bit)."""
    out = s
    for i in range(len(s)):
        out = tuple_setitem(out, i, zero)
    return out


@intrinsic
def _float_pointer(typingctx, address):
    """The address of a float64 buffer as a pointer (no array object, so no reference count)."""
    sig = types.CPointer(types.float64)(address)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return sig, codegen


@intrinsic
def call_io_function(typingctx, function, io):
    """Call the C function ``double f(double *io)`` at the address ``function`` on the float64
    buffer at the address ``io`` (both integers): a compiled C controller's hook, whose address
    is data, so the calling code is cached like any other."""
    sig = types.float64(function, io)

    def codegen(context, builder, signature, args):
        double = context.get_value_type(types.float64)
        fnty = ir.FunctionType(double, [double.as_pointer()])
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(fn, [builder.inttoptr(args[1], double.as_pointer())])

    return sig, codegen


@njit_inline
def table_get(tables, i):
    """Entry ``i`` of the shared tables at the address ``tables`` (see :func:`tables_address`).

    The hot path reads tables through their address: an array passed down through inlined
    functions would be reference-counted at every call."""
    return _float_pointer(tables)[i]


@njit_inline
def tables_address(blob):
    """The address of the blob array (which the caller keeps alive while it is used)."""
    return blob.ctypes.data


if numba.config.DISABLE_JIT:  # interpreted (tests of the Python semantics): tables are arrays

    def tuple_setitem(tup, i, value):
        return (*tup[:i], value, *tup[i + 1 :])

    def table_get(tables, i):
        return tables[i]

    def tables_address(blob):
        return blob

    def call_io_function(function, io):
        import ctypes

        proto = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.POINTER(ctypes.c_double))
        return proto(int(function))(ctypes.cast(int(io), ctypes.POINTER(ctypes.c_double)))


ROW16 = (0.0,) * 16
ROW32 = (0.0,) * 32
ROW48 = (0.0,) * 48
ROW56 = (0.0,) * 56


@njit_inline
def row_tuple(a, template):
    """A parameter row (array) as a tuple of the template's length."""
    return tuple_from(a, template)
