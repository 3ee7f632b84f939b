"""What a kicked BHA does, window by window: does the kick take or die, and why.

For each result file (a map cell's or a probe's kicked start), in windows of
``--window`` s from ``--from`` s on, over the BHA's nodes (the kick's span):

- the bit's speed (mean, min–max) and the WOB on the bit;
- how many of the BHA's nodes are on the wall (|R| > metrics.CONTACT_R, 0.98), their mean
  contact force f_n, their mean revolution speed v_t (Eq. 31, > 0 backward)
  against the rolling speed Ω r_o at each node's own spin (v_t/(Ω r_o) = 1 in
  pure rolling; the spin from the probe nearest ``--probe`` m, interpolated),
  and their mean slip |v_slip| (Eq. 14: zero in pure rolling);
- the orbit's power budget over those nodes: the most the wall's friction can
  feed the orbit, μ f_n |v_t|, against what the mud's lateral damping takes,
  c v_t², and the orbit's centripetal demand m_⊥ v_t²/r_c against f_n;
- the most axial force the wall's friction can hold the BHA with,
  μ Σ f_n ℓ (kN), against the WOB on the bit: a whirling collar that hardly
  slips round the wall can hang the string on it when the hook load is held.

docs/whirl.md ("Every driver on, over the grid") holds the figures:

    python benchmarks/kick_timeline.py CELL/backward.nc --from 21 --window 1
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np  # noqa: E402

import drillstring as ds  # noqa: E402
from drillstring import whirl  # noqa: E402


def timeline(path: str, start: float, window: float, probe: float) -> list[dict]:
    with ds.open_result(path) as r:
        case = r.drillstring.case
        props = ds.Solver(case).node_properties()  # the lateral mass and damping too, which GridFacts leaves out
        above = case.length - r.s.values
        bha = (above <= whirl.default_kick_span(case)[1]) & (props["clearance"] > 0)
        k = int(np.argmin(np.abs(r.probe.values - probe)))
        tp, t = r.time_probe.values, r.time.values
        spin = np.interp(t, tp, r.probe_rpm.values[:, k]) * np.pi / 30
        ro, rc = props["contact_radius"][bha], props["clearance"][bha]
        m, c = props["lateral_mass"][bha], props["lateral_damping"][bha]
        length = props["control_length"][bha]
        R, f_n = r.R.values[:, bha], r.contact_force.values[:, bha]
        vt, slip = r.vt.values[:, bha], r.slip.values[:, bha]
        bit, wob = r.bit_rpm.values, r.wob.values
        rows = []
        for a in np.arange(start, t[-1] - window + 1e-9, window):
            s = (t >= a) & (t < a + window)
            sp = (tp >= a) & (tp < a + window)
            wall = np.abs(R[s]) > ds.metrics.CONTACT_R
            roll = np.abs(spin[s])[:, None] * ro[None, :]

            def on_wall(x: np.ndarray, wall: np.ndarray = wall) -> float:
                return float(np.mean(x[wall])) if wall.any() else float("nan")

            def power(p: np.ndarray, wall: np.ndarray = wall) -> float:
                """Σ over the nodes on the wall of p·ℓ, averaged over the window's snapshots."""
                return float(np.mean(np.sum(np.where(wall, p * length[None, :], 0.0), axis=1)))

            rows.append({
                "t": float(a), "bit_rpm": float(bit[sp].mean()), "bit_min": float(bit[sp].min()),
                "bit_max": float(bit[sp].max()), "wob_kN": float(wob[sp].mean() / 1e3),
                "probe_rpm": float(np.mean(spin[s]) * 30 / np.pi),
                "on_wall": float(wall.sum(axis=1).mean()), "f_n": on_wall(f_n[s]),
                "vt_over_roll": on_wall(vt[s] / np.maximum(roll, 1e-9)), "slip": on_wall(np.abs(slip[s])),
                "centripetal": on_wall(m[None, :] * vt[s] ** 2 / rc[None, :]),
                "friction_feed_kW": power(case.contact.mu_d * f_n[s] * np.abs(vt[s])) / 1e3,
                "mud_loss_kW": power(c[None, :] * vt[s] ** 2) / 1e3,
                "hold_kN": power(case.contact.mu_d * f_n[s]) / 1e3,
            })
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+")
    parser.add_argument("--from", dest="start", type=float, default=0.0, help="first window's start, s")
    parser.add_argument("--window", type=float, default=1.0, help="window, s (default 1)")
    parser.add_argument("--probe", type=float, default=10.0, help="probe whose spin stands for the BHA's, m above the bit")
    args = parser.parse_args()
    for path in args.files:
        print(f"\n{path}")
        print("| t s | bit rpm (min–max) | WOB kN | BHA rpm | nodes on wall | f_n N/m | m v_t²/r_c N/m "
              "| v_t/(Ω r_o) | slip m/s | friction feed kW | mud loss kW | μ Σ f_n ℓ kN |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for w in timeline(path, args.start, args.window, args.probe):
            print(f"| {w['t']:.1f} | {w['bit_rpm']:.0f} ({w['bit_min']:.0f}–{w['bit_max']:.0f}) | {w['wob_kN']:.1f} "
                  f"| {w['probe_rpm']:.0f} | {w['on_wall']:.0f} | {w['f_n']:.0f} | {w['centripetal']:.0f} "
                  f"| {w['vt_over_roll']:.2f} | {w['slip']:.3f} | {w['friction_feed_kW']:.1f} "
                  f"| {w['mud_loss_kW']:.1f} | {w['hold_kN']:.0f} |")


if __name__ == "__main__":
    main()
