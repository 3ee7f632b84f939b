"""drillstring: lateral vibration of ultra-deep drill strings.

A Cosserat-rod model of a vertical drill string with wall contact, friction,
mass eccentricity, buoyancy and drilling-fluid torque (Yu et al., Petroleum
Science 2026, with the corrections of docs/model.md), integrated by a Rust core.

Quick start::

    import drillstring as ds
    case = ds.presets.paper_bha(rpm=100.0, wob_kN=70.0)
    result = ds.simulate(case, duration=10.0, path="run.nc")

SI units throughout, except ``rpm`` (rev/min) and ``wob_kN`` (kN) where a
user sets the operating point.

The package is layered along the data's way, each layer importing only the
ones below it (docs/architecture.md):

- ``input``: the case (schema groups, validation), case files, BHA tally
  sheets, well paths, presets;
- ``running``: the solver, simulate/resume, result files;
- ``analysis``: metrics, modes and Campbell diagrams, field data;
- ``output``: plots, reports, run summaries;
- ``studies``: whirl probes, studies and their reports, the worker that runs
  one case;
- ``cli``: the command line, which parses and calls one function below.

Under them ``formulas`` (closed-form checks, no imports) and ``_core`` (the
Rust core). The modules users reach are attributes of the package too
(``ds.metrics``, ``ds.plots``, ``ds.presets``, ...), imported on first use.
"""

import importlib
from typing import Any

from . import formulas, studies
from ._core import SimulationError
from ._version import __version__
from .input import presets
from .input.case import (
    Bit,
    Case,
    Contact,
    Fluid,
    Kick,
    Material,
    Numerics,
    Physics,
    Push,
    Run,
    Section,
    SetPoint,
    Stabilizer,
    TopDrive,
)
from .input.casefile import CaseFileError, dumps_case, load_case, loads_case, save_case
from .running.results import open_result
from .running.simulate import resume, simulate
from .running.solver import Solver

__all__ = [
    "Case",
    "Section",
    "Stabilizer",
    "Bit",
    "TopDrive",
    "Material",
    "Fluid",
    "Contact",
    "Numerics",
    "Physics",
    "Run",
    "Kick",
    "Push",
    "SetPoint",
    "load_case",
    "loads_case",
    "save_case",
    "dumps_case",
    "CaseFileError",
    "Solver",
    "simulate",
    "resume",
    "open_result",
    "formulas",
    "studies",
    "SimulationError",
    "presets",
    "whirl_probe",
    "operating_map",
    "__version__",
]

# Modules reached as attributes (ds.metrics, ds.plots...), by where they
# live, imported on first use so that `import drillstring` stays fast
# (matplotlib, scipy).
_LAZY = {
    "case": "input.case", "casefile": "input.casefile", "bha": "input.bha", "well": "input.well",
    "solver": "running.solver", "results": "running.results",
    "metrics": "analysis.metrics", "modal": "analysis.modal", "fielddata": "analysis.fielddata",
    "plots": "output.plots", "report": "output.report", "summary": "output.summary",
    "study_summary": "output.study_summary",
    "whirl": "studies.whirl", "study_report": "studies.study_report", "runner": "studies.runner",
    "maps": "studies.maps", "settling": "studies.settling", "engine": "studies.engine",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return importlib.import_module(f".{_LAZY[name]}", __name__)
    if name == "whirl_probe":
        return importlib.import_module(".studies.whirl", __name__).whirl_probe
    if name == "operating_map":
        return importlib.import_module(".studies.maps", __name__).operating_map
    raise AttributeError(f"module 'drillstring' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY, "whirl_probe", "operating_map"])
