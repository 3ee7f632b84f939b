"""Case files (TOML): reading, writing, the Run group and Case.warnings.

No integration is run: these tests check drillstring.casefile, the Run rules
of Case.validate and the buckling warning.
"""

from __future__ import annotations

import math
import re
from dataclasses import fields, replace
from pathlib import Path

import pytest

import drillstring as ds
from drillstring import (
    Case,
    CaseFileError,
    Contact,
    Material,
    Numerics,
    Physics,
    Run,
    Section,
    Stabilizer,
    casefile,
    dumps_case,
    load_case,
    loads_case,
    presets,
    save_case,
)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = {
    "paper_bha.toml": presets.paper_bha(),
    "uniform_pipe.toml": presets.uniform_pipe(),
    "stabilized_bha.toml": presets.paper_bha(stabilizer=Stabilizer(15.0, 1.0, 0.239)),
    "j_well.toml": presets.j_well(),
    "s_well.toml": presets.s_well(),
}

# The Table 2 sections and nothing else: every other table takes its default.
SECTIONS_TOML = """\
[[sections]]
name = "drill pipe #1"
length = 6800
od = 0.1492
id = 0.127
eccentricity_ratio = 0.003

[[sections]]
name = "drill pipe #2"
length = 2980
od = 0.1270
id = 0.109
eccentricity_ratio = 0.003

[[sections]]
name = "drill collar"
length = 220
od = 0.1778
id = 0.0714
eccentricity_ratio = 0.013
element_length = 1

[[sections]]
name = "bit"
length = 0.25
od = 0.2413
id = 0
eccentricity_ratio = 0.013
element_length = 0.25
"""


def problems(text: str) -> list[str]:
    """The problem lines of the CaseFileError raised while reading ``text``."""
    with pytest.raises(CaseFileError) as info:
        loads_case(text, source="case.toml")
    message = str(info.value)
    assert message.splitlines()[0] == "invalid case file case.toml:"
    assert info.value.problems == message.splitlines()[1:]
    return info.value.problems


def problem_text(text: str) -> str:
    """All problem lines of reading ``text`` as one string."""
    return "\n".join(problems(text))


# --------------------------------------------------------------------------
# Examples and round trips


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_example_equals_its_preset(name):
    """Each file in examples/ reads to exactly the Case of its preset."""
    assert load_case(ROOT / "examples" / name) == EXAMPLES[name]


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_example_round_trip(name):
    """An example read, written and read again gives an equal Case."""
    case = load_case(ROOT / "examples" / name)
    assert loads_case(dumps_case(case)) == case


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_example_comments_every_key_with_its_unit(name):
    """Every key line of an example carries a comment starting with its unit in brackets."""
    for line in (ROOT / "examples" / name).read_text(encoding="utf-8").splitlines():
        if "=" in line and not line.startswith("#"):
            assert re.search(r"  # \[[^\]]+\] \S", line), line


PRESET_CASES = {
    **{name: factory() for name, factory in presets.PRESETS.items()},
    "paper-bha-stabilized": presets.paper_bha(stabilizer=Stabilizer(15.0, 1.0, 0.239)),
    "short-string-two-stabilizers": presets.short_string(
        stabilizers=(Stabilizer(10.0, 1.0, 0.239), Stabilizer(11.0, 1.0, 0.231))
    ),
}


@pytest.mark.parametrize("name", sorted(PRESET_CASES))
def test_preset_round_trip(name):
    """Every preset written and read back is equal to itself."""
    case = PRESET_CASES[name]
    assert loads_case(dumps_case(case)) == case


def test_round_trip_is_exact_for_awkward_values():
    """Floats that have no short decimal form, tiny and huge magnitudes, integer
    fields, flipped switches, several probes and a name needing escapes all
    come back bit for bit."""
    base = presets.short_string()
    sections = list(base.sections)
    sections[0] = replace(sections[0], name='pipe "A" \\ tab\t new\nline \x7f ü', length=0.1 + 0.2 + 300)
    sections[1] = replace(sections[1], od=1 / 6, id=1 / 7, eccentricity_ratio=1 / 3)
    case = replace(
        base,
        sections=sections,
        rpm=2 / 3 * 100,
        wob_kN=math.pi * 10,
        material=Material(youngs_modulus=1.2345678901234567e17, shear_modulus=7.000000000000001e10),
        contact=Contact(kp=1.7976931348623157e308, literal_static_friction=True, min_clearance=5e-5),
        numerics=Numerics(atol_gamma=5e-324, max_steps=1, threads=3, rtol=0.1 + 0.2, t_ramp=0.0),
        physics=Physics(eccentricity=False, fluid_torque=False),
        run=Run(duration=0.30000000000000004, probes=(0.1, 1 / 3, 399.99999999999994),
                probe_rate=1e6, snapshot_rate=123456789.123),
    )
    again = loads_case(dumps_case(case))
    assert again == case
    for a, b in zip(fields(Case), fields(Case)):
        assert repr(getattr(again, a.name)) == repr(getattr(case, b.name))


def test_floats_are_written_readably():
    """Large round values are written with an exponent (2.1e11), small ones in
    short form (1e-5), and everything else as Python's shortest repr."""
    text = dumps_case(presets.paper_bha())
    assert "youngs_modulus = 2.1e11" in text
    assert "kp = 1e8" in text
    assert "rtol = 1e-6" in text
    assert "diameter = 0.2413" in text
    assert "length = 6800.0" in text
    assert "probes = [3.0, 10.0]" in text


def test_omitted_tables_and_keys_take_the_defaults():
    """A file with only the Table 2 sections (integers for lengths) is the paper
    preset: every omitted table and key takes its dataclass default."""
    case = loads_case(SECTIONS_TOML)
    assert case == presets.paper_bha()
    assert case.run == Run()
    assert type(case.sections[0].length) is float


def test_save_and_load_a_file(tmp_path):
    """save_case writes a UTF-8 file with the header as comments; load_case reads it back."""
    case = presets.paper_bha(rpm=60.0, wob_kN=110.0)
    path = tmp_path / "sweep.toml"
    save_case(case, path, header="S3 at 60 rpm\nand 110 kN")
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# S3 at 60 rpm\n# and 110 kN\n")
    assert load_case(path) == case
    assert load_case(str(path)) == case


def test_every_key_is_documented():
    """Every key of every table has a help text, a comment in the written file,
    and a row in docs/case-files.md; every Case field has a home in the file."""
    docs = (ROOT / "docs" / "case-files.md").read_text(encoding="utf-8")
    text = dumps_case(PRESET_CASES["paper-bha-stabilized"])
    homes = set()
    for table, (cls, keys) in casefile._TABLES.items():
        assert f"[{table}]" in docs, table
        for key, name in keys.items():
            assert casefile.HELP[f"{table}.{key}"], (table, key)
            assert f"| `{key}` |" in docs, (table, key)
            assert re.search(rf"^{key} = .*  # \[", text, re.MULTILINE), (table, key)
            if cls is Case:
                homes.add(name)
        if cls is not Case:
            homes.add(table)
    # [[disturbances]]: tables of two kinds, told apart by `kind`.
    assert "[[disturbances]]" in docs and "| `kind` |" in docs
    with_disturbances = dumps_case(replace(PRESET_CASES["paper-bha-stabilized"],
                                           disturbances=(ds.Kick(t=1.0), ds.Push(t=1.0, force=1.0))))
    disturbance_keys = {"disturbances.kind"}
    for kind, cls in casefile.DISTURBANCE_KINDS.items():
        for f in fields(cls):
            disturbance_keys.add(f"{kind}.{f.name}")
            assert casefile.HELP[f"{kind}.{f.name}"] and f"| `{f.name}` |" in docs, (kind, f.name)
            assert re.search(rf"^{f.name} = .*  # \[", with_disturbances, re.MULTILINE), (kind, f.name)
    homes.add("disturbances")
    # [[operating.schedule]]: set points inside [operating].
    assert "[[operating.schedule]]" in docs
    schedule_keys = {f"operating.schedule.{f.name}" for f in fields(ds.SetPoint)}
    with_schedule = dumps_case(replace(PRESET_CASES["paper-bha-stabilized"], schedule=(ds.SetPoint(10.0, 60.0, 50.0),)))
    for f in fields(ds.SetPoint):
        assert casefile.HELP[f"operating.schedule.{f.name}"] and f"`{f.name}`" in docs, f.name
        assert re.search(rf"^{f.name} = .*  # \[", with_schedule, re.MULTILINE), f.name
    homes.add("schedule")
    assert homes == {f.name for f in fields(Case)}
    assert set(casefile.HELP) == {f"{t}.{k}" for t, (_, keys) in casefile._TABLES.items() for k in keys} \
        | disturbance_keys | schedule_keys


# --------------------------------------------------------------------------
# The Run group


def test_run_defaults_and_tuples():
    """Run defaults are 60 s, probes 3 and 10 m above the bit, 1000 Hz, 20 Hz,
    60 s between checkpoints; a list of probes is stored as a tuple; an old-style
    positional Case construction still works and gets the default Run."""
    run = Run()
    assert (run.duration, run.probes, run.probe_rate, run.snapshot_rate, run.checkpoint_every) == (
        60.0, (3.0, 10.0), 1000.0, 20.0, 60.0)
    assert Run(probes=[1.0, 2.0]).probes == (1.0, 2.0)
    case = Case(presets.paper_bha().sections, (), 0.2413, 100.0, 70.0)
    assert case.run == Run() and [f.name for f in fields(Case)][-4:] == ["run", "disturbances", "well", "schedule"]


def test_run_rule_in_python():
    """The Run rules apply to a Case built in Python, with the field path run.*."""
    with pytest.raises(ValueError, match=r"run\.duration = 3\.0 s must be longer than "
                                         r"numerics\.t_ramp = 5\.0 s"):
        replace(presets.paper_bha(), run=Run(duration=3.0))
    # with the paper's step (t_ramp = 0) a short run is fine
    replace(presets.paper_bha(), run=Run(duration=0.5), numerics=Numerics(t_ramp=0.0))


LENGTH = "(0 < d < 10000.25 m)"

# (id, [run] lines, substrings the message must contain)
BAD_RUNS = [
    ("duration-zero", "duration = 0.0", ["run.duration = 0.0 s must be positive"]),
    ("duration-negative", "duration = -60", ["run.duration = -60.0 s must be positive"]),
    ("duration-nan", "duration = nan", ["run.duration = nan s must be finite"]),
    ("duration-inf", "duration = inf", ["run.duration = inf s must be finite"]),
    ("duration-shorter-than-ramp", "duration = 3.0",
     ["run.duration = 3.0 s must be longer than numerics.t_ramp = 5.0 s",
      "a run shorter than its start-up ramp never reaches the operating point"]),
    ("duration-equal-to-ramp", "duration = 5.0",
     ["run.duration = 5.0 s must be longer than numerics.t_ramp = 5.0 s"]),
    ("probes-empty", "probes = []", ["run.probes = () must hold at least one distance"]),
    ("probes-not-a-list", "probes = 3.0", ["run.probes = 3.0 must be a list of distances"]),
    ("probe-not-a-number", 'probes = [3.0, "ten"]', ["run.probes[1] = 'ten' must be a number"]),
    ("probe-nan", "probes = [nan]", ["run.probes[0] = nan m must be finite"]),
    ("probe-above-top", "probes = [3.0, 12000]",
     [f"run.probes[1] = 12000.0 m must lie inside the string {LENGTH}"]),
    ("probe-at-top", "probes = [10000.25]",
     [f"run.probes[0] = 10000.25 m must lie inside the string {LENGTH}"]),
    ("probe-at-bit", "probes = [0.0]",
     [f"run.probes[0] = 0.0 m must lie inside the string {LENGTH}"]),
    ("probe-negative", "probes = [-3.0]",
     [f"run.probes[0] = -3.0 m must lie inside the string {LENGTH}"]),
    ("probes-repeated", "probes = [3.0, 10.0, 3]",
     ["run.probes[2] = 3.0 m repeats run.probes[0]: probe distances must be distinct"]),
    ("probe-rate-zero", "probe_rate = 0", ["run.probe_rate = 0.0 Hz must be positive"]),
    ("snapshot-rate-negative", "snapshot_rate = -20",
     ["run.snapshot_rate = -20.0 Hz must be positive"]),
    ("snapshot-rate-string", 'snapshot_rate = "20 Hz"',
     ["run.snapshot_rate = '20 Hz' must be a number"]),
    ("checkpoint-every-zero", "checkpoint_every = 0",
     ["run.checkpoint_every = 0.0 s must be positive"]),
]


@pytest.mark.parametrize("lines, expected", [c[1:] for c in BAD_RUNS], ids=[c[0] for c in BAD_RUNS])
def test_bad_run_is_rejected_with_its_message(lines, expected):
    """Each Run rule rejects its bad value, naming run.<field>, the value with its
    unit and the rule."""
    message = problem_text(SECTIONS_TOML + "\n[run]\n" + lines + "\n")
    for text in expected:
        assert text in message, f"{text!r} not in:\n{message}"


def test_probe_rule_when_the_string_is_invalid():
    """With an unusable string length, probes are still checked for sign."""
    text = SECTIONS_TOML.replace("length = 220", "length = -220") + "\n[run]\nprobes = [-1.0]\n"
    message = problem_text(text)
    assert "sections[2].length = -220.0 m must be positive" in message
    assert "run.probes[0] = -1.0 m must be positive" in message


# --------------------------------------------------------------------------
# Errors of the file


def test_unknown_key_suggests_the_nearest_name():
    """A misspelt key is an error that names its path and value and suggests the
    valid key; a key in the wrong table points to its table."""
    assert problems(SECTIONS_TOML + "[operating]\nwob = 70\n") == [
        "operating.wob = 70: unknown key; did you mean 'wob_kN'?"
    ]
    text = SECTIONS_TOML.replace("element_length = 1\n", "element_lenght = 1\n")
    assert problems(text) == [
        "sections[2].element_lenght = 1: unknown key; did you mean 'element_length'?"
    ]
    assert problems("rpm = 100\n" + SECTIONS_TOML) == [
        "rpm = 100: unknown key; did you mean 'operating.rpm'?"
    ]
    assert problems(SECTIONS_TOML + "[operating]\nhole_diameter = 0.25\n") == [
        "operating.hole_diameter = 0.25: unknown key; did you mean 'hole.diameter'?"
    ]


def test_unknown_table_suggests_the_nearest_name():
    """A misspelt table or array of tables is an error with the valid name suggested."""
    assert problems(SECTIONS_TOML + "[operatin]\nrpm = 60\n") == [
        "[operatin]: unknown table; did you mean 'operating'?"
    ]
    assert problems(SECTIONS_TOML + "[[stabilizer]]\ndistance_from_bit = 15\n") == [
        "[[stabilizer]]: unknown table; did you mean 'stabilizers'?"
    ]


def test_wrong_types_are_errors():
    """A string where a number is expected, a number for a switch, a fraction for
    an integer, a value for a table and one table for an array of tables are
    each reported with their path."""
    text = SECTIONS_TOML.replace('length = 220', 'length = "220"') + (
        '[operating]\nrpm = "100"\n[physics]\ngravity = 1\n[numerics]\nmax_steps = 1.5\n'
        "material = 3\n"  # a key of [numerics]: unknown there
    )
    message = problem_text(text)
    assert "sections[2].length = '220' must be a number" in message
    assert "operating.rpm = '100' must be a number" in message
    assert "physics.gravity = 1 must be true or false" in message
    assert "numerics.max_steps = 1.5 must be a non-negative integer" in message
    assert "numerics.material = 3: unknown key" in message
    assert problems("material = 3\n" + SECTIONS_TOML) == [
        "material = 3 must be a table, written [material]"
    ]
    assert problems('[sections]\nname = "pipe"\n') == [
        "[sections] must be an array of tables, written [[sections]] (one per section)"
    ]


def test_missing_required_keys_and_sections():
    """A section without its od, and a file without sections, are errors naming
    what is missing (and nothing more about the same key)."""
    text = SECTIONS_TOML.replace("od = 0.1778\n", "")
    assert problems(text) == ["sections[2].od: required key missing: [m] outer diameter"]
    assert problems("[operating]\nrpm = 60\n") == [
        "sections: none given; the string needs at least one [[sections]] table"
    ]


def test_toml_syntax_error_gives_file_line_and_column(tmp_path):
    """A TOML syntax error names the file, the line and the column."""
    path = tmp_path / "broken.toml"
    path.write_text(SECTIONS_TOML + "[operating]\nrpm = = 60\n", encoding="utf-8")
    line = SECTIONS_TOML.count("\n") + 2
    with pytest.raises(CaseFileError) as info:
        load_case(path)
    (message,) = info.value.problems
    assert message.startswith(f"{path}:{line}:7: TOML syntax error: ")
    with pytest.raises(CaseFileError, match=r"<string>:2:19: TOML syntax error: Unterminated string"):
        loads_case('[hole]\ndiameter = "0.2413')


def test_problems_are_collected_in_one_error():
    """An unknown key and two broken rules are all reported in one error, one a line."""
    text = SECTIONS_TOML.replace("id = 0.0714", "id = 0.19") + (
        "[operating]\nwob = 70\n[run]\nduration = 3\n"
    )
    assert problems(text) == [
        "operating.wob = 70: unknown key; did you mean 'wob_kN'?",
        ("run.duration = 3.0 s must be longer than numerics.t_ramp = 5.0 s (a run shorter "
         "than its start-up ramp never reaches the operating point)"),
        "sections[2].id = 0.19 m must be smaller than od = 0.1778 m",
    ]


def test_case_messages_use_the_paths_of_the_file():
    """Case rules on hole_diameter, rpm, wob_kN and bit_torque are reported as
    hole.diameter and operating.*, as the user wrote them."""
    text = SECTIONS_TOML + "[hole]\ndiameter = 0.15\n[operating]\nrpm = -1\nwob_kN = -2\nbit_torque = -3\n"
    message = problem_text(text)
    assert "sections[2].od = 0.1778 m must not exceed hole.diameter = 0.15 m" in message
    assert "operating.rpm = -1.0 rpm must not be negative" in message
    assert "operating.wob_kN = -2.0 kN must not be negative" in message
    assert "operating.bit_torque = -3.0 N·m must not be negative" in message
    assert "hole_diameter" not in message
    assert problems(SECTIONS_TOML + "[hole]\ndiameter = 0\n")[0] == (
        "hole.diameter = 0.0 m must be positive")


def test_case_file_error_is_a_value_error():
    """CaseFileError is a ValueError, so callers catching ValueError catch it."""
    assert issubclass(CaseFileError, ValueError)


# --------------------------------------------------------------------------
# Warnings


def test_buckling_warning_at_70_kN_and_not_at_30_kN():
    """The paper string at 70 kN warns that the WOB exceeds the collar's Lubinski
    critical buckling load (about 51 kN); at 30 kN there is nothing to say."""
    (warning,) = presets.paper_bha(wob_kN=70.0).warnings()
    assert warning.startswith(
        "operating.wob_kN = 70 kN exceeds the critical buckling load of sections[2] 'drill collar' (")
    assert "kN, Lubinski 1950): expect buckling–whirl competition" in warning
    critical = float(re.search(r"\((\d+\.\d) kN", warning)[1])
    assert 50.0 < critical < 52.0
    assert presets.paper_bha(wob_kN=30.0).warnings() == []


def test_buckling_warning_needs_gravity():
    """Without gravity there is no buoyed weight, so the Lubinski rule does not apply."""
    case = presets.paper_bha(wob_kN=70.0, physics=Physics(gravity=False))
    assert case.warnings() == []


def test_buckling_warning_uses_the_deepest_long_section():
    """Below a short (< 10 m) section the rule looks at the next one up: on a
    string of pipe over a 5 m sub over the bit it is the pipe."""
    sections = (Section("pipe", 500.0, 0.127, 0.109, 0.003),
                Section("sub", 5.0, 0.1778, 0.0714, 0.013, 1.0),
                presets.BIT)
    (warning,) = Case(sections=sections, wob_kN=10.0).warnings()
    assert "sections[0] 'pipe'" in warning
