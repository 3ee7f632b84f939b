"""The engine behind whirl probes and operating maps: operating points run
from several starts, on a pool, with forked starts and the settled stop.

An operating point's starts are the same run until the first kick: the
engine runs that common part — the *trunk*: the spin-up from the static
state to the fork time — once per point (``trunk.nc``), and every start
continues from a copy of it (:func:`drillstring.running.simulate.fork`): the
quiet start simply goes on, a kicked start gets its kick at the fork time.
A forked start's samples equal those of the same start run on its own, bit
for bit. Each start then runs until its motion has settled
(:class:`~drillstring.studies.settling.SettledStop`) or to its duration.

Files: per point a folder with ``trunk.nc`` and one ``<start>.nc`` per start.
A finished file of the same case is reused, an interrupted one resumed; a
file holding another case's results is refused unless ``force``.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..input.case import Case
from ..input.casefile import dumps_case, loads_case
from ..running.progress import job_progress
from .runner import WAKE_EVERY, executor_for, file_status, refuse_foreign, stop_workers
from .settling import SettledStop

__all__ = ["PointPlan", "execute", "fork_time", "TRUNK"]

TRUNK = "trunk"
"""File stem of a point's common spin-up (``trunk.nc``)."""


@dataclass(frozen=True)
class PointPlan:
    """One operating point from several starts.

    Args:
        folder: where its files go.
        base: the point's case without any start's disturbances (its own stay).
        starts: (name, case) per start, each ``base`` with its start's
            disturbances added and the run's duration and probes set.
        fork_time: where the starts part, s (the first kick), or None for
            starts that each run on their own from the static state.
        monitor: the settled stop of every start (its origin the fork or
            kick time), or None to run every start to its duration.
    """

    folder: Path
    base: Case
    starts: tuple[tuple[str, Case], ...]
    fork_time: float | None
    monitor: SettledStop | None
    # File stem per start (and for TRUNK) where it is not the start's name (a study's case ids).
    stems: dict[str, str] = field(default_factory=dict, compare=False)

    def path(self, name: str) -> str:
        return str(self.folder / f"{self.stems.get(name, name)}.nc")

    unit = "start"

    def trunk_case(self) -> Case:
        """The trunk's case: the base run to the fork time."""
        first = self.starts[0][1]
        return replace(self.base, run=replace(first.run, duration=float(self.fork_time)))

    @property
    def n_jobs(self) -> int:
        return len(self.starts)

    def files(self) -> list[tuple[str, str]]:
        """(case TOML, path) of every file the plan writes."""
        out = [(dumps_case(self.trunk_case()), self.path(TRUNK))] if self.fork_time is not None else []
        return out + [(dumps_case(c), self.path(name)) for name, c in self.starts]

    def trunk_job(self, threads: int) -> tuple[Callable[..., Any], tuple[Any, ...]] | None:
        if self.fork_time is None:
            return None
        return trunk_job, (dumps_case(self.trunk_case()), self.path(TRUNK), threads)

    def jobs(self, threads: int) -> list[tuple[Callable[..., Any], tuple[Any, ...]]]:
        trunk = self.path(TRUNK) if self.fork_time is not None else None
        return [(start_job, (dumps_case(c), self.path(name), threads, trunk, self.monitor))
                for name, c in self.starts]


def fork_time(base: Case, starts: list[tuple[str, Case]]) -> float | None:
    """The first time a start's own disturbances act, s (None if no start has
    any): until then every start is the base case's run."""
    own = len(base.disturbances)
    times = [d.t for _, c in starts for d in c.disturbances[own:]]
    return min(times) if times else None


def trunk_job(case_toml: str, path: str, threads: int) -> str:
    """Runs (or resumes, or reuses) a point's trunk into `path`."""
    from ..running.simulate import resume, simulate

    case = loads_case(case_toml)
    status = file_status(path, case_toml)
    if status in ("running", "interrupted"):
        resume(path, progress=False, threads=threads).close()
    elif status != "complete":
        simulate(case, case.run.duration, path=path, progress=False, threads=threads).close()
    return path


def start_job(case_toml: str, path: str, threads: int, trunk: str | None, monitor: SettledStop | None) -> str:
    """Runs one start into `path`: forked from `trunk` when given, else from
    the static state; stopped by `monitor` when settled. A finished file of
    the same case is kept, an interrupted one resumed."""
    from ..running.simulate import fork, resume, simulate

    case = loads_case(case_toml)
    status = file_status(path, case_toml)
    if status == "complete":
        return path
    if status in ("running", "interrupted"):
        resume(path, progress=False, threads=threads, monitor=monitor).close()
    elif trunk is not None:
        fork(trunk, path, case)
        resume(path, progress=False, threads=threads, monitor=monitor).close()
    else:
        simulate(case, case.run.duration, path=path, progress=False, threads=threads, monitor=monitor).close()
    return path


def execute(plans: Sequence[Any], executor: cf.Executor | None = None, workers: int | None = None,
            threads: int | None = None, progress: bool = True, force: bool = False, desc: str = "starts",
            on_done: Callable[[Any, int, BaseException | None], None] | None = None) -> None:
    """Runs every plan: the trunks first (each as soon as a worker is free),
    each plan's other jobs — a point's starts, a sweep's branches — as soon
    as its trunk is done.

    Args:
        plans: :class:`PointPlan` and :class:`~drillstring.studies.sweeps.SweepPlan` items.
        executor: any ``concurrent.futures.Executor`` (a Dask client's among
            them); default a local process pool of ``workers``.
        workers: jobs at once for the default pool (default: the cores, at
            most the number of jobs that can run side by side).
        threads: solver threads per job (default: cores / workers, ≥ 1).
        progress: a progress bar over the jobs after the trunks.
        force: overwrite files that hold another case's results.
        desc: the progress bar's label.
        on_done: called as ``on_done(plan, k, error)`` when the plan's k-th
            job has ended (``error`` None, or what it raised; a failed trunk
            fails each of its plan's jobs); with it a failure is reported and
            the other jobs go on, without it the first failure is raised.
    """
    n_jobs = sum(plan.n_jobs for plan in plans)
    cores = os.cpu_count() or 1
    workers = min(max(n_jobs, 1), cores) if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers = {workers} must be at least 1")
    threads = max(1, cores // workers) if threads is None else int(threads)
    files = []
    for plan in plans:
        plan.folder.mkdir(parents=True, exist_ok=True)
        files += plan.files()
    refuse_foreign(files, force)

    bar = job_progress(n_jobs, desc, plans[0].unit if plans else "job", progress)
    own = executor is None and workers > 1
    if own:
        executor, _ = executor_for(workers, None)
    pending: dict[cf.Future, tuple[str, Any, int]] = {}

    def finished(plan: Any, k: int, error: BaseException | None) -> None:
        bar.update(1)
        if on_done is not None:
            on_done(plan, k, error)
        elif error is not None:
            raise error

    try:
        if executor is None:  # one worker: in this process, no pool to start
            for plan in plans:
                trunk, jobs = plan.trunk_job(threads), plan.jobs(threads)
                try:
                    if trunk is not None:
                        trunk[0](*trunk[1])
                except Exception as e:
                    for k in range(len(jobs)):
                        finished(plan, k, e)
                    continue
                for k, (fn, args) in enumerate(jobs):
                    try:
                        fn(*args)
                    except Exception as e:
                        finished(plan, k, e)
                    else:
                        finished(plan, k, None)
            return

        def submit_followers(plan: Any) -> None:
            pending.update({executor.submit(fn, *args): ("job", plan, k)
                            for k, (fn, args) in enumerate(plan.jobs(threads))})

        for plan in plans:
            trunk = plan.trunk_job(threads)
            if trunk is None:
                submit_followers(plan)
            else:
                pending[executor.submit(trunk[0], *trunk[1])] = ("trunk", plan, -1)
        while pending:
            # Woken every second: a signal caught by another of this process's
            # threads runs its handler (SIGTERM → Terminated) only once the
            # main thread wakes, which a wait for a start of minutes delays.
            done, _ = cf.wait(pending, timeout=WAKE_EVERY, return_when=cf.FIRST_COMPLETED)
            for future in done:
                kind, plan, k = pending.pop(future)
                error = future.exception()
                if kind == "trunk":
                    if error is None:
                        submit_followers(plan)
                    else:
                        for j in range(len(plan.jobs(threads))):
                            finished(plan, j, error)
                else:
                    finished(plan, k, error)
    except BaseException:
        for future in pending:
            future.cancel()  # queued jobs do not start; running ones checkpoint and stop
        if own:
            stop_workers(executor)
        raise
    finally:
        bar.close()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
