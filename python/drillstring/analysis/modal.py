"""Modes, critical speeds and linear stability of the string (docs/modal.md).

The core gives the sparse Jacobian of the full right-hand side at a state
(:meth:`Solver.jacobian`). This module builds the reference states, reduces
the Jacobian to the unknowns that carry dynamics, solves for the eigenvalues
near requested frequencies with shift-invert (``scipy.sparse.linalg.eigs``)
and classifies each mode. Under the delayed depth of cut the model is a
delay equation: :func:`regenerative_roots` finds its roots about steady
drilling.

Reference states (mass eccentricity off: its load is a forcing at the spin
frequency, not part of the linearisation):

- ``"static"``: the initial state at rest (model.md §5), no rotation;
- ``"spinning"``: straight, every node turning at Ω about its axis, the
  torsional twist κ_z that carries the fluid and bit torques (the discrete
  torque balance of every node), the axial prestress of the static state,
  no lateral motion: a steady state of the body-frame equations.

Reduction (:func:`reduced_jacobian`): positions X (which only the wall
sees, and the reference is off it) are dropped; the quaternion's four
components become the two tilts δθ_x, δθ_y of the section
(q = q_ref ⊗ (1, δθ/2)) — the norm direction and the twist about the tangent
change nothing of the dynamics — and the lateral curvatures follow from the
tilts by compatibility, so no incompatible (spurious) states are left. The
prescribed surface node and the bit's held lateral velocity are dropped too.

Frames: the linearisation lives in the body frame, which turns at −Ω about
+Z. A body-frame mode at angular frequency ω that revolves (seen from above,
in the frame of the section at t = 0) with signed rate s·ω revolves in the
inertial frame at s·ω − Ω: backward whirl (counter-clockwise from above,
against the clockwise spin) when positive, forward when negative. Growth
rates are the same in both frames.

Both reference states are straight and axisymmetric, so to first order the
lateral motion (v_⊥, Ω_⊥, tilts, Γ_⊥) and the axial–torsional motion (v_z,
Ω_z, κ_z, Γ_z) do not couple (the Jacobian's cross blocks are exactly zero):
``motion`` restricts a search to one of them.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
import xarray as xr

from ..input.arguments import check_case, optional_count, positive_number, raise_problems
from ..input.arguments import count as whole
from ..input.case import Case
from ..running.solver import Solver

__all__ = ["reference_state", "reduced_jacobian", "modes", "rightmost", "regenerative_roots", "regenerative_map",
           "campbell", "stability_map", "format_modes", "format_roots", "critical_speeds", "buckling_load"]

# The state layout (rust/model/state.rs): a station is node k then element k.
_STATION, _NODE = 19, 13
_Q, _X, _KAPPA = 6, 10, 13  # offsets of q and X in the node, κ in the station
# The reduced unknowns of axial and torsional motion; all others are lateral.
_AXIAL_TORSIONAL = ("v_z", "omega_z", "kappa_z", "gamma_z", "drive_integral", "penetration", "bit_angle",
                    "bit_advance")
MOTIONS = ("all", "lateral", "axial-torsional")
# Roots decaying e-fold this many times over the delay are kept unrefined
# (e^{−sτ} would overflow in the characteristic function).
_FAR_LEFT = 30.0
# Shifts (1/s) of buckling_load's search for the softest or buckled mode.
_BUCKLING_SHIFTS = (1e-3, 0.03, 0.1, 0.3)


def _restrict(a: scipy.sparse.csr_matrix, index: dict[str, np.ndarray],
              motion: str) -> tuple[scipy.sparse.csr_matrix, dict[str, np.ndarray]]:
    """The reduced Jacobian and index of one uncoupled subspace (module docstring)."""
    if motion not in MOTIONS:
        raise ValueError(f"motion = {motion!r} must be one of {', '.join(MOTIONS)}")
    if motion == "all":
        return a, index
    keep = np.isin(index["field"], _AXIAL_TORSIONAL)
    if motion == "lateral":
        keep = ~keep
    sub = np.flatnonzero(keep)
    return (a[sub][:, sub].tocsr(),
            {"node": index["node"][sub], "field": index["field"][sub], "to_state": index["to_state"][:, sub]})


def _case_at(case: Case, rpm: float | None, state: str, delay: bool = False) -> Case:
    if state not in ("static", "spinning"):
        raise ValueError(f"state = {state!r} must be 'static' or 'spinning'")
    if case.bit.depth_of_cut == "delayed" and not delay:
        # The bottom's profile is memory outside the state vector: the
        # Jacobian would freeze it, and the regenerative coupling would be lost.
        raise ValueError("bit.depth_of_cut = 'delayed' makes the model a delay equation, which a Jacobian of the "
                         "state does not linearise: take its roots with drillstring.modal.regenerative_roots "
                         "(drillstring modes --regenerative), or modes with bit.depth_of_cut = 'instantaneous'")
    speed = case.rpm if rpm is None else float(rpm)
    if state == "static":
        speed = 0.0
    return replace(case, rpm=speed, physics=replace(case.physics, eccentricity=False))


def reference_state(case: Case, rpm: float | None = None, state: str = "spinning",
                    threads: int | None = 1, delay: bool = False) -> Solver:
    """A solver set to the reference state of ``case`` (module docstring).

    Args:
        case: the string and operating point.
        rpm: rotary speed, rev/min (default the case's); ignored for ``"static"``.
        state: ``"static"`` or ``"spinning"``.
        threads: solver threads.
        delay: accept the delayed depth of cut; spinning, the reference is
            then steady drilling on a helical bottom (:func:`_steady_cut`).

    Returns:
        The Solver, at a time after the start-up ramp, holding the state.
    """
    ref = _case_at(case, rpm, state, delay)
    solver = Solver(ref, threads=threads)
    t = ref.numerics.t_ramp + 1.0
    st = solver.state()
    delayed = ref.bit.depth_of_cut == "delayed"
    if state == "spinning" and ref.rotary_speed > 0:
        st["omega"][:, 2] = ref.rotary_speed
        solver.set_state(t=t, **st)
        if delayed:
            # Before the torque balance: the bit's torque is that of the steady cut.
            _steady_cut(solver)
            st = solver.state()
        # Torque balance of every node: the twist's moment difference carries
        # the fluid torque (and the bit's torque at the end). The residual is
        # linear in κ_z (fluid torque depends on Ω only), so one correction
        # from the bit upwards makes it vanish: ΔM_{i−1} = ΔM_i + ℓ_i J_z Ω̇_z,i.
        rate = solver.derivatives()["omega"][:, 2]
        node = solver.node_properties()
        gj = solver.element_properties()["GJ"]
        ell, jz = node["control_length"], 2.0 * node["inertia"]
        n = solver.n_elements
        delta = np.zeros(n + 1)  # ΔM below node i, i = 1..N; delta[N] = 0 (the bit's law is fixed)
        for i in range(n, 0, -1):
            delta[i - 1] = delta[i] + ell[i] * jz[i] * rate[i]
        st = solver.state()
        st["kappa"][:, 2] += delta[:n] / gj
    if ref.bit.axial_control == "hook-load" and not delayed:
        # Steady drilling: the whole string sinks at the rate of penetration
        # d Ω/(2π), so that the bit's penetration p stays put — the rate at
        # which p falls at rest (ṗ = v_z − d Ω/(2π), the bit's v_x slot).
        solver.set_state(t=t, **st)
        st["v"][:, 2] = -solver.derivatives()["v"][-1, 0]
    solver.set_state(t=t, **st)
    if ref.top_drive.model != "speed" and state == "spinning" and ref.rotary_speed > 0:
        _hold_drive(solver)
    return solver


def _bit_axis(solver: Solver) -> np.ndarray:
    """The bit's axis (its body e_z) in the inertial frame, from its quaternion."""
    w, a, b, c = solver.state()["q"][-1]
    return np.array([2 * (a * c + w * b), 2 * (b * c - w * a), 1 - 2 * (a * a + b * b)])


def _lay_bottom(solver: Solver, depth: float) -> None:
    """Lays the hole bottom as the helix of a steady cut of ``depth`` (m) per
    blade under the bit as it stands (the delayed depth of cut, docs/model.md
    §4): S(ψ) = U − d + (ψ − φ + 2π/n) n d/(2π) over the turn and sector the
    blades read, so that each blade cuts d and the bottom sinks with the bit
    at n d Ω/(2π). A straight line: two records carry it exactly."""
    sector = 2 * math.pi / solver.case.bit.blades
    st = solver.state()
    phi, u = float(st["v"][-1, 0]), float(st["x"][-1] @ _bit_axis(solver))
    psi = np.array([phi - sector - 2 * math.pi, phi])
    bottom = u - depth + (psi - phi + sector) * depth / sector
    checkpoint = solver.checkpoint()
    checkpoint["cut_profile"] = np.column_stack([psi, bottom]).ravel()
    solver.restore(checkpoint)


def _steady_cut(solver: Solver) -> None:
    """Steady drilling under the delayed depth of cut about the spinning
    reference: the whole string sinking along the bit's axis at
    V = n d Ω/(2π) on the helix of a cut d per blade (:func:`_lay_bottom`),
    d the depth at which the rock carries the set WOB — where the bit's axial
    acceleration vanishes (the static strains hold the WOB on the bit). The
    reaction is linear in d while the flats slide (V far above
    ``bit.flat_speed``), so a secant search converges in a few steps."""
    bit, spin = solver.case.bit, float(solver.state()["omega"][-1, 2])
    a = float(solver.node_properties()["hole_radius"][-1])  # the core's bit radius r_o + r_c
    # The law's steady cut, W = n a ζ ε d + a σ l (flats sliding), as the first guess.
    stiffness = bit.blades * a * bit.cutting_ratio * bit.cutting_energy
    flats = a * bit.contact_strength * bit.wear_flat_length
    if not solver.case.wob > flats:
        raise ValueError(f"the delayed depth of cut has no steady drilling at operating.wob_kN = "
                         f"{solver.case.wob_kN:g}: the wear flats carry up to {flats / 1e3:.4g} kN before the "
                         f"cutters bite")
    t = solver.t

    def acceleration(depth: float) -> float:
        st = solver.state()
        st["v"][:, 2] = bit.blades * depth * spin / (2 * math.pi)
        solver.set_state(t=t, **st)
        _lay_bottom(solver, depth)
        return float(solver.derivatives()["v"][-1, 2])

    d0 = (solver.case.wob - flats) / stiffness
    d1, f0 = 1.01 * d0, acceleration(d0)
    slope = 0.0
    for _ in range(30):
        f1 = acceleration(d1)
        if f1 == f0 or abs(d1 - d0) <= 1e-13 * d1:
            break
        slope = (f1 - f0) / (d1 - d0)
        d0, d1, f0 = d1, d1 - f1 / slope, f1
    # Balanced: what is left is below a nanometre's worth of the blades' stiffness.
    if not (d1 > 0 and abs(acceleration(d1)) <= 1e-9 * abs(slope)):
        raise ValueError(f"the delayed depth of cut found no steady cut carrying operating.wob_kN = "
                         f"{solver.case.wob_kN:g} (the bit's axial acceleration did not vanish)")


def _hold_drive(solver: Solver) -> None:
    """Sets a PI drive's integral (node 0's v_x slot, rad) so that its motor
    torque carries the string's torque at the set speed: Ω̇_0 = 0. Ω̇_0 is
    linear in the integral (slope k_i/J), read from the model itself."""
    st = solver.state()
    rate = solver.derivatives()["omega"][0, 2]
    st["v"][0, 0] += 1.0
    solver.set_state(**st)
    slope = solver.derivatives()["omega"][0, 2] - rate
    if not slope > 0:
        raise ValueError("modes with a PI top drive need integral action (top_drive.i_gain > 0, or "
                         "soft torque): without it the drive holds no torque at its set speed")
    st["v"][0, 0] -= 1.0 + rate / slope
    solver.set_state(**st)


def _quaternion_tangent(q: np.ndarray, k: int) -> np.ndarray:
    """∂q/∂δθ_k = ½ q ⊗ (0, e_k), for q = (w, x, y, z)."""
    w, x, y, z = q
    a, b, c = (1.0 if k == i else 0.0 for i in range(3))
    # q ⊗ (0, a, b, c)
    return 0.5 * np.array([-x * a - y * b - z * c,
                           w * a + y * c - z * b,
                           w * b + z * a - x * c,
                           w * c + x * b - y * a])


def reduced_jacobian(solver: Solver) -> tuple[scipy.sparse.csr_matrix, dict[str, np.ndarray]]:
    """The Jacobian at the solver's state, reduced to the unknowns that carry
    dynamics: per node (1..N) v, Ω and the tilts δθ_x, δθ_y of the section,
    per element κ_z and Γ, under a PI-driven top drive its spin and
    integral, with the hook load held the top's axial speed and the bit's
    penetration, and under the delayed depth of cut the bit's angle φ and
    its advance U = X_bit · axis (``bit_advance``: the cut reads it) instead
    of the penetration. The lateral curvatures follow from the tilts by
    compatibility, κ_⊥,j = (δθ_{j+1} − δθ_j)/Δs_j + κ_ref × δθ̄_j (the
    linearised q' = ½ q ⊗ κ; δθ_0 = 0 at the clamped surface), and the tilts
    move as δθ̇ = δΩ − Ω_ref × δθ. Keeping q and κ both would carry a
    subspace of incompatible states — frozen at λ = 0, or turning at ±iΩ —
    as spurious eigenvalues; this reduction leaves them out.

    Returns:
        (A, index): A the reduced sparse matrix, 1/s; ``index`` gives per
        reduced unknown its ``node`` (or element) number and ``field`` name,
        and ``to_state``, the sparse map from a reduced vector to the
        perturbation of the full state it stands for (for starting a run on a
        mode).
    """
    jac = solver.jacobian().tocsc()
    n = solver.n_elements
    state = solver.state()
    q, omega, kappa = state["q"], state["omega"], state["kappa"]
    ds = solver.element_properties()["length"]
    delayed = solver.case.bit.depth_of_cut == "delayed"
    # Under the delayed depth of cut the bit's position along its axis sets the cut.
    x_cols = [_STATION * i + _X + c for i in range(n + int(not delayed)) for c in range(3)]
    if abs(jac[:, x_cols]).sum() > 0:
        raise ValueError("the reference state touches the wall (the Jacobian depends on positions): "
                         "modes are computed about states off the wall")
    names = ("v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z")
    field, where, row_of = [], [], []  # row_of: full-state row of each reduced unknown, −1 for a tilt
    tilt: dict[tuple[int, int], int] = {}
    if solver.case.top_drive.model != "speed":
        # A PI-driven top turns on its own: its spin and the controller's
        # integral (held in node 0's v_x slot, docs/model.md §4) are unknowns.
        for c, name in ((5, "omega_z"), (0, "drive_integral")):
            field.append(name)
            where.append(0)
            row_of.append(c)
    hook_load = solver.case.bit.axial_control == "hook-load"
    if hook_load:
        # The top is axially free under its hook load: its axial speed is an unknown.
        field.append("v_z")
        where.append(0)
        row_of.append(2)
    for i in range(1, n + 1):
        for c in range(6):
            # The bit's lateral velocity is held; with the hook load held its
            # v_x slot holds the bit's penetration of the rock instead.
            if i == n and (c == 1 or c == 0 and not hook_load):
                continue
            field.append(("bit_angle" if delayed else "penetration") if i == n and c == 0 else names[c])
            where.append(i)
            row_of.append(_STATION * i + c)
        for k in (0, 1):
            tilt[(i, k)] = len(field)
            field.append(("dth_x", "dth_y")[k])
            where.append(i)
            row_of.append(-1)
    for j in range(n):
        for c, name in ((2, "kappa_z"), (3, "gamma_x"), (4, "gamma_y"), (5, "gamma_z")):
            field.append(name)
            where.append(j)
            row_of.append(_STATION * j + _NODE + c)
    advance = -1
    if delayed:
        # U = X_bit · axis, the bit's advance along its axis: the cut reads it.
        advance = len(field)
        field.append("bit_advance")
        where.append(n)
        row_of.append(-2)
    m = len(field)
    # T: reduced unknowns → full state (columns of J).
    t_rows, t_cols, t_vals = [], [], []
    for r, full in enumerate(row_of):
        if full >= 0:
            t_rows.append(full)
            t_cols.append(r)
            t_vals.append(1.0)
    axis = _bit_axis(solver)
    if delayed:
        for c in range(3):
            t_rows.append(_STATION * n + _X + c)
            t_cols.append(advance)
            t_vals.append(axis[c])
    for (i, k), r in tilt.items():
        for c, d in enumerate(_quaternion_tangent(q[i], k)):
            if d != 0.0:
                t_rows.append(_STATION * i + _Q + c)
                t_cols.append(r)
                t_vals.append(d)
        # κ_⊥ of the elements above (j = i − 1) and below (j = i) node i.
        for j, sign in ((i - 1, 1.0), (i, -1.0)):
            if not 0 <= j < n:
                continue
            base = _STATION * j + _KAPPA
            t_rows.append(base + k)
            t_cols.append(r)
            t_vals.append(sign / ds[j])
            # κ_ref × δθ̄ = (−κ_z δθ_y, κ_z δθ_x): ½ of node i's tilt in element j.
            kz = kappa[j, 2]
            if kz != 0.0:
                t_rows.append(base + (1 - k))
                t_cols.append(r)
                t_vals.append(0.5 * (kz if k == 0 else -kz))
    dim = jac.shape[0]
    tmat = scipy.sparse.csc_matrix((t_vals, (t_rows, t_cols)), shape=(dim, m))
    rows = np.array(row_of)
    dynamic = rows >= 0
    body = (jac[rows[dynamic], :] @ tmat).tocsr()
    # Tilt rows: δθ̇_x = δΩ_x + Ω_z δθ_y, δθ̇_y = δΩ_y − Ω_z δθ_x.
    position = {(i, name): r for r, (name, i) in enumerate(zip(field, where)) if name.startswith("omega")}
    r_rows, r_cols, r_vals = [], [], []
    tilt_rows = sorted(tilt.values())
    line = {r: p for p, r in enumerate(tilt_rows)}
    for (i, k), r in tilt.items():
        wz = omega[i, 2]
        r_rows += [line[r], line[r]]
        r_cols += [position[(i, ("omega_x", "omega_y")[k])], tilt[(i, 1 - k)]]
        r_vals += [1.0, wz if k == 0 else -wz]
    tilts = scipy.sparse.csr_matrix((r_vals, (r_rows, r_cols)), shape=(len(tilt_rows), m))
    blocks = [body, tilts]
    order = np.empty(m, dtype=np.int64)
    order[np.flatnonzero(dynamic)] = np.arange(dynamic.sum())
    order[np.array(tilt_rows, dtype=np.int64)] = dynamic.sum() + np.arange(len(tilt_rows))
    if delayed:
        # U̇ = axis · Ẋ_bit.
        x_rows = [_STATION * n + _X + c for c in range(3)]
        blocks.append(scipy.sparse.csr_matrix(axis @ (jac[x_rows, :] @ tmat).toarray()))
        order[advance] = m - 1
    reduced = scipy.sparse.vstack(blocks).tocsr()[order, :]
    return reduced.tocsr(), {"node": np.array(where), "field": np.array(field), "to_state": tmat.tocsr()}


def _classify(vec: np.ndarray, lam: complex, index: dict[str, np.ndarray], props: dict[str, np.ndarray],
              q_ref: np.ndarray, spin: float) -> dict[str, Any]:
    """Family, whirl sense and inertial frequency of one eigenvector, given
    the node properties and the reference quaternions."""
    node = index["node"]
    field = index["field"]
    ell, rho_area, inertia = props["control_length"], props["rho_area"], props["inertia"]
    n_nodes = q_ref.shape[0]

    def component(name: str) -> np.ndarray:
        out = np.zeros(n_nodes, dtype=complex)
        sel = field == name
        out[node[sel]] = vec[sel]
        return out

    vx, vy, vz = component("v_x"), component("v_y"), component("v_z")
    ox, oy, oz = component("omega_x"), component("omega_y"), component("omega_z")
    lateral = np.sum(ell * (rho_area * (abs(vx) ** 2 + abs(vy) ** 2) + inertia * (abs(ox) ** 2 + abs(oy) ** 2)))
    axial = np.sum(ell * rho_area * abs(vz) ** 2)
    torsional = np.sum(ell * 2 * inertia * abs(oz) ** 2)
    energies = {"lateral": lateral, "axial": axial, "torsional": torsional}
    family = max(energies, key=energies.get)
    omega_b = abs(lam.imag)
    shape_lat = np.sqrt(abs(vx) ** 2 + abs(vy) ** 2)
    out = {"family": family, "growth_rate": float(lam.real), "body_frequency": omega_b / (2 * math.pi),
           "damping_ratio": float(-lam.real / abs(lam)) if abs(lam) > 0 else math.nan,
           "shape_lateral": shape_lat, "shape_axial": abs(vz), "shape_torsional": abs(oz)}
    if family != "lateral":
        out.update(frequency=omega_b / (2 * math.pi), whirl="–", circularity=math.nan)
        return out
    k = int(np.argmax(shape_lat))
    # Inertial components at t = 0: R(q) of the straight reference, (X, Y) = R[:2, :2] (v_x, v_y).
    w, a, b, c = q_ref[k]
    r = np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c)], [2 * (a * b + w * c), 1 - 2 * (a * a + c * c)]])
    ax, ay = r @ np.array([vx[k], vy[k]])
    if lam.imag < 0:  # the same mode as its conjugate
        ax, ay = np.conj(ax), np.conj(ay)
    # (X, Y) = Re(a e^{iωt}) turns counter-clockwise (seen from above, X right,
    # Y up) when Im(conj(a_X) a_Y) < 0: a = (1, −i) is (cos ωt, sin ωt).
    circ = float(-2 * np.imag(np.conj(ax) * ay) / max(abs(ax) ** 2 + abs(ay) ** 2, 1e-300))
    if abs(circ) < 0.5 or spin == 0.0:
        out.update(frequency=omega_b / (2 * math.pi), whirl="planar" if spin == 0.0 or abs(circ) < 0.5 else "",
                   circularity=circ)
        return out
    rate = math.copysign(omega_b, circ) - spin  # inertial, counter-clockwise positive
    out.update(frequency=abs(rate) / (2 * math.pi), whirl="backward" if rate > 0 else "forward", circularity=circ)
    return out


def modes(case: Case, rpm: float | None = None, count: int = 20, around_hz: float | Sequence[float] | None = None,
          state: str = "spinning", threads: int | None = 1, motion: str = "all",
          warn_straight: bool = True) -> xr.Dataset:
    """Modes of the string about a reference state (module docstring).

    Args:
        case: the string and operating point.
        rpm: rotary speed, rev/min (default the case's).
        count: eigenvalues sought near each frequency of ``around_hz``.
        around_hz: body-frame frequencies to search near, Hz (default: the
            lowest frequencies, 0.01 Hz; for a spinning state the body frame
            sees a mode at inertial f near f_rot ± f, so search near f_rot too).
        state: ``"static"`` or ``"spinning"``.
        threads: solver threads.
        motion: ``"all"``, or only ``"lateral"`` or ``"axial-torsional"``
            modes (they do not couple about a straight state; a long string's
            dense lateral spectrum otherwise crowds the others out of
            ``count``).
        warn_straight: warn (:class:`ModalWarning`) when the case's WOB
            buckles the straight string (:func:`straight_state_warning`; one
            more eigenproblem of the string at rest).

    Returns:
        A Dataset on dim ``mode`` (sorted by inertial frequency): ``frequency``
        (Hz, inertial), ``body_frequency`` (Hz), ``growth_rate`` (1/s, > 0
        unstable), ``damping_ratio``, ``family`` (lateral, axial, torsional),
        ``whirl`` (forward, backward, planar; – for axial and torsional),
        ``circularity`` (+1 counter-clockwise, −1 clockwise in the body frame
        seen from above, 0 planar), and mode shapes on (``mode``, ``s``):
        ``shape_lateral``, ``shape_axial``, ``shape_torsional`` (magnitudes of
        the velocity amplitudes, the largest of each mode's own family 1).
    """
    check_case("modes", case)
    raise_problems("modes", [optional_count("count", count), optional_count("threads", threads, minimum=0),
                             None if rpm is None or (isinstance(rpm, (int, float)) and not isinstance(rpm, bool)
                                                     and math.isfinite(rpm) and rpm >= 0)
                             else f"rpm = {rpm!r} must be None or a finite number ≥ 0 (rpm)"])
    if warn_straight:
        _warn_straight(case, threads)
    solver = reference_state(case, rpm, state, threads)
    spin = float(solver.state()["omega"][-1, 2])
    a, index = _restrict(*reduced_jacobian(solver), motion)
    if around_hz is None:
        targets = [0.01] if spin == 0 else [0.01, spin / (2 * math.pi)]
    else:
        targets = [float(f) for f in np.atleast_1d(around_hz)]
    found: list[tuple[complex, np.ndarray]] = []
    k = min(count, a.shape[0] - 2)
    for f in targets:
        # A shift exactly on an eigenvalue makes A − σI singular and the solve
        # garbage; the kinematic eigenvalues sit exactly at 0 and ±iΩ, where
        # the default targets point. A small real offset keeps it regular.
        sigma = complex(1e-3 * max(1.0, 2 * math.pi * f), 2 * math.pi * f)
        vals, vecs = scipy.sparse.linalg.eigs(a.astype(complex), k=k, sigma=sigma, which="LM")
        earlier = list(found)  # the same mode found again near another target
        for lam, vec in zip(vals, vecs.T):
            if lam.imag < -1e-9:
                continue  # keep one of each conjugate pair
            # Kinematic eigenvalues, exactly 0 or ±iΩ (a frozen incompatibility
            # left at a boundary, turning with the body frame): not modes.
            if abs(lam) < 1e-8 or (abs(lam.real) < 1e-9 * abs(lam)
                                   and abs(abs(lam.imag) - spin) < 1e-8 * max(spin, 1.0)):
                continue
            if any(abs(lam - other) <= 1e-8 * max(1.0, abs(lam)) for other, _ in earlier):
                continue
            found.append((complex(lam), vec))
    props, q_ref = solver.node_properties(), solver.state()["q"]
    rows = [_classify(vec, lam, index, props, q_ref, spin) for lam, vec in found]
    order = np.argsort([r["frequency"] for r in rows], kind="stable")
    rows = [rows[i] for i in order]
    s = solver.s_nodes
    data = {}
    for key, unit in (("frequency", "Hz"), ("body_frequency", "Hz"), ("growth_rate", "s-1"),
                      ("damping_ratio", "1"), ("circularity", "1")):
        data[key] = ("mode", np.array([r[key] for r in rows], dtype=float), {"units": unit})
    for key in ("family", "whirl"):
        data[key] = ("mode", np.array([r[key] for r in rows], dtype=object).astype(str))
    for key in ("shape_lateral", "shape_axial", "shape_torsional"):
        shapes = np.array([r[key] for r in rows]).reshape(len(rows), s.size)
        peak = np.max(shapes, axis=1, keepdims=True)
        data[key] = (("mode", "s"), shapes / np.where(peak > 0, peak, 1.0))
    return xr.Dataset(data, coords={"mode": np.arange(len(rows)), "s": ("s", s, {"units": "m"})},
                      attrs={"rpm": spin * 30 / math.pi, "state": state, "wob_kN": float(case.wob_kN),
                             "motion": motion})


def rightmost(case: Case, rpm: float | None = None, count: int = 4, band_hz: tuple[float, float] = (0.005, 50.0),
              per_octave: float = 2.0, per_target: int = 12, state: str = "spinning",
              threads: int | None = 1, motion: str = "all") -> xr.Dataset:
    """The least stable modes in a frequency band: the ``count`` largest
    growth rates among the eigenvalues found near targets spread
    geometrically over ``band_hz`` (body frame, ``per_octave`` targets per
    octave, ``per_target`` eigenvalues nearest each).

    A shift-invert search for the rightmost eigenvalues of a stiff system:
    the stiff ones (−10⁶ 1/s) swamp a direct "largest real part" search,
    while every mode that can grow lies near the imaginary axis, so a scan
    along it finds them. It finds every mode of the band if ``per_target``
    exceeds the modes between neighbouring targets (dense, kilometre-long
    pipe modes need a low band edge and more per target).

    Args:
        case, rpm, state, threads, motion: as for :func:`modes`.
        count: modes returned.
        band_hz: lowest and highest body-frame frequency scanned, Hz.
        per_octave: targets per octave of the band.
        per_target: eigenvalues sought near each target.

    Returns:
        The :func:`modes` Dataset of those modes, largest growth rate first,
        with attributes ``band_hz`` and ``examined`` (distinct modes found).
    """
    low, high = (float(band_hz[0]), float(band_hz[1]))
    if not (0 < low < high and math.isfinite(high)):
        raise ValueError(f"band_hz = {band_hz!r} must be two increasing positive frequencies (Hz)")
    if not (per_octave > 0 and math.isfinite(per_octave)):
        raise ValueError(f"per_octave = {per_octave!r} must be a positive number")
    if not (isinstance(count, int) and count >= 1):
        raise ValueError(f"count = {count!r} must be a positive integer")
    targets = np.geomspace(low, high, max(2, int(math.ceil(math.log2(high / low) * per_octave)) + 1))
    found = modes(case, rpm=rpm, count=per_target, around_hz=targets, state=state, threads=threads, motion=motion)
    order = np.argsort(-found.growth_rate.values, kind="stable")[:count]
    out = found.isel(mode=order).assign_coords(mode=np.arange(order.size))
    out.attrs.update(band_hz=[low, high], examined=int(found.sizes["mode"]))
    return out


def regenerative_roots(case: Case, rpm: float | None = None, band_hz: tuple[float, float] = (0.05, 16.0),
                       around_hz: float | Sequence[float] | None = None, count: int = 8, growth: float = 10.0,
                       collocation: int = 48, angle_feedback: bool = True, threads: int | None = 1,
                       tol: float = 1e-11, max_iterations: int = 50) -> xr.Dataset:
    """The rightmost roots of steady drilling's characteristic equation under
    the delayed depth of cut (``bit.depth_of_cut = "delayed"``): whether the
    regenerative effect makes steady drilling unstable, at what frequency and
    how fast (docs/modal.md, "Regenerative roots").

    About steady drilling — the string sinking at the rate of penetration on
    a helical bottom, each blade cutting the depth that carries the set WOB —
    the depth per blade is d = U(t) − S(φ(t) − 2π/n), S the bottom the blade
    before left. Linearised, with A₀ the Jacobian of the state with the
    bottom held (the string standing on the blades' stiffness) and E the
    columns of the bit's advance U and angle φ, the bottom's perturbation at
    a given angle is the bit's own a sector earlier, δS = δU(t − τ) −
    (V/Ω) δφ(t − τ), τ = 2π/(nΩ), while the held helix's slope puts
    −(V/Ω) δφ(t) into A₀ — the two φ terms are the delay's own change — so
    that ẋ = A₀x − A₀EEᵀx(t − τ): the roots solve
    det(sI − A₀ + e^{−sτ} A₀EEᵀ) = 0, and since A₀EEᵀ has rank two, away
    from A₀'s eigenvalues h(s) = det((1 − e^{−sτ})I + e^{−sτ} s Eᵀ(sI − A₀)⁻¹E) = 0.

    The roots are found as DDE-BIFTOOL does: the history of U and φ over
    the delay is carried at ``collocation`` Chebyshev points (a transport
    equation, pseudospectral), the eigenvalues of that ordinary system near
    ``around_hz`` approximate the rightmost roots, and each is refined by the
    secant method on h(s).

    Args:
        case: the string and operating point, with the delayed depth of cut
            (and hence the cutting law with the hook load held).
        rpm: rotary speed, rev/min (default the case's); must be positive.
        band_hz: the frequencies searched, Hz: shifts every growth/(4π) Hz
            over it.
        around_hz: frequencies, Hz, to search near instead of the band.
        count: roots sought near each shift.
        growth: real part, 1/s, of the second line of shifts, from which the
            fast-growing roots are the nearest.
        collocation: Chebyshev points over the delay; a root at f Hz needs
            several per period, f τ ≲ collocation / 6.
        angle_feedback: the bit's angular motion changes the cut (the
            model). ``False`` holds the cut's timing instead, d per blade =
            U(t) − U(t − τ) with τ fixed — the regenerative chatter of a
            constant spindle speed, the bit's torsion driven by the cut but
            not feeding it back — to see what the torsional coupling adds.
        threads: solver threads.
        tol: relative change of a root at which its refinement stops.
        max_iterations: secant steps per root at most.

    Returns:
        A Dataset on dim ``root`` (largest growth rate first): ``frequency``
        (Hz), ``growth_rate`` (1/s, > 0 unstable), ``damping_ratio``,
        ``refinement`` (1/s: how far the secant moved the collocation's
        root; large against the root's spacing means the collocation is too
        coarse there); attributes ``delay`` τ (s), ``blade_depth`` d (m),
        ``rate_of_penetration`` V (m/s), ``rpm``, ``wob_kN``.

    Raises:
        ValueError: the case has no delayed depth of cut, ``rpm`` is not
            positive, the WOB is too small to cut, or an argument is bad.
    """
    check_case("regenerative_roots", case)
    if case.bit.depth_of_cut != "delayed":
        raise ValueError(f"regenerative_roots needs bit.depth_of_cut = 'delayed', not {case.bit.depth_of_cut!r}: "
                         "without the delay take drillstring.modal.modes")
    speed = case.rpm if rpm is None else rpm
    if positive_number("rpm", speed, "rpm") is not None:
        raise ValueError(f"rpm = {speed!r} must be a positive rotary speed (rev/min): a standing bit has no delay")
    if not (len(band_hz) == 2 and 0 <= band_hz[0] < band_hz[1] and math.isfinite(band_hz[1])):
        raise ValueError(f"band_hz = {band_hz!r} must be two increasing frequencies ≥ 0 (Hz)")
    raise_problems("regenerative_roots", [
        whole("count", count), whole("max_iterations", max_iterations), whole("collocation", collocation, 4),
        optional_count("threads", threads, minimum=0), positive_number("growth", growth, "1/s"),
        positive_number("tol", tol, "")])
    solver = reference_state(case, float(speed), "spinning", threads, delay=True)
    full, where = reduced_jacobian(solver)
    a, index = _restrict(full, where, "axial-torsional")
    a = a.tocsc()
    spin = float(solver.state()["omega"][-1, 2])
    tau = 2 * math.pi / (case.bit.blades * spin)
    _check_cut_columns(solver, full, where, a, spin)
    names = ("bit_advance", "bit_angle") if angle_feedback else ("bit_advance",)
    cols = [int(np.flatnonzero(index["field"] == name)[0]) for name in names]
    if not angle_feedback:
        # The bit's angle then leaves the cut alone: drop its column.
        keep = np.ones(a.shape[0])
        keep[int(np.flatnonzero(index["field"] == "bit_angle")[0])] = 0.0
        a = (a @ scipy.sparse.diags(keep)).tocsc()
    if around_hz is None:
        # Spaced so that neighbouring shifts at +growth reach each other's roots.
        low, high = band_hz
        targets = np.linspace(low, high, int(math.ceil((high - low) / (growth / (4 * math.pi)))) + 1)
    else:
        targets = np.array([float(f) for f in np.atleast_1d(around_hz)])
    # Shifts near the imaginary axis find the roots near it. A dense spectrum
    # (a long string's many modes) crowds a fast-growing root out of their
    # nearest few; seen from a shift far to the right, every root near the
    # axis is further away than the growing ones, so that line finds them.
    shifts = [complex(re, 2 * math.pi * f) for f in targets for re in (1e-3 * max(1.0, 2 * math.pi * f), growth)]
    found = _delay_roots(a, cols, tau, shifts, count, collocation, tol, max_iterations)
    if around_hz is None:
        # What lies beyond the band was found by chance, not searched for.
        found = [r for r in found if band_hz[0] <= abs(r[0].imag) / (2 * math.pi) <= band_hz[1]]
    found.sort(key=lambda r: -r[0].real)
    root = np.array([r for r, _ in found])
    moved = np.array([abs(r - lam) for r, lam in found])
    rop = float(solver.state()["v"][-1, 2])
    data = {"frequency": ("root", np.abs(root.imag) / (2 * math.pi), {"units": "Hz"}),
            "growth_rate": ("root", root.real, {"units": "s-1"}),
            "damping_ratio": ("root", -root.real / np.abs(root), {"units": "1"}),
            "refinement": ("root", moved, {"units": "s-1"})}
    return xr.Dataset(data, coords={"root": np.arange(root.size)},
                      attrs={"delay": tau, "blade_depth": rop * tau, "rate_of_penetration": rop,
                             "rpm": spin * 30 / math.pi, "wob_kN": float(case.wob_kN), "collocation": collocation,
                             "angle_feedback": int(angle_feedback),
                             **({"band_hz": [float(band_hz[0]), float(band_hz[1])]} if around_hz is None else {})})


def _check_cut_columns(solver: Solver, full: scipy.sparse.csr_matrix, where: dict[str, np.ndarray],
                       a: scipy.sparse.csc_matrix, spin: float) -> None:
    """What the delay equation rests on, checked on the Jacobian: the model
    reads the bit's advance U and angle φ only through the depth of cut,
    d = U − S(φ − 2π/n), so ∂f/∂φ = −(V/Ω) ∂f/∂U (the helix's slope), and
    the axial–torsional unknowns do not couple to the lateral ones about
    the straight reference. Anything else (the wall, a curved hole) would
    enter A₀'s U column and be taken for the delayed term. ``full`` and
    ``where`` are :func:`reduced_jacobian`'s, ``a`` its axial–torsional part."""
    field = where["field"]
    column = {name: full[:, int(np.flatnonzero(field == name)[0])].toarray().ravel()
              for name in ("bit_advance", "bit_angle")}
    pitch = float(solver.state()["v"][-1, 2]) / spin  # V/Ω, m/rad
    # To the central differences' error (measured 2·10⁻⁵ of the column on the pendulum).
    scale = np.abs(column["bit_angle"]).max()
    if np.abs(column["bit_angle"] + pitch * column["bit_advance"]).max() > 1e-3 * scale:
        raise ValueError("regenerative_roots: the model depends on the bit's advance or angle other than "
                         "through the depth of cut here; its delay equation does not hold")
    axial = np.isin(field, _AXIAL_TORSIONAL)
    cross = abs(full[np.flatnonzero(~axial)][:, np.flatnonzero(axial)]).sum() + \
        abs(full[np.flatnonzero(axial)][:, np.flatnonzero(~axial)]).sum()
    if cross > 1e-9 * abs(a).sum():
        raise ValueError("regenerative_roots: the axial–torsional motion couples to the lateral one about this "
                         "reference (not straight?), which its axial–torsional delay equation leaves out")


def _delay_roots(a: scipy.sparse.csc_matrix, cols: list[int], tau: float, shifts: list[complex], count: int,
                 collocation: int, tol: float, max_iterations: int) -> list[tuple[complex, complex]]:
    """Roots of ẋ = A₀x − A₀EEᵀx(t − τ), E the unit columns ``cols``, near
    ``shifts`` (1/s): the collocated system's eigenvalues (``count`` nearest
    each shift) refined by the secant method on the characteristic function.
    Returns (root, collocation's value) pairs, one of each conjugate pair."""
    dim, n = a.shape[0], len(cols)
    select = scipy.sparse.csr_matrix((np.ones(n), (np.arange(n), cols)), shape=(n, dim))  # Eᵀ
    # The history w_j ≈ Eᵀx(t + θ_j), θ_j = τ(cos(jπ/M) − 1)/2 from 0 to −τ,
    # moves by ∂w/∂t = ∂w/∂θ; w_0 is the state's own Eᵀx.
    m = collocation
    diff = _chebyshev_derivative(m) * (2.0 / tau)
    unit = scipy.sparse.identity(n, format="csr")
    last = scipy.sparse.csr_matrix((np.ones(n), (np.arange(n), n * (m - 1) + np.arange(n))), shape=(n, n * m))
    generator = scipy.sparse.bmat([
        [a, -(a @ select.T) @ last],
        [scipy.sparse.kron(diff[1:, :1], unit) @ select, scipy.sparse.kron(diff[1:, 1:], unit)],
    ]).tocsc().astype(complex)
    a_c = a.astype(complex)
    eye = scipy.sparse.identity(dim, dtype=complex, format="csc")
    rhs = select.T.toarray().astype(complex)

    def characteristic(s: complex) -> complex:
        """h(s) = det((1 − e^{−sτ})I + e^{−sτ} s Eᵀ(sI − A₀)⁻¹E)."""
        g = scipy.sparse.linalg.splu(s * eye - a_c).solve(rhs)[cols, :]
        e = np.exp(-s * tau)
        return complex(np.linalg.det((1 - e) * np.eye(n) + e * s * g))

    def refine(start: complex) -> complex | None:
        """The secant method on h from a collocation root; None if it does
        not converge close by (1 % of |s|: the collocation is far more
        accurate than that wherever it is converged)."""
        s0, s1 = start * (1 + 1e-7) + 1e-7j, start
        f0 = characteristic(s0)
        for _ in range(max_iterations):
            f1 = characteristic(s1)
            if not np.isfinite(f1) or f1 == f0 or abs(s1 - start) > 0.01 * abs(start):
                return None
            s0, s1, f0 = s1, s1 - f1 * (s1 - s0) / (f1 - f0), f1
            if abs(s1 - s0) <= tol * abs(s1):
                return s1
        return None

    def uncoupled(lam: complex) -> complex | None:
        """A root that is A₀'s own eigenvalue: a mode whose Eᵀv = 0 never
        feels the delayed term, and h, which divides A₀'s eigenvalues out,
        misses it."""
        mu, vec = scipy.sparse.linalg.eigs(a_c, k=1, sigma=lam, v0=np.ones(dim, dtype=complex))
        v = vec[:, 0]
        if abs(mu[0] - lam) <= 1e-6 * abs(lam) and np.linalg.norm(v[cols]) <= 1e-9 * np.linalg.norm(v):
            return complex(mu[0])
        return None

    approximate: list[complex] = []
    k = min(count, generator.shape[0] - 2)
    start = np.ones(generator.shape[0], dtype=complex)  # ARPACK's start fixed: the same answer every call
    for sigma in shifts:
        for lam in scipy.sparse.linalg.eigs(generator, k=k, sigma=sigma, which="LM", v0=start,
                                            return_eigenvectors=False):
            # One of each conjugate pair (and the real ones); not the rigid
            # sinking and turning (λ = 0).
            if lam.imag >= -1e-9 * abs(lam) and abs(lam) > 1e-8 and \
                    all(abs(lam - o) > 1e-8 * abs(lam) for o in approximate):
                approximate.append(complex(lam.real, max(lam.imag, 0.0)) if abs(lam.imag) <= 1e-9 * abs(lam)
                                   else complex(lam))
    found: list[tuple[complex, complex]] = []
    for lam in approximate:
        if lam.real * tau < -_FAR_LEFT:
            root: complex | None = lam  # decays within a small part of the delay: nothing to refine
        else:
            root = refine(lam) or uncoupled(lam)
        if root is None:
            raise ValueError(f"regenerative_roots: the root near {lam.imag / (2 * math.pi):.4g} Hz, "
                             f"{lam.real:.4g} 1/s was not refined: the secant left its 1 % neighbourhood or took "
                             f"more than max_iterations = {max_iterations} (raise collocation = {collocation} "
                             f"if f·τ = {lam.imag * tau / (2 * math.pi):.3g} exceeds collocation/6)")
        if not any(abs(root - r) <= 1e-7 * abs(root) for r, _ in found):
            found.append((root, lam))
    return found


def _chebyshev_derivative(m: int) -> np.ndarray:
    """The (m+1) × (m+1) Chebyshev differentiation matrix at x_j = cos(jπ/m)
    (Trefethen, Spectral Methods in MATLAB, 2000, ch. 6)."""
    x = np.cos(np.pi * np.arange(m + 1) / m)
    c = np.hstack([2.0, np.ones(m - 1), 2.0]) * (-1.0) ** np.arange(m + 1)
    dx = x[:, None] - x[None, :]
    d = np.outer(c, 1.0 / c) / (dx + np.eye(m + 1))
    return d - np.diag(d.sum(axis=1))


class ModalWarning(UserWarning):
    """The straight string's modes asked for where the string is not straight."""


def straight_state_warning(case: Case, threads: int | None = 1) -> str | None:
    """Why the straight string's modes mean little for ``case``: at its WOB
    the straight string at rest is already buckled (a lateral mode grows,
    :func:`lateral_softness`; docs/modal.md), so the modes of the straight
    state describe a state the string is not in. None otherwise, and
    without gravity or WOB (nothing to buckle it)."""
    if case.wob <= 0:
        return None
    softness = lateral_softness(case, threads)
    if softness > 0:
        return None
    lubinski = case.critical_buckling()
    first_order = (f"; Lubinski's first-order load of sections[{lubinski[2]}] is {lubinski[0] / 1e3:.1f} kN"
                   if lubinski is not None else "")
    return (f"operating.wob_kN = {case.wob_kN:g} kN buckles the straight string (a lateral mode grows at "
            f"{math.sqrt(-softness):.3g} 1/s; modal.buckling_load gives the load{first_order}): the modes are "
            "those of the straight state, which the string is not in at this WOB; they mean little here "
            "(docs/modal.md)")


def _warn_straight(case: Case, threads: int | None) -> None:
    message = straight_state_warning(case, threads)
    if message is not None:
        warnings.warn(message, ModalWarning, stacklevel=3)


def campbell(case: Case, rpms: Sequence[float], count: int = 12, around_hz: float | Sequence[float] | None = None,
             threads: int | None = 1, motion: str = "all") -> xr.Dataset:
    """Modes of the spinning string at each rotary speed: a Campbell diagram
    (``count``, ``around_hz``, ``threads`` and ``motion`` as for :func:`modes`).

    Returns:
        A Dataset on (``rpm``, ``mode``) with ``frequency`` (Hz, inertial),
        ``growth_rate`` (1/s), ``family`` and ``whirl`` (NaN/"" where fewer
        modes were found), and attribute-free helpers for
        :func:`drillstring.plots.campbell`.
    """
    _warn_straight(case, threads)  # once for the diagram: the straight state is the same at every speed
    results = [modes(case, rpm=float(r), count=count, around_hz=around_hz, threads=threads, motion=motion,
                     warn_straight=False) for r in rpms]
    width = max(r.sizes["mode"] for r in results)

    def pad(name: str, fill: Any, dtype: Any) -> np.ndarray:
        out = np.full((len(results), width), fill, dtype=dtype)
        for i, r in enumerate(results):
            out[i, : r.sizes["mode"]] = r[name].values
        return out

    return xr.Dataset({"frequency": (("rpm", "mode"), pad("frequency", np.nan, float), {"units": "Hz"}),
                       "growth_rate": (("rpm", "mode"), pad("growth_rate", np.nan, float), {"units": "s-1"}),
                       "family": (("rpm", "mode"), pad("family", "", object).astype(str)),
                       "whirl": (("rpm", "mode"), pad("whirl", "", object).astype(str))},
                      coords={"rpm": ("rpm", np.asarray(rpms, dtype=float), {"units": "rpm"}),
                              "mode": np.arange(width)})


def stability_map(case: Case, rpms: Sequence[float], wobs_kN: Sequence[float], count: int = 12,
                  threads: int | None = 1) -> xr.Dataset:
    """Largest growth rate of the spinning string's modes over rpm × WOB (1/s,
    > 0 unstable), from :func:`modes` at each point."""
    grid = np.full((len(rpms), len(wobs_kN)), np.nan)
    for i, r in enumerate(rpms):
        for j, w in enumerate(wobs_kN):
            m = modes(replace(case, wob_kN=float(w)), rpm=float(r), count=count, threads=threads)
            grid[i, j] = float(np.nanmax(m.growth_rate.values)) if m.sizes["mode"] else np.nan
    return xr.Dataset({"max_growth_rate": (("rpm", "wob_kN"), grid, {"units": "s-1"})},
                      coords={"rpm": np.asarray(rpms, float), "wob_kN": np.asarray(wobs_kN, float)})


def regenerative_map(case: Case, rpms: Sequence[float], wobs_kN: Sequence[float] | None = None,
                     band_hz: tuple[float, float] = (0.05, 16.0), threads: int | None = 1,
                     **options: Any) -> xr.Dataset:
    """The stability lobes of steady drilling under the delayed depth of
    cut: the rightmost root of :func:`regenerative_roots` at each rotary
    speed (and WOB), as machining's stability lobe diagram gives the chatter
    of each spindle speed.

    Args:
        case: the string, with the delayed depth of cut.
        rpms: rotary speeds, rev/min (each positive).
        wobs_kN: weights on bit, kN (each positive; default: the case's).
        band_hz: frequencies searched, Hz.
        threads: solver threads.
        **options: passed on to :func:`regenerative_roots` (``growth``,
            ``collocation``, ``angle_feedback``, …).

    Returns:
        A Dataset on dims ``wob_kN`` × ``rpm``: ``growth_rate`` (1/s, the
        rightmost root's; > 0 unstable), ``frequency`` (Hz, of that root),
        ``unstable`` (roots found growing), ``delay`` (s).
    """
    check_case("regenerative_map", case)
    wob_list = [case.wob_kN] if wobs_kN is None else list(wobs_kN)
    rpm_list = list(rpms)
    if not rpm_list or not wob_list:
        raise ValueError("regenerative_map: rpms and wobs_kN must each hold at least one value")
    # Every value checked before the first root is sought: a bad one late in
    # the grid must not cost the minutes of the good ones before it. Steady
    # drilling needs a turning bit and a bit carrying weight.
    raise_problems("regenerative_map", [positive_number(f"rpms[{k}]", r, "rpm") for k, r in enumerate(rpm_list)]
                   + [positive_number(f"wobs_kN[{k}]", w, "kN") for k, w in enumerate(wob_list)])
    wobs, rpm_values = [float(w) for w in wob_list], [float(r) for r in rpm_list]
    shape = (len(wobs), len(rpm_values))
    growth, freq, unstable, delay = (np.full(shape, np.nan) for _ in range(4))
    for j, w in enumerate(wobs):
        for i, r in enumerate(rpm_values):
            roots = regenerative_roots(replace(case, wob_kN=w), rpm=r, band_hz=band_hz, threads=threads, **options)
            delay[j, i] = roots.attrs["delay"]
            unstable[j, i] = int((roots.growth_rate.values > 0).sum())
            if roots.sizes["root"]:
                growth[j, i], freq[j, i] = float(roots.growth_rate[0]), float(roots.frequency[0])
    dims = ("wob_kN", "rpm")
    return xr.Dataset({"growth_rate": (dims, growth, {"units": "s-1"}), "frequency": (dims, freq, {"units": "Hz"}),
                       "unstable": (dims, unstable), "delay": (dims, delay, {"units": "s"})},
                      coords={"wob_kN": ("wob_kN", wobs, {"units": "kN"}), "rpm": ("rpm", rpm_values, {"units": "rpm"})},
                      attrs={"band_hz": [float(band_hz[0]), float(band_hz[1])]})


def format_modes(result: xr.Dataset, limit: int = 30) -> str:
    """A table of a :func:`modes` result, lowest inertial frequencies first."""
    lines = [f"modes about the {result.attrs['state']} state at {result.attrs['rpm']:.4g} rpm, "
             f"{result.attrs['wob_kN']:g} kN (frequencies inertial; growth > 0 is unstable)",
             f"{'#':>3}  {'f Hz':>10}  {'growth 1/s':>11}  {'zeta':>8}  {'family':<10} {'whirl':<9}"]
    for k in range(min(limit, result.sizes["mode"])):
        m = result.isel(mode=k)
        lines.append(f"{k:>3}  {float(m.frequency):>10.4f}  {float(m.growth_rate):>11.3e}  "
                     f"{float(m.damping_ratio):>8.4f}  {str(m.family.values):<10} {str(m.whirl.values):<9}")
    unstable = int((result.growth_rate.values > 0).sum())
    lines.append(f"{unstable} of {result.sizes['mode']} modes found grow" if unstable else
                 f"all {result.sizes['mode']} modes found decay")
    return "\n".join(lines)


def format_roots(result: xr.Dataset, limit: int = 12) -> str:
    """A table of a :func:`regenerative_roots` result, largest growth first."""
    a = result.attrs
    lines = [f"regenerative roots about steady drilling at {a['rpm']:.4g} rpm, {a['wob_kN']:g} kN: delay "
             f"{a['delay']:.4g} s, {a['blade_depth'] * 1e3:.4g} mm per blade, ROP {a['rate_of_penetration'] * 3600:.4g} "
             "m/h (growth > 0 is unstable)",
             f"{'#':>3}  {'f Hz':>10}  {'growth 1/s':>11}  {'zeta':>8}"]
    for k in range(min(limit, result.sizes["root"])):
        r = result.isel(root=k)
        lines.append(f"{k:>3}  {float(r.frequency):>10.4f}  {float(r.growth_rate):>11.4f}  "
                     f"{float(r.damping_ratio):>8.4f}")
    unstable = int((result.growth_rate.values > 0).sum())
    band = a.get("band_hz")
    where = f" over {band[0]:g}–{band[1]:g} Hz" if band is not None else " near the frequencies searched"
    lines.append(f"steady drilling is unstable: {unstable} of {result.sizes['root']} roots found{where} grow"
                 if unstable else f"no root found{where} grows ({result.sizes['root']} found)")
    return "\n".join(lines)


def critical_speeds(diagram: xr.Dataset) -> list[tuple[str, float]]:
    """Rotary speeds (rpm) where modes of a :func:`campbell` diagram cross the
    1× line f = rpm/60:

    - ``"forward"`` and ``"backward"``: the lowest forward and the lowest
      backward lateral mode, by linear interpolation between the computed
      speeds;
    - ``"axial"`` and ``"torsional"``: 60 f of each such mode whose crossing
      lies within the diagram's speeds. Their frequencies do not depend on the
      speed (about a straight state they do not couple to whirl), so each is
      taken from the computed speed nearest its crossing — where the search
      around f_rot finds it.

    Sorted by speed within each kind.
    """
    rpm = diagram.rpm.values
    out = []
    for whirl in ("forward", "backward"):
        lowest = []
        for i in range(rpm.size):
            sel = (diagram.whirl.values[i] == whirl) & (diagram.family.values[i] == "lateral")
            f = diagram.frequency.values[i][sel]
            lowest.append(float(np.nanmin(f)) if f.size else np.nan)
        gap = np.array(lowest) - rpm / 60.0
        for i in range(rpm.size - 1):
            a, b = gap[i], gap[i + 1]
            if np.isfinite(a) and np.isfinite(b) and a * b < 0:
                out.append((whirl, float(rpm[i] + (rpm[i + 1] - rpm[i]) * a / (a - b))))
    order = np.argsort(rpm)
    edges = np.concatenate([[rpm[order[0]]], 0.5 * (rpm[order[1:]] + rpm[order[:-1]]), [rpm[order[-1]]]])
    for family in ("axial", "torsional"):
        speeds = []
        for k, i in enumerate(order):
            f = diagram.frequency.values[i][diagram.family.values[i] == family]
            crossing = 60.0 * f[np.isfinite(f)]
            speeds += [float(c) for c in crossing if edges[k] <= c < edges[k + 1] or (k == order.size - 1 and c == edges[-1])]
        out += [(family, c) for c in sorted(speeds)]
    return out


def lateral_softness(case: Case, threads: int | None = 1) -> float:
    """ω² of the softest lateral mode of the straight string at rest under
    the case's WOB, (rad/s)²; −λ² (λ in 1/s) when a lateral mode grows, i.e.
    when the straight state is buckled."""
    solver = reference_state(case, state="static", threads=threads)
    a, _ = _restrict(*reduced_jacobian(solver), "lateral")
    a = a.astype(complex)
    # A buckled mode is a real pair ±λ, a soft one ±iω near 0: look near
    # 0 and along the positive real axis, where λ moves as the load grows.
    found = np.concatenate([scipy.sparse.linalg.eigs(a, k=6, sigma=shift, which="LM", return_eigenvectors=False)
                            for shift in _BUCKLING_SHIFTS])
    found = found[np.abs(found) > 1e-8]  # kinematic eigenvalues (see modes)
    real = found[np.abs(found.imag) <= 1e-6 * np.abs(found)].real
    if real.size and real.max() > 0:
        return -float(real.max()) ** 2
    return float(np.min(np.abs(found.imag))) ** 2


def buckling_load(case: Case, start_kN: float = 10.0, rtol: float = 1e-3, threads: int | None = 1) -> float:
    """The weight on bit at which the straight, resting string buckles, kN.

    The lowest lateral mode of the static state (lateral motion of
    :func:`reduced_jacobian` at ``state="static"``) softens as the WOB grows:
    its ω² falls linearly through zero at the buckling load (the geometric
    stiffness is linear in the axial force), where the straight state
    acquires a real positive eigenvalue. The load is bracketed upwards from
    ``start_kN`` in steps of ×1.5, then found by bisection on "some lateral
    mode grows", refined by regula falsi on s = ω² (−λ² once buckled) when
    the bracket is within 5 %, to a relative width ``rtol``.

    This is the load of the model's string as it is: its sections, its weight,
    its bit pinned to the hole axis and its top clamped — and no wall, so a
    long string in tension above the collars supports them laterally only as a
    taut cable does (docs/modal.md: for Table 2, 31.0 kN against Lubinski's
    50.8 kN, which assumes a string held on the axis above the buckle).

    Args:
        case: the string (its own WOB is ignored).
        start_kN: first load tried, kN (the string must not be buckled there).
        rtol: relative width of the final bracket.
        threads: solver threads.
    """
    if not (isinstance(start_kN, (int, float)) and 0 < start_kN < 1e4):
        raise ValueError(f"start_kN = {start_kN!r} must be a positive load below 10 000 kN")
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ValueError(f"rtol = {rtol!r} must lie in (0, 1)")

    def softness(w: float) -> float:
        return lateral_softness(replace(case, wob_kN=w), threads)

    low, s_low = float(start_kN), softness(float(start_kN))
    if s_low <= 0:
        raise ValueError(f"the straight string already buckles at start_kN = {start_kN:g}: start lower")
    high, s_high = low, s_low
    while s_high > 0:
        low, s_low = high, s_high
        high *= 1.5
        if high > 1e4:
            raise ValueError("the straight string does not buckle below 10 000 kN")
        s_high = softness(high)
    while high - low > rtol * high:
        if high - low > 0.05 * high:
            guess = 0.5 * (low + high)
        else:  # ω² is nearly linear in the load here; kept off the ends so the bracket shrinks
            guess = low + (high - low) * s_low / (s_low - s_high)
            guess = min(max(guess, low + 0.1 * (high - low)), high - 0.1 * (high - low))
        s = softness(guess)
        if s > 0:
            low, s_low = guess, s
        else:
            high, s_high = guess, s
    return 0.5 * (low + high)
