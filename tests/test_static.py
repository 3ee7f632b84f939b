"""Static equilibrium of the model.md §5 initial state on the paper's Table 2 string."""

import numpy as np

import drillstring as ds

G, RHO_S, RHO_M = 9.81, 7850.0, 1300.0


def buoyed_weight_per_length(od: float, id: float) -> float:
    """(1 − ρ_m/ρ_s) ρ_s g S, N/m (Eq. 21 with g)."""
    return (1 - RHO_M / RHO_S) * RHO_S * G * np.pi * (od**2 - id**2) / 4


def test_rhs_vanishes_at_rest():
    """model.md §5: with zero rotary speed the right-hand side of the initial
    state is zero to round-off. Round-off scale: axial forces ~3e6 N
    differenced over ~1 m and divided by ρS ≥ 20 kg/m gives ~3e-11 m/s²."""
    solver = ds.Solver(ds.presets.paper_bha(rpm=0.0, wob_kN=50.0))
    for name, d in solver.derivatives().items():
        assert np.abs(d).max() < 1e-10, name


def test_hook_load_and_neutral_point():
    """Hook load = buoyed weight − WOB (exact for the discrete balance, so
    1e-9 relative is round-off); the neutral point lies where the collar's
    buoyed weight below it equals the WOB (plus the bit's own weight),
    W_b/w_c above the bit, to within one 1 m collar element."""
    wob = 50e3
    solver = ds.Solver(ds.presets.paper_bha(rpm=0.0, wob_kN=wob / 1e3))
    w1 = buoyed_weight_per_length(0.1492, 0.127)
    w2 = buoyed_weight_per_length(0.1270, 0.109)
    wc = buoyed_weight_per_length(0.1778, 0.0714)
    wb = buoyed_weight_per_length(0.2413, 0.0)
    weight = 6800 * w1 + 2980 * w2 + 220 * wc + 0.25 * wb
    assert abs(solver.hook_load() - (weight - wob)) < 1e-9 * weight

    fz = solver.forces()["F"][:, 2]
    above_bit = solver.s_nodes[-1] - solver.s_elements
    neutral = above_bit[np.argmax(fz < 0)]
    expected = 0.25 + (wob - 0.25 * wb) / wc
    assert abs(neutral - expected) < 1.0, (neutral, expected)
    # Tension above, compression below the neutral point.
    assert np.all(fz[above_bit > expected + 1] > 0) and np.all(fz[above_bit < expected - 1] < 0)
