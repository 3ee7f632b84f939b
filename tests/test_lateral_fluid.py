"""The mud's lateral forces (fluid.lateral_added_mass, fluid.lateral_damping;
docs/model.md §3) against their formulas, on the uniform collar of
test_modes (30 m, 7-inch OD, in the 9.5-inch hole; clamped at the driven top,
pinned at the full-gauge bit; gravity, contact, fluid and bit torque off),
and what the damping costs the top drive when the collar rolls on the wall."""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import drillstring as ds
from drillstring import Kick, metrics, modal
from drillstring.input.case import Contact, Fluid, Material, Numerics, Physics, Section

COLLAR = Section("drill collar", 30.0, 0.1778, 0.0714, 0.0, 0.5)
RHO_S, RHO_M, MU_P = 7850.0, 1300.0, 0.038
R_O, R_I, R_W = COLLAR.od / 2, COLLAR.id / 2, 0.2413 / 2
RHO_A = RHO_S * math.pi * (R_O**2 - R_I**2)
# Potential flow in the concentric annulus plus the mud in the bore (kg/m).
C_M = (R_W**2 + R_O**2) / (R_W**2 - R_O**2)
ADDED = C_M * RHO_M * math.pi * R_O**2 + RHO_M * math.pi * R_I**2


def annulus_damping(f_hz: float) -> float:
    """Damping per length (N·s/m²) of the collar oscillating at f_hz in the
    annulus: the exact linear viscous solution (Chen, Wambsganss &
    Jendrzejczyk 1976), stream function F(r) sin θ with F = A r + B/r +
    C I₁(kr) + D K₁(kr), k² = iωρ/μ, no slip on collar and wall; the force
    π r_o (iωρ(A r_o − B/r_o) + μF″(r_o)), c its part against the velocity.
    Written from the closed form with scipy's Bessel functions, independently
    of the core's collocation; the I and K columns scaled by e^{−Re k r_w} and
    e^{Re k r_o} (ive, kve) so the 4×4 system stays well conditioned."""
    from scipy.special import ive, kve

    omega = 2 * math.pi * f_hz
    k = np.sqrt(1j * omega * RHO_M / MU_P)

    def columns(r: float) -> tuple[np.ndarray, np.ndarray]:
        z = k * r
        i_scale, k_scale = np.exp(k.real * (r - R_W)), np.exp(-k * r + k.real * R_O)
        i1, i0 = ive(1, z) * i_scale, ive(0, z) * i_scale
        k1, k0 = kve(1, z) * k_scale, kve(0, z) * k_scale
        value = np.array([r, 1 / r, i1, k1])
        slope = np.array([1, -1 / r**2, k * (i0 - i1 / z), k * (-k0 - k1 / z)])
        return value, slope

    (va, sa), (vb, sb) = columns(R_O), columns(R_W)
    a, b, c, d = np.linalg.solve(np.array([va, sa, vb, sb]), np.array([R_O, 1, 0, 0], dtype=complex))
    # F″ from the Bessel terms' equation w″ = ((z² + 1)w − z w′)/z², in r.
    z = k * R_O
    second = [((z**2 + 1) * va[j] - z * sa[j] / k) / z**2 * k**2 for j in (2, 3)]
    f2 = 2 * b / R_O**3 + c * second[0] + d * second[1]
    force = math.pi * R_O * (1j * omega * RHO_M * (a * R_O - b / R_O) + MU_P * f2)
    return -force.real


def collar_case(**fluid: object) -> ds.Case:
    return ds.Case(sections=(COLLAR, ds.presets.BIT), rpm=0.0, wob_kN=0.0, bit_torque=0.0,
                   fluid=Fluid(**fluid), physics=Physics(gravity=False, fluid_torque=False, contact=False),
                   numerics=Numerics(t_ramp=0.0, threads=1))


def lowest_lateral(case: ds.Case) -> tuple[float, float]:
    """(frequency Hz, growth rate 1/s) of the lowest lateral mode about the string at rest."""
    result = modal.modes(case, state="static", count=6, motion="lateral", warn_straight=False)
    k = int(np.argmin(result.frequency.values))
    return float(result.frequency.values[k]), float(result.growth_rate.values[k])


def test_added_mass_lowers_the_lateral_frequency_by_the_mass_ratio():
    """The mud moving with the collar (C_m = 3.37 times the displaced mass in
    this annulus, plus the bore's) lowers the first lateral frequency by
    √(ρS/(ρS + m_a + m_i)) = 0.768: 0.664 → 0.510 Hz. 1 %: the rotary inertia,
    which takes no added mass, carries (r_g/L)²(βL)² ≈ 3·10⁻⁴ of the kinetic
    energy, and the solid bit section (no annulus) 0.8 % of the span beside
    the pinned end; measured within 10⁻⁵."""
    dry, _ = lowest_lateral(collar_case())
    wet, _ = lowest_lateral(collar_case(lateral_added_mass=True))
    assert wet / dry == pytest.approx(math.sqrt(RHO_A / (RHO_A + ADDED)), rel=0.01)


def test_lateral_damping_adds_its_decay_rate_to_every_lateral_mode():
    """Damping per length c uniform along the span, with mass m per length,
    adds c/(2m) to a lateral mode's decay rate, whatever its shape: at 1 Hz
    c = 112.07 N·s/m² (the exact viscous annulus), m = ρS + m_a + m_i, so
    0.202 1/s on top of the Kelvin–Voigt damping. 1 %: the rotary inertia's
    share of the kinetic energy (3·10⁻⁴) takes no such damping; measured
    within 10⁻⁴."""
    _, without = lowest_lateral(collar_case(lateral_added_mass=True))
    _, with_damping = lowest_lateral(collar_case(lateral_added_mass=True, lateral_damping=True,
                                                 lateral_damping_frequency=1.0))
    expected = annulus_damping(1.0) / (2 * (RHO_A + ADDED))
    assert without - with_damping == pytest.approx(expected, rel=0.01)


def test_a_free_lateral_vibration_decays_at_the_predicted_rate():
    """Time domain, through the stepper: the collar without Kelvin–Voigt
    damping is kicked sideways at 0.2 s and rings freely. Damping
    proportional to mass makes every mode decay as exp(−σt), σ = c/(2m) =
    0.202 1/s at c taken at 1 Hz, so the damped run's mid-span offset is the
    undamped one's times exp(−σ(t − 0.2 s)) (the frequencies shift by
    (σ/ω)²/2 ≈ 0.1 %, a phase drift below 0.02 rad by 6 s). σ fitted by least
    squares of the damped on the undamped signal agrees within 2 %: the
    phase drift and the stepper's own error (rtol 10⁻⁶ of a 2 cm swing);
    measured 0.3 %."""
    from scipy.optimize import minimize_scalar

    still = Material(c_kappa_bending=0.0, c_kappa_torsion=0.0, c_gamma_shear=0.0, c_gamma_axial=0.0)
    kick = ds.Kick(t=0.2, from_bit=1.0, to_bit=29.0, direction="azimuth", speed=0.05, speed_unit="m/s")
    runs = []
    for damping in (False, True):
        case = dataclasses.replace(collar_case(lateral_added_mass=True, lateral_damping=damping,
                                               lateral_damping_frequency=1.0),
                                   material=still, disturbances=(kick,))
        runs.append(ds.simulate(case, 6.2, probes=[15.0], progress=False, threads=1))
    t = runs[0].time_probe.values
    x0, x1 = (r.probe_x.values[:, 0] for r in runs)
    assert np.abs(x0).max() > 0.01  # it rings
    late = t >= 0.3
    fit = minimize_scalar(lambda s: np.sum((x1[late] - np.exp(-s * (t[late] - 0.2)) * x0[late]) ** 2),
                          bounds=(0.0, 1.0), method="bounded")
    assert fit.x == pytest.approx(annulus_damping(1.0) / (2 * (RHO_A + ADDED)), rel=0.02)


def test_damping_frequency_zero_takes_the_rotary_frequency_and_needs_a_speed():
    """lateral_damping_frequency = 0 takes rpm/60; with rpm = 0 there is no
    frequency to take it at, and the case is refused at construction naming
    the key."""
    with pytest.raises(ValueError, match=r"fluid\.lateral_damping_frequency = 0"):
        collar_case(lateral_damping=True)


def rolling_collar(damped: bool) -> ds.Case:
    """The collar on the wall: 100 rpm, μ = 0.2, kicked at 1 s into backward
    rolling whirl (the disturbance tests' kick), the mud's damping on or off."""
    kick = Kick(t=1.0, from_bit=1.0, to_bit=29.0, direction="backward", speed=1.0, speed_unit="rolling")
    return ds.Case(sections=(COLLAR, ds.presets.BIT), rpm=100.0, wob_kN=0.0, hole_diameter=2 * R_W,
                   contact=Contact(mu_d=0.2), numerics=Numerics(t_ramp=0.5, threads=1), disturbances=(kick,),
                   fluid=Fluid(lateral_damping=damped))


def test_a_rolling_collar_pays_the_mud_s_damping_through_the_drive():
    """In pure rolling the wall's friction takes power from the spin and
    gives it to the orbit, so the mud's lateral damping on the orbit,
    Σ c (r ω_w)² ℓ over the collar (r each node's orbit radius), is paid by
    the top drive: its torque rises by that power over the spin — a viscous
    torque on the BHA, the torsional damper of docs/whirl.md. Checked: the
    surface torque over 2.5–3.5 s with the damping on minus off against
    Σ c (r ω_w)² ℓ / Ω, r from the snapshots, ω_w and Ω from the probe, within
    5 % (measured 1.6 %: the orbit is sampled at 50 Hz, and the damping
    changes the whirl a little, 4.62 against 4.69 Hz)."""
    def run(damped: bool):
        return ds.simulate(rolling_collar(damped), 3.5, probes=(15.0,), probe_rate=1000.0, snapshot_rate=50.0,
                           progress=False)

    with ThreadPoolExecutor(max_workers=2) as pool:
        plain, damped = pool.map(run, [False, True])
    modes = [metrics.whirl_modes(result, window=1.0, settle=2.0) for result in (plain, damped)]
    for m in modes:
        assert str(m["mode"].values[-1, 0]) == "backward whirl (rolling)"
    tp, t = damped.time_probe.values, damped.time.values
    late, snaps = (tp >= 2.5) & (tp < 3.5), (t >= 2.5) & (t < 3.5)
    extra = float(damped.surface_torque.values[late].mean() - plain.surface_torque.values[late].mean())
    whirl = 2 * math.pi * float(modes[1]["revolution_hz"].values[-1, 0])
    spin = float(damped.probe_rpm.values[late, 0].mean()) * math.pi / 30
    c = ds.Solver(rolling_collar(True)).node_properties()["lateral_damping"]
    radius = np.abs(damped.R.values[snaps]) * damped.node_clearance.values
    power = np.nansum(c * (radius * whirl) ** 2 * damped.node_control_length.values, axis=1).mean()
    assert extra == pytest.approx(power / spin, rel=0.05), (extra, power / spin)
