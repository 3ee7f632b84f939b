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
"""

import importlib
from typing import Any

from . import formulas, presets, studies
from ._core import SimulationError
from ._version import __version__
from .case import Bit, Case, Contact, Fluid, Kick, Material, Numerics, Physics, Push, Run, Section, Stabilizer
from .casefile import CaseFileError, dumps_case, load_case, loads_case, save_case
from .results import open_result
from .simulate import resume, simulate
from .solver import Solver

__all__ = [
    "Case",
    "Section",
    "Stabilizer",
    "Bit",
    "Material",
    "Fluid",
    "Contact",
    "Numerics",
    "Physics",
    "Run",
    "Kick",
    "Push",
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
    "__version__",
]

# Submodules reached as attributes (ds.metrics.grms, ds.plots...), imported
# on first use so that `import drillstring` stays fast (matplotlib, scipy).
_LAZY = ("metrics", "plots", "report", "study_report", "whirl", "modal", "summary", "study_summary", "fielddata", "runner")


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return importlib.import_module(f".{name}", __name__)
    if name == "whirl_probe":
        return importlib.import_module(".whirl", __name__).whirl_probe
    raise AttributeError(f"module 'drillstring' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY, "whirl_probe"])
