"""Nothing lost: earlier results are not overwritten by accident, and a
staging or damaged result file gets a message a user can act on, never a
traceback (issue 30's data-loss and traceback items)."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import drillstring as ds
from drillstring.running.results import _File, check_readable
from drillstring.studies.runner import refuse_foreign

QUICK = replace(ds.presets.short_string(), numerics=ds.Numerics(t_ramp=0.0, threads=1))


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    """A finished short run of another case (60 rpm) to find in a folder."""
    path = tmp_path_factory.mktemp("trust") / "quiet.nc"
    ds.simulate(replace(QUICK, rpm=60.0), duration=0.02, path=path, progress=False, threads=1)
    return path


def _folder_with(result: Path, tmp_path: Path) -> Path:
    folder = tmp_path / "probe"
    folder.mkdir()
    (folder / "quiet.nc").write_bytes(result.read_bytes())
    return folder


def test_probe_refuses_a_folder_holding_another_cases_results(result, tmp_path):
    """whirl_probe into a folder whose quiet.nc holds another case: refused,
    naming the file, which stays byte-identical; with force it is replaced
    by this case's run."""
    folder = _folder_with(result, tmp_path)
    before = (folder / "quiet.nc").read_bytes()
    with pytest.raises(ValueError, match=r"quiet\.nc: holds the results of another case; left untouched"):
        ds.whirl_probe(QUICK, duration=0.04, kick_time=0.01, starts=("quiet",), out=folder, progress=False)
    assert (folder / "quiet.nc").read_bytes() == before
    ds.whirl_probe(QUICK, duration=0.04, kick_time=0.01, starts=("quiet",), out=folder, progress=False,
                   force=True)
    with ds.open_result(folder / "quiet.nc") as r:
        assert r.drillstring.case.rpm == QUICK.rpm


def test_same_case_results_are_reused_not_refused(result):
    """A file of the very case is not foreign (the probe and studies reuse it)."""
    with ds.open_result(result) as r:
        same = ds.dumps_case(r.drillstring.case)
    refuse_foreign([(same, str(result))], force=False)  # no error
    with pytest.raises(ValueError, match="another case"):
        refuse_foreign([(ds.dumps_case(QUICK), str(result))], force=False)


def test_probe_command_refuses_without_force(result, tmp_path):
    """`drillstring probe --out DIR` over another case's files exits 2 with
    the message and leaves them as they were (the refusal comes before any run)."""
    folder = _folder_with(result, tmp_path)
    before = (folder / "quiet.nc").read_bytes()
    out = subprocess.run([sys.executable, "-m", "drillstring", "probe", "--preset", "short-string",
                          "--out", str(folder), "--quiet"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 2, out.stderr
    assert "holds the results of another case" in out.stderr and "--force" in out.stderr
    assert "Traceback" not in out.stderr
    assert (folder / "quiet.nc").read_bytes() == before


def _damaged_copies(result: Path, tmp_path: Path) -> list[Path]:
    """Copies of the result with 64 zero bytes at every 512th offset that
    h5netcdf cannot open: the damage a torn write or a bad disk leaves."""
    data = result.read_bytes()
    damaged = []
    for off in range(512, len(data) - 64, 512):
        path = tmp_path / f"d{off}.nc"
        path.write_bytes(data[:off] + bytes(64) + data[off + 64:])
        try:
            _File(path, "r").close()  # h5netcdf's File, quiet when it fails to open
            path.unlink()
        except Exception:
            damaged.append(path)
    return damaged


def test_every_damaged_file_gets_the_clean_message(result, tmp_path):
    """Whatever HDF5 trips on (bad object headers, heaps, B-trees, links),
    open_result and resume raise one ValueError naming the file and saying
    it is damaged, and never let h5netcdf start on it."""
    damaged = _damaged_copies(result, tmp_path)
    assert len(damaged) >= 3  # the layout has several kinds of metadata to damage
    for path in damaged:
        with pytest.raises(ValueError, match=rf"{path.name}: not a readable result file .*damaged"):
            check_readable(path)
        with pytest.raises(ValueError, match=rf"{path.name}: "):
            ds.resume(path, progress=False)


def _values(path: Path) -> dict[str, np.ndarray]:
    """Every variable of a result file, read with h5py without its filters' checks."""
    import h5py

    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out


def test_changed_bytes_inside_the_data_are_caught(result, tmp_path):
    """Bytes overwritten where the file still opens (inside a data chunk,
    not its metadata) used to go unnoticed by report: every chunk now has a
    Fletcher-32 checksum, and ResultFile.verify (run by resume and report)
    reads them all. Over copies with 16 bytes of 0xA5 at an offset that
    still open: each one either fails verify naming the file, or holds
    values equal to the original's (the bytes fell in unused space) — never
    changed numbers read in silence; and some do fail (the damage hit data:
    a chunk, its index entry, its filter settings). 400 offsets drawn with a
    fixed seed, to keep the test's time bounded."""
    from drillstring.running.results import ResultFile

    data = result.read_bytes()
    original = _values(result)
    caught = 0
    path, kept = tmp_path / "d.nc", tmp_path / "damaged.nc"
    for off in sorted(np.random.default_rng(7).choice(len(data) - 16, 400, replace=False)):
        path.write_bytes(data[:off] + b"\xa5" * 16 + data[off + 16:])
        try:
            _File(path, "r").close()
        except Exception:
            continue  # metadata damage: test_every_damaged_file_gets_the_clean_message
        try:
            with ResultFile(path, None, (), {}, mode="r") as f:
                f.verify()
        except ValueError as e:
            assert str(e).startswith(f"{path}: "), e  # damaged, or no checkpoint left to read
            caught += 1
            if "damaged: " in str(e) and not kept.exists():  # the command line says it too, exit 2
                kept.write_bytes(path.read_bytes())
            continue
        try:
            now = _values(path)
        except Exception:
            continue  # h5py's own reading fails: not silent either
        # A torn checkpoint slot is the one thing allowed to differ: it has
        # its own CRC, and the other slot is used (module docstring of results).
        assert now.keys() == original.keys() and all(
            np.array_equal(now[k], original[k], equal_nan=True) for k in now if not k.startswith("checkpoint/")), off
    assert caught >= 3
    for command in ("report", "resume"):
        out = subprocess.run([sys.executable, "-m", "drillstring", command, str(kept)], capture_output=True,
                             text=True, timeout=120, cwd=tmp_path)
        assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
        assert out.stderr.startswith(f"drillstring: error: {kept}: damaged: "), out.stderr


def test_staging_and_damaged_files_on_the_command_line(result, tmp_path):
    """`drillstring resume X.nc.partial` and `report` of it or of a damaged
    file: exit 2, one line naming the file and what it is, no traceback, no
    'Exception ignored'."""
    staging = tmp_path / "run.nc.partial"
    staging.write_bytes(result.read_bytes())
    damaged = _damaged_copies(result, tmp_path)[0]
    for args, expected in (
        (["resume", str(staging)], "the staging file of a run stopped before its first checkpoint"),
        (["report", str(staging)], "the staging file of a run stopped before its first checkpoint"),
        (["resume", str(damaged)], "not a readable result file"),
        (["report", str(damaged)], "not a readable result file"),
    ):
        out = subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True, text=True,
                             timeout=120, cwd=tmp_path)
        assert out.returncode == 2, (args, out.stderr)
        lines = [line for line in out.stderr.splitlines() if line.startswith("drillstring: error:")]
        assert len(lines) == 1 and expected in lines[0], (args, out.stderr)
        assert "Traceback" not in out.stderr and "Exception ignored" not in out.stderr, (args, out.stderr)


def test_a_failed_run_stores_its_reason(tmp_path):
    """A run that fails (here the step-count limit) leaves status 'failed'
    and the message the user saw in its file; the report shows it."""
    case = replace(QUICK, numerics=ds.Numerics(t_ramp=0.0, threads=1, max_steps=40))
    path = tmp_path / "failed.nc"
    with pytest.raises(ds.SimulationError) as failure:
        ds.simulate(case, duration=1.0, path=path, progress=False, threads=1)
    with ds.open_result(path) as r:
        assert r.attrs["status"] == "failed"
        assert r.attrs["failure"] == str(failure.value) and "step-count limit" in r.attrs["failure"]
        assert r.sizes["time_probe"] >= 2  # what it ran before failing: enough for a report
    report = ds.report.make_report(path, tmp_path / "report")
    assert f"The run failed:** {failure.value}" in (report.parent / "report.md").read_text()


def test_a_signal_after_completion_exits_0_with_the_summary(tmp_path, monkeypatch, capsys):
    """SIGTERM (and Ctrl-C) arriving while the summary of a finished run is
    printed: the summary is printed whole, the exit code is 0, a note says
    nothing was lost — the run's file is complete."""
    import os
    import signal

    from drillstring import cli

    real = cli.format_summary

    def summary_with_a_signal(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)  # delivered now, in the middle of the summary
        return real(*args, **kwargs)

    monkeypatch.setattr(cli, "format_summary", summary_with_a_signal)
    out = tmp_path / "done.nc"
    code = cli.main(["run", "--preset", "short-string", "--set", "run.duration=0.02", "--set",
                     "numerics.t_ramp=0", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0
    assert "wall time" in captured.out + captured.err  # the summary's last line
    assert "SIGTERM after the run was complete: nothing was lost" in captured.err
    with ds.open_result(out) as r:
        assert r.attrs["status"] == "complete"
    assert signal.getsignal(signal.SIGTERM) is not None  # handlers restored


def test_plausibility_warnings_fire_and_stay_quiet_on_the_presets():
    """A rotary speed above 400 rpm and a WOB above the string's buoyed
    weight (the bit would lift the string) are warned of, naming the key;
    the presets at their own operating points get neither."""
    for name, make in ds.presets.PRESETS.items():
        messages = make().warnings()
        assert not any("rotary drilling" in m or "buoyed weight of the whole" in m for m in messages), name
    (fast,) = [m for m in replace(QUICK, rpm=1e6).warnings() if "rpm" in m]
    assert fast.startswith("operating.rpm = 1e+06 rpm is above the range of rotary drilling (0–400 rpm)")
    # The short string's buoyed weight by hand: Σ w_i L_i with w = ρ_s g A (1 − ρ_m/ρ_s).
    weight = sum(ds.formulas.buoyed_weight_per_length(s.od, s.id, 1300.0, 7850.0, 9.81) * s.length
                 for s in QUICK.sections)
    heavy = [m for m in replace(QUICK, wob_kN=300.0).warnings() if "buoyed weight of the whole" in m]
    assert heavy == [f"operating.wob_kN = 300 kN exceeds the buoyed weight of the whole string "
                     f"({weight / 1e3:.1f} kN): the bit would lift the string (hook load at rest "
                     f"{(weight - 300e3) / 1e3:.1f} kN)"]
    assert not [m for m in replace(QUICK, wob_kN=0.9 * weight / 1e3).warnings() if "whole" in m]


def test_threads_above_the_cores_are_capped_with_a_note(capsys):
    """threads = 100000 runs on the machine's cores, and says so."""
    import os

    solver = ds.Solver(QUICK, threads=100_000)
    assert solver._core.threads == (os.cpu_count() or 1)
    assert f"threads = 100000 is more than this machine's {os.cpu_count()} cores" in capsys.readouterr().err


def test_study_refuses_a_folder_holding_another_cases_results(result, tmp_path):
    """run_study into a folder whose result file for a case holds another
    case: refused before anything runs, the file left byte-identical."""
    study = ds.studies.Study("guard", QUICK, variants=({"rpm": 80.0},))
    (cid, _, _), = study.cases()
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / f"{cid}.nc").write_bytes(result.read_bytes())
    before = (folder / f"{cid}.nc").read_bytes()
    with pytest.raises(ValueError, match=rf"{cid}\.nc: holds the results of another case"):
        ds.studies.run_study(study, folder, workers=1, progress=False)
    assert (folder / f"{cid}.nc").read_bytes() == before


def test_probe_command_refuses_another_probes_table(result, tmp_path):
    """`drillstring probe --out DIR` where DIR/probe.nc is another case's
    probe table: exit 2 naming it, the table left byte-identical."""
    import xarray as xr

    folder = tmp_path / "probe"
    folder.mkdir()
    with ds.open_result(result) as r:
        xr.Dataset(attrs={"case_toml": r.attrs["case_toml"]}).to_netcdf(folder / "probe.nc", engine="h5netcdf")
    before = (folder / "probe.nc").read_bytes()
    out = subprocess.run([sys.executable, "-m", "drillstring", "probe", "--preset", "short-string",
                          "--out", str(folder), "--quiet"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 2 and "probe.nc: holds another probe's table" in out.stderr, out.stderr
    assert (folder / "probe.nc").read_bytes() == before


def test_every_entry_point_checks_its_arguments_the_same_way():
    """One validator behind simulate, whirl_probe, operating_map, run_study
    and modes: a non-case is a TypeError that says what to pass, a bad
    duration the same message everywhere, counts are integers."""
    from drillstring.analysis.modal import modes
    from drillstring.studies import run_study

    case = ds.presets.short_string()
    for call in (lambda: ds.simulate("x", 1.0), lambda: ds.whirl_probe("x"),
                 lambda: ds.operating_map("x", rpm=[60.0], wob_kN=[0.0]), lambda: modes("x")):
        with pytest.raises(TypeError, match="case must be a drillstring.Case, not str"):
            call()
    message = "duration = '5' s must be a positive finite number"
    for call in (lambda: ds.simulate(case, "5"), lambda: ds.whirl_probe(case, duration="5"),
                 lambda: ds.operating_map(case, rpm=[60.0], wob_kN=[0.0], duration="5")):
        with pytest.raises(ValueError, match=message):
            call()
    with pytest.raises(ValueError, match=r"workers = 0 must be None or an integer ≥ 1"):
        ds.whirl_probe(case, workers=0)
    with pytest.raises(ValueError, match=r"count = 0 must be None or an integer ≥ 1"):
        modes(case, count=0)
    with pytest.raises(TypeError, match="study must be a drillstring.studies.Study, not str"):
        run_study("S7", "out")


def test_a_disturbance_after_the_end_of_the_run_is_an_error():
    """A kick at 100 s in a 2 s run would silently never act: refused,
    naming the item and the run's end."""
    case = replace(ds.presets.short_string(), disturbances=(ds.Kick(t=100.0, from_bit=1.0, to_bit=20.0),))
    with pytest.raises(ValueError, match=r"disturbances\[0\] acts at t = 100 s, at or after the end of the run "
                                         r"\(duration = 2 s\)"):
        ds.simulate(case, 2.0)


def test_modes_above_the_buckling_load_say_what_they_are(tmp_path):
    """The straight string's modes and Campbell diagram mean little where the
    WOB buckles the straight string (docs/modal.md: the short string's
    collar hanging from 1 km of pipe buckles at ≈ 31–40 kN, below Lubinski's
    50.8 kN): a warning from the model's own straight state, from Python and,
    once and without a source line, from the command line; none at 20 kN,
    where the straight state is stable."""
    from drillstring.analysis import modal

    below, above = ds.presets.short_string(wob_kN=20.0), ds.presets.short_string(wob_kN=70.0)
    assert modal.straight_state_warning(below) is None
    message = modal.straight_state_warning(above)
    assert "operating.wob_kN = 70 kN buckles the straight string" in message
    assert "Lubinski's first-order load of sections[1] is 50.8 kN" in message
    with pytest.warns(modal.ModalWarning, match="straight string"):
        modal.modes(above, count=2, motion="lateral")
    p = subprocess.run([sys.executable, "-m", "drillstring", "modes", "--preset", "short-string", "--count", "2"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stderr.count("warning: operating.wob_kN = 70 kN buckles the straight string") == 1
    assert "ModalWarning" not in p.stderr and ".py:" not in p.stderr


_CRAWLING = """
import dataclasses, os, signal, threading, time
import numpy as np
import drillstring as ds
case = ds.presets.paper_bha()
# Table 2 with its diameters in inches read as millimetres: a 5 mm pipe in a
# 241 mm hole, whose multirate steps crawl on the wall (measured: one long
# step did not end in a minute).
case = dataclasses.replace(case, sections=tuple(dataclasses.replace(s, od=s.od / 25.4, id=s.id / 25.4)
                                                for s in case.sections))
solver = ds.Solver(case)
st = solver.state()
st["omega"][:, 2] = case.rotary_speed
above = case.length - solver.s_nodes
clearance = solver.node_properties()["clearance"]
bow = (above > 1.0) & (above < 200.0)
st["x"][bow, 0] = 1.05 * clearance[bow] * np.sin(np.pi * above[bow] / 200.0)
solver.set_state(t=5.0, **st)
# A suite started in the background inherits an ignored SIGINT: Python then
# installs no KeyboardInterrupt handler, and the Ctrl-C below would be dropped.
signal.signal(signal.SIGINT, signal.default_int_handler)
threading.Timer(3.0, os.kill, (os.getpid(), signal.SIGINT)).start()  # Ctrl-C in 3 s
started = time.perf_counter()
try:
    solver.advance(6.0)
    print("reached")
except KeyboardInterrupt:
    late = time.perf_counter() - started - 3.0
    x = solver.state()["x"]
    print(f"interrupted {late:.2f} s after the signal at t = {solver.t}, state finite: {bool(np.isfinite(x).all())}")
"""


def test_a_signal_stops_even_a_step_that_crawls_and_info_does_not_hang(tmp_path):
    """A step that crawls (the multirate windows of a 5 mm pipe pressed into
    the wall take thousands of window steps inside one long step) does not
    hold a signal: the run stops within a second of it (measured: 0.9 s with
    Ctrl-C; the old core went on until killed, > 35 s), at an accepted step
    with a finite state, and raises. And `drillstring info`'s cost estimate,
    which ran into the same crawl and hung, gives the step up at its second
    and ends (the test's 120 s timeout is the hang detector, not a speed
    figure)."""
    done = subprocess.run([sys.executable, "-c", _CRAWLING], capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("interrupted"), done.stdout
    late = float(done.stdout.split()[1])
    assert late < 5.0 and "state finite: True" in done.stdout, done.stdout
    case = ds.presets.paper_bha()
    case = replace(case, sections=tuple(replace(s, od=s.od / 25.4, id=s.id / 25.4) for s in case.sections))
    ds.save_case(case, tmp_path / "inches.toml")
    info = subprocess.run([sys.executable, "-m", "drillstring", "info", str(tmp_path / "inches.toml")],
                          capture_output=True, text=True, timeout=120, check=False)
    assert info.returncode == 0 and "cost estimate" in info.stdout, info.stdout + info.stderr
