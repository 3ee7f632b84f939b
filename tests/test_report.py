"""drillstring.report and `drillstring report` on a real (short) result:
files written, numbers in the page, the short-run GRMS note, exit codes."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest
import xarray as xr

import drillstring as ds
from drillstring import metrics
from drillstring.analysis.metrics import grms_windows
from drillstring.output.report import make_report

FIGURES = ("vt_map.png", "ar_map.png", "sigma_b_map.png", "r_map.png", "probes.png", "surface.png",
           "orbit_3m.png", "orbit_10m.png", "esd_3m.png", "esd_10m.png", "centerline_3d.png")
MIN_PIXEL_STD = 0.05


@pytest.fixture(scope="module")
def report(short_result, tmp_path_factory):
    """(path of report.md, its text, the output directory) for the short run,
    written where make_report puts it without out_dir: next to the result
    (a copy, run1.nc), in its stem + "-report" (one render for all the tests
    of this report)."""
    copy = tmp_path_factory.mktemp("report") / "run1.nc"
    shutil.copy(short_result, copy)
    md = make_report(copy)
    return md, md.read_text(encoding="utf-8"), md.parent


def drillstring(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True, text=True,
                          timeout=300, check=False)


def test_grms_windows_paper_or_adapted():
    """The paper's 60 s settle and 10 s windows from 70 s of run on; a
    shorter run settles for its first half and cuts the rest into six
    windows, flagged as adapted; given values are kept."""
    assert grms_windows(100.0) == (60.0, 10.0, False)
    assert grms_windows(70.0) == (60.0, 10.0, False)
    assert grms_windows(30.0) == (15.0, 2.5, True)
    assert grms_windows(0.3, settle=0.1, window=0.05) == (0.1, 0.05, False)


def test_report_writes_markdown_html_and_figures(report):
    """report.md and report.html exist; every standard figure is a PNG whose
    pixels vary (not blank), and every image the page links exists; no part
    of the report failed (no "Problems" section)."""
    md, text, out = report
    assert md == out / "report.md" and md.is_file() and (out / "report.html").is_file()
    for name in FIGURES:
        image = matplotlib.image.imread(out / name)
        assert float(np.std(image[..., :3])) > MIN_PIXEL_STD, name
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert set(FIGURES) <= set(linked)
    assert all((out / name).is_file() for name in linked)
    assert "Problems" not in text and "could not be made" not in text


def test_report_states_the_operating_point_and_loads(report, short_result):
    """The page gives rotary speed, WOB and bit torque of the case, the
    static neutral point, and the hook load and surface torque means over the
    second half as in the result."""
    _, text, _ = report
    assert "| rotary speed | 100 rpm (f_rot = 1.667 Hz) |" in text
    assert "| weight on bit | 70 kN |" in text
    assert "| bit torque | 3000 N·m |" in text
    assert re.search(r"static neutral point \| 5[12]\.\d m above the bit", text)
    with ds.open_result(short_result) as r:
        t = r.time_probe.values
        late = t >= 0.5 * t[-1]
        hook = r.hook_load.values[late].mean() / 1e3
        torque = r.surface_torque.values[late].mean() / 1e3
    assert f"| hook load (kN) | {hook:.4g} |" in text
    assert f"| surface torque (kN·m) | {torque:.4g} |" in text


def test_report_whirl_table_matches_metrics(report, short_result):
    """The whirl table has one column per probe and one row per window of
    metrics.whirl_modes (settled after the 0.01 s ramp, six windows), each
    cell a mode of metrics.MODES."""
    _, text, _ = report
    assert "| window (s) | 3 m above bit | 10 m above bit |" in text
    modes = metrics.whirl_modes(short_result, window=(0.3 - 0.01) / 6, settle=0.01)
    rows = [line for line in text.splitlines() if re.match(r"\| 0\.\d+–0\.\d+ \| ", line)]
    whirl_rows = [r for r in rows if "contact)" in r]
    assert len(whirl_rows) == modes.sizes["window"] == 6
    for w, line in enumerate(whirl_rows):
        cells = [c.strip() for c in line.strip("|").split("|")]
        for k in range(2):
            mode = cells[1 + k].rsplit(" (", 1)[0]
            assert mode in metrics.MODES and mode == modes["mode"].values[w, k]


def test_report_grms_is_adapted_for_a_short_run(report, short_result):
    """0.3 s is shorter than 60 s + 10 s: the page says so and gives the
    settle (0.15 s) and window (0.025 s) used; the GRMS of each probe is
    metrics.max_grms with those."""
    _, text, _ = report
    assert "shorter than the paper's settling time + one window" in text
    assert "settle = 0.15 s" in text and "windows of 0.025 s" in text
    with ds.open_result(short_result) as r:
        dt = float(np.median(np.diff(r.time_probe.values)))
        for k, d in enumerate(r.probe.values):
            g = metrics.max_grms(r.probe_ar.values[:, k], dt, window=0.025, settle=0.15)
            assert f"| {d:g} | {g:.4g} |" in text


def test_report_largest_bending_stress_and_frequencies(report, short_result):
    """The largest σ_b of the snapshots (whole run) is given in MPa with its
    place; the frequency table compares with f_rot and the collar's f_bw."""
    _, text, _ = report
    with ds.open_result(short_result) as r:
        sigma = r.sigma_b.values
    assert f"| whole run | {np.nanmax(sigma) / 1e6:.4g} |" in text
    assert "| f_rot | 1.667 |" in text and "| f_bw drill collar | 4.667 |" in text
    assert "nearest reference" in text


def test_report_html_has_the_same_content(report):
    """report.html is a standalone page with the tables and images of the
    Markdown (headings, a table per section, the figures)."""
    _, text, out = report
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and "</html>" in page
    separators = [line for line in text.splitlines() if line.startswith("|---")]
    assert page.count("<table>") == len(separators) >= 8
    for name in FIGURES:
        assert f'<img src="{name}"' in page
    assert "<h2>Whirl</h2>" in page and "100 rpm (f_rot = 1.667 Hz)" in page


def test_report_default_directory_and_bad_files(report, tmp_path):
    """Without out_dir the report goes next to the result, named after its
    stem + "-report" (the fixture's report, made so); a missing file, a
    non-NetCDF file and a NetCDF file that is not a drillstring result are
    ValueErrors naming the file."""
    md = report[0]
    assert md.parent.name == "run1-report" and (md.parent.parent / "run1.nc").is_file() and md.is_file()
    with pytest.raises(ValueError, match="no-such.nc"):
        make_report(tmp_path / "no-such.nc")
    junk = tmp_path / "junk.nc"
    junk.write_text("not a result")
    with pytest.raises(ValueError, match="junk.nc"):
        make_report(junk)
    other = tmp_path / "other.nc"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(other, engine="h5netcdf")
    with pytest.raises(ValueError, match="not a drillstring result"):
        make_report(other)
    assert not (tmp_path / "junk-report").exists()


def test_cli_report(short_result, tmp_path):
    """`drillstring report RESULT --out DIR --quiet` exits 0, prints nothing
    and writes the report (the default directory, RESULT-stem-report next
    to the file, is make_report's own, tested above: one report rendered
    here, not two); a missing file or a non-result exits 2 with a message
    naming it, no traceback."""
    out = tmp_path / "rep"
    done = drillstring("report", str(short_result), "--out", str(out), "--quiet")
    assert done.returncode == 0 and done.stdout == "", done.stderr
    assert (out / "report.md").is_file() and (out / "report.html").is_file() and (out / "vt_map.png").is_file()
    done = drillstring("report", str(tmp_path / "missing.nc"))
    assert done.returncode == 2 and "missing.nc" in done.stderr and "Traceback" not in done.stderr
    junk = tmp_path / "junk.nc"
    junk.write_text("not a result")
    done = drillstring("report", str(junk))
    assert done.returncode == 2 and "junk.nc" in done.stderr and "Traceback" not in done.stderr
    assert drillstring("report", "--help").returncode == 0


@pytest.fixture(scope="module")
def rolling_whirl_result(tmp_path_factory):
    """A synthetic result file of the short string, 80 s long: every probe
    (3 m and 10 m above the bit, in the collar) rolls backward on the wall at
    the collar's pure-rolling frequency f_bw = f_rot·od/(hole − od): centroid
    on the clearance circle r_c, turning anticlockwise seen from above
    (v_t > 0), no slip, spin 100 rpm. Snapshots at 2 Hz, probes at 200 Hz."""
    case = ds.presets.short_string()
    solver = ds.Solver(case)
    s = solver.s_nodes
    clearance = solver.node_properties()["clearance"]
    f_bw = 100.0 / 60.0 * 0.1778 / (0.2413 - 0.1778)
    t_probe = np.arange(0.0, 80.0 + 1e-9, 1 / 200.0)
    t_snap = np.arange(0.0, 80.0 + 1e-9, 0.5)
    probes = np.array([3.0, 10.0])
    nodes = np.array([int(np.argmin(np.abs(s - (s[-1] - d)))) for d in probes])
    r_c = clearance[nodes]
    phase = 2 * np.pi * f_bw * t_probe[:, None]
    n_t, n_p = t_probe.size, probes.size
    omega_w = 2 * np.pi * f_bw
    probe = {
        "probe_x": r_c * np.cos(phase), "probe_y": r_c * np.sin(phase),
        "probe_vt": np.broadcast_to(r_c * omega_w, (n_t, n_p)).copy(),
        "probe_ar": np.broadcast_to(r_c * omega_w**2, (n_t, n_p)).copy(),
        "probe_ar_sensor": np.broadcast_to(r_c * omega_w**2, (n_t, n_p)).copy(),
        "probe_sigma_b": np.full((n_t, n_p), 20e6), "probe_R": np.ones((n_t, n_p)),
        "probe_slip": np.zeros((n_t, n_p)), "probe_rpm": np.full((n_t, n_p), 100.0),
        "probe_axial_force": np.full((n_t, n_p), -60e3), "probe_torque": np.full((n_t, n_p), 3e3),
    }
    snap_phase = 2 * np.pi * f_bw * t_snap[:, None]
    sigma = np.broadcast_to(10e6 * (s / s[-1]), (t_snap.size, s.size)).copy()
    sigma[-1, 150] = 55e6  # the largest bending stress: last snapshot, node 150
    snap = {
        "x": clearance * np.cos(snap_phase), "y": clearance * np.sin(snap_phase),
        "vt": np.broadcast_to(clearance * omega_w, (t_snap.size, s.size)).copy(),
        "ar": np.broadcast_to(clearance * omega_w**2, (t_snap.size, s.size)).copy(),
        "ar_sensor": np.broadcast_to(clearance * omega_w**2, (t_snap.size, s.size)).copy(),
        "sigma_b": sigma, "R": np.where(clearance > 1e-4, 1.0, np.nan) * np.ones((t_snap.size, 1)),
        "slip": np.zeros((t_snap.size, s.size)), "contact_force": np.zeros((t_snap.size, s.size)),
        "friction_state": np.full((t_snap.size, s.size), 2, dtype=np.int8),
    }
    data = {k: (("time_probe", "probe"), v) for k, v in probe.items()}
    data.update({k: (("time", "s"), v) for k, v in snap.items()})
    data.update({"hook_load": ("time_probe", np.full(n_t, 130e3)),
                 "surface_torque": ("time_probe", np.full(n_t, 7e3)),
                 "bit_rpm": ("time_probe", np.full(n_t, 100.0))})
    result = xr.Dataset(
        data,
        coords={"time_probe": t_probe, "time": t_snap, "s": s, "probe": probes,
                "probe_s": ("probe", s[nodes]), "probe_node": ("probe", nodes)},
        attrs={"case_toml": ds.dumps_case(case), "rpm": 100.0, "wob_kN": 70.0, "status": "complete",
               "duration": 80.0, "simulated_time": 80.0, "wall_time": 1.0, "snapshot_rate": 2.0,
               "solver_accepted": 1, "solver_rejected": 0, "drillstring_version": ds.__version__,
               "git_hash": "synthetic"},
    )
    path = tmp_path_factory.mktemp("synthetic") / "rolling.nc"
    result.to_netcdf(path, engine="h5netcdf")
    return path, f_bw


def test_report_on_a_long_rolling_backward_whirl(rolling_whirl_result, tmp_path):
    """End to end with known answers: an 80 s run takes the paper's GRMS
    windows (no short-run note); every whirl window of both probes is
    "backward whirl (rolling)" in full contact; the dominant frequency of X
    and Y is f_bw of the collar (to the 0.05 Hz resolution of 20 s) and is
    named as the nearest reference; GRMS is r_c ω²/g; the largest σ_b is the
    planted 55 MPa at the last snapshot, node 150."""
    path, f_bw = rolling_whirl_result
    text = make_report(path, tmp_path / "rep").read_text(encoding="utf-8")
    assert "shorter than the paper's" not in text
    assert "windows of 10 s after 60 s" in text
    whirl_rows = [line for line in text.splitlines() if "contact)" in line]
    assert len(whirl_rows) == 7  # (80 − 5 s ramp) // 10 s windows
    assert all(line.count("backward whirl (rolling) (100 % contact)") == 2 for line in whirl_rows)
    freq_rows = [line for line in text.splitlines() if re.match(r"\| (3|10) \| [XY] \| ", line)]
    assert len(freq_rows) == 4
    for line in freq_rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert float(cells[2]) == pytest.approx(f_bw, abs=0.05)
        assert cells[4].startswith("f_bw drill collar")
    g = 0.03175 * (2 * np.pi * f_bw) ** 2 / metrics.G
    assert f"| 3 | {g:.4g} | {g:.4g} |" in text
    s150 = ds.Solver(ds.presets.short_string()).s_nodes[150]
    assert f"| 55 | 80 | {s150:.1f} |" in text
