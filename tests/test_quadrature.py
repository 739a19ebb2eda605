"""The batched adaptive Gauss-Kronrod quadrature of the stability areas (``pyvalidate.quadrature``)."""

import numpy as np

from pyvalidate.quadrature import GAUSS, KRONROD, NODES, integrate

EXACT_RTOL = 1e-13  # a rule that is exact for the integrand: rounding only
ADAPT_ATOL = 1e-8   # adaptive result against the closed form, tolerances 1e-10


def test_gauss_nodes_are_the_seven_point_gauss_legendre_nodes():
    x, w = np.polynomial.legendre.leggauss(7)
    on = GAUSS > 0
    np.testing.assert_allclose(NODES[on], 0.5 * (x + 1), rtol=0, atol=1e-15)
    np.testing.assert_allclose(GAUSS[on], 0.5 * w, rtol=1e-14)
    assert abs(KRONROD.sum() - 1) < 1e-15


def test_kronrod_rule_is_exact_to_degree_22():
    for k in range(23):
        assert abs(KRONROD @ NODES**k - 1 / (k + 1)) < EXACT_RTOL


def test_polynomial_through_the_smoothstep_substitution_is_exact():
    """A degree-6 polynomial becomes degree 20 in t after u = lo + h (3t^2 - 2t^3): within the rule."""
    lo, hi = np.array([0.3, -1.0]), np.array([2.0, 0.5])
    res = integrate(lambda idx, u: {"f": u**6 - 2 * u}, np.array([0, 1]), lo, hi, 2)
    want = (hi**7 - lo**7) / 7 - (hi**2 - lo**2)
    np.testing.assert_allclose(res["f"], want, rtol=EXACT_RTOL)


def test_sharp_feature_is_resolved_by_halving():
    """sqrt(e^2 + (u - c)^2) with e = 1e-3 (a pair of roots passing close): one rule is off, halving
    reaches the closed form; several segments per owner are summed."""
    e, c = 1e-3, 0.37

    def prim(u):
        x = u - c
        return 0.5 * (x * np.sqrt(e * e + x * x) + e * e * np.arcsinh(x / e))

    owner = np.array([0, 0, 1])
    lo, hi = np.array([0.0, 0.5, 0.0]), np.array([0.5, 1.0, 1.0])
    f = lambda idx, u: {"f": np.sqrt(e * e + (u - c) ** 2)}  # noqa: E731
    one = integrate(f, owner, lo, hi, 2, max_depth=0)
    res = integrate(f, owner, lo, hi, 2, atol=1e-10, rtol=1e-10)
    want = np.array([prim(1.0) - prim(0.0)] * 2)
    assert np.max(np.abs(one["f"] - want)) > 1e3 * ADAPT_ATOL
    np.testing.assert_allclose(res["f"], want, rtol=0, atol=ADAPT_ATOL)
