"""The symbrim twin of the rider-arm linkage, evaluated (no-slip, rigid fork): mapping and linearisation.

The twin's equations are symbrim's, generated once into ``tests/_generated_symbrim_arms.py`` by
``derivations/symbrim_arms.py`` (from symbrim alone; that script's docstring says what is built): the
unconstrained Kane equations ``F(q, u, u') = Fr + Fr*`` over all speeds (``u = q'``), the holonomic
constraints ``g(q)`` (front contact, hands, Moore's horizontal elbow axes) and the constraint
Jacobian ``A(q)`` (holonomic rows, then the rolling constraints), for the bicycle with the arms and
for the bare Whipple bicycle, with the parameters named by role.

This module maps pyvalidate's parameters (Meijaard names; :func:`role_values`) onto those roles and
linearises, independently of ``derivations/linear_bicycle.py``: the constrained system
``F(q, u, u') + A(q)^T lambda = 0``, ``g(q) = 0``, ``A(q) u = 0`` about the steady motion: the
operating configuration is solved by Newton from the holonomic constraints, the steady multipliers
``lambda0`` from ``A0^T lambda0 = -F0`` (least squares, the residual checked), the Jacobians by
complex-step differentiation of the generated functions (exact to rounding), and the result is
projected on the admissible speeds ``U`` (``A0 U = 0``): ``U^T (dF + dA^T lambda0) = 0``.

Used by ``tests/test_symbrim_arms.py``; ``python -m tests.symbrim_arms_twin [arms]`` prints the
eigenvalues.
"""

from __future__ import annotations

import math

import numpy as np

from . import _generated_symbrim_arms as generated


def _moore_components(lam: float, dx: float, dz: float) -> tuple[float, float]:
    """Components along Moore's rear-frame x and z (pitched by ``lam``) of a benchmark-frame (x, z) vector."""
    cl, sl = math.cos(lam), math.sin(lam)
    return cl * dx - sl * dz, sl * dx + cl * dz


def _rotated_inertia(lam: float, ixx: float, iyy: float, izz: float, ixz: float) -> tuple[float, ...]:
    """Benchmark-frame inertia tensor expressed in Moore's frame (pitched by ``lam``): ixx, iyy, izz, izx."""
    cl, sl = math.cos(lam), math.sin(lam)
    R = np.array([[cl, 0.0, -sl], [0.0, 1.0, 0.0], [sl, 0.0, cl]])     # rows: Moore axes in benchmark axes
    inertia = np.array([[ixx, 0.0, ixz], [0.0, iyy, 0.0], [ixz, 0.0, izz]])
    J = R @ inertia @ R.T
    return J[0, 0], J[1, 1], J[2, 2], J[0, 2]


def _body(name: str, mass: float, ixx: float, iyy: float, izz: float, izx: float = 0.0) -> dict[str, float]:
    """Roles of a body: mass and central inertia (components in the body's own frame)."""
    return {f"{name}.mass": mass, f"{name}.Ixx": ixx, f"{name}.Iyy": iyy, f"{name}.Izz": izz,
            f"{name}.Ixz": izx, f"{name}.Ixy": 0.0, f"{name}.Iyz": 0.0}


def role_values(p: dict, arms: bool = True) -> dict[str, float]:
    """The twin's parameter roles from a pyvalidate parameter mapping ``p`` (Meijaard names).

    ``p`` holds the rear body B as it should be (for the hands-on model: the hands-on B of
    ``pyvalidate.models.full.hands_on_arrays``); ``arm_scale`` (default 1) scales the arm segments.
    """
    f = {k: float(val) for k, val in p.items()}
    lam, rR, rF, w, c = (f[k] for k in ("lam", "rR", "rF", "w", "c"))
    # --- geometry (Moore's parametrisation; vectors from the rear wheel centre, Moore axes) ---
    d1, _ = _moore_components(lam, w + c, rR)                     # the steer axis passes (w + c, 0)
    Xf, Zf = _moore_components(lam, w, rR - rF)                    # front wheel centre
    l1, l2 = _moore_components(lam, f["xB"], f["zB"] + rR)
    l3, l4 = _moore_components(lam, f["xH"] - w, f["zH"] + rF)
    # grips (right grip at +d7 along the front frame's y), relative to the steer hub point, Moore axes
    Xg, Zg = _moore_components(lam, w + f["dx_G"], f["z_G"] + rR)
    out = {"rear_frame.d1": d1, "rear_frame.l1": l1, "rear_frame.l2": l2, "front_frame.d3": Xf - d1,
           "front_frame.d2": Zf, "front_frame.l3": l3, "front_frame.l4": l4, "rear_wheel.radius": rR,
           "front_wheel.radius": rF, "rear_frame.l_bbx": 0.0, "rear_frame.l_bbz": 0.0,
           "front_frame.d6": Xg - d1, "front_frame.d7": f["y_G"], "front_frame.d8": Zg,
           "g": f["g"], "lam": lam}
    # --- masses and inertias ---
    out |= _body("rear_frame", f["mB"], *_rotated_inertia(lam, f["IBxx"], f["IByy"], f["IBzz"], f["IBxz"]))
    out |= _body("front_frame", f["mH"], *_rotated_inertia(lam, f["IHxx"], f["IHyy"], f["IHzz"], f["IHxz"]))
    out |= _body("rear_wheel", f["mR"], f["IRxx"], f["IRyy"], f["IRxx"])
    out |= _body("front_wheel", f["mF"], f["IFxx"], f["IFyy"], f["IFxx"])
    if not arms:
        return out
    # shoulders: the saddle point is the shoulders' mid point; pelvis and torso massless at it
    Xs, Zs = _moore_components(lam, f["x_S"], f["z_S"] + rR)
    out |= {"rear_frame.d4": Xs, "rear_frame.d5": Zs, "seat.yaw": 0.0, "seat.pitch": 0.0, "seat.roll": 0.0,
            "pelvis.hip_width": 0.0, "pelvis.com_height": 0.0, "sacrum.d_p_t": 0.0,
            "torso.shoulder_width": 2.0 * f["y_S"], "torso.shoulder_height": 0.0,
            "k_arm": f.get("k_arm", 0.0), "c_arm": f.get("c_arm", 0.0)}
    out |= _body("pelvis", 0.0, 0.0, 0.0, 0.0) | _body("torso", 0.0, 0.0, 0.0, 0.0)
    scale = f.get("arm_scale", 1.0)
    for side in ("left", "right"):
        out |= {f"{side}_arm.l_upper_arm": scale * f["l_ua"],
                f"{side}_arm.l_upper_arm_com": scale * f["d_ua"],
                f"{side}_arm.l_forearm": scale * f["l_fa"],
                f"{side}_arm.l_forearm_com": scale * f["d_fa"]}
        out |= _body(f"{side}_upper_arm", f["m_ua"], f["I_ua_tr"], f["I_ua_tr"], f["I_ua_ax"])
        out |= _body(f"{side}_forearm", f["m_fa"], f["I_fa_tr"], f["I_fa_tr"], f["I_fa_ax"])
    return out


def parameter_vector(spec: dict, values: dict[str, float]) -> np.ndarray:
    """The generated functions' ``p`` from role values; every role the twin has must be given, a role it
    lacks only with value 0 (e.g. a product of inertia symbrim does not carry), shared roles agree."""
    roles, unused = spec["roles"], set(spec["unused_roles"])
    missing = sorted((set(roles) | unused) - set(values))
    if missing:
        raise ValueError(f"no value for the symbrim roles {missing}")
    lost = sorted(k for k, val in values.items() if k not in roles and k not in unused and val != 0.0)
    if lost:
        raise ValueError(f"the symbrim twin has no parameter for the nonzero roles {lost}")
    pv = np.full(1 + max(roles.values()), np.nan)
    for role, i in roles.items():
        if not np.isnan(pv[i]) and pv[i] != values[role]:
            raise ValueError(f"roles sharing a symbrim symbol differ: {role} = {values[role]}, {pv[i]}")
        pv[i] = values[role]
    return pv


def _complex_jacobian(f, x0: np.ndarray, h: float = 1e-30) -> np.ndarray:
    """Jacobian of the analytic vector function ``f`` at ``x0`` by complex-step differentiation."""
    x0 = np.asarray(x0, dtype=complex)
    cols = []
    for j in range(x0.size):
        x = x0.copy()
        x[j] += 1j * h
        cols.append(np.imag(np.asarray(f(x), dtype=complex).ravel()) / h)
    return np.array(cols).T


class SymbrimTwin:
    """The generated symbrim model (``arms=False``: the bare Whipple bicycle) as numeric functions.

    ``functions``: the ``TWINS`` entry to use (default: the committed ``tests/_generated_symbrim_arms.py``;
    another generation, e.g. ``derivations/symbrim_arms.py``'s swivel variant, can be passed).
    """

    def __init__(self, arms: bool = True, functions: dict | None = None):
        self.spec = functions or generated.TWINS["arms" if arms else "bare"]
        self.arms = arms
        self._F, self._H, self._A, self._elbow = (self.spec[k] for k in ("F", "H", "A", "elbows"))
        self.names = list(self.spec["coordinates"])
        self.n = len(self.names)
        self.n_hol = self.spec["n_hol"]

    def index(self, name: str) -> int:
        return self.names.index(name)

    def linearise(self, p: dict, start: Linearisation | None = None, steps: int = 20) -> Linearisation:
        """The twin at the pyvalidate parameters ``p`` (rear body as it should be; :func:`role_values`).

        ``start``: a solved linearisation (e.g. the reference bicycle) from which the
        operating configuration is continued to ``p`` in ``steps`` parameter steps,
        so that the arms stay on the same branch (elbow below the shoulder-grip line).
        """
        pv = parameter_vector(self.spec, role_values(p, self.arms))
        if start is None:
            return Linearisation(self, pv, p)
        q = start.q0
        for k in range(1, steps + 1):
            r = k / steps
            q = Linearisation(self, (1 - r) * start.pv + r * pv, p, q_start=q).q0
        return Linearisation(self, pv, p, q_start=q)


class Linearisation:
    """The symbrim twin at one parameter set: operating point and reduced state matrix."""

    def __init__(self, twin: SymbrimTwin, pv: np.ndarray, p: dict, q_start: np.ndarray | None = None):
        self.twin, self.pv, self.p = twin, pv, p
        self.q0 = self._operating_point(q_start)

    def F(self, q, u, ud):
        return self.twin._F(q, u, ud, self.pv)

    def A(self, q):
        return np.asarray(self.twin._A(q, self.pv))

    def H(self, q):
        return np.asarray(self.twin._H(q, self.pv), dtype=float).ravel()

    def elbows(self) -> np.ndarray:
        """Left and right elbow points at the operating point (rows; benchmark axes, rear contact origin)."""
        return np.asarray(self.twin._elbow(self.q0, self.pv), dtype=float)

    def _operating_point(self, q_start: np.ndarray | None) -> np.ndarray:
        """Upright, straight configuration: roll = steer = 0; pitch and arm angles from the constraints.

        Newton from ``q_start`` or else from the pitch ``lam`` and the arms hanging
        forward with the elbow slightly bent (on the reference bicycle this gives
        the branch with the elbow below the shoulder-grip line; checked by the
        tests against the closed-form elbow point).
        """
        tw = self.twin
        q0 = np.zeros(tw.n)
        q0[tw.index("bicycle_q5")] = float(self.p["lam"])
        dep = [tw.index("bicycle_q5")]
        guess = {"shoulder_q_flexion": -1.0, "shoulder_q_adduction": 0.2, "shoulder_q_rotation": 0.0,
                 "arm_q_elbow_flexion": -0.3}
        if tw.arms:
            for side in ("left", "right"):
                for k, val in guess.items():
                    i = tw.index(f"{side}_{k}")
                    q0[i] = val
                    dep.append(i)
        self.dep_q = dep
        if q_start is not None:
            q0[dep] = q_start[dep]
        for _ in range(60):
            h = self.H(q0)
            J = self.A(q0).astype(float)[: tw.n_hol][:, dep]
            step = np.linalg.solve(J, -h)
            q0[dep] += step
            if np.max(np.abs(step)) < 1e-15:
                break
        q0[dep] = np.angle(np.exp(1j * q0[dep]))          # angles in (-pi, pi]
        h = self.H(q0)
        if np.max(np.abs(h)) > 1e-13:
            raise RuntimeError(f"operating point not found: constraint residual {np.max(np.abs(h)):.2e}")
        return q0

    def state_matrix(self, v: float) -> tuple[np.ndarray, dict]:
        """Reduced state matrix of (roll, steer, roll rate, steer rate, rear-wheel rate) at speed ``v``."""
        tw, q0 = self.twin, self.q0
        n = tw.n
        rR = float(self.p["rR"])
        A0 = self.A(q0).astype(float)
        # steady motion: independent speeds roll rate 0, steer rate 0, rear wheel -v/rR
        ind_u = [tw.index("bicycle_q4"), tw.index("bicycle_q7"), tw.index("bicycle_q6")]
        dep_u = [i for i in range(n) if i not in ind_u]
        u0 = np.zeros(n)
        u0[tw.index("bicycle_q6")] = -v / rR
        u0[dep_u] = np.linalg.solve(A0[:, dep_u], -A0[:, ind_u] @ u0[ind_u])
        ud0 = np.zeros(n)
        F0 = np.asarray(self.F(q0, u0, ud0), dtype=float).ravel()
        lam0, *_ = np.linalg.lstsq(A0.T, -F0, rcond=None)
        eq_residual = np.max(np.abs(F0 + A0.T @ lam0)) / max(1.0, np.max(np.abs(F0)))
        Fq = _complex_jacobian(lambda x: self.F(x, u0, ud0), q0)
        Fu = _complex_jacobian(lambda x: self.F(q0, x, ud0), u0)
        Fud = _complex_jacobian(lambda x: self.F(q0, u0, x), ud0)
        Lq = _complex_jacobian(lambda x: self.A(x).T @ lam0, q0)
        Cq = _complex_jacobian(lambda x: self.A(x) @ u0, q0)
        # holonomic: dq = Q dq_ind
        Gh = A0[: tw.n_hol]
        ind_q = [i for i in range(n) if i not in self.dep_q]
        Q = np.zeros((n, len(ind_q)))
        Q[ind_q, range(len(ind_q))] = 1.0
        Q[self.dep_q] = -np.linalg.solve(Gh[:, self.dep_q], Gh[:, ind_q])
        # velocity constraints: du = U du_ind + W dq_ind (U spans the admissible speeds, A0 U = 0)
        U = np.zeros((n, len(ind_u)))
        U[ind_u, range(len(ind_u))] = 1.0
        U[dep_u] = -np.linalg.solve(A0[:, dep_u], A0[:, ind_u])
        W = np.zeros((n, len(ind_q)))
        W[dep_u] = -np.linalg.solve(A0[:, dep_u], Cq @ Q)
        Sq = np.zeros((len(ind_q), n))
        Sq[range(len(ind_q)), ind_q] = 1.0
        # dq_ind' = Sq (U du_ind + W dq_ind);  du' = U du_ind' + W dq_ind';  U^T (dF + dA^T lambda0) = 0
        Kqq = Sq @ W
        Kqu = Sq @ U
        Mr = U.T @ Fud @ U
        Rq = U.T @ ((Fq + Lq) @ Q + Fu @ W + Fud @ W @ Kqq)
        Ru = U.T @ (Fu @ U + Fud @ W @ Kqu)
        nqi = len(ind_q)
        Afull = np.zeros((nqi + 3, nqi + 3))
        Afull[:nqi, :nqi] = Kqq
        Afull[:nqi, nqi:] = Kqu
        Afull[nqi:, :nqi] = -np.linalg.solve(Mr, Rq)
        Afull[nqi:, nqi:] = -np.linalg.solve(Mr, Ru)
        # keep roll, steer and the three independent speeds (the other coordinates are cyclic)
        keep_q = [ind_q.index(tw.index("bicycle_q4")), ind_q.index(tw.index("bicycle_q7"))]
        drop = [i for i in range(nqi) if i not in keep_q]
        keep = [*keep_q, nqi, nqi + 1, nqi + 2]
        cyclic = np.max(np.abs(Afull[np.ix_(keep, drop)])) if drop else 0.0
        info = {"equilibrium_residual": eq_residual, "cyclic_columns": cyclic, "lambda0": lam0,
                "mass_matrix": -Mr}
        return Afull[np.ix_(keep, keep)], info

    def eigenvalues(self, v: float) -> np.ndarray:
        """The four roll/steer eigenvalues at speed ``v`` (the rear-wheel speed root, zero, removed)."""
        A, _info = self.state_matrix(v)
        ev = np.linalg.eigvals(A)
        k = int(np.argmin(np.abs(ev)))
        if abs(ev[k]) > 1e-9 * max(1.0, np.max(np.abs(ev))):
            raise RuntimeError(f"no zero root (rear-wheel speed) at v = {v}: {ev}")
        return np.delete(ev, k)


if __name__ == "__main__":
    import sys

    from pyvalidate.models.full import hands_on_arrays
    from pyvalidate.parameters import ParameterSet

    arms = "arms" in sys.argv
    p = ParameterSet.benchmark().as_dict()
    if arms:
        q, _ = hands_on_arrays(ParameterSet.benchmark())
        p = {k: float(np.asarray(val)) for k, val in q.items()}
    lin = SymbrimTwin(arms=arms).linearise(p)
    print("q0 =", dict(zip(lin.twin.names, lin.q0.round(6), strict=True)))
    if arms:
        print("elbows", lin.elbows().round(4).tolist())
    for v in (1.0, 3.0, 5.0, 7.0, 10.0):
        A, info = lin.state_matrix(v)
        print(v, np.sort_complex(lin.eigenvalues(v)), info["equilibrium_residual"], info["cyclic_columns"])
