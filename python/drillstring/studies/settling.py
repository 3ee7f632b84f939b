"""Stop when settled: a start ends as soon as its motion has settled.

A kicked collar locks into rolling whirl within a second or two, and a quiet
start that has found its state stays in it; simulating on after that only
repeats the answer. :class:`SettledStop` is the :class:`~drillstring.running.
simulate.Monitor` that ends such a run: from its ``origin`` (the kick time)
it cuts the run into windows of ``window`` s and calls the motion settled
when, over the last ``windows`` consecutive windows and at every watched
probe,

- the whirl class (:func:`drillstring.metrics.classify_whirl`) is the same,
- the window's GRMS of a_r changes less than ``grms_tolerance`` of its
  largest value plus ``grms_floor`` (below that floor a quiet string's
  GRMS is noise, not a state),
- and, for a whirl (backward or forward), the revolution rate changes less
  than ``frequency_tolerance`` of the largest rate,

with the first of those windows starting at least ``transient`` s after the
origin (the kick's own transient is not a state). Otherwise the run goes on
to its duration, the cap. The defaults and why are in docs/maps.md
("Stopping when settled").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..analysis import metrics
from ..input.case import Case

__all__ = ["SettledStop", "default_window", "WINDOW_MIN"]

WINDOW_MIN = 1.0
"""Shortest default settle window, s: a rolling collar's orbit at 40 rpm
(1.4 Hz backward) completes at least one revolution in it."""

# Keys of Solver.take_samples() the windows are classified from.
_KEYS = ("probe_x", "probe_y", "probe_vt", "probe_slip", "probe_rpm", "probe_ar")
_WHIRLS = ("backward whirl (rolling)", "backward whirl (sliding)", "forward whirl")


def default_window(case: Case) -> float:
    """The settle window of a case, s: the longest of :data:`WINDOW_MIN` and
    the torsional round trip ``2 L/√(G/ρ)`` (6.3 s for the paper's 10 km string).

    A collar rolling on the wall drives a torsional swing of the BHA speed,
    and the whirl's GRMS and frequency follow the speed (a rolling collar's
    acceleration grows as Ω²): on the paper's string the swing repeats every
    5.1–6.5 s at 100 rpm / 70 kN and at 60 rpm / 110 kN (docs/maps.md). A
    window one swing long averages over it; shorter windows would see the
    swing itself as a motion that never settles.
    """
    return float(max(WINDOW_MIN, 2.0 * case.torsional_travel_time))


@dataclass
class SettledStop:
    """Ends a run whose motion has settled (see the module docstring).

    Args:
        origin: start of the first window, s (a kicked start's kick time).
        window: window length, s (see :func:`default_window`).
        windows: consecutive windows that must agree (≥ 2).
        transient: time after ``origin`` before the first window counted, s.
        grms_tolerance: largest relative change of the windows' GRMS.
        grms_floor: GRMS change that always counts as settled, g.
        frequency_tolerance: largest relative change of a whirl's
            revolution rate.
        probes: indices of the probes watched (default: every probe of the run).
    """

    origin: float
    window: float
    windows: int = 2
    transient: float = 2.0
    grms_tolerance: float = 0.15
    grms_floor: float = 0.02
    frequency_tolerance: float = 0.15
    probes: tuple[int, ...] | None = None
    # What the run has shown so far (filled while it runs).
    _buffer: dict[str, list[np.ndarray]] = field(default_factory=dict, init=False, repr=False, compare=False)
    _summaries: list[dict[str, Any]] = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        problems = []
        if not self.window > 0:
            problems.append(f"window = {self.window!r} s must be positive")
        if int(self.windows) != self.windows or self.windows < 2:
            problems.append(f"windows = {self.windows!r} must be an integer ≥ 2 (one window cannot agree with itself)")
        if not self.transient >= 0:
            problems.append(f"transient = {self.transient!r} s must be ≥ 0")
        for name in ("grms_tolerance", "grms_floor", "frequency_tolerance"):
            if not getattr(self, name) >= 0:
                problems.append(f"{name} = {getattr(self, name)!r} must be ≥ 0")
        if problems:
            raise ValueError("SettledStop:\n" + "\n".join(problems))

    @property
    def every(self) -> float:
        """Simulated time between verdicts, s: one window."""
        return self.window

    @property
    def lookback(self) -> float:
        """Probe samples a resumed run must see again, s: the windows compared."""
        return self.window * (self.windows + 1)

    @property
    def earliest(self) -> float:
        """The earliest instant the run can stop at, s."""
        first = self.origin + self.window * np.ceil(self.transient / self.window - 1e-12)
        return float(first + self.windows * self.window)

    def begin(self, solver: Any, history: dict[str, np.ndarray]) -> None:
        node = solver.node_properties()
        nodes = np.asarray(solver.probe_nodes, dtype=np.int64)
        chosen = range(nodes.size) if self.probes is None else self.probes
        self._columns = np.asarray(list(chosen), dtype=np.int64)
        self._clearance = np.asarray(node["clearance"], dtype=np.float64)[nodes][self._columns]
        self._radius = np.asarray(node["contact_radius"], dtype=np.float64)[nodes][self._columns]
        self._g = float(solver.case.physics.g)
        self._buffer = {k: [] for k in ("probe_time", *_KEYS)}
        self._summaries = []
        if history:
            self.update(history)
            # Windows already past, summarised again as the run first did.
            t = np.concatenate(self._buffer["probe_time"]) if self._buffer["probe_time"] else np.zeros(0)
            if t.size:
                k = np.floor((t[-1] - self.origin) / self.window + 1e-9)
                ends = [self.origin + j * self.window for j in range(int(k) - self.windows, int(k) + 1)]
                for end in ends:
                    if end - self.window >= t[0] - 1e-9 and end > self.origin:
                        self._summaries.append(self._summary(end))

    def update(self, samples: dict[str, np.ndarray]) -> None:
        t = np.asarray(samples.get("probe_time", ()), dtype=np.float64)
        if t.size == 0:
            return
        self._buffer["probe_time"].append(t)
        for k in _KEYS:
            self._buffer[k].append(np.asarray(samples[k], dtype=np.float64).reshape(t.size, -1)[:, self._columns])
        # Keep the windows compared and no more.
        t_all = np.concatenate(self._buffer["probe_time"])
        keep = t_all >= t_all[-1] - self.lookback
        if not keep.all():
            for k, parts in self._buffer.items():
                self._buffer[k] = [np.concatenate(parts)[keep]]

    def _summary(self, end: float) -> dict[str, Any]:
        """Class, GRMS and revolution rate per watched probe over [end − window, end]."""
        t = np.concatenate(self._buffer["probe_time"])
        inside = (t > end - self.window - 1e-9) & (t <= end + 1e-9)
        data = {k: np.concatenate(self._buffer[k])[inside] for k in _KEYS}
        n = int(inside.sum())
        modes, grms, rate = [], np.full(self._columns.size, np.nan), np.full(self._columns.size, np.nan)
        if n >= 16:
            dt = float(np.median(np.diff(t[inside])))
            for j in range(self._columns.size):
                ro, rc = float(self._radius[j]), float(self._clearance[j])
                state = metrics.classify_whirl(data["probe_x"][:, j], data["probe_y"][:, j], data["probe_vt"][:, j],
                                               data["probe_slip"][:, j], data["probe_rpm"][:, j], rc, dt,
                                               contact_radius=ro if ro > 0 else 1.0)
                modes.append(state.mode)
                rate[j] = state.revolution_hz
                grms[j] = float(np.sqrt(np.mean((data["probe_ar"][:, j] / self._g) ** 2)))
        return {"end": end, "start": end - self.window, "n": n, "modes": modes, "grms": grms, "rate": rate}

    def verdict(self, t: float) -> str | None:
        if t <= self.origin + 1e-9:
            return None
        self._summaries.append(self._summary(t))
        recent = [s for s in self._summaries[-self.windows:] if s["start"] >= self.origin + self.transient - 1e-9]
        if len(recent) < self.windows or any(not s["modes"] for s in recent):
            return None
        for j in range(self._columns.size):
            modes = {s["modes"][j] for s in recent}
            if len(modes) > 1:
                return None
            g = np.array([s["grms"][j] for s in recent])
            if g.max() - g.min() > self.grms_tolerance * g.max() + self.grms_floor:
                return None
            if modes.pop() in _WHIRLS:
                f = np.abs([s["rate"][j] for s in recent])
                if f.max() - f.min() > self.frequency_tolerance * f.max():
                    return None
        classes = sorted({s["modes"][j] for s in recent for j in range(self._columns.size)})
        return (f"settled at {t:g} s: {' / '.join(classes)} at the {self._columns.size} watched probes over "
                f"{self.windows} windows of {self.window:g} s (GRMS within {self.grms_tolerance:.0%} + "
                f"{self.grms_floor:g} g, revolution rate within {self.frequency_tolerance:.0%})")
