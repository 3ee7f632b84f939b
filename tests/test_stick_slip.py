"""Stick–slip (issue 31): the velocity-weakening bit law, the negative-damping
criterion of steady rotation, the stick–slip limit cycle and its severity.

The string is a torsional pendulum: 200 m of drill pipe #2 (the spring,
k = GJ/L) over 100 m of collar (the inertia, ≈ 4× the pipe's) over the
Table 2 bit, vertical, 20 kN on the bit, fluid torque and eccentricity off,
so that the only torsional damping is the pipe's Kelvin–Voigt damping,
c = 2 C_K,z / L (the moment is GJ κ + 2 C_K κ̇, docs/model.md §2).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

import drillstring as ds
from drillstring import formulas
from drillstring.analysis import metrics, modal
from drillstring.input.case import Section
from drillstring.input.presets import BIT, _case

PIPE_LENGTH = 200.0


def pendulum(rpm: float, wob_kN: float = 20.0, **bit: float | str) -> ds.Case:
    pipe = Section("drill pipe #2", PIPE_LENGTH, 0.1270, 0.109, 0.0, 5.0)
    collar = Section("drill collar", 100.0, 0.1778, 0.0714, 0.0, 2.0)
    case = _case([pipe, collar, BIT], None, rpm, wob_kN, {})
    law = {"torque_law": "velocity-weakening", **bit}
    return replace(case, bit=replace(case.bit, **law), physics=replace(case.physics, fluid_torque=False))


def law_torque(case: ds.Case, rpm: float) -> float:
    """W_b R_b μ(Ω) tanh(Ω/ε_b), μ = μ_d + (μ_s − μ_d) e^{−Ω/Ω_v}: the law written out."""
    b, omega = case.bit, rpm * math.pi / 30
    return case.wob * 0.5 * case.hole_diameter * (b.mu_dynamic + (b.mu_static - b.mu_dynamic)
                                                  * math.exp(-omega / b.weakening_speed)) * math.tanh(omega / b.stick_speed)


def lumped_critical_rpm(case: ds.Case) -> float:
    """Where −dT/dΩ = (W R (μ_s − μ_d)/Ω_v) e^{−Ω/Ω_v} equals the damping c =
    2 C_K,z / L of the pipe spring: Ω_c = Ω_v ln(W R (μ_s − μ_d) / (Ω_v c))."""
    b = case.bit
    slope_at_rest = case.wob * 0.5 * case.hole_diameter * (b.mu_static - b.mu_dynamic) / b.weakening_speed
    damping = 2 * case.material.c_kappa_torsion / PIPE_LENGTH
    return b.weakening_speed * math.log(slope_at_rest / damping) * 30 / math.pi


def torsional_mode(case: ds.Case) -> tuple[float, float]:
    """Frequency (Hz) and growth rate (1/s) of the first torsional mode about
    steady rotation (the linearised model, bit law included)."""
    m = modal.modes(case, count=6, motion="axial-torsional", around_hz=[1.2], warn_straight=False)
    torsional = m.where(m.family == "torsional", drop=True)
    return float(torsional.frequency.values[0]), float(torsional.growth_rate.values[0])


def test_velocity_weakening_torque_follows_the_law_and_the_wob():
    """The core's torque is the law written out (to rounding), scales with the
    WOB, and the other laws keep operating.bit_torque."""
    case = pendulum(20.0)
    for rpm, wob in ((5.0, 20.0), (20.0, 20.0), (100.0, 70.0)):
        got = float(case.bit_torque_at(rpm, wob)[0])
        assert got == pytest.approx(law_torque(replace(case, wob_kN=wob), rpm), rel=1e-12)
    assert float(ds.presets.short_string().bit_torque_at(100.0, 150.0)[0]) == 3000.0  # tanh(Ω/ε) = 1 exactly


def test_mu_dynamic_above_mu_static_is_refused_naming_the_key():
    with pytest.raises(ValueError, match=r"bit\.mu_dynamic = 0\.9 must not exceed bit\.mu_static = 0\.8"):
        pendulum(20.0, mu_dynamic=0.9)


def test_steady_rotation_loses_stability_where_the_law_slope_cancels_the_damping():
    """The negative-damping criterion: the torsional mode about steady
    rotation grows below Ω_c, where the law's slope −dT/dΩ equals the pipe's
    damping 2 C_K,z/L (27.6 rpm here), and decays above it.

    The linearised model's crossing (bisection on the mode's growth rate)
    lies within 1 rpm of the lumped Ω_c: the pendulum's effective damping
    differs from 2 C_K,z/L by the pipe's own inertia (its twist is not
    quite linear) and the collar's twist, about 5 % here (measured from the
    growth rate with a flat law, μ_s = μ_d), which moves Ω_c by
    Ω_v · 5 % ≈ 0.6 rpm.
    """
    critical = lumped_critical_rpm(pendulum(20.0))
    assert 27.0 < critical < 28.0  # the design of the pendulum, not a result
    low, high = 0.8 * critical, 1.2 * critical
    assert torsional_mode(pendulum(low))[1] > 0 > torsional_mode(pendulum(high))[1]
    for _ in range(12):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if torsional_mode(pendulum(mid))[1] > 0 else (low, mid)
    assert 0.5 * (low + high) == pytest.approx(critical, abs=1.0)
    # With no slope, the mode decays at c/(2 J): the damping the criterion uses.
    assert torsional_mode(pendulum(20.0, mu_static=0.5))[1] < 0


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_a_small_disturbance_of_steady_rotation_grows_or_decays_as_the_linear_model_says(factor):
    """The time-domain side of the criterion: from steady rotation (the modal
    reference state) with the collar's spin raised by 0.05 rad/s, the bit
    speed's swing grows at 0.8 Ω_c and decays at 1.2 Ω_c, at the growth rate
    of the linearised model within 20 % (the envelope fit over 8 s, 16
    half-second windows, of a swing that is barely sampled at 100 Hz)."""
    case = pendulum(factor * lumped_critical_rpm(pendulum(20.0)))
    _, rate = torsional_mode(case)
    solver = modal.reference_state(case, state="spinning")
    t0, state = solver.t, solver.state()
    state["omega"][solver.n_nodes // 2:, 2] += 0.05
    solver.set_state(t=t0, **state)
    times, swing = [], []
    for k in range(1, 901):
        solver.advance(t0 + 0.01 * k)
        times.append(0.01 * k)
        swing.append(solver.state()["omega"][-1, 2] - case.rotary_speed)
    times, swing = np.array(times), np.abs(np.array(swing))
    edges = np.arange(1.0, 9.0, 0.5)
    envelope = [swing[(times >= a) & (times < a + 0.5)].max() for a in edges]
    fitted = np.polyfit(edges + 0.25, np.log(envelope), 1)[0]
    assert np.sign(fitted) == np.sign(rate) == (1 if factor < 1 else -1)
    assert fitted == pytest.approx(rate, rel=0.2)


def sticks(t: np.ndarray, bit_rpm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(onset times s, lengths s) of the bit's stick phases: runs of samples
    below metrics.STUCK_RPM lasting over 20 ms (the bit brushes past zero
    once or twice as it comes to rest)."""
    stuck = np.concatenate([[0], (bit_rpm < metrics.STUCK_RPM).astype(int), [0]])
    begins, ends = np.flatnonzero(np.diff(stuck) == 1), np.flatnonzero(np.diff(stuck) == -1)
    lengths = (ends - begins) * float(t[1] - t[0])
    kept = lengths > 0.02
    return t[begins[kept]], lengths[kept]


def test_stick_slip_limit_cycle_near_the_torsional_period():
    """Below Ω_c the string stick–slips: from the usual start at 20 rpm the
    bit stops once a cycle (severity ≥ 1, stuck ≥ 5 % of the time) with the
    period of the free torsional oscillation within 10 % (measured: 0.86 s
    against 0.848 s, severity 1.05–1.08, stuck 14 %; the stick, 0.12 s a cycle, is made up by a slip faster
    than the free swing)."""
    case = pendulum(20.0)
    natural_period = 1.0 / torsional_mode(case)[0]
    # The cycle is set up by the third stick, at 2.8 s (measured); six sticks follow by 8 s.
    result = ds.simulate(case, 8.0, threads=1, progress=False)
    t, bit = result.time_probe.values, result.bit_rpm.values
    late = t >= 3.5
    stick = metrics.stick_slip_severity(bit[late], float(t[1] - t[0]))
    assert stick.severity >= 1.0 and stick.stuck_share >= 0.05
    onsets, _ = sticks(t[late], bit[late])
    assert len(onsets) >= 5
    assert np.mean(np.diff(onsets)) == pytest.approx(natural_period, rel=0.1)


def stick_lengths(rpm: float, wob_kN: float) -> tuple[np.ndarray, float]:
    """The pendulum's stick phases over 3.5–8 s (runs below 1 rpm over 20 ms,
    s) and the wind-up from the sliding to the static torque,
    (μ_s − μ_d) W R_b / (k_t Ω) (s; formulas.stick_wind_up_time_of_case)."""
    case = pendulum(rpm, wob_kN)
    result = ds.simulate(case, 8.0, threads=1, progress=False)
    t, bit = result.time_probe.values, result.bit_rpm.values
    late = t >= 3.5
    return sticks(t[late], bit[late])[1], formulas.stick_wind_up_time_of_case(case)


def test_the_bit_stands_while_the_string_winds_up_from_the_sliding_to_the_static_torque():
    """A stuck bit holds until the top drive, turning on at Ω, has wound the
    spring k_t up to the static torque μ_s W R_b; the slip before it swung
    the twist from there through the sliding torque μ_d W R_b and — in an
    undamped pendulum whose friction drops at once — as far below again, so
    the stick lasts between t_1 = (μ_s − μ_d) W R_b/(k_t Ω) and 2 t_1. The
    WOB's lever on stick–slip (docs/whirl.md: a whirl does not outlast a long
    stick): the stick grows with W. Checked at 20 rpm with 20 and 40 kN
    (median of five sticks; measured 1.5 t_1 and 1.67 t_1 — the pipe's
    damping and the law's gradual weakening keep the swing below the
    undamped 2 t_1 — and 0.12 s against 0.27 s, 2.2 times for twice the WOB)."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        (light, t_light), (heavy, t_heavy) = pool.map(lambda p: stick_lengths(*p), [(20.0, 20.0), (20.0, 40.0)])
    for sticks, wind_up in ((light, t_light), (heavy, t_heavy)):
        assert len(sticks) >= 4, sticks
        assert wind_up < np.median(sticks) < 2.0 * wind_up, (sticks, wind_up)
    assert np.median(heavy) > 1.8 * np.median(light), (light, heavy)


def test_stick_slip_severity_of_synthetic_signals_is_exact():
    """A sine m + a sin(2πt) sampled at its peaks: (max − min)/(2 mean) = a/m;
    clipped at zero (a > m), the stuck share is the share of the period
    where sin < −m/a, 1/2 − asin(m/a)/π, to one sample."""
    dt = 1e-4
    t = np.arange(0.0, 10.0, dt)
    wave = 20.0 + 5.0 * np.sin(2 * np.pi * t)
    got = metrics.stick_slip_severity(wave, dt, window=2.0)
    assert got.window_severity == pytest.approx(np.full(5, 0.25), rel=1e-6)
    assert got.stuck_share == 0.0
    clipped = np.maximum(20.0 + 40.0 * np.sin(2 * np.pi * t), 0.0)
    got = metrics.stick_slip_severity(clipped, dt, stuck_rpm=1e-9)
    assert got.stuck_share == pytest.approx(0.5 - math.asin(0.5) / math.pi, abs=2 * dt)
    assert got.severity == pytest.approx(60.0 / (2 * np.mean(clipped)), rel=1e-9)
    steady = metrics.stick_slip_severity(np.full(1000, 60.0), dt)
    assert steady.severity == 0.0 and steady.stuck_share == 0.0
    with pytest.raises(ValueError, match="bit_rpm has shape"):
        metrics.stick_slip_severity(np.zeros((3, 3)), dt)


def test_a_stuck_bit_does_not_chatter_under_the_implicit_stepper():
    """The law's stick width ε_b is a damper of ≈ 10⁴ 1/s that the IMEX
    stepper takes implicitly, frozen over a step: filtered through
    (I − hγL)⁻¹, its error once hid a bit node chattering across ±ε_b (at
    35 rpm with μ_s = μ_d, after breaking free at start-up, the bit swung
    between −11 and 80 rpm for good). Dormand–Prince, explicit, keeps it
    within 33.8–36.4 rpm after 6 s (the start-up's torsional swing, lightly
    damped): the implicit run must stay in that band within 1 rpm and move
    less than 1 rpm from one 1 ms sample to the next."""
    case = pendulum(35.0, mu_static=0.5)
    result = ds.simulate(case, 8.0, threads=1, progress=False)
    t, bit = result.time_probe.values, result.bit_rpm.values
    late = bit[t >= 6.0]
    assert 32.8 < late.min() and late.max() < 37.4
    assert np.abs(np.diff(late)).max() < 1.0
