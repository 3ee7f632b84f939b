"""The IMEX stepper reproduces the explicit Dormand–Prince reference on the
quantities the paper's findings are read from (issue: stiff-aware integrator).

The full check on the paper's 10 km string over 5–15 s is a benchmark
(benchmarks/compare_integrators.py, figures in BENCHMARKS.md); this is the
same comparison on the short preset string, small enough for the test suite.
"""

from dataclasses import replace

import numpy as np
import pytest

import drillstring as ds
from drillstring import metrics

PROBES = (3.0, 10.0, 30.0, 60.0)


@pytest.fixture(scope="module")
def pair():
    """2 s of the short string (300 m pipe, 100 m collar) at 100 rpm and
    70 kN from a 0.01 s ramp: the collar buckles, whirls and comes within a
    few per cent of the wall (R ≈ 0.95 at 30 m). Dormand–Prince at rtol 1e-7 (stability-limited,
    so far more accurate than that) and IMEX at the default rtol 1e-6."""
    runs = {}
    for integrator, rtol in (("dopri5", 1e-7), ("imex", 1e-6)):
        case = ds.presets.short_string()
        case = replace(case, numerics=replace(case.numerics, t_ramp=0.01, integrator=integrator, rtol=rtol))
        runs[integrator] = ds.simulate(case, 2.0, probes=PROBES, probe_rate=1000.0, snapshot_rate=5.0,
                                       progress=False)
    return runs["imex"], runs["dopri5"]


def test_imex_reproduces_orbit_statistics_grms_and_spectrum(pair):
    """Per probe, after 0.5 s of settling: the median and 95th percentile of
    the lateral deviation ratio R (Eq. 30) and of the revolution speed v_t
    (Eq. 31) agree to 1e-3 of their range, the share of backward-whirl samples
    to 1 %, GRMS over 0.5 s windows (the paper's metric, Eq. 33 a_r) within
    5 %, and the dominant ESD frequency of the lateral displacement within
    2 % — the issue's acceptance bounds. A lost or doubled term in the split
    changes these by tens of per cent."""
    imex, ref = pair
    assert imex.attrs["solver_integrator"] == "imex" and ref.attrs["solver_integrator"] == "dopri5"
    assert imex.attrs["solver_accepted"] * 50 < ref.attrs["solver_accepted"]
    dt = 1e-3
    for p in PROBES:
        a, b = imex.sel(probe=p).isel(time_probe=slice(500, None)), ref.sel(probe=p).isel(time_probe=slice(500, None))
        for name in ("probe_R", "probe_vt"):
            qa = np.quantile(a[name].values, [0.5, 0.95])
            qb = np.quantile(b[name].values, [0.5, 0.95])
            span = np.ptp(b[name].values)
            assert np.all(np.abs(qa - qb) <= 1e-3 * span), (p, name, qa, qb)
        assert abs(np.mean(a.probe_vt.values > 0) - np.mean(b.probe_vt.values > 0)) <= 0.01
        ga = metrics.max_grms(a.probe_ar.values, dt, window=0.5, settle=0.0)
        gb = metrics.max_grms(b.probe_ar.values, dt, window=0.5, settle=0.0)
        assert ga == pytest.approx(gb, rel=0.05), p
        fa = metrics.dominant_frequency(a.probe_x.values, dt)
        fb = metrics.dominant_frequency(b.probe_x.values, dt)
        assert fa == pytest.approx(fb, rel=0.02), p
    assert float(ref.probe_R.max()) > 0.8, "the run must bring the collar near the wall"
