"""Engineering formulas to check simulations against.

Every function states its source and its units. SI inside (m, s, N, Pa, kg,
rad); the names say where a function takes rpm or returns Hz. Bad input raises
:class:`ValueError` naming the argument and its value.

Contents:

- section properties: :func:`buoyancy_factor`, :func:`buoyed_weight_per_length`,
  :func:`bending_stiffness`, :func:`lateral_mass_per_length`;
- the neutral point of a tapered string: :func:`neutral_point`,
  :func:`neutral_point_of_case`;
- critical buckling loads: :func:`critical_buckling_load` (vertical hole) and
  :func:`critical_buckling_load_inclined` (inclined or horizontal hole);
- frequencies: :func:`backward_whirl_frequency` (pure rolling),
  :func:`span_natural_frequencies` (pinned–pinned span under axial force) and
  :func:`critical_rotary_speeds` (synchronous-whirl criterion);
- a whole string's axial and torsional modes, :func:`rod_natural_frequencies`
  and :func:`rod_natural_frequencies_of_case` (piecewise-uniform rod), and the
  spacing of its lateral modes, :func:`lateral_mode_spacing` and
  :func:`lateral_mode_spacing_of_case` (phase-integral estimate);
- torque and drag in a well path, :func:`soft_string_torque_drag` and
  :func:`soft_string_torque_drag_of_case` (soft-string model).

docs/formulas.md lists them with their sources.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

G = 9.81  # m/s², the project's g (Physics.g default)

__all__ = [
    "G",
    "buoyancy_factor",
    "buoyed_weight_per_length",
    "bending_stiffness",
    "lateral_mass_per_length",
    "neutral_point",
    "neutral_point_of_case",
    "critical_buckling_load",
    "critical_buckling_load_inclined",
    "backward_whirl_frequency",
    "span_natural_frequencies",
    "critical_rotary_speeds",
    "rod_natural_frequencies",
    "rod_natural_frequencies_of_case",
    "torsional_stiffness",
    "stick_wind_up_time_of_case",
    "lateral_mode_spacing",
    "lateral_mode_spacing_of_case",
    "soft_string_torque_drag",
    "soft_string_torque_drag_of_case",
]

# Coefficients c of F = c (E I w²)^(1/3) for a vertical string loaded by its
# own buoyed weight w per length, by method:
_VERTICAL_BUCKLING = {
    # Lubinski (1950), "A study of the buckling of rotary drilling strings",
    # API Drilling and Production Practice: first-order (onset of) buckling
    # of a vertical string under its own weight, 1.94 (EI w²)^(1/3).
    "lubinski": 1.94,
    # Wu & Juvkam-Wold (1993), SPE Drilling & Completion 8(1): sinusoidal
    # buckling in a vertical hole, 2.55 (EI w²)^(1/3) …
    "sinusoidal": 2.55,
    # … and helical buckling, 5.55 (EI w²)^(1/3).
    "helical": 5.55,
}

# Coefficients c of F = c √(E I w sin θ / r_c) for a string lying on the low
# side of an inclined or horizontal hole, by method:
_INCLINED_BUCKLING = {
    # Dawson & Paslay (1984), "Drillpipe buckling in inclined holes", JPT
    # 36(10), 1734–1738 (SPE-11167-PA): onset of sinusoidal (lateral) buckling.
    "dawson-paslay": 2.0,
    # Chen, Lin & Cheatham (1990), "Tubing and casing buckling in horizontal
    # wells", JPT 42(2), 140–141, 191 (SPE-19176-PA): helical buckling,
    # 2√2 √(E I w / r_c), derived for θ = 90° and used with w sin θ in
    # inclined holes.
    "chen-cheatham": 2.0 * math.sqrt(2.0),
}


# --------------------------------------------------------------------------
# Input guards


def _text(value: Any, unit: str = "") -> str:
    """A value as it appears in a message, with its unit after a number."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        text = repr(float(value)) if not isinstance(value, numbers.Integral) else str(int(value))
        return f"{text} {unit}" if unit else text
    return repr(value)


def _real(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a float; ValueError unless a finite real number."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r} must be a number")
    if not math.isfinite(value):
        raise ValueError(f"{name} = {_text(value, unit)} must be finite")
    return float(value)


def _positive(name: str, value: Any, unit: str = "") -> float:
    x = _real(name, value, unit)
    if not x > 0:
        raise ValueError(f"{name} = {_text(value, unit)} must be positive")
    return x


def _non_negative(name: str, value: Any, unit: str = "") -> float:
    x = _real(name, value, unit)
    if x < 0:
        raise ValueError(f"{name} = {_text(value, unit)} must not be negative")
    return x


def _tube(od: Any, id: Any) -> tuple[float, float]:
    """Outer and inner diameter of a tube, m (0 ≤ id < od)."""
    od = _positive("od", od, "m")
    id = _non_negative("id", id, "m")
    if not id < od:
        raise ValueError(f"id = {_text(id, 'm')} must be smaller than od = {_text(od, 'm')}")
    return od, id


# --------------------------------------------------------------------------
# Section properties


def buoyancy_factor(fluid_density: float, steel_density: float = 7850.0) -> float:
    """Buoyancy factor 1 − ρ_m/ρ_s, dimensionless.

    The ratio of the buoyed (effective) weight to the weight in air of a steel
    tube immersed inside and out in the same fluid (e.g. Bourgoyne, Millheim,
    Chenevert & Young 1986, *Applied Drilling Engineering*, SPE Textbook
    Series vol. 2; the seed paper's Eq. 21).

    Args:
        fluid_density: ρ_m, kg/m³ (0 ≤ ρ_m < ρ_s).
        steel_density: ρ_s, kg/m³.
    """
    rho_m = _non_negative("fluid_density", fluid_density, "kg/m³")
    rho_s = _positive("steel_density", steel_density, "kg/m³")
    if not rho_m < rho_s:
        raise ValueError(f"fluid_density = {_text(fluid_density, 'kg/m³')} must be smaller than "
                         f"steel_density = {_text(steel_density, 'kg/m³')}")
    return 1.0 - rho_m / rho_s


def buoyed_weight_per_length(od: float, id: float, fluid_density: float = 1300.0,
                             steel_density: float = 7850.0, g: float = G) -> float:
    """Buoyed weight per length of a tube, (1 − ρ_m/ρ_s) ρ_s g π(od² − id²)/4, N/m.

    The seed paper's Eq. 21 with g (docs/model.md, deviation 1); the buoyancy
    factor as in :func:`buoyancy_factor`.

    Args:
        od, id: outer and inner diameter, m (id = 0 for a solid section).
        fluid_density: ρ_m, kg/m³.
        steel_density: ρ_s, kg/m³.
        g: gravitational acceleration, m/s².
    """
    od, id = _tube(od, id)
    g = _non_negative("g", g, "m/s²")
    area = math.pi * (od**2 - id**2) / 4.0
    return buoyancy_factor(fluid_density, steel_density) * steel_density * g * area


def bending_stiffness(od: float, id: float, youngs_modulus: float = 2.10e11) -> float:
    """Bending stiffness E I of a tube, I = π(od⁴ − id⁴)/64, N·m².

    Second moment of area of an annulus (e.g. Young & Budynas 2002, *Roark's
    Formulas for Stress and Strain*, 7th ed., McGraw-Hill).

    Args:
        od, id: outer and inner diameter, m.
        youngs_modulus: E, Pa.
    """
    od, id = _tube(od, id)
    e = _positive("youngs_modulus", youngs_modulus, "Pa")
    return e * math.pi * (od**4 - id**4) / 64.0


def lateral_mass_per_length(od: float, id: float, steel_density: float = 7850.0,
                            fluid_density: float = 0.0,
                            added_mass_coefficient: float = 1.0) -> float:
    """Mass per length that moves in lateral vibration, kg/m.

    m = ρ_s π(od² − id²)/4 + ρ_m π id²/4 + C_a ρ_m π od²/4: the steel, the
    fluid inside the bore, and the hydrodynamic added mass of the fluid
    outside, C_a times the displaced mass (C_a = 1 for a cylinder in an
    unbounded fluid; it grows in a narrow annulus). Blevins (1990),
    *Flow-Induced Vibration*, 2nd ed., Van Nostrand Reinhold (added mass of
    a cylinder); included for drill collars by Jansen (1992), "Whirl and
    chaotic motion of stabilized drill collars", SPE Drilling Engineering
    (SPE-20930).

    With ``fluid_density = 0`` (the default) this is the steel alone, ρ_s S,
    which is what the simulator's Cosserat model carries (it has no fluid
    added mass): use that to compare with simulations.

    Args:
        od, id: outer and inner diameter, m.
        steel_density: ρ_s, kg/m³.
        fluid_density: ρ_m, kg/m³ (0 for the steel alone).
        added_mass_coefficient: C_a, dimensionless.
    """
    od, id = _tube(od, id)
    rho_s = _positive("steel_density", steel_density, "kg/m³")
    rho_m = _non_negative("fluid_density", fluid_density, "kg/m³")
    c_a = _non_negative("added_mass_coefficient", added_mass_coefficient)
    quarter_pi = math.pi / 4.0
    return quarter_pi * (rho_s * (od**2 - id**2) + rho_m * id**2 + c_a * rho_m * od**2)


# --------------------------------------------------------------------------
# Neutral point


def neutral_point(wob: float, weight_per_length: float | Sequence[float],
                  lengths: Sequence[float] | None = None) -> float:
    """Distance above the bit where the effective axial force is zero, m.

    In a vertical hole the effective (buoyed) axial force at height h above
    the bit is F(h) = −WOB + ∫₀ʰ w(s) ds: the weight on bit is carried by the
    buoyed weight of the lowest sections first, and the string is in
    compression below the neutral point and in tension above it. With
    sections of lengths L_i and buoyed weights w_i counted from the bit up,
    the neutral point lies in the first section k where Σ_{i≤k} w_i L_i ≥ WOB,
    at h = Σ_{i<k} L_i + (WOB − Σ_{i<k} w_i L_i)/w_k.

    The effective force (buoyancy-factor method) is the one that governs
    buckling (Lubinski 1950, "A study of the buckling of rotary drilling
    strings", API Drilling and Production Practice, 178–214; Samuel & Kumar
    2012, "Effective force and true force: what are they?", IADC/SPE 151407);
    it is also the axial force of the simulator's model, whose distributed
    load is the buoyed weight (Eq. 21).

    Args:
        wob: weight on bit, N (≥ 0).
        weight_per_length: buoyed weight w per length, N/m: one number for a
            uniform string, or one per section, **bottom-up** (bit first).
        lengths: section lengths, m, bottom-up, one per weight; omitted for a
            uniform string, which is taken as long as needed.

    Returns:
        h, m above the bit (0 for WOB = 0).

    Raises:
        ValueError: bad input, or a WOB larger than the buoyed weight of the
            whole string (no neutral point: all of it is in compression).
    """
    wob = _non_negative("wob", wob, "N")
    if lengths is None:
        if isinstance(weight_per_length, (list, tuple, np.ndarray)):
            raise ValueError("lengths must be given with one weight_per_length per section")
        return wob / _positive("weight_per_length", weight_per_length, "N/m")
    if isinstance(weight_per_length, numbers.Real) or isinstance(lengths, numbers.Real):
        raise ValueError("weight_per_length and lengths must both be sequences (bottom-up) "
                         "when lengths is given")
    weights, lens = list(weight_per_length), list(lengths)
    if len(weights) != len(lens) or not weights:
        raise ValueError(f"weight_per_length has {len(weights)} values and lengths "
                         f"{len(lens)}: they must match, one per section, at least one")
    weights = [_positive(f"weight_per_length[{i}]", w, "N/m") for i, w in enumerate(weights)]
    lens = [_positive(f"lengths[{i}]", x, "m") for i, x in enumerate(lens)]
    below, carried = 0.0, 0.0  # height of the section's bottom, weight below it
    for w, length in zip(weights, lens):
        if carried + w * length >= wob:
            return below + (wob - carried) / w
        below += length
        carried += w * length
    raise ValueError(f"wob = {_text(wob, 'N')} exceeds the buoyed weight of the whole string, "
                     f"{carried:.6g} N: there is no neutral point (all of it is in compression)")


def neutral_point_of_case(case: Any) -> float:
    """Neutral point of a :class:`~drillstring.case.Case` at rest, m above the bit.

    :func:`neutral_point` with the case's WOB, its sections taken bottom-up
    and their buoyed weights (:func:`buoyed_weight_per_length` with the case's
    fluid, steel and g). The section lengths are the unstretched ones; the
    simulator's axial strain (~1e-5) moves the point by well under a
    millimetre per 100 m.

    Raises:
        ValueError: gravity switched off (no weight), or WOB above the
            buoyed weight of the string.
    """
    g = case.physics.g if case.physics.gravity else 0.0
    if not g > 0:
        raise ValueError("case.physics has no gravity: without weight there is no neutral point")
    up = list(reversed(case.sections))
    weights = [buoyed_weight_per_length(s.od, s.id, case.fluid.density, case.material.rho, g)
               for s in up]
    return neutral_point(case.wob, weights, [s.length for s in up])


# --------------------------------------------------------------------------
# Critical buckling loads


def critical_buckling_load(ei: float, weight_per_length: float, method: str = "lubinski") -> float:
    """Critical axial compression of a vertical string under its own weight, N.

    F = c (E I w²)^(1/3) with c by ``method``:

    - ``"lubinski"`` 1.94: onset of (first-order) buckling; Lubinski (1950),
      "A study of the buckling of rotary drilling strings", API Drilling and
      Production Practice, 178–214;
    - ``"sinusoidal"`` 2.55 and ``"helical"`` 5.55: Wu & Juvkam-Wold (1993),
      SPE Drilling & Completion 8(1), vertical-hole results.

    Args:
        ei: bending stiffness E I, N·m².
        weight_per_length: buoyed weight w, N/m.
        method: one of the above.
    """
    try:
        c = _VERTICAL_BUCKLING[method]
    except (KeyError, TypeError):
        raise ValueError(f"method = {method!r} must be one of {sorted(_VERTICAL_BUCKLING)}") from None
    ei = _positive("ei", ei, "N·m²")
    w = _positive("weight_per_length", weight_per_length, "N/m")
    return c * (ei * w**2) ** (1.0 / 3.0)


def critical_buckling_load_inclined(ei: float, weight_per_length: float, clearance: float,
                                    inclination: float, method: str = "dawson-paslay") -> float:
    """Critical axial compression of a string in an inclined or horizontal hole, N.

    F = c √(E I w sin θ / r_c), the string lying on the low side of a straight
    hole of inclination θ, with c by ``method``:

    - ``"dawson-paslay"`` c = 2: onset of sinusoidal (lateral) buckling;
      Dawson & Paslay (1984), "Drillpipe buckling in inclined holes", Journal
      of Petroleum Technology 36(10), 1734–1738 (SPE-11167-PA);
    - ``"chen-cheatham"`` c = 2√2 ≈ 2.83: helical buckling; Chen, Lin &
      Cheatham (1990), "Tubing and casing buckling in horizontal wells",
      Journal of Petroleum Technology 42(2), 140–141, 191 (SPE-19176-PA).
      Chen et al. derive it for a horizontal hole (θ = 90°, their sinusoidal
      load is Dawson–Paslay's 2√(E I w / r_c)); w sin θ in place of w is the
      usual extension to inclined holes.

    These loads come from the support of the low side of the hole, which
    vanishes as θ → 0: in a (near-)vertical hole use
    :func:`critical_buckling_load`, whose loads come from the string's own
    weight along its axis.

    Args:
        ei: bending stiffness E I, N·m².
        weight_per_length: buoyed weight w, N/m.
        clearance: radial clearance r_c = (hole diameter − od)/2, m.
        inclination: θ from vertical, **rad** (0 < θ < π; π/2 horizontal).
        method: one of the above.
    """
    try:
        c = _INCLINED_BUCKLING[method]
    except (KeyError, TypeError):
        raise ValueError(f"method = {method!r} must be one of {sorted(_INCLINED_BUCKLING)}") from None
    ei = _positive("ei", ei, "N·m²")
    w = _positive("weight_per_length", weight_per_length, "N/m")
    r_c = _positive("clearance", clearance, "m")
    theta = _real("inclination", inclination, "rad")
    if not 0.0 < theta < math.pi:
        raise ValueError(f"inclination = {_text(inclination, 'rad')} must lie in (0, π) rad "
                         "(radians from vertical; use critical_buckling_load for a vertical hole)")
    return c * math.sqrt(ei * w * math.sin(theta) / r_c)


# --------------------------------------------------------------------------
# Frequencies


def backward_whirl_frequency(rpm: float, od: float, hole_diameter: float) -> float:
    """Pure-rolling backward-whirl frequency f_bw = f_rot r_o/(r_w − r_o), Hz.

    A section rolling on the wall without slip turns its centre backwards
    around the hole at f_rot · od/(hole − od): the contact point does not
    slip, so the wall travel of the whirl, (hole − od)/2 · 2π f_bw, equals
    the surface travel of the spin, od/2 · 2π f_rot (Vandiver, Nicholson &
    Shyu 1990, "Case studies of the bending vibration and whirling motion of
    drill collars", SPE Drilling Engineering 5(4), 282–290; quoted by the
    seed paper as f_bw = f_rot r_o/(r_w − r_o), STUDIES.md).

    Args:
        rpm: rotary speed, rev/min (≥ 0; a NumPy array gives an array).
        od: outer diameter of the rolling part, m.
        hole_diameter: m (> od).
    """
    od = _positive("od", od, "m")
    hole = _positive("hole_diameter", hole_diameter, "m")
    if not hole > od:
        raise ValueError(f"od = {_text(od, 'm')} must be smaller than "
                         f"hole_diameter = {_text(hole, 'm')}")
    if isinstance(rpm, np.ndarray):
        if not (np.all(np.isfinite(rpm)) and np.all(rpm >= 0)):
            raise ValueError(f"rpm = {rpm!r} must be finite and not negative rev/min")
    else:
        _non_negative("rpm", rpm, "rev/min")
    return (rpm / 60.0) * od / (hole - od)


def span_natural_frequencies(ei: float, mass_per_length: float, span: float,
                             axial_force: float = 0.0, modes: int = 3) -> np.ndarray:
    """Lateral natural frequencies of a span between two contacts, Hz.

    A uniform Euler–Bernoulli beam pinned at both ends under a constant axial
    force T (tension positive, compression negative):

        f_n = (1/2π) (nπ/L)² √(E I / m) √(1 + T L² / (n² π² E I)),  n = 1, 2, …

    exact for pinned–pinned ends (Blevins 1979, *Formulas for Natural
    Frequency and Mode Shape*, Van Nostrand Reinhold, straight beams under
    axial load; Bokaian 1988, "Natural frequencies of beams under compressive axial
    loads", J. Sound Vib. 126(1), 49–65; Bokaian 1990, "… tensile axial
    loads", J. Sound Vib. 142(3), 481–498). Tension raises the frequencies,
    compression lowers them, and f_n reaches zero at the n-th Euler load
    T = −n² π² E I / L². Beyond it the mode is statically unstable (buckled)
    and has no real frequency: it is returned as NaN.

    In a drill string the span is the distance between two wall contacts or
    stabilizers (pinned ends are the usual model of such supports) and T is
    the effective axial force over the span, which varies with the weight of
    the span itself: take its mean.

    Args:
        ei: bending stiffness E I, N·m².
        mass_per_length: m, kg/m (steel alone to compare with the
            simulator; see :func:`lateral_mass_per_length`).
        span: L, m.
        axial_force: T, N (> 0 tension, < 0 compression).
        modes: number of modes n = 1 … modes.

    Returns:
        f_1 … f_modes, Hz, a float array.
    """
    ei = _positive("ei", ei, "N·m²")
    m = _positive("mass_per_length", mass_per_length, "kg/m")
    length = _positive("span", span, "m")
    t = _real("axial_force", axial_force, "N")
    if isinstance(modes, bool) or not isinstance(modes, numbers.Integral) or modes < 1:
        raise ValueError(f"modes = {modes!r} must be a whole number of at least 1")
    k = np.arange(1, int(modes) + 1) * math.pi / length  # wavenumbers nπ/L, 1/m
    omega2 = (ei * k**4 + t * k**2) / m  # ω_n², (rad/s)²
    # At the Euler load ω² cancels to round-off (relative to E I k⁴/m): that is zero.
    omega2 = np.where(np.abs(omega2) <= 1e-12 * ei * k**4 / m, 0.0, omega2)
    with np.errstate(invalid="ignore"):
        return np.where(omega2 >= 0, np.sqrt(np.maximum(omega2, 0.0)), np.nan) / (2 * math.pi)


def critical_rotary_speeds(ei: float, mass_per_length: float, span: float,
                           axial_force: float = 0.0, modes: int = 3) -> np.ndarray:
    """Critical rotary speeds of a span: the synchronous-whirl criterion, rpm.

    The rotary speeds at which the rotation frequency equals a lateral
    natural frequency of the span, N_n = 60 f_n with f_n from
    :func:`span_natural_frequencies`. There a mass imbalance, bent collar or
    eccentric stabilizer forces the span at its own natural frequency and it
    whirls forward synchronously, with large bending (the classical rotor
    critical speed; applied to drill collars by Vandiver, Nicholson & Shyu
    1990, "Case studies of the bending vibration and whirling motion of drill
    collars", SPE Drilling Engineering 5(4), 282–290, and Jansen 1992, "Whirl
    and chaotic motion of stabilized drill collars", SPE Drilling
    Engineering, SPE-20930).

    It says nothing about backward whirl, whose frequency follows from
    rolling (:func:`backward_whirl_frequency`), nor about excitation at
    multiples of the rotary speed (bit, blade passing). Modes past their Euler
    load are NaN.

    Args: as :func:`span_natural_frequencies`.

    Returns:
        N_1 … N_modes, rev/min, a float array.
    """
    return 60.0 * span_natural_frequencies(ei, mass_per_length, span, axial_force, modes)


# --------------------------------------------------------------------------
# Whole-string modes


def _sections(lengths: Sequence[float], ods: Sequence[float], ids: Sequence[float]) -> list[tuple[float, float, float]]:
    """(length, od, id) per section, checked; lists of one length each."""
    lengths, ods, ids = list(lengths), list(ods), list(ids)
    if not lengths or len(ods) != len(lengths) or len(ids) != len(lengths):
        raise ValueError(f"lengths, ods and ids must be non-empty and of one length "
                         f"(got {len(lengths)}, {len(ods)}, {len(ids)})")
    out = []
    for k, (length, od, id) in enumerate(zip(lengths, ods, ids)):
        out.append((_positive(f"lengths[{k}]", length, "m"), *_tube(od, id)))
    return out


def rod_natural_frequencies(lengths: Sequence[float], ods: Sequence[float], ids: Sequence[float],
                            motion: str = "axial", modes: int = 5, youngs_modulus: float = 2.10e11,
                            shear_modulus: float = 7.84e10, steel_density: float = 7850.0) -> np.ndarray:
    """Axial or torsional natural frequencies of a string of uniform sections, Hz.

    Each section is a rod, u_tt = c² u_xx with c = √(E/ρ) (axial) or √(G/ρ)
    (torsion), stiffness S = E A or G J (J = π(od⁴ − id⁴)/32); displacement (or
    twist) and force (or torque) are continuous at each joint. The top is held
    (the top drive prescribes the speed and the hook the axial position) and
    the bit end is free (a constant weight on bit and a bit torque that does
    not change with speed add no stiffness). Across a section of length ℓ,
    going up from its lower end, (u, F) ← (u cos kℓ − F sin kℓ/(S k),
    u S k sin kℓ + F cos kℓ), k = ω/c; the frequencies are the roots of u at
    the top for u = 1, F = 0 at the bit — the transfer-matrix method of wave
    propagation in rods (Graff 1975, *Wave Motion in Elastic Solids*, ch. 2)
    used for drill pipe with collars by Dareing (1984), "Drill collar length
    is a major factor in vibration control", JPT 36(4), 637–644 (SPE-11228).
    Dareing's bit-bounce critical speeds follow as N = 60 f / n for a bit
    exciting at n × the rotary speed (n = 3 for a tricone bit).

    Damping moves the simulator's frequencies from these by O(ζ²): its
    Kelvin–Voigt coefficients are the same for every section, so in a stepped
    string the damping is not proportional to the stiffness, and the fluid
    torque damps torsion viscously. Axial modes of the Table 2 string have
    ζ ≈ 2·10⁻⁴ (no visible shift), torsional ones ζ ≈ 0.02 per Hz (shifts
    up to 0.6 % at 3 Hz).

    Args:
        lengths, ods, ids: per section from the **top** down to the bit (the
            bit included as a section), m; id = 0 for a solid section.
        motion: ``"axial"`` or ``"torsional"``.
        modes: how many frequencies, the lowest first.
        youngs_modulus, shear_modulus: E, G, Pa.
        steel_density: ρ, kg/m³.

    Returns:
        f_1 … f_modes, Hz.
    """
    secs = _sections(lengths, ods, ids)
    if motion not in ("axial", "torsional"):
        raise ValueError(f"motion = {motion!r} must be 'axial' or 'torsional'")
    if isinstance(modes, bool) or not isinstance(modes, numbers.Integral) or modes < 1:
        raise ValueError(f"modes = {modes!r} must be a whole number of at least 1")
    rho = _positive("steel_density", steel_density, "kg/m³")
    if motion == "axial":
        modulus = _positive("youngs_modulus", youngs_modulus, "Pa")
        stiffness = [modulus * math.pi / 4 * (od**2 - id**2) for _, od, id in secs]
    else:
        modulus = _positive("shear_modulus", shear_modulus, "Pa")
        stiffness = [modulus * math.pi / 32 * (od**4 - id**4) for _, od, id in secs]
    speed = math.sqrt(modulus / rho)
    transit = sum(length for length, _, _ in secs) / speed  # one-way travel time, s

    def top_displacement(f: float) -> float:
        k = 2 * math.pi * f / speed
        u, force = 1.0, 0.0
        for (length, _, _), s in zip(reversed(secs), reversed(stiffness)):
            c, sn = math.cos(k * length), math.sin(k * length)
            u, force = u * c - force * sn / (s * k), u * s * k * sn + force * c
        return u

    # Roots are 1/(2 τ) apart on average; impedance jumps move them closer
    # only by a fraction of that, so a grid of 1/(40 τ) brackets each once.
    step = 1.0 / (40.0 * transit)
    found: list[float] = []
    lo, u_lo = 1e-6 * step, top_displacement(1e-6 * step)
    while len(found) < modes:
        hi = lo + step
        u_hi = top_displacement(hi)
        if u_lo * u_hi < 0:
            found.append(_brentq(top_displacement, lo, hi))
        lo, u_lo = hi, u_hi
    return np.array(found)


def _brentq(f: Any, a: float, b: float) -> float:
    from scipy.optimize import brentq

    return float(brentq(f, a, b, xtol=1e-14, rtol=1e-13))


def _case_sections(case: Any) -> tuple[list[float], list[float], list[float]]:
    sections = list(case.sections)
    return [s.length for s in sections], [s.od for s in sections], [s.id for s in sections]


def rod_natural_frequencies_of_case(case: Any, motion: str = "axial", modes: int = 5) -> np.ndarray:
    """:func:`rod_natural_frequencies` for a ``Case``'s sections and steel, Hz."""
    m = case.material
    return rod_natural_frequencies(*_case_sections(case), motion=motion, modes=modes,
                                   youngs_modulus=m.youngs_modulus, shear_modulus=m.shear_modulus,
                                   steel_density=m.rho)


def torsional_stiffness(lengths: Sequence[float], ods: Sequence[float], ids: Sequence[float],
                        shear_modulus: float = 7.84e10) -> float:
    """Static torsional stiffness of a string of sections in series, N·m/rad.

    k_t = 1 / Σ L_i/(G J_i), J_i = π(od_i⁴ − id_i⁴)/32: the torque per radian
    of twist between top and bit when the string is wound up slowly (a
    spring; over times short against the torsional travel time the string is
    a wave guide instead, :func:`rod_natural_frequencies`).

    Args:
        lengths, ods, ids: per section, m; id = 0 for a solid section.
        shear_modulus: G, Pa.
    """
    secs = _sections(lengths, ods, ids)
    modulus = _positive("shear_modulus", shear_modulus, "Pa")
    return 1.0 / sum(length / (modulus * math.pi / 32 * (od**4 - id**4)) for length, od, id in secs)


def stick_wind_up_time_of_case(case: Any) -> float:
    """Time the top drive takes to wind the string from the velocity-weakening
    bit's sliding torque to its static one, s.

    t_1 = (μ_s − μ_d) W R_b / (k_t Ω), W the WOB, R_b the hole radius at the
    bit, k_t :func:`torsional_stiffness` of the case's sections, Ω the set
    rotary speed: a stuck bit stands between t_1 and 2 t_1 (the slip before
    it overshoots the sliding torque by up to as much again; docs/whirl.md,
    tests/test_stick_slip.py). Needs a positive rotary speed.
    """
    speed = _positive("rpm", case.rpm, "rpm") * math.pi / 30
    k_t = torsional_stiffness(*_case_sections(case), shear_modulus=case.material.shear_modulus)
    return (case.bit.mu_static - case.bit.mu_dynamic) * case.wob * 0.5 * case.hole_diameter / (k_t * speed)


def lateral_mode_spacing(frequency: float, lengths: Sequence[float], ods: Sequence[float],
                         ids: Sequence[float], wob: float, fluid_density: float = 1300.0,
                         youngs_modulus: float = 2.10e11, steel_density: float = 7850.0,
                         g: float = G) -> float:
    """Spacing of a long string's lateral natural frequencies near ``frequency``, Hz.

    A hanging string carries its effective tension T(x) (the buoyed weight
    below x less the WOB); locally its lateral waves obey E I k⁴ + T k² = m ω²
    (m the steel mass per length, as in the simulator). In the phase-integral
    (WKB) approximation the n-th mode satisfies ∫ k(x, ω) dx = nπ + a phase
    that the ends and joints fix, so neighbouring modes are

        Δf = 1 / (2 ∫ ∂k/∂ω dx),   ∂k/∂ω = 2 m ω / (4 E I k³ + 2 T k),

    apart — one over twice the travel time of a lateral wave packet from top
    to bit (Bender & Orszag 1978, *Advanced Mathematical Methods for
    Scientists and Engineers*, ch. 10, the WKB eigenvalue condition). The
    joints and the compressed part near the bit shift individual modes by a
    fraction of Δf, so it is the mean spacing over several modes. For a drill
    pipe in kilometres of tension it is ≈ 1/(2 ∫ dx/√(T/m)): the pipe's
    modes lie ≈ 0.01 Hz apart, and its synchronous critical speeds
    (:func:`critical_rotary_speeds`) 60 Δf ≈ 0.5 rpm apart — every rotary
    speed is near one.

    Args:
        frequency: f, Hz (> 0).
        lengths, ods, ids: per section from the **top** down to the bit, m.
        wob: weight on bit, N (≥ 0; the string below the neutral point is in
            compression, where the formula holds as long as it is not buckled).
        fluid_density, steel_density: kg/m³ (buoyancy as :func:`buoyed_weight_per_length`).
        youngs_modulus: E, Pa.
        g: m/s².

    Returns:
        Δf, Hz.
    """
    f = _positive("frequency", frequency, "Hz")
    secs = _sections(lengths, ods, ids)
    wob = _non_negative("wob", wob, "N")
    e = _positive("youngs_modulus", youngs_modulus, "Pa")
    rho = _positive("steel_density", steel_density, "kg/m³")
    omega = 2 * math.pi * f
    tension, delay = -wob, 0.0
    for length, od, id in reversed(secs):  # from the bit up, integrating T(x)
        mass = rho * math.pi / 4 * (od**2 - id**2)
        ei = e * math.pi / 64 * (od**4 - id**4)
        w = buoyed_weight_per_length(od, id, fluid_density, rho, g)
        n = max(16, int(math.ceil(length / 0.5)))  # midpoint rule on ≤ 0.5 m cells
        t = tension + w * length * (np.arange(n) + 0.5) / n
        k = np.sqrt((-t + np.sqrt(t * t + 4 * ei * mass * omega**2)) / (2 * ei))
        delay += float(np.sum(2 * mass * omega / (4 * ei * k**3 + 2 * t * k))) * length / n
        tension += w * length
    return 1.0 / (2.0 * delay)


def lateral_mode_spacing_of_case(case: Any, frequency: float) -> float:
    """:func:`lateral_mode_spacing` for a ``Case`` (sections, WOB, fluid, steel, g), Hz."""
    m = case.material
    return lateral_mode_spacing(frequency, *_case_sections(case), wob=case.wob, fluid_density=case.fluid.density,
                                youngs_modulus=m.youngs_modulus, steel_density=m.rho,
                                g=case.physics.g if case.physics.gravity else 0.0)


# --------------------------------------------------------------------------
# Soft-string torque and drag


_TD_MODES = {"rotating": 0.0, "tripping-out": 1.0, "tripping-in": -1.0}


def soft_string_torque_drag(trajectory: Any, lengths: Sequence[float], ods: Sequence[float],
                            ids: Sequence[float], wob: float = 0.0, bit_torque: float = 0.0,
                            friction: float = 0.25, mode: str = "rotating", fluid_density: float = 1300.0,
                            steel_density: float = 7850.0, g: float = G, step: float = 1.0) -> dict[str, np.ndarray]:
    """Axial force, torque and contact force along a string in a well path:
    the soft-string model, N, N·m, N/m.

    The string is a cable lying on the wall of the hole axis (no bending
    stiffness), marched from the bit up in elements of ``step`` m
    (Johancsik, Friesen & Dawson 1984, "Torque and drag in directional wells —
    prediction and measurement", JPT 36(6), 987–992, SPE-11380-PA; here in
    the vector form of Aadnøy, Fazaelizadeh & Hareland 2010, "A 3D analytical
    model for wellbore friction", JCPT 49(10), 25–36). With t the unit
    tangent down the hole at the element's ends and ĝ = (0, 0, −1), the wall
    carries the lateral part of the other loads,

        N = |T (t_low − t_up) + w Δs ĝ_⊥|,    T_up = T_low + w Δs (ĝ·t̄) ± μ N,
        M_up = M_low + μ N r_o (rotating),

    T the effective tension (buoyed weight w; T = −WOB at the bit), + μN
    pulling out of the hole, − μN running in, 0 rotating (all friction then
    goes into torque — the model's usual assumption for rotation).

    Args:
        trajectory: a :class:`drillstring.well.Trajectory` at least as long as
            the string (its top at MD 0).
        lengths, ods, ids: sections from the **top** down to the bit, m.
        wob: weight on bit, N (negative: a pull at the bit).
        bit_torque: N·m (rotating).
        friction: μ, the sliding friction coefficient.
        mode: ``"rotating"``, ``"tripping-out"`` or ``"tripping-in"``.
        fluid_density, steel_density: kg/m³; g: m/s².
        step: element length, m.

    Returns:
        dict of arrays from the surface (index 0) to the bit: ``md`` (m),
        ``tension`` (N; ``tension[0]`` is the hook load less the blocks'),
        ``torque`` (N·m; ``torque[0]`` the surface torque), ``normal_force``
        (N/m, per element, between md[k] and md[k+1]).
    """
    secs = _sections(lengths, ods, ids)
    if mode not in _TD_MODES:
        raise ValueError(f"mode = {mode!r} must be one of {', '.join(_TD_MODES)}")
    mu = _non_negative("friction", friction)
    wob = _real("wob", wob, "N")
    torque0 = _non_negative("bit_torque", bit_torque, "N·m")
    h = _positive("step", step, "m")
    total = sum(length for length, _, _ in secs)
    if trajectory.total_depth < total * (1 - 1e-12):
        raise ValueError(f"the trajectory ({trajectory.total_depth:g} m) is shorter than the string ({total:g} m)")
    # Element boundaries: every section joint, and steps of ≤ h within.
    edges, props = [0.0], []
    top = 0.0
    for length, od, id in secs:
        n = max(1, int(math.ceil(length / h - 1e-9)))
        w = buoyed_weight_per_length(od, id, fluid_density, steel_density, g)
        edges += list(top + length * np.arange(1, n + 1) / n)
        props += [(w, od / 2.0)] * n
        top += length
    md = np.array(edges)
    _, tangent, _ = trajectory.at(np.minimum(md, trajectory.total_depth))
    sign = _TD_MODES[mode]
    n_el = md.size - 1
    tension, torque, normal = np.zeros(md.size), np.zeros(md.size), np.zeros(n_el)
    tension[-1], torque[-1] = -wob, torque0 if mode == "rotating" else 0.0
    down = np.array([0.0, 0.0, -1.0])
    for k in range(n_el - 1, -1, -1):
        w, r_o = props[k]
        ds = md[k + 1] - md[k]
        t_up, t_low = tangent[k], tangent[k + 1]
        mean = t_up + t_low
        mean /= np.linalg.norm(mean)
        weight = w * ds * down
        lateral = tension[k + 1] * (t_low - t_up) + weight - np.dot(weight, mean) * mean
        nk = float(np.linalg.norm(lateral))
        normal[k] = nk / ds
        tension[k] = tension[k + 1] + float(np.dot(weight, mean)) + sign * mu * nk
        torque[k] = torque[k + 1] + (mu * nk * r_o if mode == "rotating" else 0.0)
    return {"md": md, "tension": tension, "torque": torque, "normal_force": normal}


def soft_string_torque_drag_of_case(case: Any, friction: float | None = None, mode: str = "rotating",
                                    step: float = 1.0) -> dict[str, np.ndarray]:
    """:func:`soft_string_torque_drag` for a ``Case``: its well path, sections,
    WOB, bit torque (its law's at the case's rpm and WOB, ``Case.bit_torque_at``),
    fluid, steel and g; μ = ``friction`` or ``contact.mu_d``."""
    g = case.physics.g if case.physics.gravity else 0.0
    return soft_string_torque_drag(case.well.trajectory(case.length), *_case_sections(case), wob=case.wob,
                                   bit_torque=float(case.bit_torque_at()[0]),
                                   friction=case.contact.mu_d if friction is None else friction, mode=mode,
                                   fluid_density=case.fluid.density, steel_density=case.material.rho, g=g,
                                   step=step)
