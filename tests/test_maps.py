"""Operating maps and what makes them affordable: forked starts, the settled
stop, the map over rpm × WOB (docs/maps.md).

The string is the 30 m collar of tests/test_whirl_probe.py: left alone it
turns on the axis without touching the wall ("no contact"); kicked
backwards it locks into pure-rolling backward whirl at f_bw = f_rot r_o/r_c
within a second — two attractors at every operating point, cheap to run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import drillstring as ds
from drillstring import formulas
from drillstring.input.case import Contact, Kick, Numerics, Section
from drillstring.input.casefile import save_case
from drillstring.running.results import open_result
from drillstring.running.simulate import fork, resume
from drillstring.studies.maps import format_map, operating_map
from drillstring.studies.settling import SettledStop

COLLAR = Section("drill collar", 30.0, 0.1778, 0.0714, 0.013, 0.5)
HOLE = 0.2413
KICK = 1.0  # s


def collar_case(duration: float = 2.0, rpm: float = 100.0) -> ds.Case:
    return ds.Case(sections=(COLLAR, ds.presets.BIT), rpm=rpm, wob_kN=0.0, contact=Contact(mu_d=0.2),
                   numerics=Numerics(t_ramp=0.5, threads=1),
                   run=ds.Run(duration=duration, probes=(15.0, 7.5), probe_rate=1000.0, snapshot_rate=10.0))


def kicked(case: ds.Case) -> ds.Case:
    return replace(case, disturbances=(Kick(t=KICK, from_bit=0.5, to_bit=30.0, direction="backward", speed=1.0,
                                            speed_unit="rolling"),))


@pytest.fixture(scope="module")
def pool():
    """One process pool for the maps of this module (each map would start its own)."""
    import concurrent.futures as cf
    import multiprocessing

    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as executor:
        yield executor


def quick_stop() -> SettledStop:
    """Half-second windows for the collar (its whirl settles within a
    second of the kick; the defaults are sized for a 10 km string)."""
    return SettledStop(origin=KICK, window=0.5, windows=2, transient=0.5)


def _series(result: xr.Dataset) -> dict[str, np.ndarray]:
    return {v: result[v].values for v in result.data_vars if result[v].dims[:1] in (("time_probe",), ("time",))}


@pytest.fixture(scope="module")
def trunk(tmp_path_factory):
    """The quiet collar run to the kick time: the fork point."""
    folder = tmp_path_factory.mktemp("trunk")
    ds.simulate(collar_case(), KICK, path=folder / "trunk.nc", progress=False, threads=1).close()
    return folder / "trunk.nc"


def test_forked_start_equals_the_start_run_on_its_own(trunk, tmp_path):
    """A kicked start continued from a copy of the quiet run at the kick time
    (fork + resume) has the samples of the kicked case run from t = 0, bit
    for bit: both land a step on the kick time from the same steps, and a
    checkpoint carries everything the stepper and sampler remember."""
    case = kicked(collar_case(2.0))
    ds.simulate(case, 2.0, path=tmp_path / "alone.nc", progress=False, threads=1).close()
    fork(trunk, tmp_path / "forked.nc", case)
    resume(tmp_path / "forked.nc", progress=False, threads=2).close()  # threads: results do not depend on them
    with open_result(tmp_path / "alone.nc") as a, open_result(tmp_path / "forked.nc") as b:
        alone, forked = _series(a), _series(b)
        assert b.attrs["forked_from"] == "trunk.nc" and b.attrs["fork_time"] == KICK
        assert b.attrs["status"] == "complete" and b.drillstring.case == case
        assert a.sizes["time_probe"] == 2001
    assert alone.keys() == forked.keys() and len(alone) > 20
    for name in alone:
        assert np.array_equal(alone[name], forked[name], equal_nan=True), name


def test_fork_refuses_a_case_that_is_not_the_same_run_until_the_fork(trunk, tmp_path):
    """Only added disturbances at or after the fork point: another rpm, or a
    kick before it, would not be the run the copy holds."""
    with pytest.raises(ValueError, match="differs from the source case in more than"):
        fork(trunk, tmp_path / "x.nc", kicked(collar_case(2.0, rpm=90.0)))
    early = replace(collar_case(2.0), disturbances=(Kick(t=0.5, to_bit=30.0),))
    with pytest.raises(ValueError, match=r"disturbances\[0\] acts at t = 0.5 s, before the fork point"):
        fork(trunk, tmp_path / "x.nc", early)
    with pytest.raises(ValueError, match="must exceed the fork time"):
        fork(trunk, tmp_path / "x.nc", kicked(collar_case(2.0)), duration=0.5)
    assert not (tmp_path / "x.nc").exists()


def test_settled_stop_ends_a_steady_rolling_whirl_early(tmp_path):
    """The kicked collar rolls steadily from about a second after the kick:
    with half-second windows the run stops at the first instant it can
    (kick + transient + two windows = 2.5 s), well before its 4 s cap, and
    says why; the GRMS of the windows that found it settled is that of the
    same whirl 1.5 s later (within 5 %: a steady rolling whirl's GRMS
    changes by a fraction of that, the transient is left out), and it
    rolls at f_bw = f_rot r_o/r_c (3 %, as in test_whirl_probe)."""
    stop = quick_stop()
    assert stop.earliest == 2.5
    case = kicked(collar_case(4.0))
    path = tmp_path / "kicked.nc"
    ds.simulate(case, 4.0, path=path, progress=False, threads=1, monitor=stop).close()
    with open_result(path) as r:
        assert r.attrs["status"] == "complete"
        assert r.attrs["simulated_time"] == pytest.approx(2.5)
        assert r.attrs["stop_reason"].startswith("settled at 2.5 s: backward whirl (rolling)")
        early = float(np.sqrt(np.mean((r.probe_ar.values[r.time_probe.values > 1.5] / 9.81) ** 2)))
    assert [s["modes"] for s in stop._summaries][-2:] == [["backward whirl (rolling)"] * 2] * 2
    f_bw = formulas.backward_whirl_frequency(100.0, COLLAR.od, HOLE)
    np.testing.assert_allclose(stop._summaries[-1]["rate"], f_bw, rtol=0.03)
    # The same run continued to its cap without the stop: the same whirl.
    resume(path, duration=4.0, progress=False).close()
    with open_result(path) as r:
        assert r.attrs["stop_reason"] == "reached the duration, 4 s"
        late = float(np.sqrt(np.mean((r.probe_ar.values[r.time_probe.values > 3.0] / 9.81) ** 2)))
    assert early == pytest.approx(late, rel=0.05)


class _FakeSolver:
    """What SettledStop.begin reads of a solver: two probes of the collar."""

    probe_nodes = np.array([0, 1])
    case = collar_case()

    def node_properties(self):
        return {"clearance": np.full(2, (HOLE - COLLAR.od) / 2), "contact_radius": np.full(2, COLLAR.od / 2)}


def _rolling(t: np.ndarray, growth: float) -> dict[str, np.ndarray]:
    """Samples of a collar rolling backwards on the wall at 4.6 Hz, its
    acceleration growing by `growth` per second (0: steady)."""
    rc, f = (HOLE - COLLAR.od) / 2, 4.6
    phase = 2 * np.pi * f * t
    x, y = rc * np.cos(phase), rc * np.sin(phase)
    a = rc * (2 * np.pi * f) ** 2 * (1 + growth) ** t
    two = lambda v: np.repeat(v[:, None], 2, axis=1)  # noqa: E731
    return {"probe_time": t, "probe_x": two(x), "probe_y": two(y), "probe_vt": two(np.full(t.size, 0.3)),
            "probe_slip": two(np.zeros(t.size)), "probe_rpm": two(np.full(t.size, 100.0)), "probe_ar": two(a)}


@pytest.mark.parametrize("growth, settles", [(0.0, True), (0.2, False)])
def test_settled_stop_waits_while_the_grms_grows(growth, settles):
    """The criterion alone, on a synthetic rolling orbit: steady, it is
    settled at the first instant it can be (origin + transient + two
    windows); with the acceleration growing 20 % a second, consecutive 1 s
    windows differ by 20 % > the 15 % tolerance, and the run is never
    stopped."""
    stop = SettledStop(origin=0.0, window=1.0, windows=2, transient=1.0)
    stop.begin(_FakeSolver(), {})
    verdicts = {}
    for k in range(8):
        t = np.arange(k * 1000 + 1, (k + 1) * 1000 + 1) * 1e-3
        stop.update(_rolling(t, growth))
        verdicts[k + 1] = stop.verdict(float(k + 1))
    if settles:
        assert [t for t, v in verdicts.items() if v] == [3, 4, 5, 6, 7, 8]
        assert "backward whirl (rolling)" in verdicts[3]
    else:
        assert not any(verdicts.values())


def _verdicts(stop: SettledStop, samples, seconds: int = 8) -> dict[int, str | None]:
    """Feed `stop` 1 s windows of `samples(t)` and collect its verdicts."""
    stop.begin(_FakeSolver(), {})
    verdicts = {}
    for k in range(seconds):
        t = np.arange(k * 1000 + 1, (k + 1) * 1000 + 1) * 1e-3
        stop.update(samples(t))
        verdicts[k + 1] = stop.verdict(float(k + 1))
    return verdicts


def _creeping(t: np.ndarray, growth: float) -> dict[str, np.ndarray]:
    """Samples of a collar centre off the wall (a tenth of the clearance)
    circling at 1 Hz, the orbit's radius growing by `growth` per second,
    with an acceleration GRMS of a few mg that does not grow (step noise)."""
    rc = (HOLE - COLLAR.od) / 2
    radius = 0.1 * rc * (1 + growth) ** t
    phase = 2 * np.pi * t
    two = lambda v: np.repeat(v[:, None], 2, axis=1)  # noqa: E731
    noise = 0.005 * 9.81 * np.sin(2 * np.pi * 37 * t)
    return {"probe_time": t, "probe_x": two(radius * np.cos(phase)), "probe_y": two(radius * np.sin(phase)),
            "probe_vt": two(2 * np.pi * radius), "probe_slip": two(np.zeros(t.size)),
            "probe_rpm": two(np.full(t.size, 100.0)), "probe_ar": two(noise)}


@pytest.mark.parametrize("growth, settles", [(0.0, True), (0.03, True), (0.2, False)])
def test_settled_stop_waits_while_a_quiet_bha_creeps_away(growth, settles):
    """A quiet BHA that is slowly unstable: its class stays "no contact"
    and its acceleration GRMS is noise that does not change, so class and
    GRMS alone would call it settled at the first instant (3 s) — but its
    lateral speed grows 20 % a window, more than the 5 % tolerated, so it
    is never stopped and the stop says why; steady, or growing 3 % a window
    (below the tolerance), it settles at 3 s. (On the paper's string the
    quiet BHA at 40 rpm / 150 kN grows 10–45 % a window for 20–30 s before
    it breaks into whirl: docs/maps.md.)"""
    stop = SettledStop(origin=0.0, window=1.0, windows=2, transient=1.0)
    verdicts = _verdicts(stop, lambda t: _creeping(t, growth))
    assert stop._summaries[-1]["modes"] == ["no contact"] * 2
    if settles:
        assert min(t for t, v in verdicts.items() if v) == 3 and "no contact" in verdicts[3]
    else:
        assert not any(verdicts.values())
        assert stop.objection.startswith("the quiet BHA's lateral speed grows 20% a window")


def test_settled_stop_compares_a_swing_two_windows_long_window_by_window():
    """A rolling whirl whose acceleration swings ±30 % with a period of two
    windows (the string's fundamental torsional mode is two default windows
    long): consecutive windows never agree (their GRMS differ by 46 %), but
    each window agrees with the one a swing before, so with periods (1, 2)
    the run is settled once two swings after the transient are in (5 s);
    with periods (1,) it never is."""
    def swinging(t):
        s = _rolling(t, 0.0)
        s["probe_ar"] = s["probe_ar"] * (1 + 0.3 * np.sign(np.sin(np.pi * (t - 1e-4)))[:, None])
        return s

    verdicts = _verdicts(SettledStop(origin=0.0, window=1.0, windows=2, transient=1.0), swinging)
    assert min(t for t, v in verdicts.items() if v) == 5
    assert "backward whirl (rolling)" in verdicts[5] and "2 swings of 2 windows" in verdicts[5]
    steady_only = SettledStop(origin=0.0, window=1.0, windows=2, transient=1.0, periods=(1,))
    assert not any(_verdicts(steady_only, swinging).values())
    assert "GRMS changes" in steady_only.objection


@pytest.mark.parametrize("growth", [0.0, 0.2])
def test_settled_stop_resumed_at_an_instant_reaches_the_verdicts_of_the_run_not_interrupted(growth):
    """A run resumed from a checkpoint at a verdict instant that is not on
    the 1 ms sample grid (window 1.0037 s) gets back the windows it had
    summarised and the objection it had, and then reaches the same verdicts
    as the run not interrupted, instant by instant."""
    window, dt = 1.0037, 1e-3
    t_all = np.arange(1, 9001) * dt
    samples = _creeping(t_all, growth)
    part = lambda m: {k: v[m] for k, v in samples.items()}  # noqa: E731
    instants = [k * window for k in range(1, 9)]

    class _At(_FakeSolver):
        t = instants[2]

    whole = SettledStop(origin=0.0, window=window, windows=2, transient=1.0)
    whole.begin(_FakeSolver(), {})
    before, expected = 0.0, {}
    for k, end in enumerate(instants):
        whole.update(part((t_all > before + 1e-12) & (t_all <= end + 1e-9)))
        expected[k] = whole.verdict(end)
        if k == 2:
            objection_then = whole.objection
        before = end
    resumed = SettledStop(origin=0.0, window=window, windows=2, transient=1.0)
    resumed.begin(_At(), part((t_all >= instants[2] - resumed.lookback) & (t_all <= instants[2] + 1e-9)))
    assert resumed.objection == objection_then
    before, got = instants[2], {}
    for k, end in list(enumerate(instants))[3:]:
        resumed.update(part((t_all > before + 1e-12) & (t_all <= end + 1e-9)))
        got[k] = resumed.verdict(end)
        before = end
    assert got == {k: v for k, v in expected.items() if k >= 3}
    assert any(got.values()) == (growth == 0.0)


def test_settled_stop_earliest_instant():
    """The earliest stop: the transient's windows, then the shortest
    period's windows (a whirl needs no growth reference)."""
    assert SettledStop(origin=1.0, window=0.5, transient=0.5).earliest == 2.5
    assert SettledStop(origin=0.0, window=1.0, transient=0.0).earliest == 2.0
    assert SettledStop(origin=0.0, window=1.0, transient=1.0, periods=(2,)).earliest == 5.0
    steady = SettledStop(origin=0.0, window=1.0, windows=2, transient=0.0)
    verdicts = _verdicts(steady, lambda t: _rolling(t, 0.0))
    assert min(t for t, v in verdicts.items() if v) == steady.earliest


def test_a_run_that_reaches_its_cap_says_why_it_had_not_settled(tmp_path):
    """A monitored run that reaches its duration before it can settle
    records the monitor's last objection with the cap."""
    stop = SettledStop(origin=KICK, window=0.5, windows=2, transient=0.5)
    ds.simulate(collar_case(2.0), 2.0, path=tmp_path / "q.nc", progress=False, threads=1, monitor=stop).close()
    with open_result(tmp_path / "q.nc") as r:
        assert r.attrs["stop_reason"] == ("reached the duration, 2 s (not settled: fewer than 2 windows of samples "
                                          "after the transient)")


def test_settled_stop_rejects_bad_settings():
    with pytest.raises(ValueError, match=r"windows = 1 must be an integer ≥ 2"):
        SettledStop(origin=0.0, window=1.0, windows=1)
    with pytest.raises(ValueError, match=r"window = 0.0 s must be positive"):
        SettledStop(origin=0.0, window=0.0)
    with pytest.raises(ValueError, match=r"periods = \(0, 2\) must be whole numbers of windows ≥ 1"):
        SettledStop(origin=0.0, window=1.0, periods=(0, 2))
    with pytest.raises(ValueError, match=r"growth_tolerance = -0.1 must be ≥ 0"):
        SettledStop(origin=0.0, window=1.0, growth_tolerance=-0.1)


def test_operating_map_finds_both_attractors_and_reuses_finished_cells(pool, tmp_path):
    """Two speeds, one WOB, quiet and backward starts: the quiet start stays
    off the wall, the kicked one rolls at f_bw of its own speed (3 %); the
    starts disagree in every cell; every start stopped once settled, well
    before its 4 s cap; run again into the same folder, every file is
    reused untouched and the map is the same."""
    out = tmp_path / "map"
    kw = dict(rpm=[60.0, 100.0], wob_kN=[0.0], starts=("quiet", "backward"), kick_time=KICK, duration=4.0,
              until_settled=quick_stop(), out=out, progress=False, executor=pool, threads=1)
    m = operating_map(collar_case(4.0), **kw)
    assert m.grms.dims == ("wob_kN", "rpm", "start") and m.sizes == {"wob_kN": 1, "rpm": 2, "start": 2}
    back, quiet = m.sel(start="backward", wob_kN=0.0), m.sel(start="quiet", wob_kN=0.0)
    assert set(back["mode"].values) == {"backward whirl (rolling)"}
    assert set(quiet["mode"].values) == {"no contact"}
    for rpm in (60.0, 100.0):
        f_bw = formulas.backward_whirl_frequency(rpm, COLLAR.od, HOLE)
        assert float(back.revolution_frequency.sel(rpm=rpm)) == pytest.approx(f_bw, rel=0.03)
    assert (m.starts_disagree.values == 1).all() and (m.worst_start.values == "backward").all()
    assert (m.stopped_at.values <= 3.0).all()
    assert all(str(r).startswith("settled") for r in m.stop_reason.values.ravel())
    # Each cell's spin-up to the kick counted once, not once per start.
    assert m.attrs["simulated_time"] == pytest.approx(float(m.simulated_time.sum()) + 2 * KICK)
    np.testing.assert_allclose(m.simulated_time.values, m.stopped_at.values - KICK)
    files = sorted(out.glob("cells/*/*.nc"))
    assert [f.name for f in files] == ["backward.nc", "quiet.nc", "trunk.nc"] * 2
    # The CPU clock too: each start's file carries its trunk's CPU, which the
    # map counts once per cell (the files' sum counts it three times).
    per_file = {f: float(xr.open_dataset(f, engine="h5netcdf").attrs["cpu_time"]) for f in files}
    trunks = sum(c for f, c in per_file.items() if f.name == "trunk.nc")
    assert m.attrs["cpu_time"] == pytest.approx(sum(per_file.values()) - 2 * trunks, rel=1e-9)
    assert 0 < m.attrs["cpu_time"] < sum(per_file.values())
    assert (out / "map.nc").is_file()
    text = format_map(m)
    assert "backward whirl (rolling)" in text and "the starts disagree" in text
    # The kicks met the collar turning at its set speed (the ramp ended at 0.5 s): no warning.
    np.testing.assert_allclose(back.bit_rpm_at_kick.values, [60.0, 100.0], rtol=0.02)
    assert np.isnan(quiet.bit_rpm_at_kick.values).all() and "warning" not in text
    ds.plots.operating_map(m, path=tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 0
    before = {f: os.stat(f).st_mtime_ns for f in files}
    again = operating_map(collar_case(4.0), **kw)
    assert {f: os.stat(f).st_mtime_ns for f in files} == before
    xr.testing.assert_identical(again.drop_attrs(), m.drop_attrs())


def test_a_kick_that_meets_a_standing_bha_is_flagged(tmp_path):
    """The top drive slowed to 1 rpm over 0.5–0.6 s and back up to 100 rpm
    over 1.3–1.5 s (set points), the kick at 1.2 s: it meets the collar
    turning at about 1 rpm, and a BHA that hardly turns cannot be kicked
    into rolling whirl. The map records the bit's mean speed over the half
    second before the kick (the trunk's own samples), when the quiet start's
    bit next turns at a quarter of the set speed (the set point's ramp
    passes 1/4 of the way at 36 % of its 0.2 s, 1.37 s; 0.1 s of slack for
    the collar's twist) and warns (docs/whirl.md, "The kick time, not the
    WOB"). The kicked start then does not end in rolling whirl."""
    from drillstring.input.case import SetPoint

    case = replace(collar_case(2.0), schedule=(SetPoint(0.5, 1.0, 0.0, 0.1), SetPoint(1.3, 100.0, 0.0, 0.2)))
    m = operating_map(case, points=[(100.0, 0.0)], starts=("quiet", "backward"), kick_time=1.2, duration=2.0,
                      until_settled=False, out=tmp_path / "map", progress=False, workers=1, threads=1)
    at = float(m.bit_rpm_at_kick.sel(start="backward").values[0])
    with open_result(tmp_path / "map" / "cells" / "p00_rpm100_wob0" / "trunk.nc") as r:
        before = (r.time_probe.values >= 1.2 - 0.5) & (r.time_probe.values < 1.2)
        assert at == pytest.approx(float(r.bit_rpm.values[before].mean()), rel=1e-12)
    assert at == pytest.approx(1.0, abs=0.5)
    assert float(m.bit_turning_from.sel(start="quiet").values[0]) == pytest.approx(1.37, abs=0.1)
    text = format_map(m)
    assert "warning: the kicks met the bit at" in text and "--kick-time" in text, text
    # Kicked at 1 s after the ramp instead, the same collar rolls (the module's first map test).
    assert str(m["mode"].sel(start="backward").values[0]) == "no contact"


def test_operating_map_of_points_with_their_own_changes(pool, tmp_path):
    """A list of points, with case changes of their own (a rougher wall; a
    near-gauge stabilizer on the collar, as S7's variants carry), quiet
    starts only: the map is on dims point × start and carries each point's
    rpm, WOB and changes, and each cell ran its own case; bad arguments
    name themselves."""
    blades = {"distance_from_bit": 15.0, "length": 1.0, "od": 0.23}
    m = operating_map(collar_case(2.0), points=[(100.0, 0.0), (100.0, 0.0, {"contact.mu_d": 0.3}),
                                                (60.0, 0.0, {"stabilizer": blades})],
                      starts=("quiet",), kick_time=KICK, out=tmp_path / "pts", progress=False, executor=pool)
    assert m.grms.dims == ("point", "start")
    assert list(m.rpm.values) == [100.0, 100.0, 60.0]
    assert list(m.changes.values) == ["", "contact.mu_d = 0.3", "stabilizer = 0.23 m OD at 15 m (1 m long)"]
    assert list(m["mode"].values[:2, 0]) == ["no contact", "no contact"]
    # The blades take the radial clearance from 32 mm (collar) to 5.6 mm: the
    # quiet collar's start-up sway, clear of the wall without them, reaches it.
    assert float(m.contact_share[2, 0]) > 0.1 and float(m.contact_share[0, 0]) == 0.0
    with open_result(tmp_path / "pts" / "cells" / "p01_rpm100_wob0" / "quiet.nc") as r:
        assert r.drillstring.case.contact.mu_d == 0.3
    with open_result(tmp_path / "pts" / "cells" / "p02_rpm60_wob0" / "quiet.nc") as r:
        (stabilizer,) = r.drillstring.case.stabilizers
        assert (stabilizer.distance_from_bit, stabilizer.od) == (15.0, 0.23) and r.drillstring.case.rpm == 60.0
    with pytest.raises(ValueError, match="not both"):
        operating_map(collar_case(), rpm=[100.0], wob_kN=[0.0], points=[(100.0, 0.0)])
    with pytest.raises(ValueError, match=r"rpm = \[\] must name at least one value"):
        operating_map(collar_case(), rpm=[], wob_kN=[0.0])
    with pytest.raises(ValueError, match=r"points\[0\] = 100.0 must be \(rpm, wob_kN\)"):
        operating_map(collar_case(), points=[100.0])
    with pytest.raises(ValueError, match="lists a value twice"):
        operating_map(collar_case(), rpm=[60.0, 60.0], wob_kN=[0.0])
    with pytest.raises(ValueError, match="confirm = True needs fidelity"):
        operating_map(collar_case(), rpm=[60.0], wob_kN=[0.0], confirm=True)


def test_a_map_of_another_case_is_not_written_over(tmp_path):
    """operating_map refuses a folder whose map.nc holds another case's map
    (issue 30: nothing lost), before running anything, leaving it
    byte-identical; the same case's map.nc is no obstacle (its cells are
    reused and the map made again)."""
    from drillstring.input.casefile import dumps_case
    from drillstring.studies.maps import _refuse_foreign_map

    other = xr.Dataset({"mode": ("rpm", ["no contact"])}, coords={"rpm": [60.0]},
                       attrs={"case_toml": dumps_case(collar_case(rpm=60.0))})
    path = tmp_path / "map.nc"
    other.to_netcdf(path, engine="h5netcdf")
    before = path.read_bytes()
    with pytest.raises(ValueError, match="map.nc: holds the map of another case"):
        operating_map(collar_case(), rpm=[100.0], wob_kN=[0.0], out=tmp_path, progress=False)
    assert path.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["map.nc"]
    _refuse_foreign_map(path, collar_case(rpm=60.0), force=False)  # the same case: no error
    _refuse_foreign_map(path, collar_case(), force=True)


def test_map_command_line(tmp_path):
    """`drillstring map CASE --rpm ... --wob ... --figure` prints the table,
    keeps the cells' files and map.nc, and draws the map (quiet starts only:
    the kicked starts are the Python tests' above); a bad list is an error
    naming the option."""
    path = tmp_path / "collar.toml"
    save_case(collar_case(1.5), path)
    out = tmp_path / "m"
    figure = tmp_path / "map.png"
    p = subprocess.run([sys.executable, "-m", "drillstring", "map", str(path), "--rpm", "60,100", "--wob", "0",
                        "--starts", "quiet", "--kick-time", "1.0", "--out", str(out), "--figure",
                        str(figure), "--workers", "1", "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "operating map: 2 cells, 1 starts each" in p.stdout and "no contact" in p.stdout
    assert (out / "map.nc").is_file() and figure.is_file()
    with xr.open_dataset(out / "map.nc") as m:
        assert list(m.rpm.values) == [60.0, 100.0]
    assert (out / "cells" / "rpm100_wob0" / "quiet.nc").is_file()
    bad = subprocess.run([sys.executable, "-m", "drillstring", "map", str(path), "--rpm", "60,fast", "--wob", "0"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--rpm '60,fast' must be comma-separated numbers" in bad.stderr


def test_map_command_line_points_set_and_dask_equal_the_python_map_on_a_pool(pool, tmp_path):
    """`drillstring map CASE --points ... --set ... --dask local` (a Dask
    LocalCluster of two worker processes) gives the map the Python call gives
    on a local process pool with the same case change: every value of every
    cell and start identical (a start's result depends on its case alone,
    not on where it ran), the points and the changed friction coefficient in
    map.nc."""
    pytest.importorskip("dask.distributed")
    path = tmp_path / "collar.toml"
    save_case(collar_case(2.0), path)
    out = tmp_path / "cli"
    p = subprocess.run([sys.executable, "-m", "drillstring", "map", str(path), "--points", "60:0,100:0",
                        "--set", "contact.mu_d=0.3", "--kick-time", "1.0", "--dask", "local", "--workers", "2",
                        "--threads", "1", "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    case = replace(collar_case(2.0), contact=Contact(mu_d=0.3))
    here = operating_map(case, points=[(60.0, 0.0), (100.0, 0.0)], kick_time=KICK, out=tmp_path / "py",
                         progress=False, executor=pool, threads=1)
    with xr.open_dataset(out / "map.nc") as m:
        assert ds.loads_case(m.attrs["case_toml"]).contact.mu_d == 0.3
        assert list(m.rpm.values) == [60.0, 100.0] and list(m.start.values) == ["quiet", "backward"]
        for name in ("mode", "grms", "revolution_frequency", "contact_share", "stick_slip", "simulated_time"):
            np.testing.assert_array_equal(m[name].values, here[name].values, err_msg=name)
    assert str(here["mode"].sel(point=1, start="backward").values).startswith("backward whirl")


def test_sweeps_up_and_down_show_the_hysteresis_of_the_collar(pool, tmp_path):
    """Continuation sweeps over 10 and 60 rpm from the quiet and the kicked
    start. Measured on this collar: kicked at 60 rpm it rolls backwards
    (f_bw, 3 %); kicked at 10 rpm, or brought down to 10 rpm from that
    whirl, it leaves the wall (f_bw(10 rpm) = 0.47 Hz is barely above the
    first lateral frequency of the 30 m collar, ≈ 0.4 Hz pinned–pinned, and
    the whirl cannot hold the collar on the wall). So at 60 rpm the kicked
    branch that came up from 10 rpm is quiet while the one that started
    there whirls: the two directions differ — the hysteresis loop
    independent points cannot show. Each dwell reached from a state of one
    kind classifies as the branch that started at that cell from the same
    kind of state (an independent run of the cell)."""
    out = tmp_path / "sweep"
    kw = dict(rpm=[10.0, 60.0], wob_kN=[0.0], method="sweep", kick_time=KICK, duration=4.0,
              until_settled=quick_stop(), out=out, progress=False, executor=pool, threads=1)
    m = operating_map(collar_case(4.0), **kw)
    assert list(m.start.values) == ["quiet up", "backward up", "quiet down", "backward down"]
    mode = {(float(r), str(s)): str(m["mode"].sel(wob_kN=0.0, rpm=r, start=s).values)
            for r in m.rpm.values for s in m.start.values}
    assert mode[(60.0, "backward down")] == "backward whirl (rolling)"
    assert mode[(60.0, "backward up")] == "no contact"  # came up from 10 rpm: quiet
    assert all(mode[(10.0, s)] == "no contact" for s in m.start.values)
    assert mode[(60.0, "quiet up")] == mode[(60.0, "quiet down")] == "no contact"
    f_bw = formulas.backward_whirl_frequency(60.0, COLLAR.od, HOLE)
    assert float(m.revolution_frequency.sel(wob_kN=0.0, rpm=60.0, start="backward down")) == \
        pytest.approx(f_bw, rel=0.03)
    assert int(m.starts_disagree.sel(wob_kN=0.0, rpm=60.0)) == 1
    assert m.attrs["method"] == "sweep"
    # The second dwell of a branch began with a set point at its first dwell's end.
    with open_result(out / "sweeps" / "wob0" / "down-backward.nc") as r:
        (step,) = r.drillstring.case.schedule
        assert step.rpm == 10.0 and step.time == float(m.stopped_at.sel(wob_kN=0.0, rpm=60.0, start="backward down"))
    files = sorted(out.glob("sweeps/wob0/*"))
    before = {f: os.stat(f).st_mtime_ns for f in files}
    again = operating_map(collar_case(4.0), **kw)  # restart: every branch is finished, nothing runs
    assert {f: os.stat(f).st_mtime_ns for f in files} == before
    xr.testing.assert_identical(again.drop_attrs(), m.drop_attrs())


def test_a_sweep_carries_a_whirl_across_its_steps(pool, tmp_path):
    """Sweeps over 60 and 100 rpm, where the kicked collar rolls at both
    speeds: the backward branches keep rolling through the step to the
    other speed (a dwell continues the whirl, it is not a fresh quiet
    start, which would end in "no contact"), revolving at the new speed's
    f_bw = f_rot r_o/(r_w − r_o) (3 %, as for an independent run), with the
    class of the independent start at that cell (the other branch's first
    dwell), and each continued dwell ends settled, not at its cap; the quiet
    branches stay off the wall throughout."""
    m = operating_map(collar_case(4.0), rpm=[60.0, 100.0], wob_kN=[0.0], method="sweep", kick_time=KICK,
                      duration=4.0, until_settled=quick_stop(), out=tmp_path / "carry", progress=False,
                      executor=pool, threads=1)
    at = {(float(r), str(s)): m.sel(wob_kN=0.0, rpm=r, start=s) for r in m.rpm.values for s in m.start.values}
    for rpm, continued, independent in ((100.0, "backward up", "backward down"), (60.0, "backward down",
                                                                                   "backward up")):
        cell = at[(rpm, continued)]
        assert str(cell["mode"].values) == str(at[(rpm, independent)]["mode"].values) == "backward whirl (rolling)"
        assert float(cell.revolution_frequency) == pytest.approx(
            formulas.backward_whirl_frequency(rpm, COLLAR.od, HOLE), rel=0.03)
        assert str(cell.stop_reason.values).startswith("settled"), str(cell.stop_reason.values)
        assert str(cell.reached_from.values) == f"continued from {160.0 - rpm:g} rpm / 0 kN"
        assert str(at[(rpm, independent)].reached_from.values) == "forked from the row's spin-up at 1 s"
    assert all(str(at[(r, s)]["mode"].values) == "no contact" for r in (60.0, 100.0) for s in ("quiet up", "quiet down"))


def test_whirl_margin_tells_how_easily_a_cell_whirls(pool, tmp_path):
    """The smallest backward kick (a fraction of Ω r_o) that ends in
    sustained backward whirl, by bisection on a log scale from forked
    starts. Measured on the collar: at 100 rpm the full kick rolls, 0.01
    and 0.1 of it decay, so the margin lies in (0.1, 1]; at 30 rpm even the
    full kick decays (f_bw = 1.4 Hz is too close to the collar's lateral
    frequencies for rolling to hold), so the margin is inf. The backward
    start is the trial at 1 (reused, not run twice)."""
    m = operating_map(collar_case(4.0), rpm=[30.0, 100.0], wob_kN=[0.0], kick_time=KICK, duration=4.0,
                      until_settled=quick_stop(), margin=True, margin_steps=2, out=tmp_path / "mg", progress=False,
                      executor=pool, threads=1)
    at100 = m.sel(wob_kN=0.0, rpm=100.0)
    assert 0.1 <= float(at100.margin_low) < float(at100.margin_high) <= 1.0
    assert float(at100.whirl_margin) == float(at100.margin_high)
    assert np.isinf(float(m.whirl_margin.sel(wob_kN=0.0, rpm=30.0)))
    trials = sorted(p.name for p in (tmp_path / "mg" / "cells" / "rpm100_wob0").glob("margin-*.nc"))
    assert trials == ["margin-0.01.nc", "margin-0.1.nc", "margin-0.316228.nc"]
    assert m.attrs["margin_simulated_time"] > 0
    assert "whirl margin inf" in format_map(m)
    fig = ds.plots.operating_map(m)
    assert len(fig.axes) == 4  # the map and the margin, each with its colour bar
    with pytest.raises(ValueError, match="margin = True needs method"):
        operating_map(collar_case(), rpm=[30.0, 100.0], wob_kN=[0.0], method="sweep", margin=True)


def test_whirl_margin_is_zero_where_the_unkicked_start_whirls_by_itself(tmp_path):
    """Margin 0 where the cell's unkicked start ends in backward whirl, found
    also for a map without a quiet start and without forked starts: the
    margin runs its own spin-up to the kick time (margin-trunk.nc) and the
    unkicked start from it (margin-0.nc), and needs no kicked trial. Here
    the case carries a full backward kick of its own at 0.8 s, before the
    map's kick time, so its "quiet" start rolls (the collar at 100 rpm
    locks into rolling within a second of a kick)."""
    early = Kick(t=0.8, from_bit=0.5, to_bit=30.0, direction="backward", speed=1.0, speed_unit="rolling")
    case = replace(collar_case(4.0), disturbances=(early,))
    out = tmp_path / "m0"
    m = operating_map(case, rpm=[100.0], wob_kN=[0.0], starts=("backward",), kick_time=KICK, duration=4.0,
                      forked=False, until_settled=quick_stop(), margin=True, out=out, progress=False, workers=1,
                      threads=1)
    cell = out / "cells" / "rpm100_wob0"
    assert float(m.whirl_margin.sel(wob_kN=0.0, rpm=100.0)) == 0.0
    assert (cell / "margin-trunk.nc").is_file() and (cell / "margin-0.nc").is_file()
    trials = json.loads((cell / "margin.json").read_text())["trials"]  # fraction of Ω r_o → class
    assert list(trials) == ["0"] and trials["0"].startswith("backward whirl")
    assert str(m.margin_fidelity.sel(wob_kN=0.0, rpm=100.0).values) == "full"
    assert str(m.reached_from.sel(wob_kN=0.0, rpm=100.0, start="backward").values) == "the static state"
    assert m.attrs["margin_simulated_time"] > 1.0  # the margin's own spin-up (1 s) counts whole


def test_screening_fidelity_keeps_the_class_and_the_grms_within_its_band(pool, tmp_path):
    """fidelity="screen" (the regularised friction law, absolute tolerances
    10–100× looser): the same class in every cell and start, the GRMS within
    5 % of the full map's (measured on this collar: −2.3 % at 60 rpm, −0.8 %
    at 100 rpm, the quiet starts' to 10⁻⁷; the band docs/maps.md states for
    the paper's string is −2.1 … +1.1 %). confirm=True re-runs at full
    fidelity the cells that matter — here both: each has starts that
    disagree — and takes their values; the map says which fidelity each
    cell's values come from."""
    kw = dict(rpm=[60.0, 100.0], wob_kN=[0.0], kick_time=KICK, duration=4.0, until_settled=quick_stop(),
              out=tmp_path / "sc", progress=False, executor=pool, threads=1)
    full = operating_map(collar_case(4.0), **kw)
    screen = operating_map(collar_case(4.0), fidelity="screen", **kw)
    assert (screen["mode"].values == full["mode"].values).all()
    np.testing.assert_allclose(screen.grms.values, full.grms.values, rtol=0.05, atol=0.01)
    assert set(screen.fidelity.values.ravel()) == {"screen"} and screen.attrs["fidelity"] == "screen"
    with open_result(tmp_path / "sc" / "cells-screen" / "rpm60_wob0" / "backward.nc") as r:
        screened = r.drillstring.case
        assert screened.contact.friction_law == "regularised" and screened.numerics.atol_v == 1e-5
    confirmed = operating_map(collar_case(4.0), fidelity="screen", confirm=True, **kw)
    assert set(confirmed.fidelity.values.ravel()) == {"full"} and confirmed.attrs["confirmed"] == 2
    np.testing.assert_array_equal(confirmed.grms.values, full.grms.values)


def test_the_cells_that_matter_are_confirmed():
    """cells_to_confirm: starts that disagree, a neighbour of another class,
    the worst GRMS — and nothing else (a 3 × 1 row: quiet, quiet, whirl)."""
    from drillstring.studies.maps import cells_to_confirm

    m = xr.Dataset({"worst_mode": (("wob_kN", "rpm"), [["no contact", "no contact", "no contact", "rolling"]]),
                    "starts_disagree": (("wob_kN", "rpm"), [[1, 0, 0, 0]]),
                    "worst_grms": (("wob_kN", "rpm"), [[0.1, 0.01, 0.02, 3.0]])},
                   coords={"wob_kN": [0.0], "rpm": [20.0, 40.0, 60.0, 80.0]})
    cells = [(None, r, 0.0, {}) for r in (20.0, 40.0, 60.0, 80.0)]
    assert cells_to_confirm(m, cells, grid=True) == [0, 2, 3]


def test_starts_disagree_on_class_or_on_an_order_of_magnitude_of_grms():
    """The ring of the map: different classes, or one class at GRMS more than
    ten times apart — measured on the paper's string with the delayed depth
    of cut at 100 rpm / 110 kN, the quiet start touched the wall now and then
    (0.05 g) and the kicked one whirled violently (12.6 g), both "irregular".
    Two starts on one attractor differ by tens of per cent at most, so a
    factor of 10 cannot ring them; a start without a GRMS is left out."""
    from drillstring.studies.maps import GRMS_RATIO_DISAGREE, starts_disagree

    modes = np.array([["irregular", "irregular"], ["no contact", "backward whirl (rolling)"],
                      ["backward whirl (rolling)"] * 2, ["irregular"] * 2, ["no contact"] * 2])
    grms = np.array([[0.049, 12.57], [0.03, 0.03], [4.5, 6.3], [0.1, np.nan],
                     [0.02, 0.02 * GRMS_RATIO_DISAGREE * 0.99]])
    np.testing.assert_array_equal(starts_disagree(modes, grms), [True, True, False, False, False])


def test_whirl_margin_refuses_to_overwrite_results_of_another_case(tmp_path):
    """A margin trial's file name (here margin-0.nc, the unkicked start the
    margin runs when the map has none) holding a finished result of another
    case is refused before any trial runs, naming the file, and left
    untouched; every file the bisection can write is checked, not only
    those it happens to reach."""
    early = Kick(t=0.8, from_bit=0.5, to_bit=30.0, direction="backward", speed=1.0, speed_unit="rolling")
    cell = tmp_path / "m" / "cells" / "rpm100_wob0"
    cell.mkdir(parents=True)
    ds.simulate(collar_case(0.6, rpm=60.0), 0.6, path=cell / "margin-0.nc", progress=False, threads=1).close()
    before = os.stat(cell / "margin-0.nc").st_mtime_ns
    with pytest.raises(ValueError, match=r"margin-0\.nc: holds the results of another case"):
        operating_map(replace(collar_case(4.0), disturbances=(early,)), rpm=[100.0], wob_kN=[0.0],
                      starts=("backward",), kick_time=KICK, duration=4.0, until_settled=quick_stop(), margin=True,
                      out=tmp_path / "m", progress=False, workers=1, threads=1)
    assert os.stat(cell / "margin-0.nc").st_mtime_ns == before
    assert not (cell / "margin-1.nc").exists() and not (cell / "margin.json").exists()


def _two_cell_map(quiet_stick_slip_at_60: float) -> xr.Dataset:
    """A hand-made map at 50 kN: 60 rpm (quiet 0.05 g, backward 5 g rolling:
    the starts disagree) and 100 rpm (0.02 and 0.03 g, no contact)."""
    cells = {"grms": [[[0.05, 5.0], [0.02, 0.03]]], "stick_slip": [[[quiet_stick_slip_at_60, 0.2], [0.1, 0.2]]]}
    m = xr.Dataset({name: (("wob_kN", "rpm", "start"), np.array(v)) for name, v in cells.items()},
                   coords={"wob_kN": [50.0], "rpm": [60.0, 100.0], "start": ["quiet", "backward"]})
    m["worst_grms"] = m.grms.max("start")
    m["worst_mode"] = (("wob_kN", "rpm"), [["backward whirl (rolling)", "no contact"]])
    m["starts_disagree"] = (("wob_kN", "rpm"), [[1, 0]])
    m.attrs["cells"] = 2
    return m


def test_the_map_picture_hatches_stick_slip_visibly(tmp_path):
    """Hatching where a start's stick–slip severity passes the limit: one
    visible hatched patch per such cell (an invisible, fully transparent
    hatch once passed this test's predecessor), none elsewhere."""
    import matplotlib.colors

    m = _two_cell_map(quiet_stick_slip_at_60=1.3)
    fig = ds.plots.operating_map(m, path=tmp_path / "map.png")
    hatched = [p for p in fig.axes[0].patches if p.get_hatch()]
    assert len(hatched) == 1 and hatched[0].get_x() == pytest.approx(40.0)  # the 60 rpm cell, from 40 to 80
    assert matplotlib.colors.to_rgba(hatched[0].get_edgecolor())[3] > 0 and hatched[0].get_alpha() in (None, 1.0)


def test_the_map_picture_rings_disagreement_and_outlines_the_safe_window(tmp_path):
    """The other marks of the picture, on a hand-made two-cell map: the
    colour is each cell's worst GRMS; the 60 rpm cell (starts disagree,
    5 g) gets the blue ring and the rolling marker; the 100 rpm cell (every
    start below 1 g and stick–slip 0.5) is the safe window, outlined in
    green by exactly its four edges (80–120 rpm × 45–55 kN); raising the GRMS
    limit to 10 g takes the 60 rpm cell in and the outline grows to both."""
    import matplotlib.colors

    m = _two_cell_map(quiet_stick_slip_at_60=0.1)

    def outline(fig):
        green = matplotlib.colors.to_rgba("tab:green")
        segments = [line.get_xydata() for line in fig.axes[0].lines
                    if matplotlib.colors.to_rgba(line.get_color()) == green]
        points = np.concatenate(segments)
        return len(segments), (points[:, 0].min(), points[:, 0].max(), points[:, 1].min(), points[:, 1].max())

    fig = ds.plots.operating_map(m, path=tmp_path / "map.png")
    ax = fig.axes[0]
    np.testing.assert_allclose(np.ravel(ax.collections[0].get_array()), [5.0, 0.03])  # the mesh: worst GRMS
    blue = matplotlib.colors.to_rgba("tab:blue")
    rings = [c.get_offsets()[0].tolist() for c in ax.collections[1:]
             if len(c.get_edgecolor()) and tuple(c.get_edgecolor()[0]) == blue]
    assert rings == [[60.0, 50.0]]
    assert outline(fig) == (4, (80.0, 120.0, 45.0, 55.0))
    assert outline(ds.plots.operating_map(m, grms_limit=10.0)) == (6, (40.0, 120.0, 45.0, 55.0))


def _terminate_the_parent_alone(command: list[str], files: str, folder: Path) -> None:
    """Starts ``command`` (a map or study with two pool workers), waits until
    both workers' runs have samples in ``folder``'s ``files`` (a glob), sends
    SIGTERM to the parent alone, and checks what a user must get: exit 143
    with the hint to run the same command again, no worker alive within
    60 s, and no result file left "running" (each checkpointed)."""
    import signal
    import time

    import h5py

    p = subprocess.Popen([sys.executable, "-m", "drillstring", *command],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    children: list[int] = []
    while time.time() < deadline and len(children) < 2:
        time.sleep(0.5)
        try:
            children = [int(c) for c in Path(f"/proc/{p.pid}/task/{p.pid}/children").read_text().split()]
        except OSError:
            pass
        children = [c for c in children if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text(errors="replace")] \
            if children else []
    assert len(children) == 2, "the pool's workers did not start"

    def running() -> int:
        """Result files whose run has written samples (peeked without HDF5's lock)."""
        n = 0
        for f in folder.glob(files):
            try:
                with h5py.File(f, "r", locking=False) as h:
                    n += float(np.ravel(h.attrs.get("simulated_time", 0.0))[0]) > 0.5
            except (OSError, ValueError, KeyError):
                pass
        return n

    while time.time() < deadline and running() < 2:
        time.sleep(0.5)
    assert running() == 2, "the workers' runs did not get going"  # both inside their runs: each checkpoints
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=60) == 143
    assert f"run the same 'drillstring {command[0]}' command again" in p.stderr.read()
    deadline = time.time() + 60
    alive = children
    while alive and time.time() < deadline:
        time.sleep(0.5)
        alive = [c for c in children if Path(f"/proc/{c}").exists()
                 and "zombie" not in Path(f"/proc/{c}/status").read_text()]
    assert not alive, f"workers {alive} ran on after their {command[0]} was terminated"
    statuses = []
    for f in sorted(folder.glob(files)):
        with open_result(f) as r:
            statuses.append(r.attrs["status"])
    assert statuses and "running" not in statuses and set(statuses) <= {"interrupted", "complete"}


def test_sigterm_to_the_map_alone_stops_its_workers_too(tmp_path):
    """`kill PID` of a map's parent (a batch scheduler or a user, not the
    whole process group): the parent stops as on Ctrl-C (exit 143, the hint
    to re-run), and its pool's workers stop with it — each checkpoints its
    running start and starts none of the jobs the pool had already handed
    it. Before, the parent died at once and its orphaned workers ran on
    (found on the paper's S7: two workers computing for minutes after their
    parent had gone, holding their files' locks). Six cells of 3000 s
    starts (minutes of wall each, against the 60 s the test waits for all to
    stop; a 30 s start takes about 3 s)."""
    path = tmp_path / "collar.toml"
    save_case(collar_case(3000.0), path)
    out = tmp_path / "m"
    _terminate_the_parent_alone(["map", str(path), "--rpm", "40,60,80,100,120,140", "--wob", "0", "--starts",
                                 "quiet", "--no-settled-stop", "--out", str(out), "--workers", "2", "--threads", "1",
                                 "--quiet"], "cells/*/*.nc", out)


def test_sigterm_to_a_study_alone_stops_its_workers_too(tmp_path):
    """The same for a plain study (its own pool loop, not the maps' engine):
    six 3000 s cases of a study file on two workers."""
    save_case(collar_case(3000.0), tmp_path / "collar.toml")
    (tmp_path / "rpm.toml").write_text('[study]\nname = "rpm"\nbase = "collar.toml"\n'
                                       '[axes]\nrpm = [40.0, 60.0, 80.0, 100.0, 120.0, 140.0]\n')
    out = tmp_path / "s"
    _terminate_the_parent_alone(["study", str(tmp_path / "rpm.toml"), "--out", str(out), "--workers", "2",
                                 "--threads", "1", "--quiet"], "*.nc", out)


def test_a_second_signal_while_the_workers_are_told_does_not_leave_one_untold():
    """stop_workers terminates every worker of the pool even when another
    SIGTERM reaches the parent meanwhile (a scheduler that signals twice, a
    user's second Ctrl-C): before, the second signal's KeyboardInterrupt cut
    the loop after the first worker, and the parent then waited at exit on
    the workers never told. Here each "worker's" terminate() signals the
    parent itself, which takes SIGTERM as an interrupt as every command does."""
    import concurrent.futures as cf
    import signal

    from drillstring.running.simulate import sigterm_as_interrupt
    from drillstring.studies.runner import stop_workers

    class Worker:
        def __init__(self) -> None:
            self.told = False

        def is_alive(self) -> bool:
            return not self.told

        def terminate(self) -> None:
            self.told = True
            os.kill(os.getpid(), signal.SIGTERM)  # the second signal, at the worst moment

    pool = cf.ProcessPoolExecutor(max_workers=3)
    workers = [Worker() for _ in range(3)]
    pool._processes = dict(enumerate(workers))  # never started: only the stopping is under test
    with sigterm_as_interrupt():
        try:
            stop_workers(pool)
        except KeyboardInterrupt:
            pytest.fail(f"the second signal cut the loop short: told {[w.told for w in workers]}")
        assert all(w.told for w in workers)
        assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_IGN, signal.SIG_DFL)  # the handler is back
    pool._processes = {}
    pool.shutdown()
