"""Messages a driller can act on (issue 30's message and doc items): what
the command line prints is plain text, agrees with itself from one command
to the next, says where a figure comes from, and never shows a traceback,
a source line or a progress bar's carriage returns in a log."""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

import drillstring as ds
from drillstring import text
from drillstring.running import progress

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def drillstring(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def clean(out: subprocess.CompletedProcess) -> None:
    """No traceback, no warning's source line, no bar's carriage return."""
    for stream in (out.stdout, out.stderr):
        assert "Traceback" not in stream and "Exception ignored" not in stream, stream
        assert "\r" not in stream, "a progress bar was written off a terminal"
        assert not re.search(r"\.py:\d+", stream), f"a source path and line was printed:\n{stream}"


_INFO: list[subprocess.CompletedProcess] = []


def paper_info() -> subprocess.CompletedProcess:
    """`drillstring info --preset paper-bha`, run once for the tests that read it."""
    if not _INFO:
        _INFO.append(drillstring("info", "--preset", "paper-bha", "--duration", "2", "--threads", "1"))
    assert _INFO[0].returncode == 0, _INFO[0].stderr
    return _INFO[0]


def test_number_formats():
    """One rule per quantity: times to two decimals (the issue's 3.2533 s
    and 4.16887 s), lengths to the centimetre whatever the last digit of the
    float (10000.2500001 m, a tally sheet's, prints as the preset's), a_r in
    GRMS's g."""
    assert text.seconds(3.2533) == "3.25 s" and text.seconds(4.16887) == "4.17 s" and text.seconds(60.0) == "60 s"
    assert text.metres(10000.25) == text.metres(10000.2500001) == "10000.25 m"
    assert text.metres(400.0) == "400 m"
    assert text.in_g(9.81) == "1.000 g"


def test_presets_are_plain_text_and_agree_with_info():
    """The presets list has no docstring markup, no sentence cut off, names
    the option that prints a preset as a case file, and gives each preset's
    length as info does."""
    out = drillstring("presets")
    assert out.returncode == 0
    clean(out)
    assert ":data:" not in out.stdout and ":func:" not in out.stdout and "`" not in out.stdout
    assert "drillstring case --preset NAME" in out.stdout
    for key, description in ds.presets.DESCRIPTIONS.items():
        assert description.endswith("."), key
        assert " ".join(description.split()[:4]) in out.stdout, key
    info = paper_info()
    length = text.metres(ds.presets.paper_bha().length)
    assert f"length {length}" in info.stdout and f"{length}," in out.stdout
    assert f"TD {length} MD" in info.stdout


def test_a_preset_name_given_as_a_case_file_names_the_option():
    """`drillstring case paper-bha` (what the old header said) looks for a
    file: it now fails in one line that gives --preset paper-bha."""
    out = drillstring("case", "paper-bha")
    assert out.returncode == 2
    clean(out)
    assert "no such case file" in out.stderr and "--preset paper-bha" in out.stderr


def test_probe_log_off_a_terminal(tmp_path):
    """A probe whose stderr is a file (a batch job's log) writes progress
    lines, not a bar; its times have at most two decimals; the "ends in"
    column says which interval it covers — for a 1.2 s probe the analysed
    interval from its start to 1.2 s, not "the last 5 s"."""
    out = drillstring("probe", "--preset", "short-string", "--duration", "1.2", "--ramp", "0.1", "--starts",
                      "quiet", "--threads", "1", "--workers", "1", "--out", str(tmp_path / "p"))
    assert out.returncode == 0, out.stderr
    clean(out)
    assert "drillstring: whirl probe: 1 of 1 starts done" in out.stderr
    times = re.findall(r"(\d+\.\d+) s\b", out.stdout)
    assert times and all(len(t.split(".")[1]) <= 2 for t in times), times
    with xr.open_dataset(tmp_path / "p" / "probe.nc", engine="h5netcdf") as table:
        begin = float(table.final_from.values[0])
        assert begin == pytest.approx(float(table.analysed_from.values[0]))
    assert f"quiet {text.seconds(begin).removesuffix(' s')}–1.2 s" in out.stdout
    assert "last 5 s)" not in out.stdout


def test_progress_lines_come_while_a_long_job_runs(monkeypatch, capsys):
    """Off a terminal a job counter prints a line every LOG_EVERY s even
    while no job finishes (a map's start can run for many minutes), and one
    when all are done; disabled, it prints nothing."""
    monkeypatch.setattr(progress, "LOG_EVERY", 0.05)
    bar = progress.job_progress(2, "map", "cell", enabled=True)
    time.sleep(0.3)
    bar.update(1)
    bar.update(1)
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    assert sum("0 of 2 cells done" in line for line in lines) >= 2, lines
    assert lines[-1].startswith("drillstring: map: 2 of 2 cells done")
    quiet = progress.job_progress(2, "map", "cell", enabled=False)
    quiet.update(2)
    quiet.close()
    assert capsys.readouterr().err == ""


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A finished 0.2 s run of the short string, through the command line."""
    folder = tmp_path_factory.mktemp("messages")
    out = drillstring("run", "--preset", "short-string", "--duration", "0.2", "--threads", "1", "--out", "r.nc",
                      cwd=folder)
    assert out.returncode == 0, out.stderr
    return folder / "r.nc", out


def test_run_summary_says_where_each_figure_comes_from(short_run):
    """The summary gives accelerations in g (as GRMS) and names the sampling
    of each figure: the probes' 1 kHz and the snapshots' 20 Hz, whose peaks
    differ (the snapshots can miss what a probe sees)."""
    _, out = short_run
    clean(out)
    assert "m/s²" not in out.stdout
    assert "probe 10 m above bit (1000 Hz samples)" in out.stdout
    assert "largest a_r along the string (20 Hz snapshots)" in out.stdout
    assert re.search(r"max a_r \d+\.\d{3} g", out.stdout)


def test_resume_of_a_finished_run_and_of_a_directory(short_run):
    """A finished run resumed without --duration has nothing left to do:
    exit 0 and a note (was an error, exit 2); a directory is called one."""
    path, _ = short_run
    out = drillstring("resume", str(path))
    assert out.returncode == 0, out.stderr
    clean(out)
    assert "is complete at t = 0.2 s: nothing to resume" in out.stdout
    assert ds.resume(path).attrs["status"] == "complete"  # the API likewise returns it as it is
    out = drillstring("resume", str(path.parent))
    assert out.returncode == 2 and "is a directory, not a result file" in out.stderr


def test_warnings_print_without_their_source_line(tmp_path):
    """A tally-sheet warning (a weight column far from the steel body's)
    reads like the command's other messages: no path of the module that
    raised it, no code line."""
    rows = (EXAMPLES / "table2_tally.csv").read_text().splitlines()
    rows = [re.sub(r"^(drill collar,[^,]*,[^,]*,[^,]*,).*$", r"\g<1>200", r) for r in rows]
    sheet = tmp_path / "heavy.csv"
    sheet.write_text("\n".join(rows) + "\n")
    out = drillstring("info", "--bha", str(sheet), "--duration", "2")
    assert out.returncode == 0, out.stderr
    clean(out)
    assert "drillstring: warning: " in out.stderr and "weight 297.63 kg/m" in out.stderr


def test_the_two_buckling_loads_name_each_other():
    """info warns at Lubinski's load of the collar (50.8 kN for the 7-inch
    collar) and points to the model's own; modes --buckling gives the
    model's (39.8 kN for the short string: 300 m of pipe above the collar let
    it tilt; 31.0 kN for Table 2, docs/modal.md) and Lubinski's, saying which
    is which. The short string keeps the test quick."""
    info = drillstring("info", "--preset", "short-string", "--duration", "2", "--threads", "1")
    assert "50.8 kN, Lubinski 1950" in info.stdout and "drillstring modes --buckling" in info.stdout
    out = drillstring("modes", "--preset", "short-string", "--buckling")
    assert out.returncode == 0, out.stderr
    clean(out)
    assert "buckles at WOB ≈ 39.8 kN (the model's whole string" in out.stdout
    assert "Lubinski's load of sections[1] 'drill collar' on its own: 50.8 kN" in out.stdout
