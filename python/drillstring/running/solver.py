"""A thin, documented wrapper around the compiled solver ``drillstring._core.Solver``.

The wrapper keeps the :class:`~drillstring.case.Case` it was built from,
checks arguments in Python so that mistakes give clear ValueErrors, and
otherwise passes calls straight through. All quantities are SI.

Grid: nodes i = 0..N from the surface (s = 0) to the bit (s = L), elements
j = 0..N−1 between them (model.md §2). Vector fields are in body components
(d1, d2, d3) except the position ``x``, which is inertial (X, Y, Z), Z up.
"""

from __future__ import annotations

import math
import numbers
import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._core import Solver as CoreSolver
from ..input.case import SOLVER_SETTINGS, Case

__all__ = ["Solver", "STATE_FIELDS", "SOLVER_SETTINGS"]

# State fields: (where they live, number of components, unit).
STATE_FIELDS: dict[str, tuple[str, int, str]] = {
    "v": ("node", 3, "m/s, body"),
    "omega": ("node", 3, "rad/s, body"),
    "q": ("node", 4, "unit quaternion (q0, q1, q2, q3)"),
    "x": ("node", 3, "m, inertial"),
    "kappa": ("element", 3, "1/m, body"),
    "gamma": ("element", 3, "dimensionless, body"),
}


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_sampling(
    case: Case, probes: Sequence[float], probe_rate: float, snapshot_rate: float
) -> list[str]:
    """Problems with sampling arguments, one message each (empty when fine).

    Args:
        case: the case the probes are placed on.
        probes: distances above the bit, m; each must satisfy 0 < d < case.length.
        probe_rate: probe and surface sampling rate, Hz (> 0).
        snapshot_rate: whole-string snapshot rate, Hz (> 0).
    """
    problems = []
    try:
        distances = list(probes)
    except TypeError:
        return [f"probes = {probes!r} must be a sequence of distances above the bit in m"]
    if not distances:
        problems.append("probes = () must name at least one distance above the bit")
    length = case.length
    for k, d in enumerate(distances):
        if not _is_number(d) or not math.isfinite(d):
            problems.append(f"probes[{k}] = {d!r} must be a finite distance in m")
        elif not 0 < d < length:
            problems.append(
                f"probes[{k}] = {d!r} m must lie inside the string (0 < d < {length!r} m)"
            )
    good = [d for d in distances if _is_number(d)]
    if len(set(good)) != len(good):
        problems.append(f"probes = {tuple(distances)!r} must be distinct")
    for name, rate in (("probe_rate", probe_rate), ("snapshot_rate", snapshot_rate)):
        if not _is_number(rate) or not math.isfinite(rate) or not rate > 0:
            problems.append(f"{name} = {rate!r} Hz must be a positive finite number")
    return problems




def capped_threads(threads: int) -> int:
    """``threads`` (0: all cores), at most the machine's cores: more worker
    threads than cores only contend (a thousand made a one-second run hang
    with the machine's load in the hundreds). A capped count is said on
    standard error; results do not depend on it."""
    cores = os.cpu_count() or 1
    if threads > cores:
        print(f"drillstring: threads = {threads} is more than this machine's {cores} cores: using {cores}",
              file=sys.stderr)
        return cores
    return threads


class Solver:
    """The state of one case and its time integration (the case's
    ``numerics.integrator``: implicit–explicit ARK by default, or
    Dormand–Prince 5(4)).

    Args:
        case: the validated case to simulate.
        threads: worker threads of the core, 0 for all cores; None takes
            ``case.numerics.threads``. Results do not depend on it.
        settle: in a deviated well, settle the string at rest on the walls
            first (docs/model.md, "Well paths"; ≈ 1.5 min for the Table 2
            string in the J well). ``False`` skips it — the state is then the
            string laid on the hole axis, not at rest: for grid and property
            queries, or before :meth:`restore`. No effect in a vertical hole.

    The string starts in the static state of model.md §5 at t = 0 s.
    """

    def __init__(self, case: Case, threads: int | None = None, settle: bool = True) -> None:
        if not isinstance(case, Case):
            raise TypeError(f"case must be a drillstring.Case, not {type(case).__name__}")
        if threads is None:
            threads = case.numerics.threads
        if not isinstance(threads, numbers.Integral) or isinstance(threads, bool) or threads < 0:
            raise ValueError(f"threads = {threads!r} must be a non-negative integer")
        if not isinstance(settle, bool):
            raise ValueError(f"settle = {settle!r} must be True or False")
        threads = capped_threads(int(threads))
        grid, params = case.to_core()
        if not settle:
            params["numerics.settle"] = False
        self._case: Case = case
        self._core: Any = CoreSolver(grid, params, threads=int(threads))

    def __repr__(self) -> str:
        return (
            f"<drillstring.Solver t={self.t:.6g} s, {self.n_nodes} nodes, "
            f"L={self._case.length:.6g} m, {self._case.rpm:g} rpm, {self._case.wob_kN:g} kN>"
        )

    # -- grid ------------------------------------------------------------------

    @property
    def case(self) -> Case:
        """The case this solver was built from."""
        return self._case

    @property
    def t(self) -> float:
        """Current simulated time, s."""
        return float(self._core.t)

    @property
    def n_nodes(self) -> int:
        """Number of nodes, N + 1."""
        return int(self._core.n_nodes)

    @property
    def n_elements(self) -> int:
        """Number of elements, N."""
        return int(self._core.n_elements)

    @property
    def s_nodes(self) -> np.ndarray:
        """Arc length of each node from the surface, m, shape (N+1,)."""
        return np.asarray(self._core.s_nodes, dtype=np.float64)

    @property
    def s_elements(self) -> np.ndarray:
        """Arc length of each element centre from the surface, m, shape (N,)."""
        return np.asarray(self._core.s_elements, dtype=np.float64)

    def node_properties(self) -> dict[str, np.ndarray]:
        """Per-node properties, each of shape (N+1,).

        Keys: ``contact_radius`` (m), ``clearance`` (m, hole radius minus
        contact radius), ``hole_radius`` (m), ``rho_area`` (ρS, kg/m),
        ``inertia`` (ρI = J_x, kg·m), ``lateral_mass`` (ρS plus the mud's
        lateral added mass when ``fluid.lateral_added_mass``, kg/m),
        ``lateral_damping`` (the mud's lateral damping per length when
        ``fluid.lateral_damping``, else 0; N·s/m²), ``eccentricity`` (e, m),
        ``control_length`` (ℓ_i, m).
        """
        return dict(self._core.node_properties())

    def element_properties(self) -> dict[str, np.ndarray]:
        """Per-element properties, each of shape (N,).

        Keys: ``length`` (Δs, m), ``outer_radius``, ``inner_radius``,
        ``contact_radius`` (m), ``EA``, ``GA`` (N), ``EI``, ``GJ`` (N·m²).
        """
        return dict(self._core.element_properties())

    # -- state -----------------------------------------------------------------

    def state(self) -> dict[str, np.ndarray]:
        """The current state.

        Keys (see :data:`STATE_FIELDS`): ``v`` (N+1, 3) m/s body,
        ``omega`` (N+1, 3) rad/s body, ``q`` (N+1, 4) unit quaternion,
        ``x`` (N+1, 3) m inertial, ``kappa`` (N, 3) 1/m body,
        ``gamma`` (N, 3) dimensionless body. Two slots the boundary
        conditions leave free hold other states (docs/model.md §4):
        ``v[0, 0]`` the PI top drive's integral ∫(Ω_set − Ω_0) dt (rad), and
        ``v[-1, 0]`` the bit's penetration of the hole bottom (m) with the
        hook load held, or its angle φ = ∫Ω dt (rad) under the delayed
        depth of cut.
        """
        return dict(self._core.state())

    def set_state(self, t: float | None = None, **arrays: Any) -> None:
        """Overwrite some or all state fields, e.g. ``set_state(v=v, omega=omega)``.

        The integrator restarts from the new state (fresh first step).

        Args:
            t: new current time, s (default: keep the current time).
            **arrays: any of the keys of :meth:`state`, with the same shapes
                and units (converted to float64).

        Raises:
            ValueError: on an unknown key, a wrong shape, a non-finite value or time.
        """
        checked = {}
        problems = []
        if t is not None and not (_is_number(t) and math.isfinite(t)):
            problems.append(f"t = {t!r} s must be a finite number")
        for name, value in arrays.items():
            if name not in STATE_FIELDS:
                problems.append(f"{name} is not a state field (one of {', '.join(STATE_FIELDS)})")
                continue
            where, width, _ = STATE_FIELDS[name]
            rows = self.n_nodes if where == "node" else self.n_elements
            array = np.ascontiguousarray(value, dtype=np.float64)
            if array.shape != (rows, width):
                problems.append(f"{name} has shape {array.shape}, expected ({rows}, {width})")
            elif not np.all(np.isfinite(array)):
                problems.append(f"{name} holds non-finite values")
            else:
                checked[name] = array
        if problems:
            raise ValueError("set_state:\n" + "\n".join(problems))
        self._core.set_state(checked, None if t is None else float(t))

    def derivatives(self) -> dict[str, np.ndarray]:
        """Time derivatives of the state at the current state (same keys and shapes).

        Units are those of :meth:`state` per second (e.g. ``v``: m/s², body
        components of dv/dt).
        """
        return dict(self._core.derivatives())

    def jacobian(self) -> Any:
        """The sparse Jacobian ∂f/∂y of the full right-hand side at the current
        time and state, as a ``scipy.sparse.csr_matrix`` in the state layout
        of :meth:`checkpoint`'s ``y`` (station k: node k's v, Ω, q, X at
        19k + 0..12, element k's κ, Γ at 19k + 13..18), entries in 1/s times
        the ratio of the units of the row's and the column's unknowns.
        Coloured central differences of the core's right-hand side
        (docs/modal.md); 114 evaluations.
        """
        import scipy.sparse

        j = self._core.jacobian()
        dim = int(j["dim"])
        return scipy.sparse.csr_matrix((j["vals"], (j["rows"], j["cols"])), shape=(dim, dim))

    def forces(self) -> dict[str, np.ndarray]:
        """Internal resultants on the elements, body frame.

        Keys: ``F`` (N, 3) force, N; ``M`` (N, 3) moment, N·m. They are what
        the material beyond s exerts on the material before it.
        """
        return dict(self._core.forces())

    def diagnostics(self) -> dict[str, np.ndarray]:
        """Contact and friction at the current state, per node.

        Keys: ``contact_force`` (N+1,) |f_n|, N/m; ``friction_state``
        (N+1,) int8, 0 none, 1 kinetic, 2 static; ``friction_force``
        (N+1, 3) N/m, body.
        """
        return dict(self._core.diagnostics())

    def hold_friction(self, on: bool = True) -> None:
        """Hold every contacting node's friction as the last evaluation took it
        — its branch (rolling, capped at the cone or sliding; model.md §3) and
        the inertial direction of a capped or sliding force — or, with
        ``on=False``, let the friction law decide again at every evaluation.

        What ``numerics.hold_friction`` does over each IMEX step, by hand, for
        integrator research (benchmarks/implicit_bound.py ``--hold``): while
        held, :meth:`derivatives` and :meth:`jacobian` are smooth in the
        friction, and a held rolling node keeps the static solve of Eq. 18
        even beyond the friction cone. :meth:`advance` releases it (only the
        stepper holds during a run).
        """
        self._core.hold_friction(bool(on))

    def track_error_profile(self, on: bool = True) -> None:
        """Start (zeroed) or stop recording which unknowns hold the step.

        While on, every accepted IMEX step adds each state component's
        squared scaled error estimate (e_i/(atol_i + rtol|y_i|))² to a sum;
        :meth:`error_profile` reports it. Costs one pass over the state per
        step. Raises ValueError for the ``dopri5`` integrator.
        """
        if not self._core.track_error_profile(bool(on)):
            raise ValueError("numerics.integrator = 'dopri5' has no error profile; use 'imex'")

    def error_profile(self) -> dict[str, Any]:
        """Where the step's error estimate lies since :meth:`track_error_profile`.

        Returns ``by_field``: {name: share of the total} for the 19 unknowns
        of a station (``v_x`` … ``gamma_z``, largest first), and ``by_node``:
        (N+1,) share of node i's unknowns and element i's (dimensionless,
        summing to 1 over both). Raises ValueError if not tracked.
        """
        raw = self._core.error_profile()
        if raw is None:
            raise ValueError("no error profile: call track_error_profile() before advance()")
        # A station is node i's unknowns then element i's, in STATE_FIELDS order;
        # the bit station has no element.
        suffixes = {3: "xyz", 4: "0123"}
        names = [f"{name}_{c}" for name, (_, n, _) in STATE_FIELDS.items()
                 for c in ("XYZ" if name == "x" else suffixes[n])]
        node_dof = sum(n for where, n, _ in STATE_FIELDS.values() if where == "node")
        station = len(names)
        stations = (raw.size - node_dof) // station + 1
        padded = np.zeros(stations * station)
        padded[: raw.size] = raw
        table = padded.reshape(stations, station)
        total = float(table.sum()) or 1.0
        by_field = dict(sorted(((n, float(v) / total) for n, v in zip(names, table.sum(axis=0))),
                               key=lambda kv: -kv[1]))
        return {"by_field": by_field, "by_node": table.sum(axis=1) / total}

    def surface_torque(self) -> float:
        """Torque the rotary applies at the surface, N·m (positive when driving)."""
        return float(self._core.surface_torque())

    def hook_load(self) -> float:
        """Axial force at the surface, N (positive in tension)."""
        return float(self._core.hook_load())

    # -- integration and sampling -------------------------------------------

    def configure_sampling(
        self,
        probes_from_bit: Sequence[float],
        probe_rate: float,
        snapshot_rate: float,
    ) -> None:
        """Choose what :meth:`advance` records.

        Args:
            probes_from_bit: distances above the bit, m; each is mapped to the
                nearest node (see :attr:`probe_nodes`, :attr:`probe_s`).
            probe_rate: sampling rate of the probes and the surface series, Hz.
            snapshot_rate: sampling rate of whole-string snapshots, Hz.

        Raises:
            ValueError: when a distance lies outside the string or a rate is
                not positive.
        """
        problems = check_sampling(self._case, probes_from_bit, probe_rate, snapshot_rate)
        if problems:
            raise ValueError("configure_sampling:\n" + "\n".join(problems))
        distances = [float(d) for d in probes_from_bit]
        self._core.configure_sampling(distances, float(probe_rate), float(snapshot_rate))

    @property
    def probe_nodes(self) -> np.ndarray:
        """Node index of each probe (int array, in the order requested)."""
        return np.asarray(self._core.probe_nodes)

    @property
    def probe_s(self) -> np.ndarray:
        """Arc length of each probe node from the surface, m."""
        return np.asarray(self._core.probe_s, dtype=np.float64)

    def advance(self, t_end: float, wall_seconds: float | None = None, give_up_step: bool = False) -> bool:
        """Integrate from :attr:`t` to ``t_end`` (s), sampling on the way.

        The interpreter lock is released while the core works; Ctrl-C (or
        another signal whose handler raises) stops it within about 0.05 s,
        even inside one long multirate step, and raises with the state left
        at the last accepted step.

        Args:
            t_end: end time, s.
            wall_seconds: if given, return after about this much wall time
                (s) at an accepted step, without shortening any step for it.
            give_up_step: with ``wall_seconds``, give up a step still under
                way at that time instead (the state stays at the last
                accepted step, no time advanced by it): a bound on the wall
                time even when one step crawls.

        With ``wall_seconds`` it also returns early, at an accepted step, once
        about 2·10⁶ sample values are buffered (collect them with
        :meth:`take_samples` and call again), so that memory stays bounded
        however fast the stepper.

        Returns:
            Whether ``t_end`` was reached.

        Raises:
            ValueError: if t_end is not a finite number ≥ t.
            drillstring.SimulationError: if the integration fails (non-finite
                values, or the step falls below ``numerics.h_min``, or more
                than ``numerics.max_steps`` steps).
        """
        if not _is_number(t_end) or not math.isfinite(t_end):
            raise ValueError(f"t_end = {t_end!r} s must be a finite number")
        t = self.t
        if t_end < t:
            raise ValueError(f"t_end = {t_end!r} s must not be before t = {t!r} s")
        if wall_seconds is not None and not (_is_number(wall_seconds) and wall_seconds > 0):
            raise ValueError(f"wall_seconds = {wall_seconds!r} s must be a positive number")
        return bool(self._core.advance(float(t_end), wall_seconds, bool(give_up_step)))

    def checkpoint(self) -> dict[str, Any]:
        """The run's full state at its current accepted step: the state
        vector ``y``, the integrator's and sampler's memory and, under the
        delayed depth of cut, the bottom the blades left (``cut_profile``). With
        :meth:`restore` a run continues bit for bit as if never stopped."""
        return dict(self._core.checkpoint())

    def restore(self, checkpoint: dict[str, Any]) -> None:
        """Continue from a :meth:`checkpoint` dict. Call
        :meth:`configure_sampling` with the run's probes and rates first."""
        self._core.restore(dict(checkpoint))

    def take_samples(self) -> dict[str, np.ndarray]:
        """Samples recorded since the last call (the buffers are then cleared).

        Keys, with Np probe samples, Ns snapshots, P probes and N+1 nodes:

        - ``probe_time`` (Np,) s;
        - ``probe_x``, ``probe_y`` (Np, P) centroid X, Y, m; ``probe_vt``
          (Np, P) revolution speed v_t (Eq. 31), m/s, > 0 for backward whirl;
          ``probe_ar`` (Np, P) lateral centroid acceleration (Eq. 33), m/s²;
          ``probe_ar_sensor`` (Np, P) lateral acceleration a collar-fixed
          sensor reads, m/s²; ``probe_sigma_b`` (Np, P) bending stress
          (Eq. 34), Pa; ``probe_R`` (Np, P) lateral deviation ratio (Eq. 30);
        - ``surface_torque`` (Np,) N·m; ``hook_load`` (Np,) N; ``bit_rpm``
          (Np,) rev/min; ``top_drive_rpm`` (Np,) rev/min; ``wob`` (Np,) N,
          the rock's axial force on the bit; ``depth_of_cut`` (Np,) m per
          revolution (the cutting law's; 0 for the other laws);
        - ``snap_time`` (Ns,) s; ``x``, ``y``, ``vt``, ``ar``, ``ar_sensor``,
          ``sigma_b``, ``R``, ``contact_force`` (N/m) as (Ns, N+1) float64 in
          the units above, and ``friction_state`` (Ns, N+1) int8.
        """
        return dict(self._core.take_samples())

    @property
    def stats(self) -> dict[str, Any]:
        """Integration statistics since construction.

        Keys: ``accepted``, ``rejected``, ``rejected_nonfinite``,
        ``rhs_evals``, ``factorizations``, ``solves`` (counts; the last two
        are the IMEX stepper's block factorisations and solves, the
        factorisations its multirate windows' too), ``window_steps``,
        ``window_rejected``, ``window_station_steps`` (numerics.multirate:
        the windows' accepted and rejected steps, and the stations they
        stepped summed over their trial steps — a window step of m of the
        N+1 stations costs about m/(N+1) of a step; counted since this
        solver was made, not carried by checkpoints), ``integrator`` (``"imex"`` or ``"dopri5"``), ``h_last``
        (last step, s), ``max_quat_drift`` (largest | |q| − 1 |),
        ``max_compat_residual`` (largest compatibility residual; both
        checked at snapshots and run ends), ``t`` (s); in a deviated well
        also ``settle_time`` (simulated s), ``settle_residual`` (g) and
        ``settle_steps`` of the static settle before the run.
        """
        return dict(self._core.stats)
