"""The drillstring command line end to end, in subprocesses."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import xarray as xr

import drillstring as ds

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def drillstring(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("command", [[], ["run"], ["info"], ["resume"], ["probe"], ["presets"], ["case"]])
def test_help(command):
    """--help everywhere, exit 0, and it names the subcommand's arguments."""
    out = drillstring(*command, "--help")
    assert out.returncode == 0 and "usage: drillstring" in out.stdout


def test_the_package_imports_without_its_heavy_analysis_libraries():
    """`import drillstring` (every command line start, every worker of a
    pool) leaves scipy.signal, scipy.sparse and matplotlib to the functions
    that use them: scipy.signal alone was 1.3 of its 2 s. Checked by what
    is imported, not by a time."""
    code = ("import sys, drillstring; print(' '.join(m for m in ('scipy.signal', 'scipy.sparse', 'matplotlib') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "", out.stdout + out.stderr


def test_info_describes_the_paper_case():
    """info prints grid size, weights, hook load, neutral point, buckling
    loads, backward-whirl frequencies and a cost estimate; the hook load at
    rest is the buoyed weight − WOB (3038.2 − 70 = 2968.2 kN, see test_static)."""
    out = drillstring("info", str(EXAMPLES / "paper_bha.toml"))
    assert out.returncode == 0, out.stderr
    text = out.stdout
    for needle in ("grid: ", "buoyed", "hook load at rest: 2968.2 kN", "neutral point",
                   "F_cr kN", "f_bw Hz", "drill collar", "cost estimate", "warning: operating.wob_kN = 70 kN"):
        assert needle in text, needle


def test_bad_case_file_exits_2_naming_the_field(tmp_path):
    """A case file with an impossible ID and a misspelt key: exit code 2, and
    both problems named by their path in the file."""
    text = (EXAMPLES / "paper_bha.toml").read_text()
    text = text.replace("id = 0.0714", "id = 0.19").replace("rpm = 100.0", "rmp = 100.0")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    out = drillstring("run", str(bad))
    assert out.returncode == 2
    assert "sections[2].id" in out.stderr and "did you mean 'rpm'" in out.stderr, out.stderr


def test_missing_file_and_bad_usage():
    """A missing case file is exit 2 with a message, not a traceback."""
    out = drillstring("run", "no-such-case.toml")
    assert out.returncode == 2 and "no-such-case.toml" in out.stderr and "Traceback" not in out.stderr
    out = drillstring("resume", "no-such-result.nc")
    assert out.returncode == 2 and "no-such-result.nc" in out.stderr


def test_run_then_resume_longer(tmp_path):
    """run writes the result and prints the summary; resume --duration
    extends the finished run, and the file then covers the longer time."""
    case = ds.presets.short_string()
    case = replace(case, numerics=replace(case.numerics, t_ramp=0.01),
                   run=replace(case.run, duration=0.03, probe_rate=1000.0, snapshot_rate=100.0))
    path = tmp_path / "short.toml"
    ds.save_case(case, path)
    out_file = tmp_path / "short.nc"
    out = drillstring("run", str(path), "--out", str(out_file))
    assert out.returncode == 0, out.stderr
    assert "hook load" in out.stdout and "probe 3 m above bit" in out.stdout
    out = drillstring("resume", str(out_file), "--duration", "0.05", "--quiet")
    assert out.returncode == 0, out.stderr
    with xr.open_dataset(out_file) as r:
        assert r.attrs["status"] == "complete" and abs(r.time_probe.values[-1] - 0.05) < 1e-12


def test_study_and_study_report(tmp_path):
    """`drillstring study STUDY.toml` runs a 2-case sweep of a base case file
    on the local pool and `drillstring study-report` summarizes it; an
    unknown preset is exit 2."""
    base = ds.presets.short_string(pipe_length=100.0, collar_length=50.0)
    base = replace(base, numerics=replace(base.numerics, t_ramp=0.0025),
                   run=replace(base.run, duration=0.01, probe_rate=1000.0, snapshot_rate=100.0))
    ds.save_case(base, tmp_path / "base.toml")
    (tmp_path / "sweep.toml").write_text('[study]\nname = "rpm"\nbase = "base.toml"\n[axes]\nrpm = [60.0, 100.0]\n')
    out = drillstring("study", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "s"), "--workers", "2",
                      "--quiet")
    assert out.returncode == 0, out.stderr
    rows = ds.studies.read_index(tmp_path / "s")
    assert [r["status"] for r in rows] == ["complete", "complete"] and [r["rpm"] for r in rows] == [60.0, 100.0]
    out = drillstring("study-report", str(tmp_path / "s"))
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "s" / "study-report.md").read_text()
    assert "| rpm60 | 60 | complete" in text
    # Each finished case's own report, linked from the study's.
    assert "(cases/rpm100/report.md)" in text and (tmp_path / "s" / "cases" / "rpm100" / "report.html").exists()
    out = drillstring("study", "S9")
    assert out.returncode == 2 and "S9" in out.stderr


def test_overrides_on_the_command_line(tmp_path):
    """--set takes case-file keys (validated like the file, errors naming the
    key), --rpm/--wob the operating point; a --duration shorter than twice
    the ramp shortens the ramp to half of it (and says so); `case` prints
    the result as a case file that reads back to the same case."""
    out = drillstring("case", "--preset", "short-string", "--rpm", "60", "--wob", "110", "--duration", "2",
                      "--set", "contact.mu_d=0.3", "--set", "sections[1].length=80", "--set",
                      "numerics.integrator=dopri5")
    assert out.returncode == 0, out.stderr
    case = ds.loads_case(out.stdout)
    assert (case.rpm, case.wob_kN, case.contact.mu_d, case.sections[1].length) == (60.0, 110.0, 0.3, 80.0)
    assert case.numerics.integrator == "dopri5"
    assert case.run.duration == 2.0 and case.numerics.t_ramp == 1.0 and "ramp shortened" in out.stderr
    bad = drillstring("run", "--preset", "short-string", "--set", "operating.rmp=60", "--set",
                      "contact.mu_d=-1", "--set", "nonsense", "--out", str(tmp_path / "x.nc"))
    assert bad.returncode == 2 and "nonsense" in bad.stderr
    bad = drillstring("run", "--preset", "short-string", "--set", "operating.rmp=60", "--set",
                      "contact.mu_d=-1", "--out", str(tmp_path / "x.nc"))
    assert bad.returncode == 2
    assert "operating.rmp = 60: unknown key; did you mean 'rpm'?" in bad.stderr
    assert "contact.mu_d = -1.0 must not be negative" in bad.stderr
    assert not (tmp_path / "x.nc").exists()


def test_presets_and_info_of_a_preset():
    """`presets` lists every built-in case and study; `info --preset` works."""
    out = drillstring("presets")
    assert out.returncode == 0
    for name in (*ds.presets.PRESETS, "S1", "S7"):
        assert name in out.stdout, name
    out = drillstring("info", "--preset", "short-string", "--duration", "2")
    assert out.returncode == 0, out.stderr
    assert "grid: " in out.stdout and "short-string" in out.stdout


def test_info_warns_of_a_very_long_run():
    """info extrapolates its measured cost to the run's duration and warns
    when the run may take more than an hour: 3000 s of the paper's string
    spend ≈ 6 h on the wall at the measured ≈ 7 s per simulated second of the
    estimate's bowed state — far enough above the hour that the estimate's
    timing noise cannot decide the test (600 s sat at 1.2 h, and fell below
    the hour on a busy run)."""
    out = drillstring("info", "--preset", "paper-bha", "--duration", "3000", "--threads", "1")
    assert out.returncode == 0, out.stderr
    assert "may take up to" in out.stdout
