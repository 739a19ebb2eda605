"""SALib's ``analyze.sobol`` against :func:`pyvalidate.sensitivity.sobol_indices` on one study-sized output.

    .venv/bin/python benchmarks/bench_sensitivity.py [--base 2048] [--resamples 100] [--repeat 5]

The output is a smooth function of the 8 Table 2 parameters with first-, second- and higher-order terms,
on the study's Saltelli sample (N = 2048 base points: 36,864 designs). Both are timed interleaved, best
of ``--repeat``; the script also checks that every estimate and confidence half-width is the same to
the bit (exit 1 if not). The machine is shared and noisy: compare the ratio within one run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from SALib.analyze import sobol as salib_analyze

from pyvalidate.design import DORIA2019_TABLE2
from pyvalidate.sensitivity import problem, saltelli_sample, sobol_indices

KEYS = ("S1", "S1_conf", "ST", "ST_conf", "S2", "S2_conf")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", type=int, default=2048)
    ap.add_argument("--resamples", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    params = list(DORIA2019_TABLE2)
    X = saltelli_sample(params, args.base, seed=20190611)
    U = (X - X.min(axis=0)) / np.ptp(X, axis=0)
    Y = (np.sin(3 * U[:, 0]) * U[:, 1] + U[:, 2] ** 2 * U[:, 3] + np.exp(U[:, 4] * U[:, 5] * U[:, 7])
         + 0.1 * U[:, 6])
    best = {"SALib analyze.sobol": np.inf, "sobol_indices": np.inf}
    for _ in range(args.repeat):
        t = time.perf_counter()
        salib = salib_analyze.analyze(problem(params), Y, calc_second_order=True,
                                      num_resamples=args.resamples, conf_level=0.95, seed=7)
        best["SALib analyze.sobol"] = min(best["SALib analyze.sobol"], time.perf_counter() - t)
        t = time.perf_counter()
        ours = sobol_indices(params, Y, args.resamples, 0.95, 7)
        best["sobol_indices"] = min(best["sobol_indices"], time.perf_counter() - t)
    same = all(np.array_equal(getattr(ours, k), np.asarray(salib[k]), equal_nan=True) for k in KEYS)
    print(f"{len(Y)} outputs (N = {args.base}, D = {len(params)}), {args.resamples} resamples, "
          f"best of {args.repeat}:")
    for name, s in best.items():
        print(f"  {name:22s} {1e3 * s:8.1f} ms")
    print(f"  ratio                  {best['sobol_indices'] / best['SALib analyze.sobol']:8.3f}")
    print(f"  every estimate and half-width equal to the bit: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
