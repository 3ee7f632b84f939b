"""Whirl margin: how easily a cell whirls, not only whether.

Where a kick of the pure-rolling speed Ω r_o finds backward whirl at
almost every operating point, "the worst attractor" stops telling cells
apart. The whirl margin of a cell is the smallest backward kick, as a
fraction of Ω r_o, that sends the BHA into sustained backward whirl: found
by bisection on a logarithmic scale between ``low`` and ``high``, each
trial a start forked from the cell's spin-up and run until settled. It is
0 where the quiet start whirls by itself, and ``inf`` where even the
strongest kick tried (``high``) decays. The bracket [``margin_low``,
``margin_high``] says how far the bisection got: the margin is reported as
its upper end (the smallest kick seen to whirl). docs/maps.md says how it
depends on the kick's span and timing.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..input.case import Case, Kick, Run
from ..input.casefile import dumps_case, loads_case
from .engine import TRUNK, PointPlan, start_job
from .engine import trunk_job as run_trunk
from .settling import SettledStop

__all__ = ["MarginPlan", "margin_job", "is_whirl", "MARGIN_LOW", "MARGIN_HIGH", "MARGIN_STEPS"]

MARGIN_LOW = 0.01
"""Weakest kick tried by default, a fraction of Ω r_o (about 1 cm/s on the paper's collar at 100 rpm)."""
MARGIN_HIGH = 1.0
"""Strongest kick tried by default: the pure-rolling speed itself (the probe's backward start)."""
MARGIN_STEPS = 4
"""Bisection steps after the two ends: the bracket then spans (high/low)^(1/2⁴), a factor 1.33 for the defaults."""


def is_whirl(mode: str) -> bool:
    """Sustained backward whirl: what a margin trial asks of the BHA's class."""
    return mode.startswith("backward whirl")


@dataclass(frozen=True)
class MarginPlan:
    """The margin bisection of one cell: its trials, one after another, all
    forked from the cell's spin-up (``point``'s trunk)."""

    point: PointPlan
    kick_time: float
    span: tuple[float, float]
    low: float
    high: float
    steps: int
    settle: float
    window: float

    unit = "cell"
    n_jobs = 1

    @property
    def folder(self) -> Path:
        return self.point.folder

    def _trunk(self) -> str:
        """Where the trials fork at the kick time: the point's own spin-up
        when it parts there, else a spin-up of the margin's own."""
        p = self.point
        return p.path(TRUNK) if p.fork_time == self.kick_time else str(p.folder / "margin-trunk.nc")

    def files(self) -> list[tuple[str, str]]:
        """(case TOML, path) of every file the bisection may write — its own
        spin-up, the unkicked start where the point has none, and every kick
        the bisection can reach — so that results of another case there are
        refused before anything runs (the point's own starts are its plan's)."""
        p = self.point
        base, run = p.base, p.starts[0][1].run
        own = {dumps_case(c) for _, c in p.starts}
        out = [] if self._trunk() == p.path(TRUNK) else [(dumps_case(_trunk_case(base, run, self.kick_time)),
                                                          self._trunk())]
        for f in [0.0, *_fractions(self.low, self.high, self.steps)]:
            text = dumps_case(_trial_case(base, run, self.kick_time, self.span, f))
            if text not in own:
                out.append((text, _trial_path(self.folder, f)))
        return out

    def trunk_job(self, threads: int) -> None:
        return None

    def jobs(self, threads: int) -> list[tuple[Any, tuple[Any, ...]]]:
        p = self.point
        starts = {dumps_case(c): p.path(name) for name, c in p.starts}
        return [(margin_job, (dumps_case(p.base), str(p.folder), dumps_case(p.starts[0][1]), starts, self._trunk(),
                              self.kick_time, self.span, p.monitor, self.low, self.high, self.steps, self.settle,
                              self.window, threads))]


def _trunk_case(base: Case, run: Run, t_kick: float) -> Case:
    """The spin-up the trials fork from: the base case run to the kick time."""
    return replace(base, run=replace(run, duration=t_kick))


def _trial_case(base: Case, run: Run, t_kick: float, span: tuple[float, float], fraction: float) -> Case:
    """The trial with a backward kick of `fraction` Ω r_o at `t_kick` over
    `span` (m above the bit); fraction 0 is the unkicked start."""
    if fraction == 0:
        return replace(base, run=run)
    kick = Kick(t=t_kick, from_bit=span[0], to_bit=span[1], direction="backward", speed=fraction,
                speed_unit="rolling")
    return replace(base, run=run, disturbances=tuple(base.disturbances) + (kick,))


def _trial_path(folder: str | Path, fraction: float) -> str:
    return str(Path(folder) / f"margin-{fraction:.6g}.nc")


def _fractions(low: float, high: float, steps: int) -> list[float]:
    """Every kick the bisection can try: both ends and each midpoint it may
    reach in `steps` steps, computed as :func:`margin_job` computes them."""
    out = [high, low]

    def split(lo: float, hi: float, left: int) -> None:
        if left:
            mid = math.sqrt(lo * hi)
            out.append(mid)
            split(lo, mid, left - 1)
            split(mid, hi, left - 1)

    split(low, high, steps)
    return out


def _trial(base_toml: str, folder: str, run_toml: str, starts: dict[str, str], trunk: str, t_kick: float,
           span: tuple[float, float], fraction: float, monitor: SettledStop | None, settle: float, window: float,
           threads: int) -> str:
    """Runs (or reuses) the trial with a backward kick of `fraction` Ω r_o
    (a start of the point when it is one: the quiet start is the fraction
    0, the backward start the fraction 1); its class."""
    from ..running.results import open_result
    from .whirl import _analysed_from, start_row

    base, run = loads_case(base_toml), loads_case(run_toml).run
    text = dumps_case(_trial_case(base, run, t_kick, span, fraction))
    path = starts.get(text, _trial_path(folder, fraction))
    start_job(text, path, threads, trunk, monitor)
    with open_result(path) as r:
        return start_row(r, _analysed_from(r, settle, monitor), window)["mode"]


def margin_job(base_toml: str, folder: str, run_toml: str, starts: dict[str, str], trunk: str, t_kick: float,
               span: tuple[float, float], monitor: SettledStop | None, low: float, high: float, steps: int,
               settle: float, window: float, threads: int) -> dict[str, Any]:
    """The whirl margin of one cell (the unit of work sent to a pool): the
    unkicked start's class first (run as a trial ``margin-0.nc`` where the
    cell has no quiet start), the strongest kick's next, then bisection.
    Writes ``margin.json`` in the cell's folder (and reuses one made with
    the same settings).

    Returns:
        ``margin`` (fraction of Ω r_o; 0, a bracket's upper end, or inf),
        ``margin_low``, ``margin_high`` (the bracket) and ``trials``
        (fraction → class).
    """
    record = Path(folder) / "margin.json"
    asked = {"low": low, "high": high, "steps": steps, "kick_time": t_kick, "span": list(span)}
    if record.exists():
        stored = json.loads(record.read_text())
        if stored.get("asked") == asked:
            return stored
    trials: dict[str, str] = {}

    def done(margin: float, lo: float, hi: float) -> dict[str, Any]:
        out = {"asked": asked, "margin": margin, "margin_low": lo, "margin_high": hi, "trials": trials}
        record.write_text(json.dumps(out, indent=1))
        return out

    run_trunk(dumps_case(_trunk_case(loads_case(base_toml), loads_case(run_toml).run, t_kick)), trunk,
              threads)  # kept if done

    def whirls(f: float) -> bool:
        trials[f"{f:.6g}"] = _trial(base_toml, folder, run_toml, starts, trunk, t_kick, span, f, monitor, settle,
                                    window, threads)
        return is_whirl(trials[f"{f:.6g}"])

    if whirls(0.0):  # the unkicked start whirls by itself
        return done(0.0, 0.0, 0.0)
    if not whirls(high):
        return done(math.inf, high, math.inf)
    if whirls(low):
        return done(low, 0.0, low)
    lo, hi = low, high
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if whirls(mid) else (mid, hi)
    return done(hi, lo, hi)
