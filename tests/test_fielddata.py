"""drillstring.fielddata: reading field CSV files, cleaning, the per-minute
GRMS severity of STUDIES.md, matching surface logs, and the plots.

The pipeline test writes its own synthetic downhole record: sinusoids of known
amplitude at 1000 Hz with injected out-of-range spikes, whose GRMS is known in
closed form (A/√2 for a sinusoid of amplitude A over whole periods).
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest

from drillstring import fielddata as fd

FS = 1000.0  # Hz
F_WHIRL = 7.0  # Hz: 70 whole periods per 10 s window
AMPLITUDES = np.array([0.5, 1.0, 2.0])  # g, loudest window of minutes 0, 1, 2
LOUD_WINDOW = 2  # of 6
LIMIT = 20.0  # g, sensor range


def synthetic_signal(seed: int = 7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Three minutes at 1000 Hz: in minute k, window 2 carries A_k sin(2π 7 t)
    and the other five windows half that, so each minute's severity is
    A_k/√2. Then per minute 100 isolated spikes of ±100 g and 10 bursts of 3
    samples at +80 g are written over the signal (all beyond the 20 g range).

    Returns (time s, signal with spikes g, clean signal g)."""
    n_min = int(60 * FS)
    t = np.arange(3 * n_min) / FS
    window = (np.arange(t.size) % n_min) // (n_min // 6)
    minute = np.arange(t.size) // n_min
    amplitude = AMPLITUDES[minute] * np.where(window == LOUD_WINDOW, 1.0, 0.5)
    clean = amplitude * np.sin(2 * np.pi * F_WHIRL * t)
    spiky = clean.copy()
    rng = np.random.default_rng(seed)
    for k in range(3):
        # spread positions 20 samples apart so that bursts never merge
        slots = rng.choice(np.arange(50, n_min - 50, 20), 110, replace=False) + k * n_min
        spiky[slots[:100]] = 100.0 * rng.choice([-1.0, 1.0], 100)
        for s in slots[100:]:
            spiky[s:s + 3] = 80.0
    return t, spiky, clean


def write_downhole(path: Path, t: np.ndarray, a: np.ndarray, comment: str = "# synthetic") -> Path:
    with open(path, "w") as f:
        f.write(comment + "\n")
        f.write("time_s,lateral_acc_g\n")
        np.savetxt(f, np.column_stack([t, a]), fmt=["%.3f", "%.6f"], delimiter=",")
    return path


def write_lines(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines) + "\n")
    return path


def small_downhole(n: int = 20) -> list[str]:
    """Header on line 2 (after a comment), data from line 3 at 1000 Hz."""
    return ["# sub 1234", "time_s,lateral_acc_g"] + [f"{k / 1000:.3f},{0.1 * k:.3f}" for k in range(n)]


# --------------------------------------------------------------------------
# The GRMS pipeline on a synthetic record


@pytest.fixture(scope="module")
def synthetic_csv(tmp_path_factory) -> Path:
    t, spiky, _ = synthetic_signal()
    return write_downhole(tmp_path_factory.mktemp("field") / "sub.csv", t, spiky)


def test_per_minute_grms_recovers_amplitude_after_cleaning(synthetic_csv):
    """STUDIES.md procedure on the synthetic record: per-minute severity =
    largest of six 10 s window GRMS = A_k/√2 (the sinusoid fills 70 whole
    periods per window, so its discrete RMS is exactly A/√2).

    Tolerance: the brief's 1 %. The only error left after cleaning is at the
    ≈ 0.2 % of samples replaced by an 11-sample moving average of the 7 Hz
    sine, which is biased low by ≈ (2π·7/1000)² Σk²/20 ≈ 1.1 %, so the GRMS is
    off by ~1e-5 relative; the 1e-3 check shows that margin too (CSV rounding
    to 1e-6 g adds nothing visible)."""
    record = fd.read_downhole_csv(synthetic_csv)
    assert record.sample_rate == pytest.approx(1000.0, rel=1e-9)
    minutes = fd.per_minute_grms(record.lateral_acc_g, record.dt, windows_per_minute=6,
                                 limit=LIMIT, clean_window=11, t0=record.time[0])
    expected = AMPLITUDES / math.sqrt(2)
    assert minutes.grms.shape == (3,)
    assert np.all(np.abs(minutes.grms / expected - 1) < 1e-2)
    assert np.all(np.abs(minutes.grms / expected - 1) < 1e-3)
    # the largest window is the loud one, the others carry half the amplitude
    assert np.all(np.argmax(minutes.window_grms, axis=1) == LOUD_WINDOW)
    quiet = np.delete(minutes.window_grms, LOUD_WINDOW, axis=1)
    assert np.allclose(quiet, expected[:, None] / 2, rtol=1e-3)
    # 100 spikes + 10 bursts × 3 samples per minute were replaced
    assert np.array_equal(minutes.replaced, [130, 130, 130])
    assert np.allclose(minutes.start, [0.0, 60.0, 120.0])
    assert minutes.duration == pytest.approx(60.0) and minutes.unused_samples == 0


def test_without_cleaning_the_spikes_dominate(synthetic_csv):
    """The same record without cleaning: in a 10 s window ~22 spikes of
    80–100 g add ≈ √(22 × 100²/10000) ≈ 4.7 g to the GRMS, far beyond the 1 %
    of the cleaned result, which is why the procedure replaces them."""
    record = fd.read_downhole_csv(synthetic_csv)
    raw = fd.per_minute_grms(record)  # limit=None: no cleaning
    expected = AMPLITUDES / math.sqrt(2)
    assert np.all(raw.grms / expected - 1 > 0.5)


def test_record_shortcut_and_m_s2_units(tmp_path):
    """per_minute_grms(record) takes dt and t0 from the record; a file in m/s²
    (``lateral_acc_m_s2``) is converted with 9.80665 m/s², so 1 g-amplitude
    sine written as 9.80665 m/s² gives GRMS 1/√2 g (1e-6: CSV rounding)."""
    n = int(60 * FS)
    t = 100.0 + np.arange(n) / FS
    a = fd.STANDARD_GRAVITY * np.sin(2 * np.pi * F_WHIRL * t)
    path = tmp_path / "ms2.csv"
    with open(path, "w") as f:
        f.write("time_s,lateral_acc_m_s2\n")
        np.savetxt(f, np.column_stack([t, a]), fmt=["%.3f", "%.6f"], delimiter=",")
    record = fd.read_downhole_csv(path)
    minutes = fd.per_minute_grms(record, limit=LIMIT)
    assert minutes.start[0] == pytest.approx(100.0)
    assert minutes.grms[0] == pytest.approx(1 / math.sqrt(2), rel=1e-6)


def test_incomplete_minute_and_uneven_windows():
    """90.5 s at 1000 Hz: one full minute, 30 500 samples unused. Seven windows
    of a 60 000-sample minute are 8571 or 8572 samples (whole samples); a
    constant 0.3 g gives GRMS 0.3 in each whatever the window length."""
    a = np.full(90500, 0.3)
    minutes = fd.per_minute_grms(a, 1e-3, windows_per_minute=7)
    assert minutes.grms.shape == (1,) and minutes.unused_samples == 30500
    assert np.allclose(minutes.window_grms, 0.3, rtol=1e-12)
    with pytest.raises(ValueError, match="shorter than one minute"):
        fd.per_minute_grms(a[:59999], 1e-3)
    with pytest.raises(ValueError, match="not finite"):
        fd.per_minute_grms(np.r_[a[:60000], np.nan], 1e-3)


# --------------------------------------------------------------------------
# clean_out_of_range


def test_clean_out_of_range_by_hand():
    """Moving average of the in-range neighbours in a centred window:
    [1, 2, 100, 4, 5], limit 10: window 3 → (2 + 4)/2 = 3, window 5 →
    (1 + 2 + 4 + 5)/4 = 3. A burst [1, 100, 100, 4] with window 3 bridges
    each spike from its in-range side only: 1 and 4. NaN (a dropout) counts
    as out of range. In-range samples never change."""
    assert np.array_equal(fd.clean_out_of_range([1, 2, 100, 4, 5], 10, 3), [1, 2, 3, 4, 5])
    assert np.array_equal(fd.clean_out_of_range([1, 2, 100, 4, 5], 10, 5), [1, 2, 3, 4, 5])
    assert np.array_equal(fd.clean_out_of_range([1, 100, -100, 4], 10, 3), [1, 1, 4, 4])
    assert np.array_equal(fd.clean_out_of_range([1, np.nan, 3], 10, 3), [1, 2, 3])
    signal = np.array([0.5, -0.2, 0.1])
    cleaned = fd.clean_out_of_range(signal, 1.0, 3)
    assert np.array_equal(cleaned, signal) and cleaned is not signal


def test_clean_out_of_range_errors():
    """An even window is ambiguous (no centre) and a spike with no in-range
    sample in its window cannot be averaged: both are ValueErrors naming the
    problem. In [1, 2, 99, 99, 99, 99, 7] with window 3, samples 2 and 5 have
    an in-range neighbour but samples 3 and 4 do not."""
    with pytest.raises(ValueError, match="window = 4 must be odd"):
        fd.clean_out_of_range([1, 2, 3], 10, 4)
    with pytest.raises(ValueError, match=r"sample 3 \(and 1 more\) has no in-range .* widen the window"):
        fd.clean_out_of_range([1, 2, 99, 99, 99, 99, 7], 10, 3)
    with pytest.raises(ValueError, match="limit"):
        fd.clean_out_of_range([1, 2, 3], 0.0, 3)


# --------------------------------------------------------------------------
# CSV errors name the file, line and column


def test_bad_value_names_line_and_column(tmp_path):
    """'abc' on the 6th data line: after one comment and the header that is
    line 8, column 2 (lateral_acc_g); the message names the file."""
    lines = small_downhole()
    lines[7] = "0.005,abc"
    path = write_lines(tmp_path / "bad.csv", lines)
    with pytest.raises(fd.FieldDataError, match=r"bad\.csv, line 8, column 2 \(lateral_acc_g\): 'abc'"):
        fd.read_downhole_csv(path)


def test_comments_and_blank_lines_keep_line_numbers(tmp_path):
    """Blank and comment lines between data lines are skipped but counted:
    a NaN after them is reported on its true line (here line 7)."""
    lines = small_downhole()
    lines[3:3] = ["", "# operator note"]  # lines 4 and 5
    lines[6] = "0.002,nan"  # line 7
    path = write_lines(tmp_path / "nan.csv", lines)
    with pytest.raises(fd.FieldDataError, match=r"line 7, column 2 \(lateral_acc_g\): 'nan' is not a finite"):
        fd.read_downhole_csv(path)


def test_time_must_increase(tmp_path):
    """A repeated time stamp on line 10 names line 10, the time column and
    the previous line."""
    lines = small_downhole()
    lines[9] = lines[8].split(",")[0] + ",0.5"
    path = write_lines(tmp_path / "time.csv", lines)
    with pytest.raises(fd.FieldDataError, match=r"line 10, column 1 \(time_s\).*line 9.*strictly increase"):
        fd.read_downhole_csv(path)


def test_gap_and_wrong_rate(tmp_path):
    """A 2 ms step in a 1000 Hz record (a dropped sample) on line 12 is named;
    a 500 Hz file fails on its first interval, line 4."""
    lines = small_downhole()
    lines[11:] = [f"{(k + 1) / 1000:.3f},0.0" for k in range(9, 18)]
    path = write_lines(tmp_path / "gap.csv", lines)
    with pytest.raises(fd.FieldDataError, match=r"gap\.csv, line 12, column 1 \(time_s\): 2 ms"):
        fd.read_downhole_csv(path)
    slow = ["time_s,lateral_acc_g"] + [f"{k / 500:.3f},0.0" for k in range(10)]
    path = write_lines(tmp_path / "slow.csv", slow)
    with pytest.raises(fd.FieldDataError, match=r"line 3, column 1 .*1000 Hz"):
        fd.read_downhole_csv(path)
    assert fd.read_downhole_csv(path, sample_rate=500.0).sample_rate == pytest.approx(500.0)


def test_header_and_column_count(tmp_path):
    """A wrong header names its line and the accepted layouts; a line with
    three values names its line and the expected count."""
    path = write_lines(tmp_path / "header.csv", ["t,acc", "0,0", "0.001,0"])
    with pytest.raises(fd.FieldDataError, match=r"line 1: header 't,acc' must be 'time_s,lateral_acc_g'"):
        fd.read_downhole_csv(path)
    lines = small_downhole()
    lines[4] = "0.002,0.1,7"
    path = write_lines(tmp_path / "columns.csv", lines)
    with pytest.raises(fd.FieldDataError, match=r"line 5: expected 2 comma-separated values .*found 3"):
        fd.read_downhole_csv(path)
    path = write_lines(tmp_path / "empty.csv", ["# nothing"])
    with pytest.raises(fd.FieldDataError, match="no header"):
        fd.read_downhole_csv(path)
    assert issubclass(fd.FieldDataError, ValueError)


def test_surface_csv(tmp_path):
    """time_s,rpm,wob_kN at 1 Hz reads back exactly (header case ignored);
    a bad WOB names line and column 3; a 10 s log interval fails the rate."""
    lines = ["Time_s,RPM,WOB_kN"] + [f"{k},{60 + k},{50 + 0.5 * k}" for k in range(10)]
    record = fd.read_surface_csv(write_lines(tmp_path / "surface.csv", lines))
    assert np.array_equal(record.rpm, 60 + np.arange(10.0))
    assert np.array_equal(record.wob_kN, 50 + 0.5 * np.arange(10.0))
    lines[4] = "3,63,x"
    with pytest.raises(fd.FieldDataError, match=r"line 5, column 3 \(wob_kN\): 'x'"):
        fd.read_surface_csv(write_lines(tmp_path / "bad.csv", lines))
    sparse = ["time_s,rpm,wob_kN"] + [f"{10 * k},60,50" for k in range(5)]
    with pytest.raises(fd.FieldDataError, match="median interval"):
        fd.read_surface_csv(write_lines(tmp_path / "sparse.csv", sparse))


# --------------------------------------------------------------------------
# Matching the surface log


def surface_log(tmp_path: Path, shift: float = 0.0) -> fd.SurfaceRecord:
    """Three minutes at 1 Hz: 60/80/100 rpm and 50/70/90 kN ± 1 alternating,
    so each minute's mean is exact and its standard deviation is 1; one
    sample missing (t = 90 s) to show gaps are allowed."""
    lines = ["time_s,rpm,wob_kN"]
    for k in range(180):
        if k == 90:
            continue
        lines.append(f"{k + shift},{[60, 80, 100][k // 60] + (-1) ** k},{[50, 70, 90][k // 60]}")
    return fd.read_surface_csv(write_lines(tmp_path / f"surface{shift}.csv", lines))


def test_match_surface_means_per_minute(tmp_path):
    """Means over [start, start + 60 s): 60/80/100 rpm (± 1 alternating
    averages out over an even count of samples; minute 1 lost the +1 sample
    at t = 90 s, leaving 59 samples and a −1/59 bias), 50/70/90 kN."""
    minutes = fd.per_minute_grms(np.zeros(180000), 1e-3)
    ops = fd.match_surface(minutes, surface_log(tmp_path))
    assert np.array_equal(ops.samples, [60, 59, 60])
    assert np.allclose(ops.rpm, [60.0, 80.0 - 1 / 59, 100.0])
    assert np.allclose(ops.wob_kN, [50.0, 70.0, 90.0])
    assert np.allclose(ops.rpm_std[[0, 2]], 1.0)


def test_match_surface_clock_offset_and_missing(tmp_path):
    """A surface clock 30 s ahead (surface time = downhole time + 30 s) is
    undone by clock_offset = 30; a minute outside the log gets NaN."""
    surface = surface_log(tmp_path, shift=30.0)
    ops = fd.match_surface([0.0, 120.0, 600.0], surface, clock_offset=30.0)
    assert np.allclose(ops.wob_kN[:2], [50.0, 90.0])
    assert np.isnan(ops.rpm[2]) and ops.samples[2] == 0


# --------------------------------------------------------------------------
# Plots


def test_plot_grms_vs_operating_point(tmp_path):
    """Two panels (plus their two colour bars), headless Agg canvas, PNG
    written; NaN minutes are dropped; mismatched lengths are an error."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    minutes = fd.per_minute_grms(np.r_[np.full(60000, 0.5), np.full(60000, 1.0), np.zeros(60000)], 1e-3)
    ops = fd.match_surface(minutes, surface_log(tmp_path))
    fig = fd.plot_grms_vs_operating_point(minutes, ops, critical_load_kN=50.8, title="test")
    assert isinstance(fig, Figure) and isinstance(fig.canvas, FigureCanvasAgg)
    assert len(fig.axes) == 4
    assert fig.axes[0].get_xlabel() == "rotary speed, rpm" and fig.axes[1].get_xlabel() == "WOB, kN"
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    assert buffer.getvalue()[:4] == b"\x89PNG"
    fig = fd.plot_grms_vs_operating_point([0.3, np.nan], [60.0, 80.0], [50.0, 70.0])
    assert len(fig.axes[0].collections[0].get_offsets()) == 1
    with pytest.raises(ValueError, match="one value per minute"):
        fd.plot_grms_vs_operating_point([0.3], [60.0, 80.0], [50.0, 70.0])


def test_plot_simulated_vs_measured():
    """One pair of bars per label: 2 simulated + 2 measured bars for three
    labels (one only simulated, one only measured); a sequence of per-minute
    values is drawn at its median (0.4 of 0.3, 0.4, 0.6)."""
    fig = fd.plot_simulated_vs_measured(
        {"100 rpm, 50 kN": 0.8, "60 rpm, 110 kN": 0.45},
        {"100 rpm, 50 kN": [0.3, 0.4, 0.6], "40 rpm, 50 kN": 0.2},
    )
    ax = fig.axes[0]
    bars = [p for p in ax.patches]
    assert len(bars) == 4
    heights = sorted(round(b.get_height(), 6) for b in bars)
    assert heights == [0.2, 0.4, 0.45, 0.8]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["100 rpm, 50 kN", "60 rpm, 110 kN", "40 rpm, 50 kN"]
    with pytest.raises(ValueError, match="no finite value"):
        fd.plot_simulated_vs_measured({"a": [np.nan]}, {})
