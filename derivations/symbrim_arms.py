"""Generate the committed numeric code of the symbrim check of the arm linkage (tests/test_symbrim_arms.py).

Run from the repository root with the project's venv (the ``test`` extra pins symbrim)::

    .venv/bin/python derivations/symbrim_arms.py           # write both files (about 2 min)
    .venv/bin/python derivations/symbrim_arms.py --check   # regenerate in memory, compare with them
    .venv/bin/python derivations/symbrim_arms.py --swivel roll --twin-out /tmp/roll.py   # a variant

It writes two files, each from one source only:

* ``tests/_generated_symbrim_arms.py``: **the twin, from symbrim alone** (nothing of pyvalidate or of
  ``derivations/linear_bicycle.py`` is imported for it).  The bicycle is symbrim's Whipple bicycle
  (Moore's convention: ``RigidRearFrame``/``RigidFrontFrame`` in Moore's parametrisation,
  ``KnifeEdgeWheel``, ``FlatGround``, ``NonHolonomicTire``), the rider a massless pelvis and torso
  welded to the rear frame (``FixedSeat``, ``FixedSacrum``; they only carry the shoulder points), arms
  ``PinElbowStickLeftArm``/``PinElbowStickRightArm`` with ``SphericalLeftShoulder``/
  ``SphericalRightShoulder`` and the hands held on the handlebar by ``HolonomicHandGrips``.  The
  swivel freedom of each arm (rotation about the shoulder-grip line) is removed by one extra holonomic
  constraint, Moore's rule that the elbow axis (``upper_arm.y``, the pin axis) stays horizontal in the
  rear frame: ``upper_arm.y . e = 0`` with ``e`` the rear-frame-fixed direction that is vertical in
  the nominal configuration.  Kane's equations are formed *without* the constraints
  (``F = Fr + Fr*`` over all speeds, ``u = q'``); the file holds ``F(q, u, u', p)``, the holonomic
  constraints ``H(q, p)``, the constraint Jacobian ``A(q, p)`` (holonomic rows, then the
  nonholonomic ones, linear in ``u``) and the elbow points, for the model with the arms and for the
  bare Whipple bicycle, as plain numpy code (complex-safe: the twin differentiates it by complex
  step).  The parameters are named by *role* (``rear_frame.d1``, ``left_upper_arm.mass``, ...);
  ``tests/symbrim_arms_twin.py`` maps pyvalidate's parameters onto the roles and linearises.
* ``tests/_generated_wcbm_hands_on.py``: **our derivation**, model ``wcbm-hands-on`` of
  ``derivations/linear_bicycle.py`` (no twist, no tires, the arms; not in the engine) with its arm
  kinematics ``arm_kinematics()``, printed by that script's own code generator.

Each file records the SHA-256 of the scripts it comes from and (the twin) the symbrim version;
the tests fail when a script or the pinned symbrim changed without regenerating.  A variant twin
(``--swivel roll``: the elbow axis horizontal in the roll frame) is evaluated with
``SymbrimTwin(functions=runpy.run_path("/tmp/roll.py")["TWINS"]["arms"])`` (tests/symbrim_arms_twin.py).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import importlib.util
import pathlib
import sys

import sympy as sp
import sympy.physics.mechanics as me

ROOT = pathlib.Path(__file__).resolve().parents[1]
TWIN_OUT = ROOT / "tests" / "_generated_symbrim_arms.py"
DERIVATION_OUT = ROOT / "tests" / "_generated_wcbm_hands_on.py"
#: twin-level symbols (not symbrim's): gravity, the nominal pitch of Moore's frames, the arm impedance
G, LAM, K_ARM, C_ARM = sp.symbols("g_twin lam_twin k_arm_twin c_arm_twin")
EXTRA_ROLES = {"g": G, "lam": LAM, "k_arm": K_ARM, "c_arm": C_ARM}


def sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# ----------------------------------------------------------------------------------- the twin (symbrim)
def build(arms: bool = True):
    """The symbrim BicycleRider (arms) or WhippleBicycle (no arms), defined up to its constraints."""
    import symbrim as sb

    bike = sb.WhippleBicycle("bicycle")
    bike.ground = sb.FlatGround("ground")
    bike.rear_frame = sb.RigidRearFrame("rear_frame")
    bike.front_frame = sb.RigidFrontFrame("front_frame")
    bike.rear_wheel = sb.KnifeEdgeWheel("rear_wheel")
    bike.front_wheel = sb.KnifeEdgeWheel("front_wheel")
    bike.rear_tire = sb.NonHolonomicTire("rear_tire")
    bike.front_tire = sb.NonHolonomicTire("front_tire")
    if not arms:
        model = bike
    else:
        rider = sb.Rider("rider")
        rider.pelvis = sb.PlanarPelvis("pelvis")
        rider.torso = sb.PlanarTorso("torso")
        rider.sacrum = sb.FixedSacrum("sacrum")
        rider.left_arm = sb.PinElbowStickLeftArm("left_arm")
        rider.right_arm = sb.PinElbowStickRightArm("right_arm")
        rider.left_shoulder = sb.SphericalLeftShoulder("left_shoulder")
        rider.right_shoulder = sb.SphericalRightShoulder("right_shoulder")
        model = sb.BicycleRider("bicycle_rider")
        model.bicycle = bike
        model.rider = rider
        model.seat = sb.FixedSeat("seat")
        model.hand_grips = sb.HolonomicHandGrips("hand_grips")
    model.define_connections()
    model.define_objects()
    model.define_kinematics()
    model.define_loads()
    model.define_constraints()
    return model, bike


def _inertia_roles(name: str, body) -> dict[str, sp.Symbol]:
    """Roles ``<name>.Ixx``, ... of a body's central inertia (components in its own frame)."""
    mat = body.central_inertia.to_matrix(body.frame)
    out = {}
    for i in range(3):
        for j in range(i, 3):
            e = mat[i, j]
            if mat[j, i] != e:
                raise ValueError(f"inertia of {body.name} not symmetric")
            if e.is_Symbol:
                out[f"{name}.I{'xyz'[i]}{'xyz'[j]}"] = e
            elif e != 0:
                raise ValueError(f"unexpected inertia entry {e} of {body.name}")
    return out


def parameter_roles(model, bike, arms: bool) -> dict[str, sp.Symbol]:
    """Role name -> symbrim symbol of every parameter the mapping of ``tests/symbrim_arms_twin.py`` sets."""
    rf, ff = bike.rear_frame, bike.front_frame
    roles = {f"rear_frame.{k}": rf.symbols[k] for k in ("d1", "l1", "l2", "l_bbx", "l_bbz")}
    roles |= {f"front_frame.{k}": ff.symbols[k] for k in ("d2", "d3", "l3", "l4", "d6", "d7", "d8")}
    roles |= {"rear_wheel.radius": bike.rear_wheel.radius, "front_wheel.radius": bike.front_wheel.radius}
    bodies = {"rear_frame": rf.body, "front_frame": ff.body, "rear_wheel": bike.rear_wheel.body,
              "front_wheel": bike.front_wheel.body}
    if arms:
        rider = model.rider
        roles |= {"rear_frame.d4": rf.symbols["d4"], "rear_frame.d5": rf.symbols["d5"],
                  **{f"seat.{k}": model.seat.symbols[k] for k in ("yaw", "pitch", "roll")},
                  **{f"pelvis.{k}": rider.pelvis.symbols[k] for k in ("hip_width", "com_height")},
                  "sacrum.d_p_t": rider.sacrum.symbols["d_p_t"],
                  **{f"torso.{k}": rider.torso.symbols[k] for k in ("shoulder_width", "shoulder_height")}}
        bodies |= {"pelvis": rider.pelvis.body, "torso": rider.torso.body}
        for side, arm in (("left", rider.left_arm), ("right", rider.right_arm)):
            roles |= {f"{side}_arm.{k}": arm.symbols[k]
                      for k in ("l_upper_arm", "l_upper_arm_com", "l_forearm", "l_forearm_com")}
            bodies |= {f"{side}_upper_arm": arm.upper_arm, f"{side}_forearm": arm.forearm}
    for name, body in bodies.items():
        roles[f"{name}.mass"] = body.mass
        roles |= _inertia_roles(name, body)
    return roles | (EXTRA_ROLES if arms else {"g": G, "lam": LAM})


def _swivel_constraints(model, bike, swivel: str) -> list:
    """Moore's rule per arm: the elbow axis stays horizontal ("rear": in the rear frame at the nominal
    pitch ``lam``, as our derivation reads it; "roll": in the roll frame, a variant; "none": free)."""
    if swivel == "none":
        return []
    if swivel not in ("rear", "roll"):
        raise ValueError(f"swivel: {swivel!r}; allowed 'rear', 'roll' or 'none'")
    rfb = bike.rear_frame.body
    pitch = LAM if swivel == "rear" else bike.q[4]
    e_vert = sp.cos(pitch) * rfb.z - sp.sin(pitch) * rfb.x
    return [arm.upper_arm.y.dot(e_vert) for arm in (model.rider.left_arm, model.rider.right_arm)]


def twin_equations(arms: bool = True, swivel: str = "rear") -> dict:
    """The twin's unconstrained Kane equations and constraints in plain symbols ``q_i, u_i, ud_i``."""
    model, bike = build(arms)
    system = model.to_system()
    q, u = list(system.q), list(system.u)
    t = me.dynamicsymbols._t
    for kde, qi, ui in zip(system.kdes, q, u, strict=True):
        if sp.expand(kde - (ui - qi.diff(t))) != 0:
            raise ValueError(f"kinematic equation not u = q': {kde}")
    # pelvis and torso only carry the shoulder points: massless, left out of Kane's equations
    massless = {model.rider.pelvis.body, model.rider.torso.body} if arms else set()
    bodies = [b for b in system.bodies if b not in massless and b.mass != 0]
    loads = [me.Force(b.masscenter, b.mass * G * bike.ground.frame.z) for b in bodies]
    if arms:  # lumped passive arm impedance: steer torque -k_arm delta - c_arm delta' (front on rear frame)
        torque = (-K_ARM * bike.q[6] - C_ARM * bike.u[6]) * bike.rear_frame.steer_hub.axis
        loads += [me.Torque(bike.front_frame.body.frame, torque),
                  me.Torque(bike.rear_frame.body.frame, -torque)]
    kane = me.KanesMethod(system.frame, q_ind=q, u_ind=u, kd_eqs=list(system.kdes), bodies=bodies,
                          forcelist=loads)
    fr, frstar = kane.kanes_equations()
    hol = list(system.holonomic_constraints) + (_swivel_constraints(model, bike, swivel) if arms else [])
    qd_to_u = {qi.diff(t): ui for qi, ui in zip(q, u, strict=True)}
    nonhol = [sp.sympify(c).xreplace(qd_to_u) for c in system.nonholonomic_constraints]
    qs, us, uds = (sp.symbols(f"{x}0:{len(q)}") for x in ("q", "u", "ud"))
    plain = ({ui.diff(t): x for ui, x in zip(u, uds, strict=True)} | dict(zip(u, us, strict=True))
             | dict(zip(q, qs, strict=True)))
    F = (fr + frstar).xreplace(plain)
    H = sp.Matrix(hol).xreplace(plain)
    NH = sp.Matrix(nonhol).xreplace(plain)
    if any(isinstance(a, sp.Derivative) or a.has(t) for a in (F.free_symbols | F.atoms(sp.Function))):
        raise ValueError("time derivatives left in the equations")
    Bu = NH.jacobian(us)
    if (NH - Bu * sp.Matrix(us)).applyfunc(sp.expand) != sp.zeros(len(NH), 1):
        raise ValueError("nonholonomic constraints not linear homogeneous in u")
    out = {"F": F, "H": H, "A": H.jacobian(qs).col_join(Bu), "qs": qs, "us": us, "uds": uds,
           "coordinates": tuple(str(qi).replace("(t)", "") for qi in q), "n_hol": len(hol),
           "roles": parameter_roles(model, bike, arms)}
    if arms:  # elbow points (benchmark axes = ground axes at yaw = roll = 0, from the rear contact point)
        cp = bike.rear_tire.contact_point
        elbows = [arm.system.joints[0].parent_point.pos_from(cp).to_matrix(bike.ground.frame).T
                  for arm in (model.rider.left_arm, model.rider.right_arm)]
        out["elbows"] = sp.Matrix.vstack(*elbows).xreplace(plain)
    return out


def _function(name: str, args: list[tuple[str, tuple]], exprs, shape: tuple[int, ...] | None) -> list[str]:
    """Source of ``def name(args): ...`` returning ``exprs`` (a list, or an array of ``shape``)."""
    from sympy.printing.numpy import NumPyPrinter

    pr = NumPyPrinter({"fully_qualified_modules": True, "allow_unknown_functions": False})
    repl, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols("x_"))
    lines = [f"def {name}({', '.join(a for a, _ in args)}):"]
    for arg, syms in args:
        lines.append(f"    {', '.join(map(str, syms))}, = {arg}")
    lines += [f"    {lhs} = {pr.doprint(rhs)}" for lhs, rhs in repl]
    items = [pr.doprint(e) for e in reduced]
    if shape is None:
        lines.append("    return [")
        lines += [f"        {item}," for item in items]
        lines.append("    ]")
    else:
        rows, cols = shape
        lines.append("    return numpy.array([")
        lines += [f"        [{', '.join(items[r * cols:(r + 1) * cols])}]," for r in range(rows)]
        lines.append("    ])")
    return [*lines, "", ""]


def twin_source(arms: bool, swivel: str = "rear") -> tuple[list[str], str]:
    """Generated functions of one twin (suffix ``_arms`` or ``_bare``) and the dict literal describing it."""
    eq = twin_equations(arms, swivel)
    suffix = "arms" if arms else "bare"
    used = eq["F"].free_symbols | eq["A"].free_symbols | eq["H"].free_symbols
    by_symbol: dict[sp.Symbol, list[str]] = {}
    for role, sym in eq["roles"].items():
        by_symbol.setdefault(sym, []).append(role)
    params = sorted(used - set(eq["qs"]) - set(eq["us"]) - set(eq["uds"]), key=lambda s: by_symbol[s][0]
                    if s in by_symbol else "")
    unmapped = [str(s) for s in params if s not in by_symbol]
    if unmapped:
        raise ValueError(f"symbrim symbols without a role: {unmapped}")
    ps = sp.symbols(f"p0:{len(params)}")
    to_p = dict(zip(params, ps, strict=True))
    F, H, A = (m.xreplace(to_p) for m in (eq["F"], eq["H"], eq["A"]))
    qa, pa = ("q", eq["qs"]), ("p", ps)
    lines = _function(f"F_{suffix}", [qa, ("u", eq["us"]), ("ud", eq["uds"]), pa], F, None)
    lines += _function(f"H_{suffix}", [qa, pa], H, None)
    lines += _function(f"A_{suffix}", [qa, pa], A, A.shape)
    if arms:
        lines += _function(f"elbows_{suffix}", [qa, pa], eq["elbows"].xreplace(to_p), eq["elbows"].shape)
    roles = {role: params.index(sym) for role, sym in eq["roles"].items() if sym in to_p}
    unused = sorted(role for role, sym in eq["roles"].items() if sym not in to_p)
    spec = (f"{{'F': F_{suffix}, 'H': H_{suffix}, 'A': A_{suffix}, "
            f"'elbows': {f'elbows_{suffix}' if arms else None}, 'n_hol': {eq['n_hol']}, "
            f"'coordinates': {eq['coordinates']!r}, 'roles': {roles!r}, 'unused_roles': {tuple(unused)!r}}}")
    return lines, spec


def twin_module(swivel: str = "rear") -> str:
    arms_lines, arms_spec = twin_source(True, swivel)
    bare_lines, bare_spec = twin_source(False)
    head = [
        '"""Generated by derivations/symbrim_arms.py from symbrim alone -- do not edit by hand.',
        "",
        "The symbrim twin of the arm linkage (``arms``) and the bare Whipple bicycle (``bare``):",
        "unconstrained Kane equations ``F(q, u, ud, p)``, holonomic constraints ``H(q, p)``, constraint",
        "Jacobian ``A(q, p)`` and the elbow points; ``p`` in the order of ``roles``",
        "(tests/symbrim_arms_twin.py maps pyvalidate's parameters onto the roles).",
        '"""',
        "",
        "# ruff: noqa",
        "import numpy",
        "",
        f"GENERATOR_SHA256 = {sha256(pathlib.Path(__file__)) !r}",
        f"SYMBRIM_VERSION = {importlib.metadata.version('symbrim')!r}",
        f"SYMPY_VERSION = {sp.__version__!r}  # informational",
        f"SWIVEL = {swivel!r}",
        "",
        "",
    ]
    tail = [f"TWINS = {{'arms': {arms_spec}, 'bare': {bare_spec}}}"]
    return "\n".join(head + arms_lines + bare_lines + tail) + "\n"


# ------------------------------------------------------------------------------- our derivation's side
def derivation_module() -> str:
    """``wcbm-hands-on`` and ``arm_kinematics()`` of derivations/linear_bicycle.py, by its own printer."""
    spec = importlib.util.spec_from_file_location("linear_bicycle_for_symbrim_check",
                                                  ROOT / "derivations" / "linear_bicycle.py")
    lb = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lb)
    text = lb.generate([lb.derive("wcbm-hands-on", verbose=False)], lb.arm_kinematics())
    first = '"""Generated by derivations/linear_bicycle.py -- do not edit by hand.'
    if not text.startswith(first):
        raise ValueError("derivations/linear_bicycle.py's generated header changed")
    head = ('"""Generated by derivations/symbrim_arms.py from derivations/linear_bicycle.py -- do not edit.'
            "\n\nModel ``wcbm-hands-on`` (not in the engine) and the arm kinematics ``arm_right``.")
    text = text.replace(first, head, 1)
    marker = "\nDERIVATION_SHA256 = "
    return text.replace(marker, f"\nGENERATOR_SHA256 = {sha256(pathlib.Path(__file__))!r}{marker}", 1)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="regenerate in memory and compare with the committed files")
    ap.add_argument("--swivel", choices=("rear", "roll", "none"), default="rear",
                    help="the arms' swivel constraint; other than 'rear' (the committed twin) only with "
                         "--twin-out, which then writes the twin alone")
    ap.add_argument("--twin-out", type=pathlib.Path, default=TWIN_OUT, help="where the twin is written")
    args = ap.parse_args(argv)
    jobs = [(args.twin_out, lambda: twin_module(args.swivel))]
    if args.twin_out.resolve() == TWIN_OUT:
        if args.swivel != "rear":
            ap.error("--swivel other than 'rear' needs --twin-out (the committed twin is the 'rear' one)")
        jobs.append((DERIVATION_OUT, derivation_module))
    stale = []
    for out, make in jobs:
        text = make()
        if args.check:
            if not out.exists() or out.read_text() != text:
                stale.append(str(out))
        else:
            out.write_text(text)
            print(f"wrote {out}")
    if stale:
        print(f"differs from a fresh generation: {', '.join(stale)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
