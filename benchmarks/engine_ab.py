"""The whole engine (``pyvalidate.indices.compute``, every index) of two trees in one process, interleaved:
the before/after CPU ratio of an engine change on a noisy machine (``panels_ab.py`` does the same
for the panels stage alone).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/engine_ab.py OTHER_PACKAGE_DIR [--designs 4096]
                                                                    [--rounds 5] [--models ID ...]

``OTHER_PACKAGE_DIR``: a copy of another tree's ``pyvalidate`` package renamed (for example
``cp -r <checkout>/pyvalidate /tmp/old/pyvold``, then pass ``/tmp/old/pyvold``), imported under that
name beside this tree's ``pyvalidate``. The designs are the random Table 2 designs of
``bench_engine.py`` (seed 0). After one warm-up call of each, every round calls each tree once
(alternating which goes first) and takes its CPU time; printed per model: each tree's median CPU per
design and the median (and range) of the per-round ratios this / other, then the sum over the models.
"""

from __future__ import annotations

import argparse
import importlib
import pathlib
import statistics
import sys
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("other")
    ap.add_argument("--designs", type=int, default=4096)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--models", nargs="*", default=["wcbm", "wcbm-cfa", "full-hands-off", "full-hands-on"])
    args = ap.parse_args()
    other = pathlib.Path(args.other).resolve()
    sys.path.insert(0, str(other.parent))
    trees = {"other": importlib.import_module(other.name), "this": importlib.import_module("pyvalidate")}
    design = importlib.import_module("pyvalidate.design")
    rng = np.random.default_rng(0)
    params = design.apply_design({d.name: rng.uniform(d.low, d.high, args.designs)
                                  for d in design.DORIA2019_TABLE2})
    total = dict.fromkeys(trees, 0.0)
    for mid in args.models:
        runs = {}
        for name, pkg in trees.items():
            compute = importlib.import_module(f"{pkg.__name__}.indices").compute
            model = importlib.import_module(f"{pkg.__name__}.models").MODELS[mid]
            runs[name] = (lambda compute=compute, model=model: compute(model, params))
            runs[name]()                                        # warm-up
        cpu: dict[str, list[float]] = {k: [] for k in trees}
        ratios = []
        for r in range(args.rounds):
            for k in (("other", "this") if r % 2 == 0 else ("this", "other")):
                t = time.process_time()
                runs[k]()
                cpu[k].append(time.process_time() - t)
            ratios.append(cpu["this"][-1] / cpu["other"][-1])
        per = {k: statistics.median(v) / args.designs * 1e6 for k, v in cpu.items()}
        for k in trees:
            total[k] += per[k]
        print(f"{mid:15s} other {per['other']:6.0f} us  this {per['this']:6.0f} us per design  this/other "
              f"{statistics.median(ratios):.3f} ({min(ratios):.2f}-{max(ratios):.2f})", flush=True)
    print(f"all: other {total['other']:.0f} us, this {total['this']:.0f} us per design "
          f"({total['this'] / total['other']:.3f})")


if __name__ == "__main__":
    main()
