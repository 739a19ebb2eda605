"""The fast scan against the reference scan (``method="refine"``) on N random Table 2 designs per model.

    .venv/bin/python benchmarks/fast_vs_reference.py [--designs 1000] [--models ID ...] [--seed 0]

Prints, per model and index, the largest difference (m/s for speeds and ranges, relative for areas)
and how many designs lie outside SPEC's tolerances (1e-6 m/s, 1e-4 relative); designs that either
scan flags with a mode exchange (``docs/modes.md``) are reported separately.
"""

from __future__ import annotations

import argparse

import numpy as np

from pyvalidate.design import DORIA2019_TABLE2, apply_design
from pyvalidate.indices import INDEX_NAMES, IndexSettings, compute
from pyvalidate.models import MODELS

SPEED_TOL = 1e-6
AREA_RTOL = 1e-4


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--designs", type=int, default=1000)
    ap.add_argument("--models", nargs="*", default=list(MODELS))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    params = apply_design({d.name: rng.uniform(d.low, d.high, args.designs) for d in DORIA2019_TABLE2})
    for mid in args.models:
        fast, ref = compute(mid, params), compute(mid, params, IndexSettings(method="refine"))
        exchange = fast.exchange | ref.exchange
        if exchange.any():
            print(f"{mid}: mode exchange flagged by the fast scan {fast.exchange.sum()}, by the reference "
                  f"{ref.exchange.sum()}, by both {(fast.exchange & ref.exchange).sum()}")
        _report(f"{mid}: {(~exchange).sum()} designs", fast, ref, ~exchange)
        if exchange.any():
            _report(f"{mid}: {exchange.sum()} designs with a mode exchange", fast, ref, exchange)


def _report(title: str, fast, ref, keep: np.ndarray) -> None:
    parts = []
    for k in INDEX_NAMES:
        a, b = fast[k][keep], ref[k][keep]
        if np.all(np.isnan(a)) and np.all(np.isnan(b)):
            continue
        ok = ~np.isnan(a) & ~np.isnan(b)
        area = k.startswith(("A_", "SsA"))
        d = np.abs(a - b)[ok] / (np.maximum(np.abs(b[ok]), 1e-12) if area else 1.0)
        over = int(np.sum(d > (AREA_RTOL if area else SPEED_TOL))) + int(np.sum(np.isnan(a) != np.isnan(b)))
        parts.append(f"{k} {d.max(initial=0):.1e}" + (f" ({over} over)" if over else ""))
    print(f"{title}; " + ", ".join(parts))


if __name__ == "__main__":
    main()
