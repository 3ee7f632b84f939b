"""drillstring.metrics: point quantities, GRMS, ESD and whirl classification,
on signals whose answer is known in closed form, and on a real short run."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import drillstring as ds
from drillstring import metrics as m

G = 9.81

# A collar of Table 2 in the 0.2413 m hole: r_o = 0.0889 m, r_c = 0.03175 m.
R_O = 0.0889
R_C = 0.03175
RPM = 100.0
F_ROT = RPM / 60.0                  # spin, Hz (clockwise seen from above)
OMEGA = 2 * math.pi * F_ROT         # rad/s
F_BW = F_ROT * R_O / R_C            # pure-rolling backward-whirl frequency, Hz (≈ 4.67)
DT = 1e-3                           # 1 kHz, the default probe rate
T_WINDOW = 4.0                      # s, four 1 s sub-windows


# --------------------------------------------------------------------------
# point quantities


def test_vt_positive_counter_clockwise_backward():
    """A counter-clockwise circle seen from above (X towards Y) has
    v_t = +aω everywhere — backward whirl for a string turning clockwise —
    and the clockwise circle −aω (forward). Exact inertial velocities are
    given, so the match is to round-off (1e-12)."""
    a, w = 0.02, 3.0
    t = np.linspace(0.0, 2.0, 201)
    x, y = a * np.cos(w * t), a * np.sin(w * t)
    vx, vy = -a * w * np.sin(w * t), a * w * np.cos(w * t)
    np.testing.assert_allclose(m.revolution_speed(x, y, vx, vy), a * w, rtol=1e-12)
    np.testing.assert_allclose(m.revolution_speed(x, -y, vx, -vy), -a * w, rtol=1e-12)
    assert m.revolution_speed(0.0, 0.0, 1.0, 1.0) == 0.0
    assert m.revolution_rate(x, y, t[1] - t[0]) == pytest.approx(w / (2 * math.pi), rel=1e-9)
    assert m.revolution_rate(x, -y, t[1] - t[0]) == pytest.approx(-w / (2 * math.pi), rel=1e-9)


def test_point_quantities_closed_form():
    """R, a_r, the sensor acceleration and σ_b on hand-computed values:
    R = 5/10 for (3, 4) mm in a 10 mm clearance and NaN for zero clearance
    (the full-gauge bit); a_r = 5 for (3, 4); a body velocity (1, 0, 0) m/s
    spinning at Ω_z = 2 rad/s with v̇ = 0 reads |Ω×v| = 2 m/s² on a sensor
    but 0 by Eq. 33; σ_b = E r_o |κ|. All exact to round-off."""
    r = m.lateral_deviation_ratio([0.003, 0.003], [0.004, 0.004], [0.010, 0.0])
    assert r[0] == pytest.approx(0.5, rel=1e-12) and np.isnan(r[1])
    assert m.lateral_acceleration(3.0, 4.0) == pytest.approx(5.0)
    sensor = m.sensor_acceleration(np.zeros((2, 3)), [[0, 0, 2.0], [0, 0, 2.0]], [[1.0, 0, 0], [0, 0, 1.0]])
    np.testing.assert_allclose(sensor, [2.0, 0.0], atol=1e-15)
    assert m.bending_stress(3e-4, 4e-4, 2.1e11, 0.0889) == pytest.approx(2.1e11 * 0.0889 * 5e-4, rel=1e-12)
    with pytest.raises(ValueError, match="length 3"):
        m.sensor_acceleration([1.0, 2.0], [1.0, 2.0], [1.0, 2.0])


# --------------------------------------------------------------------------
# GRMS


def test_grms_of_sinusoid_is_amplitude_over_root2_g():
    """A sinusoid of amplitude A m/s² has GRMS A/(√2 g) in every window.
    2 Hz in 10 s windows is 20 whole periods, and the mean of sin² over
    whole periods of a sampled sine is exactly 1/2, so the match is to
    round-off (rtol 1e-10). 100 s with a 60 s settle leaves 4 windows."""
    amplitude = 5.0
    t = np.arange(100_000) * DT
    a = amplitude * np.sin(2 * math.pi * 2.0 * t + 0.3)
    values = m.grms(a, DT)
    assert values.shape == (4,)
    np.testing.assert_allclose(values, amplitude / (math.sqrt(2) * G), rtol=1e-10)
    assert m.max_grms(a, DT) == pytest.approx(amplitude / (math.sqrt(2) * G), rel=1e-10)


def test_grms_settle_and_window_cutting():
    """Settling samples are dropped, windows are consecutive and whole, a
    partial last window is dropped: a signal that is 1000 m/s² during the
    settle and the constant k+1 (times g) in window k must give exactly
    1, 2, 3, 4 g, whatever the tail; max_grms is the last. Further axes are
    kept (time along axis 0). Exact values: tolerance round-off."""
    settle, window = 6.0, 1.0
    n_settle, n_window = 6000, 1000
    blocks = [np.full(n_settle, 1000.0)] + [np.full(n_window, (k + 1) * G) for k in range(4)]
    a = np.concatenate(blocks + [np.full(700, 99.0 * G)])        # 0.7 s tail: dropped
    np.testing.assert_allclose(m.grms(a, DT, window, settle), [1, 2, 3, 4], rtol=1e-12)
    assert m.max_grms(a, DT, window, settle) == pytest.approx(4.0)
    assert m.grms(a, DT, window=2.0, settle=settle).shape == (2,)
    assert m.grms(a, DT, window=window, settle=0.0).shape == (10,)
    both = m.grms(np.stack([a, 2 * a], axis=1), DT, window, settle)
    np.testing.assert_allclose(both, [[1, 2], [2, 4], [3, 6], [4, 8]], rtol=1e-12)


def test_grms_errors():
    """Too short a signal names its length and settle + one window; dt and
    window must be positive; max_grms takes one series."""
    a = np.ones(69_999)                                  # 69.999 s < 60 s + 10 s
    with pytest.raises(ValueError, match=r"69999 samples .*60 s \+ 10 s"):
        m.grms(a, DT)
    with pytest.raises(ValueError, match="shorter than settle"):
        m.max_grms(a, DT)
    assert m.grms(np.ones(70_000), DT).shape == (1,)     # exactly settle + one window is enough
    with pytest.raises(ValueError, match="dt"):
        m.grms(a, 0.0)
    with pytest.raises(ValueError, match="window"):
        m.grms(a, DT, window=-1.0)
    with pytest.raises(ValueError, match="settle"):
        m.grms(a, DT, settle=-1.0)
    with pytest.raises(ValueError, match="1-D"):
        m.max_grms(np.ones((80_000, 2)), DT)


# --------------------------------------------------------------------------
# ESD


def _two_tones():
    """20 s at 100 Hz (bin 0.05 Hz): 2 mm at 3.13 Hz, 1 mm at 7.37 Hz (both
    between bins), on a 10 mm offset that the ESD must remove."""
    dt = 0.01
    t = np.arange(2000) * dt
    y = 0.010 + 0.002 * np.sin(2 * math.pi * 3.13 * t) + 0.001 * np.sin(2 * math.pi * 7.37 * t + 1.0)
    return y, dt


def test_esd_peak_at_stronger_tone():
    """The dominant frequency of a sum of two tones is the stronger tone's to
    within one frequency bin (1/T = 0.05 Hz), despite a mean offset that
    would otherwise dominate at 0 Hz; with fmin above it, the weaker tone's."""
    y, dt = _two_tones()
    f, e = m.esd(y, dt)
    bin_width = 1.0 / (y.size * dt)
    assert f[1] == pytest.approx(bin_width)
    assert abs(m.dominant_frequency(y, dt) - 3.13) <= bin_width
    assert abs(m.dominant_frequency(y, dt, fmin=5.0) - 7.37) <= bin_width
    assert e[0] < 1e-3 * e.max()


def test_esd_units_parseval():
    """The ESD is in m²·s/Hz: its integral over frequency is the energy
    ∫(y − ȳ)² dt of the record (m²·s). With the Hann window the equality
    holds up to the window's unevenness over a finite number of periods
    (here ~1e-3); tolerance 1 %."""
    y, dt = _two_tones()
    f, e = m.esd(y, dt)
    energy = np.sum((y - y.mean()) ** 2) * dt
    assert np.sum(e) * (f[1] - f[0]) == pytest.approx(energy, rel=1e-2)


def test_esd_errors():
    """NaN samples, a one-sample signal and fmin beyond Nyquist are refused."""
    with pytest.raises(ValueError, match="NaN"):
        m.esd([0.0, np.nan, 1.0], 0.01)
    with pytest.raises(ValueError, match="at least 2"):
        m.esd([1.0], 0.01)
    with pytest.raises(ValueError, match="Nyquist"):
        m.dominant_frequency(np.sin(np.arange(100.0)), 0.01, fmin=80.0)


# --------------------------------------------------------------------------
# whirl classification on synthetic orbits (collar in the 0.2413 m hole, 100 rpm)


def _orbit(theta: np.ndarray, d: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x, y of a polar orbit and its v_t from finite-difference velocities."""
    x, y = d * np.cos(theta), d * np.sin(theta)
    return x, y, m.revolution_speed(x, y, np.gradient(x, DT), np.gradient(y, DT))


def _classify(x, y, vt, slip, rpm=RPM, **kw) -> m.WhirlState:
    n = x.size
    return m.classify_whirl(x, y, vt, np.broadcast_to(slip, (n,)), np.full(n, rpm), R_C, DT,
                            contact_radius=R_O, **kw)


T = np.arange(int(T_WINDOW / DT)) * DT
ON_WALL = 1.0003 * R_C      # penalty contact compresses a little: R slightly above 1
SURFACE = R_O * OMEGA       # surface speed r_o Ω, m/s


def test_free_vibration_is_no_contact():
    """A small Lissajous orbit inside the clearance (R ≤ 0.36) never reaches
    R ≥ 0.98: "no contact". The slip of the point facing the wall is then
    the surface speed, which must not matter."""
    x = 0.3 * R_C * np.sin(2 * math.pi * 3.0 * T)
    y = 0.2 * R_C * np.cos(2 * math.pi * 5.0 * T)
    vt = m.revolution_speed(x, y, np.gradient(x, DT), np.gradient(y, DT))
    state = _classify(x, y, vt, SURFACE)
    assert state.mode == "no contact" and state.contact_share == 0.0
    assert np.isnan(state.slip_ratio)


def test_forward_synchronous_whirl():
    """On the wall, revolving clockwise with the spin at the spin rate; the
    contact point slides at (r_c + r_o)Ω. Revolution rate −f_rot to 1e-6
    (a least-squares slope of an exact line)."""
    x, y, vt = _orbit(-OMEGA * T, ON_WALL)
    state = _classify(x, y, vt, (R_C + R_O) * OMEGA)
    assert state.mode == "forward whirl"
    assert state.contact_share == 1.0
    assert state.revolution_hz == pytest.approx(-F_ROT, rel=1e-6)
    assert state.vt_mean < 0 and state.backward_share == 0.0


def test_backward_rolling_whirl():
    """Pure rolling: counter-clockwise at f_rot r_o/(r_w − r_o) with (almost)
    no slip (1 % of r_o Ω of noise): "backward whirl (rolling)", and the
    reported rolling frequency is the formula's to 1e-12."""
    x, y, vt = _orbit(2 * math.pi * F_BW * T, ON_WALL)
    slip = 0.01 * SURFACE * np.abs(np.random.default_rng(1).standard_normal(T.size))
    state = _classify(x, y, vt, slip)
    assert state.mode == "backward whirl (rolling)"
    assert state.rolling_hz == pytest.approx(ds.formulas.backward_whirl_frequency(RPM, 2 * R_O, 2 * (R_O + R_C)),
                                             rel=1e-12)
    assert state.revolution_hz == pytest.approx(state.rolling_hz, rel=1e-6)
    assert state.slip_ratio < 0.02 and state.vt_mean > 0 and state.backward_share == 1.0


def test_backward_sliding_whirl():
    """Backward at half the rolling frequency: the contact point slips at
    r_o Ω − r_c ω_rev = r_o Ω/2, slip ratio 0.5 ≥ 0.1: "backward whirl
    (sliding)"."""
    x, y, vt = _orbit(2 * math.pi * 0.5 * F_BW * T, ON_WALL)
    state = _classify(x, y, vt, SURFACE - R_C * 2 * math.pi * 0.5 * F_BW)
    assert state.mode == "backward whirl (sliding)"
    assert state.slip_ratio == pytest.approx(0.5, rel=1e-9)


def test_quasi_static_buckled_contact():
    """Sustained contact at one side of the hole drifting at 1 % of the spin
    rate (below the 5 % threshold), the section turning in place (slip =
    r_o Ω): "helical buckling", for a drift either way, and with 0.1 mm of
    lateral vibration added (the sweep criterion is not fooled by jitter;
    the drift rate is then recovered to 10 %, exactly without it)."""
    noise = np.random.default_rng(3).normal(0.0, 1e-4, (2, T.size))
    for sign in (1, -1):
        for jitter in (0.0, 1.0):
            x, y, _ = _orbit(0.7 + sign * 2 * math.pi * 0.01 * F_ROT * T, ON_WALL)
            x, y = x + jitter * noise[0], y + jitter * noise[1]
            vt = m.revolution_speed(x, y, np.gradient(x, DT), np.gradient(y, DT))
            state = _classify(x, y, vt, SURFACE)
            assert state.mode == "helical buckling", state
            assert state.slip_ratio == pytest.approx(1.0)
            assert abs(state.revolution_hz) == pytest.approx(0.01 * F_ROT, rel=1e-6 if jitter == 0 else 0.1)


def test_direction_is_relative_to_the_spin():
    """Forward and backward are relative to the spin: with the string turned
    the other way (rpm < 0, counter-clockwise from above), a counter-clockwise
    synchronous orbit is forward whirl, a clockwise one at the rolling
    frequency is backward, and a slow drift is still buckling."""
    x, y, vt = _orbit(OMEGA * T, ON_WALL)
    assert _classify(x, y, vt, (R_C + R_O) * OMEGA, rpm=-RPM).mode == "forward whirl"
    x, y, vt = _orbit(-2 * math.pi * F_BW * T, ON_WALL)
    assert _classify(x, y, vt, 0.0, rpm=-RPM).mode == "backward whirl (rolling)"
    x, y, vt = _orbit(0.7 + 2 * math.pi * 0.01 * F_ROT * T, ON_WALL)
    assert _classify(x, y, vt, SURFACE, rpm=-RPM).mode == "helical buckling"


def _competition(phase: float, offset: float):
    """On the wall throughout: buckled (1 % drift) and rolling backward whirl
    alternating every ``phase`` s, shifted by ``offset`` s."""
    whirling = (np.floor((T + offset) / phase) % 2) == 1
    rate = np.where(whirling, F_BW, 0.01 * F_ROT)                        # rev/s
    theta = 2 * math.pi * np.concatenate([[0.0], np.cumsum(rate[:-1]) * DT])
    x, y, vt = _orbit(theta, ON_WALL)
    slip = np.where(whirling, 0.0, SURFACE)
    return x, y, vt, slip


def test_buckling_whirl_competition():
    """Buckled contact and rolling whirl alternating: "buckling–whirl
    competition". Phases of 1 s aligned with the four 1 s sub-windows, and
    phases of 2 s shifted by 0.3 s, where a sub-window holding both phases
    counts as whirling and the one inside a buckled phase as buckled. (A
    phase of at least two sub-windows always holds a whole sub-window;
    shorter, misaligned phases are below the sub-window resolution.)"""
    for phase, offset in ((1.0, 0.0), (2.0, 0.3)):
        state = _classify(*_competition(phase, offset))
        assert state.mode == "buckling–whirl competition", (phase, offset, state)
        assert "buckled" in state.subwindows and "backward" in state.subwindows


def test_random_impacts_are_irregular():
    """Random impacts: the centroid dwells 15 ms on the wall at a random
    angle, then crosses the hole on a chord to the next random wall point
    in 40 ms. Contact about a third of the time — more than the 5 % of
    "no contact", less than the 80 % of sustained contact: "irregular"."""
    rng = np.random.default_rng(7)
    xs, ys = [], []
    angle = rng.uniform(0, 2 * math.pi)
    while sum(len(p) for p in xs) < T.size:
        dwell = np.full(15, angle)
        xs.append(ON_WALL * np.cos(dwell))
        ys.append(ON_WALL * np.sin(dwell))
        nxt = rng.uniform(0, 2 * math.pi)
        s = np.linspace(0, 1, 41)[1:-1]
        xs.append(ON_WALL * ((1 - s) * np.cos(angle) + s * np.cos(nxt)))
        ys.append(ON_WALL * ((1 - s) * np.sin(angle) + s * np.sin(nxt)))
        angle = nxt
    x, y = np.concatenate(xs)[: T.size], np.concatenate(ys)[: T.size]
    vt = m.revolution_speed(x, y, np.gradient(x, DT), np.gradient(y, DT))
    state = _classify(x, y, vt, SURFACE)
    assert 0.05 < state.contact_share < 0.8
    assert state.mode == "irregular"


def test_direction_changes_are_irregular():
    """Sustained contact whose revolution changes direction, without buckled
    phases: back and forth by ±2 rad at 0.5 Hz (net revolution ≈ 0, sweep
    large), and 2 s forward then 2 s backward (the sub-windows disagree):
    both "irregular"."""
    x, y, vt = _orbit(2.0 * np.sin(2 * math.pi * 0.5 * T), ON_WALL)
    assert _classify(x, y, vt, SURFACE).mode == "irregular"
    rate = np.where(T < 2.0, -F_ROT, F_BW)
    theta = 2 * math.pi * np.concatenate([[0.0], np.cumsum(rate[:-1]) * DT])
    x, y, vt = _orbit(theta, ON_WALL)
    state = _classify(x, y, vt, np.where(T < 2.0, (R_C + R_O) * OMEGA, 0.0))
    assert state.subwindows == ("forward", "forward", "backward", "backward")
    assert state.mode == "irregular"


def test_whirl_state_is_frozen_and_modes_are_the_seven():
    """WhirlState is immutable, and the seven mode names are the documented ones."""
    x, y, vt = _orbit(2 * math.pi * F_BW * T, ON_WALL)
    state = _classify(x, y, vt, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.mode = "x"  # type: ignore[misc]
    assert set(m.MODES) == {"no contact", "forward whirl", "backward whirl (rolling)",
                            "backward whirl (sliding)", "irregular", "helical buckling",
                            "buckling–whirl competition"}


def test_classify_whirl_errors():
    """Mismatched lengths, a non-positive contact radius and too few samples are refused."""
    x, y, vt = _orbit(2 * math.pi * F_BW * T, ON_WALL)
    with pytest.raises(ValueError, match="same length"):
        m.classify_whirl(x, y[:-1], vt, np.zeros_like(x), np.full(x.size, RPM), R_C, DT, contact_radius=R_O)
    with pytest.raises(ValueError, match="contact_radius"):
        m.classify_whirl(x, y, vt, np.zeros_like(x), np.full(x.size, RPM), R_C, DT, contact_radius=0.0)
    with pytest.raises(ValueError, match="sub-windows"):
        m.classify_whirl(x[:5], y[:5], vt[:5], np.zeros(5), np.full(5, RPM), R_C, DT, contact_radius=R_O)


# --------------------------------------------------------------------------
# on a real result file


def test_bha_grms_on_short_result(short_result):
    """bha_grms runs on a real result (0.3 s, probes 3 m and 10 m above the
    bit, so settle 0 and 0.1 s windows: 3 windows) and returns finite GRMS;
    the overall maximum is the largest probe maximum and names its probe.
    The values equal max_grms of each probe series. A range holding no
    probe is refused, naming the range."""
    result = ds.open_result(short_result)
    out = m.bha_grms(result, settle=0.0, window=0.1)
    assert out.sizes == {"window": 3, "probe": 2}
    np.testing.assert_allclose(out["window_start"].values, [0.0, 0.1, 0.2], atol=1e-12)
    assert np.all(np.isfinite(out["grms"].values)) and np.all(out["grms"].values >= 0)
    assert float(out["overall_max_grms"]) == float(out["max_grms"].max())
    assert float(out["overall_max_probe"]) in (3.0, 10.0)
    for k, d in enumerate(out["probe"].values):
        assert out["max_grms"].values[k] == pytest.approx(
            m.max_grms(result["probe_ar"].sel(probe=d).values, 1e-3, window=0.1, settle=0.0), rel=1e-12)
    sensor = m.bha_grms(short_result, (5.0, 20.0), window=0.1, settle=0.0, variable="probe_ar_sensor")
    assert list(sensor["probe"].values) == [10.0]
    with pytest.raises(ValueError, match=r"depth_range = \(50, 60\) m"):
        m.bha_grms(result, (50.0, 60.0), window=0.1, settle=0.0)
    with pytest.raises(ValueError, match="shorter than settle"):
        m.bha_grms(result)                                       # 0.3 s < 60 s + 10 s


def test_recorded_vt_matches_orbit_and_sign(short_result):
    """The core's probe_vt (Eq. 31 from Eq. 32 velocities) agrees with
    revolution_speed of the finite-differenced probe orbit, sign included:
    within 5 % of the largest |v_t| (central differences at 1 kHz of a
    motion growing over the 0.3 s run)."""
    result = ds.open_result(short_result)
    x, y = result["probe_x"].values, result["probe_y"].values
    vt = m.revolution_speed(x, y, np.gradient(x, 1e-3, axis=0), np.gradient(y, 1e-3, axis=0))
    recorded = result["probe_vt"].values
    scale = np.max(np.abs(recorded), axis=0)
    assert np.all(scale > 0)
    assert np.all(np.abs(vt - recorded) <= 0.05 * scale)


def test_whirl_modes_on_short_result(short_result):
    """whirl_modes gives a mode per probe per window from a real result. In
    0.3 s the collar has not reached the wall (R ≪ 1): all "no contact". The
    probe geometry from the stored case and the one derived from d/R and
    the hole diameter agree (collar: r_o 0.0889 m, r_c 0.03175 m, to 1e-9)."""
    result = ds.open_result(short_result)
    modes = m.whirl_modes(result, window=0.1)
    assert modes["mode"].shape == (3, 2)
    assert set(modes["mode"].values.ravel()) == {"no contact"}
    np.testing.assert_allclose(modes["clearance"].values, R_C, rtol=1e-9)
    np.testing.assert_allclose(modes["contact_radius"].values, R_O, rtol=1e-9)
    derived = m.probe_geometry(result, hole_diameter=0.2413)
    np.testing.assert_allclose(derived["clearance"], R_C, rtol=1e-9)
    np.testing.assert_allclose(derived["contact_radius"], R_O, rtol=1e-9)
    again = m.whirl_modes(result, window=0.1, hole_diameter=0.2413, contact_r=0.9)
    assert set(again["mode"].values.ravel()) == {"no contact"}


def test_relative_contact_speed(short_result):
    """relative_contact_speed is the probe_slip series of that probe; an
    unknown probe is refused with the list of probes."""
    result = ds.open_result(short_result)
    np.testing.assert_array_equal(m.relative_contact_speed(result, 10.0).values,
                                  result["probe_slip"].sel(probe=10.0).values)
    with pytest.raises(ValueError, match="not a probe"):
        m.relative_contact_speed(result, 7.0)
