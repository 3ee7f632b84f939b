"""The model in a deviated hole (docs/model.md "Well paths"): the string
laid along the survey and settled on the walls, outputs in the hole's
frame, and the onset of sinusoidal buckling in an inclined hole
(Dawson & Paslay 1984)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import PIPE2, string_case

import drillstring as ds
from drillstring import formulas
from drillstring.input.case import Push, Section
from drillstring.input.well import Well

BIT = dict(od=0.2413, id=0.0, eccentricity_ratio=0.0)


def test_inclined_hole_run_reports_the_low_side():
    """The short preset string in a straight hole inclined 30° towards east,
    at rest: the probe in the collar reports R = 1 (on the wall, the penalty
    sinks it by w sin θ/k_p ≈ 7 µm, 2·10⁻⁴ of the clearance) on the low side.
    With the top tangent t = (½, 0, −√3/2) the transported axes are
    e1 = (√3/2, 0, ½) and e2 = Y, and the low side (−Z projected on the
    normal plane) is −e1: probe x = −r_c, y = 0. The settle is reported in
    the solver's stats and the run's static hook load is the along-hole
    buoyed weight minus WOB, Σ w ℓ cos 30° − W_b (frictionless settle, 10⁻³)."""
    case = ds.presets.short_string(rpm=0.0, wob_kN=20.0, well=Well(((0.0, 30.0, 90.0), (500.0, 30.0, 90.0))))
    solver = ds.Solver(case, threads=1)
    stats = solver.stats
    assert stats["settle_residual"] <= case.numerics.settle_residual and stats["settle_time"] > 0
    node = solver.node_properties()
    buoyed = node["rho_area"] * node["control_length"] * 9.81 * (1 - case.fluid.density / case.material.rho)
    expected = float(np.sum(buoyed)) * math.cos(math.radians(30.0)) - case.wob
    assert solver.hook_load() == pytest.approx(expected, rel=1e-3)
    result = ds.simulate(case, 0.05, probes=(50.0,), progress=False, threads=1)
    rc = (case.hole_diameter - 0.1778) / 2
    x, y, r = (float(result[k].values[-1, 0]) for k in ("probe_x", "probe_y", "probe_R"))
    assert r == pytest.approx(1.0, abs=1e-3)
    assert x == pytest.approx(-rc, rel=1e-3) and abs(y) < 1e-3 * rc
    assert result.attrs["static_hook_load"] == pytest.approx(expected, rel=1e-3)


def _horizontal_pipe(wob: float, length: float = 200.0) -> ds.Case:
    """``length`` m of drill pipe #2 (1 m elements) and the bit in a straight
    horizontal hole heading north, frictionless and at rest, pushed sideways
    (along e1 = east) by 20 N/m over 20 m at mid-length for 0.3 s. Bending
    damping 10× Table 1's so that the push's swing dies out in seconds: the
    onset of a static buckling instability does not depend on damping."""
    case = string_case([Section("pipe", length, element_length=1.0, eccentricity_ratio=0.0, **PIPE2),
                        Section("bit", 0.25, element_length=0.25, **BIT)],
                       wob_kN=wob / 1e3, friction=False, fluid_torque=False, eccentricity=False)
    material = dataclasses.replace(case.material, c_kappa_bending=10 * case.material.c_kappa_bending)
    mid = length / 2
    push = Push(t=0.0, force=20.0, duration=0.3, from_bit=mid - 10, to_bit=mid + 10, azimuth=0.0)
    return dataclasses.replace(case, material=material, disturbances=(push,),
                               well=Well(((0.0, 90.0, 0.0), (length + 10.0, 90.0, 0.0))))


def _angle_from_low_side(solver: ds.Solver) -> float:
    """Largest angle (deg) between a node's offset and the low side, over the
    nodes more than 20 m from either end. Horizontal hole heading north from
    the origin: the axis is the Y axis, e1 = east, e2 = up."""
    x = solver.state()["x"]
    angle = np.degrees(np.arctan2(x[:, 0], -x[:, 2]))
    return float(np.abs(angle[20:-20]).max())


def test_sinusoidal_buckling_starts_near_dawson_paslay():
    """Dawson & Paslay (1984): a string lying on the low side of a hole
    inclined at θ stays straight under compression F below
    F_cr = 2 √(EI w sin θ / r_c) and snakes sideways above it. Here θ = 90°,
    drill pipe #2 in the 0.2413 m hole: F_cr = 135.7 kN, buckle half-wave
    π √(2EI/F) ≈ 13 m, so 200 m hold ≈ 15 of them and end effects shift the
    onset by O((λ/L)²) ≈ 1 %. The string is settled at rest under the WOB
    (uniform compression: no axial weight in a horizontal hole), pushed
    sideways and let go: at 0.9 F_cr the swing dies out and it returns to
    the low side; at 1.1 F_cr it grows into a sinusoidal buckle (post-buckled
    angle ≈ 10–15°, against ≤ 5° for the decaying swing). The ±10 %
    bracket is what separates the two states by more than the residual
    swing after 6 s."""
    m = ds.case.Material()
    ei = formulas.bending_stiffness(PIPE2["od"], PIPE2["id"], m.youngs_modulus)
    w = formulas.buoyed_weight_per_length(PIPE2["od"], PIPE2["id"], 1300.0, m.rho, 9.81)
    rc = (0.2413 - PIPE2["od"]) / 2
    f_cr = 2 * math.sqrt(ei * w / rc)
    assert f_cr == pytest.approx(135.7e3, rel=1e-3)
    angles = {}
    for ratio in (0.9, 1.1):
        solver = ds.Solver(_horizontal_pipe(ratio * f_cr), threads=1)
        solver.advance(1.0)
        early = _angle_from_low_side(solver)
        solver.advance(6.0)
        angles[ratio] = (early, _angle_from_low_side(solver))
    (early_below, below), (early_above, above) = angles[0.9], angles[1.1]
    assert below < 5.0 and below < early_below, angles
    assert above > 10.0 and above > early_above, angles


def test_build_section_against_the_soft_string_model():
    """1000 m of drill pipe #2 (5 m elements) in a well vertical to 100 m,
    built at 3°/30 m to 30° at 400 m, then held; 10 kN WOB, no bit torque,
    fluid torque or eccentricity, where the soft-string model (Johancsik et
    al. 1984, `formulas.soft_string_torque_drag`) holds: the build is
    tension-dominated (T κ ≈ 300 N/m against w sin I ≤ 107 N/m), so the pipe
    lies on its high side throughout.

    - Static hook load (settled, frictionless): Σ w ℓ cos I − W_b, as the
      soft string's rotating hook load (no axial friction): 10⁻³.
    - Rotating at 60 rpm (3 s ramp, then 5 s ≈ 4 torsional periods
      averaged): the torque gradient in the build's interior (150–350 m) is
      μ r_o N/√(1 + μ²) + 2 C_K Ω κ² — the soft string's N, reduced by the
      climb up the wall (as in the straight inclined hole), plus the
      Kelvin–Voigt bending damping's dissipation when a bent pipe turns
      (κ_body rotates at Ω, so M = 2 C_K Ω κ ⊥ κ and κ × M is a torque
      2 C_K Ω κ² per length; soft-string models have no such term) — within
      2 %. The surface torque is that sum over the string within 4 %: the
      pipe leaves the high wall at the end of the build and crosses to the
      low side over a free span of ≈ 2√(2 r_c T/p) ≈ 20 m that the soft
      string counts as contact (≈ 2 % of the torque); the plain soft-string
      torque is within 4 % too."""
    survey = ((0.0, 0.0, 45.0), (100.0, 0.0, 45.0), (400.0, 30.0, 45.0), (1010.0, 30.0, 45.0))
    case = string_case([Section("pipe", 1000.0, element_length=5.0, eccentricity_ratio=0.0, **PIPE2),
                        Section("bit", 0.25, element_length=0.25, **BIT)],
                       rpm=60.0, wob_kN=10.0, bit_torque=0.0, fluid_torque=False, eccentricity=False, t_ramp=3.0)
    case = dataclasses.replace(case, well=Well(survey))
    soft = formulas.soft_string_torque_drag_of_case(case)
    solver = ds.Solver(case, threads=1)
    assert solver.hook_load() == pytest.approx(soft["tension"][0], rel=1e-3)

    kappa = math.radians(30.0) / 300.0
    c_k, omega, mu, r_o = case.material.c_kappa_bending, 2 * math.pi, case.contact.mu_d, PIPE2["od"] / 2
    climb = math.sqrt(1 + mu * mu)
    solver.configure_sampling([100.0], 100.0, 1.0)
    solver.advance(4.0)
    solver.take_samples()
    s = solver.s_nodes
    a, b = int(np.argmin(abs(s - 150.0))), int(np.argmin(abs(s - 350.0)))
    gradients, t = [], 4.0
    while t < 9.0 - 1e-9:
        t += 0.02
        solver.advance(t)
        m_z = solver.forces()["M"][:, 2]
        gradients.append((m_z[b] - m_z[a]) / (s[b] - s[a]))  # torque −M_z falls down the string
    torque = float(np.mean(solver.take_samples()["surface_torque"]))
    mid = 0.5 * (soft["md"][1:] + soft["md"][:-1])
    build = (mid > 150.0) & (mid < 350.0)
    local = mu * r_o * float(np.mean(soft["normal_force"][build])) / climb + 2 * c_k * omega * kappa**2
    assert float(np.mean(gradients)) == pytest.approx(local, rel=0.02)
    expected = soft["torque"][0] / climb + 2 * c_k * omega * kappa**2 * 300.0
    assert torque == pytest.approx(expected, rel=0.04)
    assert torque == pytest.approx(soft["torque"][0], rel=0.04)


def _inclined_short(rpm: float = 100.0) -> ds.Case:
    """The short preset string in a hole inclined 30° towards east, with a
    0.2 s ramp: it turns on the low wall within the first half second."""
    case = ds.presets.short_string(rpm=rpm, wob_kN=20.0, well=Well(((0.0, 30.0, 90.0), (500.0, 30.0, 90.0))))
    return dataclasses.replace(case, numerics=dataclasses.replace(case.numerics, t_ramp=0.2))


def test_deviated_run_is_thread_independent_and_resumes_bit_for_bit():
    """The settle and the run in a deviated hole are the same bit for bit
    with one and two threads (every node's foot point is its own), and a run
    continued from a checkpoint in a new solver — which settles again, to
    the same state, before it restores — ends exactly where the
    uninterrupted one does."""
    case = _inclined_short()
    one, two = ds.Solver(case, threads=1), ds.Solver(case, threads=2)
    for name, value in one.state().items():
        np.testing.assert_array_equal(value, two.state()[name], err_msg=name)
    one.advance(0.15)  # both land a step on 0.15 s
    one.advance(0.3)
    two.advance(0.15)
    checkpoint = two.checkpoint()
    resumed = ds.Solver(case, threads=2)
    resumed.restore(checkpoint)
    resumed.advance(0.3)
    for name, value in one.state().items():
        np.testing.assert_array_equal(value, resumed.state()[name], err_msg=name)


def test_report_of_a_deviated_run_shows_the_well_and_the_wall(tmp_path):
    """The report of a run in a deviated well has the trajectory table and
    figure and says where the string lies on the wall: on the low side of
    the 30° hole all the time, the pipe (MD 0–300 m) from ≈ 20 m below the
    clamped top and the collar (300–400 m) up to ≈ 10 m above the pinned
    bit, as two stretches — the collar's larger OD holds the pipe off the
    wall just above the joint; its figures include the contact force along
    MD."""
    path = tmp_path / "inclined.nc"
    ds.simulate(_inclined_short(), 0.4, probes=(50.0,), snapshot_rate=50.0, path=path, progress=False,
                threads=1).close()
    along = ds.metrics.wall_contact_along(path)
    intervals = ds.metrics.contact_intervals(along)
    pipe = [iv for iv in intervals if iv[0] < 30.0 and iv[1] > 280.0]
    collar = [iv for iv in intervals if 300.0 <= iv[0] < 310.0 and iv[1] > 385.0]
    assert pipe and collar, intervals
    md = ds.report.make_report(path, tmp_path / "report").read_text(encoding="utf-8")
    assert "## Well path" in md and "## Where the string touches the wall" in md
    assert "could not be made" not in md
    for top, bottom, _ in (pipe[0], collar[0]):
        assert f"{top:.1f}–{bottom:.1f}" in md
    assert (tmp_path / "report" / "trajectory.png").exists()
    assert (tmp_path / "report" / "contact_along.png").exists()


def test_core_lays_the_string_on_the_minimum_curvature_axis():
    """The core's hole path (rust/model/hole.rs) and drillstring.well's
    Trajectory (checked against wellpathpy in test_well.py) are the same
    curve: the Table 2 string laid along the S well without the settle has
    every node on Trajectory.at(MD), MD the arc length along the laid string
    (each element's chord c lengthened to its arc c(1 + c²κ²/24): 1.4 µm per
    5 m element in the 0.9°/30 m bends, 0.3 mm over a bend), to 10⁻⁵ m (the
    correction misses ≈ 1 µm in the elements that straddle a station where
    the curvature jumps; a wrong arc formula would be off by millimetres to
    metres), and its attitude's d3 = the tangent there (10⁻⁶). Vertical
    sections keep e1, e2 = X, Y, so the top's d1 is X."""
    case = ds.presets.s_well()
    solver = ds.Solver(case, threads=1, settle=False)
    assert "settle_time" not in solver.stats
    state = solver.state()
    x = state["x"]
    trajectory = case.well.trajectory(case.length)
    chord = np.linalg.norm(np.diff(x, axis=0), axis=1)
    approx = np.concatenate([[0.0], np.cumsum(chord)])
    _, _, curvature = trajectory.at(0.5 * (approx[1:] + approx[:-1]))
    arc = chord * (1 + (chord * np.linalg.norm(curvature, axis=1)) ** 2 / 24)
    md = np.concatenate([[0.0], np.cumsum(arc)])
    pos, tangent, _ = trajectory.at(md)
    assert np.max(np.linalg.norm(x - pos, axis=1)) < 1e-5
    q = state["q"]
    w, a, b, c = q.T  # d3 = third column of Eq. 1's rotation
    d3 = np.stack([2 * (a * c + w * b), 2 * (b * c - w * a), w * w - a * a - b * b + c * c], axis=1)
    assert np.max(np.linalg.norm(d3 - tangent, axis=1)) < 1e-6
    w, a, b, c = q[0]
    assert np.allclose([w * w + a * a - b * b - c * c, 2 * (a * b + w * c), 2 * (a * c - w * b)], [1, 0, 0], atol=1e-12)


def test_backward_kick_in_a_deviated_hole():
    """A kick's whirl direction is taken about the local hole axis: a
    backward kick of 0.5 m/s (replacing the lateral velocity) at 0.3 s on the
    collar lying on the low side of the 30° hole gives the probe v_t = +0.5 m/s
    (Eq. 31 in the hole frame: > 0 is backward, counter-clockwise seen from
    up-hole) at the next sample, to 2 % (1 ms of motion under the wall's
    friction and the weight, ≈ μ g·1 ms ≈ 2 mm/s, and the rest of the
    string)."""
    from drillstring.input.case import Kick

    case = dataclasses.replace(_inclined_short(), disturbances=(
        Kick(t=0.3, from_bit=20.0, to_bit=80.0, direction="backward", speed=0.5, speed_unit="m/s", replace=True),))
    result = ds.simulate(case, 0.31, probes=(50.0,), probe_rate=1000.0, progress=False, threads=1)
    t = result["time_probe"].values
    after = int(np.flatnonzero(t > 0.3 + 1e-9)[0])
    assert float(result["probe_vt"].values[after, 0]) == pytest.approx(0.5, rel=0.02)


def test_stabilizer_and_casing_in_a_deviated_hole():
    """Hole intervals and stabilizers work along a deviated path: the short
    string in the 30° hole, cased at 0.25 m over its top 100 m, with a
    0.239 m stabilizer 30 m above the bit. Settled at rest, the pipe in the
    casing lies on the casing's low side (offset = the casing's clearance
    0.0615 m, to the penalty's µm), and the stabilizer carries the collar:
    its contact force per length exceeds the collar's w sin θ (it holds the
    collar's weight over the span beside it, the collar hanging clear of the
    wall next to it) — more than five times here."""
    from drillstring.input.case import Stabilizer

    case = ds.presets.short_string(rpm=0.0, wob_kN=20.0, stabilizers=(Stabilizer(30.0, 1.0, 0.239),),
                                   well=Well(((0.0, 30.0, 90.0), (500.0, 30.0, 90.0)), hole=((0.0, 100.0, 0.25),)))
    solver = ds.Solver(case, threads=1)
    solver.derivatives()
    s, force = solver.s_nodes, solver.diagnostics()["contact_force"]
    x = solver.state()["x"]
    axis, tangent, _ = case.well.trajectory(case.length).at(s)
    r = x - axis  # the nodes lie millimetres down-hole of their undeformed MD: keep the normal part
    offset = np.linalg.norm(r - np.sum(r * tangent, axis=1)[:, None] * tangent, axis=1)
    cased = (s > 30.0) & (s < 90.0)
    assert np.allclose(offset[cased], (0.25 - 0.127) / 2, atol=1e-4)
    stab = int(np.argmax(force))
    assert abs(case.length - s[stab] - 30.0) <= 0.5
    m = ds.case.Material()
    w_collar = formulas.buoyed_weight_per_length(0.1778, 0.0714, 1300.0, m.rho, 9.81)
    assert force[stab] > 5 * w_collar * 0.5
