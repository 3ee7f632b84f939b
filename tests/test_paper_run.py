"""A short run of the paper's Table 2 string: finite, documented outputs."""

import numpy as np
import xarray as xr

import drillstring as ds


def test_short_paper_run_outputs(tmp_path):
    """30 ms of the paper case (100 rpm, 70 kN, no ramp so the string is
    already turning): every output is finite (R is undefined only on the
    zero-clearance bit), carries units, and starts from the static state
    (hook load = buoyed weight − WOB = 2968.2 kN to 0.1 %, no lateral motion)."""
    case = ds.presets.paper_bha(rpm=100.0, wob_kN=70.0)
    from dataclasses import replace
    case = replace(case, numerics=replace(case.numerics, t_ramp=0.0))
    path = tmp_path / "run.nc"
    result = ds.simulate(case, 0.03, probes=(3.0, 10.0), probe_rate=1000.0, snapshot_rate=100.0,
                         path=path, progress=False)
    assert result.sizes["time_probe"] == 31 and result.sizes["time"] == 4
    assert result.sizes["probe"] == 2 and result.sizes["s"] == len(ds.Solver(case).s_nodes)
    clearance = ds.Solver(case).node_properties()["clearance"]
    for name, var in result.data_vars.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
        values = var.values
        if name == "R":
            assert np.isnan(values[:, clearance < 1e-3]).all()
            values = values[:, clearance >= 1e-3]
        assert np.isfinite(values).all(), name
    hook0 = float(result.hook_load[0])
    assert abs(hook0 - 2968.2e3) < 1e-3 * 2968e3, hook0
    assert float(result.surface_torque.isel(time_probe=-1)) > 0  # the rotary drives the string
    assert np.abs(result.x).max() < 0.05  # within the clearance scale
    on_disk = xr.open_dataset(path)
    assert set(on_disk.data_vars) == set(result.data_vars)
    np.testing.assert_array_equal(on_disk.probe_x.values, result.probe_x.values)
    on_disk.close()
