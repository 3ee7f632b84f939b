"""The steppers on the model: Dormand–Prince against SciPy's RK45, the IMEX
stepper against Dormand–Prince, thread independence of both, selection by
case, and stopping cleanly on Ctrl-C."""

import os
import signal
import threading
from dataclasses import replace

import numpy as np
import pytest
from conftest import COLLAR, PIPE2, flat, string_case, unflat
from scipy.integrate import solve_ivp

import drillstring as ds
from drillstring.input.case import Section


def small_whirling_string():
    """20 m of collar in 2 m elements (203 unknowns), spun up over 50 ms with
    eccentricity, started with a lateral velocity: every term but contact."""
    case = string_case(
        [Section("collar", 20.0, element_length=2.0, eccentricity_ratio=0.013, **COLLAR)],
        rpm=100.0, wob_kN=5.0, bit_torque=500.0, t_ramp=0.05, rtol=1e-10, integrator="dopri5",
        atol_v=1e-12, atol_omega=1e-12, atol_q=1e-12, atol_x=1e-12, atol_kappa=1e-12, atol_gamma=1e-14,
    )
    solver = ds.Solver(case)
    st = solver.state()
    st["v"][1:-1, 0] = 0.05 * np.sin(np.linspace(0, np.pi, solver.n_nodes))[1:-1]
    solver.set_state(**st)
    return solver


def test_agrees_with_scipy_rk45():
    """Same initial-value problem, two independent Dormand–Prince codes:
    SciPy's RK45 driven through `derivatives()` and the Rust stepper, both at
    rtol 1e-10, over 20 ms of spin-up. They agree to 1e-7 of each field's
    scale — well above both global errors (~1e-9), far below any modelling
    effect (a wrong term would change the state at the 1e-2 level)."""
    solver = small_whirling_string()
    y0 = flat(solver.state())

    def fun(t, y):
        solver.set_state(t=t, **unflat(solver, y))
        return flat(solver.derivatives())

    ref = solve_ivp(fun, (0.0, 0.02), y0, method="RK45", rtol=1e-10, atol=1e-12)
    assert ref.success
    solver.set_state(t=0.0, **unflat(solver, y0))
    solver.advance(0.02)
    ours = solver.state()
    theirs = unflat(solver, ref.y[:, -1])
    for name in ours:
        scale = np.abs(theirs[name]).max() + 1e-12
        assert np.abs(ours[name] - theirs[name]).max() < 1e-7 * scale, name
    # Something happened: the string moved laterally and spun up.
    assert np.abs(ours["x"][:, 0]).max() > 1e-4 and ours["omega"][-1, 2] != 0.0


def run_threads(threads, integrator="imex", duration=0.01, rtol=1e-5):
    case = string_case(
        [Section("pipe", 1000.0, element_length=5.0, eccentricity_ratio=0.003, **PIPE2),
         Section("collar", 100.0, element_length=1.0, eccentricity_ratio=0.013, **COLLAR)],
        rpm=100.0, wob_kN=70.0, bit_torque=3000.0, t_ramp=0.0, integrator=integrator, rtol=rtol,
    )
    solver = ds.Solver(case, threads=threads)
    st = solver.state()
    st["x"][-60:-2, 0] = 0.034  # press part of the collar into the wall
    st["v"][-60:-2, 1] = 0.2
    solver.set_state(**st)
    solver.configure_sampling([3.0], probe_rate=2000.0, snapshot_rate=200.0)
    solver.advance(duration)
    return solver.state(), solver.stats, solver.take_samples()


@pytest.mark.parametrize("integrator", ["imex", "dopri5"])
def test_identical_results_with_one_and_two_threads(integrator):
    """Each node and element is computed from the state alone, in fixed chunks,
    reductions are summed in a fixed order and the IMEX block solves run
    chain by chain: the results (state, step counts and samples) are
    bit-identical for 1 and 2 threads, with either stepper. (Not the count
    of factorizations: a step given up at the end of the bindings' first
    50 ms and taken again — the same step, bit for bit — may have filled the
    factorization cache differently, so later steps find or make theirs.)"""
    s1, st1, p1 = run_threads(1, integrator)
    s2, st2, p2 = run_threads(2, integrator)
    assert {k: v for k, v in st1.items() if k != "factorizations"} == {
        k: v for k, v in st2.items() if k != "factorizations"}
    for k in s1:
        assert np.array_equal(s1[k], s2[k]), k
    for k in p1:
        assert np.array_equal(p1[k], p2[k], equal_nan=True), k
    assert (p1["friction_state"] > 0).any(), "the run must exercise contact"


def test_ctrl_c_stops_between_chunks_and_run_continues():
    """SIGINT during `advance` raises KeyboardInterrupt within a chunk (~0.1 s
    of wall time), leaving the solver at an accepted step from which the
    run continues."""
    solver = ds.Solver(ds.presets.short_string())
    # Python's own handler, even in a suite started in the background (which
    # inherits an ignored SIGINT).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            solver.advance(1000.0)
    finally:
        timer.join()
        signal.signal(signal.SIGINT, previous)
    t_stop = solver.t
    assert 0.0 < t_stop < 1000.0
    assert all(np.isfinite(v).all() for v in solver.state().values())
    solver.advance(t_stop + 1e-3)
    assert solver.t == pytest.approx(t_stop + 1e-3, abs=1e-15)


def test_imex_agrees_with_dormand_prince_through_contact():
    """The same 0.1 s of a collar pressed into the wall (impacts, sliding and
    rolling friction, bit torque) with both steppers at rtol 1e-7. The
    explicit run is stability-limited, hence accurate far beyond its
    tolerance; the IMEX run's global error at this tolerance, amplified by
    the contact switches, stays below 1e-3 of the 31.75 mm collar clearance
    (32 µm), while a wrong split (a term lost or counted twice) would move
    the collar by millimetres."""
    s_imex, st_imex, p_imex = run_threads(2, "imex", duration=0.1, rtol=1e-7)
    s_dp, st_dp, p_dp = run_threads(2, "dopri5", duration=0.1, rtol=1e-7)
    assert st_imex["integrator"] == "imex" and st_dp["integrator"] == "dopri5"
    assert st_imex["factorizations"] > 0 and st_dp["factorizations"] == 0
    # Through hard impacts at this tight tolerance the IMEX step is set by
    # accuracy (~2e-5 s), still above the explicit stability limit.
    assert st_imex["accepted"] * 2 < st_dp["accepted"], "IMEX must take larger steps"
    clearance = (0.2413 - 0.1778) / 2
    lateral = np.abs(s_imex["x"][:, :2] - s_dp["x"][:, :2]).max()
    assert lateral < 1e-3 * clearance, lateral
    assert (p_dp["friction_state"] > 0).any(), "the run must exercise contact"


def test_unknown_integrator_is_a_clear_error():
    """numerics.integrator accepts only the two stepper names (checked when
    the case is made)."""
    with pytest.raises(ValueError, match=r"numerics\.integrator = 'rk4' must be one of 'imex', 'dopri5'"):
        string_case([Section("collar", 20.0, element_length=2.0, eccentricity_ratio=0.0, **COLLAR)],
                    integrator="rk4")


@pytest.mark.parametrize("integrator", ["imex", "dopri5"])
def test_checkpoint_continues_bit_for_bit(integrator):
    """A run stopped at an arbitrary accepted step (a wall-clock deadline) and
    continued from its checkpoint in a new solver ends in the same state, bit
    for bit, as the uninterrupted run: step size, controller memory and the
    first-stage derivative are restored, and the IMEX factorisations are
    recomputed identically."""
    case = ds.presets.short_string()
    case = replace(case, numerics=replace(case.numerics, t_ramp=0.01, integrator=integrator))
    t_end = 0.4 if integrator == "imex" else 0.01
    whole = ds.Solver(case)
    whole.advance(t_end)
    first = ds.Solver(case)
    first.advance(t_end, wall_seconds=0.05)
    assert 0.0 < first.t <= t_end
    second = ds.Solver(case)
    second.restore(first.checkpoint())
    second.advance(t_end)
    for k, v in whole.state().items():
        assert np.array_equal(v, second.state()[k]), k
    for k in ("accepted", "rejected", "rhs_evals"):
        assert whole.stats[k] == second.stats[k], k
