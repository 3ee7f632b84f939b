"""Shared builders for the physics tests: small strings that run in seconds."""

from __future__ import annotations

import os
from dataclasses import replace

# The suite runs on two xdist workers over two cores: one BLAS thread each.
# OpenBLAS's default of one thread a core puts four busy threads on two cores
# in the dense eigen-analyses, which then take several times longer (it
# reads the variable once, when numpy first loads: hence before its import).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import pytest

import drillstring as ds
from drillstring.input.case import Case, Material, Numerics, Physics, Section

COLLAR = dict(od=0.1778, id=0.0714)
PIPE2 = dict(od=0.1270, id=0.109)


def string_case(
    sections: list[Section],
    *,
    rpm: float = 0.0,
    wob_kN: float = 0.0,
    bit_torque: float = 0.0,
    gravity: bool = True,
    contact: bool = True,
    friction: bool = True,
    eccentricity: bool = True,
    fluid_torque: bool = True,
    damping: bool = True,
    t_ramp: float = 5.0,
    rtol: float = 1e-5,
    **numerics: float,
) -> Case:
    """A case on the given sections with switches for each physical effect."""
    material = Material() if damping else Material(
        c_kappa_bending=0.0, c_kappa_torsion=0.0, c_gamma_shear=0.0, c_gamma_axial=0.0
    )
    return Case(
        sections=tuple(sections),
        rpm=rpm,
        wob_kN=wob_kN,
        bit_torque=bit_torque,
        material=material,
        physics=Physics(
            gravity=gravity,
            contact=contact,
            friction=friction,
            eccentricity=eccentricity,
            fluid_torque=fluid_torque,
        ),
        numerics=replace(Numerics(), t_ramp=t_ramp, rtol=rtol, **numerics),
    )


def flat(state: dict[str, np.ndarray]) -> np.ndarray:
    """The state (or derivative) dict as one vector, in a fixed field order."""
    return np.concatenate([state[k].ravel() for k in ds.solver.STATE_FIELDS])


def unflat(solver: ds.Solver, y: np.ndarray) -> dict[str, np.ndarray]:
    """Inverse of :func:`flat` for the solver's grid."""
    out, k = {}, 0
    for name, (where, width, _) in ds.solver.STATE_FIELDS.items():
        rows = solver.n_nodes if where == "node" else solver.n_elements
        out[name] = y[k : k + rows * width].reshape(rows, width).copy()
        k += rows * width
    return out


@pytest.fixture(scope="session")
def short_result(tmp_path_factory):
    """Path of a real result file, made once per test session: the short
    preset string (300 m pipe, 100 m collar, bit) at 100 rpm and 70 kN with a
    0.01 s ramp, 0.3 s simulated, probes 3 m and 10 m above the bit at 1 kHz,
    snapshots at 50 Hz. About 5 s of wall time."""
    case = ds.presets.short_string()
    case = replace(case, numerics=replace(case.numerics, t_ramp=0.01),
                   run=replace(case.run, duration=0.3, probes=(3.0, 10.0), probe_rate=1000.0, snapshot_rate=50.0))
    path = tmp_path_factory.mktemp("results") / "short.nc"
    ds.simulate(case, 0.3, probes=(3.0, 10.0), probe_rate=1000.0, snapshot_rate=50.0, path=path,
                progress=False).close()
    return path
