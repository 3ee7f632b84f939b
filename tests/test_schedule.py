"""Set-point schedules: the top-drive speed and the WOB changed during a run
(``[[operating.schedule]]``, docs/model.md §4) — a run can be a step test."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import drillstring as ds
from drillstring import SetPoint
from drillstring.input.casefile import CaseFileError, loads_case

STEP_AT = 2.0  # s
RAMP = 0.05  # s


def base_case() -> ds.Case:
    """The 400 m short string at 60 rpm and 20 kN after a 1 s start-up."""
    return ds.presets.short_string(rpm=60.0, wob_kN=20.0, numerics=ds.Numerics(t_ramp=1.0, threads=1),
                                   run=ds.Run(probes=(3.0,), probe_rate=2000.0, snapshot_rate=5.0))


@pytest.fixture(scope="module")
def step_test():
    """The same string with and without a step to 90 rpm and 40 kN at 2 s."""
    base = base_case()
    step = replace(base, schedule=(SetPoint(STEP_AT, 90.0, 40.0, RAMP),))
    return base, ds.simulate(base, 6.0, progress=False), ds.simulate(step, 6.0, progress=False)


def test_an_rpm_step_reaches_the_bit_after_the_torsional_travel_time(step_test):
    """The difference the step makes at the bit, d(t) = bit speed with the
    step − without: nothing before the torsional wave can have arrived
    (|d| < 1 % of the 30 rpm step until t_step + L/(2c): the smooth ramp's
    front and the 5 m grid's dispersion blur the wave front over about half
    the travel time L/c = 0.127 s, measured 5·10⁻⁵ of the step there and 6 %
    at 0.9 L/c), a clear response by t_step + L/c + ramp (> 5 %), and
    afterwards the bit turns 30 rpm faster on average (the mean of d over
    2 s … 6 s after the step within 3 %: the torsional ringing of the string
    averages out over several of its ≈ 1 s periods)."""
    base, a, b = step_test
    travel = base.torsional_travel_time
    t = a.time_probe.values
    d = b.bit_rpm.values - a.bit_rpm.values
    assert np.abs(d[t < STEP_AT + 0.5 * travel]).max() < 0.01 * 30.0
    assert np.abs(d[t < STEP_AT + travel + RAMP]).max() > 0.05 * 30.0
    late = (t >= STEP_AT + 1.0) & (t < 6.0)
    assert d[late].mean() == pytest.approx(30.0, rel=0.03)


def test_a_wob_step_lowers_the_hook_load_by_as_much(step_test):
    """Hook load = buoyed weight − WOB: 20 kN more on the bit is 20 kN less
    at the hook, on average once the axial wave has rung down (3 %: the
    axial ringing averaged over 3 s)."""
    _, a, b = step_test
    t = a.time_probe.values
    late = (t >= 3.0) & (t < 6.0)
    drop = float(a.hook_load.values[late].mean() - b.hook_load.values[late].mean())
    assert drop == pytest.approx(20e3, rel=0.03)


def test_the_case_says_what_its_top_drive_and_bit_follow():
    """Case.operating_at gives the ramped start-up, then each set point's
    smooth change (half-way at the middle of its ramp) — the curve the
    report draws beside the bit speed."""
    case = replace(base_case(), schedule=(SetPoint(2.0, 90.0, 40.0, 1.0), SetPoint(5.0, 30.0, 10.0, 0.0)))
    rpm, wob = case.operating_at([0.0, 0.5, 1.5, 2.5, 3.5, 5.0, 5.5])
    np.testing.assert_allclose(rpm, [0.0, 30.0, 60.0, 75.0, 90.0, 90.0, 30.0], atol=1e-9)
    np.testing.assert_allclose(wob, [20.0, 20.0, 20.0, 30.0, 40.0, 40.0, 10.0], atol=1e-9)


def test_schedules_in_case_files_and_their_errors():
    """[[operating.schedule]] round-trips through a case file; bad set points
    are collected errors naming the key, from a file and from Python."""
    case = replace(base_case(), schedule=(SetPoint(2.0, 90.0, 40.0, 1.0), SetPoint(5.0, 30.0, 10.0)))
    text = ds.dumps_case(case)
    assert text.count("[[operating.schedule]]") == 2
    assert loads_case(text) == case
    bad = text.replace("time = 5.0", "time = 2.5").replace("rpm = 90.0", "rpm = -90.0")
    with pytest.raises(CaseFileError) as e:
        loads_case(bad)
    message = str(e.value)
    assert "operating.schedule[0].rpm = -90" in message
    assert "operating.schedule[0].ramp = 1" in message and "must end by the next set point" in message
    with pytest.raises(ValueError, match=r"operating.schedule\[0\].time = 0.5 must not come before the start-up"):
        replace(base_case(), schedule=(SetPoint(0.5, 90.0, 40.0),))
    with pytest.raises(ValueError, match=r"operating.schedule\[1\].time = 2 must come after"):
        replace(base_case(), schedule=(SetPoint(2.0, 90.0, 40.0, 0.0), SetPoint(2.0, 80.0, 40.0)))
    with pytest.raises(ValueError, match=r"operating.schedule\[0\] = 3 must be a SetPoint"):
        replace(base_case(), schedule=(3,))
    with pytest.raises(CaseFileError, match=r"operating.schedule\[0\].speed"):
        loads_case(text.replace("rpm = 90.0", "speed = 90.0"))


def test_the_report_draws_the_set_points(step_test, tmp_path):
    """The surface-series figure of a run with a schedule carries the
    top drive's speed (its set points) beside the bit speed."""
    _, _, b = step_test
    fig = ds.plots.probe_series(b, ("hook_load", "surface_torque", "bit_rpm"))
    lines = {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}
    assert "top drive" in lines
    t, rpm = lines["top drive"].get_data()
    np.testing.assert_allclose(rpm, b.drillstring.case.operating_at(t)[0])
