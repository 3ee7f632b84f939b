"""Figures of a result: space–time maps, probe series, orbits, spectra, the
3-D centre line and GRMS tables.

Every function takes a result (an :class:`xarray.Dataset` from
:func:`drillstring.open_result` or :func:`drillstring.simulate`, or the path of
a result file), returns a :class:`matplotlib.figure.Figure` and, given
``path``, also saves it (the format follows the extension: ``.png``, ``.pdf``
or ``.svg``).

The figures are built on :class:`matplotlib.figure.Figure` directly, not
through ``pyplot``: nothing needs a display, nothing is kept in pyplot's list
of open figures, and the current backend is left alone. In Jupyter a returned
figure shows as an image; elsewhere save it with ``path`` or ``fig.savefig``.

Signs and units follow docs/model.md: Z up, the string turns clockwise seen
from above (Ω_z > 0), v_t > 0 is backward whirl. Axes say their units; lengths
along the string are in m, lateral displacements in mm, σ_b in MPa.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import xarray as xr
from matplotlib import patheffects
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ..input.case import Case
from ..running.carried import GridFacts, grid_facts_of_case

__all__ = [
    "trajectory",
    "contact_along_path",
    "vt_map",
    "ar_map",
    "sigma_b_map",
    "r_map",
    "probe_series",
    "orbit",
    "esd_plot",
    "centerline_3d",
    "campbell",
    "regenerative_lobes",
    "stability_map",
    "probe_orbits",
    "grms_table",
    "neutral_point",
    "theoretical_frequencies",
    "is_peak",
    "result_case",
]

SAVE_FORMATS = (".png", ".pdf", ".svg")
DPI = 150

# Probe and surface series: (scale from SI, axis label with unit).
SERIES_UNITS: dict[str, tuple[float, str]] = {
    "probe_x": (1e3, "X (mm)"),
    "probe_y": (1e3, "Y (mm)"),
    "probe_vt": (1.0, "v_t (m/s)"),
    "probe_ar": (1.0, "a_r (m/s²)"),
    "probe_ar_sensor": (1.0, "a_r, sensor (m/s²)"),
    "probe_sigma_b": (1e-6, "σ_b (MPa)"),
    "probe_R": (1.0, "R = d/r_c (–)"),
    "probe_slip": (1.0, "slip speed (m/s)"),
    "probe_rpm": (1.0, "spin Ω_z (rpm)"),
    "probe_axial_force": (1e-3, "axial force F_z (kN)"),
    "probe_torque": (1e-3, "torque (kN·m)"),
    "surface_torque": (1e-3, "surface torque (kN·m)"),
    "hook_load": (1e-3, "hook load (kN)"),
    "bit_rpm": (1.0, "bit speed (rpm)"),
    "wob": (1e-3, "WOB on the bit (kN)"),
    "depth_of_cut": (1e3, "depth of cut (mm/rev)"),
}
# SI unit of each series as the result stores it.
SI_UNITS: dict[str, str] = {
    "probe_x": "m", "probe_y": "m", "probe_vt": "m/s", "probe_ar": "m/s²", "probe_ar_sensor": "m/s²",
    "probe_sigma_b": "Pa", "probe_R": "", "probe_slip": "m/s", "probe_rpm": "rpm", "probe_axial_force": "N",
    "probe_torque": "N·m", "surface_torque": "N·m", "hook_load": "N", "bit_rpm": "rpm", "wob": "N",
    "depth_of_cut": "m",
}
DEFAULT_SERIES = ("probe_x", "probe_y", "probe_R", "probe_slip")


# --------------------------------------------------------------------------
# Helpers: result, case, saving


@contextlib.contextmanager
def _dataset(result: xr.Dataset | str | os.PathLike[str]) -> Iterator[xr.Dataset]:
    """The result as a Dataset; a path is opened here and closed afterwards."""
    if isinstance(result, xr.Dataset):
        yield result
        return
    from ..running.results import open_result

    path = Path(result)
    if not path.is_file():
        raise ValueError(f"result = {os.fspath(result)!r}: no such result file")
    ds = open_result(path)
    try:
        yield ds
    finally:
        ds.close()


def result_case(result: xr.Dataset) -> Case:
    """The :class:`~drillstring.case.Case` a result was computed from
    (``result.drillstring.case``)."""
    return result.drillstring.case


def _grid_of(case_or_result: Case | xr.Dataset) -> GridFacts:
    """The grid facts of a result (as it carries them) or of a case."""
    if isinstance(case_or_result, Case):
        return grid_facts_of_case(case_or_result)
    return case_or_result.drillstring.grid


def neutral_point(case_or_result: Case | xr.Dataset) -> float | None:
    """Arc length from the surface, m, where the static axial force changes
    sign (tension above, compression below), or None when the string is in
    tension everywhere (or in compression everywhere).

    F_z is the force on the element centres at the initial (static) state,
    positive in tension; the crossing nearest the bit is interpolated
    linearly between element centres.
    """
    g = _grid_of(case_or_result)
    s, fz = g.s_elements, g.static_axial_force
    crossings = np.nonzero((fz[:-1] >= 0) & (fz[1:] < 0))[0]
    if crossings.size == 0:
        return None
    j = int(crossings[-1])
    f0, f1 = fz[j], fz[j + 1]
    return float(s[j] + (s[j + 1] - s[j]) * f0 / (f0 - f1))


def _clearance(result: xr.Dataset) -> np.ndarray:
    """Radial clearance r_c of every node, m."""
    return result.drillstring.grid.clearance


def _finish(fig: Figure, path: str | os.PathLike[str] | None, tight: bool = False) -> Figure:
    """Saves the figure when given a path (format by extension) and returns it."""
    if path is not None:
        suffix = Path(path).suffix.lower()
        if suffix not in SAVE_FORMATS:
            raise ValueError(f"path = {os.fspath(path)!r} must end in one of {', '.join(SAVE_FORMATS)}")
        fig.savefig(path, dpi=DPI, **({"bbox_inches": "tight", "pad_inches": 0.2} if tight else {}))
    return fig


def _figure(figsize: tuple[float, float]) -> Figure:
    return Figure(figsize=figsize, layout="constrained")


def _probe_index(ds: xr.Dataset, probe: float) -> int:
    """Index of the recorded probe at ``probe`` m above the bit."""
    distances = np.asarray(ds["probe"].values, dtype=float)
    if not isinstance(probe, (int, float, np.integer, np.floating)) or isinstance(probe, bool):
        raise ValueError(f"probe = {probe!r} must be a distance above the bit in m")
    hits = np.nonzero(np.isclose(distances, float(probe), rtol=1e-9, atol=1e-9))[0]
    if hits.size == 0:
        listed = ", ".join(f"{d:g}" for d in distances)
        raise ValueError(f"probe = {probe!r} m: the result has probes at {listed} m above the bit")
    return int(hits[0])


def _sample_interval(t: np.ndarray) -> float:
    if t.size < 2:
        raise ValueError("the result holds fewer than two probe samples")
    return float(np.median(np.diff(t)))


def _start_time(ds: xr.Dataset, t: np.ndarray) -> float:
    """Default start of an analysis: the end of the start-up ramp, but no later
    than the middle of the record."""
    ramp = result_case(ds).numerics.t_ramp
    return float(t[0] + min(ramp, 0.5 * (t[-1] - t[0])))


def _section_at(case: Case, above_bit: float) -> Any:
    """The section holding the point ``above_bit`` m above the bit."""
    top = 0.0
    for section in reversed(case.sections):
        top += section.length
        if above_bit <= top + 1e-9:
            return section
    return case.sections[0]


def _hole_at(case: Case, above_bit: float) -> float:
    """Hole diameter (m) at ``above_bit`` m above the bit (``well.hole``)."""
    return float(case.well.hole_diameter_at(case.length - above_bit, case.hole_diameter))


def _section_hole(case: Case, section: Any) -> float:
    """The tightest hole diameter (m) that ``section`` runs through."""
    return case.section_hole_diameter(next(k for k, s in enumerate(case.sections) if s is section))


def theoretical_frequencies(case: Case, probe: float | None = None) -> list[tuple[str, float]]:
    """Reference frequencies of a case, Hz, as (label, value) pairs.

    The rotary frequency f_rot = rpm/60, and the pure-rolling backward-whirl
    frequency f_rot r_o/(r_w − r_o) (:func:`drillstring.formulas.backward_whirl_frequency`)
    of the section at ``probe`` m above the bit (if given), of every section
    named "collar", and of every stabilizer; sections that leave less than
    ``contact.min_clearance`` (the full-gauge bit) have none.
    """
    from ..formulas import backward_whirl_frequency

    out = [("f_rot", case.rpm / 60.0)]
    if case.rpm <= 0:
        return out
    sections = [s for s in case.sections if "collar" in s.name.lower()]
    if probe is not None:
        here = _section_at(case, probe)
        if here not in sections:
            sections.insert(0, here)
    for section in sections:
        local = _section_hole(case, section)
        if (local - section.od) / 2 > case.contact.min_clearance:
            out.append((f"f_bw {section.name}", backward_whirl_frequency(case.rpm, section.od, local)))
    for k, st in enumerate(case.stabilizers):
        label = f"f_bw stabilizer {k + 1} ({st.od * 1e3:.0f} mm)" if len(case.stabilizers) > 1 \
            else f"f_bw stabilizer ({st.od * 1e3:.0f} mm)"
        out.append((label, backward_whirl_frequency(case.rpm, st.od, _hole_at(case, st.distance_from_bit))))
    return out


# --------------------------------------------------------------------------
# Space–time maps


_HALO = [patheffects.Stroke(linewidth=2.5, foreground="white", alpha=0.8), patheffects.Normal()]
_HALO_THIN = [patheffects.Stroke(linewidth=1.6, foreground="white", alpha=0.6), patheffects.Normal()]


def _string_marks(ax: Any, ds: xr.Dataset, y_of_s: Any, y_range: tuple[float, float], *,
                  neutral: bool) -> None:
    """Section boundaries (thin grey), stabilizers (grey band) and the static
    neutral point (dashed black, labelled) on a map whose y is y_of_s(s)."""
    case = result_case(ds)
    lo, hi = min(y_range), max(y_range)
    length = case.length
    top = 0.0
    for section in case.sections[:-1]:
        top += section.length
        y = y_of_s(top)
        if lo < y < hi:
            ax.axhline(y, color="0.5", lw=0.7, ls=":", path_effects=_HALO_THIN)
    for st in case.stabilizers:
        y0, y1 = sorted((y_of_s(length - st.distance_from_bit - st.length / 2),
                         y_of_s(length - st.distance_from_bit + st.length / 2)))
        if y1 > lo and y0 < hi:
            ax.axhspan(y0, y1, color="0.5", alpha=0.3, lw=0)
    if neutral:
        s_np = neutral_point(ds)
        if s_np is not None and lo <= y_of_s(s_np) <= hi:
            y = y_of_s(s_np)
            ax.axhline(y, color="k", lw=1.0, ls="--", path_effects=_HALO)
            ax.annotate(f"neutral point, {length - s_np:.1f} m above bit", (1.0, y),
                        xycoords=("axes fraction", "data"), xytext=(-4, 3), textcoords="offset points",
                        ha="right", va="bottom", fontsize=8,
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.7))


def _space_time_map(result: Any, variable: str, *, scale: float, label: str, cmap: str,
                    lower: float | None, y: str, norm_of: Any, title: str,
                    neutral: bool, figsize: tuple[float, float], path: Any) -> Figure:
    if y not in ("depth", "above_bit"):
        raise ValueError(f"y = {y!r} must be 'depth' (m from the surface) or 'above_bit'")
    if lower is not None and not (isinstance(lower, (int, float)) and lower > 0):
        raise ValueError(f"lower = {lower!r} m must be a positive length")
    with _dataset(result) as ds:
        t = np.asarray(ds["time"].values, dtype=float)
        if t.size < 2:
            raise ValueError(f"{variable} map: the result holds {t.size} snapshot(s), at least 2 are needed")
        s = np.asarray(ds["s"].values, dtype=float)
        length = float(s[-1])
        keep = np.ones(s.size, bool) if lower is None else s >= length - lower
        values = np.asarray(ds[variable].values[:, keep], dtype=float) * scale
        s_kept = s[keep]
        if y == "depth":
            def y_of_s(v: float) -> float:
                return v
            yv, ylabel = s_kept, "depth s from the surface (m)"
        else:
            def y_of_s(v: float) -> float:
                return length - v
            yv, ylabel = length - s_kept, "distance above the bit (m)"
        fig = _figure(figsize)
        ax = fig.add_subplot()
        mesh = ax.pcolormesh(t, yv, values.T, shading="nearest", cmap=cmap, norm=norm_of(values),
                             rasterized=True)
        if y == "depth":
            ax.set_ylim(yv.max(), yv.min())  # surface at the top
        else:
            ax.set_ylim(yv.min(), yv.max())
        finite = values[np.isfinite(values)]
        extend = "neither"
        if finite.size:
            below = finite.min() < mesh.norm.vmin
            above = finite.max() > mesh.norm.vmax
            extend = {(True, True): "both", (True, False): "min", (False, True): "max"}.get((below, above),
                                                                                            "neither")
        bar = fig.colorbar(mesh, ax=ax, extend=extend)
        bar.set_label(label)
        _string_marks(ax, ds, y_of_s, (float(yv.min()), float(yv.max())), neutral=neutral)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(ylabel)
        ax.set_title(title + _op_suffix(ds))
    return _finish(fig, path)


def _op_suffix(ds: xr.Dataset) -> str:
    rpm, wob = ds.attrs.get("rpm"), ds.attrs.get("wob_kN")
    if rpm is None or wob is None:
        return ""
    return f" — {float(rpm):g} rpm, {float(wob):g} kN"


def _finite_max(values: np.ndarray, fallback: float) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size and finite.max() > 0 else fallback


def vt_map(result: Any, *, y: str = "depth", lower: float | None = None, vlim: float | None = None,
           percentile: float = 99.5, cmap: str = "RdBu_r", neutral: bool = True,
           figsize: tuple[float, float] = (8.0, 5.0), path: str | os.PathLike[str] | None = None) -> Figure:
    """Space–time map of the revolution speed v_t along the string.

    Time on x, the string on y (``y="depth"``: m from the surface, surface at
    the top; ``"above_bit"``: m above the bit). The colour scale is diverging
    and symmetric about zero (red = backward whirl, v_t > 0; blue = forward),
    limits ±``vlim`` m/s, by default the ``percentile``-th percentile of |v_t|
    (values beyond are clipped and the colour bar extends). The static
    neutral point is a dashed line, section changes dotted lines,
    stabilizers grey bands.

    Args:
        result: Dataset or result file path.
        lower: show only the lower ``lower`` m of the string (None: all of it).
        path: save the figure here (.png, .pdf, .svg).
    """
    def norm_of(values: np.ndarray) -> Normalize:
        limit = vlim
        if limit is None:
            finite = np.abs(values[np.isfinite(values)])
            limit = float(np.percentile(finite, percentile)) if finite.size else 0.0
        if not limit > 0:
            limit = 1e-12
        return TwoSlopeNorm(vcenter=0.0, vmin=-limit, vmax=limit)

    return _space_time_map(result, "vt", scale=1.0, label="v_t (m/s), > 0 backward whirl", cmap=cmap,
                           lower=lower, y=y, norm_of=norm_of, title="revolution speed v_t",
                           neutral=neutral, figsize=figsize, path=path)


def ar_map(result: Any, lower: float | None = 1000.0, *, y: str = "above_bit", sensor: bool = False,
           vmax: float | None = None, cmap: str = "magma", neutral: bool = True,
           figsize: tuple[float, float] = (8.0, 5.0), path: str | os.PathLike[str] | None = None) -> Figure:
    """Space–time map of the lateral acceleration a_r (Eq. 33) of the lower
    ``lower`` m of the string (None: all of it), in m/s²; y is the distance
    above the bit by default. ``sensor=True`` maps the collar-fixed sensor's
    reading ``ar_sensor`` instead. Colour scale 0 … ``vmax`` (default: the
    largest value shown)."""
    variable = "ar_sensor" if sensor else "ar"
    label = "a_r, collar-fixed sensor (m/s²)" if sensor else "a_r (m/s²)"

    def norm_of(values: np.ndarray) -> Normalize:
        return Normalize(0.0, vmax if vmax is not None else _finite_max(values, 1.0))

    where = "whole string" if lower is None else f"lower {lower:g} m"
    return _space_time_map(result, variable, scale=1.0, label=label, cmap=cmap, lower=lower, y=y,
                           norm_of=norm_of, title=f"lateral acceleration, {where}", neutral=neutral,
                           figsize=figsize, path=path)


def sigma_b_map(result: Any, *, lower: float | None = None, y: str = "depth", vmax: float | None = None,
                cmap: str = "inferno", neutral: bool = True, figsize: tuple[float, float] = (8.0, 5.0),
                path: str | os.PathLike[str] | None = None) -> Figure:
    """Space–time map of the bending stress σ_b (Eq. 34) in MPa, 0 … ``vmax``
    MPa (default: the largest value shown)."""
    def norm_of(values: np.ndarray) -> Normalize:
        return Normalize(0.0, vmax if vmax is not None else _finite_max(values, 1.0))

    return _space_time_map(result, "sigma_b", scale=1e-6, label="σ_b (MPa)", cmap=cmap, lower=lower, y=y,
                           norm_of=norm_of, title="bending stress σ_b", neutral=neutral, figsize=figsize,
                           path=path)


def r_map(result: Any, *, lower: float | None = None, y: str = "depth", vmax: float | None = None,
          cmap: str = "viridis", neutral: bool = True, figsize: tuple[float, float] = (8.0, 5.0),
          path: str | os.PathLike[str] | None = None) -> Figure:
    """Space–time map of the lateral deviation ratio R = d/r_c (Eq. 30;
    1 = at the wall), scale 0 … ``vmax`` (default: the largest value shown;
    pass 1 to compare runs). The full-gauge bit, where R is undefined, is
    left blank."""
    def norm_of(values: np.ndarray) -> Normalize:
        return Normalize(0.0, vmax if vmax is not None else _finite_max(values, 1.0))

    return _space_time_map(result, "R", scale=1.0, label="R = d/r_c (–), 1 at the wall", cmap=cmap,
                           lower=lower, y=y, norm_of=norm_of, title="lateral deviation ratio R",
                           neutral=neutral, figsize=figsize, path=path)


# --------------------------------------------------------------------------
# Probe series


def _series_name(ds: xr.Dataset, name: str) -> str:
    for candidate in (name, f"probe_{name}"):
        if candidate in SERIES_UNITS and candidate in ds:
            return candidate
    raise ValueError(f"variable = {name!r} must be one of {', '.join(SERIES_UNITS)}")


def _at_least_span(ax: Any, values: np.ndarray, relative: float = 0.02) -> None:
    """Widen a y axis whose data vary by less than ``relative`` of their mean
    magnitude (a hook load steady to 10 N out of 3000 kN), so that round-off
    does not look like a signal."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return
    lo, hi = float(finite.min()), float(finite.max())
    half = 0.5 * relative * max(abs(lo), abs(hi))
    if hi - lo < 2 * half:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - half, mid + half)


def probe_series(result: Any, variables: Sequence[str] = DEFAULT_SERIES, *,
                 probes: Sequence[float] | None = None, time_range: tuple[float, float] | None = None,
                 figsize: tuple[float, float] | None = None,
                 path: str | os.PathLike[str] | None = None) -> Figure:
    """Time series at the probes, one panel per variable, one line per probe.

    Args:
        result: Dataset or result file path.
        variables: names from :data:`SERIES_UNITS` (``"probe_y"`` or just
            ``"y"``); the surface series ``hook_load``, ``surface_torque`` and
            ``bit_rpm`` are drawn as one line.
        probes: distances above the bit to draw (default: all probes).
        time_range: (t0, t1) in s to show (default: the whole run).
        path: save the figure here.
    """
    if isinstance(variables, str):
        variables = (variables,)
    if not variables:
        raise ValueError("variables = () must name at least one series")
    with _dataset(result) as ds:
        names = [_series_name(ds, v) for v in variables]
        indices = (list(range(ds.sizes["probe"])) if probes is None
                   else [_probe_index(ds, p) for p in probes])
        t = np.asarray(ds["time_probe"].values, dtype=float)
        keep = np.ones(t.size, bool)
        if time_range is not None:
            t0, t1 = time_range
            keep = (t >= t0) & (t <= t1)
            if not keep.any():
                raise ValueError(f"time_range = {time_range!r} s holds no samples "
                                 f"(the run covers {t[0]:g}–{t[-1]:g} s)")
        fig = _figure(figsize or (8.0, 1.9 * len(names) + 0.8))
        axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
        distances = ds["probe"].values
        for ax, name in zip(axes, names):
            scale, label = SERIES_UNITS[name]
            data = ds[name]
            if "probe" in data.dims:
                for k in indices:
                    ax.plot(t[keep], data.values[keep, k] * scale, lw=0.8,
                            label=f"{distances[k]:g} m above bit")
            else:
                ax.plot(t[keep], data.values[keep] * scale, lw=0.8, color="k", label="surface")
            if name == "bit_rpm" and "case_toml" in ds.attrs:
                # The top drive's speed (its ramp and set points) beside what the
                # bit does: the bit's torsional swing and stick–slip read against it.
                top, _ = ds.drillstring.case.operating_at(t[keep])
                ax.plot(t[keep], top, lw=1.0, ls="--", color="tab:red", label="top drive")
                ax.legend(fontsize=8, loc="best")
            elif name == "hook_load" and "case_toml" in ds.attrs and ds.drillstring.case.schedule:
                ax2 = ax.twinx()
                _, wob = ds.drillstring.case.operating_at(t[keep])
                ax2.plot(t[keep], wob, lw=1.0, ls="--", color="tab:red")
                ax2.set_ylabel("WOB set point (kN)", color="tab:red", fontsize=8)
            ax.set_ylabel(label)
            ax.ticklabel_format(axis="y", useOffset=False)
            _at_least_span(ax, data.values[keep] * scale)
            ax.grid(alpha=0.3)
        # One legend of the probes on top (a panel with its own keeps it).
        handles = [ax.get_legend_handles_labels() for ax in axes if ax.get_legend() is None]
        first = next((h for h in handles if len(h[0]) > 1), None)
        if first is not None:
            axes[0].legend(*first, fontsize=8, loc="best")
        axes[-1].set_xlabel("time t (s)")
        kind = "probe series" if any("probe" in ds[n].dims for n in names) else "surface series"
        axes[0].set_title(kind + _op_suffix(ds))
    return _finish(fig, path)


# --------------------------------------------------------------------------
# Orbit


def _default_windows(t0: float, t1: float, n: int = 3) -> list[tuple[float, float]]:
    edges = np.linspace(t0, t1, n + 1)
    return [(float(a), float(b)) for a, b in zip(edges[:-1], edges[1:])]


def orbit(result: Any, probe: float, windows: Sequence[tuple[float, float]] | None = None, *,
          figsize: tuple[float, float] = (7.5, 5.5), path: str | os.PathLike[str] | None = None) -> Figure:
    """Orbit of the centroid at ``probe`` m above the bit, seen from above
    (X right, Y up; the string turns clockwise in this view, so backward
    whirl runs anticlockwise), in mm, inside the clearance circle of radius
    r_c (the centroid touches the wall on it). Equal aspect, one colour per
    time window.

    Args:
        result: Dataset or result file path.
        probe: a recorded probe distance above the bit, m.
        windows: list of (t0, t1) in s; default: the run after the start-up
            ramp cut into three equal windows.
        path: save the figure here.
    """
    with _dataset(result) as ds:
        k = _probe_index(ds, probe)
        t = np.asarray(ds["time_probe"].values, dtype=float)
        if t.size < 2:
            raise ValueError("the result holds fewer than two probe samples")
        if windows is None:
            windows = _default_windows(_start_time(ds, t), float(t[-1]))
        node = int(ds["probe_node"].values[k])
        r_c = float(_clearance(ds)[node]) * 1e3
        x = ds["probe_x"].values[:, k] * 1e3
        yv = ds["probe_y"].values[:, k] * 1e3
        # A fixed layout: constrained layout and an equal aspect fight over
        # the axes' size and clip the labels or the legend beside it.
        fig = Figure(figsize=figsize)
        ax = fig.add_axes((0.11, 0.1, 0.56, 0.8), anchor="W")
        circle = Circle((0.0, 0.0), r_c, fill=False, color="k", lw=1.2, label=f"clearance circle, r_c = {r_c:.2f} mm")
        circle.set_gid("clearance-circle")
        ax.add_patch(circle)
        colours = [f"C{i % 10}" for i in range(len(windows))]
        for (w0, w1), colour in zip(windows, colours):
            if not w1 > w0:
                raise ValueError(f"window ({w0!r}, {w1!r}) s must have t1 > t0")
            sel = (t >= w0) & (t <= w1)
            if not sel.any():
                raise ValueError(f"window ({w0:g}, {w1:g}) s holds no samples "
                                 f"(the run covers {t[0]:g}–{t[-1]:g} s)")
            ax.plot(x[sel], yv[sel], lw=0.8, color=colour, label=f"{w0:.3g}–{w1:.3g} s")
            ax.plot(x[sel][-1], yv[sel][-1], "o", ms=3, color=colour)
        ax.plot(0, 0, "+", color="0.5")
        lim = 1.1 * max(r_c, float(np.nanmax(np.hypot(x, yv))) if x.size else r_c)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("X (mm)")
        ax.set_ylabel("Y (mm)")
        ax.set_title(f"orbit {float(ds['probe'].values[k]):g} m above the bit, seen from above"
                     + _op_suffix(ds), fontsize=9)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.04, 1.0), borderaxespad=0.0)
        ax.text(1.04, 0.0, "seen from above (Z up):\nthe string spins clockwise;\nbackward whirl revolves\n"
                "anticlockwise (v_t > 0)", transform=ax.transAxes, fontsize=7, va="bottom", color="0.3")
        ax.grid(alpha=0.3)
    return _finish(fig, path)


# --------------------------------------------------------------------------
# Energy spectral density


def is_peak(f: np.ndarray, e: np.ndarray, frequency: float) -> bool:
    """Whether the ESD bin nearest ``frequency`` is a local maximum (above
    both neighbours), i.e. a spectral peak rather than the edge of a
    monotonic spectrum."""
    if f.size < 3:
        return False
    j = int(np.argmin(np.abs(f - frequency)))
    return 0 < j < f.size - 1 and e[j] > e[j - 1] and e[j] > e[j + 1]


def esd_plot(result: Any, probe: float, variable: str = "probe_y", *, settle: float | None = None,
             fmin: float | None = None, fmax: float | None = None, log: bool = True,
             figsize: tuple[float, float] = (8.0, 4.5), path: str | os.PathLike[str] | None = None) -> Figure:
    """Energy spectral density of a probe signal (default the centroid Y)
    from :func:`drillstring.metrics.esd`, with the dominant peak
    (:func:`drillstring.metrics.dominant_frequency`) marked, and vertical
    lines at the rotary frequency and the pure-rolling backward-whirl
    frequencies of the probe's section, the collar and every stabilizer
    (:func:`theoretical_frequencies`).

    Args:
        result: Dataset or result file path.
        probe: a recorded probe distance above the bit, m.
        variable: a probe series, e.g. ``"probe_x"``, ``"probe_y"``.
        settle: start of the analysed signal, s (default: end of the
            start-up ramp, at most the middle of the run).
        fmin: lowest frequency the dominant peak may have, Hz (default: two
            frequency bins, 2/T, so that a drift does not count as the peak).
        fmax: right end of the plot, Hz (default: 3× the largest reference
            frequency, at most the Nyquist frequency).
        log: logarithmic ESD axis.
        path: save the figure here.
    """
    from ..analysis import metrics

    with _dataset(result) as ds:
        k = _probe_index(ds, probe)
        name = _series_name(ds, variable)
        if "probe" not in ds[name].dims:
            raise ValueError(f"variable = {variable!r} must be a probe series")
        t = np.asarray(ds["time_probe"].values, dtype=float)
        dt = _sample_interval(t)
        start = _start_time(ds, t) if settle is None else float(settle)
        sel = t >= start
        if sel.sum() < 4:
            raise ValueError(f"settle = {start:g} s leaves {int(sel.sum())} samples (the run ends at {t[-1]:g} s)")
        signal = np.asarray(ds[name].values[sel, k], dtype=float)
        duration = dt * signal.size
        f, e = metrics.esd(signal, dt)
        f, e = np.asarray(f, float), np.asarray(e, float)
        lo = 2.0 / duration if fmin is None else float(fmin)
        f_dom = float(metrics.dominant_frequency(signal, dt, fmin=lo))
        case = result_case(ds)
        refs = theoretical_frequencies(case, float(ds["probe"].values[k]))
        nyquist = 0.5 / dt
        top = fmax if fmax is not None else min(nyquist, 3.0 * max([v for _, v in refs] + [f_dom, 1.0]))

        fig = _figure(figsize)
        ax = fig.add_subplot()
        shown = (f > 0) & (f <= top) if log else f <= top
        ax.plot(f[shown], e[shown], color="k", lw=0.9, label="ESD")
        if log:
            ax.set_yscale("log")
        j = int(np.argmin(np.abs(f - f_dom))) if f.size else 0
        if f.size:
            what = "dominant" if is_peak(f, e, f_dom) else "no peak, largest bin"
            ax.plot(f[j], e[j], "v", color="C3", ms=8, label=f"{what} {f_dom:.3g} Hz")
        for i, (label, value) in enumerate(refs):
            colour = "0.3" if label == "f_rot" else f"C{i % 10}"
            if value <= top:
                ax.axvline(value, color=colour, ls="--" if label == "f_rot" else ":", lw=1.2,
                           label=f"{label} = {value:.3g} Hz")
                ax.text(value, 0.97, f" {label} ", transform=ax.get_xaxis_transform(), rotation=90,
                        ha="right", va="top", fontsize=7, color=colour)
        ax.set_xlim(0.0, top)
        ax.set_xlabel("frequency f (Hz)")
        unit = SI_UNITS[name]
        quantity = SERIES_UNITS[name][1].split(" (")[0]
        ax.set_ylabel(f"ESD of {quantity} (({unit})²·s/Hz)" if "/" in unit
                      else f"ESD of {quantity} ({unit}²·s/Hz)" if unit else f"ESD of {quantity} (s/Hz)")
        if log and shown.any():
            peak = float(np.nanmax(e[shown]))
            if peak > 0:
                ax.set_ylim(bottom=max(float(np.nanmin(e[shown][e[shown] > 0])), peak * 1e-10))
        ax.set_title(f"ESD {float(ds['probe'].values[k]):g} m above the bit, t ≥ {start:.3g} s" + _op_suffix(ds),
                     fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
    return _finish(fig, path)


# --------------------------------------------------------------------------
# 3-D centre line


def centerline_3d(result: Any, time: float | None = None, *, lower: float | None = None,
                  figsize: tuple[float, float] = (5.0, 7.5),
                  path: str | os.PathLike[str] | None = None) -> Figure:
    """3-D view of the centre line at the snapshot nearest ``time`` (default:
    the last), inside the hole wall (grey cylinder of the hole radius).

    X and Y are in mm and Z (≈ −s, the axial strain is neglected) in m, so the
    lateral scale is exaggerated — the factor is printed in the axis labels —
    because the clearance is tiny next to the length. ``lower`` shows only
    the lower ``lower`` m.
    """
    with _dataset(result) as ds:
        times = np.asarray(ds["time"].values, dtype=float)
        if times.size == 0:
            raise ValueError("the result holds no snapshots")
        i = int(np.argmin(np.abs(times - (times[-1] if time is None else float(time)))))
        s = np.asarray(ds["s"].values, dtype=float)
        keep = np.ones(s.size, bool) if lower is None else s >= s[-1] - lower
        x = ds["x"].values[i, keep] * 1e3
        yv = ds["y"].values[i, keep] * 1e3
        z = -s[keep]
        r_w = result_case(ds).hole_diameter / 2 * 1e3  # the open hole (well.hole intervals not drawn)
        fig = _figure(figsize)
        ax = fig.add_subplot(projection="3d")
        theta = np.linspace(0, 2 * np.pi, 49)
        z_top, z_bot = float(z.max()), float(z.min())
        for zr in np.linspace(z_bot, z_top, 6):
            ax.plot(r_w * np.cos(theta), r_w * np.sin(theta), np.full_like(theta, zr), color="0.7", lw=0.6)
        for a in np.linspace(0, 2 * np.pi, 9)[:-1]:
            ax.plot([r_w * np.cos(a)] * 2, [r_w * np.sin(a)] * 2, [z_bot, z_top], color="0.8", lw=0.6)
        ax.plot(x, yv, z, color="C3", lw=1.2, label="centre line")
        lim = 1.1 * max(r_w, float(np.nanmax(np.hypot(x, yv))) if x.size else r_w)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(z_bot, z_top)
        aspect = (1.0, 1.0, 3.0)
        ax.set_box_aspect(aspect)
        factor = ((z_top - z_bot) / aspect[2]) / (2 * lim * 1e-3) if z_top > z_bot else 1.0
        # Short axis labels and three ticks on the narrow lateral axes, so
        # that nothing overlaps; the exaggeration goes in the title.
        from matplotlib.ticker import MaxNLocator

        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(MaxNLocator(3))
        ax.set_xlabel("X (mm)", fontsize=8)
        ax.set_ylabel("Y (mm)", fontsize=8)
        ax.set_zlabel("Z ≈ −s (m)", fontsize=8, labelpad=24)
        ax.tick_params(axis="z", pad=8, labelsize=8)
        ax.tick_params(axis="x", labelsize=7, pad=0)
        ax.tick_params(axis="y", labelsize=7, pad=0)
        ax.set_title(f"centre line at t = {times[i]:.3g} s (hole wall grey)\n"
                     f"lateral scale exaggerated ×{factor:.3g}" + _op_suffix(ds), fontsize=9)
    return _finish(fig, path, tight=True)


# --------------------------------------------------------------------------
# GRMS table


def _table_arrays(table: Any, rows: Sequence[Any] | None,
                  columns: Sequence[Any] | None) -> tuple[np.ndarray, list[str], list[str], str, str]:
    """(values, row labels, column labels, row title, column title) of a table."""
    row_title = col_title = ""
    if isinstance(table, xr.DataArray):
        if table.ndim != 2:
            raise ValueError(f"table has {table.ndim} dimensions, a GRMS table needs 2")
        row_dim, col_dim = table.dims
        row_title, col_title = str(row_dim), str(col_dim)

        def labels(dim: Any, n: int) -> list[Any]:
            return list(table[dim].values) if dim in table.coords else list(range(n))

        rows = rows if rows is not None else labels(row_dim, table.shape[0])
        columns = columns if columns is not None else labels(col_dim, table.shape[1])
        values = np.asarray(table.values, dtype=float)
    elif hasattr(table, "to_numpy") and hasattr(table, "index") and hasattr(table, "columns"):  # DataFrame
        values = np.asarray(table.to_numpy(), dtype=float)
        rows = rows if rows is not None else list(table.index)
        columns = columns if columns is not None else list(table.columns)
        row_title = str(table.index.name or "")
        col_title = str(table.columns.name or "")
    elif isinstance(table, Mapping):
        rows = rows if rows is not None else list(table)
        if columns is None:
            columns = []
            for r in rows:
                for c in table[r]:
                    if c not in columns:
                        columns.append(c)
        values = np.array([[float(table[r].get(c, np.nan)) for c in columns] for r in rows], dtype=float)
    else:
        values = np.asarray(table, dtype=float)
        if values.ndim != 2:
            raise ValueError(f"table has shape {values.shape}, a GRMS table needs 2 dimensions")
        rows = rows if rows is not None else list(range(values.shape[0]))
        columns = columns if columns is not None else list(range(values.shape[1]))
    if values.ndim != 2 or values.shape != (len(rows), len(columns)):
        raise ValueError(f"table values of shape {values.shape} do not match {len(rows)} rows × "
                         f"{len(columns)} columns")
    if values.size == 0:
        raise ValueError("table is empty")
    return values, [_label(r) for r in rows], [_label(c) for c in columns], row_title, col_title


def _label(value: Any) -> str:
    if isinstance(value, tuple):
        return ", ".join(_label(v) for v in value)
    if isinstance(value, (float, np.floating)):
        return f"{float(value):g}"
    return str(value)


def grms_table(table: Any, *, rows: Sequence[Any] | None = None, columns: Sequence[Any] | None = None,
               row_label: str | None = None, column_label: str | None = None, title: str = "GRMS",
               fmt: str = "{:.3g}", cmap: str = "YlOrRd", vmax: float | None = None,
               figsize: tuple[float, float] | None = None, marks: Any = None,
               path: str | os.PathLike[str] | None = None) -> Figure:
    """Heat map of a table of GRMS values (g), every cell annotated.

    Args:
        table: a 2-D :class:`xarray.DataArray` (its dims and coords give the
            labels), a pandas DataFrame, a dict of dicts ``{row: {column:
            value}}`` or a 2-D array (labels from ``rows``/``columns``).
            NaN cells (combinations not run) are grey and marked "–".
        rows, columns: labels, overriding those of ``table``.
        row_label, column_label: axis titles (e.g. "operating point",
            "stabilizer").
        fmt: format of the annotations.
        vmax: top of the colour scale, g (default: the largest value).
        marks: optional boolean array of the table's shape; marked cells get
            a "*" (e.g. points with more than one attractor).
        path: save the figure here.
    """
    values, row_names, col_names, row_title, col_title = _table_arrays(table, rows, columns)
    marked = np.zeros(values.shape, bool) if marks is None else np.asarray(marks, bool)
    n_rows, n_cols = values.shape
    if figsize is None:
        figsize = (max(4.0, 1.1 * n_cols + 2.5), max(2.5, 0.45 * n_rows + 1.5))
    fig = _figure(figsize)
    ax = fig.add_subplot()
    finite = values[np.isfinite(values)]
    top = vmax if vmax is not None else (float(finite.max()) if finite.size and finite.max() > 0 else 1.0)
    masked = np.ma.masked_invalid(values)
    colormap = matplotlib.colormaps[cmap].with_extremes(bad="0.85")
    image = ax.imshow(masked, cmap=colormap, norm=Normalize(0.0, top), aspect="auto")
    norm = image.norm
    colours = image.cmap(norm(np.nan_to_num(values)))
    for i in range(n_rows):
        for j in range(n_cols):
            v = values[i, j]
            if math.isfinite(v):
                r, g, b, _ = colours[i, j]
                dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5
                ax.text(j, i, fmt.format(v) + ("*" if marked[i, j] else ""), ha="center", va="center",
                        fontsize=8, color="white" if dark else "black")
            else:
                ax.text(j, i, "–", ha="center", va="center", fontsize=8, color="0.3")
    ax.set_xticks(range(n_cols), col_names, rotation=30 if n_cols > 4 else 0,
                  ha="right" if n_cols > 4 else "center", fontsize=8)
    ax.set_yticks(range(n_rows), row_names, fontsize=8)
    ax.set_xlabel(column_label if column_label is not None else col_title)
    ax.set_ylabel(row_label if row_label is not None else row_title)
    ax.set_title(title)
    bar = fig.colorbar(image, ax=ax)
    bar.set_label("GRMS (g)")
    return _finish(fig, path)


def probe_orbits(probe: xr.Dataset, at: float | None = None, *,
                 path: str | os.PathLike[str] | None = None) -> Figure:
    """Orbits of a :func:`drillstring.whirl_probe` result, one panel per
    start, at the probe ``at`` m above the bit (default: the probe with the
    largest GRMS over all starts), seen from above (X right, Y up; backward
    whirl runs anticlockwise), in mm, in the clearance circle of that probe.

    Args:
        probe: the Dataset returned by ``whirl_probe``.
        at: a probe distance above the bit, m.
        path: save the figure here.
    """
    starts = [str(s) for s in probe.start.values]
    if at is None:
        k = int(np.nanargmax(np.nanmax(probe.grms.values, axis=0)))
    else:
        k = _probe_index(probe, at)
    case = probe.drillstring.case
    section = _section_at(case, float(probe.probe.values[k]))
    clearance_mm = (_hole_at(case, float(probe.probe.values[k])) - section.od) / 2 * 1e3
    fig = _figure((3.2 * len(starts) + 0.6, 3.8))
    axes = fig.subplots(1, len(starts), squeeze=False)[0]
    for s, (ax, name) in enumerate(zip(axes, starts)):
        x = probe.orbit_x.values[s, :, k] * 1e3
        y = probe.orbit_y.values[s, :, k] * 1e3
        ax.add_patch(Circle((0.0, 0.0), clearance_mm, fill=False, color="k", lw=1.0))
        ax.plot(x, y, lw=0.6, color=f"C{s % 10}")
        lim = 1.1 * max(clearance_mm, float(np.nanmax(np.hypot(x, y))) if x.size else clearance_mm)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("X, mm")
        if s == 0:
            ax.set_ylabel("Y, mm")
        mode = str(probe["mode"].values[s, k])
        ax.set_title(f"{name}: {mode}\nGRMS {float(probe.grms.values[s, k]):.2f} g", fontsize=9)
    fig.suptitle(f"whirl probe, {float(probe.probe.values[k]):g} m above the bit (last samples of each start)",
                 fontsize=10)
    return _finish(fig, path, tight=True)


def regenerative_lobes(lobes: xr.Dataset, *, path: str | os.PathLike[str] | None = None) -> Figure:
    """Stability lobes of :func:`drillstring.modal.regenerative_map`: the
    rightmost root's growth rate (1/s, > 0: steady drilling is unstable)
    and its frequency (Hz) against the rotary speed, one line per WOB.

    Args:
        lobes: the Dataset of ``modal.regenerative_map``.
        path: save the figure here.
    """
    fig = _figure((7.5, 5.5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    for w in lobes.wob_kN.values:
        row = lobes.sel(wob_kN=w)
        top.plot(row.rpm, row.growth_rate, "o-", ms=4, label=f"{w:g} kN")
        bottom.plot(row.rpm, row.frequency, "o", ms=4)
    top.axhline(0.0, color="k", lw=0.8)
    top.set_ylabel("growth rate of the rightmost root, 1/s")
    top.set_title("regenerative stability of steady drilling (delayed depth of cut)", fontsize=9)
    top.legend(fontsize=8)
    bottom.set_ylabel("its frequency, Hz")
    bottom.set_xlabel("rotary speed, rpm")
    return _finish(fig, path, tight=True)


def campbell(diagram: xr.Dataset, *, fmax: float | None = None,
             path: str | os.PathLike[str] | None = None) -> Figure:
    """Campbell diagram of :func:`drillstring.modal.campbell`: inertial mode
    frequencies against rotary speed, forward and backward lateral whirl,
    axial and torsional modes in their own markers, unstable modes (growth
    rate > 0) circled red, the 1× line f = rpm/60, the critical speeds
    where the lowest forward and backward lateral modes cross it (dotted
    lines) and those of axial and torsional modes (crosses on the 1× line;
    :func:`drillstring.modal.critical_speeds`).

    Args:
        diagram: the Dataset of ``modal.campbell``.
        fmax: top of the frequency axis, Hz (default: the largest found).
        path: save the figure here.
    """
    from ..analysis.modal import critical_speeds

    rpm = diagram.rpm.values
    fig = _figure((7.5, 5.0))
    ax = fig.add_subplot()
    styles = {("lateral", "forward"): ("C0", "^", "lateral, forward whirl"),
              ("lateral", "backward"): ("C1", "v", "lateral, backward whirl"),
              ("lateral", "planar"): ("C2", "o", "lateral (not rotating)"),
              ("axial", "–"): ("C4", "s", "axial"), ("torsional", "–"): ("C5", "D", "torsional")}
    for (family, whirl), (colour, marker, label) in styles.items():
        sel = (diagram.family.values == family) & (diagram.whirl.values == whirl)
        if not sel.any():
            continue
        r = np.broadcast_to(rpm[:, None], sel.shape)[sel]
        f = diagram.frequency.values[sel]
        ax.scatter(r, f, s=18, marker=marker, color=colour, label=label)
    grow = diagram.growth_rate.values > 0
    if grow.any():
        r = np.broadcast_to(rpm[:, None], grow.shape)[grow]
        ax.scatter(r, diagram.frequency.values[grow], s=40, facecolor="none", edgecolor="red", lw=1.2,
                   label="unstable (growth > 0)")
    ax.plot(rpm, rpm / 60.0, "k--", lw=1, label="1× (f = rpm/60)")
    rod = [speed for kind, speed in critical_speeds(diagram) if kind in ("axial", "torsional")]
    for kind, speed in critical_speeds(diagram):
        if kind in ("axial", "torsional"):
            continue
        ax.axvline(speed, color="0.5", lw=0.8, ls=":")
        ax.annotate(f"{kind} critical {speed:.0f} rpm", (speed, 0), xytext=(3, 5), textcoords="offset points",
                    rotation=90, fontsize=7, va="bottom")
    if rod:  # axial and torsional modes cross 1× where they are drawn: mark the crossings only
        ax.scatter(rod, np.asarray(rod) / 60.0, s=30, marker="x", color="k", zorder=3,
                   label="axial/torsional critical speeds")
    top = fmax if fmax is not None else float(np.nanmax(diagram.frequency.values)) * 1.05
    ax.set_ylim(0, top)
    ax.set_xlabel("rotary speed (rpm)")
    ax.set_ylabel("mode frequency, inertial (Hz)")
    ax.set_title("Campbell diagram")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return _finish(fig, path)


def stability_map(grid: xr.Dataset, *, path: str | os.PathLike[str] | None = None) -> Figure:
    """Largest growth rate of :func:`drillstring.modal.stability_map` over
    rotary speed × weight on bit (1/s), with the zero contour that parts the
    operating points where some mode grows (red) from those where all decay
    (blue); colours symmetric about zero.

    Args:
        grid: the Dataset of ``modal.stability_map``.
        path: save the figure here.
    """
    rpm, wob = grid.rpm.values, grid.wob_kN.values
    rate = grid.max_growth_rate.values
    fig = _figure((6.5, 4.8))
    ax = fig.add_subplot()
    bound = float(np.nanmax(np.abs(rate))) if np.isfinite(rate).any() else 1.0
    mesh = ax.pcolormesh(wob, rpm, rate, cmap="RdBu_r", vmin=-bound, vmax=bound, shading="nearest")
    if rate.shape[0] > 1 and rate.shape[1] > 1 and np.nanmin(rate) < 0 < np.nanmax(rate):
        ax.contour(wob, rpm, rate, levels=[0.0], colors="k", linewidths=1.0)
    fig.colorbar(mesh, ax=ax, label="largest growth rate (1/s), > 0 unstable")
    ax.set_xlabel("weight on bit (kN)")
    ax.set_ylabel("rotary speed (rpm)")
    ax.set_title("linear stability of the spinning string")
    return _finish(fig, path)


def trajectory(case: Case, *, result: xr.Dataset | None = None, friction: float | None = None,
               path: str | os.PathLike[str] | None = None) -> Figure:
    """The case's well path with its string, coloured by the contact force
    per length: the run's mean over its second half when ``result`` is
    given (:func:`drillstring.metrics.wall_contact_along`), else the
    soft-string force (rotating on bottom at the case's WOB and bit torque,
    μ = ``friction`` or ``contact.mu_d``;
    :func:`drillstring.formulas.soft_string_torque_drag`): the vertical
    section (TVD against horizontal displacement along the bit's azimuth,
    m), the plan view (east, north, m) and the soft-string axial force and
    torque against MD.

    Args:
        case: a :class:`~drillstring.case.Case` (a vertical hole draws a line).
        result: a run of ``case`` with snapshots, to colour by its contact force.
        friction: μ for the soft-string loads (default ``case.contact.mu_d``).
        path: save the figure here.
    """
    from matplotlib.collections import LineCollection

    from ..formulas import soft_string_torque_drag_of_case

    traj = case.well.trajectory(case.length)
    mu = case.contact.mu_d if friction is None else friction
    td = soft_string_torque_drag_of_case(case, friction=mu)
    md = td["md"]
    pos, _, _ = traj.at(np.minimum(md, traj.total_depth))
    end = pos[-1]
    heading = np.array([end[0], end[1]]) / max(math.hypot(end[0], end[1]), 1e-12)
    along = pos[:, :2] @ heading if math.hypot(end[0], end[1]) > 0 else np.zeros(md.size)
    tvd = -pos[:, 2]
    force = td["normal_force"]
    label = f"soft-string contact force (N/m), μ = {mu:g}"
    if result is not None:
        from ..analysis import metrics

        contact = metrics.wall_contact_along(result)
        mid = 0.5 * (md[1:] + md[:-1])
        force = np.interp(mid, np.asarray(contact["s"].values), np.asarray(contact["mean_force"].values))
        label = f"contact force in the run (N/m), mean from t = {float(contact.attrs['start']):.3g} s"
    fig = _figure((11.0, 4.2))
    axes = fig.subplots(1, 3)
    norm = Normalize(vmin=0.0, vmax=max(float(force.max()), 1e-9))
    for ax, (x, y) in zip(axes[:2], ((along, tvd), (pos[:, 0], pos[:, 1]))):
        points = np.stack([x, y], axis=1)
        segments = np.stack([points[:-1], points[1:]], axis=1)
        lines = LineCollection(segments, cmap="viridis", norm=norm, linewidths=2.5)
        lines.set_array(force)
        ax.add_collection(lines)
        ax.autoscale()
        ax.grid(alpha=0.3)
    axes[0].invert_yaxis()
    axes[0].set_xlabel("horizontal displacement (m)")
    axes[0].set_ylabel("TVD (m)")
    axes[0].set_title("vertical section")
    axes[1].set_xlabel("east (m)")
    axes[1].set_ylabel("north (m)")
    axes[1].set_title("plan")
    axes[1].set_aspect("equal", adjustable="datalim")
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=axes[:2], label=label)
    ax = axes[2]
    ax.plot(td["tension"] / 1e3, md, color="C0")
    ax.set_xlabel("axial force, tension > 0 (kN)", color="C0")
    ax.set_ylabel("MD (m)")
    ax.set_title("soft string, rotating on bottom")
    ax.grid(alpha=0.3)
    twin = ax.twiny()  # torque is a thousand times smaller in these units
    twin.plot(td["torque"] / 1e3, md, color="C1")
    twin.set_xlabel("torque (kN·m)", color="C1")
    ax.invert_yaxis()
    return _finish(fig, path)


def contact_along_path(result: xr.Dataset, *, start: float | None = None,
                       path: str | os.PathLike[str] | None = None) -> Figure:
    """Where the string touched the wall in a run: the mean contact force
    per length along MD (snapshots from ``start``, default the second half;
    :func:`drillstring.metrics.wall_contact_along`) against the soft-string
    model's contact force rotating on bottom
    (:func:`drillstring.formulas.soft_string_torque_drag`), and the share of
    the time each node was on the wall.

    Args:
        result: a result with snapshots.
        start: first snapshot time, s.
        path: save the figure here.
    """
    from ..analysis import metrics
    from ..formulas import soft_string_torque_drag_of_case

    along = metrics.wall_contact_along(result, start)
    case = result_case(result)
    s = np.asarray(along["s"].values)
    fig = _figure((9.0, 4.0))
    ax = fig.subplots()
    ax.plot(s, along["mean_force"].values, color="C0", lw=1.0,
            label=f"model, mean from t = {float(along.attrs['start']):.3g} s")
    td = soft_string_torque_drag_of_case(case)
    mid = 0.5 * (td["md"][1:] + td["md"][:-1])  # the soft string's forces are per element
    ax.plot(mid, td["normal_force"], color="k", ls="--", lw=1.0, label="soft string, rotating on bottom")
    ax.set_xlabel("MD along the string (m)")
    ax.set_ylabel("contact force per length (N/m)")
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.fill_between(s, along["share"].values, color="C1", alpha=0.2, step="mid")
    twin.set_ylim(0, 1.05)
    twin.set_ylabel("share of the time on the wall", color="C1")
    ax.legend(loc="upper left", fontsize="small")
    return _finish(fig, path)


# Markers of the settled classes on an operating map.
_MODE_MARKERS = {
    "backward whirl (rolling)": ("o", "backward rolling"),
    "backward whirl (sliding)": ("s", "backward sliding"),
    "forward whirl": ("^", "forward whirl"),
    "helical buckling": ("D", "helical buckling"),
    "buckling–whirl competition": ("P", "buckling–whirl"),
    "irregular": ("X", "irregular"),
    "no contact": (".", "no contact"),
}
GRMS_LIMIT = 1.0
"""Default GRMS limit of the safe window of an operating map, g (a common
tool-vibration alarm level for the worst of the BHA's lateral accelerations)."""
STICK_SLIP_LIMIT = 0.5
"""Default stick–slip limit of the safe window: (max − min)/(2·mean) of the
bit speed, 0.5 = the bit swinging between half and one and a half times its
mean speed."""


#: Hatching of the map's cells whose stick–slip severity passes the limit.
STICK_SLIP_HATCH = "//"


def operating_map(result: xr.Dataset, *, grms_limit: float = GRMS_LIMIT, stick_slip_limit: float = STICK_SLIP_LIMIT,
                  path: str | os.PathLike[str] | None = None) -> Figure:
    """The rpm–WOB plane of a :func:`drillstring.operating_map` result:
    each cell coloured by its worst GRMS (g, logarithmic), the settled class
    of its worst start as the marker, a ring where the answer depends on the
    start, hatching where the stick–slip severity of a start passes
    ``stick_slip_limit``, and the safe window — the cells where every start
    stays below ``grms_limit`` (g) and ``stick_slip_limit`` — outlined.
    Points that carry case changes of their own (a study's stabilizers) get
    one panel per change set, on one colour scale; with one panel, the whirl
    margins (if found) in a second.

    Args:
        result: the map's Dataset (grid or points).
        grms_limit: GRMS of the safe window, g.
        stick_slip_limit: stick–slip severity of the safe window.
        path: save the figure here.
    """
    from matplotlib.colors import LogNorm
    from matplotlib.lines import Line2D

    worst = result.worst_grms.values
    finite = worst[np.isfinite(worst) & (worst > 0)]
    # One scale for every map, 0.01–10 g (widened if a value lies outside): maps compare.
    norm = LogNorm(vmin=min(0.01, float(finite.min()) if finite.size else 0.01),
                   vmax=max(10.0, float(finite.max()) if finite.size else 10.0))
    if "point" in result.dims and "changes" in result.coords:
        labels = list(dict.fromkeys(str(c) for c in result.changes.values))
        panels = [(label, result.isel(point=np.flatnonzero(result.changes.values == label))) for label in labels]
    else:
        panels = [("", result)]
    with_margin = "whirl_margin" in result and len(panels) == 1
    columns = 2 if with_margin else min(3, len(panels))
    rows = -(-len(panels) // columns)
    fig = _figure((11.5 if with_margin else 6.4 if columns == 1 else 4.6 * columns, 5.6 if rows == 1 else 4.3 * rows))
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    seen: dict[str, str] = {}
    for ax, (label, part) in zip(axes, panels):
        mesh, xs, ys = _map_panel(ax, part, norm, grms_limit, stick_slip_limit, seen)
        if label:
            ax.set_title(label, fontsize=8)
    for ax in axes[len(panels) + int(with_margin):]:
        ax.set_visible(False)
    fig.colorbar(mesh, ax=list(axes[:len(panels)]), label="worst GRMS over the starts, g")
    handles = [Line2D([], [], ls="", marker=m, mfc="white", mec="k", label=lab) for lab, m in seen.items()]
    handles.append(Line2D([], [], ls="", marker="o", ms=12, mfc="none", mec="tab:blue", label="starts disagree"))
    handles.append(matplotlib.patches.Patch(fill=False, hatch=STICK_SLIP_HATCH, ec="0.55", lw=0,
                                            label=f"stick–slip > {stick_slip_limit:g}"))
    handles.append(Line2D([], [], color="tab:green", lw=2, label=f"safe: GRMS < {grms_limit:g} g, "
                          f"stick–slip < {stick_slip_limit:g}"))
    starts = ", ".join(str(s) for s in result.start.values)
    fig.legend(handles=handles, fontsize=7, loc="outside lower center", ncol=3, frameon=False)
    title = f"operating map (starts: {starts}; class of the worst start)"
    if len(panels) == 1:
        axes[0].set_title(title, fontsize=9)
    else:
        fig.suptitle(title, fontsize=10)
    if with_margin:
        _margin_panel(axes[1], result, xs, ys)
        axes[1].set_xlim(axes[0].get_xlim())
        axes[1].set_ylim(axes[0].get_ylim())
    return _finish(fig, path, tight=True)


def _map_panel(ax: Any, result: xr.Dataset, norm: Any, grms_limit: float, stick_slip_limit: float,
               seen: dict[str, str]) -> tuple[Any, np.ndarray, np.ndarray]:
    """One rpm–WOB panel of :func:`operating_map`: (colour mapping, rpm and WOB of its cells)."""
    grid = "point" not in result.dims
    worst = result.worst_grms.values
    stick = np.nanmax(result.stick_slip.values, axis=-1)
    safe = (np.nanmax(result.grms.values, axis=-1) < grms_limit) & ~(stick > stick_slip_limit)
    if grid:
        rpm, wob = result.rpm.values, result.wob_kN.values
        r, w = np.meshgrid(rpm, wob)

        def edges(v: np.ndarray) -> np.ndarray:
            if v.size == 1:
                return np.array([v[0] - 5.0, v[0] + 5.0])
            mid = (v[1:] + v[:-1]) / 2
            return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])

        mesh = ax.pcolormesh(edges(rpm), edges(wob), worst, cmap="magma_r", norm=norm, shading="flat")
        xe, ye = edges(rpm), edges(wob)
        for j, i in zip(*np.nonzero(stick > stick_slip_limit)):
            # Mid grey reads on the light and the dark end of the colour map alike.
            ax.add_patch(matplotlib.patches.Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j],
                                                      fill=False, hatch=STICK_SLIP_HATCH, ec="0.55", lw=0))
        _outline(ax, safe, edges(rpm), edges(wob))
        xs, ys = r.ravel(), w.ravel()
    else:
        xs, ys = result.rpm.values, result.wob_kN.values
        mesh = ax.scatter(xs, ys, c=worst, cmap="magma_r", norm=norm, s=400, marker="s", edgecolors="none")
        for x, y, ok, st in zip(xs, ys, safe, stick):
            if ok:
                ax.add_patch(matplotlib.patches.Rectangle((x - 3, y - 4), 6, 8, fill=False, ec="tab:green", lw=2))
            if st > stick_slip_limit:
                ax.scatter([x], [y], s=400, marker="s", facecolors="none", edgecolors="0.55", hatch=STICK_SLIP_HATCH,
                           lw=0)
        pad_x = max(5.0, 0.08 * float(np.ptp(xs)))
        pad_y = max(5.0, 0.08 * float(np.ptp(ys)))
        ax.set_xlim(float(xs.min()) - pad_x, float(xs.max()) + pad_x)
        ax.set_ylim(float(ys.min()) - pad_y, float(ys.max()) + pad_y)
    modes = result.worst_mode.values.ravel()
    disagree = result.starts_disagree.values.ravel().astype(bool)
    for x, y, mode, ring in zip(xs, ys, modes, disagree):
        marker, label = _MODE_MARKERS.get(str(mode), ("x", str(mode)))
        ax.scatter([x], [y], marker=marker, s=60, c="white", edgecolors="k", linewidths=1.0, zorder=3)
        seen[label] = marker
        if ring:
            ax.scatter([x], [y], marker="o", s=260, facecolors="none", edgecolors="tab:blue", linewidths=1.8,
                       zorder=4)
    ax.set_xlabel("rotary speed, rpm")
    ax.set_ylabel("weight on bit, kN")
    return mesh, xs, ys


def _outline(ax: Any, inside: np.ndarray, x_edges: np.ndarray, y_edges: np.ndarray) -> None:
    """Draws the border of the cells where ``inside`` (rows y, columns x): every cell edge between an
    inside cell and an outside one or the grid's edge."""
    ny, nx = inside.shape
    for j in range(ny):
        for i in range(nx):
            if not inside[j, i]:
                continue
            x0, x1, y0, y1 = x_edges[i], x_edges[i + 1], y_edges[j], y_edges[j + 1]
            for (dj, di), seg in (((0, -1), ([x0, x0], [y0, y1])), ((0, 1), ([x1, x1], [y0, y1])),
                                  ((-1, 0), ([x0, x1], [y0, y0])), ((1, 0), ([x0, x1], [y1, y1]))):
                jj, ii = j + dj, i + di
                if not (0 <= jj < ny and 0 <= ii < nx and inside[jj, ii]):
                    ax.plot(*seg, color="tab:green", lw=2.5, solid_capstyle="round", zorder=5)


def _margin_panel(ax: Any, result: xr.Dataset, xs: np.ndarray, ys: np.ndarray) -> None:
    """The whirl margin of each cell (log colour; ∞ where no kick tried whirled, 0 where the quiet start did)."""
    from matplotlib.colors import LogNorm

    margin = result.whirl_margin.values.ravel()
    low, high = result.attrs.get("margin_range", [0.01, 1.0])
    finite = np.isfinite(margin) & (margin > 0)
    points = ax.scatter(xs[finite], ys[finite], c=margin[finite], cmap="viridis", norm=LogNorm(vmin=low, vmax=high),
                        s=500, marker="s")
    ax.scatter(xs[~finite], ys[~finite], c="0.85", s=500, marker="s")
    for x, y, m, coloured in zip(xs, ys, margin, finite):
        text = "∞" if np.isinf(m) else ("0" if m == 0 else f"{m:.2g}")
        ax.annotate(text, (x, y), ha="center", va="center", fontsize=8, color="w" if coloured else "k")
    ax.figure.colorbar(points, ax=ax, label="whirl margin: smallest backward kick that whirls, × Ω r_o")
    ax.set_xlabel("rotary speed, rpm")
    ax.set_ylabel("weight on bit, kN")
    ax.set_title("how easily it whirls (∞: no kick tried whirled; 0: it whirls unkicked)", fontsize=9)
