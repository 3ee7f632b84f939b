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

With ``--method ark`` it runs the core's own IMEX method (same tableau,
error estimate, norm and controller, without the step ladder) with another
implicit part: the model's sparse Jacobian refreshed every step, without
friction (``--implicit frictionless``: about the core's L plus the contact's
penalty and the geometry), with the friction of the rolling nodes
(``static``) or with all of it (``full``); ``--hold`` also holds each node's
friction branch (rolling, capped, sliding) and the direction of a capped or
sliding force over the step, decided at its start (``Solver.hold_friction``,
what ``numerics.hold_friction`` does in the core), so that the stages see a
smooth right-hand side. Any implicit part is a consistent split f = J·y + (f − J·y): only the
stability changes, so the step it takes says whether the friction's stiffness
(and its branch switches) or the accuracy of the solution holds the step.

With ``--method spectrum`` it prints instead the largest eigenvalues of the
friction's Jacobian at the checkpoint (the full Jacobian less the same one
with μ_d = 0): how stiff a term the explicit part carries in contact.

Usage:
    python benchmarks/implicit_bound.py RESULT.nc --window 0.02 [--method Radau|BDF|imex|spectrum] [--set KEY=VALUE ...]
    python benchmarks/implicit_bound.py RESULT.nc --window 0.03 --method ark --implicit full [--hold] [--verbose]

Radau is slow here (minutes for 0.02 s of the paper string: a sparse LU of
the 41 000 unknowns per Newton restart, and the right-hand side through
Python); the IMEX run takes about a second, ``ark`` 2–4 minutes for 0.03 s. One thread. Figures belong in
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
from drillstring.input.casefile import loads_case, with_settings  # noqa: E402
from drillstring.running.results import ResultFile  # noqa: E402
from drillstring.running.solver import STATE_FIELDS  # noqa: E402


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
    ap.add_argument("--method", default="Radau", choices=("Radau", "BDF", "imex", "spectrum", "ark"))
    ap.add_argument("--implicit", default="frictionless", choices=("frictionless", "static", "full"),
                    help="--method ark: the implicit part (see the module docs)")
    ap.add_argument("--hold", action="store_true",
                    help="--method ark: friction branches decided at the step's start and held over it")
    ap.add_argument("--verbose", action="store_true",
                    help="--method ark: per step trial, the error and its shares by field")
    ap.add_argument("--grow-min", type=float, default=1.2,
                    help="--method ark: smallest growth taken (the core's 1.2: below it a step keeps its size)")
    ap.add_argument("--fixed", type=float, default=None, metavar="H",
                    help="--method ark: every step H s, accepted whatever its error (printed with --verbose)")
    ap.add_argument("--curve", type=float, nargs="*", default=None, metavar="H",
                    help="--method ark: only one trial step from the checkpoint per H, its error estimate")
    ap.add_argument("--refresh", type=int, default=1, help="--method ark: steps between Jacobians")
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

    def put(t: float, y: np.ndarray, into: ds.Solver | None = None) -> None:
        (into or solver).set_state(t=t, **{name: y[i] for name, i in index.items()})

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

    if args.method == "ark":
        ark_run(args, case, solver, restored, put, rhs, t0, y0, atol, index)
        return

    r = solve_ivp(rhs, (t0, t0 + args.window), y0, method=args.method, rtol=num.rtol, atol=atol, jac=jac)
    steps = len(r.t) - 1
    put(r.t[-1], r.y[:, -1])
    diag = solver.diagnostics()
    print(f"{args.method}: {r.message} {steps} steps, mean step {args.window / max(steps, 1):.3g} s; "
          f"{calls['f']} right-hand sides, {calls['jac']} Jacobians, {r.nlu} LU; "
          f"{time.perf_counter() - started:.1f} s wall; at the end {int((diag['contact_force'] > 0).sum())} "
          f"nodes in contact, {int((diag['friction_state'] == 2).sum())} static")


# ARK3(2)4L[2]SA of Kennedy & Carpenter (2003), the tableau of rust/integrate/ark.rs.
GAMMA = 1767732205903.0 / 4055673282236.0
AE = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [1767732205903.0 / 2027836641118.0, 0.0, 0.0, 0.0],
    [5535828885825.0 / 10492691773637.0, 788022342437.0 / 10882634858940.0, 0.0, 0.0],
    [6485989280629.0 / 16251701735622.0, -4246266847089.0 / 9704473918619.0,
     10755448449292.0 / 10357097424841.0, 0.0]])
B = np.array([1471266399579.0 / 7840856788654.0, -4482444167858.0 / 7529755066697.0,
              11266239266428.0 / 11593286722821.0, GAMMA])
AI = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [GAMMA, GAMMA, 0.0, 0.0],
    [2746238789719.0 / 10658868560708.0, -640167445237.0 / 6845629431997.0, GAMMA, 0.0],
    list(B)])
B_HAT = np.array([2756255671327.0 / 12835298489170.0, -10771552573575.0 / 22201958757719.0,
                  9247589265047.0 / 10645013368117.0, 2193209047091.0 / 5459859503100.0])
C = np.array([0.0, 2.0 * GAMMA, 3.0 / 5.0, 1.0])


def field_shares(w: np.ndarray, index: dict[str, np.ndarray]) -> dict[str, float]:
    """Share of each state field in a sum of squared scaled errors w."""
    return {name: float(w[ix].sum() / w.sum()) for name, ix in index.items()}


def ark_trial(J, eye, t: float, y: np.ndarray, f0: np.ndarray, h: float, rhs) -> tuple[np.ndarray, np.ndarray]:
    """One step of the ARK method from (t, y), f0 = f(y), with implicit part J:
    the new state and the error estimate filtered by (I − hγJ)⁻¹."""
    from scipy.sparse.linalg import splu

    lu = splu((eye - h * GAMMA * J).tocsc())
    k, g = [f0], [J @ y]
    for i in range(1, 4):
        r = y + h * sum(AE[i, j] * (k[j] - g[j]) + AI[i, j] * g[j] for j in range(i))
        stage = lu.solve(r)
        g.append((stage - r) / (h * GAMMA))
        k.append(rhs(t + C[i] * h, stage))
    y_new = y + h * sum(B[i] * k[i] for i in range(4))
    return y_new, lu.solve(h * sum((B[i] - B_HAT[i]) * k[i] for i in range(4)))


def ark_run(args, case, solver, restored, put, rhs, t0: float, y0: np.ndarray, atol: np.ndarray, index) -> None:
    """The IMEX method of the core with another implicit part J, a sparse matrix
    frozen over each step (any J is a consistent split f = J·y + (f − J·y);
    only stability depends on it): ``frictionless`` the model's Jacobian with
    μ_d = 0 (about the core's L plus contact and geometry), ``static`` that
    plus the friction's rows of the nodes in the static state at the step's
    start, ``full`` the whole Jacobian (friction of every contacting node).
    Sparse LU of I − hγJ every step; same error estimate (filtered), norm
    and PI controller as the core, without the step ladder. ``--fixed`` takes
    every step at one size, ``--curve`` only trial steps from the checkpoint."""
    from scipy.sparse import identity

    dry = restored(replace(case, contact=replace(case.contact, mu_d=0.0)))
    node_fields = [name for name, (where, _, _) in STATE_FIELDS.items() if where == "node"]
    node_rows = np.concatenate([index[name] for name in node_fields], axis=1)
    num = case.numerics
    rtol, h_max = num.rtol, num.h_max
    expo1, beta = 1.0 / 3.0 - 0.04 * 0.75, 0.04

    def jacobian(t: float, y: np.ndarray):
        def at(s: ds.Solver):
            put(t, y, s)
            return s.jacobian()
        j0 = at(dry)
        if args.implicit == "frictionless":
            return j0.tocsc(), 0
        jf = at(solver)
        if args.implicit == "full":
            return jf.tocsc(), int((solver.diagnostics()["friction_state"] > 0).sum())
        static = np.flatnonzero(solver.diagnostics()["friction_state"] == 2)
        mask = np.zeros(y.size)
        mask[node_rows[static].ravel()] = 1.0
        return (j0 + diags(mask) @ (jf - j0)).tocsc(), static.size

    started = time.perf_counter()
    t, y, f0 = t0, y0.copy(), rhs(t0, y0)
    h, err_old, rejected_last = 1e-4, 1e-4, False
    accepted = rejected = since = 0
    steps, taken, errors = [], [], []
    station = sum(n for _, n, _ in STATE_FIELDS.values())

    def hold(on: bool) -> None:
        if args.hold:
            solver.hold_friction(on)

    hold(True)
    J, n_implicit = jacobian(t, y)
    eye = identity(y.size, format="csc")
    if args.curve:
        # One trial step from the checkpoint per h: how the error estimate grows with h.
        for h in args.curve:
            y_new, e = ark_trial(J, eye, t, y, f0, h, rhs)
            w = (e / (atol + rtol * np.maximum(np.abs(y), np.abs(y_new)))) ** 2
            shares = field_shares(w, index)
            top = max(shares, key=shares.get)
            print(f"ark ({args.implicit}{', branches held' if args.hold else ''}) one step of {h:.3g} s: "
                  f"error estimate {np.sqrt(w.mean()):.3g} (largest share {top} {shares[top]:.2f})", flush=True)
        return
    t_end = t0 + args.window
    while t < t_end - 1e-12:
        h = min(args.fixed or h, h_max, t_end - t)
        y_new, e = ark_trial(J, eye, t, y, f0, h, rhs)
        scale = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
        err = float(np.sqrt(np.mean((e / scale) ** 2))) if np.all(np.isfinite(e)) else np.inf
        if args.verbose:
            w = (e / scale) ** 2
            shares = field_shares(w, index)
            top = int(np.argmax(w))
            print(f"    h {h:.3g} err {err:.3g} shares " + " ".join(f"{n} {v:.2f}" for n, v in shares.items() if v > 0.02)
                  + f"; worst index {top} (station {top // station}, offset {top % station})")
        if err <= 1.0 or args.fixed:
            accepted += 1
            since += 1
            steps.append(h)
            taken.append(n_implicit)
            errors.append(err)
            t, y = t + h, y_new
            # The next step's first stage, the branches decided afresh there
            # (y_new ≠ Y_4: the explicit tableau is not stiffly accurate).
            hold(False)
            f0 = rhs(t, y)
            hold(True)
            fac = np.clip(err ** expo1 / err_old ** beta / 0.9, 1 / 5.0, 5.0)
            h_new = h / fac
            if rejected_last:
                h_new = min(h_new, h)
            elif h < h_new < args.grow_min * h:
                h_new = h
            h, err_old, rejected_last = h_new, max(err, 1e-4), False
            if since >= args.refresh or args.hold:
                J, n_implicit = jacobian(t, y)
                since = 0
        else:
            rejected += 1
            h = h / min(5.0, (err ** expo1 / 0.9) if np.isfinite(err) else 5.0)
            rejected_last = True
        if (accepted + rejected) % 20 == 0:
            label = solver.diagnostics()["friction_state"]
            print(f"  t = {t:.5f} s, {accepted} steps, {rejected} rejected, last h {h:.3g} s; "
                  f"{(label == 2).sum()} static, {(label == 1).sum()} kinetic", flush=True)
    held = ", branches held" if args.hold else ""
    print(f"ark ({args.implicit}{held}, Jacobian every {args.refresh} steps): {accepted} steps, {rejected} rejected, "
          f"mean step {args.window / accepted:.3g} s (median {np.median(steps):.3g}), "
          f"{np.mean(taken):.0f} friction nodes implicit on average; error estimate of the accepted steps: mean "
          f"{np.mean(errors):.3g}, last {errors[-1]:.3g}; {time.perf_counter() - started:.1f} s wall")


if __name__ == "__main__":
    main()
