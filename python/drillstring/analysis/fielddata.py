"""Downhole and surface field data: reading, the per-minute GRMS severity, and
comparison with simulations.

The procedure is the seed paper's for its downhole measurements
(STUDIES.md): a memory vibration sub 3 m above the bit samples lateral
acceleration at 1000 Hz; each minute is cut into equal windows, samples beyond
the sensor's range are replaced by a moving average, the GRMS of each window
is computed, and the largest window value is that minute's severity. Surface
logs of rotary speed and WOB come at 1 Hz and give each minute its operating
point.

Typical use::

    from drillstring import fielddata as fd
    acc = fd.read_downhole_csv("sub.csv")              # time_s,lateral_acc_g
    surface = fd.read_surface_csv("surface.csv")       # time_s,rpm,wob_kN
    minutes = fd.per_minute_grms(acc, limit=50.0)      # sensor range ±50 g
    ops = fd.match_surface(minutes, surface)
    fig = fd.plot_grms_vs_operating_point(minutes, ops)
    fig.savefig("grms.png")

File layouts
------------

Both readers take comma-separated text with one header line naming the
columns, then one sample per line. Lines starting with ``#`` (and anything
after a ``#`` on a line) are comments; blank lines are skipped; a UTF-8 byte
order mark is accepted. Errors name the file, the line and the column.

Downhole (:func:`read_downhole_csv`)::

    # memory sub S/N 1234, 3 m above the bit, range ±50 g
    time_s,lateral_acc_g
    0.000,0.0132
    0.001,-0.0410
    ...

``time_s`` in seconds, strictly increasing and evenly spaced at the sampling
rate (1000 Hz by default); the acceleration in g (``lateral_acc_g``) or in
m/s² (``lateral_acc_m_s2``, converted with the standard gravity
9.80665 m/s², the g of accelerometer ratings).

Surface (:func:`read_surface_csv`)::

    time_s,rpm,wob_kN
    0,99.8,49.6
    1,100.1,50.2
    ...

``time_s`` on the same clock as the downhole record (or give
:func:`match_surface` the offset), strictly increasing at about 1 Hz (gaps are
allowed); rotary speed in rev/min and weight on bit in kN.

GRMS
----

GRMS of a window is √(mean a²) of the acceleration in g, without removing the
mean, as the paper and model.md §7 define it for simulations (its a_r is a
magnitude, whose mean is part of the severity). Simulated GRMS divides a_r by
the model's g (9.81 m/s²); field data in m/s² use 9.80665 m/s²: the 0.03 %
difference is far below anything either can resolve.

Plots are built on :class:`matplotlib.figure.Figure` with the Agg canvas, so
they need no display and do not touch pyplot's global state.
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

__all__ = [
    "STANDARD_GRAVITY",
    "FieldDataError",
    "DownholeRecord",
    "SurfaceRecord",
    "MinuteGRMS",
    "MinuteOperatingPoints",
    "read_downhole_csv",
    "read_surface_csv",
    "clean_out_of_range",
    "per_minute_grms",
    "match_surface",
    "plot_grms_vs_operating_point",
    "plot_simulated_vs_measured",
]

STANDARD_GRAVITY = 9.80665  # m/s², the g of accelerometer ratings (ISO 80000-3)

PathLike = Union[str, "os.PathLike[str]"]


class FieldDataError(ValueError):
    """A field-data file that cannot be used; the message names the file, the
    line and, where it applies, the column."""


# --------------------------------------------------------------------------
# Records


@dataclass(frozen=True)
class DownholeRecord:
    """Lateral acceleration from a downhole memory sub.

    Attributes:
        path: the file it was read from.
        time: sample times, s (evenly spaced).
        lateral_acc_g: lateral acceleration, g.
        sample_rate: measured sampling rate, (n − 1)/(t_last − t_first), Hz.
    """

    path: str
    time: np.ndarray
    lateral_acc_g: np.ndarray
    sample_rate: float

    @property
    def dt(self) -> float:
        """Sampling interval 1/sample_rate, s."""
        return 1.0 / self.sample_rate


@dataclass(frozen=True)
class SurfaceRecord:
    """Surface log of rotary speed and weight on bit.

    Attributes:
        path: the file it was read from.
        time: sample times, s.
        rpm: rotary speed, rev/min.
        wob_kN: weight on bit, kN.
    """

    path: str
    time: np.ndarray
    rpm: np.ndarray
    wob_kN: np.ndarray


@dataclass(frozen=True)
class MinuteGRMS:
    """Per-minute vibration severity of a downhole record.

    Attributes:
        start: start time of each minute, s (the time of its first sample).
        grms: severity of each minute, the largest window GRMS, g.
        window_grms: GRMS of every window, g, shape (minutes, windows).
        replaced: samples replaced as out of range in each minute.
        duration: length of one minute in samples × dt, s (60 s up to the
            rounding of 60/dt to whole samples).
        unused_samples: samples after the last complete minute, left out.
    """

    start: np.ndarray
    grms: np.ndarray
    window_grms: np.ndarray
    replaced: np.ndarray
    duration: float
    unused_samples: int


@dataclass(frozen=True)
class MinuteOperatingPoints:
    """Surface operating point of each minute (means over the minute).

    Attributes:
        start: start time of each minute on the downhole clock, s.
        rpm, wob_kN: mean rotary speed (rev/min) and weight on bit (kN);
            NaN where the surface log has no sample in the minute.
        rpm_std, wob_kN_std: their standard deviations over the minute (how
            steady the operating point was), NaN without samples.
        samples: surface samples found in each minute.
    """

    start: np.ndarray
    rpm: np.ndarray
    wob_kN: np.ndarray
    rpm_std: np.ndarray
    wob_kN_std: np.ndarray
    samples: np.ndarray


# --------------------------------------------------------------------------
# Reading CSV files


def _fmt_path(path: PathLike) -> str:
    return os.fspath(path)


def _strip_comment(line: str) -> str:
    return line.split("#", 1)[0].strip()


def _read_header(path: str, layouts: Sequence[Sequence[str]]) -> tuple[int, tuple[str, ...]]:
    """Line number and column names of the header, which must be one of
    ``layouts`` (names compared without case and surrounding blanks)."""
    with open(path, encoding="utf-8-sig", newline="") as f:
        for number, raw in enumerate(f, start=1):
            text = _strip_comment(raw)
            if not text:
                continue
            names = tuple(part.strip().lower() for part in text.split(","))
            for layout in layouts:
                if names == tuple(name.lower() for name in layout):
                    return number, tuple(layout)
            wanted = " or ".join(repr(",".join(layout)) for layout in layouts)
            raise FieldDataError(
                f"{path}, line {number}: header {text!r} must be {wanted}"
            )
    raise FieldDataError(f"{path}: no header line (the file is empty or all comments)")


def _data_lines(path: str, header_line: int):
    """(line number, text without comment) of every data line after the header."""
    with open(path, encoding="utf-8-sig", newline="") as f:
        for number, raw in enumerate(f, start=1):
            if number <= header_line:
                continue
            text = _strip_comment(raw)
            if text:
                yield number, text


def _find_bad_value(path: str, header_line: int, names: tuple[str, ...]) -> str | None:
    """The message for the first line that does not hold len(names) finite
    numbers, or None if every line does."""
    for number, text in _data_lines(path, header_line):
        fields = text.split(",")
        if len(fields) != len(names):
            return (f"{path}, line {number}: expected {len(names)} comma-separated values "
                    f"({','.join(names)}), found {len(fields)}")
        for column, (field, name) in enumerate(zip(fields, names), start=1):
            try:
                value = float(field)
            except ValueError:
                return (f"{path}, line {number}, column {column} ({name}): "
                        f"{field.strip()!r} is not a number")
            if not math.isfinite(value):
                return (f"{path}, line {number}, column {column} ({name}): "
                        f"{field.strip()!r} is not a finite number")
    return None


def _line_of_row(path: str, header_line: int, row: int) -> int:
    """Line number of data row ``row`` (0-based)."""
    for k, (number, _) in enumerate(_data_lines(path, header_line)):
        if k == row:
            return number
    raise IndexError(row)  # pragma: no cover - rows come from the same file


def _read_table(path: str, layouts: Sequence[Sequence[str]]) -> tuple[tuple[str, ...], np.ndarray, int]:
    """Column names, data (rows × columns, all finite) and header line."""
    header_line, names = _read_header(path, layouts)
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            for _ in range(header_line):
                f.readline()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
                data = np.loadtxt(f, delimiter=",", comments="#", ndmin=2, dtype=float)
    except ValueError as error:
        message = _find_bad_value(path, header_line, names)
        raise FieldDataError(message or f"{path}: {error}") from None
    if data.size == 0:
        data = data.reshape(0, len(names))
    if data.shape[1] != len(names) or not np.all(np.isfinite(data)):
        message = _find_bad_value(path, header_line, names)
        raise FieldDataError(message or f"{path}: expected {len(names)} columns")
    if data.shape[0] < 2:
        raise FieldDataError(f"{path}: {data.shape[0]} data line(s); at least 2 samples are needed")
    return names, data, header_line


def _check_increasing(path: str, header_line: int, time: np.ndarray) -> np.ndarray:
    """Intervals between samples; FieldDataError at the first that is not > 0."""
    intervals = np.diff(time)
    bad = np.flatnonzero(~(intervals > 0))
    if bad.size:
        row = int(bad[0]) + 1
        line, previous = _line_of_row(path, header_line, row), _line_of_row(path, header_line, row - 1)
        raise FieldDataError(
            f"{path}, line {line}, column 1 (time_s): time {float(time[row])!r} s does not come "
            f"after {float(time[row - 1])!r} s on line {previous}; time must strictly increase"
        )
    return intervals


def _positive(name: str, value: Any, unit: str = "") -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or not value > 0:
        shown = f"{value!r} {unit}".strip()
        raise ValueError(f"{name} = {shown} must be a positive number")
    return float(value)


def _whole(name: str, value: Any, least: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < least:
        raise ValueError(f"{name} = {value!r} must be a whole number of at least {least}")
    return int(value)


def read_downhole_csv(path: PathLike, sample_rate: float = 1000.0,
                      rate_tolerance: float = 0.01) -> DownholeRecord:
    """Read a downhole lateral-acceleration record (layout in the module docs).

    Args:
        path: CSV file with the header ``time_s,lateral_acc_g`` or
            ``time_s,lateral_acc_m_s2``.
        sample_rate: nominal sampling rate, Hz (the paper's sub: 1000 Hz).
        rate_tolerance: largest relative deviation of any sampling interval
            from 1/sample_rate (default 1 %). The per-minute windows count
            samples, so the record must be evenly sampled: split a file with
            gaps into pieces.

    Returns:
        A :class:`DownholeRecord`, acceleration in g.

    Raises:
        FieldDataError: (a ValueError) naming the file, line and column of
            the first problem: header, a value that is not a finite number,
            a wrong number of values, time not increasing, or an interval off
            the sampling rate.
    """
    path = _fmt_path(path)
    rate = _positive("sample_rate", sample_rate, "Hz")
    tol = _positive("rate_tolerance", rate_tolerance)
    names, data, header_line = _read_table(
        path, [("time_s", "lateral_acc_g"), ("time_s", "lateral_acc_m_s2")]
    )
    time, acc = data[:, 0].copy(), data[:, 1].copy()
    if names[1] == "lateral_acc_m_s2":
        acc /= STANDARD_GRAVITY
    intervals = _check_increasing(path, header_line, time)
    nominal = 1.0 / rate
    off = np.flatnonzero(np.abs(intervals - nominal) > tol * nominal)
    if off.size:
        row = int(off[0]) + 1
        line = _line_of_row(path, header_line, row)
        raise FieldDataError(
            f"{path}, line {line}, column 1 (time_s): {intervals[row - 1] * 1e3:.6g} ms after the "
            f"previous sample, but sample_rate = {rate:g} Hz needs {nominal * 1e3:.6g} ms "
            f"(± {tol:.3g} relative); the record must be evenly sampled (split it at gaps)"
        )
    measured = (time.size - 1) / (time[-1] - time[0])
    return DownholeRecord(path, time, acc, float(measured))


def read_surface_csv(path: PathLike, sample_rate: float = 1.0,
                     rate_tolerance: float = 0.05) -> SurfaceRecord:
    """Read a surface log of rotary speed and WOB (layout in the module docs).

    Args:
        path: CSV file with the header ``time_s,rpm,wob_kN``.
        sample_rate: nominal logging rate, Hz (1 Hz).
        rate_tolerance: largest relative deviation of the *median* interval
            from 1/sample_rate (default 5 %). Single intervals may differ:
            gaps in a surface log only leave minutes with fewer samples.

    Returns:
        A :class:`SurfaceRecord`.

    Raises:
        FieldDataError: naming the file, line and column, as
            :func:`read_downhole_csv`; a median interval off the rate names
            the file.
    """
    path = _fmt_path(path)
    rate = _positive("sample_rate", sample_rate, "Hz")
    tol = _positive("rate_tolerance", rate_tolerance)
    _, data, header_line = _read_table(path, [("time_s", "rpm", "wob_kN")])
    time = data[:, 0].copy()
    intervals = _check_increasing(path, header_line, time)
    median = float(np.median(intervals))
    if abs(median - 1.0 / rate) > tol / rate:
        raise FieldDataError(
            f"{path}: the median interval between samples is {median:.6g} s, but "
            f"sample_rate = {rate:g} Hz needs {1.0 / rate:.6g} s (± {tol:.3g} relative)"
        )
    return SurfaceRecord(path, time, data[:, 1].copy(), data[:, 2].copy())


# --------------------------------------------------------------------------
# Cleaning and GRMS


def _clean(signal: Any, limit: float, window: int) -> tuple[np.ndarray, np.ndarray]:
    """Cleaned copy of ``signal`` and the mask of the samples replaced."""
    a = np.array(signal, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"signal must be one-dimensional, got shape {a.shape}")
    limit = _positive("limit", limit)
    window = _whole("window", window, 1)
    if window % 2 == 0:
        raise ValueError(f"window = {window} must be odd (the sample and (window − 1)/2 "
                         "neighbours on each side)")
    with np.errstate(invalid="ignore"):
        good = np.isfinite(a) & (np.abs(a) <= limit)
    bad = np.flatnonzero(~good)
    if bad.size == 0:
        return a, ~good
    half = window // 2
    # Sums and counts of in-range samples over [i − half, i + half] from
    # cumulative sums (index k of `total` is the sum of the first k samples).
    total = np.concatenate(([0.0], np.cumsum(np.where(good, a, 0.0))))
    count = np.concatenate(([0], np.cumsum(good)))
    lo = np.maximum(bad - half, 0)
    hi = np.minimum(bad + half + 1, a.size)
    n = count[hi] - count[lo]
    if np.any(n == 0):
        first = int(bad[np.flatnonzero(n == 0)[0]])
        raise ValueError(
            f"sample {first} (and {int(np.count_nonzero(n == 0)) - 1} more) has no in-range "
            f"sample within window = {window} samples around it (|a| ≤ limit = {limit:g}): "
            "widen the window"
        )
    a[bad] = (total[hi] - total[lo]) / n
    return a, ~good


def clean_out_of_range(signal: Any, limit: float, window: int) -> np.ndarray:
    """Replace samples beyond the sensor's range by a moving average.

    A sample is out of range when |a| > ``limit`` or it is not finite. It is
    replaced by the mean of the in-range samples among the ``window``
    samples centred on it (itself and (window − 1)/2 neighbours on each side,
    fewer at the ends of the signal); out-of-range neighbours take no part,
    so a burst of spikes is bridged by the good samples around it. In-range
    samples are returned unchanged.

    Choose ``window`` short against the period of the vibration, so the
    average follows the signal (11 samples = 11 ms at 1000 Hz; whirl of a
    few to some tens of Hz has periods of 20–500 ms), and long enough to
    bridge the longest burst of out-of-range samples. A saturating sensor
    reads exactly ± its range: pass a limit a little below the range to treat
    such samples as out of range.

    Args:
        signal: samples (1-D), in the unit of ``limit``.
        limit: sensor range, > 0 (g for an acceleration in g).
        window: odd number of samples of the centred window.

    Returns:
        A cleaned copy, float.

    Raises:
        ValueError: bad arguments, or an out-of-range sample with no in-range
            sample in its window (the message names it).
    """
    return _clean(signal, limit, window)[0]


def per_minute_grms(signal: Any, dt: float | None = None, windows_per_minute: int = 6,
                    limit: float | None = None, clean_window: int = 11,
                    t0: float | None = None) -> MinuteGRMS:
    """Per-minute vibration severity: the largest window GRMS of each minute.

    The signal is first cleaned (:func:`clean_out_of_range` with ``limit``
    and ``clean_window``, over the whole record so that windows borrow
    neighbours across their edges). It is then cut into minutes of
    round(60/dt) samples from its first sample (an incomplete last minute
    is left out and counted in ``unused_samples``), each minute into
    ``windows_per_minute`` equal windows (whole samples; they differ by at
    most one sample when the minute does not divide evenly), and
    GRMS = √(mean a²) is computed per window. A minute's severity is its
    largest window value (STUDIES.md).

    Args:
        signal: lateral acceleration in g (1-D), or a :class:`DownholeRecord`
            (then ``dt`` and ``t0`` default to its own).
        dt: sampling interval, s.
        windows_per_minute: windows per minute (6 gives 10 s windows, as the
            paper's simulations use).
        limit: sensor range, g; None skips cleaning (then the signal must be
            all finite).
        clean_window: odd window of the moving average, samples.
        t0: time of the first sample, s (default 0, or the record's).

    Returns:
        A :class:`MinuteGRMS`.
    """
    if isinstance(signal, DownholeRecord):
        dt = signal.dt if dt is None else dt
        t0 = float(signal.time[0]) if t0 is None else t0
        signal = signal.lateral_acc_g
    if dt is None:
        raise ValueError("dt must be given (the sampling interval, s) unless signal is a DownholeRecord")
    dt = _positive("dt", dt, "s")
    t0 = 0.0 if t0 is None else float(t0)
    windows = _whole("windows_per_minute", windows_per_minute)
    per_minute = int(round(60.0 / dt))
    if windows > per_minute:
        raise ValueError(f"windows_per_minute = {windows} exceeds the {per_minute} samples of a minute")
    if limit is None:
        a = np.array(signal, dtype=float)
        if a.ndim != 1:
            raise ValueError(f"signal must be one-dimensional, got shape {a.shape}")
        replaced_mask = np.zeros(a.size, dtype=bool)
        if not np.all(np.isfinite(a)):
            first = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(f"signal[{first}] = {float(a[first])!r} is not finite: give limit "
                             "(the sensor range) to replace such samples")
    else:
        a, replaced_mask = _clean(signal, limit, clean_window)
    minutes = a.size // per_minute
    if minutes == 0:
        raise ValueError(f"signal of {a.size} samples ({a.size * dt:g} s) is shorter than one "
                         f"minute ({per_minute} samples at dt = {dt:g} s)")
    used = minutes * per_minute
    square = (a[:used] ** 2).reshape(minutes, per_minute)
    edges = np.round(np.arange(windows + 1) * per_minute / windows).astype(int)
    window_grms = np.sqrt(np.add.reduceat(square, edges[:-1], axis=1) / np.diff(edges))
    return MinuteGRMS(
        start=t0 + np.arange(minutes) * per_minute * dt,
        grms=window_grms.max(axis=1),
        window_grms=window_grms,
        replaced=replaced_mask[:used].reshape(minutes, per_minute).sum(axis=1),
        duration=per_minute * dt,
        unused_samples=int(a.size - used),
    )


def match_surface(minutes: MinuteGRMS | Sequence[float], surface: SurfaceRecord,
                  clock_offset: float = 0.0) -> MinuteOperatingPoints:
    """Mean rotary speed and WOB of the surface log over each minute.

    Minute k covers downhole times [start_k, start_k + duration), that is
    surface times [start_k + clock_offset, start_k + clock_offset + duration).

    Args:
        minutes: a :class:`MinuteGRMS`, or minute start times, s (then each
            lasts 60 s).
        surface: the surface log.
        clock_offset: surface time minus downhole time of the same instant,
            s (0 when both share a clock).

    Returns:
        A :class:`MinuteOperatingPoints`; minutes without surface samples
        hold NaN.
    """
    if isinstance(minutes, MinuteGRMS):
        start, duration = np.asarray(minutes.start, dtype=float), minutes.duration
    else:
        start, duration = np.atleast_1d(np.asarray(minutes, dtype=float)), 60.0
        if start.ndim != 1 or not np.all(np.isfinite(start)):
            raise ValueError("minutes must be a MinuteGRMS or a 1-D sequence of finite start times, s")
    if not isinstance(surface, SurfaceRecord):
        raise ValueError(f"surface = {surface!r} must be a SurfaceRecord (read_surface_csv)")
    if isinstance(clock_offset, bool) or not isinstance(clock_offset, numbers.Real) \
            or not math.isfinite(clock_offset):
        raise ValueError(f"clock_offset = {clock_offset!r} must be a finite number of seconds")
    begin = np.searchsorted(surface.time, start + clock_offset, side="left")
    end = np.searchsorted(surface.time, start + clock_offset + duration, side="left")
    n = end - begin
    out = {key: np.full(start.size, np.nan) for key in ("rpm", "wob", "rpm_std", "wob_std")}
    for k in np.flatnonzero(n > 0):
        rpm, wob = surface.rpm[begin[k]:end[k]], surface.wob_kN[begin[k]:end[k]]
        out["rpm"][k], out["wob"][k] = rpm.mean(), wob.mean()
        out["rpm_std"][k], out["wob_std"][k] = rpm.std(), wob.std()
    return MinuteOperatingPoints(start, out["rpm"], out["wob"], out["rpm_std"], out["wob_std"], n)


# --------------------------------------------------------------------------
# Plots


def _figure(figsize: tuple[float, float]):
    """A Figure on the Agg canvas (no display, no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _vector(name: str, value: Any) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {a.shape}")
    return a


def plot_grms_vs_operating_point(grms: MinuteGRMS | Sequence[float],
                                 rpm: MinuteOperatingPoints | Sequence[float],
                                 wob_kN: Sequence[float] | None = None, *,
                                 critical_load_kN: float | None = None,
                                 title: str | None = None,
                                 figsize: tuple[float, float] = (10.0, 4.0)):
    """Per-minute GRMS against rotary speed and against WOB, two panels.

    The rpm panel colours each minute by its WOB and the WOB panel by its
    rpm, so that one can see which of the two drives the severity. Minutes
    with a NaN in any of the three values are left out.

    Args:
        grms: severities, g (a :class:`MinuteGRMS` or a sequence).
        rpm: mean rotary speed per minute, rev/min, or a
            :class:`MinuteOperatingPoints` (then ``wob_kN`` comes from it).
        wob_kN: mean WOB per minute, kN.
        critical_load_kN: if given, a dashed line at this WOB (e.g. the
            collar's critical buckling load from
            :func:`drillstring.formulas.critical_buckling_load` / 1e3): the
            paper's severity drops once the WOB passes it.
        title: figure title.
        figsize: inches.

    Returns:
        The :class:`matplotlib.figure.Figure`.
    """
    g = _vector("grms", grms.grms if isinstance(grms, MinuteGRMS) else grms)
    if isinstance(rpm, MinuteOperatingPoints):
        if wob_kN is None:
            wob_kN = rpm.wob_kN
        rpm = rpm.rpm
    if wob_kN is None:
        raise ValueError("wob_kN must be given unless rpm is a MinuteOperatingPoints")
    r, w = _vector("rpm", rpm), _vector("wob_kN", wob_kN)
    if not g.size == r.size == w.size:
        raise ValueError(f"grms, rpm and wob_kN must have one value per minute; "
                         f"got {g.size}, {r.size} and {w.size}")
    keep = np.isfinite(g) & np.isfinite(r) & np.isfinite(w)
    g, r, w = g[keep], r[keep], w[keep]

    fig = _figure(figsize)
    ax_rpm, ax_wob = fig.subplots(1, 2, sharey=True)
    points = ax_rpm.scatter(r, g, c=w, cmap="viridis", s=18)
    fig.colorbar(points, ax=ax_rpm, label="WOB, kN")
    ax_rpm.set(xlabel="rotary speed, rpm", ylabel="GRMS, g", title="GRMS vs rotary speed")
    points = ax_wob.scatter(w, g, c=r, cmap="plasma", s=18)
    fig.colorbar(points, ax=ax_wob, label="rotary speed, rpm")
    ax_wob.set(xlabel="WOB, kN", title="GRMS vs WOB")
    if critical_load_kN is not None:
        critical = _positive("critical_load_kN", critical_load_kN, "kN")
        ax_wob.axvline(critical, color="k", linestyle="--", linewidth=1,
                       label=f"critical buckling load {critical:.4g} kN")
        ax_wob.legend(loc="best", fontsize="small")
    for ax in (ax_rpm, ax_wob):
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


def _summary(label: str, value: Any) -> tuple[float, float, float, int]:
    """(centre, low, high, n) of one GRMS entry: a number, or the median and
    min–max of a sequence (NaNs left out)."""
    a = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    a = a[np.isfinite(a)]
    if a.size == 0:
        raise ValueError(f"GRMS of {label!r} = {value!r} holds no finite value")
    return float(np.median(a)), float(a.min()), float(a.max()), int(a.size)


def plot_simulated_vs_measured(simulated: Mapping[str, Any], measured: Mapping[str, Any], *,
                               ylabel: str = "GRMS, g", title: str | None = None,
                               figsize: tuple[float, float] | None = None):
    """Simulated and measured GRMS side by side, one pair of bars per label.

    Labels are typically operating points ("100 rpm, 50 kN") or BHA
    variants; they are taken in the order of ``simulated``, then those only
    in ``measured``. A value may be one number, or a sequence (e.g. the
    per-minute severities of every minute at that operating point, or
    several probes): the bar is then its median and the whisker spans its
    minimum to maximum, with the count written above it.

    Args:
        simulated: label → GRMS, g.
        measured: label → GRMS, g.
        ylabel, title: axis label and figure title.
        figsize: inches (default grows with the number of labels).

    Returns:
        The :class:`matplotlib.figure.Figure`.
    """
    if not isinstance(simulated, Mapping) or not isinstance(measured, Mapping):
        raise ValueError("simulated and measured must be dicts of label → GRMS")
    labels = list(simulated) + [k for k in measured if k not in simulated]
    if not labels:
        raise ValueError("simulated and measured are both empty: nothing to plot")
    fig = _figure(figsize or (max(6.0, 1.2 * len(labels) + 2.0), 4.5))
    ax = fig.subplots()
    x = np.arange(len(labels))
    width = 0.38
    for offset, data, name, color in ((-width / 2, simulated, "simulated", "tab:blue"),
                                      (width / 2, measured, "measured", "tab:orange")):
        xs, centre, low, high, counts = [], [], [], [], []
        for i, label in enumerate(labels):
            if label in data:
                c, lo, hi, n = _summary(str(label), data[label])
                xs.append(x[i] + offset)
                centre.append(c)
                low.append(c - lo)
                high.append(hi - c)
                counts.append(n)
        if not xs:
            continue
        ax.bar(xs, centre, width, label=name, color=color)
        spread = [i for i, n in enumerate(counts) if n > 1]  # whiskers only for sequences
        if spread:
            ax.errorbar([xs[i] for i in spread], [centre[i] for i in spread],
                        yerr=[[low[i] for i in spread], [high[i] for i in spread]],
                        fmt="none", ecolor="k", capsize=3, linewidth=1)
            for i in spread:
                ax.annotate(f"n={counts[i]}", (xs[i], centre[i] + high[i]), ha="center",
                            va="bottom", fontsize="x-small")
    ax.set_xticks(x, [str(label) for label in labels], rotation=30 if len(labels) > 4 else 0,
                  ha="right" if len(labels) > 4 else "center")
    ax.set_ylabel(ylabel)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(loc="best")
    if title:
        ax.set_title(title)
    return fig
