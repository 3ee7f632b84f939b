"""How hard the wall pulls a whirling collar along the hole, and why.

A whirling collar's contact force f_n can hold the string on the wall with
at most H = μ Σ f_n ℓ (the "hold"); what it actually pulls along the hole is
the axial component of its friction, Σ f_z ℓ. This steps the core (the
friction vector is not in result files) through two of the tests' strings
with the hook load held and a cutting bit, kicked backward into rolling
whirl, and prints in 0.5 s windows:

- the wall's axial pull Σ f_z ℓ against the hold H (kN);
- the contact points' slip along the axis (mean: the string's feed, and
  RMS: with the to-and-fro slip of the whirling sections' tilt) and round
  the hole (|slip| weighted by f_n ℓ; ≈ 0 in rolling), mm/s;
- the share of contact samples in the rolling check's static branch.

Strings: ``collar`` — 30 m of Table 2 collar clamped and driven at its top,
the hook load applied there (the disturbance tests' collar), kicked at 1 s;
``pendulum`` — 200 m of drill pipe #2 over 100 m of collar (the stick–slip
tests' pendulum), kicked at 2 s. ``--v-s`` changes the rolling check's stick
threshold v_s (Table 1: 0.01 m/s). docs/whirl.md ("The wall's hold is a
bound, not a cause") holds the figures:

    python benchmarks/axial_friction.py collar --rpm 150 --wob 20
    python benchmarks/axial_friction.py pendulum --rpm 100 --wob 20 --v-s 2e-4
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

import drillstring as ds
from drillstring import Kick
from drillstring.input.case import Contact, Numerics, Physics, Section

COLLAR = Section("drill collar", 30.0, 0.1778, 0.0714, 0.013, 0.5)
PIPE = Section("drill pipe #2", 200.0, 0.1270, 0.109, 0.0, 5.0)
LONG_COLLAR = Section("drill collar", 100.0, 0.1778, 0.0714, 0.0, 2.0)


def string(name: str, rpm: float, wob_kN: float, v_s: float) -> tuple[ds.Case, float]:
    """The case and its kick time (s)."""
    bit = ds.Bit(torque_law="cutting", axial_control="hook-load")
    if name == "collar":
        kick = Kick(t=1.0, from_bit=1.0, to_bit=29.0, direction="backward", speed=1.0, speed_unit="rolling")
        case = ds.Case(sections=(COLLAR, ds.presets.BIT), rpm=rpm, wob_kN=wob_kN, hole_diameter=ds.presets.BIT.od,
                       contact=Contact(mu_d=0.2, v_s=v_s), numerics=Numerics(t_ramp=0.5, threads=1),
                       disturbances=(kick,), bit=bit)
        return case, 1.0
    kick = Kick(t=2.0, from_bit=0.5, to_bit=100.0, direction="backward", speed=1.0, speed_unit="rolling")
    case = ds.Case(sections=(PIPE, LONG_COLLAR, ds.presets.BIT), rpm=rpm, wob_kN=wob_kN, bit=bit,
                   physics=Physics(fluid_torque=False), disturbances=(kick,))
    return replace(case, contact=replace(case.contact, v_s=v_s), numerics=replace(case.numerics, threads=1)), 2.0


def sample(solver: ds.Solver, r_o: np.ndarray, length: np.ndarray, mu: float) -> tuple[float, ...] | None:
    """(axial pull N, hold N, mean and mean-square axial slip, mean |slip round|, static share) now."""
    state, contact = solver.state(), solver.diagnostics()
    f_n = contact["contact_force"]
    on = (contact["friction_state"] > 0) & (f_n > 0)
    if not on.any():
        return None
    # Body to inertial components (the core's q is scalar-first, scipy's scalar-last).
    to_inertial = Rotation.from_quat(state["q"][on][:, [1, 2, 3, 0]])
    friction = to_inertial.apply(contact["friction_force"][on])
    x = state["x"][on]
    radial = np.zeros_like(x)
    radial[:, :2] = x[:, :2] / np.hypot(x[:, 0], x[:, 1])[:, None]
    # The contact point's velocity: the centre's plus the spin's at r_o towards the wall.
    point = to_inertial.apply(state["v"][on]) + np.cross(to_inertial.apply(state["omega"][on]), r_o[on, None] * radial)
    round_hole = np.einsum("ni,ni->n", point, np.cross([0.0, 0.0, 1.0], radial))
    weight = f_n[on] * length[on]
    return ((friction[:, 2] * length[on]).sum(), mu * weight.sum(), np.average(point[:, 2], weights=weight),
            np.average(point[:, 2] ** 2, weights=weight), np.average(np.abs(round_hole), weights=weight),
            float(np.mean(contact["friction_state"][on] == 2)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("string", choices=("collar", "pendulum"))
    parser.add_argument("--rpm", type=float, default=100.0, help="rotary speed, rpm")
    parser.add_argument("--wob", type=float, default=20.0, help="WOB the hook load holds at rest, kN")
    parser.add_argument("--v-s", type=float, default=0.01, help="stick threshold of the rolling check, m/s")
    parser.add_argument("--windows", type=int, default=6, help="0.5 s windows from 0.5 s after the kick")
    args = parser.parse_args()
    case, kick = string(args.string, args.rpm, args.wob, args.v_s)
    solver = ds.Solver(case)
    props = solver.node_properties()
    print(f"{args.string}, {args.rpm:g} rpm, hook load for {args.wob:g} kN, v_s = {args.v_s:g} m/s")
    print("| window s | axial pull kN | hold kN | axial slip mean, RMS mm/s | slip round the hole mm/s | static |")
    print("|---|---|---|---|---|---|")
    for a in kick + 0.5 + 0.5 * np.arange(args.windows):
        rows = []
        for t in np.arange(a, a + 0.5, 0.002):
            solver.advance(t)
            row = sample(solver, props["contact_radius"], props["control_length"], case.contact.mu_d)
            if row is not None:
                rows.append(row)
        if not rows:
            print(f"| {a:.1f}–{a + 0.5:.1f} | off the wall | | | | |")
            continue
        pull, hold, mean, square, round_hole, static = np.mean(rows, axis=0)
        print(f"| {a:.1f}–{a + 0.5:.1f} | {abs(pull) / 1e3:.1f} | {hold / 1e3:.1f} | {mean * 1e3:.1f}, "
              f"{np.sqrt(square) * 1e3:.1f} | {round_hole * 1e3:.1f} | {static:.0%} |")


if __name__ == "__main__":
    main()
