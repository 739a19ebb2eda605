"""Issue 6's correctness check of the fast path: every index of N random Table 2 designs from the fast
scan against a slow dense-grid reference (0.001 m/s grid, modes named pointwise, every sign change on
the grid bisected on true eigenvalues to 1e-13 m/s, areas by the trapezoidal rule with the crossings
cut there).

    .venv/bin/python benchmarks/check_fast_path.py [--designs 1000] [--models ID ...] [--step 0.001]

Prints, per model and index, the largest difference and how many designs lie outside SPEC's
tolerances (critical speeds and stable ranges 1e-6 m/s, areas 1e-4 relative); designs whose modes are
ambiguous at some grid speed are counted and left out of the comparison, never dropped silently.
Designs with a mode exchange -- a named real part that jumps, because the slow roots re-pair between
two modes within a few mm/s (seen on the hands-on model) -- are counted and compared separately:
there the naming rule, not the scan, decides the indices, and a jump narrower than the grid step
is seen by one side only.

A design outside the tolerances is computed again on a grid 5x finer (``--step`` / 5): where the
difference then shrinks about 25-fold (the trapezoidal rule's h²), it was the dense grid's own error
(seen on tiny stable-range areas SsA3, 1e-4 m²/s³ over a few cm/s, where the largest real part has a
kink), and where it stays, the fast scan's.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pyvalidate.design import DORIA2019_TABLE2, apply_design
from pyvalidate.indices import INDEX_NAMES, compute
from pyvalidate.models import MODELS
from pyvalidate.modes import sweep

SPEED_TOL = 1e-6
AREA_RTOL = 1e-4
JUMP = 0.02  # 1/s: a change of a named real part that survives bisection to 1e-12 m/s is a jump


def _bisect(f, di: np.ndarray, a: np.ndarray, b: np.ndarray, fa: np.ndarray, steps: int = 34) -> np.ndarray:
    """Sign changes of ``f(di, v)`` (true eigenvalues) in the cells ``[a, b]``, bisected to 1e-13 m/s."""
    a, b = a.copy(), b.copy()
    pa = fa > 0
    for _ in range(steps):
        c = 0.5 * (a + b)
        pc = f(di, c) > 0
        same = pc == pa
        a, b = np.where(same, c, a), np.where(same, b, c)
    return 0.5 * (a + b)


def _jumps(f, di: np.ndarray, a: np.ndarray, b: np.ndarray, fa: np.ndarray, fb: np.ndarray,
           steps: int = 30) -> np.ndarray:
    """True where ``f`` is discontinuous in ``[a, b]``: following the half with the larger change
    down to 1e-12 m/s, the change stays above JUMP (1/s)."""
    a, b, fa, fb = a.copy(), b.copy(), fa.copy(), fb.copy()
    for _ in range(steps):
        c = 0.5 * (a + b)
        fc = f(di, c)
        left = np.abs(fc - fa) >= np.abs(fb - fc)
        a, fa = np.where(left, a, c), np.where(left, fa, fc)
        b, fb = np.where(left, c, b), np.where(left, fc, fb)
    return np.abs(fb - fa) > JUMP


def _indices(v: np.ndarray, y: np.ndarray, cross: dict[int, float], to_stable: bool | None
             ) -> tuple[float, float, float]:
    """From samples ``y`` (a real part, or the largest of a group's) on the grid ``v`` and the refined
    sign changes ``cross`` (cell -> speed): the first change to stable (``to_stable``) or unstable,
    the integral of -y where y <= 0 (trapezoidal, cells cut at the crossing) and that set's length."""
    first = np.nan
    if to_stable is not None:
        s = y <= 0
        if s[0] == to_stable:
            first = float(v[0])
        else:
            for i in sorted(cross):
                if (y[i + 1] <= 0) == to_stable:
                    first = cross[i]
                    break
    area = length = 0.0
    for i in range(v.size - 1):
        a, b, ya, yb = v[i], v[i + 1], y[i], y[i + 1]
        if ya <= 0 and yb <= 0:
            area += -(ya + yb) * (b - a) / 2
            length += b - a
        elif i in cross:
            c = cross[i]
            if ya <= 0:
                area += -ya * (c - a) / 2
                length += c - a
            else:
                area += -yb * (b - c) / 2
                length += b - c
    return first, area, length


def dense(model_id: str, params, step: float) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """The dense-grid reference: indices, the designs named ambiguously at some grid speed, and the
    designs where a named real part jumps (the roots re-pair between two modes)."""
    m = MODELS[model_id]
    v = np.arange(m.v_min, 10.0 + step / 2, step)
    n = len(params)
    out = {k: np.full(n, np.nan) for k in INDEX_NAMES}
    amb = np.zeros(n, dtype=bool)
    jump = np.zeros(n, dtype=bool)
    for lo in range(0, n, 20):
        idx = np.arange(lo, min(n, lo + 20))
        sub = params.take(idx)
        sw = sweep(m, sub, v)
        amb[idx] = sw.ambiguous.any(axis=-1)
        modes = [x for x in ("weave", "capsize", "wobble") if x in sw.roots]
        funcs = {(x,): sw.real(x) for x in modes}
        funcs[("weave", "capsize")] = np.maximum(sw.real("weave"), sw.real("capsize"))
        if "wobble" in modes:
            funcs[("weave", "capsize", "wobble")] = np.maximum(funcs[("weave", "capsize")], sw.real("wobble"))
        cross: dict[tuple[str, ...], list[dict[int, float]]] = {}
        for g, Y in funcs.items():
            def f(di, speeds, g=g, sub=sub):
                s = sweep(m, sub.take(di), speeds[:, None])
                return np.max(np.stack([s.real(x)[:, 0] for x in g]), axis=0)
            pos = Y > 0
            di, ci = np.nonzero(pos[:, 1:] != pos[:, :-1])
            roots = _bisect(f, di, v[ci], v[ci + 1], Y[di, ci]) if di.size else np.empty(0)
            cross[g] = [{} for _ in idx]
            for d, c, r in zip(di, ci, roots, strict=True):
                cross[g][d][int(c)] = float(r)
            if len(g) == 1:
                big = np.abs(np.diff(Y, axis=-1)) > JUMP
                dj, cj = np.nonzero(big)
                if dj.size:
                    jump[idx[np.unique(dj[_jumps(f, dj, v[cj], v[cj + 1], Y[dj, cj], Y[dj, cj + 1])])]] = True
        for j, i in enumerate(idx):
            for x in modes:
                to_stable = {"weave": True, "capsize": False, "wobble": False}[x]
                first, out[f"A_{x}"][i], _ = _indices(v, funcs[(x,)][j], cross[(x,)][j], to_stable)
                out[f"v_{x}"][i] = first
            groups = [("Ssr2", "SsA2", ("weave", "capsize"))]
            if "wobble" in modes:
                groups.append(("Ssr3", "SsA3", ("weave", "capsize", "wobble")))
            for kr, ka, g in groups:
                _, out[ka][i], out[kr][i] = _indices(v, funcs[g][j], cross[g][j], None)
    return out, amb, jump


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--designs", type=int, default=1000)
    ap.add_argument("--models", nargs="*", default=list(MODELS))
    ap.add_argument("--step", type=float, default=0.001)
    args = ap.parse_args()
    rng = np.random.default_rng(2019)
    params = apply_design({d.name: rng.uniform(d.low, d.high, args.designs) for d in DORIA2019_TABLE2})
    for mid in args.models:
        t = time.perf_counter()
        ref, amb, jump = dense(mid, params, args.step)
        t_ref = time.perf_counter() - t
        fast = compute(mid, params)
        named = ~amb & ~fast.ambiguous
        print(f"{mid}: {args.designs} designs, {amb.sum()} ambiguous on the dense grid, "
              f"{fast.ambiguous.sum()} in the fast scan; {(jump & named).sum()} with a mode exchange "
              f"(a named real part jumps); dense reference {t_ref:.0f} s")
        if (jump | fast.exchange).any():
            print(f"  mode exchange flagged by the fast scan: {fast.exchange.sum()}, on the dense grid: "
                  f"{jump.sum()}, by both: {(jump & fast.exchange).sum()}")
        bad = _compare(fast, ref, named & ~jump, "designs without a mode exchange")
        if bad.size:  # the dense grid's own error, or the fast scan's? The grid 5x finer decides.
            fine, _, _ = dense(mid, params.take(bad), args.step / 5)
            _compare({k: fast[k][bad] for k in INDEX_NAMES}, fine, np.ones(bad.size, dtype=bool),
                     f"the {bad.size} designs outside SPEC, on a {args.step / 5:g} m/s grid")
        if (jump & named).any():
            _compare(fast, ref, named & jump, "designs with a mode exchange (reported, not in SPEC's check)")


def _compare(fast, ref, keep: np.ndarray, title: str) -> np.ndarray:
    """Print the largest differences of ``fast`` from ``ref`` on the designs ``keep``; returns the
    designs (indices into ``keep``) outside SPEC's tolerances in any index."""
    print(f"  {title}: {keep.sum()}")
    outside = np.zeros(keep.size, dtype=bool)
    for k in INDEX_NAMES:
        a, b = fast[k][keep], ref[k][keep]
        if np.all(np.isnan(a)) and np.all(np.isnan(b)):
            continue
        none_mismatch = int(np.sum(np.isnan(a) != np.isnan(b)))
        ok = ~np.isnan(a) & ~np.isnan(b)
        if k.startswith(("v_", "Ssr")):
            err = np.abs(a - b)[ok]
            outside[np.flatnonzero(keep)[ok]] |= np.abs(a - b)[ok] > SPEED_TOL
            bad = int(np.sum(err > SPEED_TOL))
            print(f"    {k:9s} max |diff| {err.max(initial=0):.2e} m/s; {bad} over {SPEED_TOL:g}; "
                  f"none in one only: {none_mismatch}")
        else:
            err = (np.abs(a - b) / np.maximum(np.abs(b), 1e-12))[ok]
            outside[np.flatnonzero(keep)[ok]] |= err > AREA_RTOL
            bad = int(np.sum(err > AREA_RTOL))
            print(f"    {k:9s} max rel diff {err.max(initial=0):.2e}; {bad} over {AREA_RTOL:g}; "
                  f"none in one only: {none_mismatch}")
    return np.flatnonzero(outside)


if __name__ == "__main__":
    main()
