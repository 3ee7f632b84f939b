"""A report of one result file: the standard figures and a page of numbers.

:func:`make_report` writes into a directory

- ``report.md`` (Markdown) and ``report.html`` (the same content, standalone
  HTML written here without extra dependencies),
- the figures as PNG: v_t, a_r, σ_b and R maps, probe and surface series,
  an orbit and an energy spectrum per probe, the 3-D centre line,

and the page holds: the run (version, status, solver statistics), the
operating point and the string (sections, stabilizers, static neutral
point), hook load and surface torque, the whirl mode per probe and time
window (:func:`drillstring.metrics.whirl_modes`), GRMS per probe
(:func:`drillstring.metrics.bha_grms`), the largest bending stress and where,
and the dominant frequencies of the lateral displacement at each probe next
to the rotary frequency and the pure-rolling backward-whirl frequencies.

GRMS follows the paper (settle 60 s, windows of 10 s, largest window) when
the run is long enough; shorter runs settle for their first half and cut the
rest into six windows, as the study tables do, and the report says so.
"""

from __future__ import annotations

import html
import math
import os
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from .._version import __version__
from ..analysis import metrics
from . import plots

if TYPE_CHECKING:
    from ..input.case import Case

__all__ = ["make_report"]

MAX_WHIRL_ROWS = 20  # at most this many whirl windows in the table

_REQUIRED = ("time_probe", "time", "s", "probe", "probe_node", "probe_x", "probe_y", "probe_vt",
             "probe_ar", "probe_R", "hook_load", "surface_torque", "bit_rpm", "vt", "ar", "sigma_b", "R")


# --------------------------------------------------------------------------
# Windows


def _bit_torque_text(case: Case) -> str:
    """The bit law and its steady torque at the case's operating point."""
    law = case.bit.torque_law
    if law == "velocity-weakening":
        return (f"velocity-weakening, μ {case.bit.mu_static:g} → {case.bit.mu_dynamic:g}: "
                f"{case.bit_torque_at()[0]:.0f} N·m at {case.rpm:g} rpm")
    if law == "cutting":
        held = "hook load held, WOB from the rock" if case.bit.axial_control == "hook-load" else "WOB imposed"
        return (f"cutting (ε {case.bit.cutting_energy / 1e6:g} MPa, ζ {case.bit.cutting_ratio:g}; {held}): "
                f"{case.bit_torque_at()[0]:.0f} N·m at {case.wob_kN:g} kN")
    return f"{case.bit_torque:g} N·m"


def _stick_slip_text(bit_rpm: np.ndarray, dt: float) -> str:
    """The stick–slip severity and stuck share of a bit-speed record, as text."""
    if bit_rpm.size < 2:
        return "–"
    bit = metrics.stick_slip_severity(bit_rpm, dt)
    return f"{bit.severity:.2f} ((max − min)/(2·mean) of the bit speed; stuck {bit.stuck_share:.0%} of the time)"


def _whirl_windows(duration: float, ramp: float) -> tuple[float, float]:
    """Settle and window of the whirl table: from the end of the start-up ramp
    (at most half the run), windows of 10 s, fewer than 20 of them; a short
    run is cut into six."""
    settle = min(ramp, 0.5 * duration)
    rest = duration - settle
    if rest >= 3 * metrics.PAPER_WINDOW:
        return settle, max(metrics.PAPER_WINDOW, rest / MAX_WHIRL_ROWS)
    return settle, rest / metrics.SHORT_WINDOWS


# --------------------------------------------------------------------------
# Document model: a list of blocks rendered to Markdown and to HTML


@dataclass
class _Doc:
    blocks: list[tuple[Any, ...]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def h(self, level: int, text: str) -> None:
        self.blocks.append(("h", level, text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def items(self, items: list[str]) -> None:
        self.blocks.append(("ul", items))

    def table(self, header: list[str], rows: list[list[Any]]) -> None:
        self.blocks.append(("table", header, [[_cell(c) for c in r] for r in rows]))

    def image(self, name: str, caption: str) -> None:
        self.blocks.append(("img", name, caption))

    def problem(self, what: str, error: BaseException) -> None:
        message = f"{what} could not be made: {type(error).__name__}: {error}"
        self.problems.append(message)
        self.p(f"**{message}**")

    def note(self, message: str) -> None:
        """A one-line note at the end (a warning raised while the report was made)."""
        if message not in self.notes:
            self.notes.append(message)


def _cell(value: Any) -> str:
    if isinstance(value, str):
        return value
    if value is None:
        return "–"
    if isinstance(value, (float, np.floating)):
        return "–" if not math.isfinite(float(value)) else f"{float(value):.4g}"
    return str(value)


def _md_escape_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _markdown(doc: _Doc) -> str:
    out: list[str] = []
    for block in doc.blocks:
        kind = block[0]
        if kind == "h":
            out.append("#" * block[1] + " " + block[2])
        elif kind == "p":
            out.append(block[1])
        elif kind == "ul":
            out.append("\n".join(f"- {item}" for item in block[1]))
        elif kind == "table":
            header, rows = block[1], block[2]
            lines = ["| " + " | ".join(_md_escape_cell(h) for h in header) + " |",
                     "|" + "|".join("---" for _ in header) + "|"]
            lines += ["| " + " | ".join(_md_escape_cell(c) for c in r) + " |" for r in rows]
            out.append("\n".join(lines))
        elif kind == "img":
            out.append(f"![{block[2]}]({block[1]})\n\n*{block[2]}*")
    return "\n\n".join(out) + "\n"


def _inline_html(text: str) -> str:
    """Escapes text and turns the few Markdown marks used here (**bold**,
    `code`) into HTML."""
    escaped = html.escape(text)
    parts = escaped.split("**")
    escaped = "".join(f"<strong>{p}</strong>" if i % 2 else p for i, p in enumerate(parts))
    parts = escaped.split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))


_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 60rem; margin: 2rem auto;
       padding: 0 1rem; color: #222; line-height: 1.45; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.3rem; margin-top: 2rem; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.6rem; text-align: left; }
th { background: #f3f3f3; }
figure { margin: 1rem 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.85rem; color: #555; }
code { background: #f5f5f5; padding: 0 0.2rem; }
"""


def _html(doc: _Doc, title: str) -> str:
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           f"<title>{html.escape(title)}</title>", f"<style>{_CSS}</style>", "</head>", "<body>"]
    for block in doc.blocks:
        kind = block[0]
        if kind == "h":
            out.append(f"<h{block[1]}>{_inline_html(block[2])}</h{block[1]}>")
        elif kind == "p":
            out.append(f"<p>{_inline_html(block[1])}</p>")
        elif kind == "ul":
            out.append("<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in block[1]) + "</ul>")
        elif kind == "table":
            header, rows = block[1], block[2]
            out.append("<table><thead><tr>" + "".join(f"<th>{_inline_html(h)}</th>" for h in header)
                       + "</tr></thead><tbody>")
            out += ["<tr>" + "".join(f"<td>{_inline_html(c)}</td>" for c in r) + "</tr>" for r in rows]
            out.append("</tbody></table>")
        elif kind == "img":
            out.append(f'<figure><img src="{html.escape(block[1])}" alt="{html.escape(block[2])}">'
                       f"<figcaption>{_inline_html(block[2])}</figcaption></figure>")
    out += ["</body>", "</html>"]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------
# Opening and checking the result


def _open(path: Path) -> xr.Dataset:
    from ..running.results import open_result

    if not path.is_file():
        raise ValueError(f"RESULT = {os.fspath(path)!r}: no such result file")
    try:
        _verify(path)  # before xarray: its dimension lookup can crawl over a damaged file
        ds = open_result(path)  # a staging or damaged file: open_result's own message
    except ValueError:
        raise
    except Exception as e:  # anything else xarray or h5py raise
        raise ValueError(f"{os.fspath(path)}: not a readable result file ({type(e).__name__}: {e})") from None
    missing = [name for name in _REQUIRED if name not in ds.variables]
    if missing or "case_toml" not in ds.attrs:
        ds.close()
        what = f"variables {', '.join(missing)}" if missing else "the case_toml attribute"
        raise ValueError(f"{os.fspath(path)}: not a drillstring result file (no {what})")
    if ds.sizes["time_probe"] < 2:
        ds.close()
        raise ValueError(f"{os.fspath(path)}: the result holds {ds.sizes['time_probe']} probe sample(s); "
                         "a report needs a run with samples")
    return ds


def _verify(path: Path) -> None:
    """Every value the report reads passes its chunk checksums
    (:meth:`ResultFile.verify`); a file with no checkpoint (not written by
    a run) is left to the checks that follow."""
    from ..running.results import ResultFile, check_readable

    check_readable(path)
    with ResultFile(path, None, (), {}, mode="r") as f:
        try:
            cp = f.read_checkpoint()
        except (ValueError, KeyError, OSError, RuntimeError):
            return
        f.verify(cp)


# --------------------------------------------------------------------------
# The report


def make_report(result_path: str | os.PathLike[str], out_dir: str | os.PathLike[str] | None = None, *,
                settle: float | None = None, window: float | None = None,
                title: str | None = None) -> Path:
    """Writes the standard figures, ``report.md`` and ``report.html`` of a
    result file.

    Args:
        result_path: a result file of :func:`drillstring.simulate` (NetCDF).
        out_dir: directory to write into (created if needed); default: next
            to the result, its name without the suffix plus ``-report``.
        settle, window: GRMS settling time and window, s; default the paper's
            60 s and 10 s, or for a run shorter than 70 s its first half and
            a sixth of the rest (see :func:`drillstring.metrics.grms_windows`). The spectra
            use the same settling time.
        title: heading of the report (default: the file name).

    Returns:
        Path of ``report.md``.

    Raises:
        ValueError: the file is missing, unreadable, not a drillstring result
            or holds no samples.

    A part that cannot be computed (e.g. GRMS of a run too short for one
    window) is reported as such in the page; warnings raised while the report
    is made (e.g. on an incomplete file) become one-line notes at its end;
    the rest of the report is still written.
    """
    path = Path(result_path)
    out = Path(out_dir) if out_dir is not None else path.with_name(path.stem + "-report")
    ds = _open(path)  # read lazily: only the variables used are loaded
    try:
        out.mkdir(parents=True, exist_ok=True)
        doc = _Doc()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            _write(doc, ds, path, out, settle, window, title or path.name)
        for w in caught:
            doc.note(f"{w.category.__name__}: {str(w.message).splitlines()[0]}")
        if doc.notes:
            doc.h(2, "Notes")
            doc.items(doc.notes)
    finally:
        ds.close()
    md_path = out / "report.md"
    md_path.write_text(_markdown(doc), encoding="utf-8")
    (out / "report.html").write_text(_html(doc, title or f"drillstring report: {path.name}"), encoding="utf-8")
    return md_path


def _figure(doc: _Doc, out: Path, name: str, caption: str, draw: Callable[[Path], Any]) -> None:
    target = out / name
    try:
        draw(target)
    except Exception as e:  # a figure that fails must not lose the report
        doc.problem(f"figure {name}", e)
        if os.environ.get("DRILLSTRING_REPORT_DEBUG"):
            traceback.print_exc()
        return
    doc.image(name, caption)


def _attempt(doc: _Doc, what: str, fn: Callable[[], None]) -> None:
    try:
        fn()
    except Exception as e:
        doc.problem(what, e)
        if os.environ.get("DRILLSTRING_REPORT_DEBUG"):
            traceback.print_exc()


def _fmt(value: float, digits: int = 4) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def _probe_name(d: float) -> str:
    return f"{d:g} m"


def _write(doc: _Doc, ds: xr.Dataset, path: Path, out: Path, settle_arg: float | None,
           window_arg: float | None, title: str) -> None:
    case = ds.drillstring.case
    attrs = ds.attrs
    t = np.asarray(ds["time_probe"].values, dtype=float)
    t0 = float(t[0])
    duration = float(t[-1] - t[0])
    dt = float(np.median(np.diff(t)))
    length = case.length
    probes = [float(d) for d in ds["probe"].values]
    late = t >= t0 + 0.5 * duration
    settle, window, adapted = metrics.grms_windows(duration, settle_arg, window_arg)

    # -- header ----------------------------------------------------------
    doc.h(1, f"drillstring report: {title}")
    status = str(attrs.get("status", "unknown"))
    doc.p(f"Result `{path.name}`: status **{status}**, {_fmt(float(attrs.get('simulated_time', t[-1])))} s "
          f"simulated of {_fmt(float(attrs.get('duration', float('nan'))))} s; written by drillstring "
          f"{attrs.get('drillstring_version', '?')} ({attrs.get('git_hash', '?')}), report by drillstring "
          f"{__version__}.")
    if status == "failed" and attrs.get("failure"):
        doc.p(f"**The run failed:** {attrs['failure']}")
    if status != "complete":
        doc.p(f"**The run is not complete (status {status}); the numbers below cover the "
              f"{_fmt(duration)} s it holds.**")
    solver_rows = [
        ["wall time", f"{_fmt(float(attrs.get('wall_time', float('nan'))))} s"],
        ["steps accepted / rejected", f"{attrs.get('solver_accepted', '?')} / {attrs.get('solver_rejected', '?')}"],
        ["largest ‖q‖ − 1 drift", _fmt(float(attrs.get("solver_max_quat_drift", float("nan"))), 3)],
        ["largest compatibility residual", _fmt(float(attrs.get("solver_max_compat_residual", float("nan"))), 3)],
        ["probe / snapshot rate", f"{_fmt(1.0 / dt)} Hz / {_fmt(float(attrs.get('snapshot_rate', float('nan'))))} Hz"],
    ]
    doc.table(["run", "value"], solver_rows)

    # -- operating point -------------------------------------------------
    doc.h(2, "Operating point")
    hook_rest = ds.drillstring.grid.static_hook_load
    s_np = plots.neutral_point(ds)
    np_text = ("none (the static axial force does not change sign)" if s_np is None
               else f"{length - s_np:.1f} m above the bit (s = {s_np:.1f} m)")
    bit_rpm_late = float(np.mean(ds["bit_rpm"].values[late]))
    rows = [
        ["rotary speed", f"{case.rpm:g} rpm (f_rot = {case.rpm / 60:.4g} Hz)"],
        ["weight on bit", f"{case.wob_kN:g} kN"],
        ["bit torque", _bit_torque_text(case)],
        ["start-up ramp", f"{case.numerics.t_ramp:g} s"],
        ["hole diameter", f"{case.hole_diameter * 1e3:.1f} mm"],
        ["string length", f"{length:.2f} m"],
        ["static neutral point", np_text],
        ["mean bit speed, second half", f"{bit_rpm_late:.1f} rpm"],
        ["stick–slip, second half", _stick_slip_text(ds["bit_rpm"].values[late], dt)],
        ["probes", ", ".join(f"{d:g}" for d in probes) + " m above the bit"],
    ]
    doc.table(["quantity", "value"], rows)
    from ..formulas import backward_whirl_frequency

    section_rows = []
    for sec in case.sections:
        clearance = (case.hole_diameter - sec.od) / 2
        fbw = (backward_whirl_frequency(case.rpm, sec.od, case.hole_diameter)
               if clearance > case.contact.min_clearance and case.rpm > 0 else float("nan"))
        section_rows.append([sec.name, f"{sec.length:g}", f"{sec.od * 1e3:.1f}", f"{sec.id * 1e3:.1f}",
                             f"{clearance * 1e3:.2f}", _fmt(fbw)])
    for k, st in enumerate(case.stabilizers):
        clearance = (case.hole_diameter - st.od) / 2
        fbw = backward_whirl_frequency(case.rpm, st.od, case.hole_diameter) if case.rpm > 0 else float("nan")
        section_rows.append([f"stabilizer {k + 1} (centre {st.distance_from_bit:g} m above the bit)",
                             f"{st.length:g}", f"{st.od * 1e3:.1f}", "–", f"{clearance * 1e3:.2f}", _fmt(fbw)])
    doc.table(["section (top to bottom)", "length m", "OD mm", "ID mm", "clearance mm", "f_bw Hz"], section_rows)
    doc.p("f_bw = f_rot r_o/(r_w − r_o): pure-rolling backward-whirl frequency (no slip at the wall).")

    # -- well path and wall contact --------------------------------------
    if not case.well.is_vertical:
        doc.h(2, "Well path")
        summary = case.well.trajectory(case.length).summary()
        doc.table(["trajectory", "value"], [
            ["survey stations", f"{len(case.well.survey)}"],
            ["total depth", f"{summary['total_depth']:.1f} m MD"],
            ["true vertical depth", f"{summary['tvd']:.1f} m"],
            ["horizontal displacement", f"{summary['horizontal_displacement']:.1f} m"],
            ["largest inclination", f"{summary['max_inclination']:.1f}°"],
            ["largest dogleg severity", f"{summary['max_dogleg_severity']:.2f}°/30 m"],
        ])
        doc.p("The run started from the string laid along the well and settled at rest on its walls "
              "(docs/model.md, \"Well paths\"); lateral positions are offsets from the hole axis in its "
              "transported frame. In the whirl table, \"helical buckling\" (a sustained contact that "
              "hardly revolves) includes a section lying on the low side of an inclined stretch.")
        _figure(doc, out, "trajectory.png", "Well path with the string, coloured by its mean contact force "
                "in the second half of the run, and the soft-string axial force and torque.",
                lambda p: plots.trajectory(case, result=ds, path=p))

    def wall() -> None:

        along = metrics.wall_contact_along(ds)
        intervals = metrics.contact_intervals(along, share=0.5)
        doc.h(2, "Where the string touches the wall")
        doc.p(f"From the {along.attrs['snapshots']} snapshots from t = {_fmt(float(along.attrs['start']))} s: "
              "stretches on the wall at least half of the time, with their mean contact force per length.")
        rows = [[f"{a:.1f}–{b:.1f}", f"{length - b:.1f}–{length - a:.1f}", _fmt(force)]
                for a, b, force in intervals]
        doc.table(["MD from the surface (m)", "above the bit (m)", "mean contact force (N/m)"],
                  rows or [["none", "–", "–"]])

    _attempt(doc, "the wall-contact table", wall)
    _figure(doc, out, "contact_along.png", "Mean contact force per length along the string and the share of the "
            "time on the wall, with the soft-string contact force (rotating on bottom).",
            lambda p: plots.contact_along_path(ds, path=p))

    # -- surface ---------------------------------------------------------
    doc.h(2, "Hook load and surface torque")
    hook = ds["hook_load"].values[late] / 1e3
    torque = ds["surface_torque"].values[late] / 1e3
    doc.table(["second half of the run", "mean", "min", "max"], [
        ["hook load (kN)", _fmt(float(hook.mean())), _fmt(float(hook.min())), _fmt(float(hook.max()))],
        ["surface torque (kN·m)", _fmt(float(torque.mean())), _fmt(float(torque.min())), _fmt(float(torque.max()))],
    ])
    doc.p(f"Hook load at rest (static state, buoyed weight − WOB): {hook_rest / 1e3:.1f} kN.")
    _figure(doc, out, "surface.png", "Hook load, surface torque and bit speed.",
            lambda p: plots.probe_series(ds, ("hook_load", "surface_torque", "bit_rpm"), path=p))
    if case.bit.torque_law == "cutting" and "wob" in ds:
        # The rock's side: the WOB the bit carries (the set one unless the
        # hook load is held) and what it cuts.
        wob = ds["wob"].values[late] / 1e3
        rop = float(np.mean(ds["depth_of_cut"].values[late] * ds["bit_rpm"].values[late] / 60.0)) * 3600.0
        doc.p(f"On the bit, second half: WOB {_fmt(float(wob.mean()))} kN (min {_fmt(float(wob.min()))}, max "
              f"{_fmt(float(wob.max()))}; off bottom {100 * float(np.mean(wob <= 0)):.0f} % of the time), rate of "
              f"penetration {rop:.1f} m/h.")
        _figure(doc, out, "bit_rock.png", "WOB on the bit and depth of cut (cutting law).",
                lambda p: plots.probe_series(ds, ("wob", "depth_of_cut", "bit_rpm"), path=p))

    # -- whirl -----------------------------------------------------------
    doc.h(2, "Whirl")
    w_settle, w_window = _whirl_windows(duration, case.numerics.t_ramp)

    def whirl() -> None:

        modes = metrics.whirl_modes(ds, window=w_window, settle=w_settle)
        doc.p(f"Mode of each probe in windows of {_fmt(w_window)} s from t = {_fmt(t0 + w_settle)} s "
              "(`drillstring.metrics.whirl_modes`; criteria in docs/metrics.md). v_t > 0 is backward "
              "whirl; the contact share is the fraction of samples with R ≥ {metrics.CONTACT_R:g}.")
        header = (["window (s)"] + [f"{_probe_name(float(d))} above bit" for d in modes["probe"].values]
                  + ["wall contact along the string (snapshots)"])
        # The probes see two points; the snapshots see where else the string touches.
        snap_t = np.asarray(ds["time"].values, dtype=float)
        force = np.asarray(ds["contact_force"].values)  # read once
        above = length - np.asarray(ds["s"].values, dtype=float)
        rows = []
        for w in range(modes.sizes["window"]):
            a, b = float(modes["window_start"].values[w]), float(modes["window_end"].values[w])
            row = [f"{a:.4g}–{b:.4g}"]
            for k in range(modes.sizes["probe"]):
                share = float(modes["contact_share"].values[w, k])
                row.append(f"{modes['mode'].values[w, k]} ({share * 100:.0f} % contact)")
            inside = np.flatnonzero((snap_t >= a) & (snap_t < b))
            touching = (force[inside] > 0) if inside.size else np.zeros((0, above.size), bool)
            if touching.size and touching.any():
                where = above[touching.any(axis=0)]
                row.append(f"{touching.sum(axis=1).mean():.0f} nodes on average, "
                           f"{where.min():.0f}–{where.max():.0f} m above the bit")
            else:
                row.append("none" if inside.size else "–")
            rows.append(row)
        doc.table(header, rows)

    _attempt(doc, "the whirl table", whirl)
    _figure(doc, out, "vt_map.png", "Revolution speed v_t along the string (> 0 backward whirl); "
            "dashed: static neutral point.", lambda p: plots.vt_map(ds, path=p))
    if length > 1500.0:
        _figure(doc, out, "vt_map_lower.png", "v_t of the lower 1000 m.",
                lambda p: plots.vt_map(ds, lower=1000.0, y="above_bit", path=p))
    for d in probes:
        _figure(doc, out, f"orbit_{d:g}m.png", f"Orbit {d:g} m above the bit in the clearance circle, "
                "seen from above.", lambda p, d=d: plots.orbit(ds, d, path=p))
    _figure(doc, out, "probes.png", "Probe series: centroid X, Y, deviation ratio R, slip and v_t.",
            lambda p: plots.probe_series(ds, ("probe_x", "probe_y", "probe_R", "probe_slip", "probe_vt"), path=p))

    # -- GRMS ------------------------------------------------------------
    doc.h(2, "Lateral vibration (GRMS)")
    if adapted:
        doc.p(f"**The run ({_fmt(duration)} s) is shorter than the paper's settling time + one window "
              f"({metrics.PAPER_SETTLE:g} s + {metrics.PAPER_WINDOW:g} s): GRMS here uses settle = {_fmt(settle)} s (the "
              f"first half of the run) and windows of {_fmt(window)} s (a sixth of the rest). Values are not "
              "comparable with the paper's.**")
    else:
        doc.p(f"GRMS: RMS of a_r/g over windows of {_fmt(window)} s after {_fmt(settle)} s; the metric is the "
              "largest window.")

    def grms() -> None:

        paper = metrics.bha_grms(ds, depth_range=(0.0, length), window=window, settle=settle)
        sensor = (metrics.bha_grms(ds, depth_range=(0.0, length), window=window, settle=settle,
                                   variable="probe_ar_sensor") if "probe_ar_sensor" in ds else None)
        rows = []
        for k, d in enumerate(paper["probe"].values):
            g = paper["grms"].values[:, k]
            kw = int(np.nanargmax(g)) if np.isfinite(g).any() else 0
            rows.append([f"{float(d):g}", _fmt(float(paper["max_grms"].values[k])),
                         _fmt(float(sensor["max_grms"].values[k])) if sensor is not None else "–",
                         f"{float(paper['window_start'].values[kw]):.4g}–{float(paper['window_end'].values[kw]):.4g}",
                         str(paper.sizes["window"])])
        doc.table(["probe (m above bit)", "GRMS a_r (g)", "GRMS sensor (g)", "largest window (s)", "windows"],
                  rows)
        doc.p(f"Largest: {_fmt(float(paper['overall_max_grms']))} g at the probe "
              f"{float(paper['overall_max_probe']):g} m above the bit. a_r is Eq. 33 (the paper's); the "
              "sensor column is what an accelerometer fixed in the collar reads (with Ω×v).")

    _attempt(doc, "the GRMS table", grms)
    lower = min(1000.0, length)
    _figure(doc, out, "ar_map.png", f"Lateral acceleration a_r of the lower {lower:g} m.",
            lambda p: plots.ar_map(ds, lower=lower, path=p))

    # -- bending stress --------------------------------------------------
    doc.h(2, "Bending stress")

    def bending() -> None:
        times = np.asarray(ds["time"].values, dtype=float)
        sigma = np.asarray(ds["sigma_b"].values, dtype=float)
        if not times.size:
            doc.p("The result holds no snapshots.")
            return
        after = times >= t0 + settle
        if not after.any():
            after = np.ones(times.size, bool)
        s_nodes = np.asarray(ds["s"].values, dtype=float)
        rows = []
        for label, sel in (("after settling", after), ("whole run", np.ones(times.size, bool))):
            part = sigma[sel]
            if not np.isfinite(part).any():
                continue
            i, j = np.unravel_index(int(np.nanargmax(part)), part.shape)
            above = float(s_nodes[-1] - s_nodes[j])
            rows.append([f"{label} (t ≥ {times[sel][0]:.4g} s)" if label != "whole run" else label,
                         f"{part[i, j] / 1e6:.4g}", f"{times[sel][i]:.4g}", f"{s_nodes[j]:.1f}", f"{above:.1f}",
                         _where(case, above)])
        doc.table(["largest σ_b in the snapshots", "σ_b (MPa)", "at t (s)", "s from surface (m)",
                   "above bit (m)", "in"], rows)
        probe_rows = []
        pt_after = t >= t0 + settle
        for k, d in enumerate(probes):
            vals = ds["probe_sigma_b"].values[pt_after, k] if "probe_sigma_b" in ds else np.array([np.nan])
            probe_rows.append([f"{d:g}", _fmt(float(np.nanmax(vals)) / 1e6 if np.isfinite(vals).any() else math.nan)])
        doc.table(["probe (m above bit)", f"largest σ_b after {_fmt(settle)} s (MPa)"], probe_rows)

    _attempt(doc, "the bending-stress table", bending)
    _figure(doc, out, "sigma_b_map.png", "Bending stress σ_b along the string.",
            lambda p: plots.sigma_b_map(ds, path=p))
    _figure(doc, out, "r_map.png", "Lateral deviation ratio R along the string (1 = at the wall).",
            lambda p: plots.r_map(ds, path=p))

    # -- frequencies -----------------------------------------------------
    doc.h(2, "Frequencies")

    def frequencies() -> None:

        sel = t >= t0 + settle
        n = int(sel.sum())
        doc.p(f"Dominant frequency of the energy spectral density of the centroid displacement at each probe, "
              f"t ≥ {_fmt(t0 + settle)} s ({n} samples, resolution {_fmt(1.0 / (n * dt), 3)} Hz; peaks below "
              f"two bins are ignored), next to the reference frequencies of the case.")
        refs_all = plots.theoretical_frequencies(case)
        rows = []
        for k, d in enumerate(probes):
            refs = plots.theoretical_frequencies(case, d)
            for name in ("probe_x", "probe_y"):
                signal = np.asarray(ds[name].values[sel, k], dtype=float)
                f_dom = float(metrics.dominant_frequency(signal, dt, fmin=2.0 / (n * dt)))
                peak = plots.is_peak(*metrics.esd(signal, dt), f_dom)
                nearest = min(refs, key=lambda r: abs(math.log(f_dom / r[1])) if f_dom > 0 and r[1] > 0 else math.inf)
                rel = (f_dom / nearest[1] - 1.0) * 100 if nearest[1] > 0 else math.nan
                rows.append([f"{d:g}", name.removeprefix("probe_").upper(),
                             _fmt(f_dom) if peak else f"{_fmt(f_dom)} (no peak: largest bin)",
                             _fmt(f_dom / (case.rpm / 60.0)) if case.rpm > 0 else "–",
                             f"{nearest[0]} = {nearest[1]:.4g} Hz", f"{rel:+.1f} %" if math.isfinite(rel) else "–"])
        doc.table(["probe (m above bit)", "signal", "f_dom (Hz)", "f_dom / f_rot", "nearest reference",
                   "difference"], rows)
        resolution = 1.0 / (n * dt)
        positive = [v for _, v in refs_all if v > 0]
        if positive and resolution > 0.5 * min(positive):
            doc.p(f"**The frequency resolution ({_fmt(resolution, 3)} Hz) is coarser than half the lowest "
                  f"reference frequency ({_fmt(min(positive), 3)} Hz): the signal is too short to separate "
                  "them; run longer.**")
        ref_rows = [[label, f"{value:.4g}"] for label, value in refs_all]
        for d in probes:
            for label, value in plots.theoretical_frequencies(case, d):
                if all(label != r[0] for r in ref_rows):
                    ref_rows.append([label, f"{value:.4g}"])
        doc.table(["reference", "Hz"], ref_rows)

    _attempt(doc, "the frequency table", frequencies)
    for d in probes:
        _figure(doc, out, f"esd_{d:g}m.png", f"Energy spectral density of Y {d:g} m above the bit.",
                lambda p, d=d: plots.esd_plot(ds, d, settle=t0 + settle, path=p))

    # -- shape -----------------------------------------------------------
    doc.h(2, "Shape")
    _figure(doc, out, "centerline_3d.png", "Centre line at the last snapshot, lateral scale exaggerated.",
            lambda p: plots.centerline_3d(ds, path=p))
    if doc.problems:
        doc.h(2, "Problems")
        doc.items(doc.problems)


def _where(case: Any, above_bit: float) -> str:
    """Name of the section (or stabilizer) at ``above_bit`` m above the bit."""
    for k, st in enumerate(case.stabilizers):
        if abs(above_bit - st.distance_from_bit) <= st.length / 2 + 1e-9:
            return f"stabilizer {k + 1}"
    return plots._section_at(case, above_bit).name
