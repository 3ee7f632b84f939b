"""Steady drilling under the delayed depth of cut on the paper's string:
its rightmost regenerative roots over rpm × WOB, and, with ``--check RPM
WOB``, a run started on that steady drilling (the bit's axial speed nudged
by 10 µm/s) whose WOB swing is fitted by growing sinusoids at the roots
(docs/modal.md, "Regenerative roots"). One thread. docs/modal.md holds the
figures of

    python benchmarks/regenerative_roots.py
    python benchmarks/regenerative_roots.py --check 100 70
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np
from scipy.optimize import least_squares

import drillstring as ds
from drillstring.analysis.modal import reference_state


def delayed(rpm: float, wob_kN: float) -> ds.Case:
    base = ds.presets.paper_bha()
    return replace(base, rpm=rpm, wob_kN=wob_kN,
                   bit=replace(base.bit, torque_law="cutting", axial_control="hook-load", depth_of_cut="delayed"))


def grid(rpms: list[float], wobs: list[float], shown: int) -> None:
    print("| rpm | WOB kN | delay s | d per blade mm | ROP m/h | rightmost roots: Hz, 1/s | wall s |")
    print("|---|---|---|---|---|---|---|")
    for rpm in rpms:
        for wob in wobs:
            start = time.perf_counter()
            r = ds.modal.regenerative_roots(delayed(rpm, wob))
            top = "; ".join(f"{f:.3f}, {g:+.3f}" for f, g in
                            zip(r.frequency.values[:shown], r.growth_rate.values[:shown]))
            print(f"| {rpm:g} | {wob:g} | {r.attrs['delay']:.3f} | {r.attrs['blade_depth'] * 1e3:.3f} | "
                  f"{r.attrs['rate_of_penetration'] * 3600:.0f} | {top} | {time.perf_counter() - start:.0f} |",
                  flush=True)


def check(rpm: float, wob: float, duration: float, fit_from: float, fit_to: float, shown: int) -> None:
    case = delayed(rpm, wob)
    roots = ds.modal.regenerative_roots(case)
    solver = reference_state(case, None, "spinning", 1, delay=True)
    t0 = solver.t
    st = solver.state()
    st["v"][-1, 2] += 1e-5
    solver.set_state(**st)
    solver.configure_sampling([10.0], 200.0, 0.1)
    start = time.perf_counter()
    solver.advance(t0 + duration)
    samples = solver.take_samples()
    t = samples["probe_time"] - t0
    swing = samples["wob"] - wob * 1e3
    for a in np.arange(0.0, duration, 5.0):
        m = (t >= a) & (t < a + 5.0)
        print(f"{a:4.0f}–{a + 5:.0f} s: WOB swing ±{np.ptp(swing[m]) / 2:.4g} N")
    m = (t >= fit_from) & (t <= fit_to)
    tt, ww = t[m], swing[m]
    guess = [(float(f), float(g)) for f, g in zip(roots.frequency.values[:shown], roots.growth_rate.values[:shown])]

    def model(p: np.ndarray) -> np.ndarray:
        y = np.zeros_like(tt)
        for c, s, g, f in p.reshape(-1, 4):
            y += np.exp(g * (tt - fit_to)) * (c * np.cos(2 * math.pi * f * tt) + s * np.sin(2 * math.pi * f * tt))
        return y

    p0 = np.array([[np.ptp(ww) / 4, np.ptp(ww) / 4, g, f] for f, g in guess]).ravel()
    fit = least_squares(lambda p: model(p) - ww, p0)
    print(f"fitted over {fit_from:g}–{fit_to:g} s (residual {np.sqrt(np.mean(fit.fun ** 2) / np.mean(ww ** 2)):.2%}); "
          f"run {time.perf_counter() - start:.0f} s of wall time")
    for (f, g), (_, _, gf, ff) in zip(guess, fit.x.reshape(-1, 4)):
        print(f"  root {f:.4f} Hz at {g:+.4f} 1/s; run {ff:.4f} Hz at {gf:+.4f} 1/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rpm", default="40,60,100", help="rotary speeds of the grid, rpm")
    parser.add_argument("--wob", default="50,70,110,150", help="WOBs of the grid, kN")
    parser.add_argument("--shown", type=int, default=4, help="roots shown (and fitted with --check)")
    parser.add_argument("--check", nargs=2, type=float, metavar=("RPM", "WOB"), help="run from steady drilling")
    parser.add_argument("--duration", type=float, default=40.0, help="--check: simulated time, s")
    parser.add_argument("--fit", nargs=2, type=float, default=(3.0, 14.0), metavar=("FROM", "TO"),
                        help="--check: the fitted interval (linear growth), s")
    args = parser.parse_args()
    if args.check:
        check(*args.check, args.duration, *args.fit, args.shown)
    else:
        grid([float(v) for v in args.rpm.split(",")], [float(v) for v in args.wob.split(",")], args.shown)


if __name__ == "__main__":
    main()
