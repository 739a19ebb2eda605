"""The panels stage (``pyvalidate/indices/fast.py`` ``_panels``) of two trees in one process, interleaved:
the before/after ratio of an engine change on a noisy machine, where runs in separate processes
minutes apart differ by more than the change.

    .venv/bin/python benchmarks/panels_ab.py OTHER_PACKAGE_DIR [--designs 4096] [--rounds 7] [--models ID ...]

``OTHER_PACKAGE_DIR``: a copy of another tree's ``pyvalidate`` package renamed (for example
``cp -r ../main/pyvalidate /tmp/old/pyvold``, then pass ``/tmp/old/pyvold``): it is imported under
that name beside this tree's ``pyvalidate``. The designs are the random Table 2 designs of
``bench_engine.py`` (seed 0); per round each tree's stage once, alternating which goes first. Prints
each tree's median time per design and the median of the per-round ratios (this tree / other).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import pathlib
import sys
import time

import numpy as np


def _stage(pkg, model_id: str, params):
    """A callable running ``pkg``'s panels stage once on ``params`` with the default settings."""
    indices = importlib.import_module(f"{pkg.__name__}.indices")
    fast = importlib.import_module(f"{pkg.__name__}.indices.fast")
    m = importlib.import_module(f"{pkg.__name__}.models").MODELS[model_id]
    n = len(params)
    flat = indices._flatten(params, n)
    modes = [x for x in indices.STABILITY_MODES if x in m.modes]
    s = indices.IndexSettings()
    s = dataclasses.replace(s, v_min=m.v_min, panels=m.panels, grading=m.grading)
    basis = fast.Basis.lobatto(s.order)

    def run():
        return fast._panels(fast.Truth(m, flat), basis, n, modes, s)
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("other")
    ap.add_argument("--designs", type=int, default=4096)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--models", nargs="*", default=["full-hands-off", "full-hands-on"])
    args = ap.parse_args()
    other = pathlib.Path(args.other).resolve()
    sys.path.insert(0, str(other.parent))
    old = importlib.import_module(other.name)
    new = importlib.import_module("pyvalidate")
    design = importlib.import_module("pyvalidate.design")
    rng = np.random.default_rng(0)
    params = design.apply_design({d.name: rng.uniform(d.low, d.high, args.designs)
                                  for d in design.DORIA2019_TABLE2})
    for mid in args.models:
        runs = {"other": _stage(old, mid, params), "this": _stage(new, mid, params)}
        for f in runs.values():
            f()                                          # warm-up
        spent: dict[str, list[float]] = {k: [] for k in runs}
        for r in range(args.rounds):
            for k in (list(runs) if r % 2 == 0 else list(runs)[::-1]):
                t = time.perf_counter()
                runs[k]()
                spent[k].append((time.perf_counter() - t) * 1e6 / args.designs)
        ratio = np.median(np.array(spent["this"]) / np.array(spent["other"]))
        print(f"{mid}: panels other {np.median(spent['other']):.0f} us per design, this "
              f"{np.median(spent['this']):.0f}, ratio {ratio:.2f}")


if __name__ == "__main__":
    main()
