"""Metrics of a simulated (or measured) drill-string motion: the output
quantities of model.md §7, the paper's GRMS vibration metric, energy spectra and
a whirl classification of time windows.

Frames and signs are those of docs/model.md: inertial X, Y, Z with Z up, the
string turning clockwise seen from above (Ω_z > 0), v_t > 0 for backward
whirl. SI units throughout; GRMS is in g (g = 9.81 m/s²), frequencies in Hz,
``rpm`` in rev/min as stored in result files.

Contents:

- point quantities: :func:`lateral_deviation_ratio` (Eq. 30),
  :func:`revolution_speed` (Eq. 31), :func:`lateral_acceleration` (Eq. 33),
  :func:`sensor_acceleration`, :func:`bending_stress` (Eq. 34);
- vibration severity: :func:`grms`, :func:`max_grms`, :func:`bha_grms`;
- spectra: :func:`esd`, :func:`dominant_frequency`;
- whirl: :func:`revolution_rate`, :func:`classify_whirl` → :class:`WhirlState`,
  :func:`whirl_modes`, :func:`probe_geometry`, :func:`relative_contact_speed`;
- where the string touches the wall: :func:`wall_contact_along`,
  :func:`contact_intervals`.

Which acceleration: the result variables ``ar``/``probe_ar`` are Eq. 33 (body
dv/dt of the centroid, what the paper uses); ``ar_sensor``/``probe_ar_sensor``
are what an accelerometer fixed in the collar reads (lateral part of
dv/dt + Ω×v). :func:`bha_grms` uses ``probe_ar`` unless told otherwise.

docs/metrics.md describes every function and the whirl criteria.
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass
from typing import Any, Union

import numpy as np
import xarray as xr

from ..formulas import G

__all__ = [
    "G",
    "MODES",
    "lateral_deviation_ratio",
    "revolution_speed",
    "lateral_acceleration",
    "sensor_acceleration",
    "bending_stress",
    "grms",
    "max_grms",
    "StickSlip",
    "stick_slip_severity",
    "bha_grms",
    "esd",
    "dominant_frequency",
    "revolution_rate",
    "WhirlState",
    "classify_whirl",
    "whirl_modes",
    "probe_geometry",
    "relative_contact_speed",
    "wall_contact_along",
    "contact_intervals",
]

# The modes classify_whirl returns, in the order of docs/metrics.md.
MODES = (
    "no contact",
    "forward whirl",
    "backward whirl (rolling)",
    "backward whirl (sliding)",
    "irregular",
    "helical buckling",
    "buckling–whirl competition",
)

ResultLike = Union[xr.Dataset, str, "os.PathLike[str]"]


# --------------------------------------------------------------------------
# Point quantities (model.md §7, paper Section 2.4)



PAPER_SETTLE = 60.0  # s, the paper's settling time before GRMS windows
PAPER_WINDOW = 10.0  # s, the paper's GRMS window
SHORT_WINDOWS = 6  # windows after the first half of a short run
# A probe counts as touching the wall while R ≥ this (R = 1 at the wall and
# slightly above while the penalty contact is compressed; docs/metrics.md).
CONTACT_R = 0.98
# Below this share of contact time a probe only grazes the wall.
MIN_CONTACT_SHARE = 0.05


def grms_windows(duration: float, settle: float | None = None,
                     window: float | None = None) -> tuple[float, float, bool]:
    """Settling time and GRMS window for a run of ``duration`` s.

    The paper's 60 s and 10 s when the run covers at least their sum (70 s);
    otherwise the first half of the run settles and the rest is cut into six
    windows. A ``settle`` or ``window`` given is used as is.

    Returns:
        (settle s, window s, adapted: True when the paper's values were
        replaced because the run is too short).
    """
    if settle is not None and window is not None:
        return float(settle), float(window), False
    if duration >= PAPER_SETTLE + PAPER_WINDOW:
        return (PAPER_SETTLE if settle is None else float(settle),
                PAPER_WINDOW if window is None else float(window), False)
    s = 0.5 * duration if settle is None else float(settle)
    w = (duration - s) / SHORT_WINDOWS if window is None else float(window)
    return s, w, True



def lateral_deviation_ratio(x: Any, y: Any, clearance: Any) -> np.ndarray:
    """Lateral deviation ratio R = √(X² + Y²)/r_c (Eq. 30), dimensionless.

    Args:
        x, y: inertial lateral position of the centroid, m (the hole axis is
            X = Y = 0).
        clearance: radial clearance r_c = hole radius − contact radius, m
            (broadcast against x, y).

    Returns:
        R (0 on the axis, 1 touching the wall, slightly above 1 while the
        penalty contact is compressed); NaN where the clearance is not
        positive (the full-gauge bit, whose R the result files also store as
        NaN).
    """
    x, y, c = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (x, y, clearance)))
    d = np.hypot(x, y)
    out = np.full(d.shape, np.nan)
    np.divide(d, c, out=out, where=c > 0)
    return out


def revolution_speed(x: Any, y: Any, vx: Any, vy: Any) -> np.ndarray:
    """Revolution linear speed v_t = (X v_Y − Y v_X)/d, m/s (Eq. 31).

    Args:
        x, y: inertial lateral position of the centroid, m.
        vx, vy: inertial lateral velocity v_X, v_Y of the centroid, m/s
            (Eq. 32 turns body components into these; a finite difference
            of x and y gives them for a sampled orbit).

    Returns:
        v_t, m/s: > 0 for a counter-clockwise revolution seen from above
        (X towards Y), which is **backward** whirl for a string turning
        clockwise (Ω_z > 0); < 0 forward whirl; 0 where d = √(X² + Y²) = 0.
    """
    x, y, vx, vy = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (x, y, vx, vy)))
    d = np.hypot(x, y)
    out = np.zeros(d.shape)
    np.divide(x * vy - y * vx, d, out=out, where=d > 0)
    return out


def lateral_acceleration(dvx: Any, dvy: Any) -> np.ndarray:
    """Lateral acceleration a_r = √(v̇_x² + v̇_y²), m/s² (Eq. 33).

    This is the paper's a_r and the result files' ``ar``/``probe_ar``: the
    time derivative of the body components of the centroid velocity, without
    the Ω×v transport term (see :func:`sensor_acceleration` for what an
    accelerometer reads).

    Args:
        dvx, dvy: ∂v_x/∂t and ∂v_y/∂t, body components, m/s².
    """
    return np.hypot(np.asarray(dvx, dtype=np.float64), np.asarray(dvy, dtype=np.float64))


def sensor_acceleration(dv: Any, omega: Any, v: Any) -> np.ndarray:
    """Lateral acceleration an accelerometer fixed in the collar reads, m/s²:
    the magnitude of the d1, d2 components of a = v̇ + Ω×v (model.md §7).

    With v the centroid velocity in body components, v̇ + Ω×v is the body
    components of the inertial acceleration (the transport theorem), which
    is what a sensor turning with the section measures (gravity aside: none
    of it is lateral in a vertical hole, g sin I in a deviated one). The result files'
    ``ar_sensor``/``probe_ar_sensor``; Eq. 33 (:func:`lateral_acceleration`)
    drops the Ω×v term.

    Args:
        dv: ∂v/∂t, body components, m/s², shape (..., 3).
        omega: angular velocity Ω, body components, rad/s, shape (..., 3).
        v: centroid velocity, body components, m/s, shape (..., 3).

    Returns:
        √(a_1² + a_2²), m/s², shape (...).
    """
    dv, omega, v = (np.asarray(a, dtype=np.float64) for a in (dv, omega, v))
    for name, a in (("dv", dv), ("omega", omega), ("v", v)):
        if a.ndim == 0 or a.shape[-1] != 3:
            raise ValueError(f"{name} has shape {a.shape}; body vectors need a last axis of length 3")
    a = dv + np.cross(omega, v)
    return np.hypot(a[..., 0], a[..., 1])


def bending_stress(kappa_x: Any, kappa_y: Any, youngs_modulus: float, outer_radius: Any) -> np.ndarray:
    """Bending stress σ_b = E r_o √(κ_x² + κ_y²), Pa (Eq. 34; the paper's ω
    is the curvature–twist κ).

    Args:
        kappa_x, kappa_y: bending curvatures about d1, d2, 1/m.
        youngs_modulus: E, Pa.
        outer_radius: r_o of the pipe body (not the stabilizer blades), m.
    """
    return (youngs_modulus * np.asarray(outer_radius, dtype=np.float64)
            * np.hypot(np.asarray(kappa_x, dtype=np.float64), np.asarray(kappa_y, dtype=np.float64)))


# --------------------------------------------------------------------------
# Windows and GRMS


def _positive(name: str, value: Any, unit: str = "s") -> float:
    if not isinstance(value, numbers.Real) or isinstance(value, bool) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} = {value!r} {unit} must be a positive finite number")
    return float(value)


def _window_slices(n: int, dt: float, window: float, settle: float) -> list[slice]:
    """Consecutive whole windows of a sampled signal after a settling time.

    Sample k is at time k·dt. The first round(settle/dt) samples are dropped
    and the rest cut into windows of ⌊window/dt⌋ samples (never longer than
    asked, so that a run cut into m windows of rest/m gives m windows); a
    partial window at the end is dropped.
    """
    dt = _positive("dt", dt)
    window = _positive("window", window)
    if not isinstance(settle, numbers.Real) or isinstance(settle, bool) or not math.isfinite(settle) or settle < 0:
        raise ValueError(f"settle = {settle!r} s must be a finite number ≥ 0")
    n_settle = round(settle / dt)
    n_window = math.floor(window / dt + 1e-6)
    if n_window < 1:
        raise ValueError(f"window = {window!r} s is shorter than one sample (dt = {dt!r} s)")
    if n - n_settle < n_window:
        raise ValueError(
            f"signal of {n} samples ({n * dt:.6g} s at dt = {dt:g} s) is shorter than "
            f"settle + one window = {settle:g} s + {window:g} s ({n_settle + n_window} samples)"
        )
    count = (n - n_settle) // n_window
    return [slice(n_settle + k * n_window, n_settle + (k + 1) * n_window) for k in range(count)]


def grms(signal: Any, dt: float, window: float = 10.0, settle: float = 60.0) -> np.ndarray:
    """GRMS of each window: RMS of signal/g over consecutive windows, in g.

    The procedure of the paper's simulations (STUDIES.md): drop the first
    ``settle`` seconds, cut the rest into consecutive whole windows of
    ``window`` seconds (a partial last window is dropped), and take
    GRMS_k = √(mean over window k of (a/g)²) with g = 9.81 m/s².

    Args:
        signal: lateral acceleration, m/s², sampled every ``dt``; time along
            axis 0 (further axes, e.g. probes, are kept).
        dt: sampling interval, s (> 0).
        window: window length, s (> 0); ⌊window/dt⌋ samples.
        settle: time dropped at the start, s (≥ 0); round(settle/dt) samples.

    Returns:
        Array of shape (n_windows, ...) in g. NaN samples give NaN windows.

    Raises:
        ValueError: dt or window not positive, or the signal shorter than
            settle + one window (the message gives both lengths).
    """
    a = np.asarray(signal, dtype=np.float64)
    if a.ndim == 0:
        raise ValueError("signal must be an array with time along axis 0, not a scalar")
    slices = _window_slices(a.shape[0], dt, window, settle)
    return np.stack([np.sqrt(np.mean((a[s] / G) ** 2, axis=0)) for s in slices])


def max_grms(signal: Any, dt: float, window: float = 10.0, settle: float = 60.0) -> float:
    """The paper's vibration metric: the largest window GRMS, in g.

    See :func:`grms` for the windows. Args and errors as there; ``signal``
    must be one series (1-D).
    """
    a = np.asarray(signal, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"signal has shape {a.shape}; max_grms takes one series (1-D)")
    return float(np.max(grms(a, dt, window, settle)))


STUCK_RPM = 1.0
"""Bit speed below which the bit counts as stuck, rpm: a bit held by the
velocity-weakening law creeps at ≲ ε_b = 0.05 rad/s ≈ 0.5 rpm (docs/stick-slip.md)."""


@dataclass(frozen=True)
class StickSlip:
    """Stick–slip of the bit speed (:func:`stick_slip_severity`).

    Attributes:
        severity: (max − min)/(2·mean) of the bit speed, the largest over the
            windows (0 steady, 1 when the bit just stops once a cycle, above 1
            when it stands still for part of the cycle); NaN when a window's
            mean speed is not positive.
        stuck_share: share of the time the bit turns slower than ``stuck_rpm``,
            over all the windows.
        window_severity: the severity of each window.
        window_stuck_share: the stuck share of each window.
    """

    severity: float
    stuck_share: float
    window_severity: np.ndarray
    window_stuck_share: np.ndarray


def stick_slip_severity(bit_rpm: Any, dt: float, window: float | None = None, settle: float = 0.0,
                        stuck_rpm: float = STUCK_RPM) -> StickSlip:
    """Stick–slip severity of a bit-speed record: (max − min)/(2·mean) over
    consecutive windows, and the share of the time the bit is stuck.

    The severity index of the torsional-vibration literature (and of rig
    software): 0 for steady rotation, 1 when the speed swings down to zero
    once a cycle, above 1 when the bit stands still part of the time.

    Args:
        bit_rpm: bit speed, rpm, sampled every ``dt`` (1-D).
        dt: sampling interval, s (> 0).
        window: window length, s (> 0; several stick–slip periods); None:
            everything after ``settle`` as one window.
        settle: time dropped at the start, s (≥ 0).
        stuck_rpm: speed below which the bit counts as stuck, rpm (> 0).

    Returns:
        A :class:`StickSlip`: the worst window's severity, the stuck share and
        both per window.

    Raises:
        ValueError: a 1-D signal is not given, dt, window or stuck_rpm not
            positive, or the record shorter than settle + one window.
    """
    a = np.asarray(bit_rpm, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"bit_rpm has shape {a.shape}; stick_slip_severity takes one series (1-D)")
    _positive("stuck_rpm", stuck_rpm, "rpm")
    dt = _positive("dt", dt)
    if window is None:
        window = max(a.size * dt - settle, dt)
    slices = _window_slices(a.size, dt, window, settle)
    severity, stuck = [], []
    for sl in slices:
        w = a[sl]
        mean = float(np.mean(w))
        severity.append((float(np.max(w)) - float(np.min(w))) / (2 * mean) if mean > 0 else float("nan"))
        stuck.append(float(np.mean(w < stuck_rpm)))
    sev = np.array(severity)
    return StickSlip(severity=float(np.max(sev)) if not np.isnan(sev).any() else float("nan"),
                     stuck_share=float(np.mean(stuck)), window_severity=sev, window_stuck_share=np.array(stuck))


def _dataset(result: ResultLike) -> xr.Dataset:
    """A result Dataset; given a path, its probe and surface series are
    loaded and the file closed (the whole-string snapshots, which the
    path-taking functions here never use, stay on disk)."""
    if isinstance(result, xr.Dataset):
        return result
    if isinstance(result, (str, os.PathLike)):
        from ..running.results import open_result

        with open_result(result) as opened:
            snapshots = [v for v in opened.data_vars if "s" in opened[v].dims]
            return opened.drop_vars(snapshots).load()
    raise TypeError(f"result must be an xarray.Dataset or a path, not {type(result).__name__}")


def _probe_dt(result: xr.Dataset) -> float:
    """The probe sampling interval, s (the probes sample on a uniform clock)."""
    t = np.asarray(result["time_probe"].values, dtype=np.float64)
    if t.size < 2:
        raise ValueError(f"the result holds {t.size} probe sample(s); at least 2 are needed")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not dt > 0 or np.max(np.abs(steps - dt)) > 1e-6 * dt + 1e-12:
        raise ValueError("probe samples are not evenly spaced in time_probe")
    return dt


def _window_times(result: xr.Dataset, slices: list[slice], dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Start (time of the first sample) and end (start + its length) of each window, s."""
    t = np.asarray(result["time_probe"].values, dtype=np.float64)
    starts = np.array([t[s.start] for s in slices])
    return starts, starts + np.array([(s.stop - s.start) * dt for s in slices])


def _above_bit(result: xr.Dataset) -> np.ndarray:
    """Distance of each probe node above the bit end of the string, m."""
    return float(result["s"].values[-1]) - np.asarray(result["probe_s"].values, dtype=np.float64)


def bha_grms(
    result: ResultLike,
    depth_range: tuple[float, float] = (0.0, 220.0),
    window: float = 10.0,
    settle: float = 60.0,
    variable: str = "probe_ar",
) -> xr.Dataset:
    """GRMS along the BHA: the window GRMS of every probe within
    ``depth_range`` above the bit, each probe's maximum, and the overall
    maximum with where and when it occurs (the paper's Tables 3–4 metric).

    Args:
        result: a result Dataset (or the path of a result file).
        depth_range: (lowest, highest) requested probe distance above the
            bit, m, inclusive; default the 220 m collar section of Table 2.
        window, settle: as in :func:`grms`, s; settle counts from the first
            probe sample (t = 0 for a fresh run).
        variable: probe series to use, m/s²: ``"probe_ar"`` (Eq. 33, the
            paper's) or ``"probe_ar_sensor"`` (what a collar sensor reads).

    Returns:
        Dataset with dimensions ``window`` and ``probe`` (the selected ones):
        ``grms`` (window, probe) and ``max_grms`` (probe) in g;
        coordinates ``window_start``/``window_end`` (s) and
        ``probe_above_bit`` (distance of the probe node above the bit, m);
        scalars ``overall_max_grms`` (g), ``overall_max_probe`` (requested
        distance above the bit, m) and ``overall_max_window_start`` (s).
        Attributes record window, settle, variable and g.

    Raises:
        ValueError: no probe lies within depth_range (the message names the
            range and the probes), an unknown variable, or too short a run.
    """
    ds = _dataset(result)
    lo, hi = (float(v) for v in depth_range)
    if variable not in ds or ds[variable].dims != ("time_probe", "probe"):
        raise ValueError(f"variable = {variable!r} is not a probe series of the result "
                         "(use 'probe_ar' or 'probe_ar_sensor')")
    distances = np.asarray(ds["probe"].values, dtype=np.float64)
    chosen = np.flatnonzero((distances >= lo) & (distances <= hi))
    if chosen.size == 0:
        raise ValueError(f"no probe lies within depth_range = ({lo:g}, {hi:g}) m above the bit; "
                         f"the probes are at {[float(d) for d in distances]} m")
    dt = _probe_dt(ds)
    signal = np.asarray(ds[variable].values, dtype=np.float64)[:, chosen]
    per_window = grms(signal, dt, window, settle)
    starts, ends = _window_times(ds, _window_slices(signal.shape[0], dt, window, settle), dt)
    per_probe = np.nanmax(per_window, axis=0) if np.isfinite(per_window).any() else np.full(chosen.size, np.nan)
    if np.isfinite(per_window).any():
        kw, kp = np.unravel_index(np.nanargmax(per_window), per_window.shape)
        overall, where, when = float(per_window[kw, kp]), float(distances[chosen][kp]), float(starts[kw])
    else:
        overall = where = when = math.nan
    g_attrs = {"units": "g", "long_name": f"GRMS of {variable} / g"}
    return xr.Dataset(
        {
            "grms": (("window", "probe"), per_window, g_attrs),
            "max_grms": ("probe", per_probe, {"units": "g", "long_name": "largest window GRMS of the probe"}),
            "overall_max_grms": ((), overall, {"units": "g", "long_name": "largest window GRMS over the probes"}),
            "overall_max_probe": ((), where, {"units": "m", "long_name": "probe (distance above the bit) of the largest GRMS"}),
            "overall_max_window_start": ((), when, {"units": "s", "long_name": "start of the window of the largest GRMS"}),
        },
        coords={
            "probe": ("probe", distances[chosen], {"units": "m", "long_name": "requested probe distance above the bit"}),
            "probe_above_bit": ("probe", _above_bit(ds)[chosen], {"units": "m", "long_name": "distance of the probe node above the bit"}),
            "window_start": ("window", starts, {"units": "s"}),
            "window_end": ("window", ends, {"units": "s"}),
        },
        attrs={"window": window, "settle": settle, "variable": variable, "g": G, "depth_range": [lo, hi]},
    )


# --------------------------------------------------------------------------
# Spectra


def esd(signal: Any, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided energy spectral density of a displacement signal.

    The periodogram (``scipy.signal.periodogram``, ``scaling="density"``) of
    the mean-removed signal with a Hann window, times the record length
    T = n·dt. The periodogram is the power spectral density in m²/Hz; times T
    it is the energy spectral density E(f) in m²·s/Hz (= m²·s²), whose
    integral over f ≥ 0 is the energy ∫(x − x̄)² dt of the record, m²·s
    (Parseval; the density scaling normalises by the window's power, so the
    area is kept for tones and broadband signals alike). Only the scale
    differs from the periodogram: peaks and their frequencies are the same.

    The Hann window: whirl and vibration frequencies are never whole
    multiples of 1/T, and without a window the leakage side lobes of a
    strong line (−13 dB) would bury weaker ones; Hann's side lobes fall to
    −31 dB at the price of a main lobe two bins wide, so a peak still falls
    on the bin nearest its frequency (within one bin, 1/T).

    Args:
        signal: displacement (e.g. ``probe_y``), m, 1-D, finite, ≥ 2 samples.
        dt: sampling interval, s (> 0).

    Returns:
        (frequency, Hz, from 0 to the Nyquist frequency 1/(2 dt) in steps of
        1/T; energy spectral density, m²·s/Hz).
    """
    dt = _positive("dt", dt)
    x = np.asarray(signal, dtype=np.float64)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"signal has shape {x.shape}; esd takes one series of at least 2 samples")
    if not np.all(np.isfinite(x)):
        raise ValueError("signal holds NaN or infinite values")
    import scipy.signal  # here, not at import: it is most of `import drillstring`'s time (1.3 of 2 s)

    f, psd = scipy.signal.periodogram(x, fs=1.0 / dt, window="hann", detrend="constant",
                                      scaling="density", return_onesided=True)
    return f, psd * (x.size * dt)


def dominant_frequency(signal: Any, dt: float, fmin: float = 0.0) -> float:
    """Frequency of the largest peak of the :func:`esd` at or above fmin, Hz.

    A peak is a local maximum of the spectrum (``scipy.signal.find_peaks``),
    so the skirt of a strong line just below fmin is not mistaken for one;
    the 0 Hz bin is never a peak. If the spectrum above fmin has no local
    maximum (it falls or rises monotonically), its largest bin is returned.
    The result is a bin frequency: exact to within one bin, 1/(n dt).

    Args:
        signal: displacement, m, 1-D.
        dt: sampling interval, s.
        fmin: lowest frequency considered, Hz (≥ 0), e.g. to skip a slow
            drift of a buckled string.
    """
    f, e = esd(signal, dt)
    if not isinstance(fmin, numbers.Real) or not math.isfinite(fmin) or fmin < 0:
        raise ValueError(f"fmin = {fmin!r} Hz must be a finite number ≥ 0")
    inside = (f > 0) & (f >= fmin)
    if not inside.any():
        raise ValueError(f"fmin = {fmin:g} Hz is above the Nyquist frequency {f[-1]:g} Hz")
    import scipy.signal

    peaks, _ = scipy.signal.find_peaks(e)
    peaks = peaks[inside[peaks]]
    if peaks.size:
        return float(f[peaks[np.argmax(e[peaks])]])
    candidates = np.flatnonzero(inside)
    return float(f[candidates[np.argmax(e[candidates])]])


# --------------------------------------------------------------------------
# Whirl


def revolution_rate(x: Any, y: Any, dt: float) -> float:
    """Mean revolution rate of an orbit, Hz: the least-squares slope of the
    unwrapped orbit angle θ = atan2(Y, X) over time, divided by 2π.

    Positive = counter-clockwise seen from above (X towards Y) = backward
    whirl for a string turning clockwise, the sign of v_t (Eq. 31). The
    orbit must be sampled finely enough that θ changes by less than π
    between samples (≥ 3 samples per revolution; 1 kHz probes resolve
    whirls up to a few hundred Hz).

    Args:
        x, y: inertial centroid position, m, 1-D, ≥ 2 samples.
        dt: sampling interval, s.
    """
    theta = np.unwrap(np.arctan2(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64)))
    if theta.size < 2:
        raise ValueError("an orbit needs at least 2 samples")
    t = np.arange(theta.size) * dt
    t -= t.mean()
    return float(np.dot(t, theta - theta.mean()) / np.dot(t, t) / (2 * math.pi))


@dataclass(frozen=True)
class WhirlState:
    """The motion of one section over one time window (see :func:`classify_whirl`).

    Attributes:
        mode: one of :data:`MODES`.
        contact_share: fraction of samples in contact (R ≥ contact_r), 0–1.
        revolution_hz: mean revolution rate of the orbit, Hz; > 0
            counter-clockwise seen from above (backward for Ω_z > 0).
        spin_hz: mean spin Ω_z/2π of the section, Hz; > 0 clockwise seen
            from above (the drilling direction).
        slip_ratio: mean slip speed over the contact samples divided by the
            mean surface speed r_o|Ω_z| over them; 0 pure rolling, ≈ 1 a
            section turning in place against the wall; NaN without contact
            or without spin.
        rolling_hz: pure-rolling backward-whirl frequency
            |f_rot| r_o/(r_w − r_o) = |spin_hz| r_o/r_c, Hz.
        sweep_hz: angular range swept by the orbit (max − min of the
            unwrapped angle) over the window duration, rev/s; equal to
            |revolution_hz| for a steady revolution, larger when the
            revolution reverses or wobbles.
        vt_mean: mean v_t over the contact samples, m/s (Eq. 31; NaN
            without contact); a cross-check of the revolution direction.
        backward_share: fraction of the contact samples with v_t > 0.
        subwindows: kind of each sub-window: "no contact", "intermittent",
            "buckled", "backward", "forward" or "reversing".
    """

    mode: str
    contact_share: float
    revolution_hz: float
    spin_hz: float
    slip_ratio: float
    rolling_hz: float
    sweep_hz: float
    vt_mean: float
    backward_share: float
    subwindows: tuple[str, ...]


def _sweep_rate(x: np.ndarray, y: np.ndarray, dt: float) -> float:
    theta = np.unwrap(np.arctan2(y, x))
    return float((theta.max() - theta.min()) / (2 * math.pi * (theta.size - 1) * dt))


def _kind(contact: np.ndarray, x: np.ndarray, y: np.ndarray, dt: float, spin_ref: float,
          min_contact_share: float, sustained_share: float, static_ratio: float) -> tuple[str, float, float]:
    """Kind of a (sub-)window from its contact and orbit alone, with its
    revolution and sweep rates (Hz)."""
    share = float(contact.mean())
    rev = revolution_rate(x, y, dt)
    sweep = _sweep_rate(x, y, dt)
    if share < min_contact_share:
        return "no contact", rev, sweep
    if share < sustained_share:
        return "intermittent", rev, sweep
    threshold = static_ratio * abs(spin_ref)
    if sweep < threshold:
        return "buckled", rev, sweep
    if abs(rev) < threshold:
        return "reversing", rev, sweep
    return ("backward" if rev * math.copysign(1.0, spin_ref) > 0 else "forward"), rev, sweep


def classify_whirl(
    x: Any,
    y: Any,
    vt: Any,
    slip: Any,
    rpm: Any,
    clearance: float,
    dt: float,
    *,
    contact_radius: float,
    contact_r: float = CONTACT_R,
    min_contact_share: float = MIN_CONTACT_SHARE,
    sustained_share: float = 0.8,
    static_ratio: float = 0.05,
    rolling_slip: float = 0.1,
    subwindows: int = 4,
    min_spin_hz: float = 0.05,
) -> WhirlState:
    """Whirl mode of one section over one time window.

    Quantities: contact where R = d/r_c ≥ ``contact_r`` (Eq. 30); the
    revolution rate f_rev from the unwrapped orbit angle
    (:func:`revolution_rate`, > 0 counter-clockwise = backward), the sweep
    rate (angular range swept per second) and the spin f_rot = mean(rpm)/60
    (> 0 clockwise); the slip ratio = mean slip / mean r_o|Ω| over the
    contact samples; the spin reference f_ref = max(|f_rot|, ``min_spin_hz``)
    carrying the sign of f_rot. A whirl revolving against the spin
    (f_rev·f_ref > 0) is backward, with it forward.

    Criteria, in this order (docs/metrics.md gives the reasons):

    1. contact share < ``min_contact_share`` → "no contact".
    2. The window is cut into ``subwindows`` equal parts, each classified by
       the rules 3, 4, 6 and 7 on its own samples as "buckled" or as whirling
       ("backward", "forward"); if at least one is buckled and at least one
       whirls → "buckling–whirl competition".
    3. contact share < ``sustained_share`` (the section leaves the wall
       between impacts) → "irregular".
    4. sweep rate < ``static_ratio``·|f_ref| (sustained contact, the orbit
       hardly revolves) → "helical buckling" (quasi-static buckled contact).
    5. the sub-windows that whirl disagree in direction → "irregular".
    6. |f_rev| < ``static_ratio``·|f_ref| while the sweep is larger (the
       revolution goes back and forth) → "irregular".
    7. revolving with the spin → "forward whirl"; against it, slip ratio
       < ``rolling_slip`` → "backward whirl (rolling)", else (including
       NaN) → "backward whirl (sliding)".

    Pure rolling revolves at rolling_hz = |f_rot| r_o/r_c (r_c = r_w − r_o)
    with zero slip; for any backward whirl the kinematic slip of the contact
    point is r_o|Ω| − r_c ω_rev, so slip ratio < 0.1 also means a revolution
    within 10 % of the rolling frequency.

    Args:
        x, y: inertial centroid position, m, 1-D, same length (≥ 2 samples
            per sub-window), sampled finely enough to follow the orbit.
        vt: revolution speed v_t, m/s (Eq. 31); used for ``vt_mean`` and
            ``backward_share`` only.
        slip: relative contact speed (tangential slip of the point facing the
            wall, Eq. 14), m/s, ≥ 0.
        rpm: spin of the section Ω_z·60/2π, rev/min (> 0 clockwise).
        clearance: radial clearance r_c of the section, m (≤ 0: no contact
            possible, → "no contact").
        dt: sampling interval, s.
        contact_radius: r_o of the section where it touches the wall, m
            (stabilizer blades where there are some).
        contact_r: R at or above which a sample counts as contact.
        min_contact_share: contact share below which the section is free.
        sustained_share: contact share from which contact is sustained.
        static_ratio: revolution (and sweep) rate, as a fraction of the spin
            rate, below which the orbit counts as not revolving.
        rolling_slip: slip ratio below which a backward whirl rolls.
        subwindows: number of sub-windows for rule 2 (≥ 1; 1 disables it).
        min_spin_hz: floor of the spin reference, Hz, so that the
            thresholds do not vanish while the section stalls.

    Returns:
        :class:`WhirlState`.
    """
    x, y, vt, slip, rpm = (np.asarray(a, dtype=np.float64).ravel() for a in (x, y, vt, slip, rpm))
    n = x.size
    if any(a.size != n for a in (y, vt, slip, rpm)):
        raise ValueError(f"x, y, vt, slip and rpm must have the same length; got "
                         f"{[a.size for a in (x, y, vt, slip, rpm)]}")
    dt = _positive("dt", dt)
    if not isinstance(subwindows, numbers.Integral) or isinstance(subwindows, bool) or subwindows < 1:
        raise ValueError(f"subwindows = {subwindows!r} must be a positive integer")
    if n < 2 * subwindows:
        raise ValueError(f"{n} samples are too few for {subwindows} sub-windows of at least 2 samples")
    if not (isinstance(contact_radius, numbers.Real) and contact_radius > 0):
        raise ValueError(f"contact_radius = {contact_radius!r} m must be positive")

    with np.errstate(invalid="ignore"):
        contact = lateral_deviation_ratio(x, y, clearance) >= contact_r
    share = float(contact.mean())
    spin_hz = float(np.mean(rpm) / 60.0)
    spin_ref = math.copysign(max(abs(spin_hz), min_spin_hz), spin_hz)
    omega = np.abs(rpm) * (2 * math.pi / 60.0)
    rolling_hz = abs(spin_hz) * contact_radius / clearance if clearance > 0 else math.nan
    if contact.any():
        surface = contact_radius * float(omega[contact].mean())
        slip_ratio = float(slip[contact].mean()) / surface if surface > 0 else math.nan
        vt_mean = float(vt[contact].mean())
        backward_share = float((vt[contact] > 0).mean())
    else:
        slip_ratio = vt_mean = backward_share = math.nan
    rules = (min_contact_share, sustained_share, static_ratio)
    kind, rev, sweep = _kind(contact, x, y, dt, spin_ref, *rules)
    bounds = np.linspace(0, n, subwindows + 1).astype(int)
    kinds = tuple(_kind(contact[a:b], x[a:b], y[a:b], dt, spin_ref, *rules)[0]
                  for a, b in zip(bounds[:-1], bounds[1:]))
    whirling = {k for k in kinds if k in ("backward", "forward")}

    if kind == "no contact":
        mode = "no contact"
    elif "buckled" in kinds and whirling:
        mode = "buckling–whirl competition"
    elif kind == "intermittent":
        mode = "irregular"
    elif kind == "buckled":
        mode = "helical buckling"
    elif len(whirling) > 1 or kind == "reversing":
        mode = "irregular"
    elif kind == "forward":
        mode = "forward whirl"
    else:
        mode = "backward whirl (rolling)" if slip_ratio < rolling_slip else "backward whirl (sliding)"
    return WhirlState(mode=mode, contact_share=share, revolution_hz=rev, spin_hz=spin_hz,
                      slip_ratio=slip_ratio, rolling_hz=rolling_hz, sweep_hz=sweep, vt_mean=vt_mean,
                      backward_share=backward_share, subwindows=kinds)


def probe_geometry(result: ResultLike, hole_diameter: float | None = None) -> dict[str, np.ndarray]:
    """Contact radius and radial clearance of each probe node, m.

    Without ``hole_diameter``: the node geometry the result file stores
    (``node_clearance``, ``node_contact_radius`` at ``probe_node``), or for
    older files from the stored case (``result.drillstring.grid``) — exact,
    stabilizers included. With ``hole_diameter``
    (m): the clearance from the stored series, r_c = d/R (median over the
    samples with R > 0; NaN if none, e.g. the full-gauge bit), and the
    contact radius hole_diameter/2 − r_c; for results without a stored case.

    Returns:
        ``{"contact_radius": (n_probe,), "clearance": (n_probe,)}``, m.
    """
    ds = _dataset(result)
    if hole_diameter is None and "node_clearance" in ds.variables:  # stored by the run
        nodes = np.asarray(ds["probe_node"].values, dtype=np.int64)
        return {"contact_radius": np.asarray(ds["node_contact_radius"].values, dtype=np.float64)[nodes],
                "clearance": np.asarray(ds["node_clearance"].values, dtype=np.float64)[nodes]}
    if hole_diameter is None:
        if "case_toml" not in ds.attrs:
            raise ValueError("the result stores no case (attrs['case_toml']); pass hole_diameter in m")
        grid = ds.drillstring.grid  # the case's grid, computed once for a file that does not store it
        nodes = np.asarray(ds["probe_node"].values, dtype=np.int64)
        return {"contact_radius": grid.contact_radius[nodes], "clearance": grid.clearance[nodes]}
    hole_radius = 0.5 * _positive("hole_diameter", hole_diameter, "m")
    d = np.hypot(ds["probe_x"].values, ds["probe_y"].values)
    r = np.asarray(ds["probe_R"].values, dtype=np.float64)
    clearance = np.full(r.shape[1], np.nan)
    for k in range(r.shape[1]):
        ok = np.isfinite(r[:, k]) & (r[:, k] > 0)
        if ok.any():
            clearance[k] = float(np.median(d[ok, k] / r[ok, k]))
    return {"contact_radius": hole_radius - clearance, "clearance": clearance}


def whirl_modes(
    result: ResultLike,
    window: float = 1.0,
    settle: float = 0.0,
    hole_diameter: float | None = None,
    **criteria: Any,
) -> xr.Dataset:
    """Whirl mode of every probe in consecutive time windows.

    Windows as in :func:`grms` (settle dropped, whole windows of ``window``
    s, counted from the first probe sample); each window of each probe is
    classified by :func:`classify_whirl` from ``probe_x``, ``probe_y``,
    ``probe_vt``, ``probe_slip`` and ``probe_rpm`` with the probe node's
    clearance and contact radius from :func:`probe_geometry`.

    Args:
        result: a result Dataset (or the path of a result file).
        window: window length, s.
        settle: time dropped at the start, s.
        hole_diameter: m; only for results that store no case (see
            :func:`probe_geometry`).
        **criteria: thresholds of :func:`classify_whirl` (``contact_r``,
            ``sustained_share``, ``static_ratio``, ``rolling_slip``,
            ``subwindows``, ...).

    Returns:
        Dataset on (``window``, ``probe``): ``mode`` (string, one of
        :data:`MODES`), ``contact_share``, ``revolution_hz``, ``spin_hz``,
        ``slip_ratio``, ``rolling_hz``, ``sweep_hz``, ``vt_mean``;
        coordinates ``window_start``, ``window_end`` (s), ``probe`` and
        ``probe_above_bit`` (m), ``clearance`` and ``contact_radius`` (m).
    """
    ds = _dataset(result)
    dt = _probe_dt(ds)
    geometry = probe_geometry(ds, hole_diameter)
    series = {k: np.asarray(ds[f"probe_{k}"].values, dtype=np.float64) for k in ("x", "y", "vt", "slip", "rpm")}
    slices = _window_slices(series["x"].shape[0], dt, window, settle)
    starts, ends = _window_times(ds, slices, dt)
    n_probe = series["x"].shape[1]
    fields = ("contact_share", "revolution_hz", "spin_hz", "slip_ratio", "rolling_hz", "sweep_hz", "vt_mean")
    table = {f: np.full((len(slices), n_probe), np.nan) for f in fields}
    modes = np.empty((len(slices), n_probe), dtype=f"<U{max(len(m) for m in MODES)}")
    for k in range(n_probe):
        clearance = float(geometry["clearance"][k])
        radius = float(geometry["contact_radius"][k])
        for w, s in enumerate(slices):
            if not (clearance > 0 and radius > 0):  # the full-gauge bit: cannot touch the wall
                modes[w, k] = "no contact"
                table["contact_share"][w, k] = 0.0
                table["spin_hz"][w, k] = float(np.mean(series["rpm"][s, k]) / 60.0)
                continue
            state = classify_whirl(series["x"][s, k], series["y"][s, k], series["vt"][s, k],
                                   series["slip"][s, k], series["rpm"][s, k], clearance, dt,
                                   contact_radius=radius, **criteria)
            modes[w, k] = state.mode
            for f in fields:
                table[f][w, k] = getattr(state, f)
    units = {"contact_share": "1", "revolution_hz": "Hz", "spin_hz": "Hz", "slip_ratio": "1",
             "rolling_hz": "Hz", "sweep_hz": "Hz", "vt_mean": "m s-1"}
    data = {"mode": (("window", "probe"), modes, {"long_name": "whirl mode (drillstring.metrics.MODES)"})}
    data.update({f: (("window", "probe"), table[f], {"units": units[f]}) for f in fields})
    return xr.Dataset(
        data,
        coords={
            "window_start": ("window", starts, {"units": "s"}),
            "window_end": ("window", ends, {"units": "s"}),
            "probe": ("probe", np.asarray(ds["probe"].values, dtype=np.float64), {"units": "m"}),
            "probe_above_bit": ("probe", _above_bit(ds), {"units": "m"}),
            "clearance": ("probe", geometry["clearance"], {"units": "m"}),
            "contact_radius": ("probe", geometry["contact_radius"], {"units": "m"}),
        },
        attrs={"window": window, "settle": settle, **{k: v for k, v in criteria.items()}},
    )


def relative_contact_speed(result: ResultLike, probe: float) -> xr.DataArray:
    """Relative contact speed at a probe: the ``probe_slip`` series, m/s.

    The tangential slip speed of the point of the section facing the wall
    (Eq. 14 without its normal part): ≈ 0 in pure rolling, ≈ r_o|Ω| for a
    section turning in place; defined (and ≈ r_o|Ω|) off the wall too, so
    read it together with ``probe_R``.

    Args:
        result: a result Dataset (or the path of a result file).
        probe: requested probe distance above the bit, m (one of the
            result's ``probe`` values).
    """
    ds = _dataset(result)
    distances = [float(d) for d in ds["probe"].values]
    if float(probe) not in distances:
        raise ValueError(f"probe = {probe!r} m is not a probe of the result; the probes are at {distances} m")
    return ds["probe_slip"].sel(probe=float(probe))


def wall_contact_along(result: xr.Dataset, start: float | None = None) -> xr.Dataset:
    """Where the string touches the wall, from the whole-string snapshots.

    Args:
        result: a result Dataset with snapshots (``contact_force`` on
            (``time``, ``s``)); a path is opened and its snapshots read.
        start: first snapshot time used, s; default the second half of the run.

    Returns:
        A Dataset on ``s`` (arc length from the surface, m): ``share`` (fraction
        of the snapshots with a wall force, 0–1), ``mean_force`` (mean contact
        force per length over all those snapshots, N/m) and ``max_force`` (N/m).
    """
    if isinstance(result, (str, os.PathLike)):
        from ..running.results import open_result

        with open_result(result) as opened:
            return wall_contact_along(opened[["contact_force"]].load(), start)
    t = np.asarray(result["time"].values, dtype=np.float64)
    if t.size == 0:
        raise ValueError("the result holds no snapshots (snapshot_rate = 0?)")
    t0 = 0.5 * (t[0] + t[-1]) if start is None else float(start)
    use = t >= t0 - 1e-12
    if not use.any():
        raise ValueError(f"start = {t0:g} s lies after the last snapshot at {t[-1]:g} s")
    force = np.asarray(result["contact_force"].values, dtype=np.float64)[use]
    s = result["s"]
    return xr.Dataset({
        "share": ("s", (force > 0).mean(axis=0), {"units": "1", "long_name": "share of snapshots in contact"}),
        "mean_force": ("s", force.mean(axis=0), {"units": "N m-1", "long_name": "mean contact force per length"}),
        "max_force": ("s", force.max(axis=0), {"units": "N m-1", "long_name": "largest contact force per length"}),
    }, coords={"s": s}, attrs={"start": t0, "snapshots": int(use.sum())})


def contact_intervals(along: xr.Dataset, share: float = 0.5) -> list[tuple[float, float, float]]:
    """Stretches of the string in contact at least ``share`` of the time.

    Args:
        along: :func:`wall_contact_along`'s Dataset.
        share: least share of the snapshots in contact, 0–1.

    Returns:
        (top s, bottom s, mean contact force per length) of each stretch of
        consecutive nodes, m, m, N/m, top to bottom.
    """
    s = np.asarray(along["s"].values, dtype=np.float64)
    on = np.asarray(along["share"].values) >= share
    force = np.asarray(along["mean_force"].values, dtype=np.float64)
    out: list[tuple[float, float, float]] = []
    k = 0
    while k < on.size:
        if not on[k]:
            k += 1
            continue
        j = k
        while j + 1 < on.size and on[j + 1]:
            j += 1
        out.append((float(s[k]), float(s[j]), float(force[k : j + 1].mean())))
        k = j + 1
    return out
