"""Continuation sweeps: the map's cells visited one after another in one run,
as a driller's step test does.

A sweep branch starts at the first cell of a row like a whirl probe (the
spin-up, forked into the quiet start or a kicked one, run until settled),
then steps the set point to the next cell (a :class:`~drillstring.SetPoint`
with the start-up ramp's smooth change), lets the motion settle again,
and so on along the row. Upwards and downwards, from the quiet state and
from a whirling one: where two attractors exist, the branches disagree —
the hysteresis loop that independent points cannot show (docs/maps.md).

Files, per row: ``<dir>-trunk.nc`` (the spin-up at the row's first cell)
and ``<dir>-<start>.nc`` per branch, one run through every cell, with
``<dir>-<start>.dwells.json`` listing each dwell's cell, its interval and
why it ended. A branch interrupted mid-way goes on from where it stopped.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..input.case import Case, SetPoint
from ..input.casefile import dumps_case, loads_case
from .engine import TRUNK, start_job, trunk_job
from .settling import SettledStop

__all__ = ["SweepPlan", "sweep_job", "read_dwells", "DIRECTIONS"]

DIRECTIONS = ("up", "down")
"""A branch sweeps its row towards larger values, or towards smaller ones."""


@dataclass(frozen=True)
class SweepPlan:
    """One row of a map swept in one direction, from each start.

    Args:
        folder: the row's folder.
        direction: ``"up"`` or ``"down"`` (for file names and labels).
        cells: (rpm, wob_kN) of each dwell, in sweep order.
        base: the first cell's case (without any start's disturbances),
            its ``run`` the first dwell's (duration cap, probes).
        starts: (name, case) per start at the first cell.
        fork_time: where the starts part, s (the kick time).
        monitor: the first dwell's settled stop (origin the fork time);
            None holds every dwell for its full length.
        ramp: how long each step of the set point takes, s.
        transient: time after a step before its windows count, s.
        dwell: the longest dwell after a step, s.
    """

    folder: Path
    direction: str
    cells: tuple[tuple[float, float], ...]
    base: Case
    starts: tuple[tuple[str, Case], ...]
    fork_time: float
    monitor: SettledStop | None
    ramp: float
    transient: float
    dwell: float

    unit = "branch"

    def path(self, name: str) -> str:
        return str(self.folder / f"{self.direction}-{name}.nc")

    def trunk_case(self) -> Case:
        return replace(self.base, run=replace(self.starts[0][1].run, duration=float(self.fork_time)))

    @property
    def n_jobs(self) -> int:
        return len(self.starts)

    def files(self) -> list[tuple[str, str]]:
        # A branch file's case grows with the sweep; only the trunk's is fixed.
        return [(dumps_case(self.trunk_case()), self.path(TRUNK))]

    def trunk_job(self, threads: int) -> tuple[Any, tuple[Any, ...]]:
        return trunk_job, (dumps_case(self.trunk_case()), self.path(TRUNK), threads)

    def jobs(self, threads: int) -> list[tuple[Any, tuple[Any, ...]]]:
        return [(sweep_job, (dumps_case(c), self.path(name), threads, self.path(TRUNK), self.fork_time, self.monitor,
                             self.cells, self.ramp, self.transient, self.dwell)) for name, c in self.starts]


def _log_path(path: str) -> str:
    return path[:-len(".nc")] + ".dwells.json"


def read_dwells(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The finished dwells of a branch file: per dwell ``rpm``, ``wob_kN``,
    ``begin`` and ``end`` (s), ``analysed_from`` (s) and ``stop_reason``."""
    log = _log_path(os.fspath(path))
    if not os.path.exists(log):
        return []
    with open(log) as f:
        return list(json.load(f))


def _write_dwells(path: str, dwells: list[dict[str, Any]]) -> None:
    log = _log_path(path)
    with open(log + ".tmp", "w") as f:
        json.dump(dwells, f, indent=1)
    os.replace(log + ".tmp", log)  # never a half-written log


def _dwell(path: str, cell: tuple[float, float], begin: float, transient: float,
           monitor: SettledStop | None) -> dict[str, Any]:
    """The record of the dwell that just ended in `path`."""
    from ..running.results import ResultFile

    with ResultFile(path, None, (), {}, mode="r") as f:
        attrs = f.attrs()
    end, reason = float(attrs["simulated_time"]), str(attrs.get("stop_reason", ""))
    if monitor is not None and reason.startswith("settled"):
        analysed = end - monitor.windows * monitor.window
    else:
        analysed = max(begin + transient, begin + (end - begin) / 3)
    return {"rpm": cell[0], "wob_kN": cell[1], "begin": begin, "end": end, "analysed_from": analysed,
            "stop_reason": reason}


def sweep_job(case_toml: str, path: str, threads: int, trunk: str, fork_time: float, monitor: SettledStop | None,
              cells: tuple[tuple[float, float], ...], ramp: float, transient: float, dwell: float) -> str:
    """Runs one branch of a sweep into `path` (the unit of work sent to a
    pool): the first cell as a forked start until settled, then each next
    cell's set point, held until settled or for `dwell` s. Goes on from a
    branch stopped part-way (its file and dwell log)."""
    from ..running.results import ResultFile
    from ..running.simulate import fork, resume

    first = loads_case(case_toml)
    done = read_dwells(path) if os.path.exists(path) else []
    if os.path.exists(path):
        with ResultFile(path, None, (), {}, mode="r") as f:
            stored = loads_case(f.attrs()["case_toml"], source=path)
        same = dict(schedule=first.schedule, run=first.run, numerics=first.numerics)
        if replace(stored, **same) != first:
            raise ValueError(f"{path}: holds a sweep of another case; left untouched: choose another output folder")
    if not done:
        start_job(case_toml, path, threads, trunk, monitor)
        done.append(_dwell(path, cells[0], fork_time, monitor.transient if monitor else transient, monitor))
        _write_dwells(path, done)
    for k in range(len(done), len(cells)):
        with ResultFile(path, None, (), {}, mode="r") as f:
            attrs = f.attrs()
            t_now = float(f.read_checkpoint()["t"])
        stored = loads_case(attrs["case_toml"], source=path)
        added = len(stored.schedule) - len(first.schedule)
        rpm, wob = cells[k]
        if added < k:  # the step to this cell is still to be made, here and now
            step = SetPoint(time=t_now, rpm=rpm, wob_kN=wob, ramp=ramp)
            grown = replace(stored, schedule=stored.schedule + (step,), run=replace(stored.run, duration=t_now + dwell))
            fork(path, path, grown)
            begin, finished = t_now, False
        else:  # stopped during this cell's dwell (or right after it)
            begin, finished = float(stored.schedule[-1].time), attrs.get("status") == "complete"
        if not finished:
            resume(path, progress=False, threads=threads,
                   monitor=None if monitor is None else replace(monitor, origin=begin, transient=transient))
        done.append(_dwell(path, cells[k], begin, transient, monitor))
        _write_dwells(path, done)
    return path


def branch_rows(path: str, window: float) -> list[dict[str, Any]]:
    """The map's values of every dwell of a branch file, in sweep order:
    ``rpm``, ``wob_kN`` and those of :func:`drillstring.studies.whirl.start_row`."""
    from ..running.results import open_result
    from .whirl import start_row

    rows = []
    with open_result(path) as r:
        t = r.time_probe.values
        previous = None
        for d in read_dwells(path):
            inside = np.flatnonzero((t >= d["begin"]) & (t <= d["end"] + 1e-9))
            part = r.isel(time_probe=slice(int(inside[0]), int(inside[-1]) + 1))
            row = start_row(part, d["analysed_from"], window)
            # A dwell starts from the previous cell's state, not from a kick of its own.
            row.update(rpm=d["rpm"], wob_kN=d["wob_kN"], stop_reason=d["stop_reason"], stopped_at=d["end"],
                       simulated_time=d["end"] - d["begin"], bit_rpm_at_kick=float("nan"),
                       bit_turning_from=float("nan"),
                       reached_from=f"forked from the row's spin-up at {d['begin']:.4g} s" if previous is None
                       else f"continued from {previous['rpm']:g} rpm / {previous['wob_kN']:g} kN")
            rows.append(row)
            previous = d
    return rows
