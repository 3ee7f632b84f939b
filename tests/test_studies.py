"""Parameter studies: presets, executors (process pool and Dask), restarts,
failures and summaries."""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import drillstring as ds
from drillstring import studies
from drillstring.output.study_summary import summarize_case


def tiny_base(duration: float = 0.01) -> ds.Case:
    """100 m of pipe over 50 m of collar and the bit: ~1 s of wall time per 0.01 s."""
    case = ds.presets.short_string(pipe_length=100.0, collar_length=50.0)
    return dataclasses.replace(
        case, numerics=dataclasses.replace(case.numerics, t_ramp=duration / 4),
        run=dataclasses.replace(case.run, duration=duration, probes=(3.0, 10.0), probe_rate=1000.0,
                                snapshot_rate=200.0))


def sweep() -> studies.Study:
    return studies.Study("2x2", tiny_base(), axes=(("rpm", (60.0, 100.0)), ("wob_kN", (30.0, 50.0))))


def test_apply_changes_by_path():
    """Changes reach nested fields and the single-stabilizer shortcut; a
    wrong path is a ValueError naming it."""
    base = ds.presets.paper_bha(stabilizer=ds.Stabilizer(15.0, 1.0, 0.239))
    case = studies.apply_changes(base, {"rpm": 60.0, "contact.mu_d": 0.3,
                                        "stabilizers[0].distance_from_bit": 25.0})
    assert case.rpm == 60.0 and case.contact.mu_d == 0.3 and case.stabilizers[0].distance_from_bit == 25.0
    assert studies.apply_changes(base, {"stabilizer": None}).stabilizers == ()
    with pytest.raises(ValueError, match="contact.mu"):
        studies.apply_changes(base, {"contact.mu": 0.3})
    with pytest.raises(ValueError, match="stabilizers\\[3\\]"):
        studies.apply_changes(base, {"stabilizers[3].od": 0.2})
    # Validated together, whatever the order: h_min above today's h_max is
    # fine when h_max rises in the same change set.
    steps = studies.apply_changes(base, {"numerics.h_min": 2e-3, "numerics.h_max": 1e-2})
    assert (steps.numerics.h_min, steps.numerics.h_max) == (2e-3, 1e-2)
    with pytest.raises(ValueError, match="h_min"):
        studies.apply_changes(base, {"numerics.h_min": 2e-3})


def test_every_preset_builds_its_cases():
    """The seven studies of STUDIES.md, with their operating points."""
    counts = {"S1": 1, "S2": 4, "S3": 9, "S4": 5, "S5": 4, "S6": 5, "S7": 54}
    for key, n in counts.items():
        cases = studies.preset(key).cases()
        assert len(cases) == n, key
        assert len({cid for cid, _, _ in cases}) == n
    s7 = studies.preset("S7").cases()
    ods = sorted({c.stabilizers[0].od for _, _, c in s7 if c.stabilizers})
    assert ods == [0.231, 0.239]
    assert {(c.rpm, c.wob_kN) for _, _, c in s7} == {(40, 50), (40, 150), (60, 110), (100, 50), (100, 70), (100, 150)}
    s5 = studies.preset("S5").cases()
    assert [c.stabilizers[0].od for _, _, c in s5] == [0.235, 0.231, 0.220, 0.200]
    assert all(c.stabilizers[0].distance_from_bit == 15.0 for _, _, c in s5)


def data_of(path: Path) -> dict[str, np.ndarray]:
    with xr.open_dataset(path) as r:
        return {k: r[k].values.copy() for k in r.data_vars}


def test_local_pool_and_dask_cluster_agree(tmp_path):
    """The same 2 × 2 sweep on the local process pool and on a Dask
    LocalCluster with real worker processes gives identical indexes (but for
    wall times) and bit-identical result files: a case's result depends on
    the case alone."""
    pytest.importorskip("dask.distributed")
    local = studies.run_study(sweep(), tmp_path / "local", workers=2, threads=1, progress=False)
    dask = studies.run_study(sweep(), tmp_path / "dask", workers=2, threads=1, dask="local", progress=False)
    assert [r["status"] for r in local] == ["complete"] * 4
    def strip(rows):  # NaN compares unequal to itself: compare its text
        return [{k: (repr(v) if v != v else v) for k, v in r.items() if k != "wall_time"} for r in rows]

    assert strip(local) == strip(dask)
    for row in local:
        a, b = data_of(tmp_path / "local" / f"{row['case_id']}.nc"), data_of(tmp_path / "dask" / f"{row['case_id']}.nc")
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"{row['case_id']} {k}")


def test_failed_case_is_recorded_and_others_finish(tmp_path):
    """A case whose minimum step cannot be met fails with SimulationError;
    it is recorded with its error and the other cases complete."""
    study = studies.Study("fail", tiny_base(), variants=(
        {"rpm": 60.0}, {"rpm": 80.0, "numerics.h_min": 1e-3, "numerics.h_max": 1e-2}, {"rpm": 100.0}))
    rows = studies.run_study(study, tmp_path, workers=2, threads=1, progress=False)
    status = {r["case_id"]: r["status"] for r in rows}
    assert list(status.values()) == ["complete", "failed", "complete"]
    failed = rows[1]
    assert "SimulationError" in failed["error"] and "h_min" in failed["error"]
    assert studies.read_index(tmp_path)[1]["status"] == "failed"


RUNNER = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[2])
    from test_studies import sweep
    from drillstring import studies
    studies.run_study(sweep(), sys.argv[1], workers=1, threads=1, progress=False)
""")


def test_killed_study_reruns_only_missing_cases(tmp_path):
    """Kill a study after its first case finished; running it again leaves
    finished files untouched (same modification time and contents) and runs
    the rest, ending with every case complete."""
    out = tmp_path / "study"
    p = subprocess.Popen([sys.executable, "-c", RUNNER, str(out), str(Path(__file__).parent)],
                         start_new_session=True)
    deadline = time.time() + 120
    done: list[dict] = []
    while time.time() < deadline and not done:
        time.sleep(0.3)
        if (out / "index.csv").exists():
            done = [r for r in studies.read_index(out) if r["status"] == "complete"]
    assert done, "no case finished"
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    first = out / f"{done[0]['case_id']}.nc"
    stamp = first.stat().st_mtime_ns
    before = data_of(first)
    rows = studies.run_study(sweep(), out, workers=2, threads=1, progress=False)
    assert [r["status"] for r in rows] == ["complete"] * 4
    assert first.stat().st_mtime_ns == stamp
    after = data_of(first)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


@pytest.mark.parametrize("killed_at", ["before the checkpoint group", "before its slots were written"])
def test_case_killed_before_its_first_checkpoint_runs_afresh(tmp_path, killed_at):
    """A case killed right after its file was made (status 'running', no
    intact checkpoint yet: the moment a killed study often catches the case
    that a freed worker had just started) is run again from t = 0 instead of
    failing on a resume with nothing to resume; it ends as a clean run does."""
    import h5py

    from drillstring.input.casefile import dumps_case
    from drillstring.studies.runner import run_case

    case = tiny_base()
    toml = dumps_case(case)
    clean, killed = tmp_path / "clean.nc", tmp_path / "killed.nc"
    for path in (clean, killed):
        run_case(toml, str(path), threads=1)
    with h5py.File(killed, "r+") as h:
        h.attrs["status"] = "running"
        group = h["checkpoint"]
        if killed_at == "before the checkpoint group":
            del h["checkpoint"]
        else:
            for name in ("slot0", "slot1"):
                group[name][...] = np.nan
    run_case(toml, str(killed), threads=1)
    with xr.open_dataset(killed) as r:
        assert r.attrs["status"] == "complete"
    before, after = data_of(clean), data_of(killed)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)


def test_summary_matches_metrics_from_files(tmp_path):
    """The index row of a finished case equals the summary computed afresh
    from its result file, and its GRMS equals metrics.max_grms on the probe
    signal with the documented settling time and window."""
    from drillstring import metrics

    rows = studies.run_study(studies.Study("one", tiny_base(0.02)), tmp_path, workers=1, threads=1,
                             progress=False)
    row = rows[0]
    path = tmp_path / f"{row['case_id']}.nc"
    fresh = summarize_case(path)
    for k, v in fresh.items():
        if k != "wall_time":
            assert row[k] == v or (v != v and row[k] != row[k]), k
    with xr.open_dataset(path) as r:
        dt = float(np.median(np.diff(r.time_probe.values)))
        g = metrics.max_grms(r.probe_ar.sel(probe=3.0).values, dt, window=row["grms_window_s"],
                             settle=row["grms_settle_s"])
    assert row["grms_3m"] == pytest.approx(g, rel=1e-12)


def test_smoke_versions_of_every_preset_run(tmp_path):
    """Each preset's smoke version (two cases per axis, 0.02 s each, on the
    full 10 km string) runs end to end and completes every case (on one
    pool: a caller's executor is used and left running)."""
    import concurrent.futures as cf
    import multiprocessing

    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        for key in studies.PRESETS:
            study = studies.preset(key).smoke(0.01)
            rows = studies.run_study(study, tmp_path / key, executor=pool, threads=1, progress=False)
            assert rows and all(r["status"] == "complete" for r in rows), (key, rows)


def test_study_report_tables_and_figures(tmp_path):
    """An S7-like study (two operating points × none / two stabilizer
    positions of one OD): the report holds the index, the GRMS matrix whose
    cells are the index's GRMS values, the regime map and the position curve
    (the cases' own reports, linked from it, are checked in test_cli's
    study-report test, which renders them anyway)."""
    from drillstring.studies.study_report import grms_matrix, study_report

    variants = tuple({"rpm": r, "wob_kN": w, "stabilizer": s}
                     for r, w in ((60.0, 30.0), (100.0, 50.0))
                     for s in (None, ds.Stabilizer(10.0, 1.0, 0.2), ds.Stabilizer(20.0, 1.0, 0.2)))
    study = studies.Study("matrix", tiny_base(), variants=variants)
    rows = studies.run_study(study, tmp_path, workers=2, threads=1, progress=False)
    table = grms_matrix(rows)[0.2]
    assert table["columns"] == ["none", 10.0, 20.0]
    assert table["rows"] == [(60.0, 30.0), (100.0, 50.0)]
    by_id = {r["case_id"]: r["grms_max"] for r in rows}
    assert table["values"][1, 2] == by_id["rpm100_wob_kN50_stabilizer20m-200mm"]
    assert table["values"][0, 0] == by_id["rpm60_wob_kN30_stabilizernone"]
    report = study_report(tmp_path, case_reports=False)
    text = report.read_text()
    assert "GRMS by operating point and stabilizer" in text and "rpm60_wob_kN30_stabilizernone" in text
    for name in ("grms_matrix_200mm.png", "regime_map.png"):
        assert (tmp_path / name).stat().st_size > 5000


def test_dask_scheduler_address(tmp_path):
    """run_study(dask=ADDRESS) connects to a running scheduler (here a
    LocalCluster with real worker processes) and runs the cases there."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        rows = studies.run_study(studies.Study("one", tiny_base()), tmp_path, dask=cluster.scheduler_address,
                                 threads=1, progress=False)
    assert rows[0]["status"] == "complete"
    assert (tmp_path / f"{rows[0]['case_id']}.nc").exists()


def test_study_file_with_stabilizer_variants(tmp_path):
    """A study file whose variants set the stabilizer as a table of its
    fields: the cases get that stabilizer, and bad tables are clear errors."""
    ds.save_case(tiny_base(), tmp_path / "base.toml")
    (tmp_path / "s.toml").write_text(
        '[study]\nbase = "base.toml"\n'
        '[[variants]]\nstabilizer = {distance_from_bit = 10.0, length = 1.0, od = 0.2}\n'
        '[[variants]]\nrpm = 60.0\n')
    study = studies.load_study(tmp_path / "s.toml")
    cases = study.cases()
    assert cases[0][2].stabilizers == (ds.Stabilizer(10.0, 1.0, 0.2),) and cases[1][2].rpm == 60.0
    (tmp_path / "bad.toml").write_text('study = 3\n')
    with pytest.raises(ValueError, match="must be tables"):
        studies.load_study(tmp_path / "bad.toml")


def test_study_file_with_case_file_paths_and_starts(tmp_path):
    """The format of docs/studies.md: axes named by case-file paths
    (operating.rpm, contact.mu_d) and starts; unknown [study] keys and a bad
    path are errors naming them."""
    ds.save_case(tiny_base(), tmp_path / "base.toml")
    (tmp_path / "s.toml").write_text(
        '[study]\nbase = "base.toml"\nstarts = ["quiet", "backward"]\nkick_time = 0.005\n'
        '[axes]\n"operating.rpm" = [60.0, 100.0]\n"contact.mu_d" = [0.3]\n')
    cases = studies.load_study(tmp_path / "s.toml").cases()
    assert len(cases) == 4
    assert [(c.rpm, c.contact.mu_d, len(c.disturbances)) for _, _, c in cases] == [
        (60.0, 0.3, 0), (60.0, 0.3, 1), (100.0, 0.3, 0), (100.0, 0.3, 1)]
    assert cases[1][0].endswith("_startbackward") and cases[1][2].disturbances[0].t == 0.005
    (tmp_path / "bad.toml").write_text('[study]\nbase = "base.toml"\nstart = ["quiet"]\n')
    with pytest.raises(ValueError, match="unknown key\\(s\\) in \\[study\\]: start"):
        studies.load_study(tmp_path / "bad.toml")
    (tmp_path / "bad2.toml").write_text('[study]\nbase = "base.toml"\n[axes]\n"operating.rmp" = [1.0]\n')
    with pytest.raises(ValueError, match="operating.rmp"):
        studies.load_study(tmp_path / "bad2.toml")


def test_study_run_as_an_operating_map_stops_settled_starts_and_reports_the_map(tmp_path):
    """until_settled=True: a study with starts runs as an operating map of
    its points (the 30 m collar at 100 rpm, S7's stabilizer-free baseline
    point, quiet start and backward kick at 1 s, half-second settling windows
    as in test_maps, which settle it by 2.5 s there): the
    kicked start settles in rolling whirl at the pure-rolling frequency
    f_bw = f_rot r_o/(r_w − r_o) (3 %, the tolerance of test_maps) and stops
    before its 4 s, the quiet start leaves the wall; the index rows carry the
    map's values (exactly those of operating_map on the same points, whose
    cells the study reuses untouched), and the report draws the map."""
    from drillstring import formulas
    from drillstring.studies.maps import operating_map
    from drillstring.studies.settling import SettledStop
    from drillstring.studies.study import operating_points
    from drillstring.studies.study_report import study_report

    collar = ds.Section("drill collar", 30.0, 0.1778, 0.0714, 0.013, 0.5)
    base = ds.Case(sections=(collar, ds.presets.BIT), contact=ds.Contact(mu_d=0.2),
                   numerics=ds.Numerics(t_ramp=0.5, threads=1),
                   run=ds.Run(duration=4.0, probes=(15.0, 7.5), probe_rate=1000.0, snapshot_rate=10.0))
    point = {"rpm": 100.0, "wob_kN": 0.0, "stabilizer": None}
    study = studies.Study("on a map", base, variants=(point,)).with_starts(["quiet", "backward"], 1.0)
    stop = SettledStop(origin=1.0, window=0.5, windows=2, transient=0.5)
    with pytest.raises(ValueError, match="until_settled = True needs starts"):
        studies.run_study(studies.Study("no starts", base), tmp_path / "n", until_settled=True, progress=False)
    rows = studies.run_study(study, tmp_path / "s", workers=2, threads=1, progress=False, until_settled=stop)
    quiet, kicked = rows
    assert [r["status"] for r in rows] == ["complete", "complete"] and [r["start"] for r in rows] == [
        "quiet", "backward"]
    assert kicked["mode"] == "backward whirl (rolling)" and quiet["mode"] == "no contact"
    f_bw = formulas.backward_whirl_frequency(100.0, collar.od, base.hole_diameter)
    assert kicked["revolution_frequency_Hz"] == pytest.approx(f_bw, rel=0.03)
    assert kicked["stopped_at_s"] < 4.0 and kicked["stop_reason"].startswith("settled")
    assert (tmp_path / "s" / kicked["result_file"]).is_file() and kicked["fidelity"] == "full"
    files = sorted((tmp_path / "s" / "cells").glob("*/*.nc"))
    before = {f: os.stat(f).st_mtime_ns for f in files}
    points, _ = operating_points(study)
    m = operating_map(base, points=points, starts=("quiet", "backward"), kick_time=1.0, until_settled=stop,
                      out=tmp_path / "s", progress=False, workers=1)
    assert {f: os.stat(f).st_mtime_ns for f in files} == before
    assert float(m.grms.sel(start="backward")[0]) == kicked["grms_max"]
    assert str(m.changes.values[0]) == "stabilizer = none"
    report = study_report(tmp_path / "s", case_reports=False).read_text()
    assert "## Operating map" in report and (tmp_path / "s" / "operating_map.png").stat().st_size > 0
    assert "backward whirl (rolling)" in report and "settled" in report


def test_study_from_several_starts_marks_points_with_more_than_one_attractor(tmp_path):
    """A study run from the quiet start and a backward kick (30 m of collar
    at 100 rpm, as in test_whirl_probe): two cases per point, ids and index
    rows naming the start; the GRMS matrix shows the worst start and marks
    the point, whose starts settle in different modes (rolling whirl against
    an off-the-wall collar). The starts run on the probes' engine: the point
    is spun up once (its trunk file) and both starts fork from it."""
    from drillstring.studies.study_report import grms_matrix, study_report

    collar = ds.Section("drill collar", 30.0, 0.1778, 0.0714, 0.013, 0.5)
    base = ds.Case(sections=(collar, ds.presets.BIT), numerics=ds.Numerics(t_ramp=0.5, threads=1),
                   run=ds.Run(duration=2.5, probes=(10.0, 15.0), probe_rate=1000.0, snapshot_rate=10.0))
    point = {"rpm": 100.0, "wob_kN": 0.0, "stabilizer": ds.Stabilizer(20.0, 1.0, 0.239)}
    study = studies.Study("starts", base, variants=(point,)).with_starts(["quiet", "backward"], 1.0)
    cases = study.cases()
    assert [cid for cid, _, _ in cases] == ["rpm100_wob_kN0_stabilizer20m-239mm_startquiet",
                                            "rpm100_wob_kN0_stabilizer20m-239mm_startbackward"]
    assert cases[1][2].disturbances[0].t == 1.0
    rows = studies.run_study(study, tmp_path / "s", workers=2, threads=1, progress=False)
    assert [r["status"] for r in rows] == ["complete", "complete"]
    assert [r["start"] for r in rows] == ["quiet", "backward"]
    trunk = "rpm100_wob_kN0_stabilizer20m-239mm-trunk.nc"
    assert (tmp_path / "s" / trunk).is_file()
    with ds.open_result(tmp_path / "s" / f"{cases[1][0]}.nc") as kicked:
        assert kicked.attrs["forked_from"] == trunk and kicked.attrs["simulated_time"] == 2.5
    table = grms_matrix(rows)[0.239]
    assert table["values"][0, 1] == pytest.approx(max(r["grms_max"] for r in rows))
    assert table["multiple"][0, 1]
    report = study_report(tmp_path / "s", case_reports=False).read_text()
    assert "more than one" in report and "*" in report
