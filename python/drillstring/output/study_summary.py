"""Summary metrics of one case of a study, read from its result file: the
command line's summary (:func:`drillstring.summary.summarize`) plus GRMS."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..running.results import open_result
from .summary import run_windows, summarize


def summarize_case(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Index-table metrics of a finished case, SI except where the key says:
    simulated and wall time (s), steps, hook load (kN) and surface torque
    (kN·m) means over the second half, bit speed (rpm), largest σ_b (MPa) and
    where (m above the bit), GRMS (g) per probe and the largest with the
    settling time and window used (:func:`drillstring.summary.run_windows`),
    and at each probe the dominant whirl mode with its share of the windows
    and the share of time in contact."""
    from ..analysis import metrics

    with open_result(path) as r:
        s = summarize(r)
        settle, window, _ = run_windows(r)
        dt = float(np.median(np.diff(r.time_probe.values)))
        out: dict[str, Any] = {
            "simulated_time": float(r.attrs["simulated_time"]),
            "wall_time": float(r.attrs["wall_time"]),
            "steps": int(r.attrs["solver_accepted"]),
            "hook_load_kN": s["hook_load_kN"],
            "surface_torque_kNm": s["surface_torque_kNm"],
            "bit_rpm": s["bit_rpm"],
        }
        if "max_sigma_b_MPa" in s:
            out["max_sigma_b_MPa"] = s["max_sigma_b_MPa"]
            out["max_sigma_b_above_bit_m"] = s["max_sigma_b_MPa_above_bit_m"]
        out["grms_settle_s"], out["grms_window_s"] = settle, window
        grms = []
        for p, (d, probe) in enumerate(s["probes"].items()):
            g = metrics.max_grms(r.probe_ar.values[:, p], dt, window=window, settle=settle)
            out[f"grms_{d:g}m"] = float(g)
            grms.append(g)
            out[f"whirl_{d:g}m"] = probe["whirl"]
            out[f"whirl_share_{d:g}m"] = probe["whirl_share"]
            out[f"contact_share_{d:g}m"] = probe["contact_share"]
        out["grms_max"] = float(max(grms)) if grms else float("nan")
    return out
