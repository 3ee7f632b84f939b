"""Summaries of a finished (or partly finished) study folder: the index as a
table, the paper's two-table GRMS layout (operating point × stabilizer), an
rpm–WOB regime map of whirl modes, and stabilizer position and size curves.

Everything is read from the folder (``index.csv`` and ``study.json``, written
by :func:`drillstring.studies.run_study`), so a report can be made at any time.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..output.plots import grms_table
from .study import read_index

__all__ = ["grms_matrix", "study_report"]

MAP_COLUMNS = {"start": "start", "mode": "settled class", "grms_max": "GRMS (g)",
               "revolution_frequency_Hz": "f_rev (Hz)", "contact_share": "contact", "stick_slip": "stick–slip",
               "stopped_at_s": "stopped (s)", "stop_reason": "why", "fidelity": "fidelity"}
"""The index columns of a study run as an operating map, with their headers."""


def _meta(folder: Path) -> dict[str, Any]:
    path = folder / "study.json"
    return json.loads(path.read_text()) if path.exists() else {"name": folder.name, "cases": []}


def _label(row: dict[str, Any]) -> str:
    """Stabilizer configuration of an index row, e.g. 'none' or '0.231 m @ 15 m'."""
    od = row.get("stabilizer_od", "")
    if od in ("", None) or (isinstance(od, float) and math.isnan(od)):
        return "none"
    return f"{od:g} m @ {row['stabilizer_distance_from_bit']:g} m"


def _attractor(row: dict[str, Any]) -> str:
    """What a finished case settled in: its whirl mode at the probe nearest
    10 m above the bit (where the paper reads whirl)."""
    if "mode" in row:  # a study run as an operating map: the settled class at the BHA
        return str(row["mode"])
    probes = [k[len("whirl_"):-1] for k in row if k.startswith("whirl_") and k.endswith("m")
              and not k.startswith("whirl_share")]
    if not probes:
        return "?"
    near = min(probes, key=lambda p: abs(float(p) - 10.0))
    return str(row.get(f"whirl_{near}m", "?"))


def grms_matrix(rows: list[dict[str, Any]], value: str = "grms_max") -> dict[float, dict[str, Any]]:
    """The paper's Tables 3 and 4 layout: for each stabilizer OD, a table of
    `value` (GRMS in g) with one row per operating point (rpm, WOB kN) and
    one column per stabilizer position, the stabilizer-free case first as the
    baseline. A study run from several starts (a ``start`` column) gives
    each cell the worst start's value, and ``multiple`` marks the cells whose
    starts settled in more than one whirl mode (more than one attractor).

    Returns:
        OD (m) → {"rows": [(rpm, wob_kN), ...], "columns": ["none", 10.0, ...],
        "values": 2-D array (NaN where a case is missing or failed),
        "multiple": 2-D bool array}.
    """
    points = sorted({(r["rpm"], r["wob_kN"]) for r in rows if "rpm" in r and "wob_kN" in r})
    ods = sorted({r["stabilizer_od"] for r in rows if _label(r) != "none"})
    tables = {}
    for od in ods:
        positions = sorted({r["stabilizer_distance_from_bit"] for r in rows
                            if _label(r) != "none" and r["stabilizer_od"] == od})
        columns: list[Any] = ["none", *positions]
        values = np.full((len(points), len(columns)), np.nan)
        modes: dict[tuple[int, int], set[str]] = {}
        for r in rows:
            if r.get("status") != "complete" or (r["rpm"], r["wob_kN"]) not in points:
                continue
            i = points.index((r["rpm"], r["wob_kN"]))
            if _label(r) == "none":
                j = 0
            elif r["stabilizer_od"] == od:
                j = columns.index(r["stabilizer_distance_from_bit"])
            else:
                continue
            values[i, j] = np.fmax(values[i, j], r[value])  # the worst start
            modes.setdefault((i, j), set()).add(_attractor(r))
        multiple = np.zeros(values.shape, bool)
        for (i, j), found in modes.items():
            multiple[i, j] = len(found) > 1
        tables[od] = {"rows": points, "columns": columns, "values": values, "multiple": multiple}
    return tables


def _markdown_table(header: list[str], body: list[list[Any]]) -> str:
    def cell(v: Any) -> str:
        if isinstance(v, float):
            return "–" if math.isnan(v) else f"{v:.4g}"
        return str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in body]
    return "\n".join(lines)


def _varied(rows: list[dict[str, Any]], key: str) -> bool:
    return len({r.get(key) for r in rows if key in r}) > 1


def study_report(folder: str | os.PathLike[str], out: str | os.PathLike[str] | None = None,
                 case_reports: bool = True) -> Path:
    """Writes ``study-report.md`` and its figures (PNG) for a study folder.

    Args:
        folder: the study folder.
        out: where to write (default: the folder itself).
        case_reports: also write each finished case's own report (the
            figures the paper's studies look at: v_t, a_r, σ_b and R maps,
            orbits, spectra; :func:`drillstring.report.make_report`) under
            ``cases/<case_id>/`` and link them.

    Returns:
        The path of the Markdown report.
    """
    folder = Path(folder)
    out = folder if out is None else Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = read_index(folder)
    if not rows:
        raise ValueError(f"{folder}: no index.csv, or an empty one (run the study first)")
    meta = _meta(folder)
    done = [r for r in rows if r.get("status") == "complete"]
    starts = meta.get("starts") or sorted({str(r["start"]) for r in rows if r.get("start") not in (None, "")})
    lines = [f"# Study {meta.get('name', folder.name)}", "", meta.get("description", ""), "",
             f"{len(done)} of {len(rows)} cases complete"
             + (f"; failed: {', '.join(r['case_id'] for r in rows if r.get('status') == 'failed')}"
                if any(r.get("status") == "failed" for r in rows) else ""), ""]
    on_map = (folder / "map.nc").exists()
    if on_map:
        lines.append("Run as an operating map (docs/maps.md): every start forked from its point's spin-up and "
                     "stopped once its motion had settled; GRMS is the largest windowed GRMS over the BHA probes "
                     "in the settled interval, the class that of the probe of largest GRMS.")
    elif done:
        s = done[0]
        lines.append(f"GRMS over {s.get('grms_window_s', float('nan')):.3g} s windows after "
                     f"{s.get('grms_settle_s', float('nan')):.3g} s of settling (largest window).")
    lines.append("")
    probes = sorted({k[len("grms_"):-1] for r in done for k in r if k.startswith("grms_") and k.endswith("m")
                     and k not in ("grms_max",)}, key=lambda t: float(t))
    values = MAP_COLUMNS if on_map else ()
    changed = [k for k in rows[0] if k not in ("case_id", "status", "error") and _varied(rows, k)
               and k not in values and not any(k.startswith(p) for p in (
                   "grms", "whirl", "contact", "max_", "hook", "surface", "bit_", "wall", "simulated", "steps"))]
    if on_map:
        header = ["case", *changed, "status", *values.values()]
        body = [[r["case_id"], *[r.get(k, "") for k in changed], r.get("status", ""),
                 *[r.get(k, "") for k in values]] for r in rows]
    else:
        header = ["case", *changed, "status", "GRMS max (g)", *[f"whirl {p} m" for p in probes],
                  "max σ_b (MPa)", "torque (kN·m)", "hook load (kN)", "wall (s)"]
        body = [[r["case_id"], *[r.get(k, "") for k in changed], r.get("status", ""),
                 r.get("grms_max", float("nan")),
                 *[f"{r.get(f'whirl_{p}m', '')} ({r.get(f'whirl_share_{p}m', float('nan')):.0%})"
                   if r.get("status") == "complete" else "" for p in probes],
                 r.get("max_sigma_b_MPa", float("nan")), r.get("surface_torque_kNm", float("nan")),
                 r.get("hook_load_kN", float("nan")), r.get("wall_time", float("nan"))] for r in rows]
    lines += ["## Cases", "", _markdown_table(header, body), ""]
    if on_map:
        import xarray as xr

        from ..output.plots import operating_map

        with xr.open_dataset(folder / "map.nc", engine="h5netcdf") as m:
            operating_map(m.load(), path=out / "operating_map.png")
        lines += ["## Operating map", "", "The worst start of every point (colour: its GRMS; marker: its class; "
                  "a ring where the starts disagree; the safe window outlined), one panel per case change "
                  "(stabilizer).", "", "![operating map](operating_map.png)", ""]

    if any(_label(r) != "none" for r in rows) and "rpm" in rows[0] and "wob_kN" in rows[0]:
        lines += ["## GRMS by operating point and stabilizer", ""]
        for od, table in grms_matrix(rows).items():
            head = ["rpm / WOB kN", *[c if c == "none" else f"{c:g} m" for c in table["columns"]]]
            body = [[f"{p[0]:g} / {p[1]:g}", *[f"{v:.4g}*" if m else v for v, m in zip(vals, marks)]]
                    for p, vals, marks in zip(table["rows"], table["values"], table["multiple"])]
            note = (" Each cell is the worst of the starts; * marks points whose starts settled in more than one "
                    "whirl mode." if starts else "")
            lines += [f"Stabilizer OD {od:g} m (GRMS, g; 'none' is the stabilizer-free baseline).{note}", "",
                      _markdown_table(head, body), ""]
            name = f"grms_matrix_{od * 1e3:.0f}mm.png"
            grms_table(table["values"], rows=[f"{r:g} rpm / {w:g} kN" for r, w in table["rows"]],
                       columns=[c if c == "none" else f"{c:g} m" for c in table["columns"]],
                       row_label="operating point", column_label="stabilizer centre above the bit",
                       title=f"GRMS (g), stabilizer OD {od:g} m" + (" (worst start; * more than one attractor)"
                                                                      if starts else ""),
                       marks=table["multiple"], path=out / name)
            lines += [f"![GRMS matrix]({name})", ""]
    if _varied(rows, "rpm") and _varied(rows, "wob_kN"):
        # The paper reads whirl 10 m above the bit: use the probe nearest that.
        near_10 = min(probes, key=lambda p: abs(float(p) - 10.0)) if probes else None
        _regime_map(done, "mode" if on_map else near_10, bool(starts)).savefig(out / "regime_map.png", dpi=110)
        lines += ["## Regime map", "", "![rpm–WOB regime map](regime_map.png)", ""]
    for key, label, unit in (("stabilizers[0].distance_from_bit", "stabilizer centre above the bit", "m"),
                             ("stabilizers[0].od", "stabilizer OD", "m")):
        if _varied(rows, key):
            _curve(done, key, f"{label} ({unit})").savefig(out / f"{key.split('.')[-1]}_curve.png", dpi=110)
            lines += [f"## GRMS vs {label}", "", f"![curve]({key.split('.')[-1]}_curve.png)", ""]
    if case_reports and done:
        from ..output.report import make_report

        lines += ["## Case reports", ""]
        for r in done:
            page = make_report(folder / (r.get("result_file") or f"{r['case_id']}.nc"),
                               out / "cases" / str(r["case_id"]),
                               title=f"{meta.get('name', folder.name)}: {r['case_id']}")
            lines.append(f"- [{r['case_id']}]({page.relative_to(out).as_posix()})")
        lines.append("")
    report = out / "study-report.md"
    report.write_text("\n".join(lines), encoding="utf-8")
    return report


def _worst_per_point(rows: list[dict[str, Any]], key: str | None) -> list[tuple[dict[str, Any], bool]]:
    """Per operating point (and stabilizer) the row of the start with the
    largest GRMS, and whether its starts settled in more than one mode."""
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["rpm"], r["wob_kN"], _label(r)), []).append(r)
    out = []
    for group in groups.values():
        worst = max(group, key=lambda r: r.get("grms_max", -math.inf))
        out.append((worst, len({str(r.get(key, "?")) for r in group}) > 1))
    return out


def _regime_map(rows: list[dict[str, Any]], probe: str | None, starts: bool = False):
    """Dominant whirl mode per operating point, at the probe ``probe`` m above
    the bit (``"mode"``: the rows' own settled class at the BHA)."""
    fig = Figure(figsize=(6, 4.5))
    ax = fig.add_subplot()
    key = "mode" if probe == "mode" else (f"whirl_{probe}m" if probe else None)
    points = _worst_per_point(rows, key)
    modes = sorted({str(r.get(key, "?")) for r, _ in points}) if key else ["?"]
    from matplotlib import colormaps

    colours = colormaps["tab10"]
    for m, mode in enumerate(modes):
        pts = [(r["rpm"], r["wob_kN"]) for r, _ in points if str(r.get(key, "?")) == mode]
        ax.scatter(*zip(*pts), s=120, color=colours(m % 10), label=mode, edgecolor="k")
    several = [(r["rpm"], r["wob_kN"]) for r, many in points if many]
    if several:
        ax.scatter(*zip(*several), s=320, facecolor="none", edgecolor="k", linewidth=1.5,
                   label="more than one attractor")
    ax.set_xlabel("rotary speed (rpm)")
    ax.set_ylabel("WOB (kN)")
    where = " at the BHA" if probe == "mode" else (f" {probe} m above the bit" if probe else "")
    ax.set_title(f"{'worst start: ' if starts else ''}dominant whirl mode{where}")
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def _curve(rows: list[dict[str, Any]], key: str, xlabel: str):
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot()
    pts = sorted((r[key], r["grms_max"]) for r in rows if key in r)
    if pts:
        ax.plot(*zip(*pts), "o-")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("largest GRMS (g)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
