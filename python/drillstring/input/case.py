"""Description of one simulation: the string, the hole, the operating point and
every model and solver parameter.

A :class:`Case` is an immutable tree of frozen dataclasses. Change it with
:func:`dataclasses.replace`, which builds a new case and validates it again::

    from dataclasses import replace
    faster = replace(case, rpm=120.0)
    stiffer = replace(case, contact=replace(case.contact, kp=2e8))

Units are SI (m, s, N, Pa, kg) everywhere except the two operating-point
fields that users set by hand, named for their units: ``rpm`` (revolutions per
minute) and ``wob_kN`` (kilonewtons). The properties :attr:`Case.rotary_speed`
(rad/s) and :attr:`Case.wob` (N) give them in SI.

Defaults are those of Table 1 of the seed paper (Yu et al., Petroleum Science
2026); the numerical defaults are the project's own (see model.md §6 and
docs/core-interface.md).

Every scalar setting is declared once, in the core's schema
(``_core.parameters()``, exported here as :data:`SCHEMA`): its case-file key
(``contact.mu_d``), unit, default, bounds and meaning. The parameter groups
(:class:`Material`, :class:`Contact`, ...) are built from it, field for key;
the core checks the values (:func:`drillstring._core.check_parameters`), so a
bad value gets the same message, naming the case-file key, whether it came
from a file, ``--set`` or Python. Only rules that involve the string's
geometry (stabilizer placement, probes, surveys, disturbance spans) are
written here.
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import MISSING, dataclass, field, fields, make_dataclass
from typing import Any

import numpy as np

from .._core import bit_torque as core_bit_torque
from .._core import check_parameters, operating_at, parameters, records
from ..formulas import (
    bending_stiffness,
    buoyed_weight_per_length,
    critical_buckling_load,
    critical_buckling_load_inclined,
)
from .well import Trajectory, Well, survey_problems

__all__ = [
    "SCHEMA",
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
    "Case",
]


SCHEMA: dict[str, dict[str, Any]] = {p["path"]: p for p in parameters()}
"""The schema: every scalar setting of a case by its case-file key
(``contact.mu_d``), each a dict with ``unit``, ``kind``, ``default``,
``lower``/``upper`` (and whether inclusive), ``rule``, ``choices`` and
``doc`` — as the core declares them (docs/core-interface.md)."""

RECORDS: dict[str, list[dict[str, Any]]] = records()
"""The records of the case's lists by the name the core's dicts give each
(``sections``, ``stabilizers``, ``hole``, ``survey``, ``kicks``, ``pushes``,
``schedule``): per field a row like :data:`SCHEMA`'s, with ``path``
``list[].key``, ``required`` and ``default`` — as the core declares them."""

MAX_ROTARY_RPM = 400.0
"""Top of the range of rotary drilling, rpm: a faster case gets a warning."""

SOLVER_SETTINGS = ("numerics.settle",)
"""Keys of the schema that belong to a Solver, not to a case (``Solver(settle=...)``)."""

RENAMED: dict[str, str] = {"numerics.bit_torque_law": "bit.torque_law"}
"""Keys of earlier releases and the key that replaced each: giving the old one
(in a file, with ``--set`` or as a keyword) is an error naming the new."""


def _setting(path: str) -> Any:
    """The dataclass field of the schema's setting ``path``: its default, and
    its schema row as metadata."""
    return field(default=SCHEMA[path]["default"], metadata=SCHEMA[path])


_PYTHON_TYPES: dict[str, Any] = {
    "number": float, "integer": int, "bool": bool, "text": str,
    "list": tuple[float, ...], "names": tuple[str, ...],
}


def _tuples(self: Any) -> None:
    """Lists given for list settings are stored as tuples (frozen and hashable)."""
    for f in fields(self):
        if f.metadata.get("kind") in ("list", "names") and isinstance(getattr(self, f.name), list):
            object.__setattr__(self, f.name, tuple(getattr(self, f.name)))


def _described(row: dict[str, Any]) -> str:
    """A schema row as one ``Attributes:`` entry of a docstring."""
    unit = {"": "dimensionless", "text": "text", "bool": "true or false", "int": "integer"}.get(row["unit"], row["unit"])
    rule = f"; {row['rule']}" if row["rule"] else ""
    return f"{row['doc'].rstrip('.')} ({unit}{rule}; case file: ``{row['path']}``)."


def _refuse_renamed(cls: type, table: str) -> None:
    """``cls(old_key=...)`` for a key of :data:`RENAMED` raises a TypeError naming the new key."""
    renamed = {old.split(".", 1)[1]: new for old, new in RENAMED.items() if old.split(".")[0] == table}
    if not renamed:
        return
    init = cls.__init__

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        for old, new in renamed.items():
            if old in kwargs:
                group, key = new.split(".", 1)
                raise TypeError(f"{cls.__name__}({old}=...): {table}.{old} is now {new}, "
                                f"given as Case({group}={group.capitalize()}({key}=...))")
        init(self, *args, **kwargs)

    cls.__init__ = __init__  # type: ignore[misc]


def _group(table: str, name: str, summary: str) -> type:
    """The frozen dataclass of case-file table ``table``: one field per key of
    the schema (the Solver's own settings left out), named as the file names it."""
    rows = [r for path, r in SCHEMA.items() if path.split(".")[0] == table and path not in SOLVER_SETTINGS]
    specs = [(r["path"].split(".", 1)[1], _PYTHON_TYPES[r["kind"]], _setting(r["path"])) for r in rows]
    cls = make_dataclass(name, specs, frozen=True, namespace={"__post_init__": _tuples})
    cls.__module__ = __name__
    _refuse_renamed(cls, table)
    entries = "\n".join(f"    {key}: {_described(r)}" for (key, _, _), r in zip(specs, rows))
    cls.__doc__ = f"{summary}\n\nBuilt from the core's schema ([{table}] of a case file).\n\nAttributes:\n{entries}\n"
    return cls


def _record_class(list_name: str, table: str, name: str, summary: str, units: dict[str, str] | None = None,
                  first: tuple[tuple[str, type, Any], ...] = (),
                  namespace: dict[str, Any] | None = None) -> type:
    """The frozen dataclass of a record of list ``list_name``, one field per
    field the core declares (:data:`RECORDS`), in its order, with its default
    (none where required) and its row as metadata; ``table`` is where a
    case file writes it (``[[sections]]``); ``units`` gives the user
    unit of a field the Python layer converts (degrees for the core's rad);
    ``first`` fields only Python holds (name, type, field with its meaning
    as metadata ``doc``)."""
    units = units or {}
    rows = [dict(r, unit=units.get(r["path"].split("[].", 1)[1], r["unit"])) for r in RECORDS[list_name]]
    specs: list[tuple[str, Any, Any]] = list(first)
    for r in rows:
        key = r["path"].split("[].", 1)[1]
        default = MISSING if r["required"] else r["default"]
        specs.append((key, _RECORD_TYPES[r["kind"]], field(default=default, metadata=r)))
    cls = make_dataclass(name, specs, frozen=True, namespace=namespace or {})
    cls.__module__ = __name__
    entries = [f"    {key}: {_described(dict(spec.metadata, path=f'{table} {key}'))}" for key, _, spec in specs]
    cls.__doc__ = f"{summary}\n\nFields as the core declares them.\n\nAttributes:\n" + "\n".join(entries) + "\n"
    return cls


_RECORD_TYPES: dict[str, Any] = {**_PYTHON_TYPES, "extent": float}


def _plain(value: Any) -> Any:
    """A field value as the core takes it: bool, int, float, str or a tuple of
    them (anything else is passed on for the core to refuse by name)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (tuple, list)):
        return tuple(_plain(v) for v in value)
    return value


# --------------------------------------------------------------------------
# String geometry


Section = _record_class(
    "sections", "[[sections]]", "Section", "One uniform part of the string (drill pipe, collar, bit, ...).",
    first=(("name", str, field(metadata={"kind": "text", "unit": "text", "doc": "Label used in messages and plots.",
                                         "rule": ""})),))

Stabilizer = _record_class(
    "stabilizers", "[[stabilizers]]", "Stabilizer", "A stabilizer: blades of a larger OD over part of a section.\n\n"
    "Only the contact radius changes where a stabilizer sits; stiffness and mass stay those of the section it "
    "sits on (model.md §2).")


# --------------------------------------------------------------------------
# Parameter groups (Table 1 defaults)


Bit = _group("bit", "Bit", "The bit–rock interaction: the bit's reactive torque law (model.md §4).")
TopDrive = _group("top_drive", "TopDrive", "The top drive: a speed source or an inertia under a PI speed "
                  "controller, stiff or soft torque (model.md §4).")
Material = _group("material", "Material", "Steel of the string (Table 1).")
Fluid = _group("fluid", "Fluid", "Drilling fluid, a Bingham plastic (buoyancy and fluid torque).")
Contact = _group("contact", "Contact", "Wall contact and friction (model.md §3).")
Numerics = _group("numerics", "Numerics", "Grid refinement, time integration and the model's regularisations.")
Physics = _group("physics", "Physics", "Switches of the physical effects, for verification and teaching.")
Run = _group("run", "Run", "How long to run a case and what to record (read by simulate and the "
             "command line; the core does not see it).")

SNAPSHOT_FIELDS: tuple[str, ...] = tuple(SCHEMA["run.snapshot_fields"]["choices"])
"""Whole-string snapshot fields a result file can store (drillstring.results)."""


# --------------------------------------------------------------------------
# Disturbances (docs/whirl.md)



Kick = _record_class(
    "kicks", '[[disturbances]] kind = "kick",', "Kick", """At time ``t``, give the nodes of a span an inertial lateral velocity.

    Backward whirl is counter-clockwise seen from above, against the string's
    clockwise spin; forward whirl is clockwise. Only velocities change, so the
    state stays consistent (positions, attitudes and strains are untouched);
    the run lands an accepted step on ``t``, applies the kick and restarts its
    stepper there. The driven surface node and the bit (held on the axis) are
    never kicked, nor are nodes without clearance. In a deviated well,
    directions and azimuths are in the hole's transported frame (e1, e2; X and
    Y in a vertical hole) and "seen from above" is seen from up-hole. Azimuths
    are in degrees from X towards Y (the core's records take rad).""",
    units={"azimuth": "deg"}, namespace={"kind": "kick"})

Push = _record_class(
    "pushes", '[[disturbances]] kind = "push",', "Push", """A lateral force per length on a span during [t, t + duration), fixed
    in azimuth or revolving, added to the loads like the buoyed weight.
    Azimuths are in degrees from X towards Y (the core's records take rad).""",
    units={"azimuth": "deg"}, namespace={"kind": "push"})

SetPoint = _record_class(
    "schedule", "[[operating.schedule]]", "SetPoint", """A change of the operating point during a run: from ``time`` on, the
    top-drive speed and the weight on bit move to ``rpm`` and ``wob_kN``
    along the start-up ramp's smooth curve, taking ``ramp`` seconds (0: a
    step). A case's ``schedule`` is a list of them; before the first the
    case's own ``rpm`` and ``wob_kN`` hold (docs/model.md §4).""")


def _schedule_to_core(items: tuple[SetPoint, ...]) -> list[dict[str, float]]:
    """The ``schedule`` list of docs/core-interface.md (s, rpm, kN)."""
    return [_record(p) for p in items]


def _validate_disturbance(item: Any, k: int, length: float | None, problems: list[str]) -> None:
    """Rules of one Kick or Push, ``disturbances[k]``; ``length`` (m) None when invalid."""
    if not isinstance(item, (Kick, Push)):
        problems.append(f"disturbances[{k}] = {item!r} must be a Kick or a Push")
        return
    f = _Fields(item, f"disturbances[{k}].", problems)
    f.bounds()
    lower, upper = f.get("from_bit"), f.get("to_bit")
    if lower is not None and upper is not None and lower >= 0:
        if not upper > lower:
            f.fail("to_bit", f"must exceed from_bit = {_fmt(lower, 'm')}")
        elif length is not None and not lower < length:
            f.fail("from_bit", f"must lie inside the string of {_fmt(length, 'm')}")
        elif length is not None and upper > length:
            f.fail("to_bit", f"must not exceed the string's length {_fmt(length, 'm')}: the span must lie "
                             f"in the string (the default to_bit is 60 m)")

    if isinstance(item, Push):
        rate = f.get("rate")
        if rate is not None and rate >= 0:
            if item.direction in ("backward", "forward") and not rate > 0:
                f.fail("rate", f"must be positive for a {item.direction} revolving push (Hz)")
            elif item.direction == "azimuth" and rate != 0:
                f.fail("rate", "must be 0 for a push fixed in azimuth (use direction "
                               "\"backward\" or \"forward\" to revolve)")


def _record(item: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """A dataclass instance as the core's record of it: its fields under
    their own names (the case file's keys), numbers as floats; azimuths in
    rad (the file's degrees)."""
    out: dict[str, Any] = {}
    for f in fields(item):
        if f.name in skip:
            continue
        value = getattr(item, f.name)
        if f.name == "azimuth":
            value = math.radians(value)
        out[f.name] = float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else value
    return out


def _disturbances_to_core(items: tuple[Kick | Push, ...]) -> dict[str, list[dict[str, Any]]]:
    """The ``kicks`` and ``pushes`` lists of docs/core-interface.md: each a
    case file's ``[[disturbances]]`` table under its keys (SI; rad)."""
    return {"kicks": [_record(d) for d in items if isinstance(d, Kick)],
            "pushes": [_record(d) for d in items if isinstance(d, Push)]}


# --------------------------------------------------------------------------
# The case


@dataclass(frozen=True)
class Case:
    """A complete simulation case, validated on construction.

    Attributes:
        sections: the string from the surface down to the bit.
        stabilizers: stabilizers on the string (any order).
        hole_diameter: diameter of the vertical hole, m.
        rpm: top-drive speed after the start-up ramp, rev/min (≥ 0; the
            string turns clockwise seen from above).
        wob_kN: weight on bit, kN (compressive, ≥ 0).
        bit_torque: magnitude of the bit reactive torque, N·m.
        bit, material, fluid, contact, numerics, physics: parameter groups.
        run: duration and sampling of a simulation (:class:`Run`).
        disturbances: :class:`Kick` and :class:`Push` items applied during
            the run (none: the quiet start); see docs/whirl.md.
        schedule: :class:`SetPoint` changes of the rotary speed and WOB
            during the run (none: ``rpm`` and ``wob_kN`` throughout); in a
            case file ``[[operating.schedule]]`` tables.
        well: the well path (:class:`drillstring.well.Well`; no survey: the
            vertical hole). A deviated well is passed to the core, which
            measures contact from its axis (docs/model.md, "Well paths"),
            and is used by ``drillstring info`` and the soft-string
            formulas.

    In a case file and in messages these four are ``hole.diameter``,
    ``operating.rpm``, ``operating.wob_kN`` and ``operating.bit_torque``.
    Lists given for ``sections``, ``stabilizers`` and ``disturbances`` are
    stored as tuples.
    Construction raises :class:`ValueError` listing every problem found, one
    per line, each naming the field path, its value and the rule broken.
    """

    sections: tuple[Section, ...]
    stabilizers: tuple[Stabilizer, ...] = ()
    hole_diameter: float = _setting("hole.diameter")
    rpm: float = _setting("operating.rpm")
    wob_kN: float = _setting("operating.wob_kN")
    bit_torque: float = _setting("operating.bit_torque")
    bit: Bit = field(default_factory=Bit)
    top_drive: TopDrive = field(default_factory=TopDrive)
    material: Material = field(default_factory=Material)
    fluid: Fluid = field(default_factory=Fluid)
    contact: Contact = field(default_factory=Contact)
    numerics: Numerics = field(default_factory=Numerics)
    physics: Physics = field(default_factory=Physics)
    run: Run = field(default_factory=Run)
    disturbances: tuple[Kick | Push, ...] = ()
    well: Well = field(default_factory=Well)
    schedule: tuple[SetPoint, ...] = ()

    def __post_init__(self) -> None:
        for name in ("sections", "stabilizers", "disturbances", "schedule"):
            value = getattr(self, name)
            if isinstance(value, (list, tuple)):
                object.__setattr__(self, name, tuple(value))
        self.validate()

    # -- derived quantities ------------------------------------------------

    @property
    def length(self) -> float:
        """Total length of the string (sum of the sections), m."""
        return float(sum(section.length for section in self.sections))

    def section_hole_diameter(self, index: int) -> float:
        """The tightest hole diameter (m) that ``sections[index]`` runs
        through: ``hole_diameter`` or a ``well.hole`` interval's."""
        top = float(sum(s.length for s in self.sections[:index]))
        return min(self.well.diameters_over(top, top + self.sections[index].length, self.hole_diameter))

    @property
    def rotary_speed(self) -> float:
        """Top-drive speed after the ramp, rad/s."""
        return float(self.rpm) * 2.0 * math.pi / 60.0

    @property
    def wob(self) -> float:
        """Weight on bit, N."""
        return float(self.wob_kN) * 1e3

    @property
    def torsional_travel_time(self) -> float:
        """L/√(G/ρ): time a torsional wave takes from the top drive to the bit, s."""
        return self.length / math.sqrt(self.material.shear_modulus / self.material.rho)

    # -- validation ----------------------------------------------------------

    def validate(self) -> None:
        """Check every field; raise ValueError listing all problems, one a line.

        Each line names the field path (e.g. ``sections[2].id``), its value
        with its unit and the rule it breaks.
        """
        problems = _validate_case(self)
        if problems:
            raise ValueError("invalid Case:\n" + "\n".join(problems))

    def warnings(self) -> list[str]:
        """Things that are allowed but probably not intended, one message each.

        A rotary speed above the range of rotary drilling (400 rpm); a weight
        on bit above the buoyed weight of the whole string (the bit would
        lift the string: the hook would have to push it down); and a weight
        on bit above the critical buckling load of the lowest BHA section, F = 1.94 (E I w²)^(1/3) (Lubinski 1950, onset
        of buckling of a vertical string under its own buoyed weight w per
        length), taken on the deepest section at least 10 m long (the collar,
        not the bit); in a deviated well the larger of that and the
        Dawson–Paslay load 2 √(E I w sin θ / r_c) at the section's middle
        (the low side holds an inclined string). It is skipped when gravity
        is switched off (no weight).

        Returns:
            Messages naming the field path, its value and the concern; empty
            when there is nothing to say.
        """
        messages = []
        if self.rpm > MAX_ROTARY_RPM:
            messages.append(f"operating.rpm = {self.rpm:g} rpm is above the range of rotary drilling "
                            f"(0–{MAX_ROTARY_RPM:g} rpm)")
        g = self.physics.g if self.physics.gravity else 0.0
        weight = self._buoyed_weight(g)
        if g > 0 and self.wob > weight:
            messages.append(f"operating.wob_kN = {self.wob_kN:g} kN exceeds the buoyed weight of the whole "
                            f"string ({weight / 1e3:.1f} kN): the bit would lift the string (hook load at rest "
                            f"{(weight - self.wob) / 1e3:.1f} kN)")
        buckling = self.critical_buckling()
        if buckling is not None and self.wob > buckling[0]:
            critical, source, index = buckling
            messages.append(
                f"operating.wob_kN = {self.wob_kN:g} kN exceeds the critical buckling load of "
                f"sections[{index}] '{self.sections[index].name}' ({critical / 1e3:.1f} kN, {source}): "
                f"expect buckling–whirl competition (that load is the section's on its own; the model's "
                f"straight string buckles at its own load, lower where the pipe above lets the section tilt: "
                f"drillstring modes --buckling, docs/modal.md)"
            )
        return messages

    def critical_buckling(self) -> tuple[float, str, int] | None:
        """The critical buckling load of the lowest BHA section (N), its
        source and the section's index (the rule of :meth:`warnings`); None
        without gravity or without a section at least 10 m long."""
        g = self.physics.g if self.physics.gravity else 0.0
        long_enough = [i for i, s in enumerate(self.sections) if s.length >= 10.0]
        if not long_enough or g <= 0:
            return None
        index = long_enough[-1]
        bha, m = self.sections[index], self.material
        ei = bending_stiffness(bha.od, bha.id, m.youngs_modulus)
        w = buoyed_weight_per_length(bha.od, bha.id, self.fluid.density, m.rho, g)
        critical, source = critical_buckling_load(ei, w, method="lubinski"), "Lubinski 1950"
        if not self.well.is_vertical:
            # In an inclined stretch the low side holds the string (Dawson–Paslay).
            top = sum(sec.length for sec in self.sections[:index])
            theta = math.radians(float(self.well.trajectory(self.length).inclination_at(top + 0.5 * bha.length)[0]))
            clearance = (self.section_hole_diameter(index) - bha.od) / 2
            if theta > 1e-6 and clearance > 0:
                inclined = critical_buckling_load_inclined(ei, w, clearance, theta)
                if inclined > critical:
                    critical = inclined
                    source = f"Dawson–Paslay 1984 at {math.degrees(theta):.1f}° inclination"
        return critical, source, index

    def _buoyed_weight(self, g: float) -> float:
        """The string's buoyed weight along the hole axis at rest, N: each
        section's w·(its vertical extent) (its length in a vertical hole)."""
        m, fluid = self.material, self.fluid
        top, total = 0.0, 0.0
        trajectory = None if self.well.is_vertical else self.well.trajectory(self.length)
        for sec in self.sections:
            w = buoyed_weight_per_length(sec.od, sec.id, fluid.density, m.rho, g)
            if trajectory is None:
                extent = sec.length
            else:
                z = trajectory.at([top, top + sec.length])[0][:, 2]
                extent = abs(float(z[1] - z[0]))
            total += w * extent
            top += sec.length
        return total

    # -- hand-over to the core -------------------------------------------

    def settings(self) -> dict[str, Any]:
        """Every setting of the schema (:data:`SCHEMA`) by its case-file key,
        in the file's units (SI, rpm and kN), as plain values."""
        out: dict[str, Any] = {}
        for group in (self, *(getattr(self, name) for name in _GROUPS)):
            for fd in fields(group):
                if "path" in fd.metadata:
                    out[fd.metadata["path"]] = _plain(getattr(group, fd.name))
        return out

    def operating_at(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """The top-drive speed (rev/min: the start-up ramp, then the set points
        of ``schedule``) and the weight on bit (kN) at the times ``t`` (s), as
        the core drives them."""
        params = self.settings()
        params["schedule"] = _schedule_to_core(self.schedule)
        values = operating_at(params, [float(x) for x in np.ravel(t)])
        return np.asarray(values["rpm"]), np.asarray(values["wob_kN"])

    def bit_torque_at(self, rpm: Any = None, wob_kN: Any = None) -> np.ndarray:
        """The torque of the bit law (``bit.torque_law``) on a bit turning
        steadily at ``rpm`` (rev/min; default the case's) under ``wob_kN``
        (kN; default the case's), after the start-up ramp: N·m against the
        spin. ``operating.bit_torque`` for the regularised and constant laws;
        W_b R_b μ(Ω) for the velocity-weakening one, R_b the hole radius at
        the bit; for the cutting law the torque of the E–S lines at that WOB
        (docs/model.md §4: a steadily drilling bit carries the set WOB in
        either ``bit.axial_control``)."""
        n = np.atleast_1d(np.asarray(self.rpm if rpm is None else rpm, dtype=float))
        w = np.atleast_1d(np.asarray(self.wob_kN if wob_kN is None else wob_kN, dtype=float))
        n, w = np.broadcast_arrays(n, w)
        radius = 0.5 * self.section_hole_diameter(len(self.sections) - 1)
        torque = np.asarray(core_bit_torque(self.settings(), n.ravel().tolist(), w.ravel().tolist(), radius))
        return torque.reshape(n.shape)

    def to_core(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """The ``grid`` and ``params`` dicts of docs/core-interface.md.

        ``grid`` holds lists of records that mirror the case file —
        ``sections`` (top to bottom), ``stabilizers``, the well's ``hole``
        stretches and ``survey`` stations — under the file's keys, SI (angles
        in rad); ``params`` every setting by its case-file key
        (:meth:`settings`), the ``kicks`` and ``pushes`` of the disturbances
        and the ``schedule``, records under their keys too.

        Returns:
            (grid, params) for ``drillstring._core.Solver(grid, params)``.
        """
        grid: dict[str, Any] = {
            "sections": [_record(item, skip=("name",)) for item in self.sections],
            "stabilizers": [_record(item) for item in self.stabilizers],
            "hole": [{"top": float(top), "bottom": float(bottom), "diameter": float(diameter)}
                     for top, bottom, diameter in self.well.hole],
        }
        if not self.well.is_vertical:  # a vertical survey is the vertical hole, exactly
            grid["survey"] = [{"md": float(md), "inclination": math.radians(inc), "azimuth": math.radians(azi)}
                              for md, inc, azi in self.well.stations()]
        # Every setting goes over under its case-file key, in the file's units
        # (the core converts rpm and kN to SI).
        params = self.settings()
        params.update(_disturbances_to_core(self.disturbances))
        params["schedule"] = _schedule_to_core(self.schedule)
        return grid, params


# --------------------------------------------------------------------------
# Validation helpers

# Tolerance on stabilizer/section boundaries, m (sums of lengths round off).
_GEOMETRY_TOL = 1e-9


def _is_real(value: Any) -> bool:
    """A finite real number (not a bool)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _fmt(value: Any, unit: str = "") -> str:
    """A value as it appears in a message: shortest round-trip form and unit
    (the unit only after a number)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return repr(value)
    if isinstance(value, numbers.Integral):
        text = str(int(value))
    else:
        text = repr(float(value))
    return f"{text} {unit}" if unit else text


class _Fields:
    """The fields of one dataclass instance, checked once for type.

    Numeric fields that are not finite real numbers are reported here and
    left out of :attr:`values`, so that later rules only see good numbers.
    """

    def __init__(self, obj: Any, path: str, problems: list[str]) -> None:
        self.obj, self.path, self.problems = obj, path, problems
        self.units: dict[str, str] = {}
        self.values: dict[str, float] = {}
        for f in fields(obj):
            kind = f.metadata.get("kind")
            value = getattr(obj, f.name)
            if kind == "bool":
                if not isinstance(value, (bool, np.bool_)):
                    self.fail(f.name, "must be True or False")
            elif kind == "text" and "choices" in f.metadata:
                if value not in f.metadata["choices"]:
                    self.fail(f.name, f"must be one of {', '.join(map(repr, f.metadata['choices']))}")
            elif kind in ("number", "integer", "extent"):
                self.units[f.name] = f.metadata["unit"]
                infinite = kind == "extent"
                if isinstance(value, bool) or not isinstance(value, numbers.Real):
                    self.fail(f.name, "must be a number")
                elif kind == "integer" and not isinstance(value, numbers.Integral):
                    self.fail(f.name, "must be an integer")
                elif not math.isfinite(value) and not (infinite and value == math.inf):
                    self.fail(f.name, "must be finite" + (" or inf" if infinite else ""))
                else:
                    self.values[f.name] = float(value)

    def fail(self, name: str, rule: str) -> None:
        """Record that field ``name`` breaks ``rule``."""
        value = getattr(self.obj, name)
        unit = self.units.get(name, "")
        self.problems.append(f"{self.path}{name} = {_fmt(value, unit)} {rule}")

    def get(self, name: str) -> float | None:
        """The value of a good numeric field, None if it was rejected."""
        return self.values.get(name)

    def bounds(self) -> None:
        """Each good numeric field against the bounds the core declares for it
        (:data:`RECORDS`), failing with the core's own wording of the rule."""
        for f in fields(self.obj):
            value, m = self.get(f.name), f.metadata
            if value is None or "lower" not in m or value == math.inf:
                continue
            low_ok = value > m["lower"] or (m["lower_inclusive"] and value == m["lower"])
            high_ok = value < m["upper"] or (m["upper_inclusive"] and value == m["upper"])
            if not (low_ok and high_ok):
                self.fail(f.name, m["rule"])


_GROUPS: dict[str, type] = {
    "bit": Bit, "top_drive": TopDrive, "material": Material, "fluid": Fluid, "contact": Contact,
    "numerics": Numerics, "physics": Physics, "run": Run,
}
"""The Case's parameter groups by field name (= case-file table)."""


def _validate_case(case: Case) -> list[str]:
    """Every problem of ``case``, one message each (empty when valid)."""
    problems: list[str] = []
    wrong = [name for name, cls in _GROUPS.items() if not isinstance(getattr(case, name), cls)]
    for name in wrong:
        problems.append(f"{name} = {getattr(case, name)!r} must be a {_GROUPS[name].__name__}")
    schedule_ok = _validate_schedule_items(case.schedule, problems)
    if not wrong:  # the core checks every setting: kinds, bounds, rules between them
        params = case.settings()
        if schedule_ok:
            params["schedule"] = _schedule_to_core(case.schedule)
        problems += check_parameters(params)
    hole = case.hole_diameter if _is_real(case.hole_diameter) and case.hole_diameter > 0 else None

    sections = _validate_sections(case.sections, hole, problems)
    min_clearance = getattr(case.contact, "min_clearance", None)
    if not (_is_real(min_clearance) and min_clearance > 0):
        min_clearance = None  # reported by the core's check
    _validate_stabilizers(case.stabilizers, sections, hole, problems, min_clearance)

    length = float(sum(s.length for s in sections)) if sections is not None else None
    if "run" not in wrong:
        _validate_probes(case.run.probes, length, problems)
    if not isinstance(case.disturbances, tuple):
        problems.append(f"disturbances = {case.disturbances!r} must be a list of Kick and Push")
    else:
        for k, item in enumerate(case.disturbances):
            _validate_disturbance(item, k, length, problems)
    _validate_well(case.well, sections, hole, problems)
    return problems


def _validate_schedule_items(schedule: Any, problems: list[str]) -> bool:
    """Each ``schedule`` item a SetPoint of numbers (its rules are the
    core's: ``operating.schedule[k].time`` ...); whether they all are."""
    if not isinstance(schedule, tuple):
        problems.append(f"operating.schedule = {schedule!r} must be a list of SetPoint")
        return False
    ok = True
    for k, item in enumerate(schedule):
        if not isinstance(item, SetPoint):
            problems.append(f"operating.schedule[{k}] = {item!r} must be a SetPoint")
            ok = False
            continue
        for name in ("time", "rpm", "wob_kN", "ramp"):
            value = getattr(item, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                problems.append(f"operating.schedule[{k}].{name} = {value!r} must be a number")
                ok = False
    return ok


def _validate_hole_intervals(well: Well, sections: list[Section] | None, hole: float | None,
                             problems: list[str]) -> None:
    """Each interval's own rules, their order, and the string fitting in each."""
    previous = -math.inf
    for k, row in enumerate(well.hole):
        where = f"well.hole[{k}]"
        if not (isinstance(row, tuple) and len(row) == 3 and all(_is_real(v) for v in row)):
            problems.append(f"{where} = {row!r} must be [top MD m, bottom MD m, diameter m]")
            continue
        top, bottom, diameter = row
        if not top >= 0:
            problems.append(f"{where}: top = {_fmt(top, 'm')} must not be negative")
        if not bottom > top:
            problems.append(f"{where}: bottom = {_fmt(bottom, 'm')} must exceed top = {_fmt(top, 'm')}")
        if not diameter > 0:
            problems.append(f"{where}: diameter = {_fmt(diameter, 'm')} must be positive")
        if top < previous:
            problems.append(f"{where}: top = {_fmt(top, 'm')} lies above the previous interval's bottom "
                            f"{_fmt(previous, 'm')} (intervals in order, not overlapping)")
        previous = max(previous, bottom)
        if sections is None or not diameter > 0:
            continue
        start = 0.0
        for i, sec in enumerate(sections):
            end = start + sec.length
            if _is_real(sec.od) and start < bottom and end > top and sec.od > diameter:
                problems.append(f"{where}: diameter = {_fmt(diameter, 'm')} is smaller than sections[{i}] "
                                f"({sec.name}, od {_fmt(sec.od, 'm')}) that runs through it")
            start = end


def _validate_well(well: Any, sections: list[Section] | None, hole: float | None, problems: list[str]) -> None:
    """The survey's own rules, its reach, and whether the grid can follow its bends."""
    if not isinstance(well, Well):
        problems.append(f"well = {well!r} must be a Well")
        return
    _validate_hole_intervals(well, sections, hole, problems)
    if not well.survey:
        return
    bad = [k for k, row in enumerate(well.survey)
           if not (isinstance(row, tuple) and len(row) == 3 and all(_is_real(v) for v in row))]
    for k in bad:
        problems.append(f"well.survey[{k}] = {well.survey[k]!r} must be [MD m, inclination deg, azimuth deg]")
    if bad:
        return
    stations = well.stations()
    found = survey_problems(stations)
    problems += found
    if found or sections is None:
        return
    traj = Trajectory(stations)
    length = float(sum(s.length for s in sections))
    if traj.total_depth < length - 1e-9:
        problems.append(f"well.survey: the last station is at MD {traj.total_depth:.10g} m, above the bit at "
                        f"{length:.10g} m (the string's length): the survey must reach the bit")
        return
    if hole is None:
        return
    # An element is a straight chord of the bent hole; its middle leaves the
    # axis by the sagitta Δs²κ/8, which must stay within a quarter of the
    # section's radial clearance for the grid to follow the hole.
    top = 0.0
    curvature, severity = traj.curvature(), traj.dogleg_severity()
    for i, sec in enumerate(sections):
        clearance = (hole - sec.od) / 2
        bottom = top + sec.length
        if clearance > 0 and _is_real(sec.element_length) and sec.element_length > 0:
            for k in range(curvature.size):
                if traj.md[k + 1] <= top or traj.md[k] >= bottom:
                    continue
                sagitta = sec.element_length**2 * curvature[k] / 8
                if sagitta > clearance / 4:
                    problems.append(
                        f"well.survey[{k}]–[{k + 1}]: a dogleg of {severity[k]:.3g}°/30 m bends sections[{i}] "
                        f"({sec.name})'s {sec.element_length:g} m elements off the hole axis by "
                        f"{sagitta * 1e3:.3g} mm, more than a quarter of its {clearance * 1e3:.3g} mm clearance: "
                        f"the grid cannot follow the hole; use sections[{i}].element_length ≤ "
                        f"{math.sqrt(2 * clearance / curvature[k]):.3g} m")
                    break
        top = bottom


def _validate_sections(
    sections: Any, hole: float | None, problems: list[str]
) -> list[Section] | None:
    """Check the sections; return them if their lengths are all usable."""
    if not isinstance(sections, tuple):
        problems.append(f"sections = {sections!r} must be a list or tuple of Section")
        return None
    if not sections:
        problems.append("sections = () must hold at least one Section")
        return None
    usable = True
    for i, section in enumerate(sections):
        if not isinstance(section, Section):
            problems.append(f"sections[{i}] = {section!r} must be a Section")
            usable = False
            continue
        f = _Fields(section, f"sections[{i}].", problems)
        if not isinstance(section.name, str):
            f.fail("name", "must be a string")
        f.bounds()
        od, inner = f.get("od"), f.get("id")
        if od is not None and inner is not None and inner >= 0 and od > 0 and inner >= od:
            f.fail("id", f"must be smaller than od = {_fmt(od, 'm')}")
        if od is not None and hole is not None and od > hole:
            f.fail("od", f"must not exceed hole.diameter = {_fmt(hole, 'm')}")
        length = f.get("length")
        if length is None or not length > 0 or f.get("od") is None:
            usable = False
    return list(sections) if usable else None


def _validate_stabilizers(
    stabilizers: Any,
    sections: list[Section] | None,
    hole: float | None,
    problems: list[str],
    min_clearance: float | None = None,
) -> None:
    """Check each stabilizer and where it sits on the string."""
    if not isinstance(stabilizers, tuple):
        problems.append(f"stabilizers = {stabilizers!r} must be a list or tuple of Stabilizer")
        return
    # Section intervals measured from the bit: (bottom, top, index).
    intervals: list[tuple[float, float, int]] = []
    total = 0.0
    if sections is not None:
        total = sum(float(s.length) for s in sections)
        top = total
        for i, section in enumerate(sections):
            intervals.append((top - float(section.length), top, i))
            top -= float(section.length)

    placed: list[tuple[float, float, int]] = []  # (lower, upper, index) from the bit
    for j, stabilizer in enumerate(stabilizers):
        if not isinstance(stabilizer, Stabilizer):
            problems.append(f"stabilizers[{j}] = {stabilizer!r} must be a Stabilizer")
            continue
        f = _Fields(stabilizer, f"stabilizers[{j}].", problems)
        f.bounds()
        d, length, od = f.get("distance_from_bit"), f.get("length"), f.get("od")
        if od is not None and hole is not None and od >= hole:
            f.fail("od", f"must be smaller than hole.diameter = {_fmt(hole, 'm')}")
        elif od is not None and hole is not None and min_clearance is not None \
                and (hole - od) / 2 < min_clearance:
            # Such a node would silently take no contact at all (model.md §3 guard).
            f.fail("od", f"leaves a radial clearance of {_fmt((hole - od) / 2, 'm')}, below "
                         f"contact.min_clearance = {_fmt(min_clearance, 'm')}")
        if d is None or length is None or not length > 0 or sections is None:
            continue
        lower, upper = d - length / 2, d + length / 2
        span = f"(it spans {lower:.6g} to {upper:.6g} m above the bit)"
        if lower < -_GEOMETRY_TOL or upper > total + _GEOMETRY_TOL:
            f.fail(
                "distance_from_bit",
                f"must keep the stabilizer inside the string of {_fmt(total, 'm')} {span}",
            )
            continue
        host = [
            i for bottom, top, i in intervals
            if lower >= bottom - _GEOMETRY_TOL and upper <= top + _GEOMETRY_TOL
        ]
        if not host:
            crossed = [
                f"sections[{i}] '{sections[i].name}'"
                for bottom, top, i in intervals
                if bottom < upper and top > lower
            ]
            f.fail(
                "distance_from_bit",
                f"must keep the stabilizer inside one section {span}; "
                f"it crosses {' and '.join(crossed)}",
            )
        else:
            section = sections[host[0]]
            if od is not None and od <= section.od:
                f.fail(
                    "od",
                    f"must be larger than od = {_fmt(section.od, 'm')} of "
                    f"sections[{host[0]}] '{section.name}' it sits on",
                )
        for other_lower, other_upper, k in placed:
            if lower < other_upper - _GEOMETRY_TOL and upper > other_lower + _GEOMETRY_TOL:
                f.fail(
                    "distance_from_bit",
                    f"makes the stabilizer overlap stabilizers[{k}] {span}",
                )
        placed.append((lower, upper, j))


def _validate_probes(probes: Any, length: float | None, problems: list[str]) -> None:
    """``run.probes``: at least one, distinct, each inside the string of
    ``length`` m (None when the sections are themselves invalid)."""
    if not isinstance(probes, tuple):
        problems.append(f"run.probes = {probes!r} must be a list of distances above the bit, m")
        return
    if not probes:
        problems.append("run.probes = () must hold at least one distance above the bit")
    seen: dict[float, int] = {}
    for k, d in enumerate(probes):
        path = f"run.probes[{k}] = {_fmt(d, 'm')}"
        if isinstance(d, bool) or not isinstance(d, numbers.Real):
            problems.append(f"run.probes[{k}] = {d!r} must be a number")
            continue
        if not math.isfinite(d):
            problems.append(f"{path} must be finite")
            continue
        if length is not None and not 0 < d < length:
            problems.append(f"{path} must lie inside the string (0 < d < {_fmt(length, 'm')})")
        elif not d > 0:
            problems.append(f"{path} must be positive")
        if float(d) in seen:
            problems.append(f"{path} repeats run.probes[{seen[float(d)]}]: "
                            "probe distances must be distinct")
        else:
            seen[float(d)] = k
