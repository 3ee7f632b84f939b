"""IMEX against Dormand–Prince on the paper's string: accuracy and wall time.

Runs the Table 2 string at 100 rpm and 70 kN (5 s ramp) with both steppers —
Dormand–Prince at a tight rtol as the reference, IMEX at its default — with
probes 3–200 m above the bit at 1 kHz, and compares over a window after
spin-up, per probe: quantiles of the lateral deviation ratio R (Eq. 30) and of
the revolution speed v_t (Eq. 31), GRMS of a_r (Eq. 33) over 2 s windows, and
the dominant ESD frequency of the lateral displacement. Existing result files
are reused (a Dormand–Prince run of 15 s takes about an hour here), so the
reference can be made once:

    python benchmarks/compare_integrators.py --duration 15 --window 5 --dir /tmp/cmp

Figures belong in BENCHMARKS.md, never in tests.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import drillstring as ds
from drillstring import metrics

PROBES = (3.0, 10.0, 30.0, 60.0, 100.0, 150.0, 200.0)


def run(integrator: str, rtol: float, duration: float, path: Path) -> None:
    """Makes `path` unless it exists; prints wall time and counters."""
    if path.exists():
        return
    case = ds.presets.paper_bha(rpm=100.0, wob_kN=70.0)
    case = replace(case, numerics=replace(case.numerics, integrator=integrator, rtol=rtol))
    t0 = time.perf_counter()
    res = ds.simulate(case, duration, probes=PROBES, probe_rate=1000.0, snapshot_rate=10.0, path=path,
                      progress=False)
    a = res.attrs
    print(f"{integrator} rtol {rtol:g}: {duration:g} s in {time.perf_counter() - t0:.1f} s wall, "
          f"{a['solver_accepted']} steps, {a['solver_rejected']} rejected, {a['solver_rhs_evals']} RHS, "
          f"{a['solver_factorizations']} factorisations, {a['solver_solves']} solves", flush=True)


def compare(path_a: Path, path_b: Path, t0: float) -> None:
    """Table of the statistics of run a against reference b over [t0, end]."""
    a, b = ds.open_result(path_a), ds.open_result(path_b)
    t1 = min(float(a.time_probe[-1]), float(b.time_probe[-1]))
    a, b = a.sel(time_probe=slice(t0, t1)), b.sel(time_probe=slice(t0, t1))
    dt = float(a.time_probe[1] - a.time_probe[0])
    print(f"window {t0:g}–{t1:g} s; imex / dopri5 per probe (m above the bit)")
    print(f"{'probe':>5} {'R q50':>15} {'R q95':>15} {'v_t q5 m/s':>17} {'v_t q95 m/s':>17} "
          f"{'GRMS g':>15} {'ΔGRMS':>7} {'f_dom Hz':>13}")
    for p in a.probe.values:
        pa, pb = a.sel(probe=p), b.sel(probe=p)
        ra, rb = np.quantile(pa.probe_R, [0.5, 0.95]), np.quantile(pb.probe_R, [0.5, 0.95])
        va, vb = np.quantile(pa.probe_vt, [0.05, 0.95]), np.quantile(pb.probe_vt, [0.05, 0.95])
        ga = metrics.max_grms(pa.probe_ar.values, dt, window=2.0, settle=0.0)
        gb = metrics.max_grms(pb.probe_ar.values, dt, window=2.0, settle=0.0)
        fa = metrics.dominant_frequency(pa.probe_x.values, dt)
        fb = metrics.dominant_frequency(pb.probe_x.values, dt)
        print(f"{p:5.0f} {ra[0]:7.4f}/{rb[0]:7.4f} {ra[1]:7.4f}/{rb[1]:7.4f} {va[0]:8.4f}/{vb[0]:8.4f} "
              f"{va[1]:8.4f}/{vb[1]:8.4f} {ga:7.4f}/{gb:7.4f} {100 * (ga / gb - 1):+6.2f}% {fa:6.3f}/{fb:6.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=15.0, help="simulated time, s")
    parser.add_argument("--window", type=float, default=5.0, help="start of the compared window, s")
    parser.add_argument("--dir", type=Path, default=Path("compare-integrators"), help="result files")
    parser.add_argument("--rtol-imex", type=float, default=ds.case.Numerics().rtol)
    parser.add_argument("--rtol-ref", type=float, default=1e-7)
    args = parser.parse_args()
    args.dir.mkdir(parents=True, exist_ok=True)
    imex = args.dir / f"imex_{args.rtol_imex:g}.nc"
    ref = args.dir / f"dopri5_{args.rtol_ref:g}.nc"
    run("imex", args.rtol_imex, args.duration, imex)
    run("dopri5", args.rtol_ref, args.duration, ref)
    compare(imex, ref, args.window)


if __name__ == "__main__":
    main()
