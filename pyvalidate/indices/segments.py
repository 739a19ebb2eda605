"""What both scans share: the groups of modes, the integrands of the areas, and the sums per design."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..quadrature import CENTRE

#: The stability modes, in the order of the indices.
STABILITY_MODES = ("weave", "capsize", "wobble")

#: A named real part that changes by more than this (1/s) across an event, between speeds 1e-9 of the
#: piece (or 1e-9 m/s) apart, jumps: the slow roots re-pair there (a *mode exchange*, docs/modes.md).
JUMP = 0.02

#: The stable-range and self-stability-area indices and the modes each concerns.
GROUPS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("Ssr2", "SsA2", ("weave", "capsize")),
    ("Ssr3", "SsA3", ("weave", "capsize", "wobble")),
)


#: Areas per mode, stable-range lengths and self-stability areas per group, each of shape ``(n,)``.
Sums = tuple[dict[str, np.ndarray], dict[tuple[str, ...], np.ndarray], dict[tuple[str, ...], np.ndarray]]


@dataclass
class Scan:
    """What a speed scan found, per design (arrays of shape ``(n,)``)."""

    at_zero: dict[str, np.ndarray]                 # mode -> real part at v = 0
    events: dict[str, list[list[float]]]           # kind -> per design, refined speeds
    area: dict[str, np.ndarray]                    # mode -> integral of |Re| where stable
    ssr: dict[tuple[str, ...], np.ndarray]         # group -> length of the speeds where all are stable
    ssa: dict[tuple[str, ...], np.ndarray]         # group -> integral of min |Re| where all are stable
    ambiguous: np.ndarray
    exchange: np.ndarray                           # a named real part jumps at an event


def groups(modes: list[str]) -> list[tuple[str, ...]]:
    """The groups of :data:`GROUPS` whose modes the model has."""
    return [g for _, _, g in GROUPS if all(x in modes for x in g)]


def integrands(R: dict[str, np.ndarray], dv: np.ndarray, modes: list[str]) -> dict[str, np.ndarray]:
    """What the areas integrate over a segment (one sign per mode, read at its centre node): ``|Re|``
    of each mode where it is stable, and where all of a group are stable the least damped ``|Re|``.
    ``R[mode]`` are real parts at the quadrature points, ``dv`` the speed's derivative there."""
    neg = {x: -R[x] for x in modes}
    out = {f"area:{x}": np.where(R[x] <= 0, neg[x], 0.0) * dv for x in modes}
    for g in groups(modes):
        stable = np.logical_and.reduce([R[x][:, CENTRE] <= 0 for x in g])
        least = functools.reduce(np.minimum, [neg[x] for x in g])      # no stacked copy
        out["ssa:" + ",".join(g)] = np.where(stable[:, None], least * dv, 0.0)
    return out


def sums(totals: dict[str, np.ndarray], centre: dict[str, np.ndarray], length: np.ndarray,
         owner: np.ndarray, n: int, modes: list[str]) -> Sums:
    """Areas, stable-range lengths and self-stability areas per design, from the integrated
    ``totals`` and, per segment, each mode's real part at its centre and its length (m/s)."""
    area = {x: totals[f"area:{x}"] for x in modes}
    ssr, ssa = {}, {}
    for g in groups(modes):
        stable = np.logical_and.reduce([centre[x] <= 0 for x in g])
        ssr[g] = np.bincount(owner, np.where(stable, length, 0.0), minlength=n)
        ssa[g] = totals["ssa:" + ",".join(g)]
    return area, ssr, ssa
