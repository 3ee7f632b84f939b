"""Result files: streamed NetCDF, plain-xarray readability, checkpoints and
bit-for-bit resume after Ctrl-C or a kill, bounded memory."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import replace
from pathlib import Path

import h5netcdf
import h5py
import numpy as np
import pytest
import xarray as xr

import drillstring as ds
from drillstring.input.casefile import loads_case, save_case
from drillstring.running.results import ResultFile
from drillstring.running.superblock import settle_end_of_allocation


def small_case(duration: float = 0.3) -> ds.Case:
    """The short preset string with a 0.01 s ramp: about 8 s of wall time for 0.5 s."""
    case = ds.presets.short_string()
    return replace(case, numerics=replace(case.numerics, t_ramp=0.01),
                   run=replace(case.run, duration=duration, probes=(3.0, 10.0), probe_rate=2000.0,
                               snapshot_rate=100.0, checkpoint_every=0.5))


def test_file_matches_memory_and_opens_in_plain_xarray(tmp_path):
    """The streamed file holds exactly the samples an in-memory run returns,
    with units, the case as TOML (round-tripping to the same Case), version,
    git hash and status; plain xarray opens it."""
    case = small_case(0.02)
    path = tmp_path / "r.nc"
    kw = dict(probes=case.run.probes, probe_rate=case.run.probe_rate, snapshot_rate=case.run.snapshot_rate,
              progress=False)
    on_disk = ds.simulate(case, 0.02, path=path, **kw)
    in_memory = ds.simulate(case, 0.02, **kw)
    plain = xr.open_dataset(path)
    for name in in_memory.data_vars:
        np.testing.assert_array_equal(plain[name].values, in_memory[name].values, err_msg=name)
        assert plain[name].attrs["units"] == in_memory[name].attrs["units"]
    np.testing.assert_array_equal(plain.time_probe.values, in_memory.time_probe.values)
    assert plain.attrs["status"] == "complete" and plain.attrs["simulated_time"] == 0.02
    assert plain.attrs["git_hash"] and plain.attrs["drillstring_version"] == ds.__version__
    assert loads_case(plain.attrs["case_toml"]) == case
    assert plain.sizes["time_probe"] == 41 and plain.sizes["time"] == 3
    plain.close()
    on_disk.close()


def test_probe_samples_do_not_depend_on_the_snapshots():
    """A probe sample evaluates only the stations it reads (Model::eval_stations
    around each probe, the surface and the bit; the dense output on those
    stations), a snapshot the whole string. Both give each station the same
    values, so the probe series are the same bit for bit whether every probe
    instant is also a snapshot instant (the whole evaluation) or only every
    hundredth is — on the short string pushed into the wall (contact,
    friction, and the multirate windows' own dense output)."""
    push = ds.Push(t=0.0, force=3000.0, from_bit=0.5, to_bit=40.0)
    case = ds.presets.short_string(disturbances=(push,))
    case = replace(case, numerics=replace(case.numerics, t_ramp=0.01))
    kw = dict(probes=(3.0, 10.0, 60.0), probe_rate=2000.0, progress=False, threads=1)
    every = ds.simulate(case, 0.1, snapshot_rate=2000.0, **kw)
    few = ds.simulate(case, 0.1, snapshot_rate=20.0, **kw)
    assert float(every.contact_force.max()) > 0, "the push must press the string into the wall"
    series = [v for v in every.data_vars if "time_probe" in every[v].dims]
    assert "probe_ar" in series and "surface_torque" in series
    for name in series:
        np.testing.assert_array_equal(few[name].values, every[name].values, err_msg=name)


def _sigint_default() -> None:
    # A suite started in the background inherits an ignored SIGINT, which
    # Python then keeps ignoring: give the child the default disposition.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "drillstring", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default, **kw)


def same_results(a: Path, b: Path) -> None:
    """Every sample, and the final checkpoint state, identical bit for bit."""
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        assert x.sizes == y.sizes
        for name in x.data_vars:
            np.testing.assert_array_equal(x[name].values, y[name].values, err_msg=name)
        for k in ("solver_accepted", "solver_rejected", "solver_rhs_evals", "simulated_time"):
            assert x.attrs[k] == y.attrs[k], k
    finals = []
    for path in (a, b):
        with ResultFile(path, None, (), {}, mode="r") as f:
            finals.append(f.read_checkpoint())
    np.testing.assert_array_equal(finals[0]["y"], finals[1]["y"])
    assert finals[0]["t"] == finals[1]["t"]


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    """The interruption tests need a run that lasts seconds of wall time:
    explicit Dormand–Prince on the short string (the IMEX stepper would
    finish 0.5 s before the signal arrives; its bit-for-bit continuation is
    tested in test_integrator.py). Shared by the module's tests, read only."""
    path = tmp_path_factory.mktemp("interrupted") / "small.toml"
    case = small_case(0.3)
    save_case(replace(case, numerics=replace(case.numerics, integrator="dopri5")), path)
    return path


@pytest.fixture(scope="module")
def reference(case_file):
    """The uninterrupted run, made once for the module (the tests only read it)."""
    out = case_file.parent / "reference.nc"
    p = cli("run", str(case_file), "--out", str(out), "--quiet")
    assert p.wait(timeout=300) == 0, p.stderr.read()
    return out


def wait_for_samples(path: Path, timeout: float = 60.0) -> None:
    """Until the run has written its first chunks. The writer holds the file,
    so peek without HDF5's file lock and retry on a half-written read."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        time.sleep(0.2)
        try:
            with h5py.File(path, "r", locking=False) as f:
                if float(np.ravel(f.attrs.get("simulated_time", 0.0))[0]) > 0.03:
                    return
        except (OSError, ValueError, KeyError):
            pass
    raise AssertionError("the run wrote nothing")


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_run_resumes_bit_for_bit(tmp_path, case_file, reference, signum, code):
    """Ctrl-C (SIGINT) and SIGTERM (kill, batch schedulers) stop the run
    between chunks with a final checkpoint (exit 130 or 143 = 128 + 15,
    status 'interrupted', a hint how to resume); `drillstring resume`
    continues to the same samples and final state, bit for bit, as the
    uninterrupted run — the stepper's step size and error memory, the FSAL
    derivative and the sampler's clock are all restored."""
    out = tmp_path / "interrupted.nc"
    p = cli("run", str(case_file), "--out", str(out), "--quiet")
    wait_for_samples(out)
    p.send_signal(signum)
    assert p.wait(timeout=60) == code
    assert "drillstring resume" in p.stderr.read()
    with xr.open_dataset(out) as r:
        assert r.attrs["status"] == "interrupted"
        assert 0.0 < r.attrs["simulated_time"] < 0.3
    q = cli("resume", str(out), "--quiet")
    assert q.wait(timeout=300) == 0, q.stderr.read()
    same_results(out, reference)


def test_killed_run_keeps_its_samples_and_resumes(tmp_path, case_file, reference):
    """SIGKILL (no chance to clean up): the file opens with what was flushed
    once its end-of-allocation address is settled (what `resume` does first;
    a kill inside a flush can leave it short of the last blocks written, see
    test_kill_points.py for every kill point), and resume from the last
    periodic checkpoint (every 0.5 s of wall time here) reproduces the
    uninterrupted run bit for bit."""
    out = tmp_path / "killed.nc"
    p = cli("run", str(case_file), "--out", str(out), "--quiet")
    wait_for_samples(out)
    time.sleep(1.0)
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=60)
    settle_end_of_allocation(out)
    with xr.open_dataset(out) as r:
        assert r.sizes["time_probe"] > 0 and np.isfinite(r.probe_x.values).all()
    q = cli("resume", str(out), "--quiet")
    assert q.wait(timeout=300) == 0, q.stderr.read()
    same_results(out, reference)


def twin_runs(tmp_path: Path, duration: float, *names: str) -> list[Path]:
    """The same small run written to each of the named files."""
    case = small_case(duration)
    paths = [tmp_path / name for name in names]
    for path in paths:
        ds.simulate(case, duration, probes=case.run.probes, probe_rate=case.run.probe_rate,
                    snapshot_rate=case.run.snapshot_rate, path=path, progress=False).close()
    return paths


def test_torn_checkpoint_falls_back_to_the_other_slot(tmp_path):
    """A kill while a checkpoint is being written leaves its slot with a
    checksum that does not match: resume takes the other slot (the previous
    checkpoint, here the one written at t = 0) and still reproduces the
    uninterrupted run bit for bit. One changed value must be detected
    (CRC-32 catches every single-word change)."""
    path, reference = twin_runs(tmp_path, 0.03, "torn.nc", "reference.nc")
    with ResultFile(path, None, (), {}, mode="r") as f:
        final = f.read_checkpoint()
    assert final["t"] == pytest.approx(0.03)
    with h5py.File(path, "r+") as h:
        slots = [h["checkpoint"][name] for name in ("slot0", "slot1")]
        newest = max(slots, key=lambda d: d[1])  # [crc32, sequence, ...]
        newest[10] = newest[10] * (1 + 2**-52) + 2**-1074
    with ResultFile(path, None, (), {}, mode="r") as f:
        assert f.read_checkpoint()["t"] == 0.0
    ds.resume(path, progress=False).close()
    same_results(path, reference)


def test_file_with_the_earlier_single_checkpoint_still_resumes(tmp_path):
    """Result files written before the two slots hold one checkpoint, y as a
    variable and the scalars as attributes of group ``checkpoint``; they
    still resume, and extending one continues exactly as extending the same
    run stored in slots does (same steps, same samples, bit for bit)."""
    old, new = twin_runs(tmp_path, 0.02, "old.nc", "new.nc")
    with ResultFile(old, None, (), {}, mode="r") as f:
        cp = f.read_checkpoint()
    with h5py.File(old, "r+") as h:  # back to the earlier layout
        for name in ("slot0", "slot1", "record"):
            del h["checkpoint"][name]
    with h5netcdf.File(old, "a") as f:
        group = f.groups["checkpoint"]
        group.dimensions["state"] = cp["y"].size
        group.create_variable("y", ("state",), data=cp["y"])
        for key, value in cp.items():
            if key != "y":
                group.attrs[key] = int(value) if isinstance(value, bool) else value
    for p in (old, new):
        ds.resume(p, duration=0.04, progress=False).close()
    same_results(old, new)


def test_finished_run_extends_to_a_longer_duration(tmp_path):
    """resume --duration continues a complete run; the extension carries on
    from the final state (time grid continuous, no repeated samples); without
    a duration a complete run is returned as it is, and a duration it has
    passed is refused."""
    path = tmp_path / "r.nc"
    case = small_case(0.06)
    ds.simulate(case, 0.06, probes=(3.0,), probe_rate=1000.0, snapshot_rate=100.0, path=path,
                progress=False).close()
    same = ds.resume(path, progress=False)  # nothing left to run: the result as it is
    assert same.attrs["status"] == "complete" and abs(float(same.time_probe.values[-1]) - 0.06) < 1e-12
    cpu_first = float(same.attrs["cpu_time"])
    same.close()
    with pytest.raises(ValueError, match="must exceed"):
        ds.resume(path, duration=0.05, progress=False)
    result = ds.resume(path, duration=0.1, progress=False)
    t = result.time_probe.values
    assert t[0] == 0.0 and abs(t[-1] - 0.1) < 1e-12 and np.all(np.diff(t) > 0)
    assert result.attrs["status"] == "complete"
    # The CPU clock, like the wall clock, carries on over the extension: a
    # 0.04 s extension costs some CPU, and the process's clock cannot run
    # faster than one thread's wall time by more than the run's one thread
    # (threads=1 here) plus the clock's tick.
    assert 0.0 < cpu_first < float(result.attrs["cpu_time"])
    assert float(result.attrs["cpu_time"]) <= float(result.attrs["wall_time"]) * 1.05 + 0.05
    result.close()


def test_a_file_from_before_the_cpu_clock_resumes_with_it_unknown(tmp_path):
    """A result file written before runs recorded their CPU time resumes;
    its CPU time is then unknown (NaN), not the extension's alone."""
    path = tmp_path / "r.nc"
    ds.simulate(small_case(0.02), 0.02, probes=(3.0,), probe_rate=1000.0, snapshot_rate=100.0, path=path,
                progress=False).close()
    with h5netcdf.File(path, "a") as f:
        del f.attrs["cpu_time"], f.attrs["cpu_time_units"]
    with ds.resume(path, duration=0.04, progress=False) as result:
        assert result.attrs["status"] == "complete" and np.isnan(float(result.attrs["cpu_time"]))


MEMORY_SCRIPT = textwrap.dedent("""
    import resource, sys
    from dataclasses import replace
    import drillstring as ds
    case = ds.presets.short_string()
    case = replace(case, numerics=replace(case.numerics, t_ramp=0.01))
    ds.simulate(case, float(sys.argv[1]), probe_rate=5000.0, snapshot_rate=20000.0,
                path=sys.argv[2], progress=False).close()
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
""")


def test_memory_does_not_grow_with_duration(tmp_path):
    """Samples stream to disk: a run twice as long (≈ 18 MB more of float32
    snapshots, before compression) peaks at about the same resident memory.
    10 MB allows for allocator noise and the chunk-sized write buffers;
    keeping the samples would add ≥ 18 MB."""
    rss = []
    for k, duration in enumerate((0.15, 0.3)):
        out = subprocess.run([sys.executable, "-c", MEMORY_SCRIPT, str(duration), str(tmp_path / f"m{k}.nc")],
                             capture_output=True, text=True, timeout=600, check=True)
        rss.append(int(out.stdout.split()[-1]) / 1024)  # MB (ru_maxrss is in kB on Linux)
    sizes = []
    for k in range(2):
        with xr.open_dataset(tmp_path / f"m{k}.nc") as r:
            sizes.append(r.nbytes)  # the data's size in memory, uncompressed
    grown = sizes[1] - sizes[0]
    print(f"peak RSS {rss[0]:.1f} MB and {rss[1]:.1f} MB; data grew by {grown / 1e6:.1f} MB")
    assert grown > 15e6, grown
    assert rss[1] - rss[0] < 10, rss


def test_resume_checks_before_touching_the_file(tmp_path):
    """A resume with a bad duration is refused and leaves every sample in
    place; a file whose final checkpoint was written but whose status was
    not (killed in between) is completed, not failed; a NetCDF file that is
    not a drillstring result is a ValueError naming it."""
    path = tmp_path / "r.nc"
    case = small_case(0.04)
    ds.simulate(case, 0.04, probes=(3.0,), probe_rate=1000.0, snapshot_rate=100.0, path=path,
                progress=False).close()
    with xr.open_dataset(path) as r:
        n = r.sizes["time_probe"]
    with pytest.raises(ValueError, match="must exceed"):
        ds.resume(path, duration=0.01, progress=False)
    with xr.open_dataset(path) as r:
        assert r.sizes["time_probe"] == n
    with h5py.File(path, "a") as f:
        f.attrs["status"] = "running"
    result = ds.resume(path, progress=False)
    assert result.attrs["status"] == "complete" and result.sizes["time_probe"] == n
    result.close()
    other = tmp_path / "other.nc"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(other, engine="h5netcdf")
    with pytest.raises(ValueError, match="other.nc"):
        ds.resume(other, progress=False)
    junk = tmp_path / "junk.nc"
    junk.write_text("not a file")
    with pytest.raises(ValueError, match="junk.nc"):
        ds.resume(junk, progress=False)


def test_run_refuses_to_overwrite_an_unfinished_result(tmp_path, case_file):
    """`drillstring run` will not overwrite a run that can still be resumed
    (exit 2, pointing at resume) unless --force is given."""
    out = tmp_path / "u.nc"
    short = small_case(0.03)
    ds.simulate(short, 0.03, probes=(3.0,), path=out, progress=False).close()
    with h5py.File(out, "a") as f:
        f.attrs["status"] = "interrupted"
    p = cli("run", str(case_file), "--out", str(out), "--quiet", "--duration", "0.02")
    assert p.wait(timeout=120) == 2 and "drillstring resume" in p.stderr.read()
    p = cli("run", str(case_file), "--out", str(out), "--quiet", "--duration", "0.02", "--force")
    assert p.wait(timeout=120) == 0, p.stderr.read()
    assert "overwriting" in p.stderr.read()


def test_run_leaves_any_existing_file_byte_identical(tmp_path, case_file):
    """No silent data loss: a finished result, a foreign NetCDF file and a
    text file at --out are left byte for byte as they were (exit 2, the
    message names the file and --force)."""
    finished = tmp_path / "finished.nc"
    ds.simulate(small_case(0.03), 0.03, probes=(3.0,), path=finished, progress=False).close()
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(foreign, engine="h5netcdf")
    text = tmp_path / "notes.txt"
    text.write_text("field notes\n")
    for path in (finished, foreign, text):
        before = path.read_bytes()
        p = cli("run", str(case_file), "--out", str(path), "--quiet", "--duration", "0.02")
        assert p.wait(timeout=120) == 2
        message = p.stderr.read()
        assert str(path) in message and "--force" in message, message
        assert path.read_bytes() == before, path


def test_result_file_survives_many_flushes(tmp_path):
    """A long run flushes its file and re-sets its statistics about once a
    second; with HDF5's attribute creation order tracked, every update
    advanced an index that overflows at 65 535 (a 300 s paper run died after
    1.5 h). 70 000 updates (17 500 flushes of four changed attributes; with
    tracking on, h5py fails at the 65 535th attribute write, measured) must
    go through and read back."""
    from drillstring.running.results import ResultFile

    solver = ds.Solver(ds.presets.short_string())
    solver.configure_sampling([5.0], 100.0, 10.0)
    path = tmp_path / "long.nc"
    f = ResultFile(path, solver, (5.0,), {"status": "running"})
    for k in range(17_500):
        f.set_attrs(simulated_time=float(k), solver_accepted=k, wall_time=0.5 * k, solver_rejected=k + 1)
    f.close()
    with xr.open_dataset(path) as r:
        assert r.attrs["solver_accepted"] == 17_499 and r.attrs["solver_rejected"] == 17_500


def test_file_is_whole_even_if_h5netcdf_leaves_a_variable_behind(tmp_path, monkeypatch):
    """A result file's time dimensions grow by h5netcdf resizing every
    variable attached to them. Once, in a Dask worker, a variable was left
    behind and h5py raised "Index (0) out of range" on its first write. With
    h5netcdf's resize of the variables suppressed altogether (only the
    dimension's own scale grows), a run must still write a file in which every
    probe and snapshot variable has its dimension's length and the samples of
    an unpatched run, bit for bit."""
    from h5netcdf.dimensions import Dimension

    def run(path):
        solver = ds.Solver(ds.presets.short_string())
        solver.configure_sampling([5.0], 100.0, 10.0)
        f = ResultFile(path, solver, (5.0,), {"status": "running"})
        solver.advance(0.3)
        f.append(solver.take_samples())
        f.close()
        with xr.open_dataset(path) as r:
            return {k: r[k].values.copy() for k in r.data_vars if r[k].dims and r[k].dims[0] in ("time", "time_probe")}

    whole = run(tmp_path / "whole.nc")
    monkeypatch.setattr(Dimension, "_resize", lambda self, size: self._h5ds.resize((size,)))
    patched = run(tmp_path / "patched.nc")
    assert whole.keys() == patched.keys() and len(whole) > 10
    for k in whole:
        np.testing.assert_array_equal(patched[k], whole[k], err_msg=k)


def test_axial_force_and_torque_along_the_string_on_request():
    """run.snapshot_fields may ask for the axial force and torque at every
    node: at rest the force runs from the hook load at the top (less node
    0's half element of weight, ≈ 0.5 kN, within 1 %) to −WOB at the bit
    (within the bit node's half element, 1 %), crossing zero at the static
    neutral point (plots.neutral_point) within one 1 m collar element; they
    are not stored unless asked for."""
    from drillstring.output import plots

    case = ds.presets.short_string(wob_kN=70.0)
    asked = replace(case, run=replace(case.run, snapshot_fields=("x", "y", "axial_force", "torque")))
    result = ds.simulate(asked, 0.2, threads=1, progress=False)
    force, s = result.axial_force.values[0], result.s.values
    assert force[0] == pytest.approx(float(result.hook_load.values[0]), rel=0.01)
    assert force[-1] == pytest.approx(-70e3, rel=0.01)
    k = int(np.flatnonzero(np.diff(np.sign(force)))[0])
    crossing = s[k] + (s[k + 1] - s[k]) * force[k] / (force[k] - force[k + 1])
    assert crossing == pytest.approx(plots.neutral_point(result), abs=1.0)
    assert result.torque.dims == ("time", "s")
    plain = ds.simulate(case, 0.2, threads=1, progress=False)
    assert "axial_force" not in plain and "torque" not in plain
