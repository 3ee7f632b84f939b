"""drillstring.plots on a real (short) result: every figure renders, shows
the data it claims to, and follows the sign and scale conventions of
docs/model.md (v_t > 0 backward whirl, colour scale centred on zero,
clearance circle of the probe's r_c)."""

from __future__ import annotations

import math
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.patches import Circle

import drillstring as ds
from drillstring import formulas, metrics, plots

# Pixel standard deviation (RGB in 0…1) above which an image is not blank;
# a white canvas has 0, a figure with axes, text and data ~0.1–0.4.
MIN_PIXEL_STD = 0.05


@pytest.fixture(scope="module")
def result(short_result):
    with ds.open_result(short_result) as r:
        yield r.load()


def pixel_std(path) -> float:
    """Standard deviation of the RGB pixel values of a PNG file."""
    image = matplotlib.image.imread(path)
    return float(np.std(image[..., :3]))


PLOTS = {
    "vt_map": lambda r, p: plots.vt_map(r, path=p),
    "vt_map_above_bit": lambda r, p: plots.vt_map(r, y="above_bit", lower=150.0, path=p),
    "ar_map": lambda r, p: plots.ar_map(r, path=p),
    "ar_map_sensor": lambda r, p: plots.ar_map(r, lower=100.0, sensor=True, path=p),
    "sigma_b_map": lambda r, p: plots.sigma_b_map(r, path=p),
    "r_map": lambda r, p: plots.r_map(r, path=p),
    "probe_series": lambda r, p: plots.probe_series(r, path=p),
    "surface_series": lambda r, p: plots.probe_series(r, ("hook_load", "surface_torque", "bit_rpm"), path=p),
    "orbit": lambda r, p: plots.orbit(r, 10.0, path=p),
    "esd_plot": lambda r, p: plots.esd_plot(r, 10.0, path=p),
    "centerline_3d": lambda r, p: plots.centerline_3d(r, 0.3, path=p),
    "grms_table": lambda r, p: plots.grms_table({"none": {"40 rpm": 0.1, "100 rpm": 0.4},
                                                 "stabilizer 15 m": {"40 rpm": 0.05, "100 rpm": math.nan}},
                                                path=p),
}


@pytest.mark.parametrize("name", sorted(PLOTS))
def test_every_plot_renders_a_non_blank_png(name, result, tmp_path):
    """Each plot function draws the real short run (or a small GRMS table),
    returns a Figure and writes a PNG whose pixels vary (std > 0.05), i.e.
    not an empty canvas."""
    path = tmp_path / f"{name}.png"
    fig = PLOTS[name](result, path)
    assert isinstance(fig, Figure)
    assert path.stat().st_size > 1000
    assert pixel_std(path) > MIN_PIXEL_STD


def test_plots_accept_a_result_path(short_result, tmp_path):
    """A path to the result file works as well as a Dataset (opened and
    closed by the function)."""
    path = tmp_path / "vt.png"
    plots.vt_map(short_result, path=path)
    assert pixel_std(path) > MIN_PIXEL_STD


def test_save_formats_by_extension(result, tmp_path):
    """`path` saves PNG, PDF and SVG by extension; another extension is a
    ValueError naming the allowed ones."""
    for suffix, magic in ((".png", b"\x89PNG"), (".pdf", b"%PDF"), (".svg", b"<?xml")):
        path = tmp_path / f"map{suffix}"
        plots.r_map(result, path=path)
        assert path.read_bytes()[:len(magic)] == magic
    with pytest.raises(ValueError, match=r"\.png"):
        plots.r_map(result, path=tmp_path / "map.jpg")


def test_vt_map_colour_limits_symmetric_about_zero(result):
    """The v_t map's norm is centred on zero with vmin = −vmax (the data of
    the short run are mostly negative, so a plain autoscale would not be);
    the colour bar is labelled with unit and sign convention; vlim sets the
    limits."""
    fig = plots.vt_map(result)
    mesh = fig.axes[0].collections[0]
    assert mesh.norm.vmin == pytest.approx(-mesh.norm.vmax) and mesh.norm.vmax > 0
    assert mesh.norm(0.0) == pytest.approx(0.5)
    assert np.nanmax(result.vt.values) < np.abs(np.nanmin(result.vt.values))  # asymmetric data
    labels = [a.get_ylabel() for a in fig.axes]
    assert "v_t (m/s), > 0 backward whirl" in labels
    mesh = plots.vt_map(result, vlim=0.01).axes[0].collections[0]
    assert (mesh.norm.vmin, mesh.norm.vmax) == (pytest.approx(-0.01), pytest.approx(0.01))


def test_maps_draw_the_snapshot_data(result):
    """The maps show the stored snapshots: the v_t mesh holds vt (time × s),
    σ_b is in MPa, a_r is cut to the lower part asked for."""
    mesh = plots.vt_map(result).axes[0].collections[0]
    np.testing.assert_allclose(np.ma.filled(mesh.get_array(), np.nan).reshape(result.vt.T.shape),
                               result.vt.values.T)
    mesh = plots.sigma_b_map(result).axes[0].collections[0]
    assert np.nanmax(mesh.get_array()) == pytest.approx(np.nanmax(result.sigma_b.values) / 1e6)
    mesh = plots.ar_map(result, lower=50.0).axes[0].collections[0]
    n_lower = int(np.sum(result.s.values >= result.s.values[-1] - 50.0))
    assert mesh.get_array().size == n_lower * result.sizes["time"]


def test_neutral_point_where_collar_weight_carries_the_wob(result):
    """The neutral point (sign change of the static F_z) lies where the buoyed
    weight below it equals the WOB: bit (0.25 m) plus (WOB − bit weight)/w_collar
    of collar above it, ≈ 52 m. The discrete static force is linear between
    element centres, so the interpolated crossing is exact (to 1 µm). The
    v_t map draws it as a horizontal line at that depth."""
    case = plots.result_case(result)
    g = case.physics.g
    bit, collar = case.sections[-1], case.sections[-2]
    w_bit = formulas.buoyed_weight_per_length(bit.od, bit.id, case.fluid.density, case.material.rho, g)
    w_collar = formulas.buoyed_weight_per_length(collar.od, collar.id, case.fluid.density, case.material.rho, g)
    expected_above_bit = bit.length + (case.wob - w_bit * bit.length) / w_collar
    s_np = plots.neutral_point(result)
    assert case.length - s_np == pytest.approx(expected_above_bit, abs=1e-6)
    ax = plots.vt_map(result).axes[0]
    horizontal = [line.get_ydata()[0] for line in ax.lines if line.get_linestyle() == "--"]
    assert any(abs(y - s_np) < 1e-9 for y in horizontal)


def test_orbit_draws_the_clearance_circle_of_the_probe(result):
    """The orbit's circle has the radius r_c of the probe node (collar:
    (241.3 − 177.8)/2 = 31.75 mm, as Solver.node_properties gives), the axes
    have equal aspect, and each window has its own colour."""
    props = ds.Solver(plots.result_case(result)).node_properties()
    for probe in (3.0, 10.0):
        k = list(result.probe.values).index(probe)
        r_c = props["clearance"][int(result.probe_node.values[k])] * 1e3
        assert r_c == pytest.approx(31.75)
        windows = [(0.0, 0.1), (0.1, 0.2), (0.2, 0.3)]
        ax = plots.orbit(result, probe, windows=windows).axes[0]
        circles = [p for p in ax.patches if isinstance(p, Circle) and p.get_gid() == "clearance-circle"]
        assert len(circles) == 1 and circles[0].get_radius() == pytest.approx(r_c)
        assert ax.get_aspect() == 1.0
        orbit_lines = [line for line in ax.lines if line.get_label().endswith(" s")]
        assert len(orbit_lines) == 3 and len({line.get_color() for line in orbit_lines}) == 3


def test_orbit_and_esd_reject_unknown_probe_and_bad_window(result):
    """A probe that was not recorded is a ValueError listing the recorded
    ones; an empty or reversed window too."""
    with pytest.raises(ValueError, match="3, 10 m"):
        plots.orbit(result, 7.0)
    with pytest.raises(ValueError, match="3, 10 m"):
        plots.esd_plot(result, 7.0)
    with pytest.raises(ValueError, match="t1 > t0"):
        plots.orbit(result, 3.0, windows=[(0.2, 0.1)])
    with pytest.raises(ValueError, match="no samples"):
        plots.orbit(result, 3.0, windows=[(5.0, 6.0)])


def test_esd_plot_marks_dominant_peak_and_reference_frequencies(result):
    """The ESD curve is metrics.esd of probe_y after the ramp; the dominant
    frequency of metrics.dominant_frequency is marked, and vertical lines
    stand at f_rot = 100/60 Hz and at the collar's pure-rolling
    backward-whirl frequency f_rot·od/(hole − od)."""
    ax = plots.esd_plot(result, 10.0, fmax=60.0).axes[0]
    t = result.time_probe.values
    dt = float(np.median(np.diff(t)))
    start = min(plots.result_case(result).numerics.t_ramp, 0.5 * t[-1])
    signal = result.probe_y.sel(probe=10.0).values[t >= start]
    f_dom = metrics.dominant_frequency(signal, dt, fmin=2.0 / (signal.size * dt))
    markers = [line for line in ax.lines if line.get_marker() == "v"]
    assert len(markers) == 1 and markers[0].get_xdata()[0] == pytest.approx(f_dom)
    verticals = {line.get_label().split(" =")[0]: line.get_xdata()[0] for line in ax.lines
                 if line.get_label().startswith("f_")}
    assert verticals["f_rot"] == pytest.approx(100.0 / 60.0)
    assert verticals["f_bw drill collar"] == pytest.approx(100.0 / 60.0 * 0.1778 / (0.2413 - 0.1778))
    assert ax.get_xlabel() == "frequency f (Hz)" and "m²·s/Hz" in ax.get_ylabel()


def test_theoretical_frequencies_include_stabilizers():
    """With a stabilizer, its backward-whirl frequency (blade OD) is listed
    after f_rot and the collar's; the full-gauge bit has none."""
    case = ds.presets.short_string(stabilizer=ds.Stabilizer(15.0, 1.0, 0.231))
    refs = dict(plots.theoretical_frequencies(case, 3.0))
    assert refs["f_rot"] == pytest.approx(100 / 60)
    assert refs["f_bw stabilizer (231 mm)"] == pytest.approx(formulas.backward_whirl_frequency(100, 0.231, 0.2413))
    assert "f_bw bit" not in refs


def test_probe_series_panels_and_units(result):
    """One panel per variable with its unit, one line per probe; surface
    series one line; names without the probe_ prefix work; an unknown name
    is a ValueError."""
    fig = plots.probe_series(result, ("x", "probe_sigma_b", "hook_load"))
    assert [a.get_ylabel() for a in fig.axes] == ["X (mm)", "σ_b (MPa)", "hook load (kN)"]
    assert len(fig.axes[0].lines) == 2 and len(fig.axes[2].lines) == 1
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), result.probe_x.values[:, 0] * 1e3)
    with pytest.raises(ValueError, match="probe_x"):
        plots.probe_series(result, ("nonsense",))


def test_centerline_3d_says_lateral_scale_is_exaggerated(result):
    """The 3-D view picks the snapshot nearest the time asked for, draws the
    snapshot's x, y (mm) against Z = −s, and its title states the lateral
    exaggeration factor (the short axis labels then do not overlap)."""
    fig = plots.centerline_3d(result, 0.151)
    ax = fig.axes[0]
    i = int(np.argmin(np.abs(result.time.values - 0.151)))
    assert f"t = {result.time.values[i]:.3g} s" in ax.get_title()
    assert "lateral scale exaggerated ×" in ax.get_title()
    assert ax.get_xlabel() == "X (mm)" and ax.get_ylabel() == "Y (mm)"
    line = next(line for line in ax.lines if line.get_label() == "centre line")
    xs, _, zs = line.get_data_3d()
    np.testing.assert_allclose(xs, result.x.values[i] * 1e3)
    np.testing.assert_allclose(zs, -result.s.values)


def test_grms_table_annotates_values_and_forms(tmp_path):
    """Every finite cell is annotated with its value, NaN cells with "–";
    dict of dicts and a labelled 2-D DataArray give the same labels; the
    colour bar is in g."""
    table = xr.DataArray([[0.12, 0.3], [0.05, np.nan]], dims=("stabilizer", "operating point"),
                         coords={"stabilizer": ["none", "FG 15 m"], "operating point": ["40/50", "100/70"]})
    fig = plots.grms_table(table)
    ax = fig.axes[0]
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == sorted(["0.12", "0.3", "0.05", "–"])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["40/50", "100/70"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["none", "FG 15 m"]
    assert ax.get_xlabel() == "operating point" and ax.get_ylabel() == "stabilizer"
    assert "GRMS (g)" in [a.get_ylabel() for a in fig.axes]
    fig2 = plots.grms_table({"none": {"40/50": 0.12, "100/70": 0.3}, "FG 15 m": {"40/50": 0.05}})
    assert sorted(t.get_text() for t in fig2.axes[0].texts) == texts
    with pytest.raises(ValueError, match="2 dimensions"):
        plots.grms_table(np.zeros(3))


def test_plots_do_not_need_pyplot():
    """Importing drillstring.plots and drawing does not import
    matplotlib.pyplot (figures are built headless, on Figure directly)."""
    code = ("import sys, drillstring.output.plots as p; "
            "p.grms_table([[1.0, 2.0]]); print('matplotlib.pyplot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
