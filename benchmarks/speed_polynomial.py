"""The tire models' characteristic polynomial in the eigenvalue and the speed (``docs/indices.md``):
how exact its interpolant is on two choices of speeds, what its Hessenberg reduction costs against
LAPACK's eigenvalues, and how far its named factors are from the named eigenvalues.

    .venv/bin/python benchmarks/speed_polynomial.py [--designs 300] [--models ID ...]

Per model: the largest distance (1/s) from a weave, capsize or wobble eigenvalue to the nearest root of
the polynomial interpolated on 9 Chebyshev points of [0, 10] m/s and on the same points squared onto
[0.2, 10] (what the fast scan uses), at test speeds between them; the CPU time of the coefficients at
9 speeds by ``hessenberg_charpoly`` and by ``numpy.linalg.eigvals``; and the largest relative
difference (to 1 + |value|) between the factored cluster coefficients at the fast scan's nodes and
those of the named eigenvalues.
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from pyvalidate.charpoly import balance, hessenberg_charpoly, monic_from_roots
from pyvalidate.design import DORIA2019_TABLE2, apply_design
from pyvalidate.indices import IndexSettings
from pyvalidate.indices.factored import fit_speeds
from pyvalidate.indices.interpolation import bary_weights, lagrange, lobatto01, node_data
from pyvalidate.indices.truth import Truth
from pyvalidate.models import MODELS
from pyvalidate.modes import sweep

TEST_SPEEDS = np.array([0.2, 0.25, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0])


def root_error(m, params, speeds: np.ndarray) -> float:
    """Largest distance of a named weave, capsize or wobble eigenvalue at TEST_SPEEDS to the roots of
    the polynomial interpolated from its coefficients (LAPACK) at ``speeds``."""
    P0, P1, _ = m.state_polynomial(params)
    c = monic_from_roots(np.linalg.eigvals(P0[:, None] + speeds[:, None, None] * P1[:, None]))
    c = np.einsum("tj,cdj->cdt", lagrange(speeds, bary_weights(speeds), TEST_SPEEDS), c)
    sw = sweep(m, params, TEST_SPEEDS)
    worst = 0.0
    for i in range(len(params)):
        for j in range(TEST_SPEEDS.size):
            roots = np.roots(c[:, i, j])
            for mode in ("weave", "capsize", "wobble"):
                for z in sw.roots[mode][i, j]:
                    worst = max(worst, float(np.min(np.abs(roots - z))))
    return worst


def cost(m, params) -> tuple[float, float]:
    """CPU seconds per design of the coefficients at the 9 fit speeds: Hessenberg, LAPACK."""
    P0, P1, _ = m.state_polynomial(params)
    speeds = fit_speeds(0.2, 10.0, 9)
    d = balance(np.abs(P0) + 10.0 * np.abs(P1))
    A = (P0[:, None] + speeds[:, None, None] * P1[:, None]) * (d[:, None, None, :] / d[:, None, :, None])
    H = np.ascontiguousarray(np.moveaxis(A, (2, 3), (0, 1)))
    times = []
    for f in (lambda: hessenberg_charpoly(H), lambda: np.linalg.eigvals(A)):
        t = time.process_time()
        f()
        times.append((time.process_time() - t) / len(params))
    return times[0], times[1]


def factor_error(m, params) -> float:
    """Largest relative difference between the factored node data and the named eigenvalues'."""
    edges = m.v_min + (10.0 - m.v_min) * (np.arange(m.panels + 1) / m.panels) ** m.grading
    nodes = np.unique(np.concatenate([a + (b - a) * lobatto01(IndexSettings().order)
                                      for a, b in itertools.pairwise(edges)]))
    modes = ["weave", "capsize", "wobble"]
    data, _, _ = Truth(m, params).nodes(nodes, modes)
    want = node_data(sweep(m, params, nodes), modes)
    return max(float(np.max(np.abs(data[k] - x) / (1 + np.abs(x)))) for k, x in want.items())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--designs", type=int, default=300)
    ap.add_argument("--models", nargs="*", default=["full-hands-off", "full-hands-on"])
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    params = apply_design({d.name: rng.uniform(d.low, d.high, args.designs) for d in DORIA2019_TABLE2})
    cheb = 5.0 - 5.0 * np.cos(np.pi * (np.arange(9) + 0.5) / 9)
    for mid in args.models:
        m = MODELS[mid]
        t_h, t_e = cost(m, params)
        print(f"{mid}: roots off by {root_error(m, params, cheb):.1e} 1/s (Chebyshev points of [0, 10]), "
              f"{root_error(m, params, fit_speeds(0.2, 10.0, 9)):.1e} (squared onto [0.2, 10]); "
              f"coefficients at 9 speeds {t_h * 1e6:.0f} us/design by Hessenberg, {t_e * 1e6:.0f} by "
              f"eigvals; "
              f"factored node data off by {factor_error(m, params):.1e} relative")


if __name__ == "__main__":
    main()
