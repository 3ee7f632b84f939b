"""Torsion and axial waves: spin-up torque balance, wave speeds √(G/ρ) and √(E/ρ)."""

from dataclasses import replace

import numpy as np
from conftest import COLLAR, PIPE2, string_case

import drillstring as ds
from drillstring.input.case import Section

G, E, RHO = 7.84e10, 2.10e11, 7850.0


def fluid_torque_per_length(r_o, r_w, omega, tau0=10.0, mu_p=0.038):
    """|m_m,z| = 2π r_o² (τ_0 + μ_p γ), γ = Ω/(1 − r_o²/r_w²) (Eqs. 22–24, model.md §3), N."""
    gamma = omega / (1 - r_o**2 / r_w**2)
    return 2 * np.pi * r_o**2 * (tau0 + mu_p * gamma)


def test_spin_up_torque_balance():
    """After spin-up of a contact-free string without eccentricity the bit turns
    at the rotary speed and the surface torque is T_b + ∫ fluid torque ds
    (steady torsion: ∂M_z/∂s + m_z = 0). The lightly damped torsional mode
    swings the bit by ±10 rpm at 6 s and decays over ~4 s, so time means
    over 8–14 s are compared; 1 % covers the residual swing of those means
    (measured ≤ 0.5 % for the speed, ≤ 0.4 % for the torque)."""
    rpm, t_b = 60.0, 3000.0
    case = string_case(
        [Section("pipe", 300.0, element_length=5.0, eccentricity_ratio=0.003, **PIPE2),
         Section("collar", 60.0, element_length=2.0, eccentricity_ratio=0.013, **COLLAR)],
        rpm=rpm, wob_kN=10.0, bit_torque=t_b, contact=False, eccentricity=False, t_ramp=1.0,
    )
    solver = ds.Solver(case)
    solver.configure_sampling([1.0], probe_rate=200.0, snapshot_rate=1.0)
    solver.advance(14.0)
    s = solver.take_samples()
    late = s["probe_time"] >= 8.0
    omega = rpm * np.pi / 30
    props = solver.node_properties()
    expected = t_b + np.sum(
        props["control_length"] * fluid_torque_per_length(props["contact_radius"], 0.2413 / 2, omega)
    )
    torque = s["surface_torque"][late].mean()
    assert abs(torque - expected) < 0.01 * expected, (torque, expected)
    assert abs(s["bit_rpm"][late].mean() - rpm) < 0.01 * rpm
    # Without eccentricity nothing breaks the symmetry: the string stays on the axis.
    assert np.abs(solver.state()["x"][:, :2]).max() == 0.0
    # |q| − 1: the 3rd-order IMEX step (h up to 7.6e-3 s at Ω = 6.3 rad/s)
    # leaves ≈ (hΩ)⁴/24 ≈ 2e-7 per step, which the drift correction of rate
    # 10 1/s holds at ≈ 2e-7/(10 h) ≈ 3e-6; 1e-5 bounds it (Dormand–Prince: 1e-10).
    assert solver.stats["max_quat_drift"] < 1e-5


def arrival_time(t, signal, level):
    """First time `signal` crosses `level`, linearly interpolated, s."""
    k = int(np.argmax(signal >= level))
    assert k > 0, "the front never arrived"
    return t[k - 1] + (level - signal[k - 1]) * (t[k] - t[k - 1]) / (signal[k] - signal[k - 1])


def undamped_pipe(**kw):
    """1000 m of drill pipe #2 in 5 m elements, no gravity, loads or damping."""
    return string_case(
        [Section("pipe", 1000.0, element_length=5.0, eccentricity_ratio=0.0, **PIPE2)],
        gravity=False, contact=False, eccentricity=False, fluid_torque=False, damping=False, **kw,
    )


def test_torsional_front_speed():
    """A step in rotary speed (t_ramp = 0) sends a torsional front down the pipe
    at c = √(G/ρ) (J_z Ω̇ = ∂(G I_z κ_z)/∂s with J_z = ρ I_z). Its half-height
    passes the node 500 m down at 500 m / c; 2 % is two 5 m elements of
    travel, the smearing of a step by grid dispersion."""
    solver = ds.Solver(undamped_pipe(rpm=60.0, t_ramp=0.0))
    solver.configure_sampling([500.0], probe_rate=20000.0, snapshot_rate=1.0)
    solver.advance(0.25)
    s = solver.take_samples()
    depth = solver.s_nodes[solver.probe_nodes[0]]
    t_half = arrival_time(s["probe_time"], s["probe_rpm"][:, 0], 30.0)
    c = np.sqrt(G / RHO)
    assert abs(t_half - depth / c) < 0.02 * depth / c, (t_half, depth / c)


def test_axial_front_speed():
    """Dropping the WOB from 70 to 50 kN at t = 0 (the string starts in
    equilibrium with 70 kN) sends an axial front up from the bit at
    c = √(E/ρ) (ρS v̇_z = ∂(ES Γ_z)/∂s). Its half-height (axial force changed
    by 10 kN) passes the node 500 m above the bit at 500 m / c; 2 % as above."""
    loaded = ds.Solver(undamped_pipe(wob_kN=70.0))
    solver = ds.Solver(replace(loaded.case, wob_kN=50.0))
    solver.set_state(**loaded.state())
    solver.configure_sampling([500.0], probe_rate=40000.0, snapshot_rate=1.0)
    solver.advance(0.15)
    s = solver.take_samples()
    height = solver.s_nodes[-1] - solver.s_nodes[solver.probe_nodes[0]]
    change = s["probe_axial_force"][:, 0] - s["probe_axial_force"][0, 0]
    t_half = arrival_time(s["probe_time"], change, 10e3)
    c = np.sqrt(E / RHO)
    assert abs(t_half - height / c) < 0.02 * height / c, (t_half, height / c)
