"""Results that carry their case: ``result.drillstring.case`` and ``.grid``.

A run stores its case (as TOML) and its grid facts when it begins; the
accessor gives them back without parsing the case again or building a
Solver, so metrics, plots and reports of a result need neither.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest
import xarray as xr

import drillstring as ds
from drillstring.running import solver as solver_module
from drillstring.running.carried import GridFacts, grid_facts, grid_facts_of_case


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A short run of the short string with a stabilizer, to a file."""
    case = replace(ds.presets.short_string(), stabilizers=(ds.Stabilizer(15.0, 1.0, 0.239),))
    path = tmp_path_factory.mktemp("carried") / "run.nc"
    ds.simulate(case, duration=0.05, path=path, progress=False, threads=1)
    return case, path


def test_result_gives_back_its_case_and_grid(run):
    """The case read back equals the case run; the grid facts equal those of
    a Solver of that case at its static state, exactly (the run stored them
    from its own solver at t = 0)."""
    case, path = run
    expected = grid_facts(ds.Solver(case, threads=1, settle=False))
    with ds.open_result(path) as result:
        assert result.drillstring.case == case
        grid = result.drillstring.grid
        assert result.drillstring.grid is grid  # computed once per Dataset
    for f in fields(GridFacts):
        np.testing.assert_array_equal(getattr(grid, f.name), getattr(expected, f.name), err_msg=f.name)


def test_older_file_without_stored_grid_computes_it_once_from_the_case(run):
    """A result without the stored grid variables (files written before they
    were) gets the same facts, from its case."""
    case, path = run
    with ds.open_result(path) as result:
        stored = result.drillstring.grid
        old = result.drop_vars(["node_clearance", "static_axial_force"]).copy()
    computed = old.drillstring.grid
    assert computed is grid_facts_of_case(case)
    for f in fields(GridFacts):
        np.testing.assert_array_equal(getattr(computed, f.name), getattr(stored, f.name), err_msg=f.name)


def test_a_dataset_without_a_case_says_so():
    """Not a drillstring result: a clear ValueError, not a KeyError."""
    with pytest.raises(ValueError, match=r"stores no case \(attrs\['case_toml'\]\)"):
        _ = xr.Dataset().drillstring.case


def test_analysis_plots_and_report_of_a_result_build_no_solver(run, tmp_path, monkeypatch):
    """With a Solver that refuses to be built, the neutral point, the probe
    geometry, a figure that needs the clearance and the whole report of a
    result still work: they read what the result carries."""
    _, path = run

    def refuse(*args, **kwargs):
        raise AssertionError("a Solver was built to analyse a result")

    monkeypatch.setattr(solver_module.Solver, "__init__", refuse)
    with ds.open_result(path) as result:
        ds.plots.neutral_point(result)
        geometry = ds.metrics.probe_geometry(result)
        assert np.all(geometry["clearance"] > 0)
        ds.report.make_report(path, tmp_path / "report")
