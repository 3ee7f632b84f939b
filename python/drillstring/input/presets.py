"""Named, ready-to-run cases: the strings of the seed paper's studies, a
short string for tests and teaching, and the Table 2 string in a J-shaped
and an S-shaped deviated well.

Every factory takes the operating point in user units (``rpm``, ``wob_kN``)
and any other :class:`~drillstring.case.Case` field as a keyword override,
applied as :func:`dataclasses.replace` would (unknown names raise TypeError).
Lengths and diameters are in m.

Table 2 of the seed paper (Yu et al., Petroleum Science 2026), top to bottom:

=============  ========  ======  ======  =====  ===============
section        length    OD      ID      e/r_o  element length
=============  ========  ======  ======  =====  ===============
drill pipe #1  6800 m    0.1492  0.127   0.003  5 m
drill pipe #2  2980 m    0.1270  0.109   0.003  5 m
drill collar   220 m     0.1778  0.0714  0.013  1 m
bit            0.25 m    0.2413  solid   0.013  0.25 m
=============  ========  ======  ======  =====  ===============

The element lengths are the project's choice (the paper gives none).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
from typing import Any

from .case import Case, Section, Stabilizer
from .well import Well

__all__ = [
    "DRILL_PIPE_1",
    "DRILL_PIPE_2",
    "DRILL_COLLAR",
    "BIT",
    "paper_bha",
    "uniform_pipe",
    "short_string",
    "j_well",
    "s_well",
    "J_WELL_SURVEY",
    "S_WELL_SURVEY",
    "PRESETS",
]

DRILL_PIPE_1 = Section("drill pipe #1", 6800.0, 0.1492, 0.127, 0.003, 5.0)
DRILL_PIPE_2 = Section("drill pipe #2", 2980.0, 0.1270, 0.109, 0.003, 5.0)
DRILL_COLLAR = Section("drill collar", 220.0, 0.1778, 0.0714, 0.013, 1.0)
BIT = Section("bit", 0.25, 0.2413, 0.0, 0.013, 0.25)


def _case(
    sections: list[Section],
    stabilizer: Stabilizer | None,
    rpm: float,
    wob_kN: float,
    overrides: dict[str, Any],
) -> Case:
    """Build a Case from preset values, then the user's overrides on top."""
    known = {f.name for f in fields(Case)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise TypeError(f"unknown Case field(s): {', '.join(unknown)}")
    values: dict[str, Any] = {
        "sections": tuple(sections),
        "stabilizers": () if stabilizer is None else (stabilizer,),
        "rpm": rpm,
        "wob_kN": wob_kN,
    }
    values.update(overrides)
    return Case(**values)


def paper_bha(
    rpm: float = 100.0,
    wob_kN: float = 70.0,
    stabilizer: Stabilizer | None = None,
    **overrides: Any,
) -> Case:
    """The Table 2 string (studies S2–S7): 10 000.25 m in total.

    Args:
        rpm: top-drive speed, rev/min.
        wob_kN: weight on bit, kN.
        stabilizer: an optional stabilizer (e.g. ``Stabilizer(15.0, 1.0,
            0.239)``: centre 15 m above the bit, 1 m long, OD 0.239 m).
        **overrides: any other Case field (``hole_diameter``, ``contact``,
            ``numerics``, ...).

    Returns:
        The validated Case; drill pipe #1, drill pipe #2, collar and bit.
    """
    sections = [DRILL_PIPE_1, DRILL_PIPE_2, DRILL_COLLAR, BIT]
    return _case(sections, stabilizer, rpm, wob_kN, overrides)


def uniform_pipe(rpm: float = 40.0, wob_kN: float = 50.0, **overrides: Any) -> Case:
    """Study S1: 10 000 m of 0.127/0.109 m drill pipe over the 0.25 m bit.

    The pipe has e = 0.003 r_o and 5 m elements. The 0.25 m full-gauge bit of
    Table 2 (OD 0.2413 m, solid) is added below the pipe so that the bit-end
    condition matches the paper's full-gauge bit, which is held on the hole
    axis; the string is therefore 10 000.25 m long.

    Args:
        rpm: top-drive speed, rev/min.
        wob_kN: weight on bit, kN.
        **overrides: any other Case field.

    Returns:
        The validated Case.
    """
    pipe = Section("drill pipe", 10000.0, 0.1270, 0.109, 0.003, 5.0)
    return _case([pipe, BIT], None, rpm, wob_kN, overrides)


def short_string(
    rpm: float = 100.0,
    wob_kN: float = 70.0,
    stabilizer: Stabilizer | None = None,
    pipe_length: float = 300.0,
    collar_length: float = 100.0,
    **overrides: Any,
) -> Case:
    """A short string for fast tests and teaching: pipe #2 over collar over bit.

    With the defaults, 300 m of drill pipe #2 (0.127/0.109 m, 5 m elements)
    over 100 m of collar (0.1778/0.0714 m, 1 m elements) over the Table 2
    bit: 400.25 m, a few hundred nodes. At 70 kN the neutral point lies in
    the collar, whose buoyed weight is about 134 kN per 100 m.

    Args:
        rpm: top-drive speed, rev/min.
        wob_kN: weight on bit, kN.
        stabilizer: an optional stabilizer on the collar.
        pipe_length: length of the drill pipe, m.
        collar_length: length of the collar, m.
        **overrides: any other Case field.

    Returns:
        The validated Case.
    """
    pipe = Section("drill pipe #2", pipe_length, 0.1270, 0.109, 0.003, 5.0)
    collar = Section("drill collar", collar_length, 0.1778, 0.0714, 0.013, 1.0)
    return _case([pipe, collar, BIT], stabilizer, rpm, wob_kN, overrides)


J_WELL_SURVEY = ((0.0, 0.0, 0.0), (3000.0, 0.0, 0.0), (4000.0, 30.0, 120.0), (10100.0, 30.0, 120.0))
"""Build-and-hold (J) well for the Table 2 string: vertical to 3000 m, built
at 0.9°/30 m to 30° at 4000 m towards azimuth 120°, then held; stations MD
m, inclination and azimuth deg."""

S_WELL_SURVEY = ((0.0, 0.0, 0.0), (2000.0, 0.0, 0.0), (3000.0, 30.0, 120.0), (6000.0, 30.0, 120.0),
                 (7500.0, 0.0, 120.0), (10100.0, 0.0, 120.0))
"""S-shaped well for the Table 2 string: vertical to 2000 m, built at
0.9°/30 m to 30° at 3000 m towards azimuth 120°, held to 6000 m, dropped at
0.6°/30 m back to vertical at 7500 m, vertical to TD."""


def j_well(rpm: float = 100.0, wob_kN: float = 70.0, stabilizer: Stabilizer | None = None,
           **overrides: Any) -> Case:
    """The Table 2 string in the build-and-hold well :data:`J_WELL_SURVEY`:
    the collar lies on the low side of the 30° tangent section. Arguments as
    :func:`paper_bha`."""
    return paper_bha(rpm, wob_kN, stabilizer, **{"well": Well(J_WELL_SURVEY), **overrides})


def s_well(rpm: float = 100.0, wob_kN: float = 70.0, stabilizer: Stabilizer | None = None,
           **overrides: Any) -> Case:
    """The Table 2 string in the S-shaped well :data:`S_WELL_SURVEY`: the
    pipe lies on the low side of the tangent and against the walls of both
    bends; the collar hangs in the vertical bottom section. Arguments as
    :func:`paper_bha`."""
    return paper_bha(rpm, wob_kN, stabilizer, **{"well": Well(S_WELL_SURVEY), **overrides})


PRESETS: dict[str, Callable[..., Case]] = {
    "paper-bha": paper_bha,
    "uniform-pipe": uniform_pipe,
    "short-string": short_string,
    "j-well": j_well,
    "s-well": s_well,
}
"""Preset name (as used on the command line) → factory."""

DESCRIPTIONS: dict[str, str] = {
    "paper-bha": "The paper's Table 2 string (studies S2–S7): two drill pipes over 220 m of collar and the bit, "
                 "in a vertical 241.3 mm hole.",
    "uniform-pipe": "Study S1: 10 000 m of 127/109 mm drill pipe over the Table 2 bit, vertical hole.",
    "short-string": "A short string for fast tests and teaching: 300 m of drill pipe #2 over 100 m of collar "
                    "over the bit.",
    "j-well": "The Table 2 string in a build-and-hold well: vertical to 3000 m, built at 0.9°/30 m to 30° "
              "at 4000 m, then held to TD.",
    "s-well": "The Table 2 string in an S-shaped well: built to 30° at 3000 m, held to 6000 m, back to "
              "vertical at 7500 m.",
}
"""One plain sentence per preset, for the command line's ``presets`` list."""
