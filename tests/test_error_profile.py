"""What holds the IMEX step on the wall (docs/integrators.md, "Cost and its
limits"), read from ``Solver.error_profile``: the share of the accepted steps'
error estimate carried by each unknown and each station."""

from __future__ import annotations

from dataclasses import replace

import pytest

import drillstring as ds
from drillstring.input.case import Contact, Kick, Numerics, Section

COLLAR = Section("drill collar", 30.0, 0.1778, 0.0714, 0.013, 0.5)


def rolling_collar(law: str) -> ds.Solver:
    """30 m of collar at 100 rpm kicked into backward rolling at 1 s (as in
    tests/test_disturbances.py), advanced to 2.5 s: the whole collar rolls on
    the wall."""
    kick = Kick(t=1.0, from_bit=1.0, to_bit=29.0, direction="backward", speed=1.0, speed_unit="rolling")
    case = ds.Case(sections=(COLLAR, ds.presets.BIT), rpm=100.0, wob_kN=0.0, hole_diameter=0.2413,
                   contact=Contact(mu_d=0.2, friction_law=law), numerics=Numerics(t_ramp=0.5, threads=1),
                   disturbances=(kick,))
    solver = ds.Solver(case, threads=1)
    solver.advance(2.5)
    return solver


@pytest.mark.parametrize("law", ["rolling-check", "regularised"])
def test_the_wall_holds_the_step_through_the_unknowns_the_docs_name(law):
    """With the collar rolling on the wall, ≥ 90 % of the error estimate lies
    on the contacting stations (measured 97–99.6 %). Under the rolling check
    it is the axial strain and velocity and the bending rotation rates
    (≥ 80 %, measured 95 %): the static friction of Eq. 18 cancels the stiff
    axial elastic force (and, through the section's tilt, the bending
    moments) explicitly. Under the regularised law it is the lateral
    velocities (≥ 80 %, measured 92 %): the penalty spring √(k_p/ρS) on the
    explicit side. Shares sum to 1."""
    solver = rolling_collar(law)
    solver.track_error_profile()
    solver.advance(2.8)
    profile = solver.error_profile()
    by_field, by_node = profile["by_field"], profile["by_node"]
    assert len(by_field) == 19 and by_node.shape == (solver.n_nodes,)
    assert sum(by_field.values()) == pytest.approx(1.0, abs=1e-12)
    on_wall = solver.diagnostics()["contact_force"] > 0
    assert on_wall.sum() > 20
    assert by_node[on_wall].sum() >= 0.9
    if law == "rolling-check":
        axial = by_field["gamma_z"] + by_field["v_z"] + by_field["omega_x"] + by_field["omega_y"]
        assert axial >= 0.8, by_field
    else:
        assert by_field["v_x"] + by_field["v_y"] >= 0.8, by_field


def test_error_profile_needs_tracking_and_the_imex_stepper():
    """Without track_error_profile() there is nothing to report, and
    Dormand–Prince has no filtered error estimate to profile: both are
    ValueErrors that say what to do."""
    solver = ds.Solver(ds.presets.short_string(), threads=1)
    with pytest.raises(ValueError, match="track_error_profile"):
        solver.error_profile()
    case = ds.presets.short_string()
    explicit = ds.Solver(replace(case, numerics=replace(case.numerics, integrator="dopri5")), threads=1)
    with pytest.raises(ValueError, match="dopri5"):
        explicit.track_error_profile()


def test_held_friction_branches_stay_held_and_change_nothing_where_decided():
    """Solver.hold_friction (integrator experiments; numerics.hold_friction
    over each step): holding the branches and force directions the law took
    at a state leaves that state's derivatives to round-off (same branch,
    same force); at a state where every contact point slides
    at 0.5 m/s along the axis (≫ v_s, so the free law of model.md §3 makes every contact
    kinetic) the held rolling nodes keep the static state of Eq. 18; released,
    the law decides again."""
    import numpy as np

    solver = rolling_collar("rolling-check")
    free = solver.derivatives()
    before = solver.diagnostics()["friction_state"]
    rolling = before == 2
    assert rolling.sum() > 5
    solver.hold_friction()
    held = solver.derivatives()
    for k in free:
        # The held direction is the free force's, rotated to inertial axes and
        # back and re-normalised: equal to a few ulps of the largest term.
        scale = np.abs(free[k]).max()
        np.testing.assert_allclose(held[k], free[k], rtol=0, atol=1e-12 * scale)
    state = solver.state()
    v = state["v"].copy()
    on_wall = before > 0
    v[on_wall, 2] += 0.5  # axial: tangent to the wall, so a slip of ≥ 0.5 m/s
    solver.set_state(v=v)
    assert np.array_equal(solver.diagnostics()["friction_state"], before)
    solver.hold_friction(False)
    after = solver.diagnostics()["friction_state"]
    assert np.all(after[on_wall] == 1), after[on_wall]
