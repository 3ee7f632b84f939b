"""A few key numbers of a finished run, for the command line.

The fuller analysis (GRMS, spectra, whirl classification) is
``drillstring.metrics`` territory; this module only reads a result Dataset.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..analysis.metrics import CONTACT_R, MIN_CONTACT_SHARE, grms_windows, stick_slip_severity
from ..text import in_g, seconds


def whirl_direction(vt: np.ndarray, r: np.ndarray) -> str:
    """Whirl direction of one probe over a time window, from v_t and R alone
    (no geometry needed).

    Args:
        vt: revolution speed v_t, m/s (Eq. 31; > 0 backward whirl).
        r: lateral deviation ratio R, dimensionless.

    Returns:
        ``"no contact"`` when R ≥ 0.98 less than 5 % of the time, else
        ``"backward"`` or ``"forward"`` from the sign of the mean v_t while in
        contact (model.md §1: v_t > 0 is backward whirl).
    """
    touching = r >= CONTACT_R
    if touching.mean() < MIN_CONTACT_SHARE:
        return "no contact"
    return "backward" if vt[touching].mean() > 0 else "forward"


def run_windows(result: xr.Dataset) -> tuple[float, float, float]:
    """Settling time, GRMS window and whirl window of a run, s: the GRMS
    rule of :func:`drillstring.metrics.grms_windows` (the paper's 60 s and
    10 s from 70 s of run on; else half the run and a sixth of the rest), the
    GRMS window at least one sample, and the whirl window at least 40 samples
    (the classifier looks at sub-windows) but no longer than the rest."""
    t = result.time_probe.values
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    settle, window, _ = grms_windows(duration)
    window = max(window, dt)
    return settle, window, min(max(window, 40 * dt), duration - settle)


def dominant_whirl(result: xr.Dataset, settle: float, window: float) -> list[tuple[str, float]] | None:
    """Per probe, the most frequent whirl mode over consecutive windows after
    `settle` s (:func:`drillstring.metrics.whirl_modes`) and its share of the
    windows; None when the run is too short for that or stores no case."""
    from ..analysis import metrics

    dt = float(np.median(np.diff(result.time_probe.values)))
    if window < 8 * dt:
        return None
    try:
        modes = metrics.whirl_modes(result, window=window, settle=settle)["mode"].values
    except (ValueError, KeyError):
        return None
    out = []
    for k in range(modes.shape[1]):
        names, counts = np.unique(modes[:, k], return_counts=True)
        j = int(np.argmax(counts))
        out.append((str(names[j]), float(counts[j] / counts.sum())))
    return out


def summarize(result: xr.Dataset) -> dict[str, Any]:
    """Key numbers of a run, over its second half (after start-up).

    Returns a dict with ``hook_load_kN``, ``surface_torque_kNm`` (time means),
    ``bit_rpm`` (mean), ``stick_slip`` and ``stuck_share`` (the bit speed's
    :func:`drillstring.metrics.stick_slip_severity`), for a cutting bit
    ``wob_kN`` (the mean WOB on the bit), ``off_bottom_share`` and
    ``rop_m_per_h`` (the mean of d·Ω/(2π), m/h), per probe ``whirl`` and ``whirl_share`` (the
    dominant mode of the whirl classifier over the windows of
    :func:`run_windows` and its share; from v_t and R alone,
    :func:`whirl_direction`, when the run is too short), ``contact_share``,
    ``max_R``, ``max_ar`` (m/s²) and ``max_sigma_b_MPa``, and the largest
    snapshot a_r and σ_b along the string with their distance above the bit (m);
    ``probe_rate_hz`` and ``snapshot_rate_hz``, the samplings they come from
    (the snapshots, far sparser, can miss a peak a probe sees).
    """
    t = result.time_probe.values
    late = t >= t[0] + 0.5 * (t[-1] - t[0])
    out: dict[str, Any] = {
        "duration_s": float(t[-1] - t[0]),
        "hook_load_kN": float(result.hook_load.values[late].mean() / 1e3),
        "surface_torque_kNm": float(result.surface_torque.values[late].mean() / 1e3),
        "bit_rpm": float(result.bit_rpm.values[late].mean()) + 0.0,
        "probes": {},
        "probe_rate_hz": _rate(t),
        "snapshot_rate_hz": _rate(result.time.values) if "time" in result.coords else float("nan"),
    }
    if late.sum() >= 2:
        bit = stick_slip_severity(result.bit_rpm.values[late], float(t[1] - t[0]))
        out["stick_slip"], out["stuck_share"] = bit.severity, bit.stuck_share
    if "wob" in result and "depth_of_cut" in result and np.any(result.depth_of_cut.values[late] > 0):
        # A cutting bit: what it carried and how fast it drilled.
        wob = result.wob.values[late]
        out["wob_kN"] = float(wob.mean() / 1e3)
        out["off_bottom_share"] = float(np.mean(wob <= 0.0))
        out["rop_m_per_h"] = float(np.mean(result.depth_of_cut.values[late] * result.bit_rpm.values[late]) * 60.0)
    settle, _, whirl_window = run_windows(result)
    classified = dominant_whirl(result, settle, whirl_window)
    for k, d in enumerate(result.probe.values):
        vt = result.probe_vt.values[late, k]
        r = result.probe_R.values[late, k]
        whirl, share = classified[k] if classified else (whirl_direction(vt, r), float("nan"))
        finite = r[np.isfinite(r)]
        out["probes"][float(d)] = {
            "whirl": whirl,
            "whirl_share": share,
            "contact_share": float(np.mean(finite >= CONTACT_R)) if finite.size else 0.0,
            "max_R": float(finite.max()) if finite.size else float("nan"),
            "max_ar": float(result.probe_ar.values[late, k].max()),
            "max_sigma_b_MPa": float(result.probe_sigma_b.values[late, k].max() / 1e6),
        }
    above_bit = float(result.s.values[-1]) - result.s.values
    for name, scale, key in (("ar", 1.0, "max_ar"), ("sigma_b", 1e-6, "max_sigma_b_MPa")):
        values = result[name].values
        if values.size:
            _, j = np.unravel_index(np.nanargmax(values), values.shape)
            out[key] = float(values.flat[np.nanargmax(values)] * scale)
            out[key + "_above_bit_m"] = float(above_bit[j])
    return out


def _rate(t: np.ndarray) -> float:
    """Sampling rate of a time coordinate, Hz (NaN with fewer than two samples)."""
    return float(1.0 / np.median(np.diff(t))) if t.size > 1 else float("nan")


def _hz(rate: float) -> str:
    return f"{rate:.0f} Hz" if rate == rate else "no"


def format_summary(summary: dict[str, Any], torsional_travel_time: float | None = None) -> str:
    """Human-readable text of :func:`summarize`'s dict.

    Args:
        summary: from :func:`summarize`.
        torsional_travel_time: L/√(G/ρ), s; when the run is shorter, a note
            says the rotation has not reached the bit yet.
    """
    lines = [
        f"second half of a {seconds(summary['duration_s'])} run:",
        f"  hook load       {summary['hook_load_kN']:10.1f} kN",
        f"  surface torque  {summary['surface_torque_kNm']:10.3f} kN·m",
        f"  bit speed       {summary['bit_rpm']:10.1f} rpm",
    ]
    if "stick_slip" in summary:
        lines.append(f"  stick–slip      {summary['stick_slip']:10.2f}      (max − min)/(2·mean) of the bit speed; "
                     f"bit stuck {summary['stuck_share']:.0%} of the time")
    if "wob_kN" in summary:
        lines.append(f"  WOB on the bit  {summary['wob_kN']:10.1f} kN   off bottom {summary['off_bottom_share']:.0%} "
                     f"of the time; rate of penetration {summary['rop_m_per_h']:.1f} m/h")
    # Each figure says the sampling it comes from: a probe's peaks (1 kHz)
    # and the snapshots' (20 Hz) differ, and accelerations are in g as GRMS is.
    probe_rate = _hz(summary.get("probe_rate_hz", float("nan")))
    for d, p in summary["probes"].items():
        lines.append(
            f"  probe {d:g} m above bit ({probe_rate} samples): {p['whirl']}"
            + (f" ({p['whirl_share']:.0%} of windows)" if p["whirl_share"] == p["whirl_share"] else "")
            + f", max R {p['max_R']:.3f}, "
            f"max a_r {in_g(p['max_ar'])}, max σ_b {p['max_sigma_b_MPa']:.3g} MPa"
        )
    if "max_ar" in summary:
        snaps = _hz(summary.get("snapshot_rate_hz", float("nan")))
        lines.append(f"  largest a_r along the string ({snaps} snapshots)  {in_g(summary['max_ar'])} "
                     f"at {summary['max_ar_above_bit_m']:.1f} m above the bit")
        lines.append(f"  largest σ_b along the string ({snaps} snapshots)  {summary['max_sigma_b_MPa']:.3g} MPa "
                     f"at {summary['max_sigma_b_MPa_above_bit_m']:.1f} m above the bit")
    if torsional_travel_time is not None and summary["duration_s"] < torsional_travel_time:
        lines.append(
            f"  note: the torsional wave needs {torsional_travel_time:.2g} s to reach the bit, "
            f"longer than this run; use --duration 60 or more to see the BHA whirl"
        )
    return "\n".join(lines)
