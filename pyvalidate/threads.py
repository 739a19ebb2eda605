"""Limit the BLAS thread pool for work on many small matrices.

The cross-check does thousands of linear-algebra calls on matrices of a few
dozen rows (Jacobians, Hankel matrices of the ERA, matrix exponentials). A
multi-threaded OpenBLAS gains nothing on such sizes and, on a machine whose
cores are busy, loses a lot: its threads wait for each other (measured here: a
120 x 120 SVD 0.01 s on one thread, 0.3-1 s on two contended threads). The study's
workers, which each fill a core, evaluate their chunks with one thread too (the engine's
interpolants are matrix products: two threads per worker on two cores cost the default
study a fifth more CPU, ``docs/performance.md``).
:func:`blas_threads` sets the thread count of every OpenBLAS loaded into the
process (NumPy's and SciPy's wheels each bundle one) for the duration of a
``with`` block and restores it afterwards, like ``threadpoolctl`` does, which
is not a dependency of pyvalidate. Where no OpenBLAS is found (another BLAS,
another platform) it does nothing.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

_SUFFIXES = ("", "64_")
_PREFIXES = ("openblas", "scipy_openblas")


def _openblas_handles() -> list[tuple[object, object]]:
    """(get, set) function pairs of every loaded OpenBLAS."""
    maps = Path("/proc/self/maps")
    if not maps.is_file():
        return []
    paths = sorted({line.split()[-1] for line in maps.read_text().splitlines()
                    if "openblas" in line.rsplit("/", 1)[-1].lower() and line.split()[-1].startswith("/")})
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in _PREFIXES:
            for suffix in _SUFFIXES:
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                    out.append((get, put))
                    break
            else:
                continue
            break
    return out


@contextmanager
def blas_threads(n: int = 1) -> Iterator[None]:
    """Run the ``with`` block with at most ``n`` OpenBLAS threads, then restore the previous counts."""
    handles = _openblas_handles()
    previous = [get() for get, _ in handles]  # type: ignore[operator]
    try:
        for _, put in handles:
            put(n)  # type: ignore[operator]
        yield
    finally:
        for (_, put), count in zip(handles, previous, strict=True):
            put(count)  # type: ignore[operator]
