"""The cutting bit law (issue 31): the rate-independent cutting and
wear-flat contact law of Detournay & Defourny (1992), with the WOB imposed
(the torque follows from it) or the hook load held (the WOB follows from the
rock's reaction and the string's axial dynamics; docs/model.md §4).

The string is the stick–slip tests' torsional pendulum: 200 m of drill pipe
#2 over 100 m of collar over the Table 2 bit, vertical, fluid torque and
eccentricity off.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import drillstring as ds
from drillstring import Kick
from drillstring.input.case import Section, SetPoint
from drillstring.input.presets import BIT, _case
from drillstring.running.results import ResultFile


def pendulum(rpm: float, wob_kN: float, axial_control: str = "wob", uniform: bool = False, **changes) -> ds.Case:
    pipe = Section("drill pipe #2", 200.0, 0.1270, 0.109, 0.0, 5.0)
    collar = Section("drill collar", 100.0, 0.1778, 0.0714, 0.0, 2.0)
    sections = [replace(collar, length=300.0)] if uniform else [pipe, collar]
    case = _case([*sections, BIT], None, rpm, wob_kN, {})
    return replace(case, bit=replace(case.bit, torque_law="cutting", axial_control=axial_control),
                   physics=replace(case.physics, fluid_torque=False), **changes)


def law(case: ds.Case, wob: float) -> tuple[float, float]:
    """The law written out: the flats carry W_f = min(W, a σ l), the cutters
    the rest; d = (W − W_f)/(a ζ ε), T = a (W − W_f)/(2ζ) + ½ μ γ a W_f.
    Returns (torque N·m, depth of cut m)."""
    b, a = case.bit, 0.5 * case.hole_diameter
    flats = min(wob, a * b.contact_strength * b.wear_flat_length)
    cut = wob - flats
    return (a * cut / (2 * b.cutting_ratio) + 0.5 * b.contact_friction * b.bit_constant * a * flats,
            cut / (a * b.cutting_ratio * b.cutting_energy))


def test_torque_follows_the_e_s_lines():
    """The core's torque is the law (to rounding) on both sides of the flats'
    threshold a σ l (8.7 kN here): pure friction below it, the E–S friction
    line E = (1 − μγζ) ε + μγ S above it, E = 2T/(a² d), S = W/(a d)."""
    case = pendulum(60.0, 20.0)
    b, a = case.bit, 0.5 * case.hole_diameter
    for wob_kN in (2.0, 8.0, 20.0, 70.0, 150.0):
        got = float(case.bit_torque_at(60.0, wob_kN)[0])
        torque, depth = law(case, wob_kN * 1e3)
        assert got == pytest.approx(torque * math.tanh(2 * math.pi / b.stick_speed), rel=1e-12)
        if depth > 0:
            s, e = wob_kN * 1e3 / (a * depth), 2 * got / (a * a * depth)
            mu_g = b.contact_friction * b.bit_constant
            assert e == pytest.approx((1 - mu_g * b.cutting_ratio) * b.cutting_energy + mu_g * s, rel=1e-12)


def drill(case: ds.Case, until: float, over: float) -> dict[str, float]:
    """Runs to ``until`` and on over ``over`` seconds; the means over that
    window of the rock's WOB, depth of cut, bit speed, surface torque, and the
    top's and the bit's axial speed from their displacement (m/s)."""
    solver = ds.Solver(case, threads=1)
    solver.configure_sampling([10.0], 500.0, 1.0)
    solver.advance(until)
    x0 = solver.state()["x"][[0, -1], 2].copy()
    solver.take_samples()
    solver.advance(until + over)
    x1 = solver.state()["x"][[0, -1], 2]
    samples = solver.take_samples()
    top, bit = (x0 - x1) / over  # Z is up in the vertical hole
    return {"wob": samples["wob"].mean(), "depth": samples["depth_of_cut"].mean(),
            "bit_rpm": samples["bit_rpm"].mean(), "surface_torque": samples["surface_torque"].mean(),
            "top_speed": top, "bit_speed": bit}


def test_hook_load_held_drills_at_the_law_rate_of_penetration():
    """With the hook load of the static balance held, steady drilling puts
    the set WOB back on the bit (on average the string's axial balance is the
    static one: 0.1 %), the depth of cut is the law's for it (0.5 %: the bit
    speed's ±5 % torsional ripple enters d through Ω, to second order), and
    the whole string moves down at the rate of penetration d·Ω/(2π) (1 %:
    the same ripple, over a 3 s window). With the WOB imposed instead the
    torque is the same and the string stays put (the hole bottom follows the
    bit by construction)."""
    held = drill(pendulum(60.0, 20.0, "hook-load"), 5.0, 3.0)
    torque, depth = law(held_case := pendulum(60.0, 20.0, "hook-load"), 20e3)
    assert held["wob"] == pytest.approx(20e3, rel=1e-3)
    assert held["depth"] == pytest.approx(depth, rel=5e-3)
    rop = depth * held["bit_rpm"] / 60.0
    assert held["bit_speed"] == pytest.approx(rop, rel=0.01)
    assert held["top_speed"] == pytest.approx(rop, rel=0.01)
    # The surface torque carries the bit's, whichever is imposed (pipe
    # damping and the ripple: 2 %).
    imposed = drill(pendulum(60.0, 20.0), 5.0, 3.0)
    assert imposed["wob"] == 20e3 and imposed["depth"] == pytest.approx(depth, rel=1e-12)
    assert abs(imposed["bit_speed"]) < 1e-4 * rop
    for run in (held, imposed):
        assert run["surface_torque"] == pytest.approx(torque, rel=0.02)
    assert held_case.bit.axial_control == "hook-load"


def test_below_the_contact_threshold_the_bit_rides_on_its_wear_flats():
    """With the hook load held and the set WOB (5 kN) below the flats'
    threshold a σ l (8.7 kN), the turning bit carries it on its wear flats
    alone: no depth of cut, no penetration (the string stays put, under
    10⁻⁶ m/s against 2.6 mm/s at 20 kN), the friction torque ½ μ γ a W
    (2 %: the pendulum's ripple, as above) at the surface."""
    run = drill(pendulum(60.0, 5.0, "hook-load"), 5.0, 3.0)
    case = pendulum(60.0, 5.0)
    torque, depth = law(case, 5e3)
    assert depth == 0.0 and run["depth"] == 0.0
    assert run["wob"] == pytest.approx(5e3, rel=1e-3)
    assert abs(run["bit_speed"]) < 1e-6 and abs(run["top_speed"]) < 1e-6
    b = case.bit
    assert torque == pytest.approx(0.5 * b.contact_friction * b.bit_constant * 0.5 * case.hole_diameter * 5e3)
    assert run["surface_torque"] == pytest.approx(torque, rel=0.02)


@pytest.mark.parametrize("fraction", [0.35, 0.65])
def test_bit_bounces_when_the_hook_load_steps_by_more_than_half_the_wob(fraction):
    """A standing bit (no rotation) under 300 m of collar (one impedance: a
    pipe-to-collar change would amplify the wave by 2Z_c/(Z_p + Z_c) = 1.7)
    on the rock with 40 kN, the hook load stepped up by ΔH at 50 ms: the
    tension wave doubles where it meets the rigid bottom (k_r ≫ the collar's
    impedance over the wave's rise), so the bottom's load falls to W − 2ΔH
    until the wave, back from the top (a held force: it returns inverted),
    arrives again 2L/c later. Below half the WOB the bit stays on bottom
    (the least WOB in that window is W − 2ΔH = 12 kN within 0.5 kN: the
    discretised wave's rise and the Kelvin–Voigt damping); above it the WOB
    would turn tensile — the bit leaves the bottom (penetration < 0, no
    force) and lands again when the wave has passed."""
    wob_kN = 40.0
    step = SetPoint(time=0.05, rpm=0.0, wob_kN=wob_kN * (1 - fraction), ramp=0.0)
    numerics = replace(pendulum(0.0, wob_kN).numerics, t_ramp=0.0)
    case = pendulum(0.0, wob_kN, "hook-load", uniform=True, schedule=(step,), numerics=numerics)
    r = ds.simulate(case, 0.45, probes=[1.0], probe_rate=5000.0, snapshot_rate=20.0, progress=False, threads=1)
    t, wob = r.time_probe.values, r.wob.values
    travel = case.length / math.sqrt(case.material.youngs_modulus / case.material.rho)
    assert np.allclose(wob[t < 0.05], wob_kN * 1e3, rtol=1e-9), "at rest on the rock"
    # The discrete wave's precursor (its fastest short waves) only: 0.1 %.
    assert np.allclose(wob[t < 0.05 + 0.9 * travel], wob_kN * 1e3, rtol=1e-3), "until the wave arrives"
    first = (t > 0.05 + travel) & (t < 0.05 + 2.9 * travel)
    if fraction < 0.5:
        assert wob[first].min() == pytest.approx((1 - 2 * fraction) * wob_kN * 1e3, abs=500.0)
    else:
        off = first & (wob == 0.0)
        assert off.sum() >= 0.5 * first.sum(), "off bottom for most of the window"
        assert wob[t > 0.3].max() > 0.9 * wob_kN * 1e3, "and lands again"


def test_a_rolling_collar_hangs_the_string_on_the_wall_as_far_as_its_friction_can_hold():
    """The hang-up of docs/whirl.md on the pendulum's 100 m collar, kicked
    backward at 2 s into rolling whirl at 100 rpm with the hook load held
    for 80 kN. The wall can hold the string along the hole with at most
    H = μ Σ |f_n| ℓ over the nodes on it, so the bit must carry at least
    W − H (the axial balance; the string's axial inertia averages out over
    0.5 s windows: measured, H exceeds W − WOB by 10–140 kN, and the bound
    is checked with 3 kN to spare for the inertia). And the whirl does hang the string: its contact
    force is its own centripetal force, so at full spin H reaches 100–210 kN
    and the bit drills off to under half its WOB (measured 12–30 kN), then
    lands again (over 0.8 W in a later window: 65 and 74 kN measured at
    5.5–6.5 s) when the spin and H fall — the cycle the paper's string runs over 10–20 s."""
    kick = Kick(t=2.0, from_bit=0.5, to_bit=100.0, direction="backward", speed=1.0, speed_unit="rolling")
    case = pendulum(100.0, 80.0, "hook-load")
    case = replace(case, disturbances=(kick,), numerics=replace(case.numerics, threads=1))
    run = ds.simulate(case, 6.5, probes=(10.0,), probe_rate=500.0, snapshot_rate=20.0, progress=False)
    length = run.drillstring.grid.control_length
    wall = np.abs(run.R.values) > ds.metrics.CONTACT_R
    hold = case.contact.mu_d * (np.where(wall, np.abs(run.contact_force.values), 0.0) * length).sum(axis=1)
    t, tp, wob, set_wob = run.time.values, run.time_probe.values, run.wob.values, 80e3
    rows = []
    for a in np.arange(2.5, 6.5 - 1e-9, 0.5):
        rows.append((hold[(t >= a) & (t < a + 0.5)].mean(), wob[(tp >= a) & (tp < a + 0.5)].mean()))
    held, carried = np.array(rows).T
    assert np.all(carried >= set_wob - held - 3e3), rows
    hung = np.flatnonzero((held > 1.2 * set_wob) & (carried < 0.5 * set_wob))
    assert hung.size, f"the whirl never took half the WOB off the bit: {rows}"
    assert np.any(carried[hung[0] + 1:] > 0.8 * set_wob), f"the bit never landed again: {rows}"


def test_hook_load_needs_the_cutting_law_and_names_the_key():
    with pytest.raises(ValueError, match=r"bit\.axial_control.*needs bit\.torque_law = \"cutting\""):
        case = pendulum(60.0, 20.0)
        replace(case, bit=replace(case.bit, torque_law="velocity-weakening", axial_control="hook-load"))


def test_report_gives_the_bit_its_wob_and_rate_of_penetration(tmp_path):
    """A cutting-law run's report says what the bit carried and cut: the
    WOB (the set one, held to 0.1 % with the hook load held on the steady
    pendulum), the share of time off bottom and the rate of penetration
    d·Ω/(2π) (the law's 9.4 m/h at 60 rpm and 20 kN over the half after the
    5 s ramp, within 1 %: the bit speed's ripple), and plots
    them; so does the run summary."""
    from drillstring.output.report import make_report

    path = tmp_path / "hook.nc"
    ds.simulate(pendulum(60.0, 20.0, "hook-load"), 10.0, path=path, probe_rate=200.0, snapshot_rate=5.0,
                progress=False, threads=1)
    make_report(path, tmp_path / "report")
    text = (tmp_path / "report" / "report.md").read_text()
    line = next(x for x in text.splitlines() if x.startswith("On the bit"))
    wob = float(line.split("WOB ")[1].split(" kN")[0])
    rop = float(line.split("rate of penetration ")[1].split(" m/h")[0])
    _, depth = law(pendulum(60.0, 20.0), 20e3)
    assert wob == pytest.approx(20.0, rel=1e-3) and "off bottom 0 %" in line
    assert rop == pytest.approx(depth * 60.0 / 60.0 * 3600.0, rel=0.01)
    assert (tmp_path / "report" / "bit_rock.png").stat().st_size > 0
    # The run summary says the same.
    from drillstring.output.summary import summarize

    with ds.open_result(path) as result:
        summary = summarize(result)
    assert summary["wob_kN"] == pytest.approx(wob, abs=0.01) and summary["off_bottom_share"] == 0.0
    assert summary["rop_m_per_h"] == pytest.approx(rop, abs=0.05)


# --- The delayed depth of cut (Richard, Germay & Detournay 2007) ---------------

def delayed(case: ds.Case, **bit) -> ds.Case:
    return replace(case, bit=replace(case.bit, depth_of_cut="delayed", **bit))


def test_delayed_cut_holds_a_standing_bit_where_it_was_laid():
    """At 0 rpm the bottom is laid at the depth per blade that balances the
    set WOB (the flats at rest carrying half their load a σ l/2:
    W = n a ζ ε d_n + a σ l/2), so nothing moves: over 1 s the WOB stays the
    set 40 kN (0.1 %: the flats' switch read at interpolated states) and the
    bit sinks less than a micrometre; the depth of cut reported is n d_n."""
    case = delayed(pendulum(0.0, 40.0, "hook-load"))
    solver = ds.Solver(case, threads=1)
    solver.configure_sampling([10.0], 500.0, 1.0)
    z0 = solver.state()["x"][-1, 2]
    solver.advance(1.0)
    s = solver.take_samples()
    b, a = case.bit, 0.5 * case.hole_diameter
    per_blade = (40e3 - 0.5 * a * b.contact_strength * b.wear_flat_length) / (b.blades * a * b.cutting_ratio
                                                                            * b.cutting_energy)
    assert np.allclose(s["wob"], 40e3, rtol=1e-3)
    assert np.allclose(s["depth_of_cut"], b.blades * per_blade, rtol=1e-3)
    assert abs(solver.state()["x"][-1, 2] - z0) < 1e-6


def test_the_delay_makes_steady_drilling_unstable():
    """The regenerative effect (Richard, Germay & Detournay 2007): a blade
    cuts what the blade before it left, so the depth of cut, and with it the
    torque, remembers the bit's axial and angular motion a sector earlier —
    at a given rate of penetration a faster bit cuts less and feels less
    torque, an effective velocity weakening born of the axial–torsional
    coupling. On the pendulum at 60 rpm / 20 kN with the hook load held the
    instantaneous law drills steadily (WOB within ±1 % over 6–9 s), while
    under the delayed law the same drilling is unstable: the WOB's swing
    grows from the start, near the pendulum's first axial mode on the
    blades (3.4 Hz against 3.76; docs/stick-slip.md),
    until the bit leaves the bottom (WOB 0 for at least a fifth of 6–9 s;
    measured 22, 79 and 84 % in its three seconds, and the same growth to
    bounce by 6–8 s at v_f = 10⁻³ to 10⁻⁵ m/s) — while the axial balance
    still holds on average (the mean WOB is the set one within 15 %: a
    bouncing bit's cycles do not average out over 3 s; measured 1.4 %)."""
    def window(case: ds.Case) -> np.ndarray:
        solver = ds.Solver(case, threads=1)
        solver.configure_sampling([10.0], 200.0, 1.0)
        solver.advance(6.0)
        solver.take_samples()
        solver.advance(9.0)
        return solver.take_samples()["wob"]

    steady = window(pendulum(60.0, 20.0, "hook-load"))
    assert np.allclose(steady, 20e3, rtol=0.01)
    bouncing = window(delayed(pendulum(60.0, 20.0, "hook-load")))
    assert np.mean(bouncing == 0.0) > 0.2
    assert bouncing.max() > 2 * 20e3
    assert bouncing.mean() == pytest.approx(20e3, rel=0.15)


def test_delayed_cut_resumes_bit_for_bit_from_its_result_file(tmp_path):
    """The bottom the blades left is part of the run's state: a checkpoint
    carries it (also through the result file's checkpoint slot), and a run
    restored from it goes on exactly as the uninterrupted one — on the
    pendulum whose WOB swing is growing (4–4.5 s), where every step reads it."""
    case = delayed(pendulum(60.0, 20.0, "hook-load"))
    path = tmp_path / "delayed.nc"
    ds.simulate(case, 4.0, path=path, probes=(10.0,), probe_rate=100.0, snapshot_rate=1.0, progress=False,
                threads=1).close()

    reference = ds.Solver(case, threads=1)
    reference.configure_sampling([10.0], 100.0, 1.0)
    reference.advance(4.0)
    with ResultFile(path, None, (), {}, mode="r") as f:
        stored = f.read_checkpoint()
    mine = reference.checkpoint()
    np.testing.assert_array_equal(stored["cut_profile"], mine["cut_profile"])
    np.testing.assert_array_equal(stored["y"], mine["y"])
    reference.advance(4.5)
    second = ds.Solver(case, threads=1)
    second.configure_sampling([10.0], 100.0, 1.0)
    second.restore(stored)
    second.advance(4.5)
    for name, value in reference.state().items():
        np.testing.assert_array_equal(second.state()[name], value, err_msg=name)


def test_delayed_cut_needs_the_hook_load_and_names_the_key():
    with pytest.raises(ValueError, match=r"bit\.depth_of_cut.*needs bit\.torque_law = \"cutting\" and "
                                         r"bit\.axial_control = \"hook-load\""):
        delayed(pendulum(60.0, 20.0))


def test_modes_refuse_the_delayed_cut_and_say_why():
    """The delayed law's memory lies outside the state vector, so the modal
    analysis (a Jacobian of the state) would freeze it: it refuses, naming the key."""
    with pytest.raises(ValueError, match=r"bit\.depth_of_cut = 'delayed'.*delay equation"):
        ds.modal.modes(delayed(pendulum(60.0, 20.0, "hook-load")), count=2)


def test_regenerative_roots_predict_how_steady_drilling_departs():
    """The delay equation's rightmost root (modal.regenerative_roots) against
    the simulation itself: started on the same steady drilling (the
    pendulum at 60 rpm / 20 kN, the string sinking at the rate of
    penetration on the helix of the cut that carries the WOB) with the bit's
    axial speed nudged by 10 µm/s, the run's WOB swing is fitted by one
    growing sinusoid over 1–2.75 s (the swing ±0.3 N to ±80 N: linear). The
    root is the rightmost of the two unstable ones up to 16 Hz (3.50 Hz at
    3.48 1/s; 7.36 Hz at 1.92; beyond the band 18.98 Hz at 0.43 and
    26.7 Hz at 2.1), which leave a few per cent in the fit; measured: frequency within 0.04 %,
    growth rate within 0.5 %. The tolerances, 0.5 % and 3 %, are those
    neighbours' share, not the method's (on the paper's string, fitted with
    four roots, 0.05 % and 0.1–4 %: docs/modal.md). The steady cut itself
    is the law's: d = (W − a σ l)/(n a ζ ε); the collocation's roots need
    no refinement that matters (measured 10⁻¹³–2·10⁻⁹ 1/s, ARPACK's
    convergence; asserted below 10⁻⁶ 1/s, nothing against rates of 0.1–10)."""
    from scipy.optimize import least_squares

    from drillstring.analysis.modal import reference_state

    case = delayed(pendulum(60.0, 20.0, "hook-load"))
    roots = ds.modal.regenerative_roots(case)
    top = roots.isel(root=0)
    b, a = case.bit, 0.5 * case.hole_diameter
    assert roots.attrs["blade_depth"] == pytest.approx(
        (20e3 - a * b.contact_strength * b.wear_flat_length) / (b.blades * a * b.cutting_ratio * b.cutting_energy),
        rel=1e-6)
    assert roots.attrs["delay"] == pytest.approx(0.25, rel=1e-12)  # 2π/(nΩ): a quarter turn at 1 rev/s
    assert float(top.growth_rate) > 1.0 and (roots.growth_rate.values[1:] < float(top.growth_rate)).all()
    assert (roots.frequency.values <= 16.0).all() and float(roots.refinement.max()) < 1e-6

    solver = reference_state(case, None, "spinning", 1, delay=True)
    t0 = solver.t
    assert np.abs(solver.derivatives()["v"][:, 2]).max() < 1e-6  # steady: nothing accelerates axially
    st = solver.state()
    st["v"][-1, 2] += 1e-5
    solver.set_state(**st)
    solver.configure_sampling([10.0], 500.0, 1.0)
    solver.advance(t0 + 2.75)
    samples = solver.take_samples()
    t, swing = samples["probe_time"] - t0, samples["wob"] - 20e3
    m = t >= 1.0
    t, swing = t[m], swing[m]

    def growing(p: np.ndarray) -> np.ndarray:
        c, s, rate, f = p
        return np.exp(rate * (t - t[-1])) * (c * np.cos(2 * np.pi * f * t) + s * np.sin(2 * np.pi * f * t))

    fit = least_squares(lambda p: growing(p) - swing, [10.0, 10.0, 3.0, float(top.frequency)]).x
    assert fit[3] == pytest.approx(float(top.frequency), rel=0.005)
    assert fit[2] == pytest.approx(float(top.growth_rate), rel=0.03)


def test_regenerative_roots_refuse_what_has_no_delay():
    with pytest.raises(ValueError, match=r"needs bit\.depth_of_cut = 'delayed', not 'instantaneous'"):
        ds.modal.regenerative_roots(pendulum(60.0, 20.0, "hook-load"))
    with pytest.raises(ValueError, match=r"rpm = 0.0 must be a positive rotary speed"):
        ds.modal.regenerative_roots(delayed(pendulum(60.0, 20.0, "hook-load")), rpm=0.0)
    with pytest.raises(ValueError, match=r"no steady drilling at operating.wob_kN = 5"):
        ds.modal.regenerative_roots(delayed(pendulum(60.0, 5.0, "hook-load")))


def test_modes_command_gives_the_regenerative_roots(tmp_path):
    """`drillstring modes CASE --regenerative`: the table of the rightmost
    roots, the pendulum's 3.50 Hz root growing at 3.48 1/s first (the test
    above checks it against a run), and its verdict."""
    import subprocess
    import sys

    path = tmp_path / "pendulum.toml"
    ds.save_case(delayed(pendulum(60.0, 20.0, "hook-load")), path)
    out = subprocess.run([sys.executable, "-m", "drillstring", "modes", str(path), "--regenerative", "--count", "3"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert "delay 0.25 s" in lines[0] and "0.6512 mm per blade" in lines[0]
    first = lines[2].split()
    assert float(first[1]) == pytest.approx(3.5031, abs=1e-3) and float(first[2]) == pytest.approx(3.478, abs=2e-3)
    assert lines[-1].startswith("steady drilling is unstable: 2 of")  # 3.50 and 7.36 Hz, up to 16 Hz


def test_the_cut_couples_the_paper_strings_first_axial_and_torsional_modes_into_flutter():
    """Why the WOB matters to the delayed law's stick–slip (docs/modal.md,
    "Regenerative roots"). With the cut's timing held (angle_feedback =
    False: d = U(t) − U(t − τ), the loop's gain n a ζ ε the same at any
    WOB) the paper string's first torsional and first axial modes (0.082
    and 0.118 Hz, near the quarter-wave c/(4L) of each) are the same at 50
    and 150 kN, to rounding, and both decay. The bit's angle in the cut
    (the model) couples them with a strength ∝ V/Ω, i.e. ∝ the WOB the
    cutters carry: at 50 kN they are pulled to 0.090 and 0.112 Hz, both
    still decaying; at 150 kN they are within 1.5 % (0.1018 and 0.1033 Hz),
    a flutter pair, one growing at 0.13 1/s, the other decaying at 0.16 —
    the coupled-mode instability of non-symmetric (circulatory) coupling.
    Tolerances: apart means > 15 % apart (measured 21 %), together < 2 %
    (1.5 %), the growth 0.1 1/s (measured 0.130)."""
    base = ds.presets.paper_bha()

    def pair(wob_kN: float, feedback: bool) -> tuple[np.ndarray, np.ndarray]:
        case = replace(base, wob_kN=wob_kN, rpm=60.0,
                       bit=replace(base.bit, torque_law="cutting", axial_control="hook-load", depth_of_cut="delayed"))
        r = ds.modal.regenerative_roots(case, band_hz=(0.05, 0.15), angle_feedback=feedback)
        order = np.argsort(r.frequency.values)
        assert r.sizes["root"] == 2
        return r.frequency.values[order], r.growth_rate.values[order]

    held_low, held_high = pair(50.0, False), pair(150.0, False)
    np.testing.assert_allclose(held_low[0], held_high[0], rtol=1e-9)
    np.testing.assert_allclose(held_low[1], held_high[1], rtol=1e-6)
    assert (held_low[1] < 0).all()
    f, g = pair(50.0, True)
    assert f[1] / f[0] > 1.15 and (g < 0).all()
    f, g = pair(150.0, True)
    assert f[1] / f[0] < 1.02 and g.max() > 0.1 and g.min() < 0


def test_regenerative_map_is_the_rightmost_root_at_each_speed(tmp_path):
    """modal.regenerative_map, the stability lobes: at each rotary speed the
    rightmost root of regenerative_roots (the same numbers: one computation
    behind both) and the delay 2π/(nΩ) — 0.25 s at 60 rpm, 0.1875 s at 80
    with four blades; on the pendulum steady drilling chatters at both
    (3.48 and 3.97 1/s); plots.regenerative_lobes draws one line a WOB."""
    case = delayed(pendulum(60.0, 20.0, "hook-load"))
    lobes = ds.modal.regenerative_map(case, [60.0, 80.0], wobs_kN=[20.0, 40.0])
    assert lobes.growth_rate.dims == ("wob_kN", "rpm")
    np.testing.assert_allclose(lobes.delay.values[0], [0.25, 0.1875], rtol=1e-12)
    single = ds.modal.regenerative_roots(case, rpm=80.0)
    assert float(lobes.growth_rate.sel(wob_kN=20.0, rpm=80.0)) == float(single.growth_rate[0])
    assert float(lobes.frequency.sel(wob_kN=20.0, rpm=80.0)) == float(single.frequency[0])
    assert (lobes.growth_rate.values > 1.0).all() and (lobes.unstable.values >= 1).all()
    fig = ds.plots.regenerative_lobes(lobes, path=tmp_path / "lobes.png")
    assert len(fig.axes[0].lines) == 2 + 1  # two WOBs and the zero line
    # Every bad value named at once, before any root is sought.
    with pytest.raises(ValueError, match=r"rpms\[1\] = 0.0 rpm must be a positive(.|\n)*"
                                         r"wobs_kN\[0\] = -5.0 kN must be a positive"):
        ds.modal.regenerative_map(case, [60.0, 0.0], wobs_kN=[-5.0, 40.0])
    with pytest.raises(ValueError, match=r"wobs_kN\[0\] = '70' kN must be a positive finite number"):
        ds.modal.regenerative_map(case, [60.0], wobs_kN=["70"])
