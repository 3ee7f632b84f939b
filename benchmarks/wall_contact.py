"""Cost and accuracy of sustained wall contact under other numerics.

Two windows of the paper's string (Table 2) in wall contact, as issue
"whirl on the wall at speed" asks:

- ``kicked``: 60 rpm, 110 kN, the BHA kicked into backward rolling at the
  default kick time (11.3 s); run from t = 0 to ``--until`` (30 s), analysed
  over [``--settle``, end] (20 s): the whole collar on the wall in
  pure-rolling backward whirl;
- ``--from RESULT.nc``: a copy of a result file (e.g. the default 100 rpm /
  70 kN run to 205 s, where the whole drill pipe lies on the wall) resumed to
  ``--until`` under the given numerics.

For each run: wall time, accepted steps, and the statistics the issue judges
by — GRMS per probe, dominant and revolution frequency, whirl class, slip
ratio and contact share (drillstring.whirl.analyse_start), nodes in contact —
plus the share of contacting nodes in the static (rolling) state of Eq. 18.

Usage:
    python benchmarks/wall_contact.py kicked OUT.nc [--set numerics.rtol=1e-7 ...]
    python benchmarks/wall_contact.py --from p205.nc OUT.nc --until 210 --settle 206 [--set ...]
    python benchmarks/wall_contact.py --report A.nc B.nc ... --settle 20
    python benchmarks/wall_contact.py --window 0.3 --from RESULT.nc [--threads 2] [--repeat 3]
        (cost only: T simulated seconds from the file's last checkpoint, nothing
        written, and which unknowns hold the step: Solver.error_profile)

Run one case per core (``--threads 1``, the default here) side by side.
Figures belong in BENCHMARKS.md, never in tests.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

import drillstring as ds  # noqa: E402
from drillstring import whirl  # noqa: E402
from drillstring.input.casefile import dumps_case, with_settings  # noqa: E402


def kicked_case(settings: list[str]) -> ds.Case:
    """The paper's string at 60 rpm / 110 kN kicked into backward rolling."""
    case = ds.presets.paper_bha(rpm=60.0, wob_kN=110.0)
    case = dict(whirl.start_cases(case))["backward"]
    return with_settings(case, settings) if settings else case


def report(paths: list[str], settle: float) -> None:
    for path in paths:
        r = xr.open_dataset(path)
        a = whirl.analyse_start(r, settle=settle, window=min(5.0, (float(r.time_probe[-1]) - settle) / 2))
        snap = r.sel(time=slice(settle, None))
        touching = snap.contact_force.values > 0
        state = snap.friction_state.values
        rolling = np.sum(state == 2) / max(np.sum(state > 0), 1)
        print(f"{path}: nodes in contact {touching.sum(axis=1).mean():.1f}, rolling share {rolling:.3f}; "
              f"{int(r.attrs['solver_accepted'])} steps in all, {float(r.attrs['wall_time']):.0f} s of wall in all")
        for k in range(r.sizes["probe"]):
            print(f"  probe {float(r.probe[k]):g} m: {a['mode'][k]}, GRMS {a['grms'][k]:.3f} g, "
                  f"dominant {a['dominant_frequency'][k]:.3f} Hz, revolution {a['revolution_frequency'][k]:.3f} Hz, "
                  f"slip ratio {a['slip_ratio'][k]:.3f}, contact share {a['contact_share'][k]:.3f}")


def window(source: str, duration: float, settings: list[str], threads: int, repeat: int = 1) -> None:
    """Wall time of `duration` simulated seconds from the last checkpoint of
    `source` (the stepper starts afresh there), nothing sampled or written:
    `repeat` timed runs (the least and the median wall time are printed: on
    a shared VM the least is the cost, the spread is the neighbours'), then
    one with the error profile tracked (which unknowns hold the step)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_solver import from_result

    case, start = from_result(source)
    case = with_settings(case, settings) if settings else case

    def run(track: bool) -> tuple[ds.Solver, float]:
        # The checkpoint replaces the state: a deviated well need not settle first.
        solver = ds.Solver(case, threads=threads, settle=False)
        start(solver)
        if track:
            solver.track_error_profile()
        w = time.perf_counter()
        solver.advance(solver.t + duration)
        return solver, time.perf_counter() - w

    walls = sorted(run(False)[1] for _ in range(repeat))
    solver, _ = run(True)
    wall, median = walls[0], walls[len(walls) // 2]
    profile = solver.error_profile()
    st = solver.stats
    t0 = solver.t - duration
    state = solver.diagnostics()["friction_state"]
    print(f"{source} from t = {t0:g} s, {duration:g} s on {threads} thread(s): {wall:.2f} s wall = "
          f"{wall / duration:.1f} s per simulated s (least of {repeat}; median {median / duration:.1f}); "
          f"{st['accepted']} steps (mean {duration / st['accepted']:.2e} s), "
          f"{st['rejected']} rejected; sliding/rolling nodes at the end {np.sum(state == 1)}/{np.sum(state == 2)}")
    if st.get("window_steps", 0) > 0:
        tried = st["window_steps"] + st["window_rejected"]
        stations = len(solver.diagnostics()["friction_state"])
        print(f"  multirate windows: {st['window_steps']} steps, {st['window_rejected']} rejected, "
              f"{st['window_station_steps'] / tried:.0f} stations a step on average "
              f"(= {st['window_station_steps'] / stations:.0f} steps of the whole string)")
    top = ", ".join(f"{k} {v:.2f}" for k, v in list(profile["by_field"].items())[:5])
    on_wall = float(profile["by_node"][solver.diagnostics()["contact_force"] > 0].sum())
    print(f"  what holds the step (shares of the error estimate): {top}; on nodes in contact at the end {on_wall:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", nargs="?", help="'kicked' (with OUT) or nothing with --from/--report")
    parser.add_argument("out", nargs="?", help="result file to write")
    parser.add_argument("--from", dest="source", help="resume a copy of this result file")
    parser.add_argument("--until", type=float, default=30.0, help="end of the run, s")
    parser.add_argument("--settle", type=float, default=20.0, help="start of the analysed interval, s")
    parser.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                        help="case-file key to change, e.g. numerics.rtol=1e-7 (repeatable)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--report", nargs="+", metavar="RESULT", help="only analyse these files")
    parser.add_argument("--window", type=float, metavar="T", help="with --from: time T s from its checkpoint")
    parser.add_argument("--repeat", type=int, default=1, help="with --window: timed runs (the least is reported)")
    args = parser.parse_args()
    if args.window is not None:
        window(args.source, args.window, args.settings, args.threads, args.repeat)
        return
    if args.report:
        report(args.report, args.settle)
        return
    if args.source:
        out = args.what if args.out is None else args.out
        shutil.copy(args.source, out)
        with h5py.File(out, "a") as f:
            text = f.attrs["case_toml"]
            case = ds.loads_case(text.decode() if isinstance(text, bytes) else text)
            f.attrs["case_toml"] = dumps_case(with_settings(case, args.settings) if args.settings else case)
        t0 = time.perf_counter()
        ds.resume(out, duration=args.until, progress=False, threads=args.threads)
    elif args.what == "kicked" and args.out:
        out = args.out
        case = kicked_case(args.settings)
        case = replace(case, run=replace(case.run, duration=args.until))
        t0 = time.perf_counter()
        ds.simulate(case, args.until, path=out, progress=False, threads=args.threads)
    else:
        parser.error("give 'kicked OUT.nc', or --from RESULT OUT.nc, or --report FILES")
    print(f"{out}: {' '.join(args.settings) or 'default numerics'}: {time.perf_counter() - t0:.1f} s wall")
    report([out], args.settle)


if __name__ == "__main__":
    main()
