"""Case description, validation, hand-over to the core, and presets.

These tests need no integration: they check the Python side of the contract
in docs/core-interface.md and the validation rules of ``Case.validate``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import replace

import pytest

from drillstring import (
    Case,
    Contact,
    Fluid,
    Material,
    Numerics,
    Physics,
    Run,
    Section,
    Stabilizer,
    _core,
    presets,
)
from drillstring.running.solver import SOLVER_SETTINGS

BASE = presets.short_string()  # sections: [0] pipe 300 m, [1] collar 100 m, [2] bit 0.25 m


def section(i: int, **changes) -> Case:
    """BASE with field changes on sections[i]."""
    sections = list(BASE.sections)
    sections[i] = replace(sections[i], **changes)
    return replace(BASE, sections=sections)


def group(name: str, **changes) -> Case:
    """BASE with field changes in one parameter group (material, fluid, ...)."""
    return replace(BASE, **{name: replace(getattr(BASE, name), **changes)})


def stabilizers(*items: Stabilizer) -> Case:
    """BASE with the given stabilizers."""
    return replace(BASE, stabilizers=list(items))


def problems(make) -> str:
    """The ValueError message raised while building a case."""
    with pytest.raises(ValueError) as info:
        make()
    return str(info.value)


# (id, builder of a bad case, substrings the message must contain)
BAD_CASES = [
    # sections
    ("id-not-below-od", lambda: section(1, id=0.19),
     ["sections[1].id = 0.19 m", "must be smaller than od = 0.1778 m"]),
    ("id-equal-od", lambda: section(1, id=0.1778),
     ["sections[1].id = 0.1778 m", "must be smaller than od"]),
    ("id-negative", lambda: section(0, id=-0.01),
     ["sections[0].id = -0.01 m", "must not be negative"]),
    ("length-zero", lambda: section(0, length=0.0),
     ["sections[0].length = 0.0 m", "must be positive"]),
    ("od-negative", lambda: section(0, od=-0.1),
     ["sections[0].od = -0.1 m", "must be positive"]),
    ("element-length-zero", lambda: section(1, element_length=0.0),
     ["sections[1].element_length = 0.0 m", "must be positive"]),
    ("od-above-hole", lambda: section(1, od=0.25),
     ["sections[1].od = 0.25 m", "must not exceed hole.diameter = 0.2413 m"]),
    ("eccentricity-negative", lambda: section(0, eccentricity_ratio=-0.003),
     ["sections[0].eccentricity_ratio = -0.003", "must lie in [0, 1)"]),
    ("eccentricity-outside-tube", lambda: section(0, eccentricity_ratio=1.5),
     ["sections[0].eccentricity_ratio = 1.5", "must lie in [0, 1)"]),
    ("section-name-not-str", lambda: section(0, name=3),
     ["sections[0].name = 3", "must be a string"]),
    ("no-sections", lambda: replace(BASE, sections=[]),
     ["sections = ()", "at least one Section"]),
    ("section-wrong-type", lambda: replace(BASE, sections=[1.0]),
     ["sections[0] = 1.0", "must be a Section"]),
    # finite numbers everywhere
    ("nan-section-length", lambda: section(0, length=math.nan),
     ["sections[0].length = nan m", "must be finite"]),
    ("inf-hole", lambda: replace(BASE, hole_diameter=math.inf),
     ["hole.diameter = inf m", "must be finite"]),
    ("nan-rpm", lambda: replace(BASE, rpm=math.nan),
     ["operating.rpm = nan rpm", "must be finite"]),
    ("nan-rho", lambda: group("material", rho=math.nan),
     ["material.rho = nan kg/m³", "must be finite"]),
    ("nan-fluid", lambda: group("fluid", plastic_viscosity=math.nan),
     ["fluid.plastic_viscosity = nan Pa·s", "must be finite"]),
    ("inf-kp", lambda: group("contact", kp=math.inf),
     ["contact.kp = inf N/m²", "must be finite"]),
    ("nan-rtol", lambda: group("numerics", rtol=math.nan),
     ["numerics.rtol = nan", "must be finite"]),
    ("inf-g", lambda: group("physics", g=-math.inf),
     ["physics.g = -inf m/s²", "must be finite"]),
    ("nan-stabilizer", lambda: stabilizers(Stabilizer(15.0, 1.0, math.nan)),
     ["stabilizers[0].od = nan m", "must be finite"]),
    ("not-a-number", lambda: replace(BASE, wob_kN="70"),
     ["operating.wob_kN = '70'", "must be a number"]),
    # operating point
    ("rpm-negative", lambda: replace(BASE, rpm=-10.0),
     ["operating.rpm = -10.0 rpm", "must not be negative"]),
    ("wob-negative", lambda: replace(BASE, wob_kN=-1.0),
     ["operating.wob_kN = -1.0 kN", "must not be negative"]),
    ("bit-torque-negative", lambda: replace(BASE, bit_torque=-5.0),
     ["operating.bit_torque = -5.0 N·m", "must not be negative"]),
    ("hole-zero", lambda: replace(BASE, hole_diameter=0.0),
     ["hole.diameter = 0.0 m", "must be positive"]),
    # stabilizers
    ("stabilizer-full-hole", lambda: stabilizers(Stabilizer(15.0, 1.0, 0.2413)),
     ["stabilizers[0].od = 0.2413 m", "must be smaller than hole.diameter = 0.2413 m"]),
    ("stabilizer-below-collar", lambda: stabilizers(Stabilizer(15.0, 1.0, 0.17)),
     ["stabilizers[0].od = 0.17 m", "must be larger than od = 0.1778 m",
      "'drill collar'"]),
    ("stabilizer-below-bit", lambda: stabilizers(Stabilizer(0.3, 1.0, 0.239)),
     ["stabilizers[0].distance_from_bit = 0.3 m", "inside the string"]),
    ("stabilizer-above-top", lambda: stabilizers(Stabilizer(400.0, 1.0, 0.239)),
     ["stabilizers[0].distance_from_bit = 400.0 m", "inside the string"]),
    ("stabilizer-across-bit", lambda: stabilizers(Stabilizer(0.5, 1.0, 0.239)),
     ["stabilizers[0].distance_from_bit = 0.5 m", "inside one section",
      "sections[1] 'drill collar'", "sections[2] 'bit'"]),
    ("stabilizer-across-pipe", lambda: stabilizers(Stabilizer(100.25, 1.0, 0.239)),
     ["stabilizers[0].distance_from_bit = 100.25 m", "inside one section",
      "sections[0] 'drill pipe #2'"]),
    ("stabilizer-length-zero", lambda: stabilizers(Stabilizer(15.0, 0.0, 0.239)),
     ["stabilizers[0].length = 0.0 m", "must be positive"]),
    ("stabilizers-overlap",
     lambda: stabilizers(Stabilizer(15.0, 1.0, 0.239), Stabilizer(15.5, 1.0, 0.239)),
     ["stabilizers[1].distance_from_bit = 15.5 m", "overlap stabilizers[0]"]),
    ("stabilizer-wrong-type", lambda: replace(BASE, stabilizers=[(15.0, 1.0, 0.239)]),
     ["stabilizers[0] = (15.0, 1.0, 0.239)", "must be a Stabilizer"]),
    # material
    ("rho-zero", lambda: group("material", rho=0.0),
     ["material.rho = 0.0 kg/m³", "must be positive"]),
    ("youngs-zero", lambda: group("material", youngs_modulus=0.0),
     ["material.youngs_modulus = 0.0 Pa", "must be positive"]),
    ("shear-negative", lambda: group("material", shear_modulus=-1.0),
     ["material.shear_modulus = -1.0 Pa", "must be positive"]),
    ("damping-negative", lambda: group("material", c_kappa_bending=-1.0),
     ["material.c_kappa_bending = -1.0 N·s·m²", "must not be negative"]),
    ("axial-damping-negative", lambda: group("material", c_gamma_axial=-1.0),
     ["material.c_gamma_axial = -1.0 N·s", "must not be negative"]),
    ("group-wrong-type", lambda: replace(BASE, material=None),
     ["material = None", "must be a Material"]),
    # fluid
    ("fluid-density-negative", lambda: group("fluid", density=-1.0),
     ["fluid.density = -1.0 kg/m³", "must not be negative"]),
    ("fluid-heavier-than-steel", lambda: group("fluid", density=8000.0),
     ["fluid.density = 8000.0 kg/m³", "must be smaller than material.rho = 7850.0 kg/m³"]),
    ("yield-point-negative", lambda: group("fluid", yield_point=-1.0),
     ["fluid.yield_point = -1.0 Pa", "must not be negative"]),
    # contact
    ("kp-zero", lambda: group("contact", kp=0.0),
     ["contact.kp = 0.0 N/m²", "must be positive"]),
    ("kc-negative", lambda: group("contact", kc=-1.0),
     ["contact.kc = -1.0 N·s/m²", "must not be negative"]),
    ("mu-negative", lambda: group("contact", mu_d=-0.1),
     ["contact.mu_d = -0.1", "must not be negative"]),
    ("v-s-zero", lambda: group("contact", v_s=0.0),
     ["contact.v_s = 0.0 m/s", "must be positive"]),
    ("min-clearance-zero", lambda: group("contact", min_clearance=0.0),
     ["contact.min_clearance = 0.0 m", "must be positive"]),
    ("literal-not-bool", lambda: group("contact", literal_static_friction="no"),
     ["contact.literal_static_friction = 'no'", "must be true or false"]),
    # numerics
    ("rtol-zero", lambda: group("numerics", rtol=0.0),
     ["numerics.rtol = 0.0", "must lie in (0, 1)"]),
    ("rtol-one", lambda: group("numerics", rtol=1.0),
     ["numerics.rtol = 1.0", "must lie in (0, 1)"]),
    *[
        (f"{name}-zero", (lambda name=name: group("numerics", **{name: 0.0})),
         [f"numerics.{name} = 0.0", "must be positive"])
        for name in ("atol_v", "atol_omega", "atol_q", "atol_x", "atol_kappa", "atol_gamma")
    ],
    ("h-min-zero", lambda: group("numerics", h_min=0.0),
     ["numerics.h_min = 0.0 s", "must be positive"]),
    ("h-min-above-h-max", lambda: group("numerics", h_min=0.1, h_max=0.01),
     ["numerics.h_min = 0.1 s", "must be smaller than numerics.h_max = 0.01 s"]),
    ("hold-friction-dopri5", lambda: group("numerics", integrator="dopri5", hold_friction=True),
     ["numerics.hold_friction = true", "applies to the imex integrator only"]),
    ("max-steps-zero", lambda: group("numerics", max_steps=0),
     ["numerics.max_steps = 0", "must be at least 1"]),
    ("max-steps-fraction", lambda: group("numerics", max_steps=1.5),
     ["numerics.max_steps = 1.5", "must be a non-negative integer"]),
    ("t-ramp-negative", lambda: group("numerics", t_ramp=-1.0),
     ["numerics.t_ramp = -1.0 s", "must not be negative"]),
    ("sign-eps-zero", lambda: group("numerics", sign_eps=0.0),
     ["numerics.sign_eps = 0.0 rad/s", "must be positive"]),
    ("stabilizer-element-too-long", lambda: group("numerics", stabilizer_element_length=0.6),
     ["numerics.stabilizer_element_length = 0.6 m", "must be positive and at most 0.5 m"]),
    ("stabilizer-element-zero", lambda: group("numerics", stabilizer_element_length=0.0),
     ["numerics.stabilizer_element_length = 0.0 m", "must be positive"]),
    ("grading-below-one", lambda: group("numerics", grading=0.9),
     ["numerics.grading = 0.9", "must be between 1 and 10"]),
    ("grading-above-ten", lambda: group("numerics", grading=12.0),
     ["numerics.grading = 12.0 must be between 1 and 10"]),
    ("threads-negative", lambda: group("numerics", threads=-1),
     ["numerics.threads = -1.0", "must be a non-negative integer"]),
    ("quaternion-stabilization-negative",
     lambda: group("numerics", quaternion_stabilization=-1.0),
     ["numerics.quaternion_stabilization = -1.0 1/s", "must not be negative"]),
    # physics
    ("g-negative", lambda: group("physics", g=-9.81),
     ["physics.g = -9.81 m/s²", "must not be negative"]),
    ("switch-not-bool", lambda: group("physics", gravity="yes"),
     ["physics.gravity = 'yes'", "must be true or false"]),
]


@pytest.mark.parametrize(
    "make, expected", [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES]
)
def test_bad_case_is_rejected_with_its_message(make, expected):
    """Each validation rule rejects its bad value with a ValueError whose
    message names the field path, the value with its unit, and the rule."""
    message = problems(make)
    for text in expected:
        assert text in message, f"{text!r} not in:\n{message}"


def test_all_problems_are_collected_in_one_message():
    """Two independent mistakes are both reported, one per line, in a single error."""
    sections = list(BASE.sections)
    sections[1] = replace(sections[1], id=0.19)
    message = problems(lambda: replace(BASE, sections=sections, rpm=-10.0))
    lines = message.splitlines()
    assert lines[0] == "invalid Case:"
    assert any(line.startswith("sections[1].id = 0.19 m") for line in lines)
    assert any(line.startswith("operating.rpm = -10.0 rpm") for line in lines)
    assert len(lines) == 3


def test_problems_in_groups_and_sections_are_collected_together():
    """Errors from a section, a stabilizer and several parameter groups all appear."""
    message = problems(
        lambda: Case(
            sections=[Section("pipe", 100.0, 0.127, 0.2, 0.003)],
            stabilizers=[Stabilizer(200.0, 1.0, 0.2)],
            material=Material(rho=-1.0),
            contact=Contact(kp=0.0),
            numerics=Numerics(rtol=2.0),
        )
    )
    for path in ("sections[0].id", "stabilizers[0].distance_from_bit", "material.rho",
                 "contact.kp", "numerics.rtol"):
        assert path in message


def test_full_gauge_bit_and_solid_section_are_valid():
    """od equal to the hole diameter (the full-gauge bit) and id = 0 (solid) are accepted
    (on a 1 m string the probes must move inside it: the default ones are 3 and 10 m up)."""
    bit = BASE.sections[-1]
    assert bit.od == BASE.hole_diameter and bit.id == 0.0
    Case(sections=[Section("bit only", 1.0, 0.2413, 0.0, 0.013, 0.25)], run=Run(probes=(0.5,)))


def test_zero_operating_point_is_valid():
    """rpm = 0, wob_kN = 0, bit_torque = 0 and t_ramp = 0 (the paper's step) are allowed."""
    case = replace(BASE, rpm=0.0, wob_kN=0.0, bit_torque=0.0,
                   numerics=Numerics(t_ramp=0.0))
    assert case.rotary_speed == 0.0 and case.wob == 0.0


def test_stabilizer_on_the_collar_is_valid():
    """A stabilizer wholly inside the collar, larger than the collar and smaller
    than the hole, is accepted, also touching the collar's lower end."""
    stabilizers(Stabilizer(15.0, 1.0, 0.239))
    stabilizers(Stabilizer(0.75, 1.0, 0.239))  # 0.25–1.25 m: from the collar's bottom
    stabilizers(Stabilizer(10.0, 1.0, 0.239), Stabilizer(11.0, 1.0, 0.231))  # touching


def test_replace_builds_a_new_validated_case():
    """dataclasses.replace changes one field, leaves the original alone, and
    validates the new case."""
    faster = replace(BASE, rpm=60.0)
    assert faster.rpm == 60.0 and BASE.rpm == 100.0
    assert faster.sections == BASE.sections
    softer = replace(BASE, contact=replace(BASE.contact, kp=5e7))
    assert softer.contact.kp == 5e7 and softer.contact.mu_d == BASE.contact.mu_d
    with pytest.raises(ValueError, match=r"rpm = -1\.0 rpm"):
        replace(BASE, rpm=-1.0)


def test_case_is_frozen_and_stores_tuples():
    """Cases are immutable; lists given for sections and stabilizers become tuples,
    so equal cases compare equal and hash alike."""
    case = Case(sections=list(BASE.sections), stabilizers=[Stabilizer(15.0, 1.0, 0.239)])
    assert isinstance(case.sections, tuple) and isinstance(case.stabilizers, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.rpm = 10.0  # type: ignore[misc]
    twin = Case(sections=tuple(BASE.sections), stabilizers=(Stabilizer(15.0, 1.0, 0.239),))
    assert case == twin and hash(case) == hash(twin)


def test_defaults_are_table_1():
    """Group defaults are the Table 1 values of the paper."""
    m, f, c, p = Material(), Fluid(), Contact(), Physics()
    assert (m.rho, m.youngs_modulus, m.shear_modulus) == (7850, 2.10e11, 7.84e10)
    assert (m.c_kappa_bending, m.c_kappa_torsion) == (6300, 4850)
    assert (m.c_gamma_shear, m.c_gamma_axial) == (7000, 18800)
    assert (f.density, f.yield_point, f.plastic_viscosity) == (1300, 10, 0.038)
    assert (c.kp, c.kc, c.mu_d) == (1e8, 60, 0.2)
    assert p.g == 9.81
    assert Case(sections=BASE.sections).hole_diameter == 0.2413
    assert Case(sections=BASE.sections).bit_torque == 3000.0


def test_unit_conversions():
    """rpm → rad/s and kN → N at the boundary: 100 rpm = 10.4719755… rad/s, 70 kN = 70 000 N."""
    case = presets.paper_bha(rpm=100.0, wob_kN=70.0)
    assert case.rotary_speed == pytest.approx(10.471975511965976, rel=1e-15)
    assert case.wob == 70000.0
    # The core takes them in the user's units, under the case-file keys, and
    # converts them itself (rust/model/params.rs, Operating; its unit test
    # checks the same figures there).
    _, params = case.to_core()
    assert params["operating.rpm"] == 100.0 and params["operating.wob_kN"] == 70.0


# The grid's records mirror the case file: [[sections]], [[stabilizers]],
# the [well] hole stretches (and survey, for a deviated hole).
GRID_KEYS = {"sections", "stabilizers", "hole"}
RECORD_KEYS = {"sections": {"length", "od", "id", "eccentricity_ratio", "element_length"},
               "stabilizers": {"distance_from_bit", "length", "od"}, "hole": {"top", "bottom", "diameter"}}
# The core's settings (declared once, in the core; less those a Solver sets,
# not a case), by case-file key, plus the disturbance and set-point lists.
PARAM_KEYS = ({p["path"] for p in _core.parameters()} - set(SOLVER_SETTINGS)) | {"kicks", "pushes", "schedule"}


def test_to_core_has_exactly_the_documented_keys_and_types():
    """to_core gives the grid and params dicts of docs/core-interface.md: the
    documented keys only, float64 1-D arrays, and settings of the schema's
    kinds (float, int, bool, str, tuples)."""
    case = presets.paper_bha(stabilizer=Stabilizer(15.0, 1.0, 0.239))
    grid, params = case.to_core()
    assert set(grid) == GRID_KEYS
    assert set(params) == PARAM_KEYS
    for key in ("sections", "stabilizers"):
        assert grid[key] and all(set(r) == RECORD_KEYS[key] for r in grid[key]), key
        assert all(type(v) is float for r in grid[key] for v in r.values()), key
    kinds = {"number": float, "integer": int, "bool": bool, "text": str, "list": tuple, "names": tuple}
    expected = {p["path"]: kinds[p["kind"]] for p in _core.parameters()} | {"kicks": list, "pushes": list, "schedule": list}
    for key, value in params.items():
        assert type(value) is expected[key], key


def test_to_core_values():
    """Section records run top to bottom, records and settings go over under
    their case-file keys, settings in the file's units (rpm and kN
    included): no name changes on the way down."""
    case = replace(
        presets.paper_bha(stabilizer=Stabilizer(15.0, 1.0, 0.239)),
        physics=Physics(eccentricity=False, friction=False),
        contact=Contact(literal_static_friction=True, exact_rolling_rate=True),
    )
    grid, params = case.to_core()
    def column(key: str, name: str) -> list[float]:
        return [r[name] for r in grid[key]]

    assert column("sections", "length") == [6800.0, 2980.0, 220.0, 0.25]
    assert column("sections", "od") == [0.1492, 0.1270, 0.1778, 0.2413]
    assert column("sections", "id") == [0.127, 0.109, 0.0714, 0.0]
    assert column("sections", "eccentricity_ratio") == [0.003, 0.003, 0.013, 0.013]
    assert column("sections", "element_length") == [5.0, 5.0, 1.0, 0.25]
    assert grid["stabilizers"] == [{"distance_from_bit": 15.0, "length": 1.0, "od": 0.239}]
    assert grid["hole"] == []
    assert params["numerics.stabilizer_element_length"] == 0.5 and params["numerics.grading"] == 2.0
    assert params["material.rho"] == 7850.0 and params["fluid.density"] == 1300.0
    assert params["fluid.yield_point"] == 10.0 and params["fluid.plastic_viscosity"] == 0.038
    assert params["material.c_kappa_bending"] == 6300.0 and params["material.c_gamma_axial"] == 18800.0
    assert params["physics.eccentricity"] is False and params["physics.friction"] is False
    assert params["physics.gravity"] is True and params["physics.contact"] is True
    assert params["physics.fluid_torque"] is True
    assert params["contact.literal_static_friction"] is True and params["contact.exact_rolling_rate"] is True
    assert params["hole.diameter"] == 0.2413 and params["operating.bit_torque"] == 3000.0
    assert params["operating.rpm"] == 100.0 and params["operating.wob_kN"] == 70.0
    assert params["numerics.t_ramp"] == 5.0 and params["physics.g"] == 9.81
    assert params["run.probes"] == (3.0, 10.0)


def test_to_core_without_stabilizers_gives_empty_lists():
    """No stabilizers give an empty list rather than a missing key."""
    grid, _ = BASE.to_core()
    assert grid["stabilizers"] == [] and len(grid["sections"]) == len(BASE.sections)


def test_the_core_names_a_bad_record_as_the_case_file_would():
    """A record the core cannot read — a key missing, a key it does not know,
    a value that is not a number — is refused naming the list, the index and
    the key: `sections[1].od`, the path a case file's reader would say."""
    grid, params = BASE.to_core()
    for change, expected in (
            (lambda g, p: g["sections"][1].pop("od"), "sections[1].od is missing"),
            (lambda g, p: g["sections"][0].update(odd=1.0), "sections[0].odd is not a key of sections"),
            (lambda g, p: g["sections"][2].update(id="thin"), "sections[2].id = 'thin' must be a number"),
            (lambda g, p: p.update(kicks=[{"from_bit": 1.0}]), "kicks[0].t is missing"),
            (lambda g, p: p.update(schedule=[{"time": 6.0, "rpm": 60.0, "wob_kN": 50.0, "ramp": "slow"}]),
             "operating.schedule[0].ramp = 'slow' must be a number")):
        g, p = BASE.to_core()
        change(g, p)
        with pytest.raises(ValueError, match=re.escape(expected)):
            _core.Solver(g, p)
    assert _core.Solver(grid, params) is not None


def test_preset_lengths():
    """Table 2 string: 6800 + 2980 + 220 + 0.25 = 10 000.25 m; the uniform pipe
    has the same bit (10 000.25 m); the short string is 400.25 m."""
    assert presets.paper_bha().length == pytest.approx(10000.25, abs=1e-9)
    assert [s.length for s in presets.paper_bha().sections] == [6800.0, 2980.0, 220.0, 0.25]
    assert presets.uniform_pipe().length == pytest.approx(10000.25, abs=1e-9)
    assert presets.short_string().length == pytest.approx(400.25, abs=1e-9)


def test_preset_operating_points_and_overrides():
    """Preset defaults (S1: 40 rpm / 50 kN; Table 2: 100 rpm / 70 kN) and
    keyword overrides of any Case field; unknown fields raise TypeError."""
    s1 = presets.uniform_pipe()
    assert (s1.rpm, s1.wob_kN) == (40.0, 50.0)
    pipe, bit = s1.sections
    assert (pipe.od, pipe.id, pipe.eccentricity_ratio) == (0.127, 0.109, 0.003)
    assert pipe.element_length == 5.0
    assert (bit.od, bit.id, bit.length) == (0.2413, 0.0, 0.25)
    bha = presets.paper_bha(rpm=60.0, wob_kN=110.0, bit_torque=2000.0)
    assert (bha.rpm, bha.wob_kN, bha.bit_torque) == (60.0, 110.0, 2000.0)
    with pytest.raises(TypeError, match="no_such_field"):
        presets.paper_bha(no_such_field=1)
    assert set(presets.PRESETS) == {"paper-bha", "uniform-pipe", "short-string", "j-well", "s-well"}
    for name, factory in presets.PRESETS.items():
        assert isinstance(factory(), Case), name


@pytest.mark.parametrize("distance", [10.0, 15.0, 20.0, 25.0, 30.0])
@pytest.mark.parametrize("od", [0.239, 0.235, 0.231, 0.220, 0.200])
def test_study_stabilizers_are_valid(distance, od):
    """Every stabilizer of studies S4–S7 (1 m long, centre 10–30 m above the bit,
    OD 0.200–0.239 m) fits on the Table 2 collar."""
    case = presets.paper_bha(stabilizer=Stabilizer(distance, 1.0, od))
    assert case.stabilizers == (Stabilizer(distance, 1.0, od),)
