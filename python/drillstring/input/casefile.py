"""Case files: a :class:`~drillstring.case.Case` written as TOML.

A case file has these tables (docs/case-files.md lists every key with its
unit, default and meaning)::

    [hole]            diameter
    [[sections]]      name, length, od, id, eccentricity_ratio, element_length
    [[stabilizers]]   distance_from_bit, length, od
    [well]            survey = [[MD, inclination, azimuth], ...] (m, deg, deg),
                      or survey_file = "survey.csv" (read on loading)
    [operating]       rpm, wob_kN, bit_torque
    [bit]  [top_drive]  [material]  [fluid]  [contact]  [numerics]  [physics]  [run]
                      the fields of the parameter groups of the same name

The keys of ``[hole]``, ``[operating]`` and the parameter tables are the
core's schema (``drillstring.case.SCHEMA``): units, defaults, bounds and
meanings come from there.
    [[disturbances]]  kind = "kick" or "push", then the fields of Kick or Push

Units are those of the Case: SI (m, s, N, Pa, kg), except ``operating.rpm``
(rev/min) and ``operating.wob_kN`` (kN). Every table and key may be left out
and then takes the Case default, except ``[[sections]]``: at least one, each
with name, length, od, id and eccentricity_ratio.

Reading collects every problem — TOML syntax, unknown tables or keys (with the
nearest valid name suggested), missing keys, wrong types and the Case's own
validation rules — and raises one :class:`CaseFileError` naming each problem's
path in the file (``sections[2].id``, ``operating.rpm``), its value and the
rule broken.

Writing gives every key, each with a comment stating its unit and meaning, and
floats in a form that reads back to the identical value, so that
``loads_case(dumps_case(case)) == case`` holds exactly.
"""

from __future__ import annotations

import difflib
import os
import re
import tomllib
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from .case import (
    RENAMED,
    SCHEMA,
    SOLVER_SETTINGS,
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
    _fmt,
)
from .well import Well

__all__ = ["CaseFileError", "loads_case", "load_case", "dumps_case", "save_case", "case_from_tables",
           "with_settings"]


class CaseFileError(ValueError):
    """A case file that cannot be read, with every problem found.

    Attributes:
        source: the file name (or ``"<string>"``).
        problems: one message per problem, each naming the path in the file,
            the value and the rule.
    """

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source = source
        self.problems = list(problems)
        super().__init__(f"invalid case file {source}:\n" + "\n".join(self.problems))


# --------------------------------------------------------------------------
# Layout: TOML table → (dataclass, {TOML key: dataclass field})


def _same_names(cls: type) -> dict[str, str]:
    return {f.name: f.name for f in fields(cls)}


_TABLES: dict[str, tuple[type, dict[str, str]]] = {
    "hole": (Case, {"diameter": "hole_diameter"}),
    "sections": (Section, _same_names(Section)),
    "stabilizers": (Stabilizer, _same_names(Stabilizer)),
    "well": (Well, _same_names(Well)),
    "operating": (Case, {"rpm": "rpm", "wob_kN": "wob_kN", "bit_torque": "bit_torque"}),
    "bit": (Bit, _same_names(Bit)),
    "top_drive": (TopDrive, _same_names(TopDrive)),
    "material": (Material, _same_names(Material)),
    "fluid": (Fluid, _same_names(Fluid)),
    "contact": (Contact, _same_names(Contact)),
    "numerics": (Numerics, _same_names(Numerics)),
    "physics": (Physics, _same_names(Physics)),
    "run": (Run, _same_names(Run)),
}
"""Tables in the order they are written."""

_ARRAYS = ("sections", "stabilizers")  # arrays of tables, [[name]]

# [[disturbances]]: an array of tables of two kinds, told apart by `kind`,
# written after the other tables.
DISTURBANCE_KINDS: dict[str, type] = {"kick": Kick, "push": Push}

# Case fields that live under another name in the file.
_CASE_TO_FILE = {
    "hole_diameter": "hole.diameter",
    "rpm": "operating.rpm",
    "wob_kN": "operating.wob_kN",
    "bit_torque": "operating.bit_torque",
}

# Meaning of every key, shown as a comment next to it (units come from the
# dataclass metadata, so that messages and comments agree): the schema's for
# its settings, and these for the items it does not hold yet.
_ITEM_HELP: dict[str, str] = {
    "sections.name": "label used in messages and plots",
    "sections.length": "length along the string",
    "sections.od": "outer diameter",
    "sections.id": "inner diameter (0 for a solid section)",
    "sections.eccentricity_ratio": "mass eccentricity e / r_o",
    "sections.element_length": "target element length of the grid here",
    "operating.schedule.time": "when the change of the operating point begins (after the start-up ramp)",
    "operating.schedule.rpm": "new top-drive speed",
    "operating.schedule.wob_kN": "new weight on bit",
    "operating.schedule.ramp": "how long the change takes (smooth like the start-up ramp; 0 = a step)",
    "stabilizers.distance_from_bit": "centre of the blades above the bit end",
    "stabilizers.length": "blade length",
    "stabilizers.od": "blade outer diameter (smaller than the hole)",
    "well.survey": "directional survey [[MD, inclination, azimuth], ...], MD increasing; [] = vertical hole",
    "well.hole": "hole diameter by interval [[top MD, bottom MD, diameter], ...]; elsewhere hole.diameter",
    "disturbances.kind": "\"kick\" (a velocity at one instant) or \"push\" (a force over a window)",
    "kick.t": "time of the kick",
    "kick.from_bit": "lower end of the kicked span, above the bit",
    "kick.to_bit": "upper end of the kicked span, above the bit",
    "kick.direction": "\"backward\" or \"forward\" whirl about the hole axis, or \"azimuth\"",
    "kick.speed": "size of the velocity, in speed_unit",
    "kick.speed_unit": "\"rolling\" (multiples of the rolling contact speed Omega*r_o) or \"m/s\"",
    "kick.azimuth": "fixed direction (azimuth kicks) or fallback radial direction, from X to Y",
    "kick.replace": "replace the lateral velocity instead of adding to it",
    "push.t": "start of the push",
    "push.force": "lateral force per length",
    "push.duration": "length of the window (inf: to the end of the run)",
    "push.from_bit": "lower end of the pushed span, above the bit",
    "push.to_bit": "upper end of the pushed span, above the bit",
    "push.direction": "\"azimuth\" (fixed), or revolving \"backward\" or \"forward\" at rate",
    "push.azimuth": "direction of the force at the start, from X to Y",
    "push.rate": "revolution rate of a revolving push (0 when fixed)",
}
HELP: dict[str, str] = {**{path: row["doc"] for path, row in SCHEMA.items() if path not in SOLVER_SETTINGS},
                        **_ITEM_HELP}

_PREAMBLE = """\
drillstring case file (TOML).
Units are SI except operating.rpm (rev/min) and operating.wob_kN (kN); each
key's unit is in brackets, [-] for dimensionless. Any table or key may be left
out and then takes its default, except [[sections]] (at least one, top to
bottom, each with name, length, od, id and eccentricity_ratio).
See docs/case-files.md."""


def _field(cls: type, name: str) -> Any:
    return next(f for f in fields(cls) if f.name == name)


def _kind(cls: type, name: str) -> str:
    """"number", "integer", "bool", "list" (of numbers) or "text" (a number
    that may be inf, the schema's "extent", is written as a number)."""
    kind = _field(cls, name).metadata.get("kind", "text")
    return "number" if kind == "extent" else kind


def _unit(cls: type, name: str) -> str:
    """The unit as shown in comments: [m], [-], [true/false], [text]."""
    kind = _kind(cls, name)
    if kind == "bool":
        return "[true/false]"
    if kind in ("text", "names"):
        return "[text]"
    unit = _field(cls, name).metadata["unit"]
    return f"[{'-' if unit in ('', 'int') else unit}]"


def _required(cls: type, name: str) -> bool:
    f = _field(cls, name)
    return f.default is MISSING and f.default_factory is MISSING


# --------------------------------------------------------------------------
# Reading


def load_case(path: str | os.PathLike[str]) -> Case:
    """Read a case file (UTF-8 TOML).

    Args:
        path: file name.

    Returns:
        The validated Case (units as in the file: SI, rpm and kN).

    Raises:
        CaseFileError: listing every problem, one a line.
        OSError: if the file cannot be read.
    """
    source = os.fspath(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        message = f"{source}: not UTF-8 text ({error.reason} at byte {error.start})"
        raise CaseFileError(source, [message]) from None
    return loads_case(text, source=source, base=Path(path).parent)


def loads_case(text: str, source: str = "<string>", base: str | os.PathLike[str] | None = None) -> Case:
    """Build a Case from the text of a case file.

    Args:
        text: TOML text (units SI, rpm and kN; see the module docstring).
        source: file name used in messages.
        base: directory that a relative ``well.survey_file`` is read from
            (default: the working directory).

    Returns:
        The validated Case.

    Raises:
        CaseFileError: listing every problem, one a line, each naming the
            path in the file, the value and the rule.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise CaseFileError(source, [_syntax_message(error, text, source)]) from None
    return case_from_tables(data, source, base)


def case_from_tables(data: dict[str, Any], source: str = "<tables>",
                     base: str | os.PathLike[str] | None = None) -> Case:
    """Build a Case from parsed case-file tables (what ``tomllib`` gives for a
    case file), with the same collected, path-naming errors as a file;
    ``base`` as for :func:`loads_case`.

    Raises:
        CaseFileError: listing every problem, one a line.
    """
    problems: list[tuple[str, str]] = []  # (path in the file, message)
    data = _survey_from_file(data, base, problems)
    arguments = _case_arguments(data, problems)
    case = None
    try:
        case = Case(**arguments)
    except ValueError as error:
        reported = [path for path, _ in problems]
        for line in str(error).splitlines()[1:]:
            path, message = _file_message(line)
            if not any(_within(path, other) for other in reported):
                problems.append((path, message))
    if problems or case is None:
        raise CaseFileError(source, [message for _, message in problems])
    return case


def _survey_from_file(data: dict[str, Any], base: str | os.PathLike[str] | None,
                      problems: list[tuple[str, str]]) -> dict[str, Any]:
    """``[well] survey_file = "x.csv"`` read into ``survey`` (relative to ``base``)."""
    well = data.get("well")
    if not (isinstance(well, dict) and "survey_file" in well):
        return data
    well = dict(well)
    name = well.pop("survey_file")
    data = {**data, "well": well}
    if not isinstance(name, str):
        problems.append(("well.survey_file", f"well.survey_file = {_fmt(name)} must be a file name (text)"))
    elif "survey" in well:
        problems.append(("well.survey_file", "well: give survey or survey_file, not both"))
    else:
        path = Path(name)
        if not path.is_absolute() and base is not None:
            path = Path(base) / path
        try:
            well["survey"] = Well.from_csv(path).survey
        except ValueError as error:
            problems.append(("well.survey_file", f"well.survey_file = {name!r}: {error}"))
    return data


def _syntax_message(error: Exception, text: str, source: str) -> str:
    """``file:line:column: TOML syntax error: ...`` from a TOMLDecodeError
    (whose message ends in "(at line L, column C)" or "(at end of document)")."""
    message = str(error)
    where = re.search(r"\s*\(at line (\d+), column (\d+)\)$", message)
    if where:
        line, column = int(where[1]), int(where[2])
    else:
        where = re.search(r"\s*\(at end of document\)$", message)
        lines = text.split("\n")
        line, column = len(lines), len(lines[-1]) + 1
    if where:
        message = message[: where.start()]
    return f"{source}:{line}:{column}: TOML syntax error: {message}"


def _case_arguments(data: dict[str, Any], problems: list[tuple[str, str]]) -> dict[str, Any]:
    """Keyword arguments of Case from the parsed file; problems are appended."""
    arguments: dict[str, Any] = {"sections": ()}
    for name, value in data.items():
        if name not in _TABLES and name != "disturbances":
            problems.append((name, _unknown(name, value, [*_TABLES, "disturbances"])))
    if "disturbances" in data:
        arguments["disturbances"] = _read_disturbances(data["disturbances"], problems)

    for name, (cls, keys) in _TABLES.items():
        if name not in data:
            continue
        value = data[name]
        if name in _ARRAYS:
            if not isinstance(value, list):
                message = f"[{name}] must be an array of tables, written [[{name}]] (one per {name[:-1]})"
                problems.append((name, message))
                continue
            items = []
            for i, item in enumerate(value):
                path = f"{name}[{i}]"
                if isinstance(item, dict):
                    items.append(cls(**_read_table(item, path, cls, keys, problems)))
                else:  # passed on as is; the Case reports it at the right index
                    problems.append((path, f"{path} = {_fmt(item)} must be a table"))
                    items.append(item)
            arguments[name] = tuple(items)
        elif not isinstance(value, dict):
            problems.append((name, f"{name} = {_fmt(value)} must be a table, written [{name}]"))
        elif cls is Case:  # [hole] and [operating] hold Case fields
            if name == "operating" and "schedule" in value:
                value = dict(value)
                arguments["schedule"] = _read_schedule(value.pop("schedule"), problems)
            arguments.update(_read_table(value, name, cls, keys, problems))
        else:
            arguments[name] = cls(**_read_table(value, name, cls, keys, problems))

    if not arguments["sections"] and not any(p == "sections" for p, _ in problems):
        message = "sections: none given; the string needs at least one [[sections]] table"
        problems.append(("sections", message))
    return arguments


def _read_schedule(value: Any, problems: list[tuple[str, str]]) -> tuple[Any, ...]:
    """The SetPoint items of ``[[operating.schedule]]``; problems are appended."""
    if not isinstance(value, list):
        problems.append(("operating.schedule", "operating.schedule must be an array of tables, written "
                                               "[[operating.schedule]] (one per set point)"))
        return ()
    items = []
    for i, item in enumerate(value):
        path = f"operating.schedule[{i}]"
        if not isinstance(item, dict):
            problems.append((path, f"{path} = {_fmt(item)} must be a table"))
            continue
        items.append(SetPoint(**_read_table(item, path, SetPoint, _same_names(SetPoint), problems,
                                            help_table="operating.schedule")))
    return tuple(items)


def _read_disturbances(value: Any, problems: list[tuple[str, str]]) -> tuple[Any, ...]:
    """The Kick and Push items of ``[[disturbances]]``; problems are appended."""
    if not isinstance(value, list):
        problems.append(("disturbances", "[disturbances] must be an array of tables, written "
                                         "[[disturbances]] (one per kick or push)"))
        return ()
    items = []
    for i, item in enumerate(value):
        path = f"disturbances[{i}]"
        if not isinstance(item, dict):
            problems.append((path, f"{path} = {_fmt(item)} must be a table"))
            continue
        kind = item.get("kind")
        if kind not in DISTURBANCE_KINDS:
            message = (f"{path}.kind: required key missing" if kind is None else f"{path}.kind = {_fmt(kind)}")
            problems.append((f"{path}.kind", f"{message}: must be \"kick\" or \"push\""))
            continue
        cls = DISTURBANCE_KINDS[kind]
        rest = {k: v for k, v in item.items() if k != "kind"}
        items.append(cls(**_read_table(rest, path, cls, _same_names(cls), problems, help_table=kind)))
    return tuple(items)


def _read_table(
    table: dict[str, Any], path: str, cls: type, keys: dict[str, str],
    problems: list[tuple[str, str]], help_table: str | None = None,
) -> dict[str, Any]:
    """Field values of one TOML table as {field name: value}.

    Unknown keys are reported and dropped; missing required keys are
    reported and set to None (the Case's own message about them is then
    suppressed). Integers for float fields become floats, arrays tuples.
    """
    values: dict[str, Any] = {}
    for key, value in table.items():
        where = f"{path}.{key}"
        if where in RENAMED:
            problems.append((where, f"{where} = {_fmt(value)}: this key is now {RENAMED[where]}"))
            continue
        if key not in keys:
            problems.append((where, _unknown(where, value, list(keys))))
            continue
        name = keys[key]
        try:
            values[name] = _from_toml(value, _kind(cls, name))
        except OverflowError:
            problems.append((where, f"{where} = {value} is too large for a number"))
            values[name] = None
    for key, name in keys.items():
        if key not in table and _required(cls, name):
            where = f"{path}.{key}"
            help_key = f"{help_table}.{key}" if help_table else _help_key(path, key)
            meaning = f"{_unit(cls, name)} {HELP[help_key]}"
            problems.append((where, f"{where}: required key missing: {meaning}"))
            values[name] = None
    return values


def _from_toml(value: Any, kind: str) -> Any:
    """A TOML value as the Case stores it: floats for number fields, tuples for arrays."""
    def number(v: Any) -> Any:
        return float(v) if isinstance(v, int) and not isinstance(v, bool) else v

    if kind == "number":
        return number(value)
    if kind in ("list", "names") and isinstance(value, list):
        return tuple(number(v) for v in value)
    if kind == "stations" and isinstance(value, list):
        return tuple(tuple(number(x) for x in row) if isinstance(row, list) else row for row in value)
    return value


def _help_key(path: str, key: str) -> str:
    """``sections[2]``, ``od`` → ``sections.od`` (the HELP key)."""
    return f"{path.split('[')[0]}.{key}"


def _unknown(path: str, value: Any, valid: list[str]) -> str:
    """Message for an unknown table or key, suggesting the nearest valid name."""
    name = path.rsplit(".", 1)[-1]
    if isinstance(value, dict):
        what, shown = "unknown table", f"[{path}]"
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        what, shown = "unknown table", f"[[{path}]]"
    else:
        what, shown = "unknown key", f"{path} = {_fmt(value)}"
    close = difflib.get_close_matches(name, valid, n=1)
    if close:
        return f"{shown}: {what}; did you mean '{close[0]}'?"
    elsewhere = _elsewhere()
    close = difflib.get_close_matches(name, list(elsewhere), n=1)
    if close:
        return f"{shown}: {what}; did you mean {elsewhere[close[0]]}?"
    return f"{shown}: {what}; valid here: {', '.join(valid)}"


def _elsewhere() -> dict[str, str]:
    """Every key of every table (and the Case's own field names) → where it goes."""
    places: dict[str, str] = {}
    for table, (_, keys) in _TABLES.items():
        for key in keys:
            if table in _ARRAYS:
                places.setdefault(key, f"'{key}' in [[{table}]]")
            else:
                places.setdefault(key, f"'{table}.{key}'")
    for kind, cls in DISTURBANCE_KINDS.items():
        for key in _same_names(cls):
            places.setdefault(key, f"'{key}' in a [[disturbances]] {kind}")
    for name, path in _CASE_TO_FILE.items():
        places[name] = f"'{path}'"
    return places


def _file_message(line: str) -> tuple[str, str]:
    """A Case validation message (which names keys as the file does) and its path."""
    return line.partition(" = ")[0].partition(":")[0], line


def _within(path: str, other: str) -> bool:
    """Whether ``path`` is ``other`` or lies inside it (``sections[1].od`` in ``sections``)."""
    return path == other or path.startswith((other + ".", other + "["))


# --------------------------------------------------------------------------
# Writing


def save_case(case: Case, path: str | os.PathLike[str], header: str = "") -> None:
    """Write ``case`` to ``path`` as a commented case file (UTF-8).

    Args:
        case: the case (units SI, rpm and kN).
        path: file name.
        header: optional text put first as comment lines.
    """
    Path(path).write_text(dumps_case(case, header=header), encoding="utf-8")


def dumps_case(case: Case, header: str = "") -> str:
    """The case file text of ``case``: every key, each with its unit and meaning.

    Floats are written so that they read back to the same value, so
    ``loads_case(dumps_case(case)) == case``.

    Args:
        case: the case (units SI, rpm and kN).
        header: optional text put first as comment lines.

    Returns:
        TOML text.
    """
    out: list[str] = []
    if header:
        out += _comment(header) + [""]
    out += _comment(_PREAMBLE)
    for name, (cls, keys) in _TABLES.items():
        if name in _ARRAYS:
            items = getattr(case, name)
            for item in items:
                out += ["", f"[[{name}]]"] + _key_lines(name, item, cls, keys)
            if not items:
                width = max(len(key) for key in keys) + len(" = ...")
                out += ["", f"# No {name}. Each would be a table like this:", f"# [[{name}]]"]
                out += [f"# {key + ' = ...':<{width}}  {_unit(cls, key)} {HELP[f'{name}.{key}']}"
                        for key in keys]
        else:
            obj = case if cls is Case else getattr(case, name)
            out += ["", f"[{name}]"] + _key_lines(name, obj, cls, keys)
            if name == "operating":
                for point in case.schedule:
                    out += ["", "[[operating.schedule]]"] + _key_lines("operating.schedule", point, SetPoint,
                                                                         _same_names(SetPoint))
    for item in case.disturbances:
        lines = _key_lines(item.kind, item, type(item), _same_names(type(item)))
        kind_line = f'kind = "{item.kind}"'
        width = lines[0].index("  # ")
        out += ["", "[[disturbances]]", f"{kind_line:<{width}}  # [text] {HELP['disturbances.kind']}"] + lines
    return "\n".join(out) + "\n"


def _comment(text: str) -> list[str]:
    return [f"# {line}".rstrip() for line in text.splitlines()]


def _key_lines(table: str, obj: Any, cls: type, keys: dict[str, str]) -> list[str]:
    """``key = value  # [unit] meaning`` for every key, comments aligned."""
    assignments = [
        f"{key} = {_toml_value(getattr(obj, name), _kind(cls, name))}" for key, name in keys.items()
    ]
    width = max(len(a) for a in assignments)
    if table in DISTURBANCE_KINDS:
        width = max(width, len('kind = "kick"'))
    return [
        f"{a:<{width}}  # {_unit(cls, name)} {HELP[f'{table}.{key}']}"
        for a, (key, name) in zip(assignments, keys.items())
    ]


def _toml_value(value: Any, kind: str) -> str:
    """One value in TOML syntax."""
    if kind == "bool":
        return "true" if value else "false"
    if kind == "integer":
        return str(int(value))
    if kind == "number":
        return _toml_float(float(value))
    if kind == "list":
        return "[" + ", ".join(_toml_float(float(v)) for v in value) + "]"
    if kind == "names":
        return "[" + ", ".join(_toml_string(str(v)) for v in value) + "]"
    if kind == "stations":
        return "[" + ", ".join("[" + ", ".join(_toml_float(float(x)) for x in row) + "]" for row in value) + "]"
    return _toml_string(str(value))


def _toml_float(x: float) -> str:
    """The shortest text that reads back as exactly ``x``, in exponent form for
    large values (2.1e11 rather than 210000000000.0)."""
    text = repr(x)  # shortest round-trip digits
    if "e" not in text and abs(x) >= 1e6:
        text = next(t for t in (f"{x:.{p}e}" for p in range(17)) if float(t) == x)
    # 1e+08 → 1e8, 1e-05 → 1e-5 (TOML accepts both; the short form reads better)
    return re.sub(r"e(-?)\+?0*(\d)", r"e\1\2", text)


def _toml_string(text: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    escaped = []
    for ch in text:
        if ch in '"\\':
            escaped.append("\\" + ch)
        elif ch < " " or ch == "\x7f":
            escaped.append(f"\\u{ord(ch):04x}")
        else:
            escaped.append(ch)
    return '"' + "".join(escaped) + '"'


# --------------------------------------------------------------------------
# Settings from the command line


def _parse_setting(setting: str) -> tuple[list[str | int], str, Any]:
    """``operating.rpm=60`` → (["operating", "rpm"], "operating.rpm", 60.0)."""
    key, sep, text = setting.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ValueError(f"--set {setting!r} must be KEY=VALUE with a case-file path, e.g. operating.rpm=60")
    path: list[str | int] = []
    for token in key.split("."):
        m = re.fullmatch(r"([A-Za-z_]\w*)((?:\[\d+\])*)", token)
        if not m:
            raise ValueError(f"--set {setting!r}: '{key}' is not a case-file path (e.g. contact.mu_d, "
                             "sections[2].length)")
        path.append(m.group(1))
        path += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()  # a bare word: a string (e.g. numerics.integrator=dopri5)
    return path, key, value


def with_settings(case: Case, settings: list[str], source: str = "--set") -> Case:
    """The case with each ``KEY=VALUE`` setting applied, keys as in a case
    file (``operating.rpm=60``, ``contact.mu_d=0.3``, ``sections[2].length=200``,
    ``numerics.integrator=dopri5``), values in TOML syntax (a bare word is a
    string). Validated like a file.

    Raises:
        ValueError: naming a malformed setting; CaseFileError (a ValueError)
            naming every unknown key and bad value, as for a file.
    """
    data = tomllib.loads(dumps_case(case))
    for setting in settings:
        path, key, value = _parse_setting(setting)
        node: Any = data
        for k, part in enumerate(path[:-1]):
            nxt = path[k + 1]
            if isinstance(part, int):
                if not isinstance(node, list) or not 0 <= part < len(node):
                    raise ValueError(f"--set {setting!r}: index [{part}] is out of range")
                node = node[part]
            else:
                if not isinstance(node, dict):
                    raise ValueError(f"--set {setting!r}: '{key}' is not a case-file path")
                node = node.setdefault(part, [] if isinstance(nxt, int) else {})
        last = path[-1]
        if isinstance(last, int) or not isinstance(node, dict):
            raise ValueError(f"--set {setting!r}: '{key}' must name a key, not a table")
        node[last] = value
    return case_from_tables(data, source)
