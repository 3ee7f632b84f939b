"""What the bit carried and cut in whirl probes of a cutting bit, as a table.

For each probe folder (``drillstring probe ... --starts quiet,backward
--out FOLDER``, a cutting bit: ``--set bit.torque_law=cutting``): from
``--from`` s on, each start's bit-speed range, mean WOB on the bit, share of
the time off bottom and rate of penetration d·Ω/(2π); over the probe's own
analysed interval from ``--settle`` s (the kick time plus a third of the
rest: 17.55 s for a kick at 11.33 s in a 30 s run), the stick–slip severity
and stuck share and, for the kicked start, the class of its last 5 s and
GRMS at the probe nearest ``--probe`` m above the bit (the probe table's,
``whirl.analyse_start``). docs/whirl.md ("With a cutting bit and the hook
load held") holds the figures:

    python benchmarks/bit_rock_grid.py cut-hl-40-50 cut-hl-100-70 ... --from 15 --settle 17.55
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np  # noqa: E402

import drillstring as ds  # noqa: E402
from drillstring import metrics, whirl  # noqa: E402


def start_row(path: str, start: float, settle: float, probe: float) -> dict:
    with ds.open_result(path) as r:
        t = r.time_probe.values
        late = t >= start
        bit, wob = r.bit_rpm.values[late], r.wob.values[late]
        slip = metrics.stick_slip_severity(r.bit_rpm.values[t >= settle], float(t[1] - t[0]))
        settled = whirl.analyse_start(r, settle=settle)
        k = int(np.argmin(np.abs(r.probe.values - probe)))
        return {"bit": (float(bit.min()), float(bit.max())), "severity": slip.severity, "stuck": slip.stuck_share,
                "wob_kN": float(wob.mean() / 1e3), "off_bottom": float(np.mean(wob <= 0.0)),
                "rop": float(np.mean(r.depth_of_cut.values[late] * bit) * 60.0),
                "ends_in": str(settled["final_mode"][k]), "grms": float(settled["grms"][k])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", help="probe folders holding quiet.nc and backward.nc")
    parser.add_argument("--from", dest="start", type=float, default=15.0, help="start of the WOB and ROP means, s")
    parser.add_argument("--settle", type=float, default=17.55, help="start of the probe's analysed interval, s")
    parser.add_argument("--probe", type=float, default=10.0, help="probe for class and GRMS, m above the bit")
    parser.add_argument("--only", default=None,
                        help="one file stem per folder instead of quiet and backward (e.g. trunk: a map "
                             "cell's spin-up up to the kick)")
    args = parser.parse_args()
    if args.only is not None:
        print(f"| folder | {args.only}: bit speed, severity, stuck | WOB, off bottom, ROP | ends in | GRMS g |")
        print("|---|---|---|---|---|")
        for folder in args.folders:
            q = start_row(os.path.join(folder, f"{args.only}.nc"), args.start, args.settle, args.probe)
            print(f"| {os.path.basename(folder.rstrip('/'))} | {q['bit'][0]:.0f}–{q['bit'][1]:.0f} rpm, "
                  f"{q['severity']:.2f}, {q['stuck']:.0%} | {q['wob_kN']:.1f} kN, {q['off_bottom']:.0%}, "
                  f"{q['rop']:.0f} m/h | {q['ends_in']} | {q['grms']:.2f} |")
        return
    print("| folder | quiet: bit speed, severity | quiet: WOB, ROP | kick: ends in | GRMS g "
          "| kick: bit speed, severity, stuck | kick: WOB, off bottom, ROP |")
    print("|---|---|---|---|---|---|---|")
    for folder in args.folders:
        q, k = (start_row(os.path.join(folder, f"{s}.nc"), args.start, args.settle, args.probe)
                for s in ("quiet", "backward"))
        print(f"| {os.path.basename(folder.rstrip('/'))} | {q['bit'][0]:.0f}–{q['bit'][1]:.0f} rpm, "
              f"{q['severity']:.2f} | {q['wob_kN']:.1f} kN, {q['rop']:.0f} m/h | {k['ends_in']} | {k['grms']:.2f} "
              f"| {k['bit'][0]:.0f}–{k['bit'][1]:.0f} rpm, {k['severity']:.2f}, {k['stuck']:.0%} "
              f"| {k['wob_kN']:.1f} kN, {k['off_bottom']:.0%}, {k['rop']:.0f} m/h |")


if __name__ == "__main__":
    main()
