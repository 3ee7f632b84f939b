"""drillstring.formulas against hand-computed values from their sources.

The worked example throughout is the drill collar of Table 2 (STUDIES.md):
od 0.1778 m, id 0.0714 m, steel 7850 kg/m³, E 2.1e11 Pa, mud 1300 kg/m³,
g 9.81 m/s², in the 0.2413 m hole. Hand arithmetic is written out in each test
and rounded to the digits shown, so the tolerances are a few units in the last
digit written (1e-4 relative unless a test says otherwise).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import eigh

import drillstring as ds
from drillstring import formulas

OD, ID, HOLE = 0.1778, 0.0714, 0.2413
E, RHO_S, RHO_M, G = 2.1e11, 7850.0, 1300.0, 9.81

# Hand values for the collar (arithmetic in test_collar_section_properties):
AREA = 0.0208247  # m², π(0.1778² − 0.0714²)/4
W_COLLAR = 1338.10  # N/m
EI_COLLAR = 1.00340e7  # N·m²
M_COLLAR = 163.474  # kg/m, 7850 × 0.0208247
W_BIT = 2938.43  # N/m, solid 0.2413 m


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def test_collar_section_properties():
    """Buoyancy factor, buoyed weight (Eq. 21 with g) and E I of the collar.

    1 − 1300/7850 = 0.834395.
    S = π(0.1778² − 0.0714²)/4 = π(0.03161284 − 0.00509796)/4 = 0.0208247 m².
    w = 0.834395 × 7850 × 9.81 × 0.0208247 = 1338.10 N/m (the brief's
    "≈ 1337" rounds g·ρ differently; 1338.1 is the arithmetic).
    I = π(0.1778⁴ − 0.0714⁴)/64 = π(9.99372e-4 − 2.59892e-5)/64 = 4.77808e-5 m⁴,
    E I = 2.1e11 × 4.77808e-5 = 1.00340e7 N·m².
    Bit (solid 0.2413 m): 0.834395 × 7850 × 9.81 × π 0.2413²/4 = 2938.43 N/m.
    """
    assert rel(formulas.buoyancy_factor(RHO_M, RHO_S), 0.834395) < 1e-6
    assert rel(formulas.buoyed_weight_per_length(OD, ID, RHO_M, RHO_S, G), W_COLLAR) < 1e-5
    assert rel(formulas.bending_stiffness(OD, ID, E), EI_COLLAR) < 1e-5
    assert rel(formulas.buoyed_weight_per_length(HOLE, 0.0, RHO_M, RHO_S, G), W_BIT) < 1e-5
    assert rel(formulas.lateral_mass_per_length(OD, ID, RHO_S), M_COLLAR) < 1e-5


def test_lateral_mass_with_fluid():
    """Steel + bore fluid + C_a × displaced fluid (Blevins 1990):
    163.474 + 1300 π 0.0714²/4 + 1.0 × 1300 π 0.1778²/4
    = 163.474 + 5.2051 + 32.2772 = 200.956 kg/m."""
    m = formulas.lateral_mass_per_length(OD, ID, RHO_S, fluid_density=RHO_M, added_mass_coefficient=1.0)
    assert rel(m, 200.956) < 1e-5


def test_lubinski_collar():
    """Lubinski (1950): F = 1.94 (E I w²)^(1/3)
    = 1.94 × (1.00340e7 × 1338.10²)^(1/3) = 1.94 × (1.79660e13)^(1/3)
    = 1.94 × 26191 = 50.81 kN (the brief's ≈ 50.8 kN)."""
    f = formulas.critical_buckling_load(EI_COLLAR, W_COLLAR, "lubinski")
    assert rel(f, 50.81e3) < 2e-4


def test_wu_juvkam_wold_vertical():
    """Wu & Juvkam-Wold (1993), vertical hole: sinusoidal 2.55 and helical
    5.55 (E I w²)^(1/3) = 26191 × 2.55 = 66.79 kN and × 5.55 = 145.36 kN."""
    assert rel(formulas.critical_buckling_load(EI_COLLAR, W_COLLAR, "sinusoidal"), 66.79e3) < 2e-4
    assert rel(formulas.critical_buckling_load(EI_COLLAR, W_COLLAR, "helical"), 145.36e3) < 2e-4


def test_dawson_paslay_and_chen_cheatham_horizontal():
    """Dawson & Paslay (1984) F = 2 √(E I w sin θ / r_c) and Chen, Lin &
    Cheatham (1990) F = 2√2 √(E I w / r_c), collar in the 0.2413 m hole lying
    horizontal (θ = π/2): r_c = (0.2413 − 0.1778)/2 = 0.03175 m,
    E I w / r_c = 1.00340e7 × 1338.10 / 0.03175 = 4.22882e11 N²,
    √ = 6.50294e5 N, so 1.30059 MN sinusoidal and 1.83932 MN helical."""
    rc = (HOLE - OD) / 2
    dp = formulas.critical_buckling_load_inclined(EI_COLLAR, W_COLLAR, rc, math.pi / 2, "dawson-paslay")
    cc = formulas.critical_buckling_load_inclined(EI_COLLAR, W_COLLAR, rc, math.pi / 2, "chen-cheatham")
    assert rel(dp, 1.30059e6) < 1e-4
    assert rel(cc, 1.83932e6) < 1e-4
    assert rel(cc / dp, math.sqrt(2)) < 1e-12  # the two forms differ by exactly √2


def test_inclined_load_scales_with_root_sin():
    """At 30° the load is √(sin 30°) = √0.5 of the horizontal one
    (F ∝ √(w sin θ), Dawson & Paslay 1984): 1.30059 MN × 0.707107 = 0.919662 MN."""
    rc = (HOLE - OD) / 2
    f30 = formulas.critical_buckling_load_inclined(EI_COLLAR, W_COLLAR, rc, math.radians(30.0))
    assert rel(f30, 0.919662e6) < 1e-4


def test_backward_whirl_frequency():
    """Pure rolling: f_bw = f_rot od/(hole − od) = (100/60) × 0.1778/0.0635
    = 1.66667 × 2.8 = 4.6667 Hz (exact: 0.1778/0.0635 = 2.8)."""
    assert formulas.backward_whirl_frequency(100.0, OD, HOLE) == pytest.approx(14.0 / 3.0, rel=1e-12)
    arr = formulas.backward_whirl_frequency(np.array([40.0, 100.0]), OD, HOLE)
    assert np.allclose(arr, [1.866667, 4.666667], rtol=1e-6)


def test_neutral_point_table2_by_hand():
    """Table 2 at 50 kN: the bit (0.25 m × 2938.43 N/m = 734.61 N) carries
    part of the WOB, the collar the rest:
    h = 0.25 + (50000 − 734.61)/1338.10 = 0.25 + 36.817 = 37.067 m
    (the brief's ≈ 37 m). Sections bottom-up: bit, collar, pipe #2, pipe #1."""
    w = [formulas.buoyed_weight_per_length(od, id) for od, id in
         [(HOLE, 0.0), (OD, ID), (0.1270, 0.109), (0.1492, 0.127)]]
    h = formulas.neutral_point(50e3, w, [0.25, 220.0, 2980.0, 6800.0])
    assert h == pytest.approx(37.067, abs=2e-3)


def test_neutral_point_of_the_paper_case():
    """neutral_point_of_case builds the same bottom-up sections from
    presets.paper_bha (sections top to bottom) and gives the same 37.067 m."""
    case = ds.presets.paper_bha(rpm=0.0, wob_kN=50.0)
    assert formulas.neutral_point_of_case(case) == pytest.approx(37.067, abs=2e-3)


def test_neutral_point_uniform_and_section_edges():
    """Uniform string: h = WOB/w = 13381.0/1338.10 = 10.000 m. A WOB equal to
    the weight of the lowest section puts the point exactly at its top, and
    just above that weight it moves into the next section at the next
    section's rate: with 10 m of 1000 N/m under 500 N/m, 12 kN gives
    10 + 2000/500 = 14 m."""
    assert formulas.neutral_point(13381.0, W_COLLAR) == pytest.approx(10.0, rel=1e-4)
    assert formulas.neutral_point(0.0, W_COLLAR) == 0.0
    assert formulas.neutral_point(10e3, [1000.0, 500.0], [10.0, 100.0]) == pytest.approx(10.0)
    assert formulas.neutral_point(12e3, [1000.0, 500.0], [10.0, 100.0]) == pytest.approx(14.0)


def test_span_frequency_without_axial_force():
    """Pinned–pinned collar span of 10 m (Blevins 1979):
    f_1 = (1/2π)(π/10)² √(E I/m) = 0.159155 × 0.0986960 × √(1.00340e7/163.474)
    = 0.0157080 × 247.749 = 3.8916 Hz, f_n = n² f_1 (15.566, 35.025 Hz);
    the synchronous critical speed 60 f_1 = 233.50 rpm."""
    f = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0)
    assert f.shape == (3,)
    assert rel(f[0], 3.8916) < 1e-4
    assert np.allclose(f, f[0] * np.array([1, 4, 9]), rtol=1e-12)
    n = formulas.critical_rotary_speeds(EI_COLLAR, M_COLLAR, 10.0)
    assert rel(n[0], 233.50) < 1e-4
    assert np.allclose(n, 60 * f, rtol=1e-14)


def test_span_frequency_tension_and_compression():
    """f_n = f_n0 √(1 + T L²/(n²π² E I)) (Bokaian 1988, 1990): tension raises
    every frequency, compression lowers it; at a quarter of the Euler load
    P_E = π² E I/L² = 9.8696 × 1.00340e7/100 = 990.31 kN, f_1 = f_10 √(1 ± 1/4)."""
    euler = math.pi**2 * EI_COLLAR / 10.0**2
    assert rel(euler, 990.31e3) < 1e-4
    f0 = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0, 0.0)
    ft = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0, +euler / 4)
    fc = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0, -euler / 4)
    assert np.all(ft > f0) and np.all(fc < f0)
    assert ft[0] == pytest.approx(f0[0] * math.sqrt(1.25), rel=1e-12)
    assert fc[0] == pytest.approx(f0[0] * math.sqrt(0.75), rel=1e-12)
    # mode n feels the force n² times less: f_2 = f_20 √(1 − 1/16)
    assert fc[1] == pytest.approx(f0[1] * math.sqrt(1 - 1 / 16), rel=1e-12)


def test_span_frequency_vanishes_at_euler_load():
    """At T = −π² E I/L² the first mode has no stiffness left: f_1 = 0
    (round-off is snapped to zero, not NaN); the second keeps
    √(1 − 1/4) = 0.866 of its value. Past the Euler load mode 1 is buckled and
    has no real frequency (NaN), while the critical speeds follow."""
    euler = math.pi**2 * EI_COLLAR / 10.0**2
    f0 = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0)
    fe = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0, -euler)
    assert fe[0] == 0.0
    assert fe[1] == pytest.approx(f0[1] * math.sqrt(0.75), rel=1e-12)
    past = formulas.critical_rotary_speeds(EI_COLLAR, M_COLLAR, 10.0, -1.5 * euler)
    assert math.isnan(past[0]) and past[1] > 0
    # approaching the Euler load from below, f_1 ∝ √(1 − T/P_E) → 0
    near = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0, -0.99 * euler, modes=1)
    assert near[0] == pytest.approx(f0[0] * 0.1, rel=1e-9)


def test_span_frequency_against_finite_differences():
    """Independent check of the closed form: the beam equation
    E I w'''' − T w'' = m ω² w with pinned ends (w = w'' = 0), discretised by
    second differences on 800 intervals (D₄ = D₂², exact for these ends), has
    eigenvalues converging as h² to the formula's; with h = L/800 the first
    three modes agree to (nπh/L)²/12 ≲ 1.3e-4, so 3e-4 relative."""
    length, t = 10.0, -0.3 * math.pi**2 * EI_COLLAR / 10.0**2
    n = 800
    h = length / n
    d2 = (np.diag(-2.0 * np.ones(n - 1)) + np.diag(np.ones(n - 2), 1) + np.diag(np.ones(n - 2), -1)) / h**2
    k = EI_COLLAR * d2 @ d2 - t * d2
    omega2 = eigh(k, eigvals_only=True, subset_by_index=[0, 2]) / M_COLLAR
    f_fd = np.sqrt(omega2) / (2 * math.pi)
    f = formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, length, t)
    assert np.allclose(f_fd, f, rtol=3e-4)


@pytest.mark.parametrize(
    "call, argument",
    [
        (lambda: formulas.bending_stiffness(0.1, 0.2), "id"),
        (lambda: formulas.bending_stiffness(-0.1, 0.0), "od"),
        (lambda: formulas.buoyancy_factor(8000.0), "fluid_density"),
        (lambda: formulas.buoyed_weight_per_length(OD, ID, g=-1.0), "g"),
        (lambda: formulas.critical_buckling_load(0.0, W_COLLAR), "ei"),
        (lambda: formulas.critical_buckling_load(EI_COLLAR, float("nan")), "weight_per_length"),
        (lambda: formulas.critical_buckling_load(EI_COLLAR, W_COLLAR, "euler"), "method"),
        (lambda: formulas.critical_buckling_load_inclined(EI_COLLAR, W_COLLAR, 0.0, 1.0), "clearance"),
        (lambda: formulas.critical_buckling_load_inclined(EI_COLLAR, W_COLLAR, 0.03, 30.0), "inclination"),
        (lambda: formulas.critical_buckling_load_inclined(EI_COLLAR, W_COLLAR, 0.03, 0.0), "inclination"),
        (lambda: formulas.critical_buckling_load_inclined(EI_COLLAR, W_COLLAR, 0.03, 1.0, "lubinski"), "method"),
        (lambda: formulas.backward_whirl_frequency(100.0, 0.25, HOLE), "od"),
        (lambda: formulas.backward_whirl_frequency(-5.0, OD, HOLE), "rpm"),
        (lambda: formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 0.0), "span"),
        (lambda: formulas.span_natural_frequencies(EI_COLLAR, 0.0, 10.0), "mass_per_length"),
        (lambda: formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0, modes=0), "modes"),
        (lambda: formulas.span_natural_frequencies(EI_COLLAR, M_COLLAR, 10.0, float("inf")), "axial_force"),
        (lambda: formulas.critical_rotary_speeds(EI_COLLAR, M_COLLAR, 10.0, modes=2.5), "modes"),
        (lambda: formulas.neutral_point(-1.0, W_COLLAR), "wob"),
        (lambda: formulas.neutral_point(1e3, [W_COLLAR, -1.0], [1.0, 1.0]), "weight_per_length[1]"),
        (lambda: formulas.neutral_point(1e3, [W_COLLAR], [1.0, 2.0]), "lengths"),
        (lambda: formulas.lateral_mass_per_length(OD, ID, added_mass_coefficient=-1), "added_mass_coefficient"),
        (lambda: formulas.torsional_stiffness([100.0], [OD], [ID], shear_modulus=0.0), "shear_modulus"),
        (lambda: formulas.torsional_stiffness([0.0], [OD], [ID]), "lengths"),
    ],
)
def test_bad_input_names_the_argument(call, argument):
    """Guards: a ValueError whose message starts with (or names) the
    offending argument, so the caller can see which input is wrong."""
    with pytest.raises(ValueError, match=argument.replace("[", r"\[").replace("]", r"\]")):
        call()


def test_torsional_stiffness_and_stick_wind_up_by_hand():
    """The collar's polar moment J = 2 I = 9.55616e-5 m⁴ (I of
    test_collar_section_properties), so 100 m of it has G J/L = 7.84e10 ×
    9.55616e-5 / 100 = 74 920 N·m/rad; two 50 m sections in series are the
    same spring, and 100 m over 100 m half of it. The wind-up of a stuck
    velocity-weakening bit under 100 m of collar at 60 rpm, 20 kN, the
    Table 2 bit in the 0.2413 m hole (μ_s − μ_d = 0.3):
    0.3 × 20e3 × 0.12065 / (74 920 × 2π) = 1.53780e-3 s, and the bit's
    0.25 m of solid steel (J = 3.3284e-4 m⁴) add 0.0718 % to the compliance:
    1.53890e-3 s."""
    k = formulas.torsional_stiffness([100.0], [OD], [ID])
    assert rel(k, 74920.3) < 1e-5
    assert rel(formulas.torsional_stiffness([50.0, 50.0], [OD, OD], [ID, ID]), k) < 1e-12
    assert rel(formulas.torsional_stiffness([100.0, 100.0], [OD, OD], [ID, ID]), k / 2) < 1e-12
    collar = ds.Case(sections=(ds.Section("drill collar", 100.0, OD, ID, 0.0, 1.0), ds.presets.BIT), rpm=60.0,
                     wob_kN=20.0, hole_diameter=HOLE, bit=ds.Bit(torque_law="velocity-weakening"))
    assert rel(formulas.stick_wind_up_time_of_case(collar), 1.53890e-3) < 1e-4


def test_neutral_point_beyond_the_string():
    """A WOB above the buoyed weight of the whole string leaves no neutral
    point (all of it in compression): 10 m × 1000 N/m = 10 kN < 20 kN."""
    with pytest.raises(ValueError, match="exceeds the buoyed weight"):
        formulas.neutral_point(20e3, [1000.0], [10.0])


def test_neutral_point_of_case_without_gravity():
    """With gravity switched off nothing carries the WOB: a clear error."""
    from dataclasses import replace

    case = ds.presets.paper_bha(wob_kN=50.0)
    case = replace(case, physics=replace(case.physics, gravity=False))
    with pytest.raises(ValueError, match="gravity"):
        formulas.neutral_point_of_case(case)


def test_rod_frequencies_of_a_uniform_rod_are_odd_quarter_waves():
    """One uniform section held at the top and free at the bit: f_n =
    (2n − 1) c/(4L), c = √(E/ρ) axial, √(G/ρ) torsional (Graff 1975); the
    root finder's xtol is 10⁻¹⁴ Hz, so 10⁻¹⁰."""
    for motion, modulus in (("axial", 2.1e11), ("torsional", 7.84e10)):
        f = formulas.rod_natural_frequencies([1000.0], [0.127], [0.109], motion=motion, modes=4)
        c = math.sqrt(modulus / 7850.0)
        assert np.allclose(f, (2 * np.arange(1, 5) - 1) * c / 4000.0, rtol=1e-10)


def test_rod_frequencies_of_two_sections_solve_the_joint_condition():
    """Two sections (top 1, bottom 2), held top, free bit: the exact frequency
    equation S1 cos k1 ℓ1 cos k2 ℓ2 − S2 sin k1 ℓ1 sin k2 ℓ2 = 0 (u = A sin k x
    in the top one, B cos k(x − L) in the bottom one, u and S u' continuous
    at the joint); each returned root satisfies it to 10⁻⁹ of its terms."""
    lengths, ods, ids = [800.0, 200.0], [0.127, 0.1778], [0.109, 0.0714]
    f = formulas.rod_natural_frequencies(lengths, ods, ids, modes=5)
    s1, s2 = (2.1e11 * math.pi / 4 * (od**2 - id**2) for od, id in zip(ods, ids))
    k = 2 * math.pi * f / math.sqrt(2.1e11 / 7850.0)
    residual = s1 * np.cos(k * 800) * np.cos(k * 200) - s2 * np.sin(k * 800) * np.sin(k * 200)
    assert np.all(np.abs(residual) < 1e-9 * (s1 + s2))
    assert np.all(np.diff(f) > 0)


def test_lateral_mode_spacing_of_an_unloaded_beam_and_a_taut_string():
    """WKB spacing Δf = 1/(2∫∂k/∂ω dx) in its two limits: no tension (g = 0,
    no WOB), E I k⁴ = m ω², gives Δf = √(E I/m) k/L — the asymptotic spacing of
    beam frequencies ω_n = √(E I/m) ((n + ½)π/L)²; a pipe so light in bending
    that tension rules (E I → tiny, weight on) gives 1/(2∫dx/c), c = √(T/m)
    the string's wave speed (T = w (L − x), ∫ = 2√(m L/w)). The beam to 10⁻⁶
    (a smooth integrand); the string to 10⁻²: with no bending left to
    regularise it, ∫du/√u is singular at the bit, where the midpoint rule on
    0.5 m cells misses (2 − √2)√0.5 m of the 2√L — at most 6.5·10⁻³
    (measured 1.2·10⁻³)."""
    f, length, od, id = 1.0, 1000.0, 0.127, 0.109
    ei = formulas.bending_stiffness(od, id)
    m = formulas.lateral_mass_per_length(od, id)
    k = (m * (2 * math.pi * f) ** 2 / ei) ** 0.25
    beam = formulas.lateral_mode_spacing(f, [length], [od], [id], wob=0.0, g=0.0)
    assert beam == pytest.approx(math.sqrt(ei / m) * k / length / (2 * math.pi) * (2 * math.pi), rel=1e-6)
    w = formulas.buoyed_weight_per_length(od, id)
    string = formulas.lateral_mode_spacing(f, [length], [od], [id], wob=0.0, youngs_modulus=1e-3)
    assert string == pytest.approx(1 / (2 * 2 * math.sqrt(m * length / w)), rel=1e-2)
