"""Running cases on executors: the unit of work a study or a whirl probe
sends to a worker (run, resume or just summarize one case into its result
file), and the executors they run on — a local process pool or a Dask
cluster (`drillstring.studies`, `drillstring.whirl`)."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

from ..input.casefile import loads_case
from ..running.simulate import stop_on_sigterm

__all__ = ["run_case", "file_status", "refuse_foreign", "executor_for"]


def run_case(case_toml: str, path: str, threads: int) -> dict[str, Any]:
    """Runs (or resumes, or just summarizes) one case into `path`; the unit of
    work sent to an executor. Returns the case's summary metrics.

    Args:
        case_toml: the case as TOML text (picklable, and exact).
        path: its result file.
        threads: solver threads.
    """
    from ..output.study_summary import summarize_case
    from ..running.simulate import resume, simulate

    case = loads_case(case_toml)
    status = file_status(path, case_toml)
    if status == "complete":
        pass
    elif status in ("running", "interrupted"):
        resume(path, progress=False, threads=threads).close()
    else:
        simulate(case, case.run.duration, probes=case.run.probes, probe_rate=case.run.probe_rate,
                 snapshot_rate=case.run.snapshot_rate, path=path, progress=False, threads=threads,
                 checkpoint_every=case.run.checkpoint_every).close()
    return summarize_case(path)


def _stored(path: str) -> tuple[dict[str, Any], bool] | None:
    """(attributes, whether it holds a checkpoint to resume from) of a
    readable result file at ``path``, None if there is none or it cannot be
    read (killed mid-write)."""
    if not os.path.exists(path):
        return None
    from ..running.results import ResultFile

    try:
        f = ResultFile(path, None, (), {}, mode="r")
        try:
            attrs = f.attrs()
            resumable = True
            if attrs.get("status") in ("running", "interrupted"):
                try:
                    f.read_checkpoint()
                except (KeyError, ValueError):
                    resumable = False  # killed before its first checkpoint landed
        finally:
            f.close()
    except (OSError, KeyError, ValueError):
        return None
    return attrs, resumable


def _same_case(attrs: dict[str, Any], case_toml: str) -> bool:
    try:
        return loads_case(str(attrs.get("case_toml", ""))) == loads_case(case_toml)
    except ValueError:
        return False


def file_status(path: str, case_toml: str) -> str | None:
    """Status of an existing result file of this very case, else None (no
    file, an unreadable one, one killed before its first checkpoint, or one
    of another case)."""
    stored = _stored(path)
    if stored is None or not stored[1] or not _same_case(stored[0], case_toml):
        return None
    return str(stored[0].get("status"))


def refuse_foreign(jobs: list[tuple[str, str]], force: bool) -> None:
    """Refuse to run ``(case_toml, path)`` jobs whose result file holds a
    readable result of another case, unless ``force`` (then say so): a
    folder of earlier results is never overwritten by accident.

    Raises:
        ValueError: naming the files, which are left untouched.
    """
    foreign = [path for toml, path in jobs
               if (stored := _stored(path)) is not None and not _same_case(stored[0], toml)]
    if not foreign:
        return
    if not force:
        raise ValueError(f"{', '.join(foreign)}: hold{'s' if len(foreign) == 1 else ''} the results of another "
                         "case; left untouched: choose another output folder, or give --force (force=True) "
                         "to overwrite")
    print(f"drillstring: --force: overwriting {', '.join(foreign)}", file=sys.stderr)


#: Longest wait, s, of a map's or study's main thread for its pool between
#: wakes (so that a signal another thread caught is handled at once).
WAKE_EVERY = 1.0


def stop_workers(executor: cf.Executor) -> None:
    """Tells a local process pool's workers to stop, for an interrupted map
    or study whose parent alone got the signal (``kill PID``; Ctrl-C reaches
    the whole process group anyway): SIGTERM makes each checkpoint its
    running start and start nothing more (``running.simulate``), and kills
    an idle one, so the pool shuts down at once instead of running on the
    jobs it was already handed."""
    if isinstance(executor, cf.ProcessPoolExecutor):
        # A second Ctrl-C or SIGTERM while the workers are told must not cut
        # the loop short (a worker never told sits idle, and the parent waits
        # on it at exit): they are ignored here, the parent is stopping anyway.
        with _signals_ignored():
            # The pool's processes: a private attribute, the same since Python 3.8.
            for process in list((getattr(executor, "_processes", None) or {}).values()):
                if process.is_alive():
                    process.terminate()


@contextlib.contextmanager
def _signals_ignored() -> Iterator[None]:
    """SIGINT and SIGTERM do nothing inside the block (main thread only:
    where Python runs handlers; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    kinds = [signal.SIGINT] + ([signal.SIGTERM] if hasattr(signal, "SIGTERM") else [])
    previous = {kind: signal.signal(kind, signal.SIG_IGN) for kind in kinds}
    try:
        yield
    finally:
        for kind, handler in previous.items():
            signal.signal(kind, handler)


def executor_for(workers: int, dask: Any) -> tuple[cf.Executor, Any]:
    """The executor and whatever must be closed with it."""
    if dask is None:
        ctx = multiprocessing.get_context("spawn")  # no fork of a process with thread pools
        return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=stop_on_sigterm), None
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("running on Dask needs the optional extra: pip install 'drillstring[cluster]'") from None
    if isinstance(dask, Client):
        return dask.get_executor(), None
    if dask == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        return client.get_executor(), (client, cluster)
    client = Client(dask)
    return client.get_executor(), (client,)


def release_executor(executor: cf.Executor | None, own: bool, closer: Any) -> None:
    """Shuts down a pool this call started (``own``) and closes what came
    with an executor of :func:`executor_for` (a Dask client and cluster)."""
    if own and executor is not None:
        executor.shutdown(wait=True, cancel_futures=True)
    for thing in closer or ():
        thing.close()
