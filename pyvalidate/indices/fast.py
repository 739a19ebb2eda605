"""Fast scan: true values at the Gauss-Lobatto nodes of a few speed panels, interpolated between them.

Between the nodes the coefficients of each mode cluster's polynomial are interpolated (degree
``order - 1``; symmetric functions of the roots stay smooth where the roots split or come close) and
the roots recovered in closed form. The scan runs in named stages:

1. :func:`_panels`: the panels' nodes and their true values, one piece per panel and design;
2. :func:`_bisect_poor_pieces`: a piece is bisected where one true evaluation between its central
   nodes disagrees with the interpolant by more than ``atol``;
3. :func:`_bracket_events`: every event bracketed on a fine grid of each piece's interpolant;
4. :func:`_locate_events`: each bracket refined on its interpolant, the critical speeds (zero
   crossings) then root-found on true values;
5. :func:`_exchanges`: the designs where a named real part jumps at an event (mode exchange);
6. :func:`_integrate`: the areas and stable-range lengths, integrated on the interpolants between
   the events.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..models import Model
from ..parameters import ParameterSet
from ..quadrature import CENTRE, Integrands, integrate
from .interpolation import BLOCK, cluster_real, map_slope, map_to_speed
from .pieces import Basis, Pieces, sample_fresh
from .roots import illinois, polish
from .segments import JUMP, Scan, Sums, integrands, sums
from .truth import Truth
from .types import IndexSettings

#: Largest distance (a fraction of the piece's length) between a polished event speed and the
#: interpolant's root it started from, beyond which the polish is taken to have left the root.
POLISH_DRIFT = 1e-3

#: Step in piece coordinates of the central difference that gives an event's slope on its interpolant.
SLOPE_STEP = 1e-6

#: Tolerance in piece coordinates of the events refined on the interpolants.
INTERPOLANT_XTOL = 1e-12

#: Brackets on the interpolants still open after this many Illinois iterations (where a named real
#: part jumps at a mode exchange Illinois falls back to slow bisection) are refined by 8-section.
SECTIONS = (8, 8)

#: Half the distance in piece coordinates (or m/s) across which a real part is compared for a jump.
JUMP_STEP = 1e-9

Kind = tuple[str, Callable[[dict[str, np.ndarray]], np.ndarray]]


def scan_panels(m: Model, flat: ParameterSet, n: int, modes: list[str], s: IndexSettings) -> Scan:
    """The fast scan of designs ``flat`` (``n`` of them) for ``modes``, with settings ``s`` whose
    ``v_min``, ``panels`` and ``grading`` are set."""
    assert s.panels is not None and s.grading is not None
    basis = Basis.lobatto(s.order)
    truth = Truth(m, flat)
    pieces, at_zero, ambiguous = _panels(truth, basis, n, modes, s)
    if not (truth.exact and s.order >= 5):  # the WCBM's exact data: the interpolants are the polynomials
        pieces = _bisect_poor_pieces(pieces, truth, basis, modes, s, ambiguous)
    pieces.freeze()                 # the node data are final: node-major for one point per piece
    brackets = _bracket_events(pieces, basis, modes, s.fine)
    events, v_event = _locate_events(brackets, truth, n, s.xtol)
    exchange = _exchanges(brackets, n, modes)
    pieces.thaw()                   # the areas interpolate at many points per piece: the copy's memory freed
    found = _integrate(brackets, v_event, n, modes, s)
    return Scan(at_zero, events, *found, ambiguous, exchange)


def _panels(truth: Truth, basis: Basis, n: int, modes: list[str], s: IndexSettings
            ) -> tuple[Pieces, dict[str, np.ndarray], np.ndarray]:
    """One piece per panel and design with the true node data; each mode's real part at ``v_min``; the
    designs whose modes could not be named at some node."""
    n_panels, n_nodes = s.panels, basis.nodes.size
    assert n_panels is not None and s.grading is not None and s.v_min is not None
    v0 = s.v_min
    edges = v0 + (s.v_max - v0) * (np.arange(n_panels + 1) / n_panels) ** s.grading
    speeds = np.concatenate([edges[k] + (edges[k + 1] - edges[k]) * basis.nodes[:-1] for k in range(n_panels)]
                            + [edges[-1:]])
    data, at_zero, ambiguous = truth.nodes(speeds, modes)
    node = np.arange(n_panels)[:, None] * (n_nodes - 1) + np.arange(n_nodes)   # (panels, nodes) into speeds
    n_pieces = n * n_panels
    no = np.zeros(n_pieces, dtype=bool)
    start = np.stack([v[:, node].reshape(n_pieces, n_nodes) for v in data.values()], axis=1)
    pieces = Pieces(np.repeat(np.arange(n), n_panels), np.tile(edges[:-1], n), np.tile(edges[1:], n),
                    no, no.copy(), no.copy(), tuple(data), start)
    return pieces, at_zero, ambiguous


def _bisect_poor_pieces(pieces: Pieces, truth: Truth, basis: Basis, modes: list[str], s: IndexSettings,
                        ambiguous: np.ndarray) -> Pieces:
    """Up to ``s.depth`` rounds: each unchecked piece is compared with one true evaluation between its
    central nodes and halved where a relevant real part is off by more than ``s.atol``. Designs whose
    modes cannot be named at a new evaluation are marked in ``ambiguous`` (in place)."""
    nodes = basis.nodes
    q = nodes.size
    check = np.array([0.5 * (nodes[q // 2 - 1] + nodes[q // 2])])
    for _ in range(s.depth):
        c = np.nonzero(~pieces.checked)[0]
        if c.size == 0:
            break
        pieces.checked[c] = True
        guess_data = pieces.data_at(basis, c, np.broadcast_to(check, (c.size, 1)))
        true_data, amb = truth.values(pieces.d[c], pieces.speed(c, check[0])[:, None], modes, guess_data)
        np.logical_or.at(ambiguous, pieces.d[c], amb[:, 0])
        true_r, estimate = cluster_real(true_data, modes, False), cluster_real(guess_data, modes, False)
        off = {x: np.abs(estimate[x][:, 0] - true_r[x][:, 0]) > s.atol for x in modes}
        near = {x: np.minimum(true_r[x][:, 0], estimate[x][:, 0]) <= s.atol for x in modes}
        # a real part off by more than atol is relevant if either value or the interpolant at a node is
        # at most atol: the nodes are read only where neither value decides it
        ask = np.nonzero(np.logical_or.reduce([off[x] & ~near[x] for x in modes]))[0]
        at_nodes = cluster_real(pieces.data(c[ask]), modes, False)      # the interpolants at their nodes
        bad = np.zeros(c.size, dtype=bool)
        for x in modes:
            relevant = near[x].copy()
            relevant[ask] |= (at_nodes[x] <= s.atol).any(axis=-1)
            bad |= relevant & off[x]
        if not bad.any():
            break
        c = c[bad]
        pieces = pieces.cut(c, 0.5 * (pieces.a[c] + pieces.b[c]), basis)
        ambiguous |= sample_fresh(pieces, truth, basis, modes)
    return pieces


@dataclass
class _Brackets:
    """Every event of every piece, bracketed between two points of a fine grid of the piece: the
    event ``kind`` (index into ``kinds``), its ``piece``, the grid ``cell`` and the function's values
    at the cell's ends; ``s_event`` (piece coordinates) once located."""

    pieces: Pieces
    basis: Basis
    modes: list[str]
    kinds: list[Kind]
    grid: np.ndarray
    kind: np.ndarray
    piece: np.ndarray
    cell: np.ndarray
    f_lo: np.ndarray
    f_hi: np.ndarray
    s_event: np.ndarray | None = None

    def real_at(self, idx: np.ndarray, sv: np.ndarray, splits: bool = True) -> dict[str, np.ndarray]:
        """Interpolated real parts (and, if ``splits``, split indicators) of pieces ``idx`` at piece
        coordinates ``sv``."""
        return self.pieces.real_at(self.basis, idx, sv, self.modes, splits)

    def value(self, idx: np.ndarray, sv: np.ndarray) -> np.ndarray:
        """Each bracket's own function, for brackets ``idx`` at piece coordinates ``sv``."""
        R = self.real_at(self.piece[idx], sv[:, None])
        every = np.stack([fn(R)[:, 0] for _, fn in self.kinds])
        return every[self.kind[idx], np.arange(idx.size)]


def _bracket_events(pieces: Pieces, basis: Basis, modes: list[str], fine: int) -> _Brackets:
    """Sign changes on ``fine`` points of each piece's interpolants: zero crossings of the modes' real
    parts, crossings of two modes' real parts (kinks) and splits of pairs."""
    grid = np.linspace(0.0, 1.0, fine)
    L = basis.at(grid)                                          # (fine, nodes)
    stacked = np.matmul(np.swapaxes(pieces.R, 0, 1), L.T)      # (keys, pieces, fine): BLAS, 3x the einsum
    on_grid = cluster_real(dict(zip(pieces.keys, stacked, strict=True)), modes)
    kinds: list[Kind] = [(f"zero:{x}", lambda R, x=x: R[x]) for x in modes]
    kinds += [(f"kink:{p}:{q}", lambda R, p=p, q=q: R[p] - R[q]) for i, p in enumerate(modes)
              for q in modes[i + 1:]]
    kinds += [(k, lambda R, k=k: R[k]) for k in on_grid if k.startswith("split:")]
    kind, piece, cell, f_lo, f_hi = [], [], [], [], []
    for j, (_, fn) in enumerate(kinds):
        fv = fn(on_grid)
        pos = fv > 0
        pc, cl = np.nonzero(pos[:, 1:] != pos[:, :-1])
        f_lo.append(fv[pc, cl])
        f_hi.append(fv[pc, cl + 1])
        kind.append(np.full(pc.size, j))
        piece.append(pc)
        cell.append(cl)
    return _Brackets(pieces, basis, modes, kinds, grid, np.concatenate(kind), np.concatenate(piece),
                     np.concatenate(cell), np.concatenate(f_lo), np.concatenate(f_hi))


def _locate_events(br: _Brackets, truth: Truth, n: int, xtol: float
                   ) -> tuple[dict[str, list[list[float]]], np.ndarray]:
    """Each bracket refined on its interpolant (no eigenvalues) by the guarded Illinois iteration,
    sets ``br.s_event``; zero crossings then polished on true values to ``xtol``. The events of each
    kind per design, and every bracket's event speed."""
    s_event = illinois(br.value, br.grid[br.cell], br.grid[br.cell + 1], br.f_lo, br.f_hi, INTERPOLANT_XTOL,
                       sections=SECTIONS)
    br.s_event = s_event
    p = br.pieces
    A, B, SM = p.a[br.piece], p.b[br.piece], p.sm[br.piece]
    v_event = map_to_speed(A, B, SM, s_event)
    zero = [j for j, (name, _) in enumerate(br.kinds) if name.startswith("zero:")]
    sel = np.nonzero(np.isin(br.kind, zero))[0]
    if sel.size:  # the zero crossings of every mode at once
        d = SLOPE_STEP
        slope = (br.value(sel, s_event[sel] + d) - br.value(sel, s_event[sel] - d)) / (
            2 * d * map_slope(A[sel], B[sel], SM[sel], s_event[sel]))
        seed = {k: x[:, 0] for k, x in p.data_at(br.basis, br.piece[sel], s_event[sel, None]).items()}
        mode = np.array([name[5:] if j in zero else "" for j, (name, _) in enumerate(br.kinds)])[br.kind[sel]]
        v_event[sel] = polish(truth, p.d[br.piece[sel]], v_event[sel], slope, mode, A[sel], B[sel], xtol,
                              seed)
    return _by_kind_and_design(br, v_event, n), v_event


def _by_kind_and_design(br: _Brackets, v_event: np.ndarray, n: int) -> dict[str, list[list[float]]]:
    """The event speeds ``v_event`` of the brackets as lists per kind and design, each in the brackets'
    order (one pass over Python lists, not over numpy scalars)."""
    events: dict[str, list[list[float]]] = {name: [[] for _ in range(n)] for name, _ in br.kinds}
    lists = list(events.values())
    for j, i, v in zip(br.kind.tolist(), br.pieces.d[br.piece].tolist(), v_event.tolist(), strict=True):
        lists[j][i].append(v)
    return events


def _exchanges(br: _Brackets, n: int, modes: list[str]) -> np.ndarray:
    """The designs where a named real part jumps by more than :data:`JUMP` at an event."""
    exchange = np.zeros(n, dtype=bool)
    if br.piece.size:
        assert br.s_event is not None
        lo_r = br.real_at(br.piece, np.maximum(br.s_event - JUMP_STEP, 0.0)[:, None], splits=False)
        hi_r = br.real_at(br.piece, np.minimum(br.s_event + JUMP_STEP, 1.0)[:, None], splits=False)
        jump = np.logical_or.reduce([np.abs(hi_r[x] - lo_r[x])[:, 0] > JUMP for x in modes])
        exchange[br.pieces.d[br.piece[jump]]] = True
    return exchange


def _integrate(br: _Brackets, v_event: np.ndarray, n: int, modes: list[str], s: IndexSettings) -> Sums:
    """Areas, stable-range lengths and self-stability areas per design: the interpolants integrated
    between the events (only the sub-intervals that exist)."""
    assert br.s_event is not None
    p = br.pieces
    # break points in the piece's own coordinate (s_ev) and in speed (v_ev), each in increasing order
    # within its piece: a polished event speed can leave its interpolant's order or the piece itself
    # where a named real part jumps (mode exchange), which would give negative sub-interval lengths
    order = np.lexsort((br.s_event, br.piece))
    piece_ev, s_ev, v_ev = br.piece[order], br.s_event[order], v_event[order]
    # a polished event speed that left its interpolant root (a named real part jumps there: mode
    # exchange) would misplace the break point; there the interpolant's own root is used
    v_root = map_to_speed(p.a[piece_ev], p.b[piece_ev], p.sm[piece_ev], s_ev)
    off = np.abs(v_ev - v_root) > POLISH_DRIFT * (p.b[piece_ev] - p.a[piece_ev])
    v_ev = np.where(off, v_root, v_ev)
    n_pieces = p.d.size
    counts = np.bincount(piece_ev, minlength=n_pieces)
    nb = counts + 2                                             # break points per piece
    offs = np.cumsum(nb) - nb
    bs, bv = np.empty(nb.sum()), np.empty(nb.sum())
    bs[offs], bv[offs] = 0.0, p.a
    bs[offs + nb - 1], bv[offs + nb - 1] = 1.0, p.b
    rank = np.arange(piece_ev.size) - np.repeat(np.cumsum(counts) - counts, counts)
    bs[offs[piece_ev] + 1 + rank], bv[offs[piece_ev] + 1 + rank] = s_ev, v_ev
    is_last = np.zeros(bs.size, dtype=bool)
    is_last[offs + nb - 1] = True
    lo = np.nonzero(~is_last)[0]
    owner = np.repeat(np.arange(n_pieces), nb - 1)              # owner piece of every sub-interval
    lo_s, hi_s = bs[lo], bs[lo + 1]
    keep = hi_s > lo_s
    owner, lo_s, hi_s, lo = owner[keep], lo_s[keep], hi_s[keep], lo[keep]

    centre: dict[str, np.ndarray] = {}
    integrand = _integrands_in_blocks(br, owner, modes, centre)
    totals = integrate(integrand, p.d[owner], lo_s, hi_s, n, s.quad_atol, s.quad_rtol)
    if not centre:
        mid = br.real_at(owner, (0.5 * (lo_s + hi_s))[:, None], splits=False)
        centre.update({x: mid[x][:, 0] for x in modes})
    return sums(totals, centre, bv[lo + 1] - bv[lo], p.d[owner], n, modes)


def _integrands_in_blocks(br: _Brackets, owner: np.ndarray, modes: list[str], centre: dict[str, np.ndarray]
                          ) -> Integrands:
    """The integrands of the areas on the sub-intervals whose pieces are ``owner``, for
    :func:`pyvalidate.quadrature.integrate`: the real parts and the integrands in blocks of about
    :data:`BLOCK` points (their temporaries stay in the cache), filled into whole arrays. On the first
    pass (every sub-interval) each mode's real part at the centres is kept in ``centre``."""
    p = br.pieces

    def integrand(idx: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        first = not centre and idx.size == owner.size  # the first pass, every sub-interval: keep the centres
        if first:
            centre.update({x: np.empty(idx.size) for x in modes})
        out: dict[str, np.ndarray] = {}
        step = max(1, BLOCK // max(1, u.shape[1]))
        for i in range(0, idx.size, step):
            pc, ub = owner[idx[i:i + step]], u[i:i + step]
            dv = map_slope(p.a[pc, None], p.b[pc, None], p.sm[pc, None], ub)
            R = br.real_at(pc, ub, splits=False)
            if first:
                for x in modes:
                    centre[x][i:i + step] = R[x][:, CENTRE]
            for k, f in integrands(R, dv, modes).items():
                out.setdefault(k, np.empty(u.shape))[i:i + step] = f
        return out

    return integrand
