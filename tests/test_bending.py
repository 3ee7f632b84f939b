"""Bending: natural frequencies against the beam formula, energy conservation, |q| = 1."""

import numpy as np
from conftest import COLLAR, string_case

import drillstring as ds
from drillstring.input.case import Section

E, RHO = 2.10e11, 7850.0
LENGTH = 30.0
# Roots of tan(βL) = tanh(βL): a beam clamped at one end and pinned at the other.
BETA_L = np.array([3.926602, 7.068583, 10.210176])


def collar_beam(**kw):
    """30 m of drill collar in 0.5 m elements: clamped at the surface node
    (v = 0, Ω_x = Ω_y = 0), pinned at the bit node (v_x = v_y = 0, moment-free)."""
    return string_case(
        [Section("collar", LENGTH, element_length=0.5, eccentricity_ratio=0.0, **COLLAR)],
        gravity=False, contact=False, eccentricity=False, fluid_torque=False, damping=False, **kw,
    )


def test_lateral_natural_frequencies_match_beam_formula():
    """Eigenvalues of the linearised right-hand side about the straight,
    unloaded state (no gravity, contact or damping) against the Euler–
    Bernoulli clamped–pinned frequencies ω_n = (β_n L)² √(EI/(ρS L⁴)).
    (v, Ω, κ, Γ) form a closed linear system there (q and X enter only
    through gravity and contact), so its Jacobian is built by central
    differences of `derivatives()`. Tolerances: the 2nd-order grid error
    (β_n Δs)²/12 is 4e-4, 1.3e-3 and 2.4e-3 of ω_1..3, and shear and rotary
    inertia (Timoshenko) lower them by ≈ (β_n r_g)² ≤ 3e-4; 0.5 %, 1 % and
    1.5 % cover both with margin. Each frequency appears twice (two planes)."""
    solver = ds.Solver(collar_beam())
    base = solver.state()
    fields = ("v", "omega", "kappa", "gamma")
    y0 = np.concatenate([base[k].ravel() for k in fields])
    sizes = [base[k].size for k in fields]

    def rhs(y):
        parts = np.split(y, np.cumsum(sizes)[:-1])
        state = dict(base)
        for k, p in zip(fields, parts):
            state[k] = p.reshape(base[k].shape)
        solver.set_state(**state)
        d = solver.derivatives()
        return np.concatenate([d[k].ravel() for k in fields])

    n = y0.size
    jac = np.empty((n, n))
    eps = 1e-7
    for k in range(n):
        e = np.zeros(n)
        e[k] = eps
        jac[:, k] = (rhs(y0 + e) - rhs(y0 - e)) / (2 * eps)
    lam = np.linalg.eigvals(jac)
    omega = np.sort(lam.imag[lam.imag > 1e-6])
    assert np.abs(lam.real).max() < 1e-6 * np.abs(lam).max(), "undamped modes must not decay"

    props = solver.element_properties()
    ei, rho_area = props["EI"][0], RHO * np.pi * (0.1778**2 - 0.0714**2) / 4
    expected = BETA_L**2 * np.sqrt(ei / (rho_area * LENGTH**4))
    for k, (w, tol) in enumerate(zip(expected, (0.005, 0.01, 0.015))):
        pair = omega[2 * k : 2 * k + 2]
        assert np.all(np.abs(pair - w) < tol * w), (k + 1, pair, w)


def energy(solver, case):
    """Kinetic + elastic + gravitational energy of the discrete string, J:
    Σ_i ℓ_i (½ ρS |v|² + ½ Ω·JΩ) + Σ_j Δs_j ½ (Γ·K_Γ Γ + κ·K_κ κ) + Σ_i ℓ_i w_i Z_i."""
    st, node, el = solver.state(), solver.node_properties(), solver.element_properties()
    ell = node["control_length"]
    j = node["inertia"][:, None] * np.array([1.0, 1.0, 2.0])
    kinetic = np.sum(ell * (0.5 * node["rho_area"] * (st["v"] ** 2).sum(1)
                            + 0.5 * (j * st["omega"] ** 2).sum(1)))
    k_gamma = np.stack([el["GA"], el["GA"], el["EA"]], 1)
    k_kappa = np.stack([el["EI"], el["EI"], el["GJ"]], 1)
    elastic = np.sum(el["length"] * 0.5 * ((k_gamma * st["gamma"] ** 2).sum(1)
                                           + (k_kappa * st["kappa"] ** 2).sum(1)))
    buoyancy = (1 - case.fluid.density / case.material.rho) * case.physics.g
    gravity = np.sum(ell * buoyancy * node["rho_area"] * st["x"][:, 2])
    return kinetic, kinetic + elastic + gravity


def test_undamped_motion_conserves_energy_and_unit_quaternions():
    """Without damping, contact or end loads the semi-discrete model is
    conservative (the staggered differences and length-weighted couple terms
    cancel exactly by summation by parts), gravity included. Started bent and
    moving, the total energy stays constant to the time-integration error:
    at rtol 1e-9 the drift is ~1e-8 of the kinetic energy; 1e-6 leaves margin.
    Half a second holds a third of the slowest bending period (1.47 s: its
    kinetic energy has turned elastic and begun to come back) and many of
    the axial, shear and torsional ones: a lost or doubled term shows.
    |q| stays 1 to 1e-10 (drift-corrected kinematics, model.md §2). Dormand–Prince:
    the L-stable implicit part of the IMEX stepper damps unresolved modes, so
    it does not conserve energy to this accuracy (docs/integrators.md)."""
    case = collar_beam(rtol=1e-9, atol_v=1e-12, atol_omega=1e-12, atol_x=1e-12,
                       atol_kappa=1e-12, atol_gamma=1e-14, atol_q=1e-12, integrator="dopri5")
    from dataclasses import replace
    case = replace(case, physics=replace(case.physics, gravity=True))
    solver = ds.Solver(case)
    st = solver.state()
    s = solver.s_nodes / LENGTH
    st["v"][1:-1, 0] = 0.02 * np.sin(np.pi * s[1:-1])
    st["v"][1:-1, 1] = 0.01 * np.sin(2 * np.pi * s[1:-1])
    st["omega"][1:, 2] = 0.5 * np.sin(np.pi * s[1:])
    solver.set_state(**st)
    kinetic0, e0 = energy(solver, case)
    for t in (0.125, 0.25, 0.5):
        solver.advance(t)
        _, e = energy(solver, case)
        assert abs(e - e0) < 1e-6 * kinetic0, (t, e - e0, kinetic0)
    assert solver.stats["max_quat_drift"] < 1e-10
    assert np.abs(np.linalg.norm(solver.state()["q"], axis=1) - 1).max() < 1e-10
