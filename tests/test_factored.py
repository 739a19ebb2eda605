"""The tire models' exact characteristic polynomial in the eigenvalue and the speed, and its named
factors (``pyvalidate.indices.factored``): exact in the speed, equal to the naming of LAPACK
eigenvalues, and the fast scan on it equal to the scan on eigenvalues."""

import dataclasses

import numpy as np
import pytest

from pyvalidate.charpoly import monic_from_roots
from pyvalidate.design import DORIA2019_TABLE2, apply_design
from pyvalidate.indices import IndexSettings, compute
from pyvalidate.indices import truth as truth_module
from pyvalidate.indices.factored import SpeedPolynomial, clusters, lag_seed, named, speed_degree
from pyvalidate.indices.interpolation import node_data
from pyvalidate.models import get_model
from pyvalidate.modes import sweep

TIRE_MODELS = ["full-hands-off", "full-hands-on"]
SPEED_TOL = 1e-6     # SPEC: critical speeds and stable ranges to better than 1e-6 m/s
AREA_RTOL = 1e-4     # SPEC: areas to better than 1e-4 relative
CLUSTER_RTOL = 1e-9  # factored cluster coefficients against LAPACK's named eigenvalues, relative to
#                      1 + |coefficient| (measured: 2e-11 at most over 2048 designs x 25 speeds)


def _designs(n: int, seed: int):
    rng = np.random.default_rng(seed)
    return apply_design({d.name: rng.uniform(d.low, d.high, n) for d in DORIA2019_TABLE2})


@pytest.mark.parametrize("model_id", TIRE_MODELS)
def test_speed_degree_is_the_rank_bound(model_id):
    """P2 = 0 and the term rank of P1 is 8 (five dynamic rows share four speed-dependent columns, and
    the four tire lags): the coefficients are polynomials of degree 8 in the speed at most."""
    P0, P1, P2 = get_model(model_id).state_polynomial(_designs(50, 1))
    assert not P2.any()
    assert speed_degree(P0, P1, P2) == 8
    assert max(np.linalg.matrix_rank(P1)) == 8


@pytest.mark.parametrize("model_id", TIRE_MODELS)
def test_speed_polynomial_has_the_clusters_of_the_named_eigenvalues(model_id):
    """At speeds between the interpolation speeds (also below the lowest, where the coefficients are
    smallest), Newton on the factors of the interpolated polynomial, started 1e-3 off, gives the slow
    quartic and the wobble's quadratic of the named eigenvalues, and the naming rule holds on them."""
    m = get_model(model_id)
    p = _designs(60, 2)
    poly = SpeedPolynomial.fit(m.state_polynomial(p), 0.2, 10.0)
    assert poly is not None and poly.speeds.size == 9
    v = np.array([0.21, 0.3, 0.77, 1.9, 3.3, 5.55, 8.1, 9.9])
    sw = sweep(m, p, v)
    want = node_data(sw, ["weave", "capsize", "wobble"])
    S0 = np.stack([want[f"slow:{i}"] for i in range(1, 5)])
    W0 = np.stack([want[f"wobble:{i}"] for i in range(1, 3)])
    inv = 1.0 / np.broadcast_to(np.asarray(p.sigma_gamma, dtype=float), (len(p),))[:, None]
    seed = (S0 * (1 + 1e-3), W0 * (1 + 1e-3), lag_seed(v * np.ones_like(inv), inv))
    (S, W, _), ok = clusters(poly.at(None, v), seed, -v * inv)
    assert ok.all()
    for got, exact in ((S, S0), (W, W0)):
        assert np.max(np.abs(got - exact) / (1 + np.abs(exact))) < CLUSTER_RTOL


def test_naming_conditions_reject_other_partitions():
    """The factors must be what the naming of their roots calls them: a wobble of larger modulus than
    a tire pair, a lag farther from the lag rate than a slow root, or a fast pair among the slow
    four are refused."""
    slow = [0.3 + 3j, 0.3 - 3j, -2.0, -9.0]
    wob = [-4 + 45j, -4 - 45j]
    lag = [-130.0, -131.0]
    tire = [-90 + 250j, -90 - 250j, -40 + 70j, -40 - 70j]
    rho = np.array([-133.0])

    def ok(S, W, L, T):
        return bool(named(*(monic_from_roots(np.array(x)[None])[1:] for x in (S, W, L, T)), rho)[0])

    assert ok(slow, wob, lag, tire)
    assert not ok(slow, tire[2:], lag, tire[:2] + wob)          # the "wobble" is not the smallest fast pair
    assert not ok([*slow[:2], -131.0, -9.0], wob, [-130.0, -2.0], tire)  # a slow root nearer the rate
    assert not ok([0.3 + 30j, 0.3 - 30j, -2.0, -9.0], wob, lag, tire)   # a fast pair in the slow four
    assert not ok(slow, wob, [-130 + 30j, -130 - 30j], tire)            # a fast pair as the lags
    assert not ok(slow, wob, lag, [-300.0, -301.0, *tire[:2]])          # slow roots among the tire pairs


@pytest.mark.parametrize("model_id", TIRE_MODELS)
def test_factored_scan_equals_eigenvalue_scan(model_id):
    """The fast scan of the tire models on their factored characteristic polynomial gives the indices
    of the same scan on LAPACK eigenvalues (the model without its speed polynomial)."""
    m = get_model(model_id)
    eig = dataclasses.replace(m, state_polynomial=None)
    p = _designs(200, 12)
    a, b = compute(m, p), compute(eig, p)
    np.testing.assert_array_equal(a.ambiguous, b.ambiguous)
    np.testing.assert_array_equal(a.exchange, b.exchange)
    for name in ("v_weave", "v_capsize", "v_wobble", "Ssr2", "Ssr3"):
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=SPEED_TOL, err_msg=name)
    for name in ("A_weave", "A_capsize", "A_wobble", "SsA2", "SsA3"):
        np.testing.assert_allclose(a[name], b[name], rtol=AREA_RTOL, err_msg=name)


def test_designs_that_fail_the_verification_use_eigenvalues(monkeypatch):
    """Where the factored data fail the checks (against the named eigenvalues at the first node, the
    directly computed polynomial at the node in the fit's widest gap), the design is evaluated by
    eigenvalues throughout: forcing that for every design gives the eigenvalue scan."""
    m = get_model("full-hands-off")
    p = _designs(40, 5)
    eig = compute(dataclasses.replace(m, state_polynomial=None), p)
    monkeypatch.setattr(truth_module, "VERIFY_RTOL", -1.0)
    forced = compute(m, p)
    for name in ("v_weave", "v_capsize", "v_wobble", "Ssr2", "A_weave", "A_wobble", "SsA3"):
        np.testing.assert_allclose(forced[name], eig[name], rtol=1e-12, atol=1e-12, err_msg=name)


def test_a_poor_fit_fails_the_direct_check(monkeypatch):
    """Coefficients off by 1e-6 relative at one interpolation speed (the start of the fit's widest gap)
    pass the check at ``v_min`` (a speed of the fit, untouched) but not the comparison with the
    polynomial computed directly at the node in that gap: every design is then evaluated by
    eigenvalues, and the scan equals the eigenvalue scan (with the poor fit it would not)."""
    m = get_model("full-hands-off")
    p = _designs(20, 6)
    eig = compute(dataclasses.replace(m, state_polynomial=None), p)
    fit = SpeedPolynomial.fit

    def poor(poly, v_lo, v_hi):
        good = fit(poly, v_lo, v_hi)
        coef = good.coef.copy()
        coef[1:, :, int(np.argmax(np.diff(good.speeds)))] *= 1.0 + 1e-6
        return dataclasses.replace(good, coef=coef)

    monkeypatch.setattr(SpeedPolynomial, "fit", staticmethod(poor))
    forced = compute(m, p)
    for name in ("v_weave", "v_wobble", "Ssr2", "Ssr3", "A_weave", "A_capsize", "A_wobble", "SsA3"):
        np.testing.assert_allclose(forced[name], eig[name], rtol=1e-12, atol=1e-12, err_msg=name)


def test_reference_scan_does_not_use_the_polynomial():
    """The reference scan stays on eigenvalues: it is the same with and without the speed polynomial."""
    m = get_model("full-hands-on")
    p = _designs(5, 8)
    s = IndexSettings(method="refine")
    a, b = compute(m, p, s), compute(dataclasses.replace(m, state_polynomial=None), p, s)
    for name in ("v_weave", "v_capsize", "Ssr2", "A_weave", "SsA3"):
        np.testing.assert_array_equal(a[name], b[name])
