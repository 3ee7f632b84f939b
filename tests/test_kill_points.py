"""A run killed at any moment keeps what it had checkpointed.

SIGKILL stops a process between two system calls: what is on disk is the
file as the writes made so far left it (the kernel keeps them). So instead
of killing a run at a random moment and hoping to hit a flush, these tests
record every write HDF5 makes while a result file is streamed (appends of
whole chunks, the tail at checkpoints, attribute updates) and rebuild the
file as it stands after each one of them: every kill point of the run.
"""

from __future__ import annotations

import io
import struct

import h5py
import numpy as np
import pytest
import xarray as xr
from test_results import small_case

import drillstring.running.results as results
from drillstring.running.simulate import _progress_attrs
from drillstring.running.solver import Solver
from drillstring.running.superblock import lookup3, settle_end_of_allocation


def test_lookup3_gives_the_reference_values_and_hdf5s_own_checksum(tmp_path):
    """Bob Jenkins' lookup3.c states hashlittle("", 0) = 0xdeadbeef and
    hashlittle("Four score and seven years ago", 0 / 1) = 0x17770551 /
    0xcd628161; and HDF5 checksums its superblock with it (the stored value
    of a file HDF5 just wrote)."""
    assert lookup3(b"") == 0xDEADBEEF
    assert lookup3(b"Four score and seven years ago") == 0x17770551
    assert lookup3(b"Four score and seven years ago", 1) == 0xCD628161
    path = tmp_path / "x.h5"
    with h5py.File(path, "w", fs_strategy="none") as f:
        f["x"] = np.arange(10.0)
    head = path.read_bytes()[:48]
    assert head[8] == 2  # superblock version 2
    assert struct.unpack_from("<I", head, 44)[0] == lookup3(head[:44])


class _WriteLog(io.BytesIO):
    """A file for HDF5 that remembers each write (and truncation) in order."""

    def __init__(self) -> None:
        super().__init__()
        self.ops: list[tuple[int, bytes | None]] = []

    def write(self, data) -> int:  # type: ignore[override]
        self.ops.append((self.tell(), bytes(data)))
        return super().write(data)

    def truncate(self, size: int | None = None) -> int:
        size = self.tell() if size is None else size
        self.ops.append((size, None))
        return super().truncate(size)


def _stream_run(monkeypatch, log: _WriteLog) -> tuple[int, list[float]]:
    """A short run streamed into `log` as `simulate` streams it, in fixed
    steps of simulated time (so the writes do not depend on the machine's
    speed): chunks of 16 probe samples and 2 snapshots so that it appends
    whole chunks many times, a checkpoint every other append. Returns the
    number of writes made when the file got its name (the rename of the
    file made under a temporary one: before it, a kill leaves no file), and
    the checkpoint times."""
    case = small_case(0.025)
    solver = Solver(case)
    solver.configure_sampling(case.run.probes, case.run.probe_rate, case.run.snapshot_rate)
    real_file = results._File  # h5netcdf's File, as ResultFile opens it

    class Recorded(real_file):
        def __init__(self, path, mode="r", **kw):
            super().__init__(log, mode, **kw)

    times = [0.0]
    renamed: list[int] = []
    with monkeypatch.context() as m:
        m.setattr(results, "_SERIES_CHUNK", 16)
        m.setattr(results, "_snapshot_chunk", lambda n_nodes: 2)
        m.setattr(results, "_File", Recorded)
        m.setattr(results.os, "replace", lambda src, dst: renamed.append(len(log.ops)))
        f = results.ResultFile("recorded.nc", solver, case.run.probes, _progress_attrs(solver, "running", 0.0, 0.0))
        f.checkpoint(solver.checkpoint())
        # Named once the first checkpoint is flushed, not before, and once only.
        assert renamed == [len(log.ops)]
        for k, t in enumerate(np.arange(1, 6) * 0.005):
            solver.advance(float(t))
            f.append(solver.take_samples())
            if k % 2:
                f.checkpoint(solver.checkpoint())
                times.append(solver.t)
            f.set_attrs(**_progress_attrs(solver, "running", float(k), float(k)))
        f.set_attrs(status="complete")
        f.close()
    assert len(renamed) == 1
    return renamed[0], times


def test_every_kill_point_resumes_or_leaves_no_file(monkeypatch, tmp_path):
    """A new result file is made under a temporary name and gets its own once
    its first checkpoint is on disk: a kill before that leaves no file under
    the name. At every write after it, the file as a kill there would leave
    it reopens for `resume` (which first moves the EOA up
    to blocks the kill caught written but not yet counted, see
    drillstring.superblock), holds an intact checkpoint, and after truncation
    to it holds exactly the uninterrupted run's samples up to that
    checkpoint: never an error, never a different number. Exact equality:
    the samples are the same bytes or the test fails."""
    log = _WriteLog()
    first, times = _stream_run(monkeypatch, log)
    complete = tmp_path / "complete.nc"
    complete.write_bytes(log.getvalue())
    with xr.open_dataset(complete) as r:
        assert r.sizes["time_probe"] == 51 and r.attrs["status"] == "complete"
        names = list(r.data_vars)
        first_dim = {name: r[name].dims[0] for name in names}
    # Raw stored values, read with h5py (a tenth of xarray's opening time at
    # each of the ≈ 430 kill points): the same bytes or the test fails.
    with h5py.File(complete, "r") as h:
        reference = {name: h[name][...] for name in names}
    image = bytearray()
    killed = tmp_path / "killed.nc"
    settled = 0
    for k, (at, data) in enumerate(log.ops):
        if data is None:
            del image[at:]
        else:
            image[len(image):at + len(data)] = bytes(max(0, at + len(data) - len(image)))
            image[at:at + len(data)] = data
        if k + 1 < first:
            continue
        killed.write_bytes(image)
        if settle_end_of_allocation(killed):
            settled += 1
        with results.ResultFile(killed, None, (), {}, mode="a") as f:
            cp = f.read_checkpoint()
            f.truncate(cp)
        assert cp["t"] in times, k
        with h5py.File(killed, "r") as h:
            assert h["time_probe"].shape[0] == cp["n_probe_samples"] and h["time"].shape[0] == cp["n_snapshots"], k
            for name in names:
                values = h[name][...]
                assert values.shape[0] == h[first_dim[name]].shape[0], (name, k)
                np.testing.assert_array_equal(values, reference[name][:values.shape[0]], err_msg=f"{name} at {k}")
    # The kills this repair is for do happen in such a run (HDF5 writes the
    # superblock after the index that points past its old EOA).
    assert settled > 0


def test_settling_refuses_a_file_that_a_writer_holds(tmp_path):
    """A file open for writing (HDF5 holds its lock) is not touched: the
    error names the file."""
    path = tmp_path / "busy.h5"
    with h5py.File(path, "w", locking=True) as f:
        f["x"] = np.arange(3.0)
        f.flush()
        with pytest.raises(ValueError, match="busy.h5: the file is in use"):
            settle_end_of_allocation(path)
    assert settle_end_of_allocation(path) is False  # closed, EOA at its end: nothing to do
    assert settle_end_of_allocation(tmp_path / "missing.nc") is False


def test_unchanged_attributes_are_not_rewritten(tmp_path):
    """A string attribute lives in HDF5's global heap: rewriting it, even
    with the same value, takes new heap space (a new 4 kB collection every
    few hundred rewrites), the kind of block a kill can catch referenced but
    not yet written. A run re-sets its status with every chunk; the file
    must not grow from that (numbers are rewritten in place)."""
    case = small_case(0.02)
    solver = Solver(case)
    solver.configure_sampling(case.run.probes, case.run.probe_rate, case.run.snapshot_rate)
    path = tmp_path / "attrs.nc"
    with results.ResultFile(path, solver, case.run.probes, _progress_attrs(solver, "running", 0.0, 0.0)) as f:
        f.checkpoint(solver.checkpoint())  # as a run does first; the file now has its name
        size = path.stat().st_size
        for k in range(400):
            f.set_attrs(**_progress_attrs(solver, "running", float(k), float(k)))
        assert path.stat().st_size == size
        assert f.attrs()["wall_time"] == 399.0 and f.attrs()["status"] == "running"
