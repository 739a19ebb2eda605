"""Root finders of the scans: a batched Illinois (modified regula falsi) iteration on brackets, and
the polish of a zero crossing on true values from an interpolant's estimate."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .truth import Truth


def illinois(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], x0: np.ndarray, x1: np.ndarray,
             f0: np.ndarray, f1: np.ndarray, xtol: float, maxiter: int = 200,
             sections: tuple[int, int] | None = None) -> np.ndarray:
    """Batched Illinois (modified regula falsi) on brackets ``[x0, x1]`` with ``f0 * f1 <= 0``.

    ``sections = (after, k)``: brackets still open after ``after`` iterations (where the function
    jumps, Illinois falls back to slow bisection) are refined by :func:`multisect` into ``k`` cells
    per round instead."""
    x0, x1, f0, f1 = (np.array(z, dtype=float) for z in (x0, x1, f0, f1))
    root = np.where(f0 == 0, x0, np.where(f1 == 0, x1, np.nan))
    active = np.isnan(root)
    width0 = np.abs(x1 - x0)
    stall = np.zeros(x0.shape, dtype=int)
    for it in range(maxiter):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        if sections is not None and it == sections[0]:
            root[idx] = multisect(fun, idx, x0[idx], x1[idx], f0[idx], xtol, sections[1])
            active[idx] = False
            break
        a, b, fa, fb = x0[idx], x1[idx], f0[idx], f1[idx]
        c = b - fb * (b - a) / (fb - fa)
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        bisect = ~((c > lo) & (c < hi)) | (stall[idx] >= 3)
        c = np.where(bisect, 0.5 * (a + b), c)
        fc = fun(idx, c)
        opposite = fc * fb < 0
        # Illinois: keep the bracket, halve the retained end's value when it did not move
        na = np.where(opposite, b, a)
        nfa = np.where(opposite, fb, np.where(bisect, fa, 0.5 * fa))
        x0[idx], f0[idx], x1[idx], f1[idx] = na, nfa, c, fc
        w = np.abs(c - na)
        stall[idx] = np.where(w > 0.5 * width0[idx], stall[idx] + 1, 0)
        width0[idx] = np.where(stall[idx] == 0, w, width0[idx])
        done = (w < xtol) | (fc == 0)
        root[idx[done]] = c[done]
        active[idx[done]] = False
    root[active] = 0.5 * (x0[active] + x1[active])
    return root


def multisect(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], idx: np.ndarray, a: np.ndarray,
              b: np.ndarray, fa: np.ndarray, xtol: float, k: int) -> np.ndarray:
    """Sign changes of ``fun(idx, .)`` in the brackets between ``a`` and ``b`` (either order; ``fa`` of
    the sign of the function at ``a``) by ``k``-section: each round evaluates ``k - 1`` interior points
    and keeps the first cell, seen from ``a``, that ends with the other sign."""
    a, b, fa = (np.array(z, dtype=float) for z in (a, b, fa))
    t = np.arange(1, k) / k
    for _ in range(200):
        o = np.nonzero(np.abs(b - a) >= xtol)[0]
        if o.size == 0:
            break
        xs = a[o, None] + (b - a)[o, None] * t                             # (open, k - 1)
        fs = fun(np.repeat(idx[o], k - 1), xs.ravel()).reshape(xs.shape)
        change = np.sign(fs) != np.sign(fa[o, None])
        first = np.where(change.any(axis=1), np.argmax(change, axis=1), k - 1)   # k - 1: the last cell
        r, prev, this = np.arange(o.size), np.maximum(first - 1, 0), np.minimum(first, k - 2)
        a[o], fa[o], b[o] = (np.where(first > 0, xs[r, prev], a[o]), np.where(first > 0, fs[r, prev], fa[o]),
                             np.where(first < k - 1, xs[r, this], b[o]))
    return 0.5 * (a + b)


def polish(truth: Truth, di: np.ndarray, v0: np.ndarray, slope: np.ndarray, mode: np.ndarray, lo: np.ndarray,
           hi: np.ndarray, xtol: float, seed: dict[str, np.ndarray] | None = None, maxiter: int = 12
           ) -> np.ndarray:
    """Zero crossings of the real part of ``mode`` (one name per point), root-found on true values from
    the interpolant's estimate ``v0`` and slope: a Newton step, then secant steps until the step is
    below ``xtol`` (usually two or three evaluations). ``seed``: the interpolated data at ``v0``, where
    the true values start from it (then from the previous evaluation's)."""
    v_prev = np.array(v0, dtype=float)
    f_prev, seed = truth.real(di, v_prev, mode, seed)
    v = np.clip(v_prev - f_prev / np.where(slope == 0, np.inf, slope), lo, hi)
    active = np.abs(v - v_prev) >= xtol
    for _ in range(maxiter):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        fv, got = truth.real(di[idx], v[idx], mode[idx], {k: x[idx] for k, x in seed.items()})
        for k, x in got.items():
            seed[k][idx] = x
        den = fv - f_prev[idx]
        step = np.where(den != 0, fv * (v[idx] - v_prev[idx]) / np.where(den == 0, 1.0, den), 0.0)
        new = np.clip(v[idx] - step, lo[idx], hi[idx])
        v_prev[idx], f_prev[idx] = v[idx], fv
        v[idx] = new
        active[idx] = np.abs(new - v_prev[idx]) >= xtol
    return v
