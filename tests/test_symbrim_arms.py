"""Independent check of the rider-arm linkage: a symbrim twin against our derivation (issue 12, item 1).

The no-slip, rigid-fork bicycle with the hands-on arms is built twice:

* ``derivations/linear_bicycle.py``, model ``wcbm-hands-on`` (the closed-form arm
  kinematics of ``arm_kinematics()`` carried by the rear frame, Kane's method
  linearised by Taylor expansion; not in the engine: printed by that script's code
  generator into ``tests/_generated_wcbm_hands_on.py``);
* symbrim (``tests/symbrim_arms_twin.py``): Whipple bicycle, spherical shoulders,
  pin elbows, holonomic hand grips, Moore's horizontal-elbow-axis constraint,
  unconstrained Kane equations (generated from symbrim alone into
  ``tests/_generated_symbrim_arms.py``) plus multipliers, linearised numerically-exactly
  (complex step) and projected on the admissible motions.

They share only the parameter values.  Both generated files come from
``derivations/symbrim_arms.py`` (``.venv/bin/python derivations/symbrim_arms.py``, about
2 min); the first tests fail when a generating script or the pinned symbrim changed
without regenerating.  ``TOL_EIG``: the two derivations are exact
up to rounding, so their eigenvalues must agree to far better than 1e-8 relative
(measured: 6e-16 to 4e-13).  docs/models.md, ``full-hands-on``, "Independent check of
the arm linkage (symbrim)".
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import pathlib
import tomllib

import numpy as np
import pytest

from pyvalidate.models import wcbm
from pyvalidate.models.full import hands_on_arrays
from pyvalidate.parameters import ParameterSet

from . import _generated_symbrim_arms as generated_twin
from . import _generated_wcbm_hands_on as generated_derivation
from . import symbrim_arms_twin as twin_mod

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: relative eigenvalue tolerance; source: two independent exact derivations (agreement 6e-16 to 4e-13)
TOL_EIG = 1e-8
#: elbow point of rider-parameters.md §4.2 (4 decimals printed there): tolerance of that rounding
TOL_ELBOW = 2e-4
SPEEDS = (1.0, 3.0, 5.0, 7.0, 10.0)
ARM_MASS_FIELDS = ("m_ua", "m_fa", "I_ua_ax", "I_ua_tr", "I_fa_ax", "I_fa_tr")
GENERATOR = ROOT / "derivations" / "symbrim_arms.py"
REGENERATE = "regenerate with: .venv/bin/python derivations/symbrim_arms.py"


def _sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _pinned(name: str) -> str:
    """The version ``name==X`` pinned in pyproject.toml's ``test`` extra."""
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    (pin,) = [d for d in extra if d.split("==")[0].strip() == name]
    return pin.split("==")[1].strip()


class Derivation:
    """``wcbm-hands-on`` of our derivation, with the arm segments from ``arm_kinematics()``."""

    def matrices(self, q: dict):
        p = dict(q)
        p.update({k: float(val) for k, val in generated_derivation.arm_right(p).items()})
        E, (A0, A1, A2), _Bf = generated_derivation.wcbm_hands_on(p, ())
        return E, A0, A1, A2

    def eigenvalues(self, q: dict, speeds) -> list[np.ndarray]:
        E, A0, A1, A2 = self.matrices(q)
        return [np.linalg.eigvals(np.linalg.solve(E, A0 + v * A1 + v**2 * A2)) for v in speeds]


def _floats(q: dict) -> dict:
    return {k: float(np.asarray(val)) for k, val in q.items()}


def _reference_shoulder_grip() -> float:
    d = {f.name: f.default for f in dataclasses.fields(ParameterSet)}
    return float(np.linalg.norm([d["w"] + d["dx_G"] - d["x_S"], d["y_G"] - d["y_S"], d["z_G"] - d["z_S"]]))


def _hands_on(p: dict) -> dict:
    """Hands-on parameters (rear body of ``hands_on_arrays``) and the twin's arm scale |G - S| / D0."""
    q = _floats(hands_on_arrays(p)[0])
    gs = np.linalg.norm([q["w"] + q["dx_G"] - q["x_S"], q["y_G"] - q["y_S"], q["z_G"] - q["z_S"]])
    q["arm_scale"] = float(gs / _reference_shoulder_grip())
    return q


def _closed_form_elbow(q: dict) -> np.ndarray:
    """Right elbow of rider-parameters §4.2 (elbow in the vertical plane through S-G, below the line)."""
    S = np.array([q["x_S"], q["y_S"], q["z_S"]])
    G = np.array([q["w"] + q["dx_G"], q["y_G"], q["z_G"]])
    lu, lf = q["arm_scale"] * q["l_ua"], q["arm_scale"] * q["l_fa"]
    d = np.linalg.norm(G - S)
    u = (G - S) / d
    down = np.array([0.0, 0.0, 1.0]) - u[2] * u
    down /= np.linalg.norm(down)
    ca = (lu**2 + d**2 - lf**2) / (2 * lu * d)
    return S + lu * (ca * u + np.sqrt(1 - ca**2) * down)


def _rel_diff(a, b) -> float:
    a, b = np.sort_complex(np.asarray(a)), np.sort_complex(np.asarray(b))
    assert a.shape == b.shape == (4,)
    return float(np.max(np.abs(a - b) / np.abs(b)))


#: a design away from the reference: geometry, masses, shoulder, grip and the arm impedance all moved
VARIED = {"w": 1.12, "c": 0.1, "lam": 0.33, "rR": 0.32, "rF": 0.34, "xB": 0.35, "zB": -0.95, "xH": 0.95,
          "zH": -0.72, "mH": 4.5, "IBxz": 2.0, "x_S": 0.27, "z_S": -1.45, "dx_G": -0.40, "y_G": 0.28,
          "z_G": -0.99, "m_ua": 2.3, "I_fa_tr": 0.025, "k_arm": 15.0, "c_arm": 1.5}


def test_generated_twin_is_from_the_committed_script_and_the_pinned_symbrim():
    assert generated_twin.GENERATOR_SHA256 == _sha256(GENERATOR), REGENERATE
    assert generated_twin.SYMBRIM_VERSION == _pinned("symbrim"), REGENERATE
    try:
        installed = importlib.metadata.version("symbrim")
    except importlib.metadata.PackageNotFoundError:
        installed = generated_twin.SYMBRIM_VERSION      # not needed to run the check, only to regenerate
    assert installed == generated_twin.SYMBRIM_VERSION, REGENERATE


def test_generated_derivation_is_from_the_committed_derivation():
    assert generated_derivation.GENERATOR_SHA256 == _sha256(GENERATOR), REGENERATE
    assert generated_derivation.DERIVATION_SHA256 == _sha256(ROOT / "derivations" / "linear_bicycle.py"), (
        REGENERATE)
    assert generated_derivation.MODELS == ("wcbm-hands-on",)


def test_twin_mapping_covers_every_symbrim_parameter():
    """Every symbrim parameter of both twins gets a value; a value symbrim has no parameter for is 0."""
    for arms in (True, False):
        spec = generated_twin.TWINS["arms" if arms else "bare"]
        pv = twin_mod.parameter_vector(spec, twin_mod.role_values(ParameterSet.benchmark().as_dict(), arms))
        assert np.all(np.isfinite(pv))
    with pytest.raises(ValueError, match="no value"):
        twin_mod.parameter_vector(spec, {})


@pytest.fixture(scope="module")
def twin():
    return twin_mod.SymbrimTwin(arms=True)


@pytest.fixture(scope="module")
def derivation():
    return Derivation()


def test_twin_configuration_is_the_closed_form_arm(twin):
    """Operating point: hands on the grips, elbow axes horizontal, elbow at rider-parameters §4.2's point."""
    lin = twin.linearise(_hands_on(ParameterSet.benchmark().as_dict()))
    assert np.max(np.abs(lin.H(lin.q0))) < 1e-13
    assert lin.q0[twin.index("bicycle_q5")] == pytest.approx(ParameterSet.benchmark().lam, abs=1e-14)
    elbows = lin.elbows()
    ref = np.array([[0.3873, -0.2181, -1.2292], [0.3873, 0.2181, -1.2292]])
    np.testing.assert_allclose(elbows, ref, atol=TOL_ELBOW)
    np.testing.assert_allclose(elbows[1], _closed_form_elbow(lin.p), atol=1e-12)
    _A, info = lin.state_matrix(5.0)
    assert info["equilibrium_residual"] < 1e-12     # the steady motion is an equilibrium with multipliers
    assert info["cyclic_columns"] < 1e-12           # roll/steer do not depend on x, y, yaw, wheel angles


@pytest.mark.parametrize("design", ["reference", "varied"])
def test_symbrim_twin_matches_derivation(twin, derivation, design):
    p = ParameterSet.benchmark().as_dict()
    if design == "varied":
        p.update(VARIED)
    q = _hands_on(p)
    lin = twin.linearise(q, start=None if design == "reference" else
                         twin.linearise(_hands_on(ParameterSet.benchmark().as_dict())))
    np.testing.assert_allclose(lin.elbows()[1], _closed_form_elbow(q), atol=1e-12)
    ours = derivation.eigenvalues(q, SPEEDS)
    for v, ev_ours in zip(SPEEDS, ours, strict=True):
        ev_twin = lin.eigenvalues(v)
        assert _rel_diff(ev_twin, ev_ours) < TOL_EIG, (design, v, np.sort_complex(ev_twin),
                                                         np.sort_complex(ev_ours))


def test_massless_arms_give_the_wcbm_with_the_hands_on_rear_body(twin, derivation):
    """Limit: massless arms -> the WCBM (Meijaard 2007 App. A) with B moved by (dxB_ho, dzB_ho)."""
    p = ParameterSet.benchmark().as_dict()
    p.update(dict.fromkeys(ARM_MASS_FIELDS, 0.0))
    q = _hands_on(p)
    assert q["mB"] == p["mB"] and q["xB"] == pytest.approx(p["xB"] + p["dxB_ho"])
    M, C1, K0, K2 = (np.asarray(a) for a in wcbm.canonical(q))
    lin = twin.linearise(q)
    ours = derivation.eigenvalues(q, SPEEDS)
    for v, ev_ours in zip(SPEEDS, ours, strict=True):
        K = q["g"] * K0 + v**2 * K2
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, v * C1)]])
        ev_ref = np.linalg.eigvals(A)
        assert _rel_diff(lin.eigenvalues(v), ev_ref) < TOL_EIG, v
        assert _rel_diff(ev_ours, ev_ref) < TOL_EIG, v


def test_bare_symbrim_whipple_gives_the_published_benchmark_eigenvalues():
    """The bicycle part of the mapping alone: Meijaard et al. 2007, Table 2 / SPEC, v = 5 m/s (9 decimals)."""
    p = ParameterSet.benchmark().as_dict()
    lin = twin_mod.SymbrimTwin(arms=False).linearise(p)
    published = np.array([-0.775341882 + 4.464867714j, -0.775341882 - 4.464867714j, -0.322866429,
                          -14.078389693])
    assert _rel_diff(lin.eigenvalues(5.0), published) < TOL_EIG
