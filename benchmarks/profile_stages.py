"""Where the fast scan's time goes: the time per design of each named stage of
``pyvalidate/indices/fast.py`` (timers around the stages), and optionally a cProfile of one call.

    .venv/bin/python benchmarks/profile_stages.py [--designs 2048] [--models ID ...] [--repeat 3] [--profile]
        [--save FILE.npz] [--against FILE.npz]

The designs are the random Table 2 designs of ``bench_engine.py`` (seed 0); one warm-up call, then the
mean of ``--repeat`` calls of ``pyvalidate.indices.compute``. ``--profile``: the functions with the
largest own time in one more call, under cProfile (shares only: the profiler slows small calls).
The machine is shared and noisy: compare runs interleaved in one session.

``--save``: the indices of the warm-up call, every model, to an ``.npz``; ``--against``: per model,
whether the indices equal those saved there (same designs) bit for bit, else each index's largest
relative difference. Before and after a change of the engine: run this script with
``PYTHONPATH=<other tree>`` and ``--save``, then in this tree with ``--against``.
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import functools
import pstats
import time

import numpy as np

from pyvalidate.design import DORIA2019_TABLE2, apply_design
from pyvalidate.indices import compute, fast
from pyvalidate.models import MODELS

STAGES = ("_panels", "_bisect_poor_pieces", "_bracket_events", "_locate_events", "_exchanges", "_integrate")


def timed(spent: dict[str, float], name: str):
    """Wrap the stage ``name`` of ``fast`` so that its time accumulates in ``spent``."""
    inner = getattr(fast, name)

    @functools.wraps(inner)
    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            spent[name] += time.perf_counter() - t

    return wrapper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--designs", type=int, default=2048)
    ap.add_argument("--models", nargs="*", default=list(MODELS))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="also print a cProfile of one call")
    ap.add_argument("--save", help="write the indices of every model to this .npz")
    ap.add_argument("--against", help="compare the indices with those of this .npz (from --save)")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    params = apply_design({d.name: rng.uniform(d.low, d.high, args.designs) for d in DORIA2019_TABLE2})
    spent: dict[str, float] = collections.defaultdict(float)
    for name in STAGES:
        setattr(fast, name, timed(spent, name))
    per = 1e6 / (args.repeat * args.designs)
    saved: dict[str, np.ndarray] = {}
    for mid in args.models:
        m = MODELS[mid]
        values = compute(m, params).values
        saved.update({f"{mid}/{k}": v for k, v in values.items()})
        if args.against:
            print(f"{mid}: {difference(np.load(args.against), mid, values)}")
        spent.clear()
        t = time.perf_counter()
        for _ in range(args.repeat):
            compute(m, params)
        total = (time.perf_counter() - t) * per
        stages = ", ".join(f"{k.lstrip('_')} {spent[k] * per:.0f}" for k in STAGES if k in spent)
        print(f"{mid}: {total:.0f} us per design; {stages}")
        if args.profile:
            prof = cProfile.Profile()
            prof.runcall(compute, m, params)
            pstats.Stats(prof).sort_stats("tottime").print_stats(12)
    if args.save:
        np.savez(args.save, **saved)


def difference(before, mid: str, values: dict[str, np.ndarray]) -> str:
    """How the indices ``values`` of model ``mid`` differ from those saved in ``before``."""
    worse = {}
    for k, v in values.items():
        old = before[f"{mid}/{k}"]
        if not np.array_equal(old, v, equal_nan=True):
            with np.errstate(divide="ignore", invalid="ignore"):
                worse[k] = float(np.nanmax(np.abs(v - old) / np.abs(old)))
    if not worse:
        return "indices bit-identical to the saved ones"
    return "largest relative difference " + ", ".join(f"{k} {x:.1e}" for k, x in worse.items())


if __name__ == "__main__":
    main()
