"""What step would a fully implicit integrator take in wall contact?

An upper bound for "take more of the contact into the implicit part": over a
window starting at a result file's last checkpoint, integrate the model with
scipy's Radau IIA (order 5, every term implicit, Newton with the model's own
sparse Jacobian ``Solver.jacobian()``, refreshed when Newton converges
slowly) at the case's tolerances (rtol and the per-field atol, the same
scaled RMS norm), and compare its accepted steps with the IMEX stepper's over
the same window. If Radau's steps are no longer than IMEX's, the step is set
by the accuracy of what the solution does, not by the stiffness of a term
left explicit, and no choice of implicit part can lift it at these
tolerances.

With ``--method spectrum`` it prints instead the largest eigenvalues of the
friction's Jacobian at the checkpoint (the full Jacobian less the same one
with μ_d = 0): how stiff a term the explicit part carries in contact.

Usage:
    python benchmarks/implicit_bound.py RESULT.nc --window 0.02 [--method Radau|BDF|imex|spectrum] [--set KEY=VALUE ...]

Radau is slow here (minutes for 0.02 s of the paper string: a sparse LU of
the 41 000 unknowns per Newton restart, and the right-hand side through
Python); the IMEX run takes about a second. One thread. Figures belong in
BENCHMARKS.md ("Wall contact").
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.sparse import diags  # noqa: E402
from scipy.sparse.linalg import eigs  # noqa: E402

import drillstring as ds  # noqa: E402
from drillstring.casefile import loads_case, with_settings  # noqa: E402
from drillstring.results import ResultFile  # noqa: E402
from drillstring.solver import STATE_FIELDS  # noqa: E402


def layout(solver: ds.Solver) -> dict[str, np.ndarray]:
    """Flat indices of each state field in the checkpoint's y: a station is
    node k's fields then element k's, in STATE_FIELDS order."""
    node = [(k, n) for k, (where, n, _) in STATE_FIELDS.items() if where == "node"]
    element = [(k, n) for k, (where, n, _) in STATE_FIELDS.items() if where == "element"]
    station = sum(n for _, n in node + element)
    index, offset = {}, 0
    for fields, count in ((node, solver.n_nodes), (element, solver.n_elements)):
        for name, width in fields:
            index[name] = station * np.arange(count)[:, None] + offset + np.arange(width)[None, :]
            offset += width
    return index


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source")
    ap.add_argument("--window", type=float, default=0.02, help="simulated seconds from the checkpoint")
    ap.add_argument("--method", default="Radau", choices=("Radau", "BDF", "imex", "spectrum"))
    ap.add_argument("--set", dest="settings", nargs="*", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()

    with ResultFile(args.source, None, (), {}, mode="r") as f:
        attrs, cp, probes = f.attrs(), f.read_checkpoint(), f.probes()
    case = loads_case(attrs["case_toml"])
    case = with_settings(case, args.settings) if args.settings else case
    def restored(case: ds.Case) -> ds.Solver:
        solver = ds.Solver(case, threads=1, settle=False)
        solver.configure_sampling(probes, float(attrs["probe_rate"]), float(attrs["snapshot_rate"]))
        solver.restore(cp)
        return solver

    solver = restored(case)
    t0, y0 = float(cp["t"]), np.asarray(cp["y"])
    index = layout(solver)
    if args.method == "spectrum":
        frictionless = replace(case, contact=replace(case.contact, mu_d=0.0))
        friction = (solver.jacobian() - restored(frictionless).jacobian()).tocsr()
        friction.eliminate_zeros()
        station = sum(n for _, n, _ in STATE_FIELDS.values())
        stations = np.unique(friction.nonzero()[0] // station).size
        def largest(matrix, k: int) -> str:
            lam = eigs(matrix, k=k, which="LM", return_eigenvectors=False, maxiter=5000, tol=1e-6)
            return ", ".join(f"{z.real:.3g}{z.imag:+.2g}j" for z in sorted(lam, key=abs, reverse=True))

        print(f"{case.contact.friction_law}: friction Jacobian on {stations} stations, largest eigenvalues (1/s): "
              + largest(friction, 6))
        # The rows of one label's nodes only (the others' masked): which nodes are stiff.
        label = solver.diagnostics()["friction_state"]
        node_fields = [name for name, (where, _, _) in STATE_FIELDS.items() if where == "node"]
        node_rows = np.concatenate([index[name] for name in node_fields], axis=1)
        for name, code in (("static", 2), ("kinetic or capped", 1)):
            nodes = np.flatnonzero(label == code)
            if nodes.size:
                mask = np.zeros(y0.size)
                mask[node_rows[nodes].ravel()] = 1.0
                print(f"  rows of the {nodes.size} {name} nodes only: " + largest(diags(mask) @ friction, 4))
        return
    num = case.numerics
    atol = np.empty(y0.size)
    for name in index:
        atol[index[name]] = getattr(num, f"atol_{name}")
    started = time.perf_counter()

    if args.method == "imex":
        before = solver.stats
        solver.advance(t0 + args.window)
        after = solver.stats
        steps = after["accepted"] - before["accepted"]
        print(f"imex: {steps} steps, {after['rejected'] - before['rejected']} rejected, mean step "
              f"{args.window / steps:.3g} s, {time.perf_counter() - started:.1f} s wall")
        return

    calls = {"f": 0, "jac": 0}

    def put(t: float, y: np.ndarray) -> None:
        solver.set_state(t=t, **{name: y[i] for name, i in index.items()})

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        calls["f"] += 1
        put(t, y)
        out = np.empty_like(y)
        for name, d in solver.derivatives().items():
            out[index[name]] = d
        return out

    def jac(t: float, y: np.ndarray):
        calls["jac"] += 1
        put(t, y)
        return solver.jacobian()

    r = solve_ivp(rhs, (t0, t0 + args.window), y0, method=args.method, rtol=num.rtol, atol=atol, jac=jac)
    steps = len(r.t) - 1
    put(r.t[-1], r.y[:, -1])
    diag = solver.diagnostics()
    print(f"{args.method}: {r.message} {steps} steps, mean step {args.window / max(steps, 1):.3g} s; "
          f"{calls['f']} right-hand sides, {calls['jac']} Jacobians, {r.nlu} LU; "
          f"{time.perf_counter() - started:.1f} s wall; at the end {int((diag['contact_force'] > 0).sum())} "
          f"nodes in contact, {int((diag['friction_state'] == 2).sum())} static")


if __name__ == "__main__":
    main()
