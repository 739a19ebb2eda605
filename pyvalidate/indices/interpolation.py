"""Interpolation on speed pieces: Gauss-Lobatto nodes, the barycentric Lagrange basis, the node
mapping of a piece, and what is interpolated (the coefficients of each mode cluster's polynomial)
with the closed-form recovery of the modes' real parts from them."""

from __future__ import annotations

import numpy as np

from ..charpoly import slow_modes
from ..modes import ModalSweep

#: The slow cluster has the WCBM's structure in every model (docs/modes.md); the wobble is alone.
SLOW = ("weave", "capsize", "castor")

#: Points per block of the interpolation and the closed-form recovery of the real parts on many
#: points at once: their temporaries stay in the cache.
BLOCK = 8192


def lobatto01(q: int) -> np.ndarray:
    """The ``q`` Gauss-Lobatto nodes on [0, 1] (end points included)."""
    inner = np.polynomial.legendre.Legendre.basis(q - 1).deriv().roots().real
    return 0.5 * (np.concatenate([[-1.0], np.sort(inner), [1.0]]) + 1.0)


def bary_weights(x: np.ndarray) -> np.ndarray:
    """Barycentric weights of the nodes ``x``."""
    d = x[:, None] - x[None, :]
    np.fill_diagonal(d, 1.0)
    return 1.0 / np.prod(d, axis=1)


def lagrange(nodes: np.ndarray, w: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Lagrange basis at points ``x`` (any shape): ``x.shape + (q,)`` (barycentric form)."""
    d = np.asarray(x)[..., None] - nodes
    with np.errstate(divide="ignore", invalid="ignore"):
        c = w / d
    if not np.isfinite(c).all():  # at a node: that node's function is 1, the others 0
        exact = d == 0
        c = np.where(exact.any(axis=-1, keepdims=True), exact.astype(float), c)
    return c / c.sum(axis=-1, keepdims=True)


def map_to_speed(a: np.ndarray, b: np.ndarray, smooth: np.ndarray, sv: np.ndarray) -> np.ndarray:
    """Speed of piece coordinate ``sv`` in [0, 1]: linear, or smoothstep for cut pieces."""
    return a + (b - a) * np.where(smooth, 3 * sv**2 - 2 * sv**3, sv)


def map_from_speed(a: np.ndarray, b: np.ndarray, smooth: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Piece coordinate of speed ``v``: the inverse of :func:`map_to_speed`."""
    y = (v - a) / (b - a)
    return np.where(smooth, 0.5 - np.sin(np.arcsin(np.clip(1.0 - 2.0 * y, -1.0, 1.0)) / 3.0), y)


def map_slope(a: np.ndarray, b: np.ndarray, smooth: np.ndarray, sv: np.ndarray) -> np.ndarray:
    """Derivative of :func:`map_to_speed` with respect to ``sv``."""
    return (b - a) * np.where(smooth, 6 * sv * (1 - sv), 1.0)


def node_data(sw: ModalSweep, modes: list[str]) -> dict[str, np.ndarray]:
    """What the fast scan interpolates: the coefficients of the monic polynomials whose roots are the
    slow cluster (weave pair, capsize, castor) and the wobble pair. They are symmetric functions of
    the roots, smooth where roots split, merge or come close (for the WCBM the quartic is the
    characteristic polynomial itself, a polynomial in the speed)."""
    out: dict[str, np.ndarray] = {}
    for name, cl in (("slow", SLOW), ("wobble", ("wobble",))):
        if not all(x in sw.roots for x in cl) or (name == "wobble" and "wobble" not in modes):
            continue
        roots = np.concatenate([sw.roots[x] for x in cl], axis=-1)
        e = [np.ones(roots.shape[:-1], dtype=complex)]
        for j in range(roots.shape[-1]):  # expand prod (s - r_j)
            r = roots[..., j]
            e = [e[0]] + [e[i] - r * e[i - 1] for i in range(1, len(e))] + [-r * e[-1]]
        for i in range(1, len(e)):
            out[f"{name}:{i}"] = e[i].real
    return out


def cluster_real(data: dict[str, np.ndarray], modes: list[str], splits: bool = True) -> dict[str, np.ndarray]:
    """Real part of each mode's least stable root from interpolated coefficients, named by the same
    rule as on true eigenvalues, and (if ``splits``) smooth split indicators ``split:MODE`` (the
    squared difference of a pair's roots: > 0 real, < 0 complex)."""
    first = next(iter(data.values()), None)
    if first is not None and first.ndim and first.size > BLOCK:      # in blocks of rows
        step = max(1, BLOCK * first.shape[0] // first.size)
        parts = [_cluster_real({k: x[j:j + step] for k, x in data.items()}, modes, splits)
                 for j in range(0, first.shape[0], step)]
        return {k: np.concatenate([x[k] for x in parts]) for k in parts[0]}
    return _cluster_real(data, modes, splits)


def _cluster_real(data: dict[str, np.ndarray], modes: list[str], splits: bool) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    if "slow:1" in data:
        out["weave"], out["capsize"], split_w, split_c = slow_modes(
            data["slow:1"], data["slow:2"], data["slow:3"], data["slow:4"], splits)
        if split_w is not None and split_c is not None:
            out["split:weave"], out["split:capsize"] = split_w, split_c
    if "wobble:1" in data:
        c1, c2 = data["wobble:1"], data["wobble:2"]
        disc = 0.25 * c1**2 - c2
        out["wobble"] = -0.5 * c1 + np.sqrt(np.maximum(disc, 0.0))
        if splits:
            out["split:wobble"] = 4 * disc
    return {k: v for k, v in out.items() if k.split(":")[-1] in modes or k in modes}
