"""Whirl probes: can this BHA whirl here?

A drill string can have more than one settled motion at one operating point:
a quiet, buckled collar and a violent backward whirl on the wall are both
attractors of this model (docs/whirl.md), and which one a run shows depends on
how it was started. :func:`whirl_probe` runs the operating point from the
quiet start and from kicked starts — by default the BHA kicked into backward
rolling after the start-up, and once into forward whirl — classifies the
settled motion of each with :func:`drillstring.metrics.classify_whirl`, and
reports per start and probe the mode, GRMS, dominant frequency, the
pure-rolling frequency at the local rotary speed and the contact share, with
the distinct attractors found and the worst GRMS.

The starts run in parallel on any ``concurrent.futures.Executor`` (a local
process pool by default, as studies do).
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

from ..analysis import metrics
from ..input.arguments import check_case, optional_count, optional_positive_number, positive_number, raise_problems
from ..input.case import Case, Kick, Push
from ..input.casefile import dumps_case
from ..text import seconds
from .engine import TRUNK, PointPlan, execute, fork_time
from .settling import SettledStop, default_window

__all__ = ["START_KINDS", "default_kick_time", "default_kick_span", "default_probes", "start_cases", "whirl_probe",
           "analyse_start", "collect_point", "bit_stick_slip", "format_probe", "kick_met_standing_bit"]

START_KINDS = ("quiet", "backward", "forward")
"""Built-in starts: no disturbance, the BHA kicked into backward rolling, and
into forward whirl (both at the pure-rolling speed Ω r_o)."""

# The kicked span starts this far above the bit (the bit itself is held).
_KICK_FROM_BIT = 0.5  # m
# Orbit samples kept per start and probe for the figure.
_ORBIT_SAMPLES = 2000
_FINAL_WINDOW = 5.0  # s: the last seconds of a start, classified on their own ("ends in")


def default_kick_time(case: Case) -> float:
    """When the default kicks come, s: after the start-up ramp and twice the
    time a torsional wave takes to reach the bit (the BHA then turns at the
    operating speed and its start-up transient has passed), i.e.
    ``t_ramp + 2 L/√(G/ρ)``: 11.4 s for the paper's 10 km string."""
    return float(case.numerics.t_ramp + 2.0 * case.torsional_travel_time)


def default_kick_span(case: Case) -> tuple[float, float]:
    """The span the default kicks act on, m above the bit: from 0.5 m to the
    top of the BHA, i.e. of the deepest section at least 10 m long (the
    collar of the Table 2 string, 220.25 m) and everything below it."""
    above = 0.0
    for section in reversed(case.sections):
        above += section.length
        if section.length >= 10.0:
            break
    return (_KICK_FROM_BIT, float(above))


# Probes the whirl probe adds over the BHA, m above the bit (those inside the kicked span).
_BHA_PROBES = (10.0, 20.0, 50.0, 100.0, 200.0)


def default_probes(case: Case, span: tuple[float, float] | None = None) -> tuple[float, ...]:
    """The case's probes and 10, 20, 50, 100, 200 m above the bit where they
    lie inside the kicked span (default :func:`default_kick_span`): a whirl
    of the BHA is seen along it, not only at the two default probes."""
    top = (default_kick_span(case) if span is None else span)[1]
    extra = {d for d in _BHA_PROBES if d < min(top, case.length)}
    return tuple(sorted(set(case.run.probes) | extra))


def _start_disturbances(kind: str, t: float, span: tuple[float, float]) -> tuple[Kick, ...]:
    if kind == "quiet":
        return ()
    return (Kick(t=t, from_bit=span[0], to_bit=span[1], direction=kind, speed=1.0, speed_unit="rolling"),)


def start_cases(
    case: Case,
    starts: Iterable[Any] = START_KINDS,
    kick_time: float | None = None,
    kick_span: tuple[float, float] | None = None,
) -> list[tuple[str, Case]]:
    """(name, case) of every start: the case with its start's disturbances
    added to those it already has.

    Args:
        case: the operating point.
        starts: names from :data:`START_KINDS`, or ``(name, disturbances)``
            pairs with a sequence of :class:`Kick` and :class:`Push` of your own.
        kick_time: time of the built-in kicks, s (default :func:`default_kick_time`).
        kick_span: (lower, upper) m above the bit of the built-in kicks
            (default :func:`default_kick_span`).

    Raises:
        ValueError: naming an unknown start or a repeated name; a bad
            disturbance gives the Case's own collected errors.
    """
    t = default_kick_time(case) if kick_time is None else float(kick_time)
    span = default_kick_span(case) if kick_span is None else (float(kick_span[0]), float(kick_span[1]))
    out: list[tuple[str, Case]] = []
    for k, start in enumerate(starts):
        if isinstance(start, str):
            if start not in START_KINDS:
                raise ValueError(f"starts[{k}] = {start!r} must be one of {', '.join(START_KINDS)} "
                                 "or a (name, disturbances) pair")
            name, extra = start, _start_disturbances(start, t, span)
        else:
            try:
                name, extra = start
                extra = tuple(extra)
            except (TypeError, ValueError):
                raise ValueError(f"starts[{k}] = {start!r} must be a start name or a (name, disturbances) pair") \
                    from None
            if not all(isinstance(d, (Kick, Push)) for d in extra):
                raise ValueError(f"starts[{k}]: the disturbances of {name!r} must be Kick or Push items")
        if any(name == other for other, _ in out):
            raise ValueError(f"starts[{k}]: the name {name!r} is used twice")
        out.append((str(name), replace(case, disturbances=tuple(case.disturbances) + tuple(extra))))
    if not out:
        raise ValueError("starts = () must name at least one start")
    return out


def _moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1 or x.size < n:
        return x
    c = np.cumsum(np.insert(x, 0, 0.0))
    return (c[n:] - c[:-n]) / n


def analyse_start(result: xr.Dataset, settle: float, window: float = 10.0,
                  swing_window: float = 1.0, final_window: float = _FINAL_WINDOW) -> dict[str, np.ndarray]:
    """The settled motion of one run, per probe, over [settle, end].

    Args:
        result: a result Dataset (:func:`drillstring.simulate`).
        settle: start of the analysed interval, s.
        window: GRMS window, s (shortened to half the interval if longer).
        swing_window: window of the BHA-speed and whirl-frequency ranges, s.
        final_window: the last seconds, classified on their own as
            ``final_mode`` (what the run ends in: a start may drift from one
            state into another late in the interval), s.

    Returns:
        Arrays over the probes: ``mode`` (str, :func:`metrics.classify_whirl`
        over the whole interval), ``final_mode`` (over the last
        ``final_window`` s of it),
        ``grms`` (g, largest window), ``dominant_frequency`` (Hz, of X),
        ``revolution_frequency`` (Hz, > 0 backward), ``rolling_frequency``
        (Hz, |f_rot| r_o/r_c at the probe's mean speed), ``contact_share``,
        ``slip_ratio``, ``rpm_min``/``rpm_max`` (range of the probe's
        ``swing_window`` mean speed, rpm), ``whirl_frequency_min``/``max``
        (range of the revolution rate over ``swing_window`` windows, Hz).
    """
    t = result.time_probe.values
    dt = float(np.median(np.diff(t)))
    end = float(t[-1])
    if not settle < end - 4 * dt:
        raise ValueError(f"settle = {settle!r} s leaves no samples before the end at {end:g} s")
    inside = t >= settle
    span = end - settle
    window = min(float(window), span / 2)
    geometry = metrics.probe_geometry(result)
    n_probe = result.sizes["probe"]
    names = ("grms", "dominant_frequency", "revolution_frequency", "rolling_frequency", "contact_share",
             "slip_ratio", "rpm_min", "rpm_max", "whirl_frequency_min", "whirl_frequency_max")
    out: dict[str, np.ndarray] = {k: np.full(n_probe, np.nan) for k in names}
    out["mode"] = np.empty(n_probe, dtype=object)
    out["final_mode"] = np.empty(n_probe, dtype=object)
    last = t >= max(settle, end - final_window)
    per_swing = max(2, int(round(swing_window / dt)))
    for k in range(n_probe):
        x, y = result.probe_x.values[inside, k], result.probe_y.values[inside, k]
        rpm = result.probe_rpm.values[inside, k]
        ro, rc = float(geometry["contact_radius"][k]), float(geometry["clearance"][k])
        state = metrics.classify_whirl(x, y, result.probe_vt.values[inside, k], result.probe_slip.values[inside, k],
                                       rpm, rc, dt, contact_radius=ro if ro > 0 else 1.0)
        out["mode"][k] = state.mode
        out["final_mode"][k] = metrics.classify_whirl(
            result.probe_x.values[last, k], result.probe_y.values[last, k], result.probe_vt.values[last, k],
            result.probe_slip.values[last, k], result.probe_rpm.values[last, k], rc, dt,
            contact_radius=ro if ro > 0 else 1.0).mode
        out["revolution_frequency"][k] = state.revolution_hz
        out["rolling_frequency"][k] = state.rolling_hz
        out["contact_share"][k] = state.contact_share
        out["slip_ratio"][k] = state.slip_ratio
        # Windows from `settle` on, counted from the first sample (a slice of a sweep starts later).
        out["grms"][k] = metrics.max_grms(result.probe_ar.values[:, k], dt, window=window, settle=settle - t[0])
        out["dominant_frequency"][k] = metrics.dominant_frequency(x - x.mean(), dt)
        speed = _moving_mean(rpm, per_swing)
        out["rpm_min"][k], out["rpm_max"][k] = float(speed.min()), float(speed.max())
        rates = [metrics.revolution_rate(x[a:a + per_swing], y[a:a + per_swing], dt)
                 for a in range(0, x.size - per_swing + 1, per_swing)]
        if rates:
            out["whirl_frequency_min"][k], out["whirl_frequency_max"][k] = min(rates), max(rates)
    return out


def _plan(case: Case, folder: Path, duration: float | None, starts: Iterable[Any], kick_time: float | None,
          kick_span: tuple[float, float] | None, probes: Sequence[float] | None, forked: bool,
          until_settled: bool | SettledStop, where: str = "whirl_probe",
          ) -> tuple[PointPlan, float, tuple[float, float], float]:
    """The plan of one operating point's starts, with its kick time, span and duration."""
    raise_problems(where, [optional_positive_number("duration", duration, "s"),
                           optional_positive_number("kick_time", kick_time, "s")])
    duration = float(case.run.duration if duration is None else duration)
    t_kick = default_kick_time(case) if kick_time is None else float(kick_time)
    span = default_kick_span(case) if kick_span is None else (float(kick_span[0]), float(kick_span[1]))
    if not duration > t_kick:
        raise ValueError(f"duration = {duration!r} s must be longer than the kick time {t_kick:g} s")
    probes = default_probes(case, span) if probes is None else tuple(float(d) for d in probes)
    run = dict(duration=duration, probes=probes)
    runs = tuple((name, replace(c, run=replace(c.run, **run))) for name, c in start_cases(case, starts, t_kick, span))
    t_fork = fork_time(case, list(runs))
    if isinstance(until_settled, SettledStop):
        monitor: SettledStop | None = until_settled
    elif until_settled:
        # The BHA probes decide: those inside the kicked span (all, if none is).
        watched = tuple(k for k, d in enumerate(probes) if d <= span[1]) or None
        monitor = SettledStop(origin=t_kick if t_fork is None else t_fork, window=default_window(case),
                              probes=watched)
    else:
        monitor = None
    plan = PointPlan(folder=folder, base=case, starts=runs, fork_time=t_fork if forked else None, monitor=monitor)
    return plan, t_kick, span, duration


def whirl_probe(
    case: Case,
    duration: float | None = None,
    starts: Iterable[Any] = START_KINDS,
    settle: float | None = None,
    kick_time: float | None = None,
    kick_span: tuple[float, float] | None = None,
    probes: Sequence[float] | None = None,
    window: float = 10.0,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    threads: int | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool = True,
    force: bool = False,
    forked: bool = True,
    until_settled: bool | SettledStop = True,
) -> xr.Dataset:
    """Runs an operating point from several starts and reports the settled
    motion of each: can this BHA whirl here?

    Args:
        case: the operating point (its own disturbances, if any, stay in every start).
        duration: the longest simulated time of each start, s (default
            ``case.run.duration``): a start that settles earlier stops there.
        starts: names from :data:`START_KINDS` and/or ``(name, disturbances)``
            pairs (see :func:`start_cases`).
        settle: start of the analysed interval of the starts that ran to
            ``duration``, s (default: the kick time plus a third of the time
            left after it); a start stopped when settled is analysed over the
            windows that found it settled.
        kick_time: time of the built-in kicks, s (default :func:`default_kick_time`).
        kick_span: (lower, upper) m above the bit of the built-in kicks.
        probes: distances above the bit, m (default :func:`default_probes`:
            the case's and 10–200 m along the BHA).
        window: GRMS window, s (shortened to half the analysed interval).
        executor: any ``concurrent.futures.Executor`` (e.g. a Dask client's);
            default a local process pool of ``workers``.
        workers: starts at once for the default pool (default: one per
            start, at most the number of cores).
        threads: solver threads per start (default: cores / workers, ≥ 1).
        out: folder for the result files: ``trunk.nc`` (the spin-up all
            starts share) and one ``<start>.nc`` each (a finished file of the
            same case is reused, an interrupted one resumed); default a
            temporary folder, removed afterwards.
        progress: a progress bar over the starts.
        force: overwrite result files in ``out`` that hold another case's
            results (without it they are refused, and left untouched).
        forked: the starts continue from one spin-up to the first kick
            (bit for bit the same samples as each start run on its own);
            False runs each start from the static state.
        until_settled: stop each start once its motion has settled (the
            BHA probes', :mod:`drillstring.studies.settling`, window
            :func:`~drillstring.studies.settling.default_window`), or a
            :class:`~drillstring.studies.settling.SettledStop` of your own;
            False runs every start to ``duration``.

    Returns:
        A Dataset on dims ``start`` and ``probe`` with ``mode``, ``grms``
        (g), ``final_mode`` (the last 5 s), ``dominant_frequency``, ``revolution_frequency``,
        ``rolling_frequency``, ``whirl_frequency_min``/``max`` (Hz),
        ``contact_share``, ``slip_ratio``, ``rpm_min``/``rpm_max`` (rpm) as in
        :func:`analyse_start`; per start ``bha_mode`` (the ``final_mode`` at
        the probe of largest GRMS: what the start ends in), ``grms_max`` (g),
        ``simulated_time`` (s, where it stopped), ``analysed_from`` (s),
        ``stop_reason``, ``stick_slip`` (the bit speed's (max − min)/(2·mean)
        over the analysed interval) and ``stuck_share`` (the share of it the
        bit turns slower than 1 rpm); ``orbit_x``, ``orbit_y`` (m)
        of the last samples for :func:`drillstring.plots.probe_orbits`;
        attributes ``attractors`` (the distinct ``bha_mode`` values),
        ``multiple_attractors`` (0/1), ``worst_grms`` (g), ``worst_start``,
        ``kick_time``, ``kick_span``, ``settle``, ``duration`` (s, m),
        ``fork_time`` (s, NaN when not forked), ``simulated_time`` and
        ``cpu_time`` (s, the starts' sum, the trunk counted once; per start
        ``cpu_time``, its own runs' CPU, NaN for files from before runs
        recorded it), ``wall_time`` (s) and the case as TOML.
    """
    check_case("whirl_probe", case)
    raise_problems("whirl_probe", [optional_count("workers", workers), optional_count("threads", threads, minimum=0),
                                   positive_number("window", window, "s")])
    started = time.perf_counter()
    temporary = tempfile.TemporaryDirectory(prefix="drillstring-probe-") if out is None else None
    try:
        folder = Path(temporary.name if temporary else out)
        plan, t_kick, span, duration = _plan(case, folder, duration, starts, kick_time, kick_span, probes, forked,
                                             until_settled)
        if settle is None:
            settle = t_kick + (duration - t_kick) / 3
        settle = float(settle)
        if not 0 <= settle < duration:
            raise ValueError(f"settle = {settle!r} s must lie in [0, duration = {duration:g} s)")
        execute([plan], executor, workers, threads, progress, force, desc="whirl probe")
        result = collect_point(plan, settle, window, t_kick, span, duration)
        result.attrs["wall_time"] = time.perf_counter() - started
        return result
    finally:
        if temporary is not None:
            temporary.cleanup()


def _analysed_from(result: xr.Dataset, settle: float, monitor: SettledStop | None) -> float:
    """Where a start's analysis begins, s: the windows that found it settled,
    or ``settle`` for a start that ran to its duration."""
    if monitor is not None and str(result.attrs.get("stop_reason", "")).startswith("settled"):
        return float(result.attrs["simulated_time"]) - monitor.windows * monitor.window
    return settle


def bit_stick_slip(result: xr.Dataset, analysed_from: float) -> metrics.StickSlip:
    """:func:`drillstring.metrics.stick_slip_severity` of a run's bit speed
    over [analysed_from, end], as one window."""
    t = result.time_probe.values
    return metrics.stick_slip_severity(result.bit_rpm.values[t >= analysed_from], float(t[1] - t[0]))


def start_row(result: xr.Dataset, analysed_from: float, window: float) -> dict[str, Any]:
    """What a map shows of one start (or one dwell of a sweep) from its
    settled interval [analysed_from, end]: ``mode`` (the class over the last
    5 s at the probe of largest GRMS), ``grms`` (g, that probe's),
    ``revolution_frequency`` (Hz) and ``contact_share`` there,
    ``stick_slip`` and ``stuck_share`` (:func:`bit_stick_slip`) and
    ``analysed_from`` (s)."""
    a = analyse_start(result, analysed_from, window)
    k = int(np.nanargmax(a["grms"]))
    bit = bit_stick_slip(result, analysed_from)
    return {"mode": str(a["final_mode"][k]), "grms": float(a["grms"][k]),
            "revolution_frequency": float(a["revolution_frequency"][k]),
            "contact_share": float(a["contact_share"][k]), "stick_slip": bit.severity,
            "stuck_share": bit.stuck_share, "analysed_from": float(analysed_from)}


def collect_point(plan: PointPlan, settle: float, window: float, t_kick: float, span: tuple[float, float],
                  duration: float) -> xr.Dataset:
    """Reads every start's result file of one point into the probe's Dataset."""
    from ..running.results import open_result

    rows, orbits, probe_coord, per_start = [], [], None, []
    kick_rpm = float("nan")  # the bit's mean speed over the half second before the kick (a shared trunk)
    turning_from = float("nan")  # when the quiet start's bit first turns at a quarter of the set speed
    simulated = float(plan.fork_time) if plan.fork_time is not None else 0.0
    # A forked start's file carries its trunk's clocks: the trunk is counted once.
    cpu_shared = 0.0
    if plan.fork_time is not None:
        with open_result(plan.path(TRUNK)) as t:
            cpu_shared = float(t.attrs.get("cpu_time", "nan"))
    cpu = cpu_shared
    for name, _ in plan.starts:
        with open_result(plan.path(name)) as r:
            begin = _analysed_from(r, settle, plan.monitor)
            rows.append(analyse_start(r, begin, window))
            probe_coord = r.probe.values
            n = min(_ORBIT_SAMPLES, int((r.time_probe.values >= begin).sum()))
            orbits.append((r.probe_x.values[-n:], r.probe_y.values[-n:]))
            reached = float(r.attrs["simulated_time"])
            simulated += reached - (float(plan.fork_time) if plan.fork_time is not None else 0.0)
            own_cpu = float(r.attrs.get("cpu_time", "nan")) - cpu_shared
            cpu += own_cpu
            bit = bit_stick_slip(r, begin)
            tp = r.time_probe.values
            before = (tp >= t_kick - 0.5) & (tp < t_kick)
            if math.isnan(kick_rpm) and before.any():
                kick_rpm = float(np.mean(r.bit_rpm.values[before]))
            if name == "quiet":
                turning = np.flatnonzero((tp >= t_kick) & (r.bit_rpm.values >= _KICK_SPIN_SHARE * plan.base.rpm))
                turning_from = float(tp[turning[0]]) if turning.size else float("nan")
            final_from = max(begin, float(tp[-1]) - _FINAL_WINDOW)  # analyse_start's final_mode interval
            per_start.append((reached, begin, str(r.attrs.get("stop_reason", "")), bit.severity, bit.stuck_share,
                              final_from, own_cpu))
    n = min(o[0].shape[0] for o in orbits)
    names = [name for name, _ in plan.starts]
    data = {k: (("start", "probe"), np.array([row[k] for row in rows], dtype=float))
            for k in rows[0] if k not in ("mode", "final_mode")}
    for k in ("mode", "final_mode"):
        data[k] = (("start", "probe"), np.array([[str(m) for m in row[k]] for row in rows]))
    data["orbit_x"] = (("start", "orbit_sample", "probe"), np.array([o[0][-n:] for o in orbits]))
    data["orbit_y"] = (("start", "orbit_sample", "probe"), np.array([o[1][-n:] for o in orbits]))
    result = xr.Dataset(data, coords={"start": names, "probe": probe_coord})
    worst = np.nanargmax(result.grms.values, axis=1)
    # What each start ends in, at its most violent probe: the attractor it found.
    result["bha_mode"] = ("start", [str(result["final_mode"].values[s, k]) for s, k in enumerate(worst)])
    result["grms_max"] = ("start", np.nanmax(result.grms.values, axis=1))
    result["simulated_time"] = ("start", [p[0] for p in per_start], {"units": "s"})
    result["analysed_from"] = ("start", [p[1] for p in per_start], {"units": "s"})
    result["stop_reason"] = ("start", [p[2] for p in per_start])
    result["stick_slip"] = ("start", [p[3] for p in per_start], {"units": "1"})
    result["stuck_share"] = ("start", [p[4] for p in per_start], {"units": "1"})
    result["final_from"] = ("start", [p[5] for p in per_start], {"units": "s"})
    result["cpu_time"] = ("start", [p[6] for p in per_start], {"units": "s"})
    units = {"grms": "g", "dominant_frequency": "Hz", "revolution_frequency": "Hz", "rolling_frequency": "Hz",
             "whirl_frequency_min": "Hz", "whirl_frequency_max": "Hz", "rpm_min": "rpm", "rpm_max": "rpm",
             "contact_share": "1", "slip_ratio": "1", "orbit_x": "m", "orbit_y": "m", "grms_max": "g"}
    for k, u in units.items():
        result[k].attrs["units"] = u
    result.probe.attrs["units"] = "m"
    result.probe.attrs["long_name"] = "distance above the bit"
    attractors = sorted(set(result["bha_mode"].values.tolist()))
    w = int(np.nanargmax(result["grms_max"].values))
    result.attrs.update(attractors=", ".join(attractors), multiple_attractors=int(len(attractors) > 1),
                        worst_grms=float(result["grms_max"].values[w]), worst_start=names[w],
                        kick_time=t_kick, kick_span=list(span), settle=settle, duration=duration,
                        fork_time=float("nan") if plan.fork_time is None else float(plan.fork_time),
                        simulated_time=simulated, cpu_time=cpu, case_toml=dumps_case(plan.base),
                        bit_rpm_at_kick=kick_rpm, bit_turning_from=turning_from, set_rpm=float(plan.base.rpm))
    return result


# A kick into rolling whirl needs the BHA turning: below this share of the
# set speed at the kick (a bit whose torque grows with the WOB still held
# while the string winds up, say) the probe and the map say so.
_KICK_SPIN_SHARE = 0.25


def kick_met_standing_bit(bit_rpm_at_kick: float, set_rpm: float) -> bool:
    """Whether a kick met a BHA that hardly turned: the bit below a quarter
    of the set speed (rpm, both) over the half second before the kick. Such
    a kick cannot start rolling whirl, so its start says nothing about
    whether the BHA whirls once it turns (docs/whirl.md, "The kick time, not
    the WOB")."""
    return bool(math.isfinite(bit_rpm_at_kick) and set_rpm > 0 and bit_rpm_at_kick < _KICK_SPIN_SHARE * set_rpm)


def kick_spin_warning(probe: xr.Dataset) -> str | None:
    """The warning for a probe whose kicks met a BHA that was hardly turning
    (the bit below a quarter of the set speed over the half second before
    the kick), else None."""
    if all(str(start) == "quiet" for start in probe.start.values):
        return None
    at, nominal = float(probe.attrs.get("bit_rpm_at_kick", np.nan)), float(probe.attrs.get("set_rpm", np.nan))
    if not kick_met_standing_bit(at, nominal):
        return None
    return (f"warning: at the kick ({probe.attrs['kick_time']:.4g} s) the bit turned at {at:.3g} rpm of the set "
            f"{nominal:g} rpm: a collar that hardly turns cannot be kicked into rolling whirl (the string still "
            "winding up to the bit's torque?); give a kick time after the bit has broken free"
            + _turning_hint(float(probe.attrs.get("bit_turning_from", np.nan)), nominal))


def _turning_hint(turning_from: float, set_rpm: float) -> str:
    """When the quiet start's bit turned at a quarter of the set speed, as the end of a warning."""
    if not math.isfinite(turning_from):
        return ""
    return f" (the quiet start's bit turns at {_KICK_SPIN_SHARE * set_rpm:.3g} rpm from {seconds(turning_from)})"


def format_probe(probe: xr.Dataset) -> str:
    """A short table of a :func:`whirl_probe` result, one line per start and probe."""
    lines = [f"whirl probe: {seconds(probe.attrs['duration'])} per start, kicks at "
             f"{seconds(probe.attrs['kick_time'])} on "
             f"{probe.attrs['kick_span'][0]:g}–{probe.attrs['kick_span'][1]:g} m above the bit, "
             f"analysed from {seconds(probe.attrs['settle'])}",
             f"{'start':<10}{'probe m':>8}  {'mode':<28}{'ends in (see below)':<28}{'GRMS g':>8}{'f_dom Hz':>9}"
             f"{'f_rev Hz':>9}{'f_roll Hz':>10}{'contact':>8}{'rpm range':>12}"]
    for s, start in enumerate(probe.start.values):
        for k, p in enumerate(probe.probe.values):
            v = {name: probe[name].values[s, k] for name in probe.data_vars if probe[name].dims == ("start", "probe")}
            lines.append(f"{start:<10}{p:>8g}  {v['mode']:<28}{v['final_mode']:<28}{v['grms']:>8.3f}"
                         f"{v['dominant_frequency']:>9.2f}"
                         f"{v['revolution_frequency']:>9.2f}{v['rolling_frequency']:>10.2f}"
                         f"{v['contact_share']:>8.2f}{v['rpm_min']:>6.0f}–{v['rpm_max']:<5.0f}")
    if "final_from" in probe:  # the interval each start's "ends in" class covers
        lines.append(f"ends in: the class over each start's last {seconds(_FINAL_WINDOW)} (or its analysed "
                     "interval, if shorter): " + ", ".join(
                         f"{start} {seconds(probe.final_from.values[s]).removesuffix(' s')}–"
                         f"{seconds(probe.simulated_time.values[s])}" for s, start in enumerate(probe.start.values)))
    lines.append("stick–slip of the bit (severity, share of the time stuck): " + ", ".join(
        f"{start} {probe.stick_slip.values[s]:.2f} ({probe.stuck_share.values[s]:.0%} stuck)"
        for s, start in enumerate(probe.start.values)))
    lines.append(f"attractors (what the starts end in): {probe.attrs['attractors']}"
                 + (" (more than one: the answer depends on how the string is started)"
                    if probe.attrs["multiple_attractors"] else ""))
    lines.append(f"worst GRMS {probe.attrs['worst_grms']:.3f} g (start '{probe.attrs['worst_start']}')")
    warning = kick_spin_warning(probe)
    if warning:
        lines.append(warning)
    return "\n".join(lines)
