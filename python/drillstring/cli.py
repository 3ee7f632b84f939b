"""The ``drillstring`` command line.

- ``drillstring run [CASE.toml | --preset NAME]`` runs a case, streaming its
  result to a NetCDF file, and prints a summary. With no arguments it runs the
  built-in default: the paper's Table 2 string at 100 rpm and 70 kN with a
  5 s start-up ramp for 60 s of simulated time (about a minute here).
- ``drillstring info CASE.toml`` prints what the case is before running it.
- ``drillstring probe [CASE.toml | --preset NAME]`` runs an operating point
  from the quiet start and from kicked starts and says which whirl states it
  can settle in (docs/whirl.md).
- ``drillstring map [CASE.toml | --preset NAME] --rpm ... --wob ...`` runs
  the rpm–WOB operating map from quiet and kicked starts (docs/maps.md).
- ``drillstring resume FILE`` continues an interrupted or finished run.
- ``drillstring report RESULT [--out DIR]`` writes the standard figures,
  ``report.md`` and ``report.html`` of a result file.
- ``drillstring study PRESET|STUDY.toml`` runs a parameter study (the paper's
  S1–S7 or a study file) on a local process pool or a Dask cluster;
  ``drillstring study-report DIR`` summarizes a study folder.

Exit codes: 0 success, 1 the simulation failed, 2 bad input or usage,
130 interrupted by Ctrl-C (SIGINT), 143 terminated by SIGTERM (``kill``, a batch
scheduler); after either the file holds a checkpoint to resume from.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import signal
import sys
import textwrap
import time
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from . import formulas
from ._core import SimulationError
from ._version import __version__
from .input import presets
from .input.case import Case
from .input.casefile import dumps_case, load_case, with_settings
from .output.summary import format_summary, summarize
from .running.simulate import Terminated, resume, sigterm_as_interrupt, simulate
from .running.solver import Solver
from .text import metres, seconds

DEFAULT_PRESET = "paper-bha"
DEFAULT_DURATION = 60.0  # s: the BHA buckles, whirls and reaches the wall after ~10 s
DEFAULT_RAMP = 5.0  # s, at most half the duration when --duration shortens the run
LONG_RUN_HOURS = 1.0  # info warns when its estimate exceeds this


def _say(args: argparse.Namespace, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text, flush=True)


def _case_of(args: argparse.Namespace) -> tuple[Case, str]:
    """The case named by CASE.toml or --preset (default: the built-in default
    run), with --set, --rpm, --wob, --duration and --ramp applied, and its name.

    A --duration shorter than twice the case's start-up ramp shortens the ramp
    to half the duration (unless --ramp says otherwise), so that any preset
    fits a short run; the built-in default run has a 5 s ramp and 60 s.
    """
    if args.case is not None and getattr(args, "preset", None) is not None:
        raise ValueError("give either CASE.toml or --preset, not both")
    if args.case is not None:
        _check_case_file(args.case)
        case, name = load_case(args.case), Path(args.case).stem
    else:
        name = getattr(args, "preset", None) or DEFAULT_PRESET
        case = presets.PRESETS[name]()
        if getattr(args, "preset", None) is None:  # the built-in default run
            case = replace(case, run=replace(case.run, duration=DEFAULT_DURATION))
    if getattr(args, "bha", None):
        from .input import bha

        case = bha.read_csv(args.bha, base=case)
        if args.case is None and getattr(args, "preset", None) is None:
            name = Path(args.bha).stem
    if getattr(args, "set", None):
        case = with_settings(case, args.set)
    changes = {}
    if getattr(args, "rpm", None) is not None:
        changes["rpm"] = args.rpm
    if getattr(args, "wob", None) is not None:
        changes["wob_kN"] = args.wob
    duration = getattr(args, "duration", None)
    ramp = getattr(args, "ramp", None)
    numerics, run = case.numerics, case.run
    if duration is not None:
        run = replace(run, duration=duration)
        if ramp is None and numerics.t_ramp >= duration / 2:
            ramp = duration / 2
            print(f"drillstring: note: start-up ramp shortened to {ramp:g} s (half of --duration {duration:g} s; "
                  "--ramp sets it)", file=sys.stderr)
    if ramp is not None:
        numerics = replace(numerics, t_ramp=ramp)
    # One replace, so that the new duration and ramp are validated together.
    return replace(case, numerics=numerics, run=run, **changes), name


def _check_case_file(path: str) -> None:
    """A clear error for a CASE argument that is no file; a preset's name
    given as a file gets the option that means it."""
    if Path(path).is_file():
        return
    what = "is a directory, not a case file" if Path(path).is_dir() else "no such case file"
    hint = f"; the built-in case of that name is --preset {path}" if path in presets.PRESETS else ""
    raise ValueError(f"CASE = {path!r}: {what}{hint} (drillstring presets lists the built-in cases)")


def _probe(args: argparse.Namespace) -> int:
    from .studies import whirl

    case, name = _case_of(args)
    starts = [s.strip() for s in args.starts.split(",") if s.strip()]
    duration = case.run.duration
    out = args.out or f"{name}-probe"
    _check_probe_table(Path(out) / "probe.nc", case, args.force)
    _say(args, f"drillstring {__version__}: whirl probe of {name}, {case.rpm:g} rpm, {case.wob_kN:g} kN, "
               f"starts {', '.join(starts)}, {duration:g} s each -> {out}/")
    result = whirl.whirl_probe(case, duration=duration, starts=starts, settle=args.settle,
                               kick_time=args.kick_time, workers=args.workers, threads=args.threads,
                               out=out, progress=not args.quiet, force=args.force,
                               until_settled=not args.no_settled_stop)
    result.to_netcdf(Path(out) / "probe.nc", engine="h5netcdf")
    print(whirl.format_probe(result))
    if args.figure:
        from .output.plots import probe_orbits

        probe_orbits(result, path=args.figure)
        _say(args, f"orbits in {args.figure}")
    return 0


def _numbers(option: str, text: str | None, unit: str) -> list[float] | None:
    """A comma-separated list of numbers, or a message naming the option."""
    if text is None:
        return None
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{option} {text!r} must be comma-separated numbers ({unit})") from None


def _map(args: argparse.Namespace) -> int:
    from .studies import maps

    case, name = _case_of(args)
    starts = [s.strip() for s in args.starts.split(",") if s.strip()]
    rpm, wob = _numbers("--rpm", args.rpm_list, "rpm"), _numbers("--wob", args.wob_list, "kN")
    points = None
    if args.points is not None:
        if rpm is not None or wob is not None:
            raise ValueError("give --rpm and --wob (a grid) or --points, not both")
        try:
            points = [tuple(float(v) for v in p.split(":")) for p in args.points.split(",") if p.strip()]
        except ValueError:
            raise ValueError(f"--points {args.points!r} must be comma-separated RPM:WOB pairs (e.g. 60:110,100:70)") \
                from None
        if any(len(p) != 2 for p in points):
            raise ValueError(f"--points {args.points!r} must be comma-separated RPM:WOB pairs (e.g. 60:110,100:70)")
    elif rpm is None or wob is None:
        raise ValueError("map needs --rpm and --wob (comma-separated lists), or --points")
    out = args.out or f"{name}-map"
    cells = len(points) if points is not None else len(rpm) * len(wob)
    _say(args, f"drillstring {__version__}: operating map of {name}, {cells} cells, starts {', '.join(starts)}, "
               f"at most {case.run.duration:g} s each -> {out}/")
    from .studies.runner import executor_for, release_executor

    executor, closer = executor_for(args.workers or 2, args.dask) if args.dask else (None, None)
    try:
        result = maps.operating_map(case, rpm=rpm, wob_kN=wob, points=points, starts=starts,
                                    kick_time=args.kick_time, until_settled=not args.no_settled_stop,
                                    method=args.method, along="wob_kN" if args.along == "wob" else "rpm",
                                    margin=args.margin, fidelity=args.fidelity, confirm=args.confirm,
                                    executor=executor, workers=args.workers, threads=args.threads, out=out,
                                    progress=not args.quiet, force=args.force)
    finally:
        release_executor(executor, False, closer)  # closes the Dask client and cluster, if any
    print(maps.format_map(result))
    if args.figure:
        from .output.plots import operating_map

        operating_map(result, path=args.figure)
        _say(args, f"map in {args.figure}")
    return 0


def _run(args: argparse.Namespace) -> int:
    case, name = _case_of(args)
    duration = case.run.duration
    out = args.out or f"{name}.nc"
    _check_output(out, args.force)
    for warning in case.warnings():
        print(f"drillstring: warning: {warning}", file=sys.stderr)
    _say(args, f"drillstring {__version__}: {name}, {case.rpm:g} rpm, {case.wob_kN:g} kN, "
               f"{duration:g} s simulated (start-up ramp {case.numerics.t_ramp:g} s) -> {out}")
    result = simulate(case, duration, probes=case.run.probes, probe_rate=case.run.probe_rate,
                      snapshot_rate=case.run.snapshot_rate, path=out, progress=not args.quiet,
                      threads=args.threads, checkpoint_every=case.run.checkpoint_every)
    _report(args, result, case)
    return 0


def _check_probe_table(path: Path, case: Case, force: bool) -> None:
    """Refuse to write a probe's table over another case's (unless ``force``)."""
    if not path.exists():
        return
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as table:
            same = table.drillstring.case == case
    except (OSError, ValueError, KeyError):
        same = False
    if same:
        return
    if not force:
        raise ValueError(f"{path}: holds another probe's table; left untouched: choose another --out, "
                         "or give --force to overwrite")
    print(f"drillstring: --force: overwriting {path}", file=sys.stderr)


def _check_output(out: str, force: bool) -> None:
    """Refuse to write over any existing file unless ``force`` (then say so)."""
    path = Path(out)
    if not path.exists():
        return
    if path.is_dir():
        raise ValueError(f"--out {out}: is a directory, not a result file")
    if not force:
        from .running.results import ResultFile

        try:
            with ResultFile(out, None, (), {}, mode="r") as f:
                status = f.attrs().get("status")
        except (ValueError, OSError):
            status = None
        if status in ("running", "interrupted"):
            what = f"holds an unfinished run (status {status}); continue it with 'drillstring resume {out}'"
        elif status is not None:
            what = f"holds a {status} result"
        else:
            what = "exists and is not a drillstring result file"
        raise ValueError(f"--out {out} {what}; it is left untouched: choose another --out, "
                         f"or give --force to overwrite it")
    print(f"drillstring: --force: overwriting {out}", file=sys.stderr)


@contextlib.contextmanager
def _signals_noted() -> Any:
    """Once a run is complete its file is whole: a Ctrl-C or SIGTERM while
    its summary is printed is noted, not obeyed — the summary is printed
    whole and the exit code stays 0 (the work asked for is done)."""
    got: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    old = {s: signal.signal(s, lambda signum, frame: got.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        if got:
            print(f"drillstring: {signal.Signals(got[0]).name} after the run was complete: nothing was lost",
                  file=sys.stderr)


def _report(args: argparse.Namespace, result, case: Case) -> None:
    """The summary of a completed run (a signal meanwhile is noted, see :func:`_signals_noted`)."""
    with _signals_noted():
        _say(args, format_summary(summarize(result), torsional_travel_time=case.torsional_travel_time))
        _say(args, f"wall time {result.attrs['wall_time']:.1f} s, {result.attrs['solver_accepted']} steps, "
                   f"{result.attrs['solver_rejected']} rejected; result in {result.encoding.get('source', '')}")


def _modes(args: argparse.Namespace) -> int:
    import warnings

    from .analysis import modal

    case, name = _case_of(args)
    if args.regenerative:
        # Axial and torsional only: the straight string's lateral buckling does not enter.
        return _regenerative(args, case, modal)
    note = modal.straight_state_warning(case)
    if note is not None and not args.buckling:
        print(f"drillstring: warning: {note}", file=sys.stderr)
    with warnings.catch_warnings():  # said once, above, without a source line
        warnings.simplefilter("ignore", modal.ModalWarning)
        return _modes_of(args, case, modal)


def _rpm_sweep(text: str) -> np.ndarray:
    """Rotary speeds of --campbell START:STOP:STEP, rpm."""
    parts = [float(p) for p in text.split(":")]
    if len(parts) != 3 or not parts[2] > 0 or not parts[1] >= parts[0]:
        raise ValueError(f"--campbell {text!r} must be START:STOP:STEP in rpm, e.g. 20:160:10")
    return np.arange(parts[0], parts[1] + 0.5 * parts[2], parts[2])


def _regenerative(args: argparse.Namespace, case: Case, modal: Any) -> int:
    """modes --regenerative: the roots at the case's speed, or with --campbell the lobes over rpm."""
    if not args.campbell:
        around = [float(f) for f in args.around.split(",")] if args.around else None
        print(modal.format_roots(modal.regenerative_roots(case, around_hz=around), limit=args.count))
        return 0
    lobes = modal.regenerative_map(case, _rpm_sweep(args.campbell))
    print(f"rightmost regenerative root at {case.wob_kN:g} kN over {lobes.attrs['band_hz'][0]:g}–"
          f"{lobes.attrs['band_hz'][1]:g} Hz (growth > 0: steady drilling is unstable)")
    print(f"{'rpm':>7}  {'growth 1/s':>11}  {'f Hz':>9}  {'unstable':>8}")
    row = lobes.isel(wob_kN=0)
    for r, g, f, u in zip(row.rpm.values, row.growth_rate.values, row.frequency.values, row.unstable.values):
        print(f"{r:>7g}  {g:>11.4f}  {f:>9.4f}  {int(u):>8d}")
    if args.figure:
        from .output.plots import regenerative_lobes

        regenerative_lobes(lobes, path=args.figure)
        _say(args, f"stability lobes in {args.figure}")
    return 0


def _modes_of(args: argparse.Namespace, case: Case, modal: Any) -> int:
    around = [float(f) for f in args.around.split(",")] if args.around else None
    if args.campbell:
        rpms = _rpm_sweep(args.campbell)
        diagram = modal.campbell(case, rpms, count=args.count, around_hz=around, motion=args.motion)
        for kind, speed in modal.critical_speeds(diagram):
            what = f"{kind} whirl" if kind in ("forward", "backward") else kind
            print(f"{what} critical speed ≈ {speed:.1f} rpm")
        if args.figure:
            from .output.plots import campbell

            campbell(diagram, path=args.figure)
            _say(args, f"Campbell diagram in {args.figure}")
        return 0
    if args.rightmost:
        parts = [float(p) for p in args.rightmost.split(":")]
        if len(parts) != 2:
            raise ValueError(f"--rightmost {args.rightmost!r} must be LOW:HIGH in Hz, e.g. 0.005:50")
        result = modal.rightmost(case, rpm=args.rpm, count=args.count, band_hz=(parts[0], parts[1]), state=args.state,
                                 motion=args.motion)
        print(f"least stable of {result.attrs['examined']} modes found over {parts[0]:g}–{parts[1]:g} Hz "
              "(body frame), largest growth first:")
        print(modal.format_modes(result))
        return 0
    if args.buckling:
        load = modal.buckling_load(case)
        print(f"the straight string, at rest, buckles at WOB ≈ {load:.1f} kN (the model's whole string, no wall; "
              "docs/modal.md)")
        first = case.critical_buckling()
        if first is not None:
            critical, source, index = first
            print(f"Lubinski's load of sections[{index}] '{case.sections[index].name}' on its own: "
                  f"{critical / 1e3:.1f} kN ({source}; what info and run warn at): the pipe above the section lets "
                  "it tilt, so the whole string can buckle below it")
        return 0
    result = modal.modes(case, rpm=args.rpm, count=args.count, around_hz=around, state=args.state,
                         motion=args.motion)
    print(modal.format_modes(result))
    return 0


def _presets(args: argparse.Namespace) -> int:
    lines = ["Built-in cases (drillstring run --preset NAME; drillstring case --preset NAME prints one as a "
             "case file):", ""]
    for key, factory in sorted(presets.PRESETS.items()):
        case = factory()
        lines += textwrap.wrap(presets.DESCRIPTIONS[key], width=100, initial_indent=f"{key:<14}",
                               subsequent_indent=" " * 14)
        lines.append(f"{'':<14}{len(case.sections)} sections, {metres(case.length)}, {case.rpm:g} rpm, "
                     f"{case.wob_kN:g} kN, run {seconds(case.run.duration)} with a {seconds(case.numerics.t_ramp)} "
                     "ramp")
    from . import studies  # the package

    lines += ["", "Studies (drillstring study ID):", ""]
    for key, study in studies.PRESETS.items():
        lines.append(f"{key:<14}{study.name}: {study.description} ({len(study.cases())} cases)")
    print("\n".join(lines))
    return 0


def _print_case(args: argparse.Namespace) -> int:
    case, name = _case_of(args)
    text = dumps_case(case, header=f"drillstring {__version__}: {name}")
    if args.out:
        _check_output(args.out, args.force)
        Path(args.out).write_text(text, encoding="utf-8")
        _say(args, f"wrote {args.out}")
    else:
        sys.stdout.write(text)
    return 0


def _resume(args: argparse.Namespace) -> int:
    path = Path(args.file)
    if path.is_dir():
        raise ValueError(f"FILE = {args.file!r}: is a directory, not a result file")
    if not path.is_file():
        raise ValueError(f"FILE = {args.file!r}: no such result file")
    from .running.results import ResultFile, refuse_staging

    refuse_staging(path)
    try:
        with ResultFile(path, None, (), {}, mode="r") as f:
            stored = f.attrs()
    except (ValueError, OSError, KeyError):
        stored = {}  # resume() itself says what is wrong with the file
    if args.duration is None and stored.get("status") == "complete":
        with ResultFile(path, None, (), {}, mode="r") as f:
            f.verify()  # a finished file is checked as one to resume would be
        # Nothing asked for is left to do: not an error.
        _say(args, f"drillstring: {args.file} is complete at t = {seconds(float(stored['simulated_time']))}: "
                   "nothing to resume (--duration T extends it to T s)")
        return 0
    _say(args, f"drillstring {__version__}: resuming {args.file}")
    result = resume(args.file, duration=args.duration, progress=not args.quiet, threads=args.threads)
    _report(args, result, result.drillstring.case)
    return 0


def _make_report(args: argparse.Namespace) -> int:
    from .output.report import make_report

    result = Path(args.result)
    if not result.is_file():
        raise ValueError(f"RESULT = {args.result!r}: no such result file")
    out = Path(args.out) if args.out else result.with_name(result.stem + "-report")
    _say(args, f"drillstring {__version__}: report of {args.result} -> {out}")
    path = make_report(result, out)
    _say(args, f"wrote {path} and {path.with_suffix('.html')}")
    return 0


def _info(args: argparse.Namespace) -> int:
    case, name = _case_of(args)
    hole = case.hole_diameter
    g = case.physics.g if case.physics.gravity else 0.0
    buoyancy = formulas.buoyancy_factor(case.fluid.density, case.material.rho)
    lines = [f"{args.case or name}: {len(case.sections)} sections, {len(case.stabilizers)} stabilizers, "
             f"length {metres(case.length)}, hole {hole * 1e3:.1f} mm"
             + "".join(f"; {d * 1e3:.1f} mm from {a:g} to {b:g} m" for a, b, d in case.well.hole)]
    # The grid of every case; a deviated one is not settled for this (1–2 min
    # for a 10 km string): its hook load at rest is then the frictionless one
    # along the path, which the settle keeps.
    solver = Solver(case, threads=args.threads, settle=False)
    node, el = solver.node_properties(), solver.element_properties()
    ell = node["control_length"]
    weight_air = float(np.sum(ell * node["rho_area"]) * g)
    weight = weight_air * buoyancy
    hook = solver.hook_load()
    fz = solver.forces()["F"][:, 2]
    from .output.plots import neutral_point

    s_neutral = neutral_point(case)
    lines += [
        f"grid: {solver.n_nodes} nodes, {solver.n_elements} elements "
        f"({el['length'].min():.3g}–{el['length'].max():.3g} m), "
        f"{19 * solver.n_elements + 13} unknowns",
        f"weight: {weight_air / 1e3:.1f} kN in air, {weight / 1e3:.1f} kN buoyed "
        f"(factor {buoyancy:.4f})",
        f"operating point: {case.rpm:g} rpm, WOB {case.wob_kN:g} kN, bit torque {case.bit_torque_at()[0]:.0f} N·m"
        + (f" ({case.bit.torque_law} law)" if case.bit.torque_law in ("velocity-weakening", "cutting") else "")
        + (", hook load held" if case.bit.axial_control == "hook-load" else ""),
        f"hook load at rest: {hook / 1e3:.1f} kN; neutral point "
        + (f"{case.length - s_neutral:.1f} m above the bit" if s_neutral is not None
           else ("none: the whole string is in compression" if fz[0] < 0
                 else "none: the whole string is in tension")),
    ]
    lines += _well_lines(case)
    lines += [
        "",
        f"{'section':<16}{'length m':>10}{'OD mm':>8}{'ID mm':>8}{'clear. mm':>10}"
        f"{'F_cr kN (Lub/sin/hel)':>24}{'f_bw Hz':>9}",
    ]
    for k, s in enumerate(case.sections):
        local = case.section_hole_diameter(k)
        clearance = (local - s.od) / 2
        w = formulas.buoyed_weight_per_length(s.od, s.id, case.fluid.density, case.material.rho, g) if g else 0.0
        ei = formulas.bending_stiffness(s.od, s.id, case.material.youngs_modulus)
        if w > 0:
            loads = "/".join(f"{formulas.critical_buckling_load(ei, w, m) / 1e3:.0f}"
                             for m in ("lubinski", "sinusoidal", "helical"))
        else:
            loads = "–"
        fbw = (f"{formulas.backward_whirl_frequency(case.rpm, s.od, local):.2f}"
               if clearance > case.contact.min_clearance else "–")
        lines.append(f"{s.name:<16}{s.length:>10.2f}{s.od * 1e3:>8.1f}{s.id * 1e3:>8.1f}"
                     f"{clearance * 1e3:>10.2f}{loads:>24}{fbw:>9}")
    if not case.well.is_vertical and g:
        lines += _inclined_buckling_lines(case, g)
    for k, st in enumerate(case.stabilizers):
        lines.append(f"stabilizer {k}: centre {st.distance_from_bit:g} m above the bit, {st.length:g} m long, "
                     f"OD {st.od * 1e3:.1f} mm, clearance {(hole - st.od) / 2 * 1e3:.2f} mm, "
                     f"f_bw {formulas.backward_whirl_frequency(case.rpm, st.od, hole):.2f} Hz")
    if case.well.is_vertical:
        lines += ["", _cost_estimate(solver, case)]
    else:  # the estimate's bowed test state is a vertical-hole one
        lines += ["", "deviated well: a run first lays the string along the path and settles it at rest on "
                  "the walls (numerics.settle_*; ≈ 1 min for the Table 2 string in the J well), then spins "
                  "it up; with the string on the walls expect the cost of whole-string contact (BENCHMARKS.md)"]
    for warning in case.warnings():
        lines.append(f"warning: {warning}")
    print("\n".join(lines))
    return 0


def _inclined_buckling_lines(case: Case, g: float) -> list[str]:
    """Per section of a deviated well: its inclination range and, where it
    is inclined, the sinusoidal (Dawson–Paslay) and helical (Chen–Cheatham)
    loads at its least inclination (the weakest support of the low side)."""
    traj = case.well.trajectory(case.length)
    out = ["", "in the well's inclined stretches (low-side support; F_cr at the section's least inclination):"]
    top = 0.0
    for k, s in enumerate(case.sections):
        md = np.linspace(top, top + s.length, 64)
        top += s.length
        inc = traj.inclination_at(np.minimum(md, traj.total_depth))
        least, most = float(inc.min()), float(inc.max())
        clearance = (case.section_hole_diameter(k) - s.od) / 2
        text = f"  {s.name:<16}inclination {least:5.1f}–{most:5.1f}°"
        if least > 0.5 and clearance > 0:
            w = formulas.buoyed_weight_per_length(s.od, s.id, case.fluid.density, case.material.rho, g)
            ei = formulas.bending_stiffness(s.od, s.id, case.material.youngs_modulus)
            loads = [formulas.critical_buckling_load_inclined(ei, w, clearance, math.radians(least), m) / 1e3
                     for m in ("dawson-paslay", "chen-cheatham")]
            text += f": sinusoidal {loads[0]:.0f} kN, helical {loads[1]:.0f} kN"
        out.append(text)
    return out


def _well_lines(case: Case) -> list[str]:
    """The trajectory summary and the soft-string hook load and surface torque
    (rotating on bottom, μ = contact.mu_d) of the case's well."""
    traj = case.well.trajectory(case.length)
    summary = traj.summary()
    kind = "vertical hole" if case.well.is_vertical else f"survey of {traj.md.size} stations"
    td = formulas.soft_string_torque_drag_of_case(case)
    return [f"well: {kind}, TD {metres(summary['total_depth'])} MD, TVD {metres(summary['tvd'])}, "
            f"horizontal displacement {summary['horizontal_displacement']:.1f} m, "
            f"max inclination {summary['max_inclination']:.1f}°, "
            f"max dogleg {summary['max_dogleg_severity']:.2f}°/30 m",
            f"soft string, rotating on bottom (μ = {case.contact.mu_d:g}, no fluid torque): hook load {td['tension'][0] / 1e3:.1f} kN "
            f"(less blocks), surface torque {td['torque'][0] / 1e3:.2f} kN·m"]


def _cost_estimate(solver: Solver, case: Case) -> str:
    """Measures the step for about a second of wall time in each of two
    states after the ramp, and extrapolates to the run's duration: the
    static string spun at the operating speed (no wall contact), and the same
    with the lower 200 m bowed into the wall (contact, sliding and rolling),
    which is where an implicit–explicit run spends its small steps. An
    explicit run is held near the same stability-limited step in both."""
    t = case.numerics.t_ramp
    st = solver.state()
    st["omega"][:, 2] = case.rotary_speed
    free_state = {k: v.copy() for k, v in st.items()}
    above_bit = case.length - solver.s_nodes
    clearance = solver.node_properties()["clearance"]
    bow = (above_bit > 1.0) & (above_bit < 200.0) & (clearance > case.contact.min_clearance)
    st["x"][bow, 0] = 1.05 * clearance[bow] * np.sin(np.pi * above_bit[bow] / 200.0)
    rates, stuck = [], []
    for where, state in (("off the wall", free_state), ("with the BHA against it", st)):
        solver.set_state(t=t, **state)
        before = solver.stats
        t0 = time.perf_counter()
        # A step that crawls is given up at the second: the estimate is never a hang.
        solver.advance(t + 1.0, wall_seconds=1.0, give_up_step=True)
        wall = time.perf_counter() - t0
        after = solver.stats
        steps = after["accepted"] - before["accepted"]
        simulated = solver.t - t
        if steps == 0:
            stuck.append(where)
        rates.append((simulated / max(steps, 1), wall / max(simulated, 1e-300)))
    if stuck:
        return (f"cost estimate for {case.run.duration:g} s with {case.numerics.integrator}: not one step "
                f"{' nor '.join(stuck)} in a second of wall time: the run would crawl; check the case "
                "(diameters in the hole's unit, materials, the operating point)")
    (h_free, cost_free), (h_wall, cost_wall) = rates
    hours = [case.run.duration * c / 3600 for c in (cost_free, cost_wall)]
    text = (f"cost estimate for {case.run.duration:g} s with {case.numerics.integrator}: mean step "
            f"≈ {h_free:.2g} s off the wall, ≈ {h_wall:.2g} s with the BHA against it; "
            f"≈ {min(hours):.2g} to {max(hours):.2g} h of wall time on this machine")
    if max(hours) > LONG_RUN_HOURS:
        text += (f"\nwarning: a run that spends its time on the wall may take up to {max(hours):.2g} h here; "
                 "a shorter --duration, fewer threads per run with runs side by side, or a checkpointed run "
                 "you can resume (Ctrl-C, SIGTERM) keeps that manageable")
    return text


def _study(args: argparse.Namespace) -> int:
    from . import studies  # the package

    source = Path(args.study)
    study = studies.load_study(source) if source.suffix == ".toml" else studies.preset(args.study)
    if args.starts:
        study = study.with_starts([x.strip() for x in args.starts.split(",") if x.strip()], args.kick_time)
    if args.smoke:
        study = study.smoke()
    if args.duration is not None:
        study = study.with_duration(args.duration)
    n = len(study.cases())  # validates every case before anything runs
    out = Path(args.out) if args.out else Path(re.sub(r"[^A-Za-z0-9_.-]+", "-", study.name))
    dask = args.dask
    _say(args, f"drillstring {__version__}: study {study.name}, {n} cases -> {out}"
               + (f" on Dask ({dask})" if dask else f" on {args.workers or 'default'} local workers"))
    if (args.fidelity != "full" or args.confirm) and not args.settled:
        raise ValueError("--fidelity and --confirm need --settled (they are the operating map's)")
    if args.confirm and args.fidelity != "screen":
        raise ValueError("--confirm needs --fidelity screen (it re-runs screened points at full fidelity)")
    rows = studies.run_study(study, out, workers=args.workers, dask=dask, threads=args.threads,
                             progress=not args.quiet, force=args.force, until_settled=args.settled,
                             fidelity=args.fidelity, confirm=args.confirm)
    failed = [r for r in rows if r["status"] != "complete"]
    _say(args, f"{len(rows) - len(failed)} of {len(rows)} cases complete; index in {out / studies.INDEX}")
    for r in failed:
        print(f"drillstring: case {r['case_id']} {r['status']}: {r.get('error', '')}", file=sys.stderr)
    return 1 if failed else 0


def _study_report(args: argparse.Namespace) -> int:
    from .studies.study_report import study_report

    if not Path(args.dir).is_dir():
        raise ValueError(f"DIR = {args.dir!r}: no such study folder")
    path = study_report(args.dir, args.out, case_reports=not args.no_case_reports)
    _say(args, f"study report written to {path}")
    return 0


def _case_options(parser: argparse.ArgumentParser, operating: bool = True) -> None:
    """CASE.toml or --preset, and the overrides every case-taking command has
    (without --rpm and --wob when ``operating`` is false: a map takes lists)."""
    parser.add_argument("case", nargs="?", help="case file (TOML); default: the built-in default run")
    parser.add_argument("--preset", choices=sorted(presets.PRESETS),
                        help="built-in case instead of a file (drillstring presets lists them)")
    parser.add_argument("--bha", metavar="FILE.csv",
                        help="the string from a tally-sheet CSV, bit first (docs/case-files.md); the case or preset "
                        "gives everything else")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="change one case-file key, e.g. --set contact.mu_d=0.3 --set sections[2].length=200 "
                        "(repeatable; keys and units as in case files, docs/case-files.md)")
    if operating:
        parser.add_argument("--rpm", type=float, help="rotary speed, rev/min (operating.rpm)")
        parser.add_argument("--wob", type=float, help="weight on bit, kN (operating.wob_kN)")
    parser.add_argument("--duration", type=float, help="simulated time, s (run.duration); a ramp longer than "
                        "half of it is shortened to half")
    parser.add_argument("--ramp", type=float, help="start-up ramp of speed and bit torque, s (numerics.t_ramp)")


def _starts_options(parser: argparse.ArgumentParser, workers: str, out: str, figure: str) -> None:
    """The options of a command that runs starts on a pool (probe, map)."""
    parser.add_argument("--no-settled-stop", action="store_true",
                        help="run every start to --duration instead of stopping it once settled (docs/maps.md)")
    parser.add_argument("--workers", type=int, help=f"starts at once (default: {workers})")
    parser.add_argument("--threads", type=int, help="solver threads per start")
    parser.add_argument("--out", help=f"folder for {out}")
    parser.add_argument("--force", action="store_true", help="overwrite result files in --out that hold another "
                        "case's results (refused without it)")
    parser.add_argument("--figure", help=f"write {figure} to this image (PNG, SVG, PDF)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drillstring", description="Drill-string lateral vibration simulator "
                                     "(Cosserat rod, wall contact, friction).")
    parser.add_argument("--version", action="version", version=f"drillstring {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="run a case and print a summary",
                         description="Run a case file or preset, streaming the result to a NetCDF file. "
                         f"With no case, runs the built-in default ({DEFAULT_PRESET}, 100 rpm, 70 kN, "
                         f"{DEFAULT_DURATION} s with a {DEFAULT_RAMP} s ramp).")
    _case_options(run)
    run.add_argument("--out", help="result file (default: NAME.nc in the current directory)")
    run.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    run.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    run.add_argument("--force", action="store_true", help="overwrite the --out file if it exists "
                     "(by default an existing file is never touched)")
    run.set_defaults(func=_run)

    info = sub.add_parser("info", help="describe a case before running it",
                          description="Grid, weights, hook load, neutral point, buckling loads, "
                          "backward-whirl frequencies, clearances and an estimate of the run's cost.")
    _case_options(info)
    info.add_argument("--threads", type=int, help="worker threads for the cost estimate")
    info.set_defaults(func=_info)

    pr = sub.add_parser("probe", help="which whirl states can this BHA settle in here?",
                        description="Run an operating point from the quiet start and from kicked starts (the BHA "
                        "kicked into backward rolling, and into forward whirl, after the start-up), classify the "
                        "settled motion of each and print a table: mode, GRMS, dominant and pure-rolling "
                        "frequencies, contact share and the range of the BHA speed per start and probe "
                        "(docs/whirl.md). The starts run in parallel; their result files stay in --out.")
    _case_options(pr)
    pr.add_argument("--starts", default="quiet,backward,forward",
                    help="comma-separated starts: quiet, backward, forward (default all three)")
    pr.add_argument("--kick-time", type=float, help="time of the kicks, s (default: ramp + twice the torsional "
                    "travel time to the bit)")
    pr.add_argument("--settle", type=float, help="start of the analysed interval, s (default: the kick time plus "
                    "a third of the rest)")
    _starts_options(pr, workers="one per start, at most the cores", out="the result files (default: NAME-probe)",
                    figure="the orbits per start")
    pr.set_defaults(func=_probe)

    mp = sub.add_parser("map", help="the rpm–WOB operating map with every attractor",
                        description="Run every cell of an rpm × WOB grid (or a list of points) from the quiet start "
                        "and kicked starts that fork from the cell's one spin-up, stop each start once its motion "
                        "has settled, and print per cell and start the settled class, GRMS, revolution rate, "
                        "contact share and stick–slip severity (docs/maps.md). --out keeps the cells' result files "
                        "and map.nc; run again, finished cells are reused.")
    _case_options(mp, operating=False)
    mp.add_argument("--rpm", dest="rpm_list", help="comma-separated rotary speeds of the grid, rev/min (e.g. 40,60,80,100)")
    mp.add_argument("--wob", dest="wob_list", help="comma-separated weights on bit of the grid, kN (e.g. 50,70,110,150)")
    mp.add_argument("--points", help="instead of a grid, comma-separated RPM:WOB points (e.g. 60:110,100:70)")
    mp.add_argument("--starts", default="quiet,backward",
                    help="comma-separated starts of every cell: quiet, backward, forward (default quiet,backward)")
    mp.add_argument("--kick-time", type=float, help="time of the kicks, s (default: ramp + twice the torsional "
                    "travel time to the bit)")
    mp.add_argument("--method", choices=("points", "sweep"), default="points",
                    help="points: every cell a probe of its own (default); sweep: continuation sweeps along each "
                    "row, up and down, from the quiet and kicked starts (shows hysteresis)")
    mp.add_argument("--along", choices=("rpm", "wob"), default="rpm", help="the axis a sweep steps along")
    mp.add_argument("--fidelity", choices=("full", "screen"), default="full",
                    help="screen: the regularised friction law, cheaper with the same classes (docs/maps.md)")
    mp.add_argument("--confirm", action="store_true",
                    help="with --fidelity screen, re-run at full fidelity the cells that matter")
    mp.add_argument("--margin", action="store_true",
                    help="also find each cell's whirl margin: the smallest backward kick (× the rolling speed) "
                    "that ends in backward whirl (points only)")
    mp.add_argument("--dask", metavar="ADDRESS|local", help="run the starts on a Dask scheduler, or 'local' for a "
                    "LocalCluster of --workers processes (needs pip install 'drillstring[cluster]')")
    _starts_options(mp, workers="the cores", out="the cells' result files and map.nc (default: NAME-map)",
                    figure="the map")
    mp.set_defaults(func=_map)

    mo = sub.add_parser("modes", help="modes, critical speeds and linear stability",
                        description="Eigenvalues of the linearised model about the spinning (or static) straight "
                        "string: inertial frequency, growth rate (> 0 unstable), family and whirl sense of each "
                        "mode (docs/modal.md); with --campbell a sweep over rotary speed and the critical speeds.")
    _case_options(mo)
    mo.add_argument("--count", type=int, default=20, help="modes sought near each search frequency (default 20)")
    mo.add_argument("--around", help="comma-separated body-frame frequencies to search near, Hz")
    mo.add_argument("--state", choices=("spinning", "static"), default="spinning", help="reference state")
    mo.add_argument("--motion", choices=("all", "lateral", "axial-torsional"), default="all",
                    help="only lateral, or only axial and torsional modes (they do not couple; default all)")
    mo.add_argument("--buckling", action="store_true",
                    help="print the WOB at which the straight string buckles, kN (modal.buckling_load)")
    mo.add_argument("--campbell", metavar="START:STOP:STEP", help="sweep the rotary speed, rpm (e.g. 20:160:10)")
    mo.add_argument("--figure", help="with --campbell: write the diagram to this image")
    mo.add_argument("--rightmost", metavar="LOW:HIGH",
                    help="the --count least stable modes found scanning LOW..HIGH Hz (body frame)")
    mo.add_argument("--regenerative", action="store_true",
                    help="with bit.depth_of_cut = delayed: the roots of steady drilling's delay equation, the "
                    "--count rightmost (modal.regenerative_roots); with --campbell the stability lobes over rpm "
                    "(modal.regenerative_map; --figure draws them)")
    mo.add_argument("--quiet", action="store_true", help="print only the results")
    mo.set_defaults(func=_modes)

    pl = sub.add_parser("presets", help="list the built-in cases and studies",
                        description="List the built-in cases (for --preset) and the paper's studies (for study).")
    pl.set_defaults(func=_presets)

    pc = sub.add_parser("case", help="print a case (a preset, with any overrides) as a case file",
                        description="Print the case as a commented case file (every key with its unit), e.g. "
                        "'drillstring case --preset paper-bha --rpm 60 > mine.toml'.")
    _case_options(pc)
    pc.add_argument("--out", help="write to this file instead of standard output")
    pc.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    pc.add_argument("--quiet", action="store_true", help="print nothing but the case")
    pc.set_defaults(func=_print_case)

    res = sub.add_parser("resume", help="continue an interrupted or finished run",
                         description="Continue the run in FILE from its last checkpoint, bit for bit as if "
                         "never stopped; --duration extends a finished run.")
    res.add_argument("file", help="result file of an earlier run")
    res.add_argument("--duration", type=float, help="new total simulated time, s")
    res.add_argument("--threads", type=int, help="worker threads (default: as before)")
    res.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    res.set_defaults(func=_resume)

    rep = sub.add_parser("report", help="figures and a report of a result file",
                         description="Write the standard figures (PNG), report.md and report.html of a result "
                         "file: operating point, hook load, surface torque, whirl modes, GRMS, bending stress "
                         "and dominant frequencies against the rotary and backward-whirl frequencies.")
    rep.add_argument("result", help="result file (NetCDF) of an earlier run")
    rep.add_argument("--out", help="directory to write into (default: RESULT without its suffix + '-report')")
    rep.add_argument("--quiet", action="store_true", help="print nothing on success")
    rep.set_defaults(func=_make_report)

    st = sub.add_parser("study", help="run a parameter study (S1–S7 or a study file)",
                        description="Run every case of a study not yet finished into a folder with one result "
                        "file per case and index.csv; re-running skips finished cases and resumes interrupted "
                        "ones. Presets: S1 uniform-pipe, S2 rpm-sweep, S3 wob-sweep, S4 stabilizer-position, "
                        "S5 stabilizer-size, S6 under-gauge-position, S7 grms-matrix.")
    st.add_argument("study", help="preset id (S1 … S7) or a study file (TOML)")
    st.add_argument("--duration", type=float, help="simulated time of every case, s")
    st.add_argument("--smoke", action="store_true", help="two cases per axis, 0.02 s each: a quick end-to-end check")
    st.add_argument("--starts", help="run every point from each of these starts, e.g. quiet,backward "
                    "(docs/whirl.md); matrices and maps then show the worst start and mark points with more "
                    "than one attractor")
    st.add_argument("--kick-time", type=float, help="time of the kicked starts' kicks, s")
    st.add_argument("--settled", action="store_true", help="with --starts, run the study as an operating map of "
                    "its points: starts forked from each point's spin-up and stopped once settled, values over the "
                    "settled interval (docs/maps.md); the report draws the map")
    st.add_argument("--fidelity", choices=("full", "screen"), default="full",
                    help="with --settled, screen: the regularised friction law (docs/maps.md)")
    st.add_argument("--confirm", action="store_true",
                    help="with --settled --fidelity screen, re-run at full fidelity the points that matter")
    st.add_argument("--workers", type=int, help="cases at once (default: half the cores)")
    st.add_argument("--threads", type=int, help="solver threads per case (default: cores / workers)")
    st.add_argument("--dask", metavar="ADDRESS|local", help="run on a Dask scheduler, or 'local' for a LocalCluster "
                    "(needs pip install 'drillstring[cluster]')")
    st.add_argument("--out", help="study folder (default: the study's name)")
    st.add_argument("--force", action="store_true", help="overwrite result files in --out that hold another "
                    "case's results (refused without it)")
    st.add_argument("--quiet", action="store_true", help="no progress bar")
    st.set_defaults(func=_study)

    sr = sub.add_parser("study-report", help="tables and figures of a study folder",
                        description="Write study-report.md with the index, the GRMS matrix by operating point "
                        "and stabilizer, the rpm–WOB regime map and stabilizer curves.")
    sr.add_argument("dir", help="study folder")
    sr.add_argument("--out", help="directory to write into (default: the study folder)")
    sr.add_argument("--no-case-reports", action="store_true",
                    help="skip each case's own report (maps, orbits, spectra) under cases/")
    sr.add_argument("--quiet", action="store_true", help="print nothing")
    sr.set_defaults(func=_study_report)
    return parser


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    print(f"drillstring: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``drillstring`` console script. Returns the exit code."""
    parser = _parser()
    argv = sys.argv[1:] if argv is None else argv
    args = parser.parse_args(argv if argv else ["run"])
    if args.command is None:
        parser.print_help()
        return 2
    try:
        # SIGTERM ends every command as Ctrl-C does: a map's or a study's pool
        # is shut down and its running starts checkpointed, not orphaned.
        with warnings.catch_warnings(), sigterm_as_interrupt():
            # A warning reads like the command's other messages: no source path and line.
            warnings.showwarning = _show_warning
            return args.func(args)
    except (ValueError, OSError) as e:
        print(f"drillstring: error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"drillstring: the simulation failed: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        code = 143 if isinstance(e, Terminated) else 130
        if args.command in ("run", "resume"):
            target = args.out if args.command == "run" else args.file
            if target is None:
                target = f"{Path(args.case).stem if args.case else (args.preset or DEFAULT_PRESET)}.nc"
            hint = f", checkpoint written; continue with: drillstring resume {target}"
        elif args.command in ("study", "probe", "map"):
            hint = (f"; running cases were checkpointed: run the same 'drillstring {args.command}' command "
                    "again to go on")
        else:
            hint = ""
        print(f"drillstring: {'terminated (SIGTERM)' if code == 143 else 'interrupted'}{hint}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
