"""Run a case and collect its samples in an :class:`xarray.Dataset`.

:func:`simulate` builds a :class:`~drillstring.solver.Solver`, integrates in
short chunks (showing progress in simulated seconds), gathers the probe,
surface and snapshot samples of every chunk, and returns them with units and
descriptions on every variable; optionally it writes them to NetCDF.

Two lateral accelerations are recorded (model.md §7):

- ``ar``: Eq. 33 of the paper, √(v̇_x² + v̇_y²), the lateral part of the body
  components of dv/dt (Dormand–Prince: the right-hand side at the sample
  instant; IMEX: the derivative of its dense output, docs/model.md §8);
- ``ar_sensor``: the lateral part of dv/dt + Ω×v in body components, what an
  accelerometer fixed in the collar reads (kinematic acceleration only: the
  gravity term of a real accelerometer's specific force is not included).
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import numbers
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from typing import Any, Protocol

import numpy as np
import xarray as xr
from tqdm import tqdm

from .._core import GIT_HASH, SimulationError
from .._version import __version__
from ..input.arguments import check_case, optional_count, positive_number, raise_problems
from ..input.case import Case
from ..input.casefile import dumps_case, loads_case
from .progress import LOG_EVERY, stderr_is_terminal
from .results import MemoryResult, ResultFile, open_result, refuse_staging
from .solver import Solver, check_sampling
from .superblock import settle_end_of_allocation

__all__ = ["simulate", "resume", "fork", "Monitor", "Terminated"]


class Terminated(KeyboardInterrupt):
    """Raised in a run's main thread when the process receives SIGTERM (what
    ``kill`` and batch schedulers send): the run is checkpointed and marked
    'interrupted' exactly as on Ctrl-C, so :func:`resume` continues it."""

# Set once a run in this process is interrupted (Ctrl-C, SIGTERM). A pool
# worker then starts no further run: the jobs its pool had already handed
# it would otherwise run on — for many minutes, after the parent has gone
# on SIGTERM, or keeping a Ctrl-C'd parent waiting.
_stop_requested = False


def stop_on_sigterm() -> None:
    """For a pool worker's whole life (its initializer): SIGTERM raises
    :class:`Terminated` wherever the worker is — checkpointed inside a run,
    the job abandoned outside one — and the worker starts no further run,
    instead of dying at once in a job's setup."""
    def handler(signum: int, frame: Any) -> None:
        global _stop_requested
        _stop_requested = True
        raise Terminated(f"signal {signum} (SIGTERM)")

    signal.signal(signal.SIGTERM, handler)


def _refuse_if_stopping() -> None:
    """Raises :class:`Terminated` in a pool worker (a child process) told to stop."""
    if _stop_requested and multiprocessing.parent_process() is not None:
        raise Terminated("this worker process was told to stop: no further run starts in it")


class Monitor(Protocol):
    """What a run asks, at fixed simulated instants, whether it may stop
    early (a start that has settled: :class:`drillstring.studies.settling.SettledStop`).

    The run lands an accepted step on every instant ``origin + k·every``
    (k ≥ 0) inside it, hands the monitor every probe sample as it comes, and
    at each instant asks for a verdict: a reason to stop, or None. The
    instants are simulated times, never wall-clock ones, so a monitored run
    is the same whatever the machine and however often it was interrupted.
    """

    origin: float  # s
    every: float  # s
    lookback: float  # s of probe samples before a resumed run's checkpoint it needs again
    objection: str | None  # why the last verdict was None, added to the reason of a run that reaches its duration

    def begin(self, solver: Solver, history: dict[str, np.ndarray]) -> None:
        """Called once before the run goes on: the solver (probe nodes and
        geometry) and the probe samples of the last ``lookback`` s already on
        file (keys as :meth:`Solver.take_samples`; empty for a new run)."""

    def update(self, samples: dict[str, np.ndarray]) -> None:
        """New samples (one :meth:`Solver.take_samples`)."""

    def verdict(self, t: float) -> str | None:
        """At instant ``t`` (s): why the run may stop now, or None."""


# Wall time between returns from the core to Python (progress, file writes), s.
_CHUNK_WALL = 1.0
# Default wall time between checkpoints of a result file, s.
CHECKPOINT_EVERY = 60.0
_STATS = ("accepted", "rejected", "rejected_nonfinite", "rhs_evals", "factorizations", "solves",
          "max_quat_drift", "max_compat_residual")


def _check_arguments(
    case: Any,
    duration: Any,
    probes: Sequence[float],
    probe_rate: float,
    snapshot_rate: float,
    threads: Any,
) -> None:
    """Raise ValueError (TypeError for a non-Case) listing every bad argument."""
    check_case("simulate", case)
    problems = [positive_number("duration", duration, "s"), *check_sampling(case, probes, probe_rate, snapshot_rate),
                optional_count("threads", threads, minimum=0)]
    if problems[0] is None:
        for k, d in enumerate(case.disturbances):
            if d.t >= float(duration):
                problems.append(f"disturbances[{k}] acts at t = {d.t:g} s, at or after the end of the run "
                                f"(duration = {float(duration):g} s): it would never act; move it into the run "
                                "or lengthen the run")
    raise_problems("simulate", problems)


def _progress_bar(duration: float, enabled: bool) -> tqdm:
    """A bar counting simulated seconds; off when disabled or stderr is no terminal."""
    return tqdm(
        total=duration,
        desc="drillstring",
        unit="s",
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.3f} s "
        "[{elapsed}<{remaining}{postfix}]",
        disable=not (enabled and stderr_is_terminal()),
        leave=True,
    )


def simulate(
    case: Case,
    duration: float,
    probes: Sequence[float] | None = None,
    probe_rate: float | None = None,
    snapshot_rate: float | None = None,
    path: str | os.PathLike[str] | None = None,
    progress: bool = True,
    threads: int | None = None,
    checkpoint_every: float | None = None,
    monitor: Monitor | None = None,
) -> xr.Dataset:
    """Simulate ``case`` for ``duration`` seconds from the static initial state.

    Args:
        case: the case to run.
        duration: simulated time, s (> 0).
        probes: distances above the bit where time series are recorded, m
            (each 0 < d < case.length; the nearest node is used); default
            ``case.run.probes`` (3 m and 10 m unless the case says otherwise).
        probe_rate: sampling rate of probe and surface series, Hz; default
            ``case.run.probe_rate`` (1000 Hz).
        snapshot_rate: sampling rate of whole-string snapshots, Hz; default
            ``case.run.snapshot_rate`` (20 Hz).
        path: if given, samples stream to this NetCDF-4 file as the run goes
            (memory stays bounded; a killed run keeps what was flushed) with
            checkpoints for :func:`resume`; the returned Dataset then reads
            lazily from the file.
        progress: show a progress bar in simulated seconds (only when stderr
            is a terminal).
        threads: worker threads of the core, 0 for all cores; None takes
            ``case.numerics.threads``.
        checkpoint_every: wall time between checkpoints of the file, s;
            default ``case.run.checkpoint_every`` (60 s).
        monitor: may end the run before ``duration`` (see :class:`Monitor`);
            the result then says when and why (``stop_reason``).

    Returns:
        A Dataset with

        - probe series ``probe_x``, ``probe_y`` (m), ``probe_vt`` (m/s),
          ``probe_ar``, ``probe_ar_sensor`` (m/s²), ``probe_sigma_b`` (Pa),
          ``probe_R`` (–), ``probe_slip`` (m/s), ``probe_rpm`` (rpm), ``probe_axial_force`` (N),
          ``probe_torque`` (N·m) on dims (``time_probe``, ``probe``);
        - surface series ``surface_torque`` (N·m), ``hook_load`` (N),
          ``bit_rpm`` (rev/min) on ``time_probe``;
        - snapshots ``x``, ``y``, ``vt``, ``ar``, ``ar_sensor``, ``sigma_b``, ``slip``,
          ``R``, ``contact_force`` (N/m), ``friction_state`` (int8) on dims
          (``time``, ``s``);
        - coordinates ``time_probe``, ``time`` (s), ``s`` (m from the
          surface), ``probe`` (requested distance above the bit, m), with
          ``probe_s`` (m from the surface) and ``probe_node`` on ``probe``;
        - attributes: package version and git hash, rpm, wob_kN, target
          ``duration`` and reached ``simulated_time`` (s), ``status``, solver
          statistics, wall time (s), the case as TOML (``case_toml``) and
          ``stop_reason`` (why the run ended: the duration reached, or the
          monitor's reason; empty while it runs).

    Raises:
        ValueError: on a bad argument (all problems listed, one a line).
        drillstring.SimulationError: if the integration fails (the file keeps
            the samples and the last good checkpoint).
        KeyboardInterrupt: on Ctrl-C, after writing a final checkpoint and
            closing the file and the progress bar.
    """
    if isinstance(case, Case):
        run = case.run
        probes = run.probes if probes is None else probes
        probe_rate = run.probe_rate if probe_rate is None else probe_rate
        snapshot_rate = run.snapshot_rate if snapshot_rate is None else snapshot_rate
        checkpoint_every = run.checkpoint_every if checkpoint_every is None else checkpoint_every
    _refuse_if_stopping()
    _check_arguments(case, duration, probes, probe_rate, snapshot_rate, threads)
    if not (isinstance(checkpoint_every, numbers.Real) and checkpoint_every > 0):
        raise ValueError(f"simulate:\ncheckpoint_every = {checkpoint_every!r} s must be positive")
    duration = float(duration)
    probes = tuple(float(d) for d in probes)
    solver = Solver(case, threads=threads)
    solver.configure_sampling(probes, probe_rate, snapshot_rate)
    attrs = {
        "title": "drillstring lateral-vibration simulation",
        "Conventions": "CF-1.8",
        "static_hook_load": float(solver.hook_load()),
        "static_hook_load_units": "N",
        "drillstring_version": __version__,
        "git_hash": GIT_HASH,
        "rpm": float(case.rpm),
        "wob_kN": float(case.wob_kN),
        "duration": duration,
        "duration_units": "s",
        "probe_rate": float(probe_rate),
        "snapshot_rate": float(snapshot_rate),
        "checkpoint_every": float(checkpoint_every),
        "threads": int(case.numerics.threads if threads is None else threads),
        "case_toml": dumps_case(case),
        # All that the run updates, made now: new attributes later would
        # allocate file space that a kill could catch referenced, not written.
        **_progress_attrs(solver, "running", 0.0, 0.0),
        "wall_time_units": "s",
        "cpu_time_units": "s",
        "stop_reason": "",
    }
    fields = case.run.snapshot_fields
    sink = (MemoryResult(solver, probes, attrs, fields) if path is None
            else ResultFile(path, solver, probes, attrs, snapshot_fields=fields))
    sink.checkpoint(solver.checkpoint())  # so that even a run killed at once can resume
    if monitor is not None:
        monitor.begin(solver, {})
    _drive(solver, sink, duration, progress, checkpoint_every, wall_before=0.0, cpu_before=0.0, monitor=monitor)
    if path is None:
        return sink.dataset()
    return open_result(path)


def resume(
    path: str | os.PathLike[str],
    duration: float | None = None,
    progress: bool = True,
    threads: int | None = None,
    monitor: Monitor | None = None,
) -> xr.Dataset:
    """Continue the run stored in ``path`` from its last checkpoint.

    An interrupted (or killed) run continues exactly as if it had never
    stopped — same steps, same samples, bit for bit; a finished run can be
    extended to a longer duration.

    Args:
        path: a result file written by :func:`simulate` with ``path``.
        duration: new total simulated time, s (default: the file's target;
            a run that has reached it is returned as it is); must exceed
            the checkpoint's time.
        progress: progress bar as in :func:`simulate`.
        threads: worker threads (default: as stored in the file).
        monitor: may end the run early (see :class:`Monitor`); it is given
            the probe samples of its ``lookback`` before the checkpoint.

    Returns:
        The whole result, read lazily from the file.
    """
    _refuse_if_stopping()
    refuse_staging(path)
    settle_end_of_allocation(path)  # killed inside a flush: the blocks it wrote become readable
    stored_file = ResultFile(path, None, (), {}, mode="r")
    try:
        stored = stored_file.attrs()
        cp = stored_file.read_checkpoint()
        probes = stored_file.probes()
        stored_file.verify(cp)
    except (KeyError, RuntimeError, OSError) as e:  # HDF5's errors on a torn file
        raise ValueError(f"{os.fspath(path)}: cannot be read ({e}); a run killed before its first checkpoint "
                         "was on disk leaves nothing to resume: run the case again") from None
    finally:
        stored_file.close()
    case = loads_case(stored["case_toml"], source=os.fspath(path))
    target = float(stored["duration"]) if duration is None else float(duration)
    if duration is None and math.isfinite(target) and cp["t"] >= target:
        # Nothing left to run: a finished run, or one killed between its
        # final checkpoint and its status update (then it is marked done).
        if stored.get("status") != "complete":
            with ResultFile(path, None, (), {"status": "complete", "simulated_time": float(cp["t"])}, mode="a"):
                pass
        return open_result(path)
    if not (math.isfinite(target) and target > cp["t"]):
        raise ValueError(
            f"resume: duration = {target!r} s must exceed the checkpoint time {cp['t']!r} s "
            f"(the run is {stored['status']} at t = {stored['simulated_time']!r} s)"
        )
    threads = int(stored.get("threads", 0)) if threads is None else threads
    # The checkpoint replaces the state: a deviated well need not settle again.
    solver = Solver(case, threads=threads, settle=False)
    solver.configure_sampling(probes, float(stored["probe_rate"]), float(stored["snapshot_rate"]))
    solver.restore(cp)
    reopened: dict[str, Any] = {"duration": target, "status": "running"}
    if "cpu_time" not in stored:  # written before runs kept a CPU clock: the attribute made now, not mid-run
        reopened.update(cpu_time=float("nan"), cpu_time_units="s")
    sink = ResultFile(path, solver, probes, reopened, mode="a")
    sink.truncate(cp)  # samples written after the checkpoint are made again
    if monitor is not None:
        monitor.begin(solver, sink.recent_probe_samples(monitor.lookback))
    _drive(solver, sink, target, progress, float(stored["checkpoint_every"]),
           wall_before=float(stored["wall_time"]), cpu_before=float(stored.get("cpu_time", "nan")),
           monitor=monitor)
    return open_result(path)


def fork(source: str | os.PathLike[str], path: str | os.PathLike[str], case: Case,
         duration: float | None = None) -> None:
    """Makes ``path`` a run of ``case`` that has already happened up to the
    last checkpoint of ``source``: a copy of that file (its samples and
    checkpoint) under the new case, to be continued with :func:`resume`.

    This is how a kicked start continues from the quiet start's state at the
    kick time instead of spinning the string up again: the two runs are the
    same model until the kick, so the copy *is* the kicked run up to it, and
    the continued file equals the kicked case run on its own, bit for bit
    (its steps up to the kick land on the kick time in both).

    Args:
        source: a result file whose last checkpoint is the fork point (a
            complete run of ``duration`` = the fork time).
        path: the new result file (replaced atomically, never left half written).
        case: the forked run's case: the source's case with disturbances
            and set points (``schedule``) added that act at or after the fork
            time, and nothing else changed. ``path`` may be ``source``: a run
            extended in place (a sweep's next dwell).
        duration: the new run's target simulated time, s (default ``case.run.duration``).

    Raises:
        ValueError: when the cases differ in more than such additions, or
            one of them acts before the fork point.
    """
    _refuse_if_stopping()
    refuse_staging(source)
    with ResultFile(source, None, (), {}, mode="r") as f:
        stored = f.attrs()
        t_fork = float(f.read_checkpoint()["t"])
    base = loads_case(stored["case_toml"], source=os.fspath(source))
    problems = _fork_problems(base, case, t_fork)
    if problems:
        raise ValueError(f"fork {os.fspath(source)} at t = {t_fork:g} s:\n" + "\n".join(problems))
    target = float(case.run.duration if duration is None else duration)
    if not target > t_fork:
        raise ValueError(f"fork: duration = {target!r} s must exceed the fork time {t_fork:g} s")
    # Copied and relabelled under a name of its own, then renamed: a kill
    # leaves no half-relabelled file under `path`.
    staged = f"{os.fspath(path)}.fork.nc"
    shutil.copyfile(source, staged)
    with ResultFile(staged, None, (), {"case_toml": dumps_case(case), "duration": target, "status": "interrupted",
                                      "stop_reason": "", "forked_from": os.path.basename(source),
                                      "fork_time": t_fork}, mode="a"):
        pass
    os.replace(staged, path)


def _fork_problems(base: Case, case: Case, t_fork: float) -> list[str]:
    """Why ``case`` cannot continue ``base``'s run from ``t_fork`` (s): it
    may only add disturbances and set points that act at or after it."""
    from dataclasses import replace

    own, points = tuple(base.disturbances), tuple(base.schedule)
    if tuple(case.disturbances[:len(own)]) != own:
        return ["the forked case must keep the source case's disturbances, in order, and add to them"]
    if tuple(case.schedule[:len(points)]) != points:
        return ["the forked case must keep the source case's set points, in order, and add to them"]
    same = dict(run=base.run, numerics=replace(case.numerics, threads=base.numerics.threads))
    if replace(case, disturbances=own, schedule=points, **same) != replace(base, **same):
        return ["the forked case differs from the source case in more than its added disturbances and set points"]
    problems = []
    for k, d in enumerate(case.disturbances[len(own):], start=len(own)):
        if d.t < t_fork:
            problems.append(f"disturbances[{k}] acts at t = {d.t:g} s, before the fork point")
    for k, p in enumerate(case.schedule[len(points):], start=len(points)):
        if p.time < t_fork:
            problems.append(f"operating.schedule[{k}] begins at t = {p.time:g} s, before the fork point")
    return problems


_HELD_SIGNALS = {signal.SIGINT} | ({signal.SIGTERM} if hasattr(signal, "SIGTERM") else set())


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def _sigint_held() -> Iterator[None]:
    """Delays SIGINT and SIGTERM until the block is done (main thread on
    POSIX; elsewhere a no-op)."""
    if not hasattr(signal, "pthread_sigmask") or not _in_main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated(f"signal {signum} (SIGTERM)")


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While a run goes, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt)
    so that it is checkpointed like Ctrl-C; the previous handler comes back
    afterwards. Only in the main thread (Python delivers signals there); a
    SIGTERM that the process ignores stays ignored."""
    if not hasattr(signal, "SIGTERM") or not _in_main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous == signal.SIG_IGN:
        yield
        return
    signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _progress_attrs(solver: Solver, status: str, wall_time: float, cpu_time: float,
                    failure: str = "") -> dict[str, Any]:
    """The attributes a run updates as it goes: solver statistics, status,
    simulated time (s), wall time (s), CPU time (s: the process's, every
    thread, while the run went — the cost on a machine shared with other
    jobs, where the wall time is not; it includes whatever else the process
    did meanwhile, so runs in threads of one process share it) and, for a
    failed run, why (the message the user saw; empty otherwise)."""
    stats = solver.stats
    attrs: dict[str, Any] = {f"solver_{k}": stats[k] for k in _STATS}
    attrs.update(status=status, simulated_time=float(solver.t), solver_integrator=stats["integrator"],
                 wall_time=wall_time, cpu_time=cpu_time, failure=failure)
    return attrs


def _check_times(monitor: Monitor | None, t0: float, t_final: float) -> Iterator[float]:
    """The instants the run stops at to ask ``monitor`` (s, after t0, before
    t_final; see :class:`Monitor`), then t_final."""
    if monitor is not None:
        every = float(monitor.every)
        k = max(0, math.floor((t0 - monitor.origin) / every))
        while (t := monitor.origin + k * every) < t_final:
            if t > t0:
                yield t
            k += 1
    yield t_final


def _drive(solver: Solver, sink: Any, t_final: float, progress: bool,
           checkpoint_every: float, wall_before: float, cpu_before: float,
           monitor: Monitor | None = None) -> None:
    """Advance `solver` to `t_final` (or until `monitor` says stop), handing
    samples to `sink` (a ResultFile or MemoryResult) after each wall-clock
    chunk, with checkpoints, progress, and clean handling of Ctrl-C, SIGTERM
    and failures."""
    started, cpu_started = time.perf_counter(), time.process_time()
    last_checkpoint = last_log = started
    t0 = solver.t
    start_stats = solver.stats
    bar = _progress_bar(t_final - t0, progress)
    # Batch jobs and CI logs: no bar, a line every LOG_EVERY s of wall time.
    log = progress and bar.disable
    checks = _check_times(monitor, t0, t_final)
    target = next(checks)

    def record(status: str, checkpoint: bool, failure: str = "", reason: str | None = None) -> None:
        # A signal must not land between resizing and filling the series, or
        # between a checkpoint and the sample counts it records: hold it.
        with _sigint_held():
            samples = solver.take_samples()
            sink.append(samples)
            if monitor is not None:
                monitor.update(samples)
            if checkpoint:
                sink.checkpoint(solver.checkpoint())
            attrs = _progress_attrs(solver, status, wall_before + time.perf_counter() - started,
                                    cpu_before + time.process_time() - cpu_started, failure)
            if reason is not None:
                attrs["stop_reason"] = reason
            sink.attrs.update(attrs) if isinstance(sink, MemoryResult) else sink.set_attrs(**attrs)

    try:
        with sigterm_as_interrupt():
            while True:
                reached = solver.advance(target, wall_seconds=_CHUNK_WALL)
                reason = None
                if reached and target < t_final:
                    # The monitor reads the samples up to the instant: take them first.
                    record("running", checkpoint=False)
                    reason = monitor.verdict(target) if monitor is not None else None
                    target = next(checks)
                done = reached and (reason is not None or solver.t >= t_final)
                if done and reason is None:
                    reason = f"reached the duration, {t_final:g} s"
                    why = monitor.objection if monitor is not None else None
                    if why:
                        reason += f" (not settled: {why})"
                now = time.perf_counter()
                due = now - last_checkpoint >= checkpoint_every
                record("complete" if done else "running", checkpoint=done or due, reason=reason)
                if due:
                    last_checkpoint = now
                stats = solver.stats
                steps = stats["accepted"] - start_stats["accepted"]
                tries = steps + stats["rejected"] - start_stats["rejected"]
                mean_h = (solver.t - t0) / max(steps, 1)
                rejected = 100 * (1 - steps / max(tries, 1))
                bar.update(solver.t - t0 - bar.n)
                bar.set_postfix_str(f"mean step {mean_h:.2g} s, {rejected:.1f}% rejected")
                if log and (done or now - last_log >= LOG_EVERY):
                    last_log = now
                    print(f"drillstring: t = {solver.t:.3f} of {t_final:g} s, wall {now - started:.0f} s, "
                          f"mean step {mean_h:.2g} s, {rejected:.1f}% rejected", file=sys.stderr, flush=True)
                if done:
                    break
    except KeyboardInterrupt:  # Ctrl-C, or SIGTERM as Terminated
        global _stop_requested
        _stop_requested = True
        record("interrupted", checkpoint=True)
        raise
    except SimulationError as e:
        record("failed", checkpoint=False, failure=str(e))  # keep the last good checkpoint
        raise
    finally:
        bar.close()
        sink.close()
