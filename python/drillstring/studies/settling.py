"""Stop when settled: a start ends as soon as its motion has settled.

A kicked collar locks into rolling whirl within a second or two, and a quiet
start that has found its state stays in it; simulating on after that only
repeats the answer. :class:`SettledStop` is the :class:`~drillstring.running.
simulate.Monitor` that ends such a run: from its ``origin`` (the kick time)
it cuts the run into windows of ``window`` s and calls the motion settled
when, at every watched probe, the last ``windows`` windows agree — or,
for a motion that swings with a period of two windows, the last ``windows``
swings agree window by window (``periods``):

- the whirl class (:func:`drillstring.metrics.classify_whirl`) is the same,
- the window's GRMS of a_r changes less than ``grms_tolerance`` of its
  largest value plus ``grms_floor`` (below that floor a quiet string's
  GRMS is noise, not a state),
- and, for a whirl (backward or forward), the revolution rate changes less
  than ``frequency_tolerance`` of the largest rate;

with the first of those windows starting at least ``transient`` s after the
origin (the kick's own transient is not a state); and, where no watched
probe whirls, when the BHA's lateral speed has not grown by more than
``growth_tolerance`` per window since the window a swing before (a quiet
state that is slowly unstable shows in its lateral speed long before its
GRMS, which is step noise until the whirl breaks out). Otherwise the run
goes on to its duration, the cap, and says why it had not settled. The
defaults and why are in docs/maps.md ("Stopping when settled").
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
        windows: consecutive windows (or swings) that must agree (≥ 2).
        transient: time after ``origin`` before the first window counted, s.
        grms_tolerance: largest relative change of the windows' GRMS.
        grms_floor: GRMS change that always counts as settled, g.
        frequency_tolerance: largest relative change of a whirl's
            revolution rate.
        growth_tolerance: where no watched probe whirls, largest growth per
            window of the lateral speed (RMS over the window and the
            probes) between the last window and the one a swing (the
            longest of ``periods``) before it.
        speed_floor: lateral speed below which a quiet BHA's growth is
            not counted, m/s (a tenth of a millimetre a second: a centred
            collar's round-off is not a state).
        periods: the motion's periods, in windows, that the comparison
            tries: 1 (steady from window to window) and 2 (a swing two
            windows long, compared window by window with the swing before:
            the string's fundamental torsional mode, period 4 L/c, is two
            default windows long).
        probes: indices of the probes watched (default: every probe of the run).
    """

    origin: float
    window: float
    windows: int = 2
    transient: float = 2.0
    grms_tolerance: float = 0.15
    grms_floor: float = 0.02
    frequency_tolerance: float = 0.15
    growth_tolerance: float = 0.05
    speed_floor: float = 1e-4
    periods: tuple[int, ...] = (1, 2)
    probes: tuple[int, ...] | None = None
    # What the run has shown so far (filled while it runs).
    _buffer: dict[str, list[np.ndarray]] = field(default_factory=dict, init=False, repr=False, compare=False)
    _summaries: list[dict[str, Any]] = field(default_factory=list, init=False, repr=False, compare=False)
    objection: str | None = field(default=None, init=False, repr=False, compare=False)
    """Why the last verdict found the motion not settled (None before the first)."""

    def __post_init__(self) -> None:
        problems = []
        if not self.window > 0:
            problems.append(f"window = {self.window!r} s must be positive")
        if int(self.windows) != self.windows or self.windows < 2:
            problems.append(f"windows = {self.windows!r} must be an integer ≥ 2 (one window cannot agree with itself)")
        if not self.transient >= 0:
            problems.append(f"transient = {self.transient!r} s must be ≥ 0")
        for name in ("grms_tolerance", "grms_floor", "frequency_tolerance", "growth_tolerance", "speed_floor"):
            if not getattr(self, name) >= 0:
                problems.append(f"{name} = {getattr(self, name)!r} must be ≥ 0")
        periods = tuple(self.periods)
        if not periods or any(not isinstance(k, (int, np.integer)) or isinstance(k, bool) or k < 1 for k in periods):
            problems.append(f"periods = {self.periods!r} must be whole numbers of windows ≥ 1")
        if problems:
            raise ValueError("SettledStop:\n" + "\n".join(problems))
        self.periods = tuple(sorted({int(k) for k in periods}))

    @property
    def every(self) -> float:
        """Simulated time between verdicts, s: one window."""
        return self.window

    @property
    def _swing(self) -> int:
        """Windows between the two compared for growth: the longest period."""
        return max(self.periods)

    @property
    def _kept(self) -> int:
        """Windows a verdict may look at: the longest period's swings, or the growth's reference."""
        return max(self._swing * self.windows, self._swing + 1)

    @property
    def lookback(self) -> float:
        """Probe samples a resumed run must see again, s: the windows compared."""
        return self.window * (self._kept + 1)

    @property
    def earliest(self) -> float:
        """The earliest instant the run can stop at, s: a whirl settled over
        the shortest period's windows after the transient (a quiet BHA also
        needs the window a swing before the last: not before
        ``origin + window·(max(periods) + 1)``)."""
        first = int(np.ceil(self.transient / self.window - 1e-12))  # windows left out as the transient
        return float(self.origin + self.window * (first + min(self.periods) * self.windows))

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
        self.objection = None
        if history:
            self.update(history)
            # Windows already past, summarised again as the run first did: up
            # to the last instant at or before the checkpoint (solver.t; the
            # last sample may lie just before an instant off the sample grid).
            t = np.concatenate(self._buffer["probe_time"]) if self._buffer["probe_time"] else np.zeros(0)
            if t.size:
                k = np.floor((float(solver.t) - self.origin) / self.window + 1e-9)
                ends = [self.origin + j * self.window for j in range(int(k) - self._kept, int(k) + 1)]
                # A window is whole if no sample of it precedes the history's first.
                spacing = float(np.median(np.diff(t))) if t.size > 1 else 0.0
                for end in ends:
                    if end - self.window >= t[0] - spacing - 1e-9 and end > self.origin:
                        self._summaries.append(self._summary(end))
                if self._summaries:
                    self._judge()  # the last verdict's objection, as the run first had it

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
        """Class, GRMS, revolution rate and mean-square lateral speed per
        watched probe over [end − window, end]."""
        t = np.concatenate(self._buffer["probe_time"])
        inside = (t > end - self.window - 1e-9) & (t <= end + 1e-9)
        data = {k: np.concatenate(self._buffer[k])[inside] for k in _KEYS}
        n = int(inside.sum())
        modes, grms, rate = [], np.full(self._columns.size, np.nan), np.full(self._columns.size, np.nan)
        speed2 = np.full(self._columns.size, np.nan)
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
                vx, vy = np.gradient(data["probe_x"][:, j], dt), np.gradient(data["probe_y"][:, j], dt)
                speed2[j] = float(np.mean(vx**2 + vy**2))
        return {"end": end, "start": end - self.window, "n": n, "modes": modes, "grms": grms, "rate": rate,
                "speed2": speed2}

    def _disagreement(self, group: list[dict[str, Any]], period: int) -> str | None:
        """Why the windows of `group` (``windows`` swings of `period`
        windows each) do not agree phase by phase, or None if they do."""
        for phase in range(period):
            same = group[phase::period]
            for j in range(self._columns.size):
                modes = [s["modes"][j] for s in same]
                if len(set(modes)) > 1:
                    return f"probe {self._columns[j]}'s class changes ({' → '.join(dict.fromkeys(modes))})"
                g = np.array([s["grms"][j] for s in same])
                if g.max() - g.min() > self.grms_tolerance * g.max() + self.grms_floor:
                    return f"probe {self._columns[j]}'s GRMS changes ({g.min():.3g} … {g.max():.3g} g)"
                if modes[0] in _WHIRLS:
                    f = np.abs([s["rate"][j] for s in same])
                    if f.max() - f.min() > self.frequency_tolerance * f.max():
                        return f"probe {self._columns[j]}'s revolution rate changes ({f.min():.3g} … {f.max():.3g} Hz)"
        return None

    def _growth(self) -> float:
        """Growth per window of a quiet BHA's lateral speed (RMS over the
        last window and the watched probes) against the window a swing
        before; 0 where a probe whirls (its GRMS and rate tell), NaN before
        that window exists."""
        last, m = self._summaries[-1], self._swing
        if any(mode in _WHIRLS for mode in last["modes"]):
            return 0.0
        before = [s for s in self._summaries[:-1] if abs(s["end"] - (last["end"] - m * self.window)) < 1e-6]
        if not before or before[0]["start"] < self.origin - 1e-9 or not before[0]["modes"]:
            return float("nan")
        now, then = np.mean(last["speed2"]), np.mean(before[0]["speed2"])
        if not np.sqrt(now) > self.speed_floor:
            return 0.0
        if not then > 0:
            return float("inf")  # from standstill
        return float((now / then) ** (0.5 / m) - 1.0)

    def verdict(self, t: float) -> str | None:
        if t <= self.origin + 1e-9:
            return None
        self._summaries.append(self._summary(t))
        return self._judge()

    def _judge(self) -> str | None:
        """The verdict on the windows summarised so far (sets ``objection``)."""
        t = self._summaries[-1]["end"]
        eligible = [s for s in self._summaries if s["start"] >= self.origin + self.transient - 1e-9]
        settled, reasons = None, []  # the period that agrees; why each shorter one does not
        for period in self.periods:
            n = period * self.windows
            group = eligible[-n:]
            if len(group) < n or any(not s["modes"] for s in group):
                reasons.append(f"fewer than {n} windows of samples after the transient")
                continue
            why = self._disagreement(group, period)
            if why is None:
                settled = period
                break
            reasons.append(why)
        objection = reasons[0] if reasons else None  # the steady comparison's reason says most
        if settled is not None:
            growth = self._growth()
            if np.isnan(growth):
                settled, objection = None, "no window a swing before the last yet"
            elif growth > self.growth_tolerance:
                settled = None
                rate = "from standstill" if growth == np.inf else f"{growth:.0%} a window"
                objection = f"the quiet BHA's lateral speed grows {rate} (more than {self.growth_tolerance:.0%})"
        self.objection = objection if settled is None else None
        if settled is None:
            return None
        classes = sorted({s["modes"][j] for s in self._summaries[-settled * self.windows:]
                          for j in range(self._columns.size)})
        how = (f"{self.windows} windows of {self.window:g} s" if settled == 1 else
               f"{self.windows} swings of {settled} windows of {self.window:g} s, window by window")
        return (f"settled at {t:g} s: {' / '.join(classes)} at the {self._columns.size} watched probes over "
                f"{how} (GRMS within {self.grms_tolerance:.0%} + {self.grms_floor:g} g, revolution rate within "
                f"{self.frequency_tolerance:.0%}, a quiet BHA's lateral speed growing less than "
                f"{self.growth_tolerance:.0%} a window)")
