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
docs/core-interface.md). A field the core takes (marked ``core=`` below) has
the core's own default, read from ``_core.parameters()``: the core declares
each parameter once, and :meth:`Case.to_core` hands the fields over by those
names.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import MISSING, dataclass, field, fields
from typing import Any

import numpy as np

from . import _core, formulas
from .well import Trajectory, Well, survey_problems

__all__ = [
    "Section",
    "Stabilizer",
    "Material",
    "Fluid",
    "Contact",
    "Numerics",
    "Physics",
    "Run",
    "Kick",
    "Push",
    "Case",
]


CORE_DEFAULTS: dict[str, Any] = {p["key"]: p["default"] for p in _core.parameters()}
"""The core's parameters and their defaults (SI), by the names the core takes."""


def _meta(kind: str, core: str | None, **extra: Any) -> dict[str, Any]:
    if core is not None and core not in CORE_DEFAULTS:
        raise KeyError(f"{core!r} is not a parameter of the core")
    return {"kind": kind, **({"core": core} if core else {}), **extra}


def _num(unit: str, default: Any = MISSING, integer: bool = False, core: str | None = None) -> Any:
    """A numeric dataclass field; its unit is used in validation messages. With
    ``core``, the core parameter it is handed over as, whose default it takes."""
    if core is not None and default is MISSING:
        default = CORE_DEFAULTS[core]
    return field(default=default, metadata=_meta("integer" if integer else "number", core, unit=unit))


def _choice(default: str, *choices: str) -> Any:
    """A text field with a fixed set of values."""
    return field(default=default, metadata=_meta("text", None, choices=choices))


def _switch(default: bool) -> Any:
    """A boolean dataclass field."""
    return field(default=default, metadata=_meta("bool", None))


def _core_choice(core: str, *choices: str) -> Any:
    """A text field with a fixed set of values, handed to the core as ``core``."""
    return field(default=CORE_DEFAULTS[core], metadata=_meta("text", core, choices=choices))


def _core_switch(core: str) -> Any:
    """A boolean field handed to the core as ``core``."""
    return field(default=CORE_DEFAULTS[core], metadata=_meta("bool", core))


def _plain(value: Any) -> Any:
    """A field value as the core takes it: bool, int, float or str."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return str(value)


# --------------------------------------------------------------------------
# String geometry


@dataclass(frozen=True)
class Section:
    """One uniform part of the string (drill pipe, collar, bit, ...).

    Attributes:
        name: label used in messages and plots.
        length: length along the string, m.
        od: outer diameter, m.
        id: inner diameter, m (0 means a solid section).
        eccentricity_ratio: mass eccentricity e / r_o, dimensionless
            (Table 1: 0.003 for drill pipe, 0.013 for the BHA).
        element_length: target element length of the grid in this section, m.
    """

    name: str
    length: float = _num("m")
    od: float = _num("m")
    id: float = _num("m")
    eccentricity_ratio: float = _num("")
    element_length: float = _num("m", 5.0)


@dataclass(frozen=True)
class Stabilizer:
    """A stabilizer: blades of a larger OD over part of a section.

    Only the contact radius changes where a stabilizer sits; stiffness and
    mass stay those of the section it sits on (model.md §2).

    Attributes:
        distance_from_bit: distance of the stabilizer centre above the bit
            end of the string, m.
        length: blade length, m.
        od: blade outer diameter, m (must be smaller than the hole).
    """

    distance_from_bit: float = _num("m")
    length: float = _num("m")
    od: float = _num("m")


# --------------------------------------------------------------------------
# Parameter groups (Table 1 defaults)


@dataclass(frozen=True)
class Material:
    """Steel of the string.

    Attributes:
        rho: density ρ_s, kg/m³.
        youngs_modulus: E, Pa.
        shear_modulus: G, Pa.
        c_kappa_bending: Kelvin–Voigt bending damping C_K,x = C_K,y, N·s·m².
        c_kappa_torsion: torsional damping C_K,z, N·s·m².
        c_gamma_shear: shear damping C_Γ,x = C_Γ,y, N·s.
        c_gamma_axial: axial (tensile) damping C_Γ,z, N·s.
    """

    rho: float = _num("kg/m³", core="rho_s")
    youngs_modulus: float = _num("Pa", core="youngs_modulus")
    shear_modulus: float = _num("Pa", core="shear_modulus")
    c_kappa_bending: float = _num("N·s·m²", core="c_kappa_bending")
    c_kappa_torsion: float = _num("N·s·m²", core="c_kappa_torsion")
    c_gamma_shear: float = _num("N·s", core="c_gamma_shear")
    c_gamma_axial: float = _num("N·s", core="c_gamma_axial")


@dataclass(frozen=True)
class Fluid:
    """Drilling fluid, a Bingham plastic (buoyancy and fluid torque).

    Attributes:
        density: ρ_m, kg/m³.
        yield_point: τ_0, Pa.
        plastic_viscosity: μ_p, Pa·s.
    """

    density: float = _num("kg/m³", core="rho_m")
    yield_point: float = _num("Pa", core="tau0")
    plastic_viscosity: float = _num("Pa·s", core="mu_p")


@dataclass(frozen=True)
class Contact:
    """Wall contact and friction (model.md §3).

    Attributes:
        kp: penalty stiffness per unit length, N/m².
        kc: contact damping per unit length, N·s/m².
        mu_d: kinetic friction coefficient, dimensionless.
        v_s: slip speed below which the static (rolling) check is made, m/s.
        friction_law: ``"rolling-check"`` (default, the paper's: below v_s the
            static friction of Eqs. 17–19, limited to the Coulomb cone) or
            ``"regularised"`` (below v_s, −μ_d|f_n| v_slip/v_s: no static
            solve; faster on the wall, the contact point creeps where it
            would stick; docs/model.md, "Friction law").
        literal_static_friction: solve Eq. 18 as printed instead of the
            tangent-plane form (for comparison only).
        exact_rolling_rate: the rolling condition of Eq. 17 from the contact
            point's exact kinematics, r_o Ω×(Ω×u) − (r_o/r_c) Ω×v_θ (v_θ the
            velocity round the hole axis), instead of the print's
            (r_o/r_c)(Ω×v) (docs/model.md, "Friction").
        min_clearance: nodes whose radial clearance is below this take no
            contact, friction or fluid torque (the full-gauge bit), m. A
            stabilizer must leave at least this clearance.
    """

    kp: float = _num("N/m²", core="kp")
    kc: float = _num("N·s/m²", core="kc")
    mu_d: float = _num("", core="mu_d")
    v_s: float = _num("m/s", core="v_s")
    friction_law: str = _core_choice("friction_law", "rolling-check", "regularised")
    literal_static_friction: bool = _core_switch("literal_static_friction")
    exact_rolling_rate: bool = _core_switch("exact_rolling_rate")
    min_clearance: float = _num("m", core="min_clearance")


@dataclass(frozen=True)
class Numerics:
    """Grid refinement and time-integration settings.

    Attributes:
        integrator: time stepper, ``"imex"`` (implicit–explicit ARK3(2)4L[2]SA
            with the linear Timoshenko operator implicit; steps set by the
            dynamics) or ``"dopri5"`` (explicit Dormand–Prince 5(4); steps held
            near 1e-5 s by the stiff shear and damping modes).
        rtol: relative tolerance of the error control, dimensionless.
        atol_v: absolute tolerance on v, m/s.
        atol_omega: absolute tolerance on Ω, rad/s.
        atol_q: absolute tolerance on the quaternion, dimensionless.
        atol_x: absolute tolerance on the position, m.
        atol_kappa: absolute tolerance on the curvature-twist ω, 1/m.
        atol_gamma: absolute tolerance on the strain Γ, dimensionless.
        h_min: smallest step before the integration fails, s.
        h_max: largest step, s.
        max_steps: most steps one ``advance`` call may take.
        t_ramp: duration of the start-up ramp of rotary speed and bit
            torque, s (0 gives the paper's step).
        bit_torque_law: ``"regularised"`` (default: −T_b tanh(Ω_bit/ε),
            ramped with the speed) or ``"constant"`` (the printed Eq. 28: −T_b
            from t = 0 whatever the bit does; with ``t_ramp = 0`` this is the
            paper's start).
        sign_eps: width ε of the smooth sign tanh(x/ε), rad/s.
        stabilizer_element_length: largest element across a stabilizer, m
            (at most 0.5).
        grading: largest ratio of adjacent element lengths, dimensionless.
        quaternion_stabilization: rate of the |q| drift-correction term, 1/s.
        hold_friction: IMEX only: each contacting node's friction branch
            (rolling, capped, sliding) and the direction of a capped or
            sliding force decided at a step's start and held over its stages
            (docs/integrators.md "Held friction"; off by default).
        multirate: IMEX: a step whose error sits on a few stations (the
            nodes on the wall) re-steps them in windows with shorter steps of
            their own while the rest of the string keeps the long step
            (docs/integrators.md "Multirate"; on by default: about 3× less
            wall time in collar whirl, no slower with the whole string on the
            wall). ``dopri5`` ignores it.
        settle_damping: deviated wells: damping rate of the static settle
            that lays the string on the walls before the run, 1/s.
        settle_residual: deviated wells: static residual the settle reaches,
            the largest node acceleration in g.
        settle_time: deviated wells: longest settle, simulated s.
        threads: worker threads of the core, 0 for all cores.
    """

    integrator: str = _core_choice("integrator", "imex", "dopri5")
    rtol: float = _num("", core="rtol")
    atol_v: float = _num("m/s", core="atol_v")
    atol_omega: float = _num("rad/s", core="atol_omega")
    atol_q: float = _num("", core="atol_q")
    atol_x: float = _num("m", core="atol_x")
    atol_kappa: float = _num("1/m", core="atol_kappa")
    atol_gamma: float = _num("", core="atol_gamma")
    h_min: float = _num("s", core="h_min")
    h_max: float = _num("s", core="h_max")
    max_steps: int = _num("", integer=True, core="max_steps")
    t_ramp: float = _num("s", core="t_ramp")
    bit_torque_law: str = _core_choice("bit_torque_law", "regularised", "constant")
    sign_eps: float = _num("rad/s", core="sign_eps")
    stabilizer_element_length: float = _num("m", 0.5)
    grading: float = _num("", 2.0)
    quaternion_stabilization: float = _num("1/s", core="quaternion_stabilization")
    hold_friction: bool = _core_switch("hold_friction")
    multirate: bool = _core_switch("multirate")
    settle_damping: float = _num("1/s", core="settle_damping")
    settle_residual: float = _num("g", core="settle_residual")
    settle_time: float = _num("s", core="settle_time")
    threads: int = _num("", 0, integer=True)


@dataclass(frozen=True)
class Physics:
    """Switches of the physical effects, for verification and teaching.

    Attributes:
        gravity: buoyed weight (Eq. 21).
        contact: wall contact (Eqs. 10–11).
        friction: wall friction (Eqs. 12–19); needs ``contact``.
        eccentricity: centrifugal load of the mass eccentricity (Eq. 20).
        fluid_torque: drilling-fluid torque (Eq. 22).
        g: gravitational acceleration, m/s².
    """

    gravity: bool = _core_switch("gravity_on")
    contact: bool = _core_switch("contact_on")
    friction: bool = _core_switch("friction_on")
    eccentricity: bool = _core_switch("eccentric_on")
    fluid_torque: bool = _core_switch("fluid_torque_on")
    g: float = _num("m/s²", core="g")


SNAPSHOT_FIELDS = ("x", "y", "vt", "ar", "ar_sensor", "sigma_b", "R", "slip", "contact_force", "friction_state")
"""Whole-string snapshot fields a result file can store (drillstring.results)."""


@dataclass(frozen=True)
class Run:
    """How long to run a case and what to record (used by simulate and the CLI;
    the core does not see it).

    Attributes:
        duration: simulated time, s (longer than ``numerics.t_ramp``).
        probes: distances above the bit where time series are recorded, m
            (each 0 < d < string length, all distinct). A list is stored as a
            tuple.
        probe_rate: sampling rate of the probes and the surface, Hz.
        snapshot_rate: sampling rate of whole-string snapshots, Hz.
        checkpoint_every: wall-clock time between checkpoints of a result
            file, s.
        snapshot_fields: the whole-string fields a result file stores, any of
            :data:`SNAPSHOT_FIELDS` (default all; fewer make smaller files —
            maps, shapes and the report's wall-contact column need ``x``,
            ``y``, ``vt``, ``ar``, ``sigma_b``, ``R`` and ``contact_force``).
    """

    duration: float = _num("s", 60.0)
    probes: tuple[float, ...] = field(default=(3.0, 10.0), metadata={"kind": "list", "unit": "m"})
    probe_rate: float = _num("Hz", 1000.0)
    snapshot_rate: float = _num("Hz", 20.0)
    checkpoint_every: float = _num("s", 60.0)
    snapshot_fields: tuple[str, ...] = field(default=SNAPSHOT_FIELDS, metadata={"kind": "names"})

    def __post_init__(self) -> None:
        for name in ("probes", "snapshot_fields"):
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))


# --------------------------------------------------------------------------
# Disturbances (docs/whirl.md)

KICK_DIRECTIONS = ("backward", "forward", "azimuth")
PUSH_DIRECTIONS = ("azimuth", "backward", "forward")
SPEED_UNITS = ("rolling", "m/s")


@dataclass(frozen=True)
class Kick:
    """At time ``t``, give the nodes of a span an inertial lateral velocity.

    Backward whirl is counter-clockwise seen from above, against the string's
    clockwise spin; forward whirl is clockwise. Only velocities change, so the
    state stays consistent (positions, attitudes and strains are untouched);
    the run lands an accepted step on ``t``, applies the kick and restarts its
    stepper there. The driven surface node and the bit (held on the axis) are
    never kicked, nor are nodes without clearance.

    Attributes:
        t: time of the kick, s (≥ 0).
        from_bit: lower end of the span, m above the bit.
        to_bit: upper end of the span, m above the bit (> from_bit).
        direction: ``"backward"`` or ``"forward"`` (tangential about the hole
            axis at each node's azimuth), or ``"azimuth"`` (along the fixed
            horizontal direction ``azimuth``). In a deviated well, directions
            and azimuths are in the hole's transported frame (e1, e2; X and Y
            in a vertical hole) and "seen from above" is seen from up-hole.
        speed: size of the velocity, in ``speed_unit``.
        speed_unit: ``"rolling"`` (multiples of the pure-rolling contact
            speed Ω r_o, Ω the case's rotary speed and r_o each node's contact
            radius: the centroid speed of pure-rolling whirl) or ``"m/s"``.
        azimuth: degrees from X towards Y; the direction of an ``"azimuth"``
            kick, and for whirl kicks the radial direction assumed at nodes
            still on the hole axis (offset below 10⁻³ of their clearance).
        replace: replace the nodes' inertial lateral velocity instead of
            adding to it.
    """

    t: float = _num("s")
    from_bit: float = _num("m", 0.0)
    to_bit: float = _num("m", 60.0)
    direction: str = _choice("backward", *KICK_DIRECTIONS)
    speed: float = _num("", 1.0)
    speed_unit: str = _choice("rolling", *SPEED_UNITS)
    azimuth: float = _num("deg", 0.0)
    replace: bool = _switch(False)

    kind = "kick"


@dataclass(frozen=True)
class Push:
    """A lateral force per length on a span during [t, t + duration), fixed
    in azimuth or revolving, added to the loads like the buoyed weight.

    Attributes:
        t: start of the window, s (≥ 0).
        force: force per unit length, N/m (≥ 0).
        duration: length of the window, s (> 0; ``inf`` for the rest of the run).
        from_bit: lower end of the span, m above the bit.
        to_bit: upper end of the span, m above the bit (> from_bit).
        direction: ``"azimuth"`` (fixed along ``azimuth``), ``"backward"``
            (revolving counter-clockwise seen from above at ``rate``) or
            ``"forward"`` (clockwise).
        azimuth: direction of the force at the start of the window, degrees
            from X towards Y.
        rate: revolution rate of a revolving push, Hz (> 0 when revolving,
            0 when fixed).
    """

    t: float = _num("s")
    force: float = _num("N/m")
    duration: float = field(default=math.inf, metadata={"kind": "number", "unit": "s", "infinite": True})
    from_bit: float = _num("m", 0.0)
    to_bit: float = _num("m", 60.0)
    direction: str = _choice("azimuth", *PUSH_DIRECTIONS)
    azimuth: float = _num("deg", 0.0)
    rate: float = _num("Hz", 0.0)

    kind = "push"


def _validate_disturbance(item: Any, k: int, length: float | None, problems: list[str]) -> None:
    """Rules of one Kick or Push, ``disturbances[k]``; ``length`` (m) None when invalid."""
    if not isinstance(item, (Kick, Push)):
        problems.append(f"disturbances[{k}] = {item!r} must be a Kick or a Push")
        return
    f = _Fields(item, f"disturbances[{k}].", problems)
    f.non_negative("t", "from_bit")
    lower, upper = f.get("from_bit"), f.get("to_bit")
    if lower is not None and upper is not None and lower >= 0:
        if not upper > lower:
            f.fail("to_bit", f"must exceed from_bit = {_fmt(lower, 'm')}")
        elif length is not None and not lower < length:
            f.fail("from_bit", f"must lie inside the string of {_fmt(length, 'm')}")
    if isinstance(item, Kick):
        f.non_negative("speed")
    else:
        f.non_negative("force", "rate")
        f.positive("duration")
        rate = f.get("rate")
        if rate is not None and rate >= 0:
            if item.direction in ("backward", "forward") and not rate > 0:
                f.fail("rate", f"must be positive for a {item.direction} revolving push (Hz)")
            elif item.direction == "azimuth" and rate != 0:
                f.fail("rate", "must be 0 for a push fixed in azimuth (use direction "
                               "\"backward\" or \"forward\" to revolve)")


def _disturbances_to_core(items: tuple[Kick | Push, ...]) -> dict[str, list[dict[str, Any]]]:
    """The ``kicks`` and ``pushes`` lists of docs/core-interface.md (SI, rad, rev/s)."""
    kicks, pushes = [], []
    for d in items:
        span = {"from_bit_lower": float(d.from_bit), "from_bit_upper": float(d.to_bit),
                "azimuth": math.radians(d.azimuth)}
        if isinstance(d, Kick):
            kicks.append({"t": float(d.t), "direction": d.direction, "speed": float(d.speed),
                          "speed_kind": "rolling_fraction" if d.speed_unit == "rolling" else "absolute",
                          "replace": bool(d.replace), **span})
        else:
            sense = {"azimuth": 0.0, "backward": 1.0, "forward": -1.0}[d.direction]
            pushes.append({"t_start": float(d.t), "t_end": float(d.t) + float(d.duration),
                           "force": float(d.force), "rate": sense * float(d.rate), **span})
    return {"kicks": kicks, "pushes": pushes}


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
        material, fluid, contact, numerics, physics: parameter groups.
        run: duration and sampling of a simulation (:class:`Run`).
        disturbances: :class:`Kick` and :class:`Push` items applied during
            the run (none: the quiet start); see docs/whirl.md.
        well: the well path (:class:`drillstring.well.Well`; no survey: the
            vertical hole). A deviated well is passed to the core, which
            measures contact from its axis (docs/model.md, "Well paths"),
            and is used by ``drillstring info`` and the soft-string
            formulas.

    Lists given for ``sections``, ``stabilizers`` and ``disturbances`` are
    stored as tuples.
    Construction raises :class:`ValueError` listing every problem found, one
    per line, each naming the field path, its value and the rule broken.
    """

    sections: tuple[Section, ...]
    stabilizers: tuple[Stabilizer, ...] = ()
    hole_diameter: float = _num("m", 0.2413)
    # The core's defaults, in the user's units.
    rpm: float = _num("rpm", round(CORE_DEFAULTS["rotary_speed"] * 30.0 / math.pi, 9))
    wob_kN: float = _num("kN", CORE_DEFAULTS["wob"] / 1e3)
    bit_torque: float = _num("N·m", core="bit_torque")
    material: Material = field(default_factory=Material)
    fluid: Fluid = field(default_factory=Fluid)
    contact: Contact = field(default_factory=Contact)
    numerics: Numerics = field(default_factory=Numerics)
    physics: Physics = field(default_factory=Physics)
    run: Run = field(default_factory=Run)
    disturbances: tuple[Kick | Push, ...] = ()
    well: Well = field(default_factory=Well)

    def __post_init__(self) -> None:
        for name in ("sections", "stabilizers", "disturbances"):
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

        Today one rule: a weight on bit above the critical buckling load of
        the lowest BHA section, F = 1.94 (E I w²)^(1/3) (Lubinski 1950, onset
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
        long_enough = [i for i, s in enumerate(self.sections) if s.length >= 10.0]
        g = self.physics.g if self.physics.gravity else 0.0
        if long_enough and g > 0:
            index = long_enough[-1]
            bha, m = self.sections[index], self.material
            ei = formulas.bending_stiffness(bha.od, bha.id, m.youngs_modulus)
            w = formulas.buoyed_weight_per_length(bha.od, bha.id, self.fluid.density, m.rho, g)
            critical, source = formulas.critical_buckling_load(ei, w, method="lubinski"), "Lubinski 1950"
            if not self.well.is_vertical:
                # In an inclined stretch the low side holds the string (Dawson–Paslay).
                top = sum(sec.length for sec in self.sections[:index])
                theta = math.radians(float(self.well.trajectory(self.length).inclination_at(top + 0.5 * bha.length)[0]))
                clearance = (self.section_hole_diameter(index) - bha.od) / 2
                if theta > 1e-6 and clearance > 0:
                    inclined = formulas.critical_buckling_load_inclined(ei, w, clearance, theta)
                    if inclined > critical:
                        critical = inclined
                        source = f"Dawson–Paslay 1984 at {math.degrees(theta):.1f}° inclination"
            if self.wob > critical:
                messages.append(
                    f"wob_kN = {self.wob_kN:g} kN exceeds the critical buckling load of "
                    f"sections[{index}] '{bha.name}' ({critical / 1e3:.1f} kN, {source}): "
                    f"expect buckling–whirl competition"
                )
        return messages

    # -- hand-over to the core -------------------------------------------

    def to_core(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """The ``grid`` and ``params`` dicts of docs/core-interface.md.

        Arrays are 1-D float64, sections top to bottom; everything is SI
        (rpm converted to rad/s, kN to N).

        Returns:
            (grid, params) for ``drillstring._core.Solver(grid, params)``.
        """
        sections, stabilizers = self.sections, self.stabilizers
        n, c, p, f = self.numerics, self.contact, self.physics, self.fluid
        m = self.material

        def column(items: tuple[Any, ...], name: str) -> np.ndarray:
            return np.array([getattr(item, name) for item in items], dtype=np.float64)

        grid = {
            "section_length": column(sections, "length"),
            "section_od": column(sections, "od"),
            "section_id": column(sections, "id"),
            "section_eccentricity_ratio": column(sections, "eccentricity_ratio"),
            "section_element_length": column(sections, "element_length"),
            "stabilizer_center_from_bit": column(stabilizers, "distance_from_bit"),
            "stabilizer_length": column(stabilizers, "length"),
            "stabilizer_od": column(stabilizers, "od"),
            "stabilizer_element_length": float(n.stabilizer_element_length),
            "grading": float(n.grading),
            "hole_interval_top": np.array([h[0] for h in self.well.hole], dtype=np.float64),
            "hole_interval_bottom": np.array([h[1] for h in self.well.hole], dtype=np.float64),
            "hole_interval_diameter": np.array([h[2] for h in self.well.hole], dtype=np.float64),
        }
        if not self.well.is_vertical:  # a vertical survey is the vertical hole, exactly
            survey = self.well.stations()
            grid["survey_md"] = survey[:, 0].astype(np.float64)
            grid["survey_inclination"] = np.radians(survey[:, 1])
            grid["survey_azimuth"] = np.radians(survey[:, 2])
        # Every field marked core= goes over under that name; rpm and kN are
        # converted to SI here, at the user boundary.
        params: dict[str, Any] = {
            "hole_diameter": float(self.hole_diameter),
            "rotary_speed": self.rotary_speed,
            "wob": self.wob,
        }
        for group in (self, m, f, c, n, p):
            for fd in fields(group):
                if "core" in fd.metadata:
                    params[fd.metadata["core"]] = _plain(getattr(group, fd.name))
        params.update(_disturbances_to_core(self.disturbances))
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
            elif kind in ("number", "integer"):
                self.units[f.name] = f.metadata["unit"]
                if isinstance(value, bool) or not isinstance(value, numbers.Real):
                    self.fail(f.name, "must be a number")
                elif kind == "integer" and not isinstance(value, numbers.Integral):
                    self.fail(f.name, "must be an integer")
                elif not math.isfinite(value) and not (f.metadata.get("infinite") and value == math.inf):
                    self.fail(f.name, "must be finite" + (" or inf" if f.metadata.get("infinite") else ""))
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

    def positive(self, *names: str) -> None:
        for name in names:
            value = self.get(name)
            if value is not None and not value > 0:
                self.fail(name, "must be positive")

    def non_negative(self, *names: str) -> None:
        for name in names:
            value = self.get(name)
            if value is not None and value < 0:
                self.fail(name, "must not be negative")


def _group(case: Case, name: str, cls: type, problems: list[str]) -> _Fields | None:
    """Fields of the parameter group ``case.<name>``, None if of the wrong type."""
    obj = getattr(case, name)
    if not isinstance(obj, cls):
        problems.append(f"{name} = {obj!r} must be a {cls.__name__}")
        return None
    return _Fields(obj, f"{name}.", problems)


def _validate_case(case: Case) -> list[str]:
    """Every problem of ``case``, one message each (empty when valid)."""
    problems: list[str] = []
    top = _Fields(case, "", problems)
    top.positive("hole_diameter")
    top.non_negative("rpm", "wob_kN", "bit_torque")
    hole = top.get("hole_diameter")
    if hole is not None and not hole > 0:
        hole = None

    sections = _validate_sections(case.sections, hole, problems)
    min_clearance = getattr(case.contact, "min_clearance", None)
    if not (_is_real(min_clearance) and min_clearance > 0):
        min_clearance = None  # reported by the contact group's own checks
    _validate_stabilizers(case.stabilizers, sections, hole, problems, min_clearance)

    material = _group(case, "material", Material, problems)
    if material is not None:
        material.positive("rho", "youngs_modulus", "shear_modulus")
        material.non_negative(
            "c_kappa_bending", "c_kappa_torsion", "c_gamma_shear", "c_gamma_axial"
        )
    rho_s = material.get("rho") if material is not None else None

    fluid = _group(case, "fluid", Fluid, problems)
    if fluid is not None:
        fluid.non_negative("density", "yield_point", "plastic_viscosity")
        density = fluid.get("density")
        if density is not None and rho_s is not None and rho_s > 0 and density >= rho_s:
            fluid.fail("density", f"must be smaller than material.rho = {_fmt(rho_s, 'kg/m³')}")

    contact = _group(case, "contact", Contact, problems)
    if contact is not None:
        contact.positive("kp", "v_s", "min_clearance")
        contact.non_negative("kc", "mu_d")

    numerics = _group(case, "numerics", Numerics, problems)
    if numerics is not None:
        _validate_numerics(numerics)

    physics = _group(case, "physics", Physics, problems)
    if physics is not None:
        physics.non_negative("g")

    run = _group(case, "run", Run, problems)
    if run is not None:
        t_ramp = numerics.get("t_ramp") if numerics is not None else None
        length = float(sum(s.length for s in sections)) if sections is not None else None
        _validate_run(run, t_ramp, length)
    if not isinstance(case.disturbances, tuple):
        problems.append(f"disturbances = {case.disturbances!r} must be a list of Kick and Push")
    else:
        length = float(sum(s.length for s in sections)) if sections is not None else None
        for k, item in enumerate(case.disturbances):
            _validate_disturbance(item, k, length, problems)
    _validate_well(case.well, sections, hole, problems)
    return problems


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
        f.positive("length", "od", "element_length")
        f.non_negative("id", "eccentricity_ratio")
        od, inner, ratio = f.get("od"), f.get("id"), f.get("eccentricity_ratio")
        if od is not None and inner is not None and inner >= 0 and od > 0 and inner >= od:
            f.fail("id", f"must be smaller than od = {_fmt(od, 'm')}")
        if od is not None and hole is not None and od > hole:
            f.fail("od", f"must not exceed hole_diameter = {_fmt(hole, 'm')}")
        if ratio is not None and ratio >= 1:
            f.fail("eccentricity_ratio", "must be smaller than 1 (e < r_o)")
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
        f.positive("length", "od")
        d, length, od = f.get("distance_from_bit"), f.get("length"), f.get("od")
        if od is not None and hole is not None and od >= hole:
            f.fail("od", f"must be smaller than hole_diameter = {_fmt(hole, 'm')}")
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


INTEGRATORS = ("imex", "dopri5")


def _validate_numerics(f: _Fields) -> None:
    """Rules of the Numerics group."""
    if f.obj.integrator not in INTEGRATORS:
        f.fail("integrator", f"must be one of {', '.join(map(repr, INTEGRATORS))}")
    rtol = f.get("rtol")
    if rtol is not None and not 0 < rtol < 1:
        f.fail("rtol", "must lie in (0, 1)")
    f.positive(
        "atol_v", "atol_omega", "atol_q", "atol_x", "atol_kappa", "atol_gamma",
        "h_min", "h_max", "sign_eps", "stabilizer_element_length",
        "settle_damping", "settle_residual", "settle_time",
    )
    h_min, h_max = f.get("h_min"), f.get("h_max")
    if h_min is not None and h_max is not None and h_min > 0 and h_min >= h_max:
        f.fail("h_min", f"must be smaller than h_max = {_fmt(h_max, 's')}")
    if f.obj.hold_friction and f.obj.integrator == "dopri5":
        f.fail("hold_friction", "applies to the imex integrator only (integrator = 'dopri5')")
    max_steps = f.get("max_steps")
    if max_steps is not None and max_steps < 1:
        f.fail("max_steps", "must be at least 1")
    f.non_negative("t_ramp", "quaternion_stabilization", "threads")
    grading = f.get("grading")
    if grading is not None and grading < 1:
        f.fail("grading", "must be at least 1")
    stab = f.get("stabilizer_element_length")
    if stab is not None and stab > 0.5:
        f.fail("stabilizer_element_length", "must not exceed 0.5 m (model.md §2)")


def _validate_run(f: _Fields, t_ramp: float | None, length: float | None) -> None:
    """Rules of the Run group; ``t_ramp`` (s) and the string ``length`` (m) are
    None when they are themselves invalid."""
    f.positive("duration", "probe_rate", "snapshot_rate", "checkpoint_every")
    duration = f.get("duration")
    if duration is not None and duration > 0 and t_ramp is not None and t_ramp >= 0 \
            and not duration > t_ramp:
        f.fail("duration", f"must be longer than numerics.t_ramp = {_fmt(t_ramp, 's')} "
                           "(a run shorter than its start-up ramp never reaches the "
                           "operating point)")

    chosen = f.obj.snapshot_fields
    if not isinstance(chosen, tuple) or not all(isinstance(n, str) for n in chosen):
        f.problems.append(f"run.snapshot_fields = {chosen!r} must be a list of field names")
    else:
        for k, name in enumerate(chosen):
            if name not in SNAPSHOT_FIELDS:
                f.problems.append(f"run.snapshot_fields[{k}] = {name!r} must be one of {', '.join(SNAPSHOT_FIELDS)}")
        if len(set(chosen)) != len(chosen):
            f.problems.append(f"run.snapshot_fields = {list(chosen)!r} must not repeat a field")

    probes = f.obj.probes
    if not isinstance(probes, tuple):
        f.problems.append(f"run.probes = {probes!r} must be a list of distances above the bit, m")
        return
    if not probes:
        f.problems.append("run.probes = () must hold at least one distance above the bit")
    seen: dict[float, int] = {}
    for k, d in enumerate(probes):
        path = f"run.probes[{k}] = {_fmt(d, 'm')}"
        if isinstance(d, bool) or not isinstance(d, numbers.Real):
            f.problems.append(f"run.probes[{k}] = {d!r} must be a number")
            continue
        if not math.isfinite(d):
            f.problems.append(f"{path} must be finite")
            continue
        if length is not None and not 0 < d < length:
            f.problems.append(f"{path} must lie inside the string (0 < d < {_fmt(length, 'm')})")
        elif not d > 0:
            f.problems.append(f"{path} must be positive")
        if float(d) in seen:
            f.problems.append(f"{path} repeats run.probes[{seen[float(d)]}]: "
                              "probe distances must be distinct")
        else:
            seen[float(d)] = k
