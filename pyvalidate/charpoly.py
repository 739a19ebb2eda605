"""Characteristic polynomials of the second-order models and their roots in closed form.

For a model ``M q'' + C(v) q' + K(v) q = f`` the eigenvalues are the roots of
``det(M s^2 + C s + K)``, a polynomial in ``s`` whose coefficients are
polynomials in the speed. The fast scan (``docs/indices.md``) uses this for the
two models without tire lags:

* the WCBM's quartic is the slow cluster itself (weave pair, capsize, castor);
* the CFA's sextic is the slow quartic times the wobble's quadratic: the wobble
  root is followed along the speed by Newton's method and divided out.

:func:`slow_modes` names the roots of a slow quartic by the WCBM rule of
:func:`pyvalidate.modes._classify_wcbm` in real arithmetic.
"""

from __future__ import annotations

import itertools

import numpy as np

#: Matrices per block of :func:`balance` (its temporaries stay small).
BALANCE_BLOCK = 512


def quadratic_matrix_det(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Coefficients of ``det(M s^2 + C s + K)`` for ``k x k`` matrices (batched, ``k <= 3``): shape
    ``batch + (2k + 1,)``, highest power first (Leibniz expansion on polynomial entries)."""
    k = M.shape[-1]
    shape = np.broadcast_shapes(M.shape, C.shape, K.shape)[:-2]
    entry = [[[np.broadcast_to(X[..., i, j], shape) for X in (K, C, M)] for j in range(k)] for i in range(k)]
    out = [np.zeros(shape) for _ in range(2 * k + 1)]
    for perm in itertools.permutations(range(k)):
        inversions = sum(perm[i] > perm[j] for i in range(k) for j in range(i + 1, k))
        prod = entry[0][perm[0]]
        for i in range(1, k):
            prod = _polymul(prod, entry[i][perm[i]])
        for d, x in enumerate(prod):
            if inversions % 2:
                out[d] -= x
            else:
                out[d] += x
    return np.stack(out[::-1], -1)


def _polymul(a: list[np.ndarray], b: list[np.ndarray]) -> list[np.ndarray]:
    """Product of polynomials given as lists of coefficient arrays, ascending powers."""
    out: list[np.ndarray | None] = [None] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            t = x * y
            out[i + j] = t if out[i + j] is None else out[i + j] + t
    return out  # type: ignore[return-value]


def balance(M: np.ndarray, sweeps: int = 5) -> np.ndarray:
    """Diagonal scalings ``d`` (``batch + (n,)``) that balance the non-negative matrices ``M``
    (``batch + (n, n)``): in ``D^-1 M D`` every row's off-diagonal sum is close to its column's
    (Osborne's iteration, as LAPACK's ``gebal`` does before an eigenvalue computation).

    The work is done with the matrices' entries first and the batch last (each entry a contiguous
    batch), the row sums added in the order of numpy's pairwise ``sum`` along a row
    (:func:`pairwise_sum`), the column sums row after row: the scalings of summing each matrix of the
    batch by itself."""
    if M.ndim == 3 and M.shape[0] > BALANCE_BLOCK:        # in blocks of matrices: smaller temporaries
        blocks = range(0, len(M), BALANCE_BLOCK)
        return np.concatenate([balance(M[i:i + BALANCE_BLOCK], sweeps) for i in blocks])
    n = M.shape[-1]
    Mt = np.moveaxis(M, (-2, -1), (0, 1))                 # (n, n) + batch
    off = np.multiply(Mt, (1.0 - np.eye(n)).reshape(n, n, *(1,) * (M.ndim - 2)), out=np.empty(Mt.shape))
    d = np.ones((n, *M.shape[:-2]))
    B = np.empty_like(off)
    for _ in range(sweeps):
        np.divide(np.multiply(off, d[None], out=B), d[:, None], out=B)
        row = pairwise_sum([B[:, j] for j in range(n)])
        col = B[0].copy()
        for i in range(1, n):
            col += B[i]
        d = d * np.sqrt(np.where((row > 0) & (col > 0), row / np.where(col > 0, col, 1.0), 1.0))
    return np.moveaxis(d, 0, -1)


def pairwise_sum(terms: list[np.ndarray]) -> np.ndarray:
    """The elementwise sum of ``terms`` in the order of numpy's pairwise summation of a
    contiguous axis of that length (``np.add.reduce``): up to 128 terms, eight running sums combined
    as a tree, then the rest one by one; more, the two halves (a multiple of 8 first) each so."""
    n = len(terms)
    if n > 128:
        h = n // 2 - (n // 2) % 8
        return pairwise_sum(terms[:h]) + pairwise_sum(terms[h:])
    if n < 8:
        res = 0.0 + terms[0]                              # a fresh array: the rest is added in place
        for x in terms[1:]:
            res += x
        return res
    r = list(terms[:8])
    for i in range(8, n - n % 8, 8):
        r = [r[j] + terms[i + j] for j in range(8)]
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for x in terms[n - n % 8:]:
        res += x
    return res


def term_rank(pattern: np.ndarray) -> int:
    """The largest number of nonzeros of the boolean matrix ``pattern`` no two in a row or a column
    (a maximum bipartite matching): an upper bound on the rank of every matrix with that pattern."""
    rows = [np.nonzero(r)[0].tolist() for r in np.asarray(pattern, dtype=bool)]
    owner: dict[int, int] = {}

    def augment(i: int, seen: set[int]) -> bool:
        for j in rows[i]:
            if j not in seen:
                seen.add(j)
                if j not in owner or augment(owner[j], seen):
                    owner[j] = i
                    return True
        return False

    return sum(augment(i, set()) for i in range(len(rows)))


def hessenberg_charpoly(A: np.ndarray, overwrite: bool = False) -> np.ndarray:
    """Coefficients of ``det(x I - A)`` for a batch of real matrices ``A`` (``(n, n) + batch``, the
    matrix axes first): ``(n + 1,) + batch``, highest power first. Householder reduction to upper
    Hessenberg form, then Hyman's recurrence on its leading principal minors, all in arrays over the
    batch (several times cheaper than LAPACK's eigenvalues of many small matrices; the matrices
    should be balanced, :func:`balance`). ``overwrite``: ``A`` (C-contiguous) may be destroyed."""
    n, batch = A.shape[0], A.shape[2:]
    H = (A if overwrite and A.flags.c_contiguous and A.dtype == float else np.array(A, dtype=float, order="C")
         ).reshape(n, n, -1)
    tmp = np.empty((n, H.shape[2]))
    for k in range(n - 2):
        x = H[k + 1:, k]
        alpha = -np.copysign(np.sqrt((x * x).sum(axis=0)), x[0])
        u = x.copy()
        u[0] -= alpha
        uu = (u * u).sum(axis=0)
        bu = u * np.where(uu > 0, 2.0 / np.where(uu > 0, uu, 1.0), 0.0)
        # the reflection from the left, a row at a time (the temporaries stay small); of column k only
        # the subdiagonal entry is read again (the rest is below the subdiagonal), so only it is updated
        E = np.einsum("ib,ijb->jb", u, H[k + 1:, k:])
        t = tmp[:n - k]
        H[k + 1, k:] -= np.multiply(bu[0], E, out=t)
        for i in range(1, n - k - 1):
            H[k + 1 + i, k + 1:] -= np.multiply(bu[i], E[1:], out=t[1:])
        F = np.einsum("ijb,jb->ib", H[:, k + 1:], u)          # and from the right, a column at a time
        for j in range(n - k - 1):
            H[:, k + 1 + j] -= np.multiply(F, bu[j], out=tmp)
    P = [np.ones((1, H.shape[2]))]                   # det(x I - H[:k, :k]), k = 0 .. n
    for k in range(n):
        new = np.zeros((k + 2, H.shape[2]))
        new[:k + 1] += P[k]
        new[1:] -= H[k, k] * P[k]
        prod = np.ones(H.shape[2])
        for i in range(k - 1, -1, -1):
            prod = prod * H[i + 1, i]
            new[k + 1 - i:] -= (H[i, k] * prod) * P[i]
        P.append(new)
    return P[n].reshape(n + 1, *batch)


def horner(c: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and derivative at ``z`` of the polynomial with coefficients ``c`` (highest first, last axis)."""
    p = np.broadcast_to(c[..., 0], z.shape).astype(z.dtype)
    dp = np.zeros_like(p)
    for i in range(1, c.shape[-1]):
        dp = dp * z + p
        p = p * z + c[..., i]
    return p, dp


def factor_pair(c: np.ndarray, z: np.ndarray, maxiter: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Divide a complex-conjugate pair out of the real monic polynomials ``c`` (``... x (d + 1)``,
    highest first), starting Newton's method at ``z`` (one root of the pair, complex).

    Returns the converged root ``z``, the quotient (``... x (d - 1)``, monic, highest first) and a
    flag that is False where Newton's method did not settle to a relative step below 1e-12 in
    ``maxiter`` steps or the
    pair is not complex (the caller falls back to eigenvalues there). The quotient is computed from
    the constant term up (backward deflation), which is stable for dividing out roots of larger
    modulus than the quotient's (the wobble's modulus is 3-10 times the slow roots'); the usual
    recurrence from the leading term is not: its last coefficients are small differences of large
    terms, and the CFA's capsize root near its critical speed (about 1e-12) came out 1e-11 off."""
    z = np.array(z, dtype=complex)
    step = np.full(z.shape, np.inf)
    for _ in range(maxiter):  # quadratic convergence: from a good start three or four steps
        p, dp = horner(c, z)
        delta = p / np.where(dp == 0, 1.0, dp)
        z = z - delta
        step = np.abs(delta) / np.maximum(np.abs(z), 1e-300)
        if np.all(step < 1e-14):
            break
    u, w = -2.0 * z.real, np.abs(z) ** 2                       # pair = s^2 + u s + w
    d = c.shape[-1] - 1
    q = np.zeros((*c.shape[:-1], d + 1))                       # q[d - 1] = q[d] = 0
    for i in range(d, 2, -1):                                  # c[i] = q[i] + u q[i - 1] + w q[i - 2]
        q[..., i - 2] = (c[..., i] - q[..., i] - u * q[..., i - 1]) / w
    q = q[..., :d - 1]
    q[..., 0] = c[..., 0]
    ok = np.isfinite(step) & (step < 1e-12) & (np.abs(z.imag) > 0)
    return z, q, ok


def monic_from_roots(roots: np.ndarray) -> np.ndarray:
    """Coefficients of prod_j (x - roots[..., j]) for roots closed under conjugation: real,
    ``(n + 1,) + batch``, highest power first along the *first* axis (the layout of :func:`divide`)."""
    r = np.moveaxis(np.asarray(roots), -1, 0)
    e = np.zeros((r.shape[0] + 1, *r.shape[1:]), dtype=complex)
    e[0] = 1.0
    for j in range(r.shape[0]):  # multiply by (x - r_j)
        e[1:j + 2] -= r[j] * e[:j + 1]
    return e.real


def divide(c: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quotient and remainder of the polynomials ``c`` (``(n + 1,) + batch``) by the monic
    ``x^m + q[0] x^(m-1) + ... + q[m-1]`` (``q``: ``(m,) + batch``): synthetic division, coefficients
    highest power first along the first axis (each a contiguous batch: cheap on many small ones)."""
    m, n = q.shape[0], c.shape[0] - 1
    r = np.array(c, dtype=float)
    t = np.empty(np.broadcast_shapes(q.shape, r.shape[1:]))
    for i in range(n - m + 1):
        np.multiply(r[i], q, out=t)
        r[i + 1:i + 1 + m] -= t
    return r[:n - m + 1], r[n - m + 1:]


def _solve(M: list[list[np.ndarray]], r: list[np.ndarray]) -> list[np.ndarray]:
    """Batched solution of the ``m x m`` systems ``M x = r`` (``m`` = 2 or 4; rows of arrays) by
    Cramer's rule on 2 x 2 minors (Laplace expansion): no pivoting, no breakdown short of a singular
    matrix. Newton's steps need only a few correct digits; the residuals set the final accuracy."""
    if len(r) == 2:
        (a, b), (c, d) = M
        det = a * d - b * c
        det = np.where(det == 0, np.inf, det)
        return [(d * r[0] - b * r[1]) / det, (a * r[1] - c * r[0]) / det]
    a = M
    s = [a[0][i] * a[1][j] - a[1][i] * a[0][j] for i, j in _PAIRS]        # minors of rows 0, 1
    c = [a[2][i] * a[3][j] - a[3][i] * a[2][j] for i, j in _PAIRS]        # minors of rows 2, 3
    det = s[0] * c[5] - s[1] * c[4] + s[2] * c[3] + s[3] * c[2] - s[4] * c[1] + s[5] * c[0]
    det = np.where(det == 0, np.inf, det)
    # adjugate rows (Laplace expansion along rows 0-1 and 2-3) applied to r
    x0 = ((a[1][1] * c[5] - a[1][2] * c[4] + a[1][3] * c[3]) * r[0]
          - (a[0][1] * c[5] - a[0][2] * c[4] + a[0][3] * c[3]) * r[1]
          + (a[3][1] * s[5] - a[3][2] * s[4] + a[3][3] * s[3]) * r[2]
          - (a[2][1] * s[5] - a[2][2] * s[4] + a[2][3] * s[3]) * r[3])
    x1 = (-(a[1][0] * c[5] - a[1][2] * c[2] + a[1][3] * c[1]) * r[0]
          + (a[0][0] * c[5] - a[0][2] * c[2] + a[0][3] * c[1]) * r[1]
          - (a[3][0] * s[5] - a[3][2] * s[2] + a[3][3] * s[1]) * r[2]
          + (a[2][0] * s[5] - a[2][2] * s[2] + a[2][3] * s[1]) * r[3])
    x2 = ((a[1][0] * c[4] - a[1][1] * c[2] + a[1][3] * c[0]) * r[0]
          - (a[0][0] * c[4] - a[0][1] * c[2] + a[0][3] * c[0]) * r[1]
          + (a[3][0] * s[4] - a[3][1] * s[2] + a[3][3] * s[0]) * r[2]
          - (a[2][0] * s[4] - a[2][1] * s[2] + a[2][3] * s[0]) * r[3])
    x3 = (-(a[1][0] * c[3] - a[1][1] * c[1] + a[1][2] * c[0]) * r[0]
          + (a[0][0] * c[3] - a[0][1] * c[1] + a[0][2] * c[0]) * r[1]
          - (a[3][0] * s[3] - a[3][1] * s[1] + a[3][2] * s[0]) * r[2]
          + (a[2][0] * s[3] - a[2][1] * s[1] + a[2][2] * s[0]) * r[3])
    return [x0 / det, x1 / det, x2 / det, x3 / det]


_PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


def factor(c: np.ndarray, q: np.ndarray, maxiter: int = 8, rtol: float = 1e-9
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A monic factor ``x^m + q[0] x^(m-1) + ... + q[m-1]`` (``m`` = 2 or 4) of the monic polynomials
    ``c`` (layout of :func:`divide`), by Newton's method from ``q`` (Bairstow's method generalised):
    with ``c = Q D + R``, Newton on ``R(q) = 0``, whose Jacobian columns are
    ``dR/dq_j = -(x^(m-1-j) D mod Q)``. It converges quadratically wherever the factor and its
    cofactor have no common root, also through double roots inside the factor (splits of a pair).
    Each problem stops at its own first step below ``rtol`` relative to its coefficients (the error
    after it is of the order of the step's square).

    Returns the factor ``q``, the quotient ``D`` (degree ``n - m``) and a flag per problem: True where
    it stopped so within ``maxiter`` steps and everything is finite."""
    m, batch = q.shape[0], q.shape[1:]
    c2 = c.reshape(c.shape[0], -1)
    q2 = np.array(q, dtype=float).reshape(m, -1)
    done = np.zeros(q2.shape[1], dtype=bool)
    idx = np.arange(q2.shape[1])
    for _ in range(maxiter):
        whole = idx.size == q2.shape[1]
        cc, qq = (c2, q2) if whole else (c2[:, idx], q2[:, idx])
        d = _newton_step(cc, qq)
        qq = qq + d
        stop = np.max(np.abs(d), axis=0) < rtol * np.max(np.abs(qq), axis=0)
        if whole:                               # no scatter while every problem is still running
            q2, done = qq, stop
        else:
            q2[:, idx], done[idx] = qq, stop
        idx = idx[~stop]
        if idx.size == 0:
            break
    D, _ = divide(c2, q2)
    ok = done & np.isfinite(q2).all(axis=0)
    return q2.reshape(q.shape), D.reshape(D.shape[0], *batch), ok.reshape(batch)


def _newton_step(c: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The Newton correction of the factor ``q`` of ``c`` (:func:`factor`)."""
    m = q.shape[0]
    D, R = divide(c, q)
    P = divide(D, q)[1] if D.shape[0] > m else np.concatenate([np.zeros((m - D.shape[0], *D.shape[1:])), D])
    cols = [P]                                  # x^j D mod Q, j = 0 .. m - 1
    for _ in range(1, m):                       # x P mod Q: P shifted up (a zero last) minus P[0] q
        t = np.multiply(P[0], q, out=np.empty(q.shape))
        np.subtract(P[1:], t[:-1], out=t[:-1])
        np.subtract(0.0, t[-1], out=t[-1])
        P = t
        cols.append(P)
    M = [[cols[m - 1 - j][i] for j in range(m)] for i in range(m)]
    return np.stack(_solve(M, [R[i] for i in range(m)]))


def quartic_factors(a3: np.ndarray, a2: np.ndarray, a1: np.ndarray, a0: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The two real quadratic factors of the monic quartics x^4 + a3 x^3 + a2 x^2 + a1 x + a0
    (batched), each as its centre ``c`` (half the sum of its roots: the real part of a complex pair)
    and the squared difference ``d`` of its roots (< 0 for a complex pair): the factor is
    ``(x - c)^2 - d / 4``. Returns ``c1, d1, c2, d2``.

    Ferrari's method in real arithmetic: the largest real root of the resolvent cubic (closed form,
    one Newton step) splits the depressed quartic into two real quadratics."""
    s = 0.25 * a3
    s2 = s * s
    p = a2 - 6.0 * s2
    q = a1 - 2.0 * a2 * s + 8.0 * s2 * s
    r = a0 - a1 * s + a2 * s2 - 3.0 * s2 * s2
    p, q, r, s = np.broadcast_arrays(p, q, r, s)
    # largest real root of the resolvent m^3 + p m^2 + (p^2/4 - r) m - q^2/8
    c2, c3 = 0.25 * p * p - r, -0.125 * q * q
    a = p / 3.0
    pp = c2 - p * a
    qq = (2.0 * a * a - c2) * a + c3
    h = 0.5 * qq
    k = pp / 3.0
    disc = h * h + k * k * k
    three = ~(disc > 0)                           # three real roots (trigonometric), else one (Cardano)
    if three.all():
        m = _trigonometric(h, k)
    else:           # Cardano everywhere (NaN where three), then the few three: cheaper than gathering the one
        with np.errstate(invalid="ignore"):
            m = _cardano(h, k, disc)
        if three.any():
            m[three] = _trigonometric(h[three], k[three])
    m -= a
    f = ((m + p) * m + c2) * m + c3              # one Newton step on the resolvent
    df = (3.0 * m + 2.0 * p) * m + c2
    m = np.maximum(m - np.where(df != 0, f / np.where(df == 0, 1.0, df), 0.0), 0.0)
    sig = np.sqrt(2.0 * m)
    small = sig < 1e-12 * (1.0 + np.abs(p))
    # factors y^2 + b1 y + e1 and y^2 - b1 y + e2 of the depressed quartic (x = y - s)
    half = 0.5 * p + m
    if small.any():
        t = np.where(small, 0.0, q / (2.0 * np.where(small, 1.0, sig)))
        bq = np.sqrt(np.maximum(p * p - 4.0 * r, 0.0))
        b1 = np.where(small, 0.0, -sig)
        e1 = np.where(small, 0.5 * (p - bq), half + t)
        e2 = np.where(small, 0.5 * (p + bq), half - t)
    else:
        t = q / (2.0 * sig)
        b1 = -sig
        e1, e2 = half + t, half - t
    bb = b1 * b1
    return -0.5 * b1 - s, bb - 4.0 * e1, 0.5 * b1 - s, bb - 4.0 * e2


def _cardano(h: np.ndarray, k: np.ndarray, disc: np.ndarray) -> np.ndarray:
    """The real root of the depressed cubic ``y^3 + 3 k y + 2 h`` where ``disc = h^2 + k^3 > 0``."""
    A = np.cbrt(-h - np.copysign(np.sqrt(disc), h))      # |A| >= |B|: no cancellation
    nz = A != 0
    return A + np.where(nz, -k / np.where(nz, A, 1.0), 0.0)


def _trigonometric(h: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The largest of the three real roots of the depressed cubic ``y^3 + 3 k y + 2 h``."""
    nk = np.sqrt(np.maximum(-k, 0.0))
    pos = nk > 0
    cosarg = np.clip(np.where(pos, -h / np.where(pos, nk * nk * nk, 1.0), 0.0), -1.0, 1.0)
    return 2.0 * nk * np.cos(np.arccos(cosarg) / 3.0)


def slow_modes(a3: np.ndarray, a2: np.ndarray, a1: np.ndarray, a0: np.ndarray, splits: bool = True
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The slow cluster's named values from its monic quartic x^4 + a3 x^3 + a2 x^2 + a1 x + a0
    (batched): the real parts of the weave and the capsize and the split indicators ``split:weave``
    and ``split:capsize`` (squared differences of the pair's roots, < 0 while complex; None unless
    ``splits``), named by the rule of :func:`pyvalidate.modes._classify_wcbm`.

    Real arithmetic throughout: the two real quadratic factors (:func:`quartic_factors`), each with
    the squared difference of its two roots, so no complex roots, sorting or naming pass are needed."""
    c1r, d1, c2r, d2 = quartic_factors(a3, a2, a1, a0)
    h1 = 0.5 * np.sqrt(np.abs(d1))
    h2 = 0.5 * np.sqrt(np.abs(d2))
    real1, real2 = d1 >= 0, d2 >= 0
    four = real1 & real2
    # four real roots: the weave is the two largest, the capsize the third, the castor the smallest
    u1, u2, w1, w2 = c1r + h1, c1r - h1, c2r + h2, c2r - h2
    top, lo_top = np.maximum(u1, w1), np.minimum(u1, w1)
    hi_bot, bottom = np.maximum(u2, w2), np.minimum(u2, w2)
    second, third = np.maximum(lo_top, hi_bot), np.minimum(lo_top, hi_bot)
    # one pair: it is the weave, the other factor's larger root the capsize; two pairs: the weave is
    # the pair of higher frequency (more negative discriminant), the capsize the other
    first = np.where(four, True, np.where(real1 != real2, ~real1, d1 <= d2))
    oc, oh, od = np.where(first, c2r, c1r), np.where(first, h2, h1), np.where(first, d2, d1)
    weave = np.where(four, top, np.where(first, c1r, c2r))
    capsize = np.where(four, third, np.where(od >= 0, oc + oh, oc))
    if not splits:
        return weave, capsize, None, None
    split_w = np.where(four, (top - second) ** 2, np.where(first, d1, d2))
    split_c = np.where(four, (third - bottom) ** 2, od)
    return weave, capsize, split_w, split_c
