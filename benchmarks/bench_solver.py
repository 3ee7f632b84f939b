"""Python-level benchmark of the solver on the paper's Table 2 string.

Measures, for 1 and 2 threads:
- right-hand-side throughput through `Solver.derivatives()` (includes the
  Python call and array conversion), in node evaluations per second;
- integration throughput of `Solver.advance` from a whirling state (the
  Rust stepper, no Python in the loop), in node right-hand-side evaluations
  per second and accepted steps per second.

- with ``--compare T``: wall time of both steppers (``dopri5`` and ``imex``)
  over the same T simulated seconds from the whirling state (wall contact,
  sliding and rolling) at the case's default tolerances;
- with ``--compare T --from RESULT.nc``: the same from the last checkpoint
  of a result file, with that file's case, e.g. late in the paper run, where
  the whole string lies on the wall and ~1 800 nodes roll or slide
  (``drillstring run --preset paper-bha --duration 300 --out p300.nc``).

Usage: python benchmarks/bench_solver.py [--sim-time 0.02]
       [--compare 1.0 [--from RESULT.nc] [--threads 2]]
Speed figures belong in BENCHMARKS.md, never in tests.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

import drillstring as ds
from drillstring.running.results import ResultFile


def whirling(solver: ds.Solver) -> None:
    """Spin the string at 100 rpm and bow the lower 200 m into the wall."""
    st = solver.state()
    above_bit = solver.s_nodes[-1] - solver.s_nodes
    st["omega"][:, 2] = 100 * np.pi / 30
    bow = (above_bit > 1) & (above_bit < 200)
    shape = np.sin(np.pi * above_bit[bow] / 200)
    st["x"][bow, 0] = 0.034 * shape
    st["v"][bow, 1] = 0.05 * shape
    solver.set_state(**st)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=0.02, help="simulated seconds per run")
    parser.add_argument("--compare", type=float, default=None, metavar="T",
                        help="compare both steppers over T simulated seconds instead")
    parser.add_argument("--from", dest="source", default=None, metavar="RESULT",
                        help="with --compare: start from this result file's last checkpoint")
    parser.add_argument("--threads", type=int, default=2, help="threads for --compare")
    args = parser.parse_args()
    case = ds.presets.paper_bha(rpm=100.0, wob_kN=70.0)
    case = replace(case, numerics=replace(case.numerics, t_ramp=0.0, integrator="dopri5"))
    if args.compare is not None:
        if args.source is None:
            compare(case, args.compare, whirling, args.threads)
        else:
            case, start = from_result(args.source)
            compare(case, start, args.compare, args.threads)
        return
    for threads in (1, 2):
        solver = ds.Solver(case, threads=threads)
        whirling(solver)
        n = solver.n_nodes
        calls = 200
        t0 = time.perf_counter()
        for _ in range(calls):
            solver.derivatives()
        rhs_rate = calls * n / (time.perf_counter() - t0)

        t0 = time.perf_counter()
        solver.advance(args.sim_time)
        wall = time.perf_counter() - t0
        st = solver.stats
        print(f"threads={threads} nodes={n}: derivatives() {rhs_rate:.3e} node-evals/s; "
              f"advance({args.sim_time} s) {wall:.2f} s wall, {st['accepted']} steps "
              f"({st['accepted'] / wall:.0f}/s, mean h {args.sim_time / st['accepted']:.2e} s), "
              f"{st['rhs_evals'] * n / wall:.3e} node-evals/s")


def from_result(path: str) -> tuple[ds.Case, Callable[[ds.Solver], None]]:
    """The case of a result file and a function that puts a solver into the
    file's last checkpoint (state and time; the stepper starts afresh)."""
    stored = ResultFile(path, None, (), {}, mode="r")
    try:
        attrs, cp = stored.attrs(), stored.read_checkpoint()
    finally:
        stored.close()
    case = ds.loads_case(attrs["case_toml"], source=path)

    def start(solver: ds.Solver) -> None:
        solver.restore({**cp, "started": False})

    return case, start


def compare(case: ds.Case, start: Callable[[ds.Solver], None], duration: float, threads: int) -> None:
    """Both steppers over the same window from the state `start` sets."""
    walls = {}
    for integrator in ("imex", "dopri5"):
        c = replace(case, numerics=replace(case.numerics, integrator=integrator))
        solver = ds.Solver(c, threads=threads)
        start(solver)
        t_end = solver.t + duration
        t0 = time.perf_counter()
        solver.advance(t_end)
        walls[integrator] = wall = time.perf_counter() - t0
        st = solver.stats
        print(f"{integrator:>6}: {duration:g} s simulated in {wall:.2f} s wall; {st['accepted']} steps "
              f"(mean h {duration / st['accepted']:.2e} s), {st['rejected']} rejected, "
              f"{st['rhs_evals']} RHS, {st['factorizations']} factorisations, {st['solves']} solves", flush=True)
    print(f"speed-up of imex over dopri5 on {threads} thread(s) from t = {t_end - duration:g} s: "
          f"{walls['dopri5'] / walls['imex']:.1f}x")


if __name__ == "__main__":
    main()
