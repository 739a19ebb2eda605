"""The characteristic polynomials of the second-order models and the closed forms the fast scan
builds on them (``pyvalidate.charpoly``)."""

import dataclasses

import numpy as np
import pytest

from pyvalidate.charpoly import factor_pair, quadratic_matrix_det
from pyvalidate.design import DORIA2019_TABLE2, apply_design
from pyvalidate.indices import compute
from pyvalidate.models import get_model

COEF_RTOL = 1e-11   # relative to 1 + |coefficient|: closed form against np.poly of LAPACK eigenvalues
SPEED_TOL = 1e-6    # SPEC: critical speeds to better than 1e-6 m/s
AREA_RTOL = 1e-4    # SPEC: areas to better than 1e-4 relative
DIVISION_RTOL = 1e-10  # quotient of a sextic with coefficients up to 1e5: a few ulps of the largest


def _designs(n: int, seed: int):
    rng = np.random.default_rng(seed)
    return apply_design({d.name: rng.uniform(d.low, d.high, n) for d in DORIA2019_TABLE2})


@pytest.mark.parametrize("model_id", ["wcbm", "wcbm-cfa"])
def test_characteristic_polynomial_has_the_eigenvalues_as_roots(model_id):
    m = get_model(model_id)
    p = _designs(20, 3)
    v = np.linspace(0.0, 10.0, 11)
    c = m.characteristic(p, v)
    assert c.shape == (20, 11, m.n_states + 1)
    want = np.array([[np.poly(e).real for e in row] for row in np.linalg.eigvals(m.state_matrix(p, v))])
    got = c / c[..., :1]
    assert np.max(np.abs(got - want) / (1 + np.abs(want))) < COEF_RTOL


def test_quadratic_matrix_det_of_a_diagonal_system():
    """det(diag(m_i s^2 + c_i s + k_i)) is the product of the three quadratics."""
    M, C, K = np.diag([2.0, 3.0, 5.0]), np.diag([1.0, -2.0, 0.5]), np.diag([4.0, 1.0, -3.0])
    want = np.polymul(np.polymul([2.0, 1.0, 4.0], [3.0, -2.0, 1.0]), [5.0, 0.5, -3.0])
    np.testing.assert_allclose(quadratic_matrix_det(M, C, K), want, rtol=1e-14)


def test_factor_pair_divides_out_the_pair():
    roots = np.array([-3 + 40j, -3 - 40j, 0.5 + 2j, 0.5 - 2j, -1.0, -8.0])
    c = np.poly(roots).real
    z, q, ok = factor_pair(c[None], np.array([-2.5 + 41j]))
    assert ok[0]
    assert abs(z[0] - roots[0]) < 1e-12 * abs(roots[0])
    np.testing.assert_allclose(q[0], np.poly(roots[2:]).real, rtol=DIVISION_RTOL)
    _, _, ok = factor_pair(c[None], np.array([0.4 + 0.0j]))   # a real start stays real: not a pair
    assert not ok[0]


def test_factored_cfa_scan_equals_eigenvalue_scan():
    """The CFA's fast scan takes its node data from the factored sextic; fed with LAPACK eigenvalues
    at the nodes instead it gives the same indices."""
    m = get_model("wcbm-cfa")
    eig = dataclasses.replace(m, characteristic=None)
    p = _designs(200, 12)
    a, b = compute(m, p), compute(eig, p)
    np.testing.assert_array_equal(a.ambiguous, b.ambiguous)
    for name in ("v_weave", "v_capsize", "v_wobble", "Ssr2", "Ssr3"):
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=SPEED_TOL)
    for name in ("A_weave", "A_capsize", "A_wobble", "SsA2", "SsA3"):
        np.testing.assert_allclose(a[name], b[name], rtol=AREA_RTOL)
