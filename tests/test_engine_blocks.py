"""The fast scan's array work split into blocks (of points, of matrices, of designs) so that its
temporaries stay small: the blocks change no index, and batching changes no closed-form root."""

import numpy as np
import pytest

from pyvalidate import charpoly
from pyvalidate.charpoly import quartic_factors
from pyvalidate.design import DORIA2019_TABLE2, apply_design
from pyvalidate.indices import INDEX_NAMES, compute, factored, interpolation, pieces


def _designs(n: int, seed: int):
    rng = np.random.default_rng(seed)
    return apply_design({d.name: rng.uniform(d.low, d.high, n) for d in DORIA2019_TABLE2})


@pytest.mark.parametrize("model_id", ["wcbm-cfa", "full-hands-on"])
def test_blocks_do_not_change_the_indices(monkeypatch, model_id):
    """Tiny blocks (every stage cut into many) give the indices of one pass, to the bit: each block's
    values are computed by the same operations on the same numbers."""
    p = _designs(40, 3)
    whole = compute(model_id, p)
    for module, name, size in ((interpolation, "BLOCK", 50), (pieces, "BLOCK", 50),
                               (charpoly, "BALANCE_BLOCK", 7), (factored, "HESSENBERG_BLOCK", 20)):
        monkeypatch.setattr(module, name, size)
    blocked = compute(model_id, p)
    for k in INDEX_NAMES:
        np.testing.assert_array_equal(blocked[k], whole[k], err_msg=k)
    assert blocked.events == whole.events


def test_quartic_factors_in_a_batch_equal_one_at_a_time():
    """A batch mixing quartics with one real root of Ferrari's resolvent (two real roots and a pair)
    and with three (four real roots, or two pairs) gives each quartic the factors it gets alone."""
    rng = np.random.default_rng(7)
    roots = []
    for kind in range(60):
        a = complex(rng.normal(-1, 1), rng.uniform(0.5, 5))
        b = complex(rng.normal(-3, 1), rng.uniform(0.5, 5))
        real = rng.normal(-2, 2, 4).tolist()
        roots.append([a, a.conjugate(), *real[:2]] if kind % 3 == 0 else
                     real if kind % 3 == 1 else [a, a.conjugate(), b, b.conjugate()])
    coef = np.array([np.poly(r).real[1:] for r in roots]).T          # (4, 60)
    together = quartic_factors(*coef)
    for j in range(coef.shape[1]):
        alone = quartic_factors(*(np.array([x]) for x in coef[:, j]))
        assert [float(x[j]) for x in together] == [float(x[0]) for x in alone]
