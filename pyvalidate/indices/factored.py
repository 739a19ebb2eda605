"""True values of the tire models from their exact characteristic polynomial in the eigenvalue and the
speed, split into the named mode clusters by Newton's method on its factors.

The state matrix is ``A(v) = P0 + v P1 + v^2 P2`` (``Model.state_polynomial``). Expanding
``det(x I - A(v))`` multilinearly in its columns, the coefficient of ``x^(n-k)`` is a polynomial in
``v`` of degree at most ``min(k g, rank P1 + 2 rank P2)`` (``g`` = 2 if ``P2 != 0``, else 1): a term
with more columns of ``P1`` (or ``P2``) than its rank vanishes. The ranks are bounded by the term ranks
of the batch's zero patterns (:func:`pyvalidate.charpoly.term_rank`; for both tire models ``P2 = 0``
and ``rank P1 <= 8``), so the coefficients at ``bound + 1`` speeds give the polynomial exactly. The
speeds are Chebyshev points squared onto ``[v_min, v_max]``: dense at low speed, where the high
coefficients are smallest and an interpolant on evenly spread points would lose them (measured: roots
off by 1e-8 at 0.2 m/s with Chebyshev points, 1e-12 with their squares). At those speeds the balanced
state matrices are reduced to Hessenberg form (:func:`pyvalidate.charpoly.hessenberg_charpoly`).

The polynomial factors into the slow quartic ``S`` (weave pair, capsize, castor), the wobble's
quadratic ``W``, the camber lags' quadratic ``L`` and the quartic ``T`` of the front-tire twist and
rear-tire sway pairs (``docs/modes.md``). Each factor is found by Newton's method
(:func:`pyvalidate.charpoly.factor`) from a seed: along the nodes, the extrapolation of the previous
nodes' factors; elsewhere, the fast scan's interpolants. The naming rule of :mod:`pyvalidate.modes`
is then checked on the factors themselves (:func:`named`); where it holds, the naming of the
eigenvalues gives exactly these clusters.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..charpoly import balance, factor, hessenberg_charpoly, quartic_factors, term_rank
from ..modes import FAST_PAIR
from ..parameters import ParameterSet
from .interpolation import bary_weights, lagrange

#: Largest degree bound in the speed for which the polynomial is fitted; a model with a higher bound
#: is evaluated by eigenvalues (its fit would need more speeds than the accuracy was measured for).
MAX_SPEED_DEGREE = 12

#: The squared root difference of a pair with |Im| = FAST_PAIR: the naming's threshold of fast pairs.
FAST_DISC = -4.0 * FAST_PAIR**2

#: Matrices per block of the Hessenberg reduction of the fit (measured on 2,048 designs at 9 speeds:
#: blocks of 4,096 matrices take about 0.7 of the time of one pass over all 18,432).
HESSENBERG_BLOCK = 4096

Factors = tuple[np.ndarray, np.ndarray, np.ndarray]


def fit_speeds(v_lo: float, v_hi: float, count: int) -> np.ndarray:
    """``count`` Chebyshev points of the second kind on [0, 1], squared onto ``[v_lo, v_hi]``
    (both ends included)."""
    t = 0.5 * (1.0 - np.cos(np.pi * np.arange(count) / (count - 1)))
    return v_lo + (v_hi - v_lo) * t**2


def speed_degree(P0: np.ndarray, P1: np.ndarray, P2: np.ndarray) -> int:
    """The bound on the degree in ``v`` of the characteristic polynomial's coefficients, valid for every
    design of the batch ``A(v) = P0 + v P1 + v^2 P2`` (``batch + (n, n)``)."""
    n = P0.shape[-1]
    batch = tuple(range(P1.ndim - 2))
    r1, r2 = (term_rank((P != 0).any(axis=batch)) for P in (P1, P2))
    return min(n * (2 if r2 else 1), r1 + 2 * r2)


@dataclass(frozen=True)
class SpeedPolynomial:
    """The characteristic polynomials of a batch of designs as polynomials in the speed: their
    coefficients at the interpolation ``speeds`` (``coef``: ``(n + 1, designs, speeds)``, highest
    power first) with the barycentric ``weights``; from :meth:`fit`, the ``scaling`` ``d``
    (``(designs, n)``) that balanced each design's state matrices (``D^-1 A D``)."""

    speeds: np.ndarray
    weights: np.ndarray
    coef: np.ndarray
    scaling: np.ndarray | None = None

    @classmethod
    def fit(cls, poly: tuple[np.ndarray, np.ndarray, np.ndarray], v_lo: float, v_hi: float
            ) -> SpeedPolynomial | None:
        """From the state matrices' speed polynomial ``(P0, P1, P2)`` (``(designs, n, n)`` each); None
        where the degree bound exceeds :data:`MAX_SPEED_DEGREE`."""
        P0, P1, P2 = poly
        degree = speed_degree(P0, P1, P2)
        if degree > MAX_SPEED_DEGREE:
            return None
        speeds = fit_speeds(v_lo, v_hi, degree + 1)
        terms = poly if P2.any() else poly[:2]            # a zero P2 adds +0 to the sums of |P|
        M = np.abs(P0)
        M += v_hi * np.abs(P1)
        if len(terms) > 2:
            M += v_hi**2 * np.abs(P2)
        d = balance(M)                                    # one scaling per design
        P = _scaled(terms, d)
        if len(P) == 2:     # (P0 + v P1) + 0.0 (no P2 term) is (P0 + 0.0) + v P1 to the bit, signed zeros too
            P[0] += 0.0
        (n, _, designs), s = P[0].shape, speeds.size
        coef = np.empty((n + 1, designs, s))
        step = max(1, HESSENBERG_BLOCK // s)
        buf = np.empty(n * n * min(step, designs) * s)
        v = speeds[:, None]
        for i in range(0, designs, step):                 # in blocks of designs: the arrays stay smaller
            k = min(step, designs - i)
            A = buf[:n * n * k * s].reshape(n, n, s, k)   # C-contiguous, reused: (n, n, speeds, designs)
            np.multiply(P[1][:, :, None, i:i + k], v, out=A)
            A += P[0][:, :, None, i:i + k]                # P0 + v P1 (the sum in either order is the same)
            if len(P) > 2:
                A += P[2][:, :, None, i:i + k] * v**2
            coef[:, i:i + k] = hessenberg_charpoly(A, overwrite=True).transpose(0, 2, 1)
        return cls(speeds, bary_weights(speeds), coef, d)

    def direct(self, poly: tuple[np.ndarray, np.ndarray, np.ndarray], v: float) -> np.ndarray:
        """The coefficients at the speed ``v`` computed from the state matrices there (``poly`` as in
        :meth:`fit`, the same balancing), not interpolated: ``(n + 1, designs)``."""
        assert self.scaling is not None
        d = self.scaling
        A = (poly[0] + v * poly[1] + v**2 * poly[2]).transpose(1, 2, 0)
        A = np.multiply(A, (d[:, None, :] / d[:, :, None]).transpose(1, 2, 0), out=np.empty(A.shape))
        return hessenberg_charpoly(A, overwrite=True)

    @classmethod
    def sample(cls, characteristic: Callable[[ParameterSet, np.ndarray], np.ndarray], params: ParameterSet,
               degree: int, v_lo: float, v_hi: float) -> SpeedPolynomial:
        """From a model's characteristic coefficients (``(params, speeds) -> (designs, speeds, n + 1)``,
        highest power first), polynomials in the speed of degree at most ``degree``: made monic (the
        leading coefficient must not depend on the speed) and taken at ``degree + 1`` fit speeds."""
        speeds = fit_speeds(v_lo, v_hi, degree + 1)
        c = characteristic(params, speeds)
        return cls(speeds, bary_weights(speeds), np.moveaxis(c / c[..., :1], -1, 0))

    def at(self, di: np.ndarray | None, v: np.ndarray) -> np.ndarray:
        """Coefficients at designs ``di`` (None: all) and speeds ``v`` (``(S,)`` shared, or one row per
        design): ``(n + 1,) + v.shape`` (``(n + 1, designs, S)`` for shared speeds)."""
        L = lagrange(self.speeds, self.weights, v)
        coef = self.coef if di is None else self.coef[:, di]
        if v.ndim == 1:                                 # one matrix product (BLAS): 4x the einsum's speed
            return (coef.reshape(-1, coef.shape[-1]) @ L.T).reshape(*coef.shape[:2], L.shape[0])
        return np.einsum("cdj,dsj->cds", coef, L)


def _scaled(terms: tuple[np.ndarray, ...], d: np.ndarray) -> list[np.ndarray]:
    """``D^-1 P D`` of each term ``P`` (``(designs, n, n)``) of the speed polynomial, transposed to
    ``(n, n, designs)`` and C-contiguous: the designs' axis is each entry's batch."""
    n, designs = d.shape[1], d.shape[0]
    scale = (d[:, None, :] / d[:, :, None]).transpose(1, 2, 0)
    out = []
    for X in terms:
        out.append(np.multiply(X.transpose(1, 2, 0), scale, out=np.empty((n, n, designs))))
    return out


def clusters(c: np.ndarray, seed: Factors, rho: np.ndarray) -> tuple[Factors, np.ndarray]:
    """The factors ``(S, W, L)`` of the monic polynomials ``c`` (``(13,) + batch``) from the seeds, and
    a flag: True where Newton's method settled for every factor and the naming rule holds on them
    (:func:`named`; ``rho`` = -v / sigma_gamma, the camber lag's own rate)."""
    S, rest, ok_s = factor(c, seed[0])
    W, rest, ok_w = factor(rest, seed[1])
    L, T, ok_l = factor(rest, seed[2])
    return (S, W, L), ok_s & ok_w & ok_l & named(S, W, L, T[1:], rho)


def named(S: np.ndarray, W: np.ndarray, L: np.ndarray, T: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """True where :func:`pyvalidate.modes._classify_rich` names the roots of ``S W L T`` as these
    clusters: ``S``'s and ``L``'s roots are slow (|Im| <= FAST_PAIR), ``W``'s and ``T``'s fast, ``T``'s
    of larger modulus than ``W``'s (the wobble is the fast pair of smallest modulus), and ``L``'s two
    roots nearer ``rho`` than any root of ``S`` (the camber lags are the two slow roots nearest their
    rate). Monic factors without their leading 1: ``S``, ``T`` quartics, ``W``, ``L`` quadratics."""
    s1, d1, s2, d2 = quartic_factors(*S)
    t1, e1, t2, e2 = quartic_factors(*T)
    d_w = W[0] * W[0] - 4.0 * W[1]
    d_l = L[0] * L[0] - 4.0 * L[1]
    ok = (d1 >= FAST_DISC) & (d2 >= FAST_DISC) & (d_l >= FAST_DISC) & (d_w < FAST_DISC)
    ok &= (e1 < FAST_DISC) & (e2 < FAST_DISC) & (t1 * t1 - 0.25 * e1 > W[1]) & (t2 * t2 - 0.25 * e2 > W[1])
    far_l = _distance(-0.5 * L[0], d_l, rho, nearest=False)
    return ok & (far_l < np.minimum(_distance(s1, d1, rho, True), _distance(s2, d2, rho, True)))


def _distance(centre: np.ndarray, d: np.ndarray, rho: np.ndarray, nearest: bool) -> np.ndarray:
    """Distance from ``rho`` to the nearer (or farther) root of the quadratic ``(x - centre)^2 - d/4``."""
    g, h = np.abs(centre - rho), 0.5 * np.sqrt(np.abs(d))
    pair = np.sqrt(g * g + h * h)
    return np.where(d >= 0, np.abs(g - h) if nearest else g + h, pair)


def follow(c: np.ndarray, V: np.ndarray, start: Factors, rho: np.ndarray) -> tuple[Factors, np.ndarray]:
    """The factors along the speeds ``V`` (``c``: ``(13, designs, len(V))``), each node's Newton started
    from the extrapolation of the previous nodes' factors (``start`` at ``V[0]``: from eigenvalues).
    Returns ``(S, W, L)`` (``(k, designs, len(V))``) and per design whether every node settled and
    was named as these clusters."""
    n = c.shape[1]
    out = tuple(np.empty((V.size, x.shape[0], n)) for x in start)        # node first: contiguous
    c = np.moveaxis(c, -1, 0).copy()
    rho = np.ascontiguousarray(rho.T)
    ok = np.ones(n, dtype=bool)
    for j in range(V.size):
        if j == 0:
            seed = start
        elif j == 1:     # the lags near their rate
            seed = (out[0][0], out[1][0], np.stack([-2.0 * rho[1], rho[1] * rho[1]]))
        else:
            seed = _extrapolate(out, V, j)
        got, ok_j = clusters(c[j], seed, rho[j])
        for x, g in zip(out, got, strict=True):
            x[j] = g
        ok &= ok_j
    return tuple(np.moveaxis(x, 0, -1) for x in out), ok


def _extrapolate(out: Factors, V: np.ndarray, j: int) -> Factors:
    """For each ``x`` of ``out``, the value at ``V[j]`` of the polynomial through ``x[i]`` at the (up to
    three) previous nodes."""
    k = min(j, 3)
    nodes = V[j - k:j]
    L = lagrange(nodes, bary_weights(nodes), np.array([V[j]]))[0]
    return tuple(sum(w * x[j - k + i] for i, w in enumerate(L)) for x in out)     # type: ignore[return-value]


def lag_seed(v: np.ndarray, inv_sigma: np.ndarray) -> np.ndarray:
    """The camber lags' quadratic ``(x + v / sigma_gamma)^2`` (both lags near their rate): a seed."""
    a = v * inv_sigma
    return np.stack([2.0 * a, a * a])
