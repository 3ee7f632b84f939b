"""The well path: a directional survey and its minimum-curvature trajectory.

A survey is a list of stations of measured depth MD (m), inclination I from
vertical and azimuth A from north, clockwise (degrees). Between two stations
the hole axis is the circular arc that leaves the upper station along its
tangent and reaches the lower one along its own — the minimum-curvature
method (Sawaryn & Thorogood 2005, "A compendium of directional calculations
based on the minimum curvature method", SPE Drilling & Completion 20(1),
24–36, SPE-84246; the industry standard, ISCWSA). :class:`Trajectory`
evaluates that arc at any MD: position, unit tangent and curvature vector.

Frame: the simulator's inertial frame, X east, Y north, Z up, the top of the
string at the origin; the tangent of a station is
t = (sin I sin A, sin I cos A, −cos I) (pointing down the hole) and
TVD = −Z. A survey that starts below MD 0 is extended straight up to MD 0
along its first station's tangent; a survey whose first station is at MD 0
starts there.

:class:`Well` is the ``[well]`` table of a case file: the survey (inline, or
``survey_file`` a CSV with MD / INC / AZI columns, read into the survey when
the file is loaded). A case without a well is the vertical hole.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Well", "Trajectory", "read_survey_csv", "survey_problems", "DLS_COURSE"]

DLS_COURSE = 30.0  # m: dogleg severity is quoted in degrees per 30 m


@dataclass(frozen=True)
class Well:
    """A well path from a directional survey (a case file's ``[well]``, whose
    ``survey_file = "path.csv"`` is read into ``survey`` on loading).

    Attributes:
        survey: stations (MD m, inclination deg, azimuth deg), MD increasing;
            ``()`` is the vertical hole.
        hole: stretches of hole of their own diameter (a casing above the
            open hole, a washout, an under-reamed part): (top MD m, bottom MD
            m, diameter m) each, in order, not overlapping, MD along the
            undeformed string from the surface; elsewhere the case's
            ``hole_diameter`` applies.
    """

    survey: tuple[tuple[float, float, float], ...] = field(
        default=(), metadata={"kind": "stations", "unit": "m, deg, deg"})
    hole: tuple[tuple[float, float, float], ...] = field(
        default=(), metadata={"kind": "stations", "unit": "m, m, m"})

    def __post_init__(self) -> None:
        for name in ("survey", "hole"):
            value = getattr(self, name)
            if isinstance(value, (list, tuple, np.ndarray)):
                rows = [tuple(float(v) if _is_number(v) else v for v in s) if isinstance(s, (list, tuple, np.ndarray))
                        else s for s in value]
                object.__setattr__(self, name, tuple(rows))

    @classmethod
    def from_csv(cls, path: str | Path) -> Well:
        """A Well from a survey CSV (:func:`read_survey_csv`)."""
        return cls(tuple(tuple(row) for row in read_survey_csv(path).tolist()))

    def hole_diameter_at(self, md: Any, default: float) -> np.ndarray:
        """Hole diameter (m) at measured depths ``md`` (m along the string from
        the surface): the interval's inside one, ``default`` elsewhere."""
        md = np.asarray(md, dtype=float)
        out = np.full(md.shape, float(default))
        for top, bottom, diameter in self.hole:
            out[(md > top) & (md < bottom)] = diameter
        return out

    def diameters_over(self, top: float, bottom: float, default: float) -> list[float]:
        """The hole diameters (m) that apply somewhere between MD ``top`` and
        ``bottom`` (m): those of the intervals overlapping it, and ``default``
        unless the intervals cover all of it."""
        found, covered = [], 0.0
        for a, b, diameter in self.hole:
            overlap = min(b, bottom) - max(a, top)
            if overlap > 0:
                found.append(float(diameter))
                covered += overlap
        if covered < (bottom - top) * (1 - 1e-12):
            found.append(float(default))
        return found

    def stations(self) -> np.ndarray:
        """The survey as an (n, 3) array (MD m, I deg, A deg)."""
        return np.array(self.survey, dtype=float).reshape(-1, 3)

    @property
    def is_vertical(self) -> bool:
        """True when the survey is empty or every station has I = 0."""
        return all(float(s[1]) == 0.0 for s in self.survey)

    def trajectory(self, length: float) -> Trajectory:
        """The hole axis for a string of ``length`` m (a vertical survey, or
        none, gives the vertical hole down to ``length``)."""
        if not self.survey:
            return Trajectory([[0.0, 0.0, 0.0], [length, 0.0, 0.0]])
        return Trajectory(self.stations())


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)


def read_survey_csv(path: str | Path) -> np.ndarray:
    """A survey from CSV: a header with MD, INC and AZI columns (names in any
    case, e.g. ``md_m``, ``Inc``, ``azi_deg``; MD in m, angles in degrees),
    ``#`` comments. Returns the (n, 3) array; errors name the row."""
    path = Path(path)
    try:
        lines = [ln for ln in path.read_text(encoding="utf-8-sig").splitlines()
                 if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as err:
        raise ValueError(f"{path}: cannot read the survey ({err.strerror or err})") from None
    rows = list(csv.reader(lines, skipinitialspace=True))
    if not rows:
        raise ValueError(f"{path}: the survey file is empty")
    header = [h.strip().lower() for h in rows[0]]
    picks = []
    for key in ("md", "inc", "azi"):
        hits = [i for i, h in enumerate(header) if h == key or h.startswith(key + "_") or h.startswith(key)]
        if len(hits) != 1:
            raise ValueError(f"{path}: the header {rows[0]!r} must have exactly one {key.upper()} column")
        picks.append(hits[0])
    if any(h.startswith("md") and "ft" in h for h in header):
        raise ValueError(f"{path}: MD must be in m (got a column in ft: {rows[0]!r})")
    out, problems = [], []
    for k, row in enumerate(rows[1:], start=2):
        try:
            out.append([float(row[i]) for i in picks])
        except (ValueError, IndexError):
            problems.append(f"{path}: line {k} of the data, {row!r}: MD, INC and AZI must be numbers")
    if problems:
        raise ValueError("\n".join(problems))
    return np.array(out, dtype=float).reshape(-1, 3)


def survey_problems(stations: np.ndarray, where: str = "well.survey") -> list[str]:
    """Every problem of a survey array, one a line, naming the station."""
    problems = []
    if stations.ndim != 2 or stations.shape[1] != 3:
        return [f"{where} must be a list of [MD, inclination, azimuth] stations"]
    if stations.shape[0] < 1:
        return [f"{where} must hold at least one station"]
    for k, (md, inc, azi) in enumerate(stations):
        if not all(math.isfinite(v) for v in (md, inc, azi)):
            problems.append(f"{where}[{k}] = {list(map(float, (md, inc, azi)))} must be finite numbers")
            continue
        if md < 0:
            problems.append(f"{where}[{k}]: MD = {md:g} m must not be negative")
        if not 0.0 <= inc <= 180.0:
            problems.append(f"{where}[{k}]: inclination = {inc:g}° must lie in 0–180°")
        if not 0.0 <= azi <= 360.0:
            problems.append(f"{where}[{k}]: azimuth = {azi:g}° must lie in 0–360°")
        if k and not md > stations[k - 1, 0]:
            problems.append(f"{where}[{k}]: MD = {md:g} m must exceed the previous station's "
                            f"{stations[k - 1, 0]:g} m (MD increases down the survey)")
    return problems


def _tangent(inc_deg: np.ndarray, azi_deg: np.ndarray) -> np.ndarray:
    i, a = np.radians(inc_deg), np.radians(azi_deg)
    return np.stack([np.sin(i) * np.sin(a), np.sin(i) * np.cos(a), -np.cos(i)], axis=-1)


class Trajectory:
    """The minimum-curvature hole axis of a survey (module docstring).

    Args:
        stations: (n, 3) array of MD (m), inclination and azimuth (deg),
            valid by :func:`survey_problems`.
    """

    def __init__(self, stations: Any) -> None:
        st = np.array(stations, dtype=float).reshape(-1, 3)
        problems = survey_problems(st)
        if problems:
            raise ValueError("\n".join(problems))
        if st[0, 0] > 0:  # straight up to the surface along the first tangent
            st = np.vstack([[0.0, st[0, 1], st[0, 2]], st])
        self.md = st[:, 0].copy()
        self.inclination = st[:, 1].copy()
        self.azimuth = st[:, 2].copy()
        t = _tangent(self.inclination, self.azimuth)
        self._t = t
        n = self.md.size
        self.dogleg = np.zeros(max(n - 1, 0))  # rad per interval
        self.position = np.zeros((n, 3))
        for k in range(n - 1):
            c = float(np.clip(np.dot(t[k], t[k + 1]), -1.0, 1.0))
            beta = math.acos(c)
            self.dogleg[k] = beta
            # Ratio factor 2/β tan(β/2) → 1 as β → 0 (series below 1e-6 rad).
            rf = 1.0 + beta * beta / 12.0 if beta < 1e-6 else 2.0 / beta * math.tan(beta / 2.0)
            self.position[k + 1] = self.position[k] + 0.5 * (self.md[k + 1] - self.md[k]) * rf * (t[k] + t[k + 1])

    @property
    def total_depth(self) -> float:
        """MD of the last station, m."""
        return float(self.md[-1])

    def dogleg_severity(self) -> np.ndarray:
        """Dogleg severity of each survey interval, degrees per 30 m."""
        return np.degrees(self.dogleg) * DLS_COURSE / np.diff(self.md)

    def curvature(self) -> np.ndarray:
        """Curvature of each survey interval's arc, 1/m."""
        return self.dogleg / np.diff(self.md)

    def at(self, md: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), unit tangent and curvature vector (1/m, towards the
        centre of the bend) of the hole axis at measured depths ``md`` (m,
        within 0 … total depth); arrays of shape (k, 3)."""
        s = np.atleast_1d(np.asarray(md, dtype=float))
        if np.any(s < -1e-9) or np.any(s > self.md[-1] * (1 + 1e-12) + 1e-9):
            raise ValueError(f"md must lie within 0 … {self.md[-1]:g} m (the survey's extent)")
        k = np.clip(np.searchsorted(self.md, s, side="right") - 1, 0, max(self.md.size - 2, 0))
        pos, tan, curv = np.zeros((s.size, 3)), np.zeros((s.size, 3)), np.zeros((s.size, 3))
        if self.md.size == 1:  # a single station at MD 0: a straight hole
            tan[:] = self._t[0]
            pos[:] = s[:, None] * self._t[0]
            return pos, tan, curv
        for j, (sj, kj) in enumerate(zip(s, k)):
            t1, t2 = self._t[kj], self._t[kj + 1]
            length = self.md[kj + 1] - self.md[kj]
            beta = self.dogleg[kj]
            u = sj - self.md[kj]
            if beta < 1e-9:
                pos[j] = self.position[kj] + u * t1
                tan[j] = t1
                continue
            radius = length / beta
            normal = (t2 - math.cos(beta) * t1) / math.sin(beta)  # ⟂ t1, in the bend's plane
            phi = u / radius
            pos[j] = self.position[kj] + radius * (math.sin(phi) * t1 + (1 - math.cos(phi)) * normal)
            tan[j] = math.cos(phi) * t1 + math.sin(phi) * normal
            curv[j] = (-math.sin(phi) * t1 + math.cos(phi) * normal) / radius
        return pos, tan, curv

    def inclination_at(self, md: Any) -> np.ndarray:
        """Inclination of the hole axis from vertical at measured depths
        ``md`` (m), degrees, shape (k,)."""
        _, tangent, _ = self.at(md)
        return np.degrees(np.arccos(np.clip(-tangent[:, 2], -1.0, 1.0)))

    def summary(self) -> dict[str, float]:
        """Total depth (m), TVD (m), horizontal displacement (m), largest
        inclination (deg) and largest dogleg severity (deg/30 m)."""
        end = self.position[-1]
        dls = self.dogleg_severity()
        return {"total_depth": self.total_depth, "tvd": float(-end[2]),
                "horizontal_displacement": float(math.hypot(end[0], end[1])),
                "max_inclination": float(np.max(self.inclination)),
                "max_dogleg_severity": float(np.max(dls)) if dls.size else 0.0}
