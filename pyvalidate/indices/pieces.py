"""The fast scan's speed pieces: the interpolation basis on a piece, the pieces of all designs with
their node data, and the sampling of fresh pieces on true values."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..charpoly import pairwise_sum
from .interpolation import (
    BLOCK,
    bary_weights,
    cluster_real,
    lagrange,
    lobatto01,
    map_from_speed,
    map_to_speed,
)
from .truth import Truth


@dataclass(frozen=True)
class Basis:
    """Lagrange interpolation on a piece: the Gauss-Lobatto ``nodes`` in piece coordinates [0, 1] and
    their barycentric ``weights``."""

    nodes: np.ndarray
    weights: np.ndarray

    @classmethod
    def lobatto(cls, order: int) -> Basis:
        """The basis on ``order`` Gauss-Lobatto nodes."""
        nodes = lobatto01(order)
        return cls(nodes, bary_weights(nodes))

    def at(self, x: np.ndarray) -> np.ndarray:
        """The basis functions at piece coordinates ``x``: ``x.shape + (order,)``."""
        return lagrange(self.nodes, self.weights, x)


@dataclass
class Pieces:
    """Speed pieces of all designs, sorted by (design, start): ``d`` owner, ``[a, b]`` speeds, ``sm``
    smoothstep node mapping (pieces that end at a cut), and the node data ``R`` (``pieces x keys x
    nodes``; ``keys`` name the interpolated coefficients, ``pyvalidate.indices.interpolation``).
    Once the node data are final, :meth:`freeze` keeps a node-major copy for the interpolation at one
    point per piece."""

    d: np.ndarray
    a: np.ndarray
    b: np.ndarray
    sm: np.ndarray
    checked: np.ndarray
    fresh: np.ndarray
    keys: tuple[str, ...]
    R: np.ndarray
    _node_major: np.ndarray | None = field(default=None, init=False, repr=False)

    def freeze(self) -> None:
        """Keep ``R`` node-major (``pieces x nodes x keys``, contiguous) for :meth:`_block_at` at one
        point per piece, which then gathers its operand from it instead of gathering and transposing
        ``R`` at every call; ``R`` must not change after this."""
        self._node_major = np.ascontiguousarray(np.swapaxes(self.R, 1, 2))

    def thaw(self) -> None:
        """Drop the node-major copy of :meth:`freeze` (its memory)."""
        self._node_major = None

    def cut(self, rec: np.ndarray, at: np.ndarray, basis: Basis) -> Pieces:
        """Replace pieces ``rec`` (unique) by two, cut at speeds ``at``; the halves are to be sampled, and
        hold the parent's interpolant at their nodes meanwhile (the seeds of their true values)."""
        keep = np.ones(self.d.size, dtype=bool)
        keep[rec] = False
        d = np.concatenate([self.d[keep], self.d[rec], self.d[rec]])
        a = np.concatenate([self.a[keep], self.a[rec], at])
        b = np.concatenate([self.b[keep], at, self.b[rec]])
        k = np.zeros(2 * rec.size, dtype=bool)
        sm = np.concatenate([self.sm[keep], ~k])
        checked = np.concatenate([self.checked[keep], k])
        fresh = np.concatenate([self.fresh[keep], ~k])
        parent = np.concatenate([rec, rec])
        vq = map_to_speed(a[-2 * rec.size:, None], b[-2 * rec.size:, None], True, basis.nodes)
        sv = map_from_speed(self.a[parent, None], self.b[parent, None], self.sm[parent, None], vq)
        guess = self._stacked_at(basis, parent, np.clip(sv, 0.0, 1.0))       # (2 rec, nodes, keys)
        R = np.concatenate([self.R[keep], np.swapaxes(guess, 1, 2)])
        order = np.lexsort((a, d))
        return Pieces(d[order], a[order], b[order], sm[order], checked[order], fresh[order], self.keys,
                      R[order])

    def speed(self, idx: np.ndarray, sv: np.ndarray) -> np.ndarray:
        """Speeds of pieces ``idx`` at piece coordinates ``sv``."""
        return map_to_speed(self.a[idx], self.b[idx], self.sm[idx], sv)

    def data(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """The node data of pieces ``idx`` by key (``len(idx) x nodes``; views of one gather, which is
        7x faster than a gather per key)."""
        R = self.R[idx]
        return {k: R[:, j] for j, k in enumerate(self.keys)}

    def _stacked_at(self, basis: Basis, idx: np.ndarray, sv: np.ndarray) -> np.ndarray:
        """Interpolated node data of pieces ``idx`` at piece coordinates ``sv`` (``len(idx) x M``):
        ``len(idx) x M x keys``, by the barycentric formula (one batched product for all keys), in
        blocks of about :data:`BLOCK` points (the temporaries stay in cache)."""
        step = max(1, BLOCK // max(1, sv[0].size))
        if idx.size <= step:
            return self._block_at(basis, idx, sv)
        out = np.empty((*sv.shape, len(self.keys)))
        for i in range(0, idx.size, step):
            out[i:i + step] = self._block_at(basis, idx[i:i + step], sv[i:i + step])
        return out

    def _block_at(self, basis: Basis, idx: np.ndarray, sv: np.ndarray) -> np.ndarray:
        # the basis node by node (nodes x points: each node's row contiguous, 3x cheaper than points x
        # nodes), its sum in the order of numpy's own sum over the nodes (the same bits)
        dist = sv.reshape(1, -1) - basis.nodes[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            c = basis.weights[:, None] / dist
        s = pairwise_sum(list(c))
        at = np.nonzero(~np.isfinite(s))[0]
        if at.size:                                   # at a node (the centre of every whole piece): its value
            c[:, at] = dist[:, at] == 0
            s[at] = 1.0
        # (points x nodes) @ (nodes x keys) per piece on transposed views: BLAS's product of matrices
        # takes both as they are; one point per piece goes to numpy's vector-matrix product, which has
        # the same bits only on contiguous operands (gathered from the node-major copy if frozen)
        c = np.moveaxis(c.reshape(basis.nodes.size, *sv.shape), 0, -1)
        if sv.shape[-1] != 1:
            Rt = np.swapaxes(self.R[idx], 1, 2)
        elif self._node_major is not None:
            c, Rt = np.ascontiguousarray(c), self._node_major[idx]
        else:
            c, Rt = np.ascontiguousarray(c), np.ascontiguousarray(np.swapaxes(self.R[idx], 1, 2))
        return np.matmul(c, Rt) / s.reshape(*sv.shape, 1)

    def data_at(self, basis: Basis, idx: np.ndarray, sv: np.ndarray) -> dict[str, np.ndarray]:
        """Interpolated node data of pieces ``idx`` at piece coordinates ``sv`` (``len(idx) x M``)."""
        out = self._stacked_at(basis, idx, sv)
        return {k: out[..., j] for j, k in enumerate(self.keys)}

    def real_at(self, basis: Basis, idx: np.ndarray, sv: np.ndarray, modes: list[str], splits: bool = True
                ) -> dict[str, np.ndarray]:
        """Interpolated real parts of pieces ``idx`` at piece coordinates ``sv`` (``len(idx) x M``) and, if
        ``splits``, the split indicators (:func:`~pyvalidate.indices.interpolation.cluster_real`), in
        blocks of about :data:`BLOCK` points."""
        step = max(1, BLOCK // max(1, sv[0].size))
        if idx.size <= step:
            return cluster_real(self.data_at(basis, idx, sv), modes, splits)
        out: dict[str, np.ndarray] = {}
        for i in range(0, idx.size, step):
            part = cluster_real(self.data_at(basis, idx[i:i + step], sv[i:i + step]), modes, splits)
            for k, x in part.items():
                out.setdefault(k, np.empty((idx.size, *x.shape[1:])))[i:i + step] = x
        return out


def sample_fresh(pieces: Pieces, truth: Truth, basis: Basis, modes: list[str]) -> np.ndarray:
    """Fill the node data of the fresh pieces with true values (started from the data they hold); the
    designs whose modes could not be named at some node."""
    ambiguous = np.zeros(len(truth.flat), dtype=bool)
    f = np.nonzero(pieces.fresh)[0]
    if f.size:
        vq = map_to_speed(pieces.a[f, None], pieces.b[f, None], pieces.sm[f, None], basis.nodes)
        data, amb = truth.values(pieces.d[f], vq, modes, pieces.data(f))
        np.logical_or.at(ambiguous, pieces.d[f], amb.any(axis=-1))
        pieces.R[f] = np.stack([data[k] for k in pieces.keys], axis=1)     # one scatter, not one per key
        pieces.fresh[f] = False
    return ambiguous
