"""What a stick phase does to a whirling collar: does the whirl outlast it?

For each kicked start (a map cell's ``backward.nc``), every stick phase of
the bit after ``--kick`` s (bit speed under 1 rpm for more than 0.5 s):

- its length, against the string's wind-up estimate: a stuck bit holds
  until the top drive has wound the string from the sliding torque to the
  static one, (μ_s − μ_d) W R_b / (k_t Ω) with k_t = 1/Σ L_i/(G J_i) the
  string's torsional stiffness and Ω the set speed
  (``formulas.stick_wind_up_time_of_case``; a spring's estimate: the
  10 km string is a wave guide of ≈ 3 s travel time, so only the trend in
  W/Ω is meant);
- the orbit rate ω_w of the collar at the probe nearest ``--probe`` m
  (rad/s, from the unwrapped angle of its centre over 0.25 s windows) when
  the stick starts, and how fast 1/ω_w grows while the collar stays on the
  wall: a collar that does not spin is pressed on the wall by its own
  centripetal force m r_c ω_w², so its friction brakes the orbit as
  m r_c ω̇_w = −μ m r_c ω_w², ω_w(t) = ω_0/(1 + μ ω_0 t), and d(1/ω_w)/dt is
  the wall's friction coefficient μ (0.2, Table 1) when nothing else acts;
- when the collar leaves the wall (first 0.25 s window under 99 % contact);
- whether it rolls again after the bit breaks free: the first window within
  6 s whose orbit is above 0.6 of the rolling rate Ω r_o/(r_w − r_o) at the
  probe's spin.

docs/whirl.md ("Each driver alone, over the grid") holds the figures:

    python benchmarks/stick_whirl.py vw/cells-screen/*/backward.nc --kick 22
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np  # noqa: E402

import drillstring as ds  # noqa: E402
from drillstring import formulas, metrics  # noqa: E402

STUCK_RPM = 1.0
WINDOW = 0.25


def stick_phases(path: str, kick: float, probe: float) -> list[dict]:
    with ds.open_result(path) as r:
        case = r.drillstring.case
        t = r.time_probe.values
        k = int(np.argmin(np.abs(r.probe.values - probe)))
        bit, spin = r.bit_rpm.values, r.probe_rpm.values[:, k]
        angle = np.unwrap(np.arctan2(r.probe_y.values[:, k], r.probe_x.values[:, k]))
        on_wall = r.probe_R.values[:, k] >= metrics.CONTACT_R
        r_o = float(r.node_contact_radius.values[r.probe_node.values[k]])
        clearance = float(r.node_clearance.values[r.probe_node.values[k]])
    dt = float(t[1] - t[0])
    w = int(round(WINDOW / dt))
    rolling_per_rpm = 2 * np.pi / 60 * r_o / clearance  # ω_w of pure rolling per rpm of spin, rad/s
    wind_up = formulas.stick_wind_up_time_of_case(case)
    stuck = ((bit < STUCK_RPM) & (t >= kick)).astype(int)
    edges = np.diff(np.r_[0, stuck, 0])
    rows = []
    for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
        if (b - a) * dt < 0.5:
            continue
        starts = np.arange(a, b - w, w)
        orbit = (angle[starts + w] - angle[starts]) / (w * dt)
        wall = np.array([on_wall[i:i + w].mean() for i in starts])
        braking = (wall > 0.99) & (orbit > 0.3)
        slope = float(np.polyfit(t[starts][braking], 1 / orbit[braking], 1)[0]) if braking.sum() >= 3 else np.nan
        leaves = float(t[starts][wall <= 0.99][0] - t[a]) if (wall <= 0.99).any() else np.nan
        rolls_again = np.nan
        for i in range(b, min(len(t) - w - 1, b + int(6 / dt)), w):
            mean_spin = float(spin[i:i + w].mean())
            if mean_spin > 10 and (angle[i + w] - angle[i]) / (w * dt) > 0.6 * rolling_per_rpm * mean_spin:
                rolls_again = float(t[i] - t[b])
                break
        rows.append({"start": float(t[a]), "length": (b - a) * dt, "wind_up": wind_up, "orbit": float(orbit[0]),
                     "slope": slope, "leaves": leaves, "rolls_again": rolls_again,
                     "to_end": b >= len(t) - 1})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+", help="kicked starts' result files")
    parser.add_argument("--kick", type=float, default=22.0, help="kick time, s: stick phases from here on")
    parser.add_argument("--probe", type=float, default=20.0, help="probe for the orbit, m above the bit")
    args = parser.parse_args()
    print("| start | stick from, length (wind-up estimate) | ω_w at stick | d(1/ω_w)/dt on the wall "
          "| leaves the wall after | rolls again after release |")
    print("|---|---|---|---|---|---|")
    for path in args.files:
        name = os.path.basename(os.path.dirname(os.path.abspath(path)))
        for row in stick_phases(path, args.kick, args.probe):
            rolls = ("run ends stuck" if row["to_end"] else
                     "no (6 s)" if np.isnan(row["rolls_again"]) else f"{row['rolls_again']:.1f} s")
            leaves = "stays on" if np.isnan(row["leaves"]) else f"{row['leaves']:.1f} s"
            print(f"| {name} | {row['start']:.1f} s, {row['length']:.1f} s ({row['wind_up']:.1f} s) "
                  f"| {row['orbit']:.2f} rad/s | {row['slope']:.2f} | {leaves} | {rolls} |")


if __name__ == "__main__":
    main()
