"""What a result carries besides its arrays: its case and its grid.

Every result of drillstring (a run's Dataset, whether from ``simulate``,
:func:`drillstring.open_result` or plain ``xr.open_dataset``, and a whirl
probe's or a study's table that stores the case) has an accessor
``.drillstring``::

    result = ds.open_result("run.nc")
    result.drillstring.case            # the Case, parsed once from attrs['case_toml']
    result.drillstring.grid.clearance  # node clearance r_c, m (a GridFacts)

so that analysis, plots and reports never parse the case text again or
build a Solver to learn the grid: a run stores its grid facts (node
clearance, contact and control lengths, element centres and lengths, the
static axial force and hook load) when it begins; for a file written
before they were stored, the accessor computes them once from the case.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..input.case import Case
from ..input.casefile import dumps_case, loads_case

__all__ = ["GridFacts", "grid_facts", "grid_facts_of_case", "ResultAccessor"]


@dataclass(frozen=True)
class GridFacts:
    """The grid of a case and its static state, as analysis needs them.

    Attributes:
        s_nodes: arc length of each node from the surface, m (N+1,).
        clearance: radial clearance r_c of each node, m (hole radius − contact radius).
        contact_radius: contact radius r_o of each node, m.
        control_length: control length of each node (half of each adjacent element), m.
        s_elements: arc length of each element centre, m (N,).
        element_length: length of each element, m.
        static_axial_force: axial force F_z on each element at the static
            initial state, N, tension positive (in a deviated well the state
            laid along the hole, before the settle).
        static_hook_load: hook load at rest, N (buoyed weight − WOB).
    """

    s_nodes: np.ndarray
    clearance: np.ndarray
    contact_radius: np.ndarray
    control_length: np.ndarray
    s_elements: np.ndarray
    element_length: np.ndarray
    static_axial_force: np.ndarray
    static_hook_load: float


def grid_facts(solver: Any) -> GridFacts:
    """The :class:`GridFacts` of a :class:`~drillstring.running.solver.Solver` at its current state."""
    node, element = solver.node_properties(), solver.element_properties()
    return GridFacts(
        s_nodes=np.asarray(solver.s_nodes, dtype=np.float64),
        clearance=np.asarray(node["clearance"], dtype=np.float64),
        contact_radius=np.asarray(node["contact_radius"], dtype=np.float64),
        control_length=np.asarray(node["control_length"], dtype=np.float64),
        s_elements=np.asarray(solver.s_elements, dtype=np.float64),
        element_length=np.asarray(element["length"], dtype=np.float64),
        static_axial_force=np.asarray(solver.forces()["F"][:, 2], dtype=np.float64),
        static_hook_load=float(solver.hook_load()),
    )


@functools.lru_cache(maxsize=16)
def _facts_of_text(text: str) -> GridFacts:
    from .solver import Solver

    return grid_facts(Solver(loads_case(text, source="case_toml"), threads=1, settle=False))


def grid_facts_of_case(case: Case) -> GridFacts:
    """The :class:`GridFacts` of a case at its static initial state (a solver
    built once per case, without the settle of a deviated well; cached)."""
    return _facts_of_text(dumps_case(case))


# Stored variables of a result file → GridFacts fields.
_STORED = {"s": "s_nodes", "node_clearance": "clearance", "node_contact_radius": "contact_radius",
           "node_control_length": "control_length", "s_element": "s_elements",
           "element_length": "element_length", "static_axial_force": "static_axial_force"}


@xr.register_dataset_accessor("drillstring")
class ResultAccessor:
    """``result.drillstring``: the case and the grid facts a result carries."""

    def __init__(self, dataset: xr.Dataset) -> None:
        self._ds = dataset
        self._case: Case | None = None
        self._grid: GridFacts | None = None

    @property
    def case(self) -> Case:
        """The :class:`~drillstring.Case` the result was computed from.

        Raises:
            ValueError: when the Dataset stores no case (not a drillstring result).
        """
        if self._case is None:
            text = self._ds.attrs.get("case_toml")
            if text is None:
                raise ValueError("this Dataset stores no case (attrs['case_toml']): not a drillstring result")
            self._case = _case_of_text(str(text))
        return self._case

    @property
    def grid(self) -> GridFacts:
        """The :class:`GridFacts` of the result's case: as the run stored them,
        or (files written before they were stored) computed once from the case."""
        if self._grid is None:
            ds = self._ds
            if all(name in ds.variables for name in _STORED) and "static_hook_load" in ds.attrs:
                stored = {field: np.asarray(ds[name].values, dtype=np.float64) for name, field in _STORED.items()}
                self._grid = GridFacts(**stored, static_hook_load=float(ds.attrs["static_hook_load"]))
            else:
                self._grid = grid_facts_of_case(self.case)
        return self._grid


@functools.lru_cache(maxsize=16)
def _case_of_text(text: str) -> Case:
    return loads_case(text, source="result attrs['case_toml']")
