"""Progress of many jobs (a probe's starts, a map's cells, a study's
cases): a tqdm bar on a terminal; off one (batch jobs, CI logs, ``nohup``)
a plain line at most every ``LOG_EVERY`` s of wall time and one at the end,
as a single run does — never a bar's carriage returns in a log file."""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

LOG_EVERY = 30.0
"""Wall seconds between progress lines off a terminal."""


def stderr_is_terminal() -> bool:
    """Whether progress goes to a person (stderr is a terminal)."""
    err = sys.stderr
    return err is not None and hasattr(err, "isatty") and err.isatty()


class _Lines:
    """tqdm's ``update``/``close`` as a line every LOG_EVERY s (also while a
    long job runs: a daemon thread keeps time) and one when all are done."""

    def __init__(self, total: int, desc: str, unit: str, initial: int) -> None:
        self.total, self.desc, self.unit, self.n = total, desc, unit, initial
        self.started = self.last = time.perf_counter()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        threading.Thread(target=self._tick, daemon=True).start()

    def _say(self) -> None:
        with self._lock:
            self.last = now = time.perf_counter()
            print(f"drillstring: {self.desc}: {self.n} of {self.total} {self.unit}s done, "
                  f"wall {now - self.started:.0f} s", file=sys.stderr, flush=True)

    def _tick(self) -> None:
        while not self._stop.wait(max(0.1, self.last + LOG_EVERY - time.perf_counter())):
            if time.perf_counter() - self.last >= LOG_EVERY:
                self._say()

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.n >= self.total:
            self._stop.set()
            self._say()
        elif time.perf_counter() - self.last >= LOG_EVERY:
            self._say()

    def close(self) -> None:
        self._stop.set()


def job_progress(total: int, desc: str, unit: str, enabled: bool, initial: int = 0) -> Any:
    """A counter of finished jobs with tqdm's ``update(n)`` and ``close()``:
    a bar on a terminal, progress lines off one, nothing when not ``enabled``."""
    if enabled and not stderr_is_terminal():
        return _Lines(total, desc, unit, initial)
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit=unit, disable=not enabled)
