"""Parameter studies: a base case plus a grid (or list) of changes, run on any
``concurrent.futures.Executor`` — a local process pool by default, or a Dask
cluster — restartable and fault-tolerant.

A study folder holds one result file per case (``<case_id>.nc``, see
:mod:`drillstring.results`) and ``index.csv`` with each case's parameters,
status, wall time, error and summary metrics. Running a study again skips
finished cases, resumes interrupted ones from their checkpoints and retries
failed ones; a case that fails is recorded with its error and does not stop
the others.

The seven studies of the seed paper ship as presets ``S1`` … ``S7``
(:data:`PRESETS`); each accepts a duration and a coarsening of its parameter
grid, and ``smoke()`` gives a version that runs end to end in minutes here.

Changes name Case fields by path: ``rpm``, ``wob_kN``, ``contact.mu_d``,
``stabilizers[0].distance_from_bit``, ``run.duration``; the key
``stabilizer`` sets the single stabilizer (a :class:`Stabilizer`, a dict of
its fields, or None for none).

A study can run every point from several starts (``starts``: the quiet start
and kicked ones, :mod:`drillstring.whirl`), so that its GRMS matrices and
regime maps show the worst attractor of each point and mark the points with
more than one (docs/whirl.md, docs/studies.md).
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import dataclasses
import itertools
import math
import os
import re
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..input import presets
from ..input.arguments import optional_count, raise_problems
from ..input.case import Case, Stabilizer
from ..input.casefile import dumps_case, load_case
from ..running.progress import job_progress
from .changes import apply_changes
from .runner import WAKE_EVERY, executor_for, file_status, refuse_foreign, release_executor, run_case, stop_workers
from .settling import SettledStop

__all__ = ["Study", "apply_changes", "run_study", "run_case", "read_index", "load_study", "PRESETS", "preset"]

INDEX = "index.csv"


def _slug(changes: dict[str, Any]) -> str:
    """A file-name-safe id of a change set, e.g. ``rpm100_wob_kN70``."""
    if not changes:
        return "base"

    def text(v: Any) -> str:
        if v is None:
            return "none"
        if isinstance(v, Stabilizer):
            return f"{v.distance_from_bit:g}m-{v.od * 1e3:g}mm"
        if isinstance(v, dict):
            return "-".join(text(x) for x in v.values())
        return f"{v:g}" if isinstance(v, float) else str(v)

    parts = [f"{re.sub(r'[^A-Za-z0-9]+', '_', k).strip('_')}{text(v)}" for k, v in changes.items()]
    return re.sub(r"[^A-Za-z0-9_.\-]+", "_", "_".join(parts))


# ----------------------------------------------------------------------------
# Studies


@dataclasses.dataclass(frozen=True)
class Study:
    """A base case and the changes that make each case of the study.

    Attributes:
        name: label (folder names, reports).
        base: the case every change applies to.
        axes: (path, values) pairs; the cases are their Cartesian product.
        variants: explicit change sets (used instead of ``axes`` when given).
        duration: simulated time of every case, s (None: ``base.run.duration``).
        description: what the study is for.
        outputs: what to look at (from the paper's study).
        starts: run every point from each of these starts (names of
            :data:`drillstring.whirl.START_KINDS`); empty: the case as it is.
        kick_time: time of the kicked starts' kicks, s (None: the default of
            :func:`drillstring.whirl.default_kick_time`).
    """

    name: str
    base: Case
    axes: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    variants: tuple[dict[str, Any], ...] = ()
    duration: float | None = None
    description: str = ""
    outputs: str = ""
    starts: tuple[str, ...] = ()
    kick_time: float | None = None

    def changes(self) -> list[dict[str, Any]]:
        """The change set of every case, in order (a ``stabilizer`` given as
        a dict of its fields becomes a :class:`Stabilizer`)."""
        if self.variants:
            sets = [dict(v) for v in self.variants]
        elif not self.axes:
            sets = [{}]
        else:
            paths = [p for p, _ in self.axes]
            sets = [dict(zip(paths, combo)) for combo in itertools.product(*(v for _, v in self.axes))]
        for changes in sets:
            if isinstance(changes.get("stabilizer"), dict):
                try:
                    changes["stabilizer"] = Stabilizer(**changes["stabilizer"])
                except TypeError as e:
                    raise ValueError(f"study {self.name}: stabilizer = {changes['stabilizer']!r}: {e}") from None
        return sets

    def cases(self) -> list[tuple[str, dict[str, Any], Case]]:
        """(case id, changes, case) of every case; ids are unique file names."""
        from .whirl import start_cases

        out, seen = [], set()
        for point in self.changes():
            case = apply_changes(self.base, point)
            if self.duration is not None:
                case = dataclasses.replace(case, run=dataclasses.replace(case.run, duration=self.duration))
            if self.starts:
                variants = [({**point, "start": name}, c)
                            for name, c in start_cases(case, self.starts, self.kick_time)]
            else:
                variants = [(point, case)]
            for changes, variant in variants:
                case_id = _slug(changes)
                if case_id in seen:
                    raise ValueError(f"study {self.name}: two cases share the id {case_id}")
                seen.add(case_id)
                out.append((case_id, changes, variant))
        return out

    def with_starts(self, starts: Sequence[str], kick_time: float | None = None) -> Study:
        """The same study with every point run from each of `starts`."""
        return dataclasses.replace(self, starts=tuple(starts), kick_time=kick_time)

    def with_duration(self, duration: float) -> Study:
        """The same study with every case running `duration` s."""
        return dataclasses.replace(self, duration=float(duration))

    def coarsened(self, keep: int = 2) -> Study:
        """The study on a coarser parameter grid: at most `keep` values per
        axis (first and last, then evenly spread) or `keep` variants."""
        def thin(values: Sequence[Any]) -> tuple[Any, ...]:
            if len(values) <= keep:
                return tuple(values)
            idx = sorted({round(i * (len(values) - 1) / (keep - 1)) for i in range(keep)}) if keep > 1 else [0]
            return tuple(values[i] for i in idx)

        return dataclasses.replace(self, axes=tuple((p, thin(v)) for p, v in self.axes),
                                   variants=thin(self.variants) if self.variants else ())

    def smoke(self, duration: float = 0.02) -> Study:
        """A version that runs end to end in minutes: two cases per axis,
        `duration` s each with a start-up ramp of a quarter of it."""
        base = dataclasses.replace(
            self.base, numerics=dataclasses.replace(self.base.numerics, t_ramp=duration / 4),
            run=dataclasses.replace(self.base.run, duration=duration, probe_rate=1000.0, snapshot_rate=100.0))
        kick_time = duration / 2 if self.starts else self.kick_time
        return dataclasses.replace(self.coarsened(2), base=base, duration=duration, kick_time=kick_time)


# ----------------------------------------------------------------------------
# The paper's studies (Section 3 of the seed paper; docs/studies.md)

FULL_GAUGE = 0.239  # m
UNDER_GAUGE = 0.231  # m
PAPER_DURATION = 120.0  # s: 60 s to settle, then six 10 s GRMS windows
# Lateral acceleration is taken at several places along the BHA (STUDIES.md):
# probes this far above the bit, m (3 m is the field vibration sub).
BHA_PROBES = (3.0, 10.0, 20.0, 30.0, 50.0, 100.0, 150.0, 200.0)


def _paper(rpm: float = 100.0, wob_kN: float = 70.0, stabilizer: Stabilizer | None = None) -> Case:
    case = presets.paper_bha(rpm=rpm, wob_kN=wob_kN, stabilizer=stabilizer)
    return dataclasses.replace(case, run=dataclasses.replace(case.run, duration=PAPER_DURATION,
                                                             probes=BHA_PROBES))


def _s7_variants() -> tuple[dict[str, Any], ...]:
    points = [(40, 50), (40, 150), (60, 110), (100, 50), (100, 70), (100, 150)]
    stabilizers: list[Stabilizer | None] = [None]
    for od in (UNDER_GAUGE, FULL_GAUGE):
        stabilizers += [Stabilizer(d, 1.0, od) for d in (10.0, 15.0, 20.0, 30.0)]
    return tuple({"rpm": float(r), "wob_kN": float(w), "stabilizer": s} for (r, w), s in
                 itertools.product(points, stabilizers))


def _presets() -> dict[str, Study]:
    s1 = presets.uniform_pipe(rpm=40.0, wob_kN=50.0)
    s1 = dataclasses.replace(s1, run=dataclasses.replace(s1.run, duration=PAPER_DURATION, probes=BHA_PROBES))
    return {
        "S1": Study("S1 uniform-pipe", s1, description="Section 3.2: helical buckling of a uniform pipe string",
                    outputs="σ_b and R along the string; X, Y 10 m above the bit and the ESD of Y; 3-D shape; "
                            "critical helical buckling load"),
        "S2": Study("S2 rpm-sweep", _paper(wob_kN=50.0), axes=(("rpm", (40.0, 60.0, 80.0, 100.0)),),
                    description="Section 3.3: rotary speed at 50 kN",
                    outputs="v_t space-time map; a_r of the lower 1000 m; σ_b and R maps; displacement and "
                            "relative contact speed 10 m above the bit"),
        "S3": Study("S3 wob-sweep", _paper(), variants=tuple(
                        [{"rpm": 60.0, "wob_kN": w} for w in (70.0, 90.0, 110.0, 130.0)]
                        + [{"rpm": 100.0, "wob_kN": w} for w in (50.0, 70.0, 110.0, 130.0, 170.0)]),
                    description="Section 3.4: WOB at 60 and 100 rpm",
                    outputs="as S2, plus the ESD 10 m above the bit, orbits, σ_b maps, critical buckling load"),
        "S4": Study("S4 stabilizer-position", _paper(stabilizer=Stabilizer(15.0, 1.0, FULL_GAUGE)),
                    axes=(("stabilizers[0].distance_from_bit", (10.0, 15.0, 20.0, 25.0, 30.0)),),
                    description="Section 3.5: full-gauge stabilizer position at 100 rpm, 70 kN",
                    outputs="v_t and a_r maps; stabilizer displacement and orbit"),
        "S5": Study("S5 stabilizer-size", _paper(stabilizer=Stabilizer(15.0, 1.0, FULL_GAUGE)),
                    axes=(("stabilizers[0].od", (0.235, 0.231, 0.220, 0.200)),),
                    description="Section 3.5: stabilizer OD at 15 m, 100 rpm, 70 kN",
                    outputs="as S4, plus ESD of the stabilizer and of the collar 15 m above it; σ_b maps"),
        "S6": Study("S6 under-gauge-position", _paper(stabilizer=Stabilizer(15.0, 1.0, UNDER_GAUGE)),
                    axes=(("stabilizers[0].distance_from_bit", (10.0, 15.0, 20.0, 25.0, 30.0)),),
                    description="Section 3.5: under-gauge (0.231 m) stabilizer position",
                    outputs="as S4"),
        "S7": Study("S7 grms-matrix", _paper(), variants=_s7_variants(),
                    description="Section 3.5, Tables 3 and 4: GRMS for six operating points × no, "
                                "under-gauge and full-gauge stabilizers at 10, 15, 20, 30 m",
                    outputs="one GRMS table, stabilizer-free as the baseline"),
    }


PRESETS: dict[str, Study] = _presets()


def preset(name: str) -> Study:
    """A preset study by id (``S1`` … ``S7``, case-insensitive) or full name."""
    for key, study in PRESETS.items():
        if name.upper() == key or name == study.name or name == study.name.split(" ", 1)[-1]:
            return study
    raise ValueError(f"study preset {name!r} is not one of {', '.join(PRESETS)}")


def load_study(path: str | os.PathLike[str]) -> Study:
    """A study from a TOML file::

        [study]
        name = "rpm-wob"
        base = "paper_bha.toml"     # case file, relative to this file
        duration = 30.0             # s, optional
        starts = ["quiet", "backward"]  # optional: every point from each start
        kick_time = 12.0            # s, optional: time of the kicked starts' kicks
        [axes]                      # Cartesian product ...
        rpm = [60.0, 100.0]
        wob_kN = [50.0, 70.0]
        # ... or explicit variants:  [[variants]]  rpm = 60.0  wob_kN = 90.0
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: TOML syntax error: {e}") from None
    unknown = set(data) - {"study", "axes", "variants"}
    if unknown:
        raise ValueError(f"{path}: unknown table(s) {', '.join(sorted(unknown))} (tables: study, axes, variants)")
    head = data.get("study", {})
    if not isinstance(head, dict) or not isinstance(data.get("axes", {}), dict):
        raise ValueError(f"{path}: [study] and [axes] must be tables")
    variants = data.get("variants", [])
    if not isinstance(variants, list) or not all(isinstance(v, dict) for v in variants):
        raise ValueError(f"{path}: variants must be an array of tables ([[variants]])")
    if "base" not in head:
        raise ValueError(f"{path}: study.base must name the base case file")
    base = load_case(path.parent / head["base"])
    axes = tuple((k, tuple(v if isinstance(v, list) else [v])) for k, v in data.get("axes", {}).items())
    unknown = set(head) - {"name", "base", "duration", "description", "starts", "kick_time"}
    if unknown:
        raise ValueError(f"{path}: unknown key(s) in [study]: {', '.join(sorted(unknown))} "
                         "(keys: name, base, duration, description, starts, kick_time)")
    starts = head.get("starts", [])
    if not isinstance(starts, list) or not all(isinstance(x, str) for x in starts):
        raise ValueError(f"{path}: study.starts = {starts!r} must be a list of start names")
    study = Study(head.get("name", path.stem), base, axes=axes, variants=tuple(variants),
                  duration=head.get("duration"), description=head.get("description", ""),
                  starts=tuple(starts), kick_time=head.get("kick_time"))
    study.cases()  # validates every change now, before anything runs
    return study


# ----------------------------------------------------------------------------
# Running


def run_study(
    study: Study,
    out_dir: str | os.PathLike[str],
    workers: int | None = None,
    executor: cf.Executor | None = None,
    dask: Any = None,
    threads: int | None = None,
    progress: bool = True,
    starts: Sequence[str] | None = None,
    force: bool = False,
    until_settled: bool | SettledStop = False,
    fidelity: str = "full",
    confirm: bool = False,
) -> list[dict[str, Any]]:
    """Runs every case of `study` not yet finished into `out_dir`.

    Args:
        study: the study.
        out_dir: study folder (created); one ``<case_id>.nc`` per case and ``index.csv``.
        workers: cases at once (default: ⌊cores / 2⌋, at least 1).
        executor: any ``concurrent.futures.Executor`` to use instead.
        dask: a ``dask.distributed.Client``, a scheduler address, or
            ``"local"`` for a ``LocalCluster`` of `workers` processes.
        threads: solver threads per case (default: cores / workers, ≥ 1).
        progress: one progress bar over the cases.
        starts: run every point from each of these starts
            (:meth:`Study.with_starts`; default the study's own).
        force: overwrite result files in ``out_dir`` that hold another
            case's results (without it they are refused, and left untouched).
        until_settled: with starts, run the study as an operating map of its
            points (:func:`drillstring.operating_map`, docs/maps.md): every
            start stops once its motion has settled (or at the duration), and
            its values are the map's, over the settled interval, instead of
            the GRMS windows after 60 s of the paper's rule (a
            :class:`~drillstring.studies.settling.SettledStop`: that criterion
            instead of the default). The folder then holds ``cells/`` and
            ``map.nc``; the study report draws the map.
        fidelity, confirm: with ``until_settled``, the map's screening
            fidelity and its confirmation at full fidelity of the points that
            matter (:func:`drillstring.operating_map`).

    Returns:
        The index rows (also written to ``index.csv`` after every case).
    """
    if not isinstance(study, Study):
        raise TypeError(f"run_study: study must be a drillstring.studies.Study, not {type(study).__name__} "
                        "(a preset: drillstring.studies.preset(name); a study file: load_study(path))")
    raise_problems("run_study", [optional_count("workers", workers), optional_count("threads", threads, minimum=0)])
    if starts is not None:
        study = study.with_starts(starts, study.kick_time)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cores = os.cpu_count() or 1
    workers = max(1, cores // 2) if workers is None else int(workers)
    threads = max(1, cores // workers) if threads is None else int(threads)
    cases = study.cases()
    refuse_foreign([(dumps_case(case), str(out / f"{cid}.nc")) for cid, _, case in cases], force)
    _write_meta(out, study, cases)
    rows = {cid: _row(cid, changes, "pending") for cid, changes, _ in cases}
    for cid, row in _read_rows(out / INDEX).items():
        if cid in rows and row.get("status") == "complete":
            rows[cid] = row
    closer = None
    if executor is None:
        executor, closer = executor_for(workers, dask)
        own = True
    else:
        own = False
    if until_settled:
        if not study.starts:
            raise ValueError("run_study: until_settled = True needs starts (the settled stop and the map's values "
                             "are those of a whirl probe's starts): give starts, e.g. [\"quiet\", \"backward\"]")
        try:
            _run_points_on_map(study, out, cases, rows, executor, workers, threads, progress, force,
                               until_settled, fidelity, confirm)
        except BaseException:
            if own:
                stop_workers(executor)
            raise
        finally:
            release_executor(executor, own, closer)
            _write_rows(out / INDEX, [rows[c] for c, _, _ in cases])
        return [rows[c] for c, _, _ in cases]
    if study.starts:
        try:
            _run_points_with_starts(study, out, cases, rows, executor, workers, threads, progress)
        except BaseException:
            if own:
                stop_workers(executor)
            raise
        finally:
            release_executor(executor, own, closer)
        _write_rows(out / INDEX, [rows[c] for c, _, _ in cases])
        return [rows[c] for c, _, _ in cases]
    todo = [(cid, case) for cid, _, case in cases
            if not (rows[cid].get("status") == "complete"
                    and file_status(str(out / f"{cid}.nc"), dumps_case(case)) == "complete")]
    bar = job_progress(len(cases), study.name, "case", progress, initial=len(cases) - len(todo))
    interrupted = False
    try:
        futures = {executor.submit(run_case, dumps_case(case), str(out / f"{cid}.nc"), threads): cid
                   for cid, case in todo}
        remaining = set(futures)
        while remaining:
            # Woken every second, as the map engine's wait (runner.WAKE_EVERY).
            done, remaining = cf.wait(remaining, timeout=WAKE_EVERY, return_when=cf.FIRST_COMPLETED)
            for future in done:
                cid = futures[future]
                try:
                    summary = future.result()
                    rows[cid].update(summary, status="complete", error="")
                except Exception as e:  # a failed case is recorded; the others go on
                    rows[cid].update(status="failed", error=f"{type(e).__name__}: {e}".replace("\n", " "))
                _write_rows(out / INDEX, [rows[c] for c, _, _ in cases])
                bar.update(1)
    except BaseException:
        interrupted = True
        for future in futures:
            future.cancel()  # queued cases do not start; running ones checkpoint and stop
        if own:
            stop_workers(executor)
        raise
    finally:
        bar.close()
        if own:
            executor.shutdown(wait=not interrupted)
        for thing in closer or ():
            thing.close()
    _write_rows(out / INDEX, [rows[c] for c, _, _ in cases])
    return [rows[c] for c, _, _ in cases]


def _run_points_with_starts(study: Study, out: Path, cases: list[tuple[str, dict[str, Any], Case]],
                            rows: dict[str, dict[str, Any]], executor: cf.Executor, workers: int, threads: int,
                            progress: bool) -> None:
    """A study's points from several starts on the whirl probes' engine: each
    point's string spun up once to the kick time (``<point>-trunk.nc``) and
    its starts forked from it, bit for bit the runs they replace
    (docs/maps.md); every start runs its full duration, so that the GRMS
    windows are the study's own rule. A failed start is recorded and the
    others go on."""
    from ..output.study_summary import summarize_case
    from .engine import TRUNK, PointPlan, execute, fork_time

    points: dict[str, tuple[dict[str, Any], list[tuple[str, Case, str]]]] = {}
    for cid, changes, case in cases:
        point = {k: v for k, v in changes.items() if k != "start"}
        points.setdefault(_slug(point), (point, []))[1].append((str(changes["start"]), case, cid))
    plans = []
    for slug, (point, starts) in points.items():
        base = apply_changes(study.base, point)
        if study.duration is not None:
            base = dataclasses.replace(base, run=dataclasses.replace(base.run, duration=study.duration))
        named = tuple((name, case) for name, case, _ in starts)
        stems = {name: cid for name, _, cid in starts} | {TRUNK: f"{slug}-trunk"}
        plans.append(PointPlan(folder=out, base=base, starts=named, fork_time=fork_time(base, list(named)),
                               monitor=None, stems=stems))

    def done(plan: PointPlan, k: int, error: BaseException | None) -> None:
        name = plan.starts[k][0]
        cid = plan.stems[name]
        if error is None:
            rows[cid].update(summarize_case(plan.path(name)), status="complete", error="")
        else:
            rows[cid].update(status="failed", error=f"{type(error).__name__}: {error}".replace("\n", " "))
        _write_rows(out / INDEX, [rows[c] for c, _, _ in cases])

    execute(plans, executor, workers, threads, progress, force=True, desc=study.name, on_done=done)


def operating_points(study: Study) -> tuple[list[tuple[float, float, dict[str, Any]]], dict[str, tuple[int, str]]]:
    """A study's cases as the points of an operating map: ``(rpm, wob_kN,
    other changes)`` per distinct point (rpm and WOB those of the point's
    case, changed or the base's), and per case id its (point index, start)."""
    points: list[tuple[float, float, dict[str, Any]]] = []
    index: dict[tuple[float, float, str], int] = {}
    where: dict[str, tuple[int, str]] = {}
    for cid, changes, case in study.cases():
        rest = {k: v for k, v in changes.items() if k not in ("start", "rpm", "wob_kN")}
        key = (float(case.rpm), float(case.wob_kN), _slug(rest))
        if key not in index:
            index[key] = len(points)
            points.append((key[0], key[1], rest))
        where[cid] = (index[key], str(changes.get("start", "")))
    return points, where


def _run_points_on_map(study: Study, out: Path, cases: list[tuple[str, dict[str, Any], Case]],
                       rows: dict[str, dict[str, Any]], executor: cf.Executor, workers: int, threads: int,
                       progress: bool, force: bool, until_settled: bool | SettledStop, fidelity: str,
                       confirm: bool) -> None:
    """A study's points from its starts as an operating map (``until_settled``):
    forked starts, each stopped once settled; the index rows take the map's
    values. A failed start stops the map (finished starts are kept and reused
    when the study is run again)."""
    from .maps import cell_name, operating_map

    points, where = operating_points(study)
    base = study.base
    if study.duration is not None:
        base = dataclasses.replace(base, run=dataclasses.replace(base.run, duration=study.duration))
    result = operating_map(base, points=points, starts=study.starts, kick_time=study.kick_time,
                           until_settled=until_settled, fidelity=fidelity, confirm=confirm, executor=executor,
                           workers=workers, threads=threads, out=out, progress=progress, force=force)
    for cid, _, _ in cases:
        k, start = where[cid]
        value = result.isel(point=k).sel(start=start)
        level = str(result.fidelity.values[k])
        rpm, wob, _ = points[k]
        rows[cid].update(
            status="complete", error="", grms_max=float(value.grms), mode=str(value["mode"].values),
            revolution_frequency_Hz=float(value.revolution_frequency), contact_share=float(value.contact_share),
            stick_slip=float(value.stick_slip), stuck_share=float(value.stuck_share),
            stopped_at_s=float(value.stopped_at), analysed_from_s=float(value.analysed_from),
            stop_reason=str(value.stop_reason.values), fidelity=level,
            result_file=f"{'cells' if level == 'full' else 'cells-screen'}/{cell_name(k, rpm, wob)}/{start}.nc")


def _jsonable(value: Any) -> Any:
    if isinstance(value, Stabilizer):
        return dataclasses.asdict(value)
    return value


def _write_meta(out: Path, study: Study, cases: list[tuple[str, dict[str, Any], Case]]) -> None:
    """study.json: what the study is, for reports made from the folder alone."""
    import json

    meta = {"name": study.name, "description": study.description, "outputs": study.outputs,
            "duration": study.duration, "starts": list(study.starts), "kick_time": study.kick_time,
            "cases": [{"case_id": cid, "changes": {k: _jsonable(v) for k, v in ch.items()}} for cid, ch, _ in cases]}
    (out / "study.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")


def _row(case_id: str, changes: dict[str, Any], status: str) -> dict[str, Any]:
    row: dict[str, Any] = {"case_id": case_id}
    for k, v in changes.items():
        if k == "stabilizer":
            row["stabilizer_distance_from_bit"] = "" if v is None else v.distance_from_bit
            row["stabilizer_od"] = "" if v is None else v.od
        else:
            row[k] = v
    row.update(status=status, error="")
    return row


def _write_rows(path: Path, rows: list[dict[str, Any]]) -> None:
    """Writes the index atomically (a reader never sees half a file)."""
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def _read_rows(path: Path) -> dict[str, dict[str, Any]]:
    if not path.exists():
        return {}
    with open(path, newline="", encoding="utf-8") as f:
        return {row["case_id"]: {k: _number(v) for k, v in row.items()} for row in csv.DictReader(f)}


def _number(text: str) -> Any:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return text
    return value if math.isfinite(value) or text.lower() in ("nan", "inf", "-inf") else text


def read_index(out_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a study folder's ``index.csv`` (numbers as floats)."""
    return list(_read_rows(Path(out_dir) / INDEX).values())

