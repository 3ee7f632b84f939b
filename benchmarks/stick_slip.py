"""Stick–slip of the paper's string: where it appears, what it costs.

Runs the Table 2 string with the velocity-weakening bit law from the quiet
start at the given operating points (rpm/WOB kN[/top-drive model]), one
thread each, and prints per run the wall time, the steps, the stick–slip
severity and stuck share of the bit after ``--settle`` s and the bit's
speed range. BENCHMARKS.md ("Stick–slip on the paper string") and
docs/stick-slip.md hold the figures and the command line:

    python benchmarks/stick_slip.py 40/50 40/150 60/50 60/110 100/50 100/150 \\
        40/50/soft-torque 100/150/soft-torque --out stick-slip

Runs are independent: start two such commands side by side on two cores.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import drillstring as ds
from drillstring.analysis import metrics


def run(rpm: float, wob_kN: float, drive: str, duration: float, settle: float, out: Path) -> dict:
    case = ds.presets.paper_bha(rpm=rpm, wob_kN=wob_kN)
    case = replace(case, bit=replace(case.bit, torque_law="velocity-weakening"),
                   top_drive=replace(case.top_drive, model=drive))
    started = time.perf_counter()
    result = ds.simulate(case, duration, threads=1, progress=False, path=out / f"{rpm:g}rpm-{wob_kN:g}kN-{drive}.nc")
    t, bit = result.time_probe.values, result.bit_rpm.values
    stick = metrics.stick_slip_severity(bit, float(t[1] - t[0]), settle=settle)
    late = t >= settle
    return {"rpm": rpm, "wob_kN": wob_kN, "top_drive": drive, "wall_s": round(time.perf_counter() - started, 1),
            "steps": int(result.attrs["solver_accepted"]), "severity": round(stick.severity, 3),
            "stuck_share": round(stick.stuck_share, 3), "bit_rpm_min": round(float(bit[late].min()), 1),
            "bit_rpm_max": round(float(bit[late].max()), 1),
            "steady_bit_torque_Nm": round(float(case.bit_torque_at()[0]))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("points", nargs="+", help="RPM/WOB_kN or RPM/WOB_kN/TOP_DRIVE_MODEL")
    parser.add_argument("--duration", type=float, default=60.0, help="simulated time per run, s (default 60)")
    parser.add_argument("--settle", type=float, default=20.0, help="start of the analysed interval, s (default 20)")
    parser.add_argument("--out", type=Path, required=True, help="folder for the result files")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for point in args.points:
        parts = point.split("/")
        row = run(float(parts[0]), float(parts[1]), parts[2] if len(parts) > 2 else "speed",
                  args.duration, args.settle, args.out)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
