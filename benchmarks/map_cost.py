"""What a map or a study with starts cost, start by start, from its folder.

Reads every cell's result files (``cells/`` or ``cells-screen/`` of an
``operating_map`` or a ``drillstring study --starts ... --settled`` folder)
without locking them, so it also reports on a run still going: per start
the simulated seconds after the fork, the accepted steps, the CPU time
(the files' ``cpu_time``: the figure on a machine shared with other jobs)
and why it stopped; then the totals, with each cell's spin-up counted once.
BENCHMARKS.md ("Operating maps") holds the figures.

    python benchmarks/map_cost.py s7-screen2
    python benchmarks/map_cost.py s7-screen2 --quiet     # totals only
"""

from __future__ import annotations

import argparse
import collections
from pathlib import Path

import h5py
import numpy as np


def _attrs(path: Path) -> dict | None:
    try:
        with h5py.File(path, "r", locking=False) as h:
            return {k: (v.decode() if isinstance(v, bytes) else (np.ravel(v)[0] if np.ndim(v) else v))
                    for k, v in h.attrs.items()}
    except (OSError, KeyError):
        return None  # being written or renamed this instant


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="a map's or a study's folder")
    parser.add_argument("--quiet", action="store_true", help="totals only")
    args = parser.parse_args()
    cells = sorted(p for sub in ("cells", "cells-screen") for p in (Path(args.folder) / sub).glob("*") if p.is_dir())
    if not cells:
        raise SystemExit(f"{args.folder}: no cells/ or cells-screen/ folder of cells")
    cpu = collections.Counter()
    simulated = collections.Counter()
    count = collections.Counter()
    stops = collections.Counter()
    for cell in cells:
        trunk = _attrs(cell / "trunk.nc")
        if trunk is not None:
            cpu["spin-ups"] += float(trunk.get("cpu_time", np.nan))
            simulated["spin-ups"] += float(trunk["simulated_time"])
            count["spin-ups"] += trunk.get("status") == "complete"
        for f in sorted(cell.glob("*.nc")):
            if f.name == "trunk.nc" or f.name.endswith(".fork.nc"):
                continue
            a = _attrs(f)
            if a is None:
                continue
            # A forked start's file carries its trunk's clock and steps.
            forked = "fork_time" in a and trunk is not None
            begin = float(a["fork_time"]) if forked else 0.0
            own_cpu = float(a.get("cpu_time", np.nan)) - (float(trunk.get("cpu_time", np.nan)) if forked else 0.0)
            own_steps = int(a.get("solver_accepted", 0)) - (int(trunk.get("solver_accepted", 0)) if forked else 0)
            own_t = float(a["simulated_time"]) - begin
            done = a.get("status") == "complete"
            key = "starts" if done else "starts under way"
            cpu[key] += own_cpu
            simulated[key] += own_t
            count[key] += 1
            reason = str(a.get("stop_reason", ""))
            if done:
                stops["settled" if reason.startswith("settled") else "cap" if reason.startswith("reached") else
                      reason[:30]] += 1
            if not args.quiet:
                print(f"{cell.name:28s} {f.stem:9s} {a.get('status', ''):11s} {own_t:6.1f} s simulated  "
                      f"{own_steps:7d} steps  CPU {own_cpu:7.0f} s  {reason[:48]}")
    print(f"\n{len(cells)} cells")
    for key in ("spin-ups", "starts", "starts under way"):
        if count[key] or simulated[key]:
            print(f"{key:17s} {count[key]:4d}  simulated {simulated[key]:8.1f} s  CPU {cpu[key]:9.0f} s")
    done_cpu = cpu["spin-ups"] + cpu["starts"]
    print(f"{'finished work':17s}       CPU {done_cpu:9.0f} s = {done_cpu / 7200:.2f} h on two cores if packed "
          f"perfectly; stops: {dict(stops)}")


if __name__ == "__main__":
    main()
