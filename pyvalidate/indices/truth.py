"""The true values of the modes that the scans sample: named eigenvalues, or the characteristic
polynomial where the model has one (``pyvalidate.charpoly``, ``factored``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..charpoly import factor_pair, monic_from_roots, quartic_factors
from ..models import Model
from ..modes import FAST_PAIR, ModalSweep, name_matrices, sweep
from ..parameters import ParameterSet
from .factored import FAST_DISC, SpeedPolynomial, clusters, follow, lag_seed
from .interpolation import BLOCK, cluster_real, node_data

#: Largest relative difference (to 1 + |value|) between the factored data and the named eigenvalues'
#: at the speeds where both are computed; above it the design is evaluated by eigenvalues (the
#: factored data agree to 2e-11, ``tests/test_charpoly.py``).
VERIFY_RTOL = 1e-8


@dataclass
class Truth:
    """True values of the modes: at the scan's nodes (the interpolated data), and at chosen (design,
    speed) points. From the eigenvalues, or from the characteristic polynomial where the model has
    one: the WCBM's is the slow quartic, exact in the speed; the CFA's sextic, exact in the speed, is
    the slow quartic times the wobble's quadratic; the tire models' is exact in the speed and factored
    (``factored``)."""

    m: Model
    flat: ParameterSet
    _poly: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    _speed: SpeedPolynomial | None = None
    _eig: np.ndarray | None = None          # designs of the factored path evaluated by eigenvalues

    def __post_init__(self) -> None:
        if self.m.state_polynomial is not None and not self.exact:
            self._poly = self.m.state_polynomial(self.flat)

    def sweep(self, di: np.ndarray | None, v: np.ndarray) -> ModalSweep:
        """Named eigenvalues of designs ``di`` (all for None) at speeds ``v`` (``(S,)`` or per design),
        from the state matrices' speed polynomial where the model has one."""
        p = self.flat if di is None else self.flat.take(di)
        if self._poly is None:
            return sweep(self.m, p, v)
        P0, P1, P2 = self._poly if di is None else (x[di] for x in self._poly)
        vv = v[..., None, None]
        A = P0[..., None, :, :] + vv * P1[..., None, :, :] + vv**2 * P2[..., None, :, :]
        return name_matrices(self.m, A, p, v)

    @property
    def exact(self) -> bool:
        return self.m.characteristic is not None and self.m.n_states == 4

    @property
    def sextic(self) -> bool:
        """The CFA: a second-order model of 6 states with a wobble (the slow quartic times its pair)."""
        return self.m.characteristic is not None and self.m.n_states == 6 and "wobble" in self.m.modes

    @property
    def factored(self) -> bool:
        """The tire models: a speed polynomial of the state matrices, camber lags and a wobble."""
        return self._poly is not None and self.m.characteristic is None and "gammaR" in self.m.states \
            and self.m.n_states == 12 and "wobble" in self.m.modes

    def _coefficients(self, di: np.ndarray, v: np.ndarray) -> np.ndarray:
        assert self.m.characteristic is not None
        c = self.m.characteristic(self.flat.take(di) if di.size != len(self.flat) else self.flat, v)
        return c / c[..., :1]

    def nodes(self, V: np.ndarray, modes: list[str]
              ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
        """Node data at the speeds ``V`` (shared by all designs), each mode's real part at ``V[0]`` and
        the designs whose modes could not be named at some node."""
        n = len(self.flat)
        if self.exact:
            c = self._coefficients(np.arange(n), V)
            data = {f"slow:{i}": c[..., i] for i in range(1, 5)}
            start = cluster_real({k: x[:, :1] for k, x in data.items()}, modes)
            # four roots always form zero, one or two pairs: always named
            return data, {x: start[x][:, 0] for x in modes}, np.zeros(n, dtype=bool)
        if self.sextic:
            return self._factored_nodes(V, modes)
        if self.factored and "wobble" in modes and V.size > 2:
            assert self._poly is not None
            self._speed = SpeedPolynomial.fit(self._poly, float(V[0]), float(V[-1]))
            if self._speed is not None:
                return self._tire_nodes(V, modes)
        sw = self.sweep(None, V)
        return node_data(sw, modes), {x: sw.real(x)[:, 0] for x in modes}, sw.ambiguous.any(axis=-1)

    def _tire_nodes(self, V: np.ndarray, modes: list[str]
                    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
        """The tire models: named eigenvalues at ``V[0]`` (the seeds, and a check of the polynomial);
        the factors followed along ``V`` from the first. At one node in the widest gap of the
        interpolation speeds the factors are compared with those of the polynomial computed there
        directly (a check of the fit). Designs where a node does not settle, is not named as the
        clusters, or fails either check are evaluated by eigenvalues at every node."""
        assert self._speed is not None and self._poly is not None
        fit = self._speed.speeds
        gap = int(np.argmax(np.diff(fit)))
        check = int(np.argmin(np.abs(V - 0.5 * (fit[gap] + fit[gap + 1]))))
        sw = self.sweep(None, V[:1])
        ambiguous = sw.ambiguous[:, 0].copy()
        known = {k: x[:, 0] for k, x in node_data(sw, modes).items()}
        lags = sw.roots["tire-lag"][:, 0]
        slow_lags = np.take_along_axis(lags, np.argsort(np.abs(lags.imag), axis=-1)[:, :2], axis=-1)
        start = (np.stack([known[f"slow:{i}"] for i in range(1, 5)]),
                 np.stack([known[f"wobble:{i}"] for i in range(1, 3)]), monic_from_roots(slow_lags)[1:])
        rho = -V[None, :] * self._inv_sigma()[:, None]
        factors, ok = follow(self._speed.at(None, V), V, start, rho)
        S, W = factors[:2]
        data = {f"slow:{i}": S[i - 1] for i in range(1, 5)} | {f"wobble:{i}": W[i - 1] for i in range(1, 3)}
        for k, x in known.items():
            ok &= np.abs(data[k][:, 0] - x) <= VERIFY_RTOL * (1.0 + np.abs(x))
            data[k][:, 0] = x
        direct, ok_direct = clusters(self._speed.direct(self._poly, float(V[check])),
                                     tuple(f[:, :, check] for f in factors), rho[:, check])
        ok &= ok_direct
        for got, want in zip(factors[:2], direct[:2], strict=True):
            ok &= (np.abs(got[:, :, check] - want) <= VERIFY_RTOL * (1.0 + np.abs(want))).all(axis=0)
        self._eig = ~ok | ambiguous
        self._by_eigenvalues(np.nonzero(self._eig & ~ambiguous)[0], V, modes, data, ambiguous)
        return data, {x: sw.real(x)[:, 0] for x in modes}, ambiguous

    def _by_eigenvalues(self, bad: np.ndarray, V: np.ndarray, modes: list[str],
                        data: dict[str, np.ndarray], ambiguous: np.ndarray) -> None:
        """The node data and ambiguity of the designs ``bad`` from eigenvalues at ``V`` (in place):
        the fallback of the factored paths."""
        if bad.size:
            sw = self.sweep(bad, V)
            for k, x in node_data(sw, modes).items():
                data[k][bad] = x
            ambiguous[bad] = sw.ambiguous.any(axis=-1)

    def _inv_sigma(self, di: np.ndarray | None = None) -> np.ndarray:
        inv = 1.0 / np.broadcast_to(np.asarray(self.flat.sigma_gamma, dtype=float), (len(self.flat),))
        return inv if di is None else inv[di]

    def _factored_nodes(self, V: np.ndarray, modes: list[str]
                        ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
        """The CFA: eigenvalues at ``V[0]`` only; the wobble root is followed along ``V`` by Newton's
        method on the sextic (started from the two previous nodes' extrapolation) and divided out,
        leaving the slow quartic. Designs where that fails to converge or to give one fast pair and
        four slow roots (the naming's own conditions) are evaluated by eigenvalues.

        The sextic's coefficients are polynomials in the speed of degree at most 6 (each entry of
        ``M s^2 + C(v) s + K(v)`` is at most quadratic in ``v``, the determinant of the 3 x 3 a sum of
        products of three): the model is evaluated at 7 speeds and the coefficients interpolated
        from them, at the nodes and at every later point."""
        n = len(self.flat)
        sw0 = self.sweep(None, V[:1])
        assert self.m.characteristic is not None
        self._speed = SpeedPolynomial.sample(self.m.characteristic, self.flat, self.m.n_states,
                                             float(V[0]), float(V[-1]))
        C = self._speed.at(None, V)                              # (7, n, S)
        z = np.empty((n, V.size), dtype=complex)
        quart = np.empty((n, V.size, 5))
        ok = ~sw0.ambiguous[:, 0]
        w0 = sw0.roots["wobble"][:, 0, :]
        z_prev = np.where(w0[:, 0].imag > 0, w0[:, 0], w0[:, 1])
        for j in range(V.size):
            guess = z_prev if j < 2 else z[:, j - 1] + (z[:, j - 1] - z[:, j - 2]) * (
                (V[j] - V[j - 1]) / (V[j - 1] - V[j - 2]))
            c = np.ascontiguousarray(C[:, :, j]).T               # (n, 7), each coefficient contiguous
            z[:, j], quart[:, j], conv = factor_pair(c, guess)
            ok &= conv
            z_prev = z[:, j]
        data = _sextic_data(z, quart)
        ok &= _sextic_named(z, data).all(axis=-1)
        data = {k: x for k, x in data.items() if k.startswith("slow") or "wobble" in modes}
        ambiguous = sw0.ambiguous[:, 0].copy()
        self._eig = ~ok | ambiguous
        self._by_eigenvalues(np.nonzero(~ok & ~ambiguous)[0], V, modes, data, ambiguous)
        return data, {x: sw0.real(x)[:, 0] for x in modes}, ambiguous

    def _sextic_values(self, di: np.ndarray, v: np.ndarray, seed: dict[str, np.ndarray]
                       ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The CFA at designs ``di`` and speeds ``v`` (``(k, S)``): the wobble root by Newton's method on
        the sextic from the pair of ``seed``, divided out; and where that settled and is so named."""
        assert self._speed is not None
        c = np.moveaxis(self._speed.at(di, v), 0, -1)          # (k, S, 7)
        w1, w2 = seed["wobble:1"], seed["wobble:2"]
        z, quart, ok = factor_pair(c, -0.5 * w1 + 1j * np.sqrt(np.maximum(w2 - 0.25 * w1 * w1, 0.0)))
        data = _sextic_data(z, quart)
        return data, ok & _sextic_named(z, data)

    def values(self, di: np.ndarray, v: np.ndarray, modes: list[str],
               seed: dict[str, np.ndarray] | None = None, by_eigenvalues: np.ndarray | None = None
               ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """True node data (the keys of the interpolated data) of designs ``di`` (``(k,)``) at speeds
        ``v`` (``(k, S)``), and where the modes could not be named. The factors of the tire models and
        the CFA's wobble pair start from ``seed`` (interpolated data of the same keys); points where
        they do not settle or are not named as the clusters, designs evaluated by eigenvalues at the
        nodes, and the designs marked in ``by_eigenvalues`` (``(k,)``), use eigenvalues."""
        if self.exact:
            c = self._coefficients(di, v)
            return {f"slow:{i}": c[..., i] for i in range(1, 5)}, np.zeros(v.shape, dtype=bool)
        if self._speed is None or seed is None or self._eig is None or "wobble:1" not in seed:
            sw = self.sweep(di, v)
            return node_data(sw, modes), sw.ambiguous
        if self.sextic:
            data, ok = self._sextic_values(di, v, seed)
        else:
            S0 = np.stack([seed[f"slow:{i}"] for i in range(1, 5)])
            W0 = np.stack([seed[f"wobble:{i}"] for i in range(1, 3)])
            inv = self._inv_sigma(di)[:, None]
            (S, W, _), ok = clusters(self._speed.at(di, v), (S0, W0, lag_seed(v, inv)), -v * inv)
            data = {f"slow:{i}": S[i - 1] for i in range(1, 5)}
            data |= {f"wobble:{i}": W[i - 1] for i in range(1, 3)}
        ambiguous = np.zeros(v.shape, dtype=bool)
        ok &= ~self._eig[di][:, None]
        if by_eigenvalues is not None:
            ok &= ~by_eigenvalues[:, None]
        bad = np.nonzero(~ok.all(axis=-1))[0]
        if bad.size:
            sw = self.sweep(di[bad], v[bad])
            for k, x in node_data(sw, modes).items():
                data[k][bad] = x
            ambiguous[bad] = sw.ambiguous
        return data, ambiguous

    def real(self, di: np.ndarray, v: np.ndarray, mode: np.ndarray,
             seed: dict[str, np.ndarray] | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Real part of ``mode`` (one name per point) at one speed per point (``v``, ``di``, ``mode`` of
        shape ``(k,)``), and the data it came from (a seed for the next evaluation nearby; ``seed``
        of shape ``(k,)``).

        The CFA's wobble is taken from eigenvalues: near its zero crossing the root of the sextic's
        coefficients is off by up to 3e-13 1/s (their rounding, amplified by the root's modulus of
        40-60), which put ``v_wobble`` up to 9e-13 m/s off where the eigenvalues give 2e-13."""
        names = sorted(set(mode.tolist()))
        modes = [*names, "wobble"] if "wobble" in self.m.modes and "wobble" not in names else names
        data, _ = self.values(di, v[:, None], modes, None if seed is None else
                              {k: x[:, None] for k, x in seed.items()},
                              by_eigenvalues=(mode == "wobble") if self.sextic else None)
        real = cluster_real(data, names, False)           # the real parts only (no split indicators)
        out = np.zeros(v.shape)
        for x in names:
            out = np.where(mode == x, real[x][:, 0], out)
        return out, {k: x[:, 0] for k, x in data.items()}


def _sextic_data(z: np.ndarray, quart: np.ndarray) -> dict[str, np.ndarray]:
    """The CFA's node data from its wobble root ``z`` and the slow quartic ``quart`` (monic, last axis)."""
    data = {f"slow:{i}": quart[..., i] for i in range(1, 5)}
    data["wobble:1"], data["wobble:2"] = -2.0 * z.real, np.abs(z) ** 2
    return data


def _sextic_named(z: np.ndarray, data: dict[str, np.ndarray]) -> np.ndarray:
    """True where the naming of :func:`pyvalidate.modes._classify_rich` gives these clusters: the pair
    ``z`` is fast (|Im| > FAST_PAIR) and the slow quartic's four roots are slow (each of its two real
    quadratic factors has a squared root difference above -4 FAST_PAIR^2). In blocks of rows of about
    :data:`~pyvalidate.indices.interpolation.BLOCK` points (the temporaries stay in the cache)."""
    a = [data[f"slow:{i}"] for i in range(1, 5)]
    slow = np.empty(z.shape, dtype=bool)
    step = max(1, BLOCK // max(1, z[0].size))
    for i in range(0, len(z), step):
        _, d1, _, d2 = quartic_factors(*(x[i:i + step] for x in a))
        slow[i:i + step] = (d1 > FAST_DISC) & (d2 > FAST_DISC)
    return (np.abs(z.imag) > FAST_PAIR) & slow
