"""Operating maps: the rpm–WOB window with every attractor found.

:func:`operating_map` runs each cell of an rpm × WOB grid (or a list of
points, each with its own case changes) as a whirl probe: from the quiet
start and from kicked starts that fork from the cell's one spin-up, each
start stopped once its motion has settled (:mod:`drillstring.studies.engine`,
:mod:`drillstring.studies.settling`), all cells' starts on one pool. It
returns the settled class, GRMS, revolution rate, contact share and
stick–slip severity of every start of every cell, and per cell the worst
start and whether the starts disagree (docs/maps.md).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..input.arguments import check_case, optional_count, optional_positive_number, positive_number, raise_problems
from ..input.case import Case
from ..input.casefile import dumps_case
from ..text import seconds
from .changes import apply_changes, describe_changes
from .engine import execute
from .margin import MARGIN_HIGH, MARGIN_LOW, MARGIN_STEPS, MarginPlan
from .settling import SettledStop
from .sweeps import DIRECTIONS, SweepPlan, branch_rows
from .whirl import _plan, collect_point, kick_met_standing_bit

__all__ = ["operating_map", "format_map", "cells_to_confirm", "screen_case", "MAP_VARIABLES", "SCREEN_SETTINGS"]

SCREEN_SETTINGS = {"contact.friction_law": "regularised", "numerics.atol_v": 1e-5, "numerics.atol_omega": 1e-4,
                   "numerics.atol_x": 1e-6, "numerics.atol_kappa": 1e-7, "numerics.atol_gamma": 1e-8}
"""What ``fidelity="screen"`` changes: the regularised friction law (Coulomb's
law made continuous below the stick speed, no per-node static solve) and
absolute tolerances 10× the defaults (100× on the strain Γ). The law alone
takes 3.7× fewer steps in a rolling whirl; with the tolerances the whirl
steps at ``h_max``. On the six S7 points of the paper's string: every
start's class, stop and revolution rate as at full fidelity, the GRMS
within −2.1 … +1.1 %, for 0.36 of the CPU (BENCHMARKS.md, "Operating
maps"; docs/maps.md)."""

MAP_VARIABLES = {
    "mode": ("1", "settled whirl class at the BHA (the class at the probe of largest GRMS, last 5 s)"),
    "grms": ("g", "largest windowed GRMS of a_r over the BHA probes, settled interval"),
    "revolution_frequency": ("Hz", "mean revolution rate of the orbit at that probe, > 0 backward"),
    "contact_share": ("1", "share of samples on the wall at that probe"),
    "stick_slip": ("1", "stick-slip severity (max - min)/(2 mean) of the bit speed, settled interval"),
    "stuck_share": ("1", "share of the settled interval the bit turns slower than 1 rpm"),
    "stopped_at": ("s", "time in its run where the start (or the sweep's dwell on this cell) ended"),
    "simulated_time": ("s", "simulated time the start spent on this cell, its shared spin-up not counted"),
    "analysed_from": ("s", "start of the settled interval analysed"),
    "stop_reason": ("1", "why the start stopped: settled (and how), or its duration reached (and why not settled)"),
    "reached_from": ("1", "how the start came to this cell: forked from the cell's spin-up (and when), from the "
                          "static state, or (a sweep's later dwells) continued from the previous cell's state"),
    "bit_rpm_at_kick": ("rpm", "bit speed over the half second before the start's kick (NaN: no kick, or a sweep)"),
    "bit_turning_from": ("s", "first time from the kick on that the quiet start's bit turns at a quarter of the "
                              "set speed (NaN: never, no quiet start, or a sweep)"),
}


def _number_list(name: str, values: Any, unit: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {values!r} must be a list of numbers ({unit})") from None
    if not out:
        raise ValueError(f"{name} = {values!r} must name at least one value ({unit})")
    bad = [v for v in out if not math.isfinite(v) or v < 0]
    if bad:
        raise ValueError(f"{name} = {values!r}: {bad[0]!r} must be a finite number ≥ 0 ({unit})")
    if len(set(out)) != len(out):
        raise ValueError(f"{name} = {values!r} lists a value twice")
    return out


def _points(points: Sequence[Any]) -> list[tuple[float, float, dict[str, Any]]]:
    out = []
    for k, p in enumerate(points):
        try:
            rpm, wob, *rest = p
            changes = dict(rest[0]) if rest else {}
            if len(rest) > 1:
                raise ValueError
            rpm, wob = float(rpm), float(wob)
        except (TypeError, ValueError):
            raise ValueError(f"points[{k}] = {p!r} must be (rpm, wob_kN) or (rpm, wob_kN, {{changes}})") from None
        if not (math.isfinite(rpm) and math.isfinite(wob) and rpm >= 0 and wob >= 0):
            raise ValueError(f"points[{k}] = {p!r}: rpm and wob_kN must be finite numbers ≥ 0")
        out.append((rpm, wob, changes))
    if not out:
        raise ValueError("points = [] must name at least one point")
    return out


def cell_name(k: int | None, rpm: float, wob: float) -> str:
    """The folder name of a map's cell: ``rpm<r>_wob<w>``, ``p<k>_`` before it for the k-th of a list."""
    label = f"rpm{rpm:g}_wob{wob:g}"
    return label if k is None else f"p{k:02d}_{label}"


def operating_map(
    case: Case,
    rpm: Sequence[float] | None = None,
    wob_kN: Sequence[float] | None = None,
    points: Sequence[Any] | None = None,
    starts: Iterable[Any] = ("quiet", "backward"),
    duration: float | None = None,
    kick_time: float | None = None,
    kick_span: tuple[float, float] | None = None,
    probes: Sequence[float] | None = None,
    window: float = 10.0,
    forked: bool = True,
    until_settled: bool | SettledStop = True,
    method: str = "points",
    along: str = "rpm",
    step_ramp: float | None = None,
    fidelity: str = "full",
    confirm: bool = False,
    margin: bool = False,
    margin_range: tuple[float, float] = (MARGIN_LOW, MARGIN_HIGH),
    margin_steps: int = MARGIN_STEPS,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    threads: int | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool = True,
    force: bool = False,
) -> xr.Dataset:
    """The operating map of a case: every cell of an rpm × WOB grid, or every
    point of a list, from the quiet start and kicked starts.

    Args:
        case: the base case (its other settings hold in every cell).
        rpm: top-drive speeds of the grid, rev/min.
        wob_kN: weights on bit of the grid, kN.
        points: instead of a grid, a list of ``(rpm, wob_kN)`` or
            ``(rpm, wob_kN, changes)`` with ``changes`` a dict of case
            changes of that point (as in a study: ``{"stabilizer":
            {"distance_from_bit": 15.0, "length": 1.0, "od": 0.239}}``,
            ``{"contact.mu_d": 0.3}``).
        starts: the starts of every cell (names from
            :data:`drillstring.studies.whirl.START_KINDS`, or
            ``(name, disturbances)`` pairs).
        duration: the longest simulated time of a start, s (default the
            case's ``run.duration``); a start that settles stops earlier.
        kick_time, kick_span, probes, window: as in :func:`drillstring.whirl_probe`.
        forked: each cell's kicked starts continue from the cell's one spin-up.
        until_settled: stop each start once settled (see :func:`drillstring.whirl_probe`).
        method: ``"points"`` — every cell a whirl probe of its own; or
            ``"sweep"`` — continuation sweeps (grids only): along each row,
            from the first cell's quiet and kicked starts, the set point is
            stepped to the next cell once the motion has settled, upwards and
            downwards (starts ``"<start> up"`` and ``"<start> down"``), so the
            map shows both branches of a hysteresis loop
            (:mod:`drillstring.studies.sweeps`).
        along: the axis a sweep steps along, ``"rpm"`` (rows of constant
            WOB) or ``"wob_kN"``.
        step_ramp: how long each step of a sweep's set point takes, s
            (default the case's start-up ramp ``numerics.t_ramp``).
        fidelity: ``"full"`` (the case's own settings) or ``"screen"``
            (:data:`SCREEN_SETTINGS` applied: cheaper, the same whirl class,
            the GRMS within the band of docs/maps.md).
        confirm: with ``"screen"``, re-run at full fidelity the cells that
            matter (:func:`cells_to_confirm`: starts that disagree, a change
            of class next door, the worst) and use their full values; the
            map's ``fidelity`` variable says per cell where its values come from.
        margin: also find each cell's whirl margin (method ``"points"``;
            :mod:`drillstring.studies.margin`): the smallest backward kick,
            a fraction of Ω r_o, that ends in sustained backward whirl.
        margin_range: (weakest, strongest) kick of the bisection, fractions of Ω r_o.
        margin_steps: bisection steps between them.
        executor, workers, threads: where the starts run (a local process
            pool by default, any ``concurrent.futures.Executor`` — Dask's
            included); threads per start.
        out: folder of the cells' result files (``cells/<cell>/``) and of
            ``map.nc``; finished cells are reused when run again (restartable),
            interrupted starts resumed. Default: a temporary folder, removed.
        progress: a progress bar over all starts.
        force: overwrite result files of another case in ``out``.

    Returns:
        A Dataset on dims ``wob_kN`` × ``rpm`` × ``start`` (or ``point`` ×
        ``start``, with ``rpm`` and ``wob_kN`` coordinates on ``point``) with
        the variables of :data:`MAP_VARIABLES` per start, and per cell
        ``worst_start``, ``worst_grms`` (g), ``worst_mode``,
        ``starts_disagree`` (1 where the starts settle in different classes
        or their GRMS differ more than :data:`GRMS_RATIO_DISAGREE` times:
        the answer depends on how the string is started) and, with
        ``margin``, ``whirl_margin`` with its bracket ``margin_low`` and
        ``margin_high`` (fractions of Ω r_o) and ``margin_fidelity`` (the
        trials run at the map's fidelity, also in confirmed cells); attributes
        ``wall_time``, ``simulated_time`` and ``cpu_time`` (s, all starts,
        each cell's spin-up once; ``cpu_time`` the runs' CPU, the figure of
        cost on a shared machine, with ``method="points"``), ``fidelity`` ("full": every value from the case's own
        numerics), ``cells``, ``duration``, ``kick_time`` and the base case as TOML.

    Raises:
        ValueError: naming the argument that is wrong (a grid and points at
            once, an empty or repeated list, a bad change).
    """
    check_case("operating_map", case)
    raise_problems("operating_map", [optional_positive_number("duration", duration, "s"),
                                     optional_positive_number("kick_time", kick_time, "s"),
                                     positive_number("window", window, "s"), optional_count("workers", workers),
                                     optional_count("threads", threads, minimum=0)])
    started = time.perf_counter()
    if points is not None and (rpm is not None or wob_kN is not None):
        raise ValueError("operating_map: give either rpm and wob_kN (a grid) or points (a list), not both")
    if points is None:
        if rpm is None or wob_kN is None:
            raise ValueError("operating_map: give rpm and wob_kN (lists, rpm and kN), or points")
        rpms, wobs = _number_list("rpm", rpm, "rpm"), _number_list("wob_kN", wob_kN, "kN")
        cells = [(None, r, w, {}) for w in wobs for r in rpms]
    else:
        cells = [(k, r, w, ch) for k, (r, w, ch) in enumerate(_points(points))]
    starts = list(starts)
    if method not in ("points", "sweep"):
        raise ValueError(f"method = {method!r} must be \"points\" or \"sweep\"")
    if fidelity not in ("full", "screen"):
        raise ValueError(f"fidelity = {fidelity!r} must be \"full\" or \"screen\"")
    if confirm and fidelity != "screen":
        raise ValueError("confirm = True needs fidelity = \"screen\" (it re-runs screened cells at full fidelity)")
    if confirm and method != "points":
        raise ValueError("confirm = True needs method = \"points\" (a confirmed cell is re-run as a point)")
    if margin:
        if method != "points":
            raise ValueError("margin = True needs method = \"points\" (the margin's trials fork from a cell's spin-up)")
        low, high = (float(v) for v in margin_range)
        if not (0 < low < high and math.isfinite(high)):
            raise ValueError(f"margin_range = {margin_range!r} must be (low, high) with 0 < low < high")
        if int(margin_steps) != margin_steps or margin_steps < 0:
            raise ValueError(f"margin_steps = {margin_steps!r} must be an integer ≥ 0")
    if out is not None:
        _refuse_foreign_map(Path(out) / "map.nc", case, force)
    temporary = tempfile.TemporaryDirectory(prefix="drillstring-map-") if out is None else None
    try:
        folder = Path(temporary.name if temporary else out)
        if method == "sweep":
            if points is not None:
                raise ValueError("method = \"sweep\" needs a grid (rpm and wob_kN), not points")
            run_case = screen_case(case) if fidelity == "screen" else case
            result = _sweep_map(run_case, rpms, wobs, starts, duration, kick_time, kick_span, probes, window,
                                until_settled, along, step_ramp, folder / ("sweeps" if fidelity == "full" else
                                                                           "sweeps-screen"),
                                executor, workers, threads, progress, force)
            result["fidelity"] = (("wob_kN", "rpm"), np.full((result.sizes["wob_kN"], result.sizes["rpm"]), fidelity))
            result.attrs.update(fidelity=fidelity, confirmed=0, case_toml=dumps_case(case))
            result.attrs["wall_time"] = time.perf_counter() - started
            if out is not None:
                result.to_netcdf(folder / "map.nc", engine="h5netcdf")
            return result
        run_case = screen_case(case) if fidelity == "screen" else case
        cells_dir = "cells" if fidelity == "full" else "cells-screen"
        plans, facts, probes_, rows = _run_points(run_case, cells, folder / cells_dir, points is not None, duration,
                                                  starts, kick_time, kick_span, probes, window, forked,
                                                  until_settled, executor, workers, threads, progress, force)
        names = [str(s) for s in probes_[0].start.values]
        result = _assemble(rows, names, cells, points is None)
        confirmed: list[int] = []
        if fidelity == "screen" and confirm:
            confirmed = cells_to_confirm(result, cells, points is None)
            chosen = [cells[i] for i in confirmed]
            _, _, more, full_rows = _run_points(case, chosen, folder / "cells", points is not None, duration, starts,
                                                kick_time, kick_span, probes, window, forked, until_settled,
                                                executor, workers, threads, progress, force)
            rows.update(full_rows)
            probes_ += more
            result = _assemble(rows, names, cells, points is None)
        levels = np.array(["full" if fidelity == "full" or i in confirmed else "screen" for i in range(len(cells))])
        result["fidelity"] = (("wob_kN", "rpm") if points is None else ("point",), _cell_layout(result, cells, levels,
                                                                                              points is None))
        if margin:
            margins = [MarginPlan(point=plan, kick_time=t_kick, span=span, low=low, high=high,
                                  steps=int(margin_steps), settle=t_kick + (cap - t_kick) / 3, window=window)
                       for plan, (t_kick, span, cap) in zip(plans, facts)]
            execute(margins, executor, workers, threads, progress, force, desc="whirl margins")
            _add_margins(result, margins, cells, points is None, fidelity)
        result.attrs.update(wall_time=time.perf_counter() - started,
                            simulated_time=float(sum(p.attrs["simulated_time"] for p in probes_)),
                            cpu_time=float(sum(p.attrs["cpu_time"] for p in probes_)),
                            method="points", fidelity=fidelity, confirmed=len(confirmed), cells=len(cells),
                            duration=facts[0][2], kick_time=facts[0][0], case_toml=dumps_case(case),
                            screen_settings=repr(SCREEN_SETTINGS) if fidelity == "screen" else "")
        if out is not None:
            result.to_netcdf(folder / "map.nc", engine="h5netcdf")
        return result
    finally:
        if temporary is not None:
            temporary.cleanup()


def _refuse_foreign_map(path: Path, case: Case, force: bool) -> None:
    """A ``map.nc`` of another case is not written over unless ``force``
    (the same case's is: its cells are reused and the map made again)."""
    if not path.exists():
        return
    try:
        with xr.open_dataset(path, engine="h5netcdf") as old:
            same = old.attrs.get("case_toml") == dumps_case(case)
    except (OSError, ValueError, KeyError):
        same = False
    if not same and not force:
        raise ValueError(f"{path}: holds the map of another case; left untouched: choose another out folder, "
                         "or give force=True (--force) to overwrite it")


def _add_margins(result: xr.Dataset, margins: list[Any], cells: list[tuple], grid: bool, fidelity: str) -> None:
    """The margin bisections' records (``margin.json`` per cell) into the map,
    with the fidelity of their trials (``margin_fidelity``: a confirmed
    cell's margin is still the screen's, its trials are not re-run)."""
    import json

    found = [json.loads((m.folder / "margin.json").read_text()) for m in margins]
    if grid:
        dims = ("wob_kN", "rpm")
        where = {(c[1], c[2]): i for i, c in enumerate(cells)}
        order = [where[(r, w)] for w in result.wob_kN.values for r in result.rpm.values]
    else:
        dims, order = ("point",), list(range(len(cells)))
    shape = tuple(result.sizes[d] for d in dims)
    for name, key, long_name in (
            ("margin", "whirl_margin", "whirl margin: smallest backward kick ending in sustained backward whirl"),
            ("margin_low", "margin_low", "largest kick tried that did not whirl (the bracket's lower end)"),
            ("margin_high", "margin_high", "smallest kick tried that whirled (the bracket's upper end)")):
        values = np.array([float(found[i][name]) for i in order]).reshape(shape)
        result[key] = (dims, values, {"units": "1", "long_name": long_name + ", a fraction of the rolling speed"})
    result["margin_fidelity"] = (dims, np.full(shape, fidelity), {"long_name": "fidelity of the margin's trials"})
    result.attrs.update(margin_range=[margins[0].low, margins[0].high], margin_steps=margins[0].steps)
    # The trials' own simulated time (each forked from its cell's spin-up), in the map's total.
    from ..running.results import ResultFile

    extra = 0.0
    for m in margins:
        for trial in m.folder.glob("margin-*.nc"):
            with ResultFile(trial, None, (), {}, mode="r") as f:
                # a trial forks at the kick time; the margin's own spin-up (if any) counts whole
                extra += float(f.attrs()["simulated_time"]) - (0.0 if trial.stem == "margin-trunk" else m.kick_time)
    result.attrs["margin_simulated_time"] = extra


def _sweep_map(case: Case, rpms: tuple[float, ...], wobs: tuple[float, ...], starts: list[Any],
               duration: float | None, kick_time: float | None, kick_span: tuple[float, float] | None,
               probes: Sequence[float] | None, window: float, until_settled: bool | SettledStop, along: str,
               step_ramp: float | None, folder: Path, executor: cf.Executor | None, workers: int | None,
               threads: int | None, progress: bool, force: bool) -> xr.Dataset:
    """The map by continuation sweeps (see :func:`operating_map`)."""
    if along not in ("rpm", "wob_kN"):
        raise ValueError(f"along = {along!r} must be \"rpm\" or \"wob_kN\"")
    steps, rows_of = (rpms, wobs) if along == "rpm" else (wobs, rpms)
    if len(steps) < 2:
        raise ValueError(f"a sweep along {along} needs at least two values of {along}, got {list(steps)}")
    ramp = float(case.numerics.t_ramp if step_ramp is None else step_ramp)
    if not (math.isfinite(ramp) and ramp >= 0):
        raise ValueError(f"step_ramp = {step_ramp!r} s must be a finite number ≥ 0")
    plans = []
    for fixed in rows_of:
        for direction in DIRECTIONS:
            order = sorted(steps, reverse=direction == "down")
            cells = tuple((v, fixed) if along == "rpm" else (fixed, v) for v in order)
            first = replace(case, rpm=cells[0][0], wob_kN=cells[0][1])
            row = folder / (f"wob{fixed:g}" if along == "rpm" else f"rpm{fixed:g}")
            point, t_kick, _, cap = _plan(first, row, duration, starts, kick_time, kick_span, probes, True,
                                          until_settled)
            t_fork = t_kick if point.fork_time is None else point.fork_time
            plans.append(SweepPlan(folder=row, direction=direction, cells=cells, base=first, starts=point.starts,
                                   fork_time=t_fork, monitor=point.monitor, ramp=ramp,
                                   transient=ramp + 2.0 * case.torsional_travel_time, dwell=cap - t_fork))
    execute(plans, executor, workers, threads, progress, force, desc="operating map (sweeps)")
    names = [f"{name} {d}" for d in DIRECTIONS for name, _ in plans[0].starts]
    rows: dict[tuple[float, float, None], dict[str, dict[str, Any]]] = {}
    simulated = 0.0
    for plan in plans:
        simulated += plan.fork_time
        for name, _ in plan.starts:
            for row in branch_rows(plan.path(name), window):
                rows.setdefault((row["rpm"], row["wob_kN"], None), {})[f"{name} {plan.direction}"] = row
                simulated += row["simulated_time"]
    cells = [(None, r, w, {}) for w in wobs for r in rpms]
    result = _assemble(rows, names, cells, grid=True)
    result.attrs.update(simulated_time=simulated, method="sweep", along=along, step_ramp=ramp,
                        cells=len(cells), duration=plans[0].fork_time + plans[0].dwell,
                        kick_time=plans[0].fork_time, case_toml=dumps_case(case))
    return result


def screen_case(case: Case) -> Case:
    """The case at screening fidelity: :data:`SCREEN_SETTINGS` applied."""
    return apply_changes(case, SCREEN_SETTINGS)


def _run_points(case: Case, cells: list[tuple], folder: Path, listed: bool, duration: float | None,
                starts: list[Any], kick_time: float | None, kick_span: tuple[float, float] | None,
                probes: Sequence[float] | None, window: float, forked: bool, until_settled: bool | SettledStop,
                executor: cf.Executor | None, workers: int | None, threads: int | None, progress: bool,
                force: bool) -> tuple[list[Any], list[tuple], list[xr.Dataset], dict]:
    """Every cell as a whirl probe: (plans, (kick time, span, cap) per cell,
    probe Datasets, map rows keyed (rpm, wob_kN, point or None))."""
    plans, facts = [], []
    for k, r, w, changes in cells:
        cell_case = apply_changes(replace(case, rpm=r, wob_kN=w), changes) if changes else \
            replace(case, rpm=r, wob_kN=w)
        plan, t_kick, span, cap = _plan(cell_case, folder / cell_name(k, r, w), duration, starts, kick_time,
                                        kick_span, probes, forked, until_settled, "operating_map")
        plans.append(plan)
        facts.append((t_kick, span, cap))
    execute(plans, executor, workers, threads, progress, force, desc="operating map")
    probes_ = [collect_point(plan, t_kick + (cap - t_kick) / 3, window, t_kick, span, cap)
               for plan, (t_kick, span, cap) in zip(plans, facts)]
    names = [str(s) for s in probes_[0].start.values]
    rows = {(c[1], c[2], c[0] if listed else None): dict(zip(names, _rows_of_probe(p)))
            for c, p in zip(cells, probes_)}
    return plans, facts, probes_, rows


def cells_to_confirm(result: xr.Dataset, cells: list[tuple], grid: bool) -> list[int]:
    """The cells of a screening map that matter (indices into ``cells``):
    those whose starts disagree, those next to a change of class (a grid
    neighbour's worst class differs), and the worst."""
    if grid:
        where = {(float(r), float(w)): (j, i) for j, w in enumerate(result.wob_kN.values)
                 for i, r in enumerate(result.rpm.values)}
        at = [where[(c[1], c[2])] for c in cells]
        mode, disagree, worst = result.worst_mode.values, result.starts_disagree.values, result.worst_grms.values
        ny, nx = mode.shape
        out = []
        for k, (j, i) in enumerate(at):
            near = [(j + a, i + b) for a, b in ((0, 1), (0, -1), (1, 0), (-1, 0)) if 0 <= j + a < ny and 0 <= i + b < nx]
            if disagree[j, i] or any(mode[q] != mode[j, i] for q in near) or worst[j, i] == np.nanmax(worst):
                out.append(k)
        return out
    worst = result.worst_grms.values
    return [k for k in range(len(cells)) if result.starts_disagree.values[k] or worst[k] == np.nanmax(worst)]


def _cell_layout(result: xr.Dataset, cells: list[tuple], values: np.ndarray, grid: bool) -> np.ndarray:
    """Per-cell ``values`` (in ``cells`` order) laid out on the map's cell dims."""
    if not grid:
        return values
    out = np.empty((result.sizes["wob_kN"], result.sizes["rpm"]), dtype=values.dtype)
    rpm, wob = list(result.rpm.values), list(result.wob_kN.values)
    for c, v in zip(cells, values):
        out[wob.index(c[2]), rpm.index(c[1])] = v
    return out


def _rows_of_probe(probe: xr.Dataset) -> list[dict[str, Any]]:
    """The map's values of each start of one cell's probe."""
    worst = np.nanargmax(probe.grms.values, axis=1)
    shared = 0.0 if np.isnan(probe.attrs["fork_time"]) else float(probe.attrs["fork_time"])
    reached = "the static state" if np.isnan(probe.attrs["fork_time"]) else \
        f"forked from the cell's spin-up at {shared:.4g} s"
    return [{"mode": str(probe.bha_mode.values[s]), "grms": float(probe.grms_max.values[s]),
             "revolution_frequency": float(probe.revolution_frequency.values[s, k]),
             "contact_share": float(probe.contact_share.values[s, k]),
             **{name: float(probe[name].values[s]) for name in ("stick_slip", "analysed_from")},
             # Cells written before the stuck share was recorded have none.
             "stuck_share": float(probe["stuck_share"].values[s]) if "stuck_share" in probe else float("nan"),
             "stopped_at": float(probe.simulated_time.values[s]),
             "simulated_time": float(probe.simulated_time.values[s]) - shared,
             "stop_reason": str(probe.stop_reason.values[s]), "reached_from": reached,
             "bit_rpm_at_kick": float("nan") if str(probe.start.values[s]) == "quiet" else
             float(probe.attrs["bit_rpm_at_kick"]),
             "bit_turning_from": float(probe.attrs["bit_turning_from"])} for s, k in enumerate(worst)]


#: Starts whose GRMS differ by more than this factor sit on different attractors
#: even when they share a class: "irregular" covers a collar that touches the
#: wall now and then (hundredths of a g) and a violent whirl (tens of g), while
#: two starts on one attractor agree to within tens of per cent (the windows'
#: spread of a settled whirl, docs/maps.md).
GRMS_RATIO_DISAGREE = 10.0


def starts_disagree(modes: np.ndarray, grms: np.ndarray) -> np.ndarray:
    """Per cell (the last axis: starts), whether the answer depends on the
    start: the starts settle in different classes, or their GRMS (g) differ
    by more than :data:`GRMS_RATIO_DISAGREE` times (a start with no GRMS
    is left out of the ratio)."""
    classes = np.array([len(set(m)) > 1 for m in modes.reshape(-1, modes.shape[-1])]).reshape(modes.shape[:-1])
    finite = np.isfinite(grms)
    high = np.where(finite, grms, -np.inf).max(axis=-1)
    low = np.where(finite, grms, np.inf).min(axis=-1)
    return classes | (high > GRMS_RATIO_DISAGREE * low)


def _assemble(rows: dict[tuple[float, float, int | None], dict[str, dict[str, Any]]], names: list[str],
              cells: list[tuple], grid: bool) -> xr.Dataset:
    """The map's Dataset from ``rows[(rpm, wob_kN, point)][start] = values``."""
    if grid:
        rpms, wobs = sorted({c[1] for c in cells}), sorted({c[2] for c in cells})
        keys = [(r, w, None) for w in wobs for r in rpms]
        shape, dims = (len(wobs), len(rpms), len(names)), ("wob_kN", "rpm", "start")
        coords: dict[str, Any] = {"wob_kN": wobs, "rpm": rpms, "start": names}
    else:
        keys = [(c[1], c[2], c[0]) for c in cells]
        shape, dims = (len(cells), len(names)), ("point", "start")
        coords = {"point": np.arange(len(cells)), "start": names,
                  "rpm": ("point", [c[1] for c in cells]), "wob_kN": ("point", [c[2] for c in cells]),
                  "changes": ("point", [describe_changes(c[3]) for c in cells])}
    data = {}
    for name, (unit, long_name) in MAP_VARIABLES.items():
        values = np.array([[rows[key][start][name] for start in names] for key in keys]).reshape(shape)
        data[name] = (dims, values, {"units": unit, "long_name": long_name})
    result = xr.Dataset(data, coords=coords)
    grms = result.grms.values
    worst = np.nanargmax(grms, axis=-1)
    modes = result["mode"].values
    result["worst_start"] = (dims[:-1], np.array(names)[worst])
    result["worst_grms"] = (dims[:-1], np.nanmax(grms, axis=-1), {"units": "g"})
    result["worst_mode"] = (dims[:-1], np.take_along_axis(modes, worst[..., None], axis=-1)[..., 0])
    result["starts_disagree"] = (dims[:-1], starts_disagree(modes, grms).astype(np.int8))
    result.rpm.attrs["units"] = "rpm"
    result.wob_kN.attrs["units"] = "kN"
    return result


def format_map(result: xr.Dataset) -> str:
    """A table of an :func:`operating_map`: one line per cell and start."""
    width = max(len(str(s)) for s in result.start.values) + 2
    lines = [f"operating map: {result.attrs['cells']} cells, {result.sizes['start']} starts each; "
             f"{result.attrs['simulated_time']:.0f} s simulated in {result.attrs['wall_time']:.0f} s of wall time",
             f"{'rpm':>6}{'WOB kN':>8}  {'start':<{width}}{'mode':<28}{'GRMS g':>8}{'f_rev Hz':>9}{'contact':>8}"
             f"{'stick-slip':>11}{'stuck':>7}{'ended s':>9}  why"]
    flat = result.stack(cell=[d for d in result.dims if d != "start"]) if "point" not in result.dims else \
        result.rename({"point": "cell"})
    for c in range(flat.sizes["cell"]):
        cell = flat.isel(cell=c)
        for s, start in enumerate(cell.start.values):
            v = cell.isel(start=s)
            why = str(v.stop_reason.values)
            why = "settled" if why.startswith("settled") else ("cap" if why.startswith("reached") else why)
            lines.append(f"{float(cell.rpm):>6g}{float(cell.wob_kN):>8g}  {start:<{width}}{str(v['mode'].values):<28}"
                         f"{float(v.grms):>8.3f}{float(v.revolution_frequency):>9.2f}{float(v.contact_share):>8.2f}"
                         f"{float(v.stick_slip):>11.2f}{float(v.stuck_share):>7.0%}{float(v.stopped_at):>9.1f}  {why}")
        if "whirl_margin" in cell:
            lines.append(f"{'':>14}  whirl margin {float(cell.whirl_margin):.3g} x the rolling speed "
                         f"(bracket {float(cell.margin_low):.3g}–{float(cell.margin_high):.3g})")
        if int(cell.starts_disagree):
            lines.append(f"{'':>14}  -> the starts disagree: the answer depends on how the string is started")
        standing = _standing_kicks(cell)
        if standing:
            lines.append(f"{'':>14}  -> warning: {standing}")
    return "\n".join(lines)


def _standing_kicks(cell: xr.Dataset) -> str:
    """The warning for a cell whose kicks met a bit that hardly turned, or ''."""
    if "bit_rpm_at_kick" not in cell:
        return ""
    at = [float(v) for v in cell.bit_rpm_at_kick.values if math.isfinite(float(v))]
    if not at or not kick_met_standing_bit(at[0], float(cell.rpm)):
        return ""
    turning = float(cell.bit_turning_from.values[0])
    hint = f"; the quiet start's bit turns from {seconds(turning)}" if math.isfinite(turning) else ""
    return (f"the kicks met the bit at {at[0]:.2g} rpm: a BHA that hardly turns cannot be kicked into whirl, so "
            f"these kicked starts do not say whether it whirls once turning (kick later, --kick-time{hint})")
