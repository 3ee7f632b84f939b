"""One validator for the arguments of every public entry point (`simulate`,
`whirl_probe`, `operating_map`, `run_study`, `modes`): the same rules and
the same messages wherever a user passes a case, a time or a count.

Each check returns the problem as one line (``duration = '5' s must be a
positive finite number``) or None; :func:`raise_problems` raises them all
at once, under the entry point's name.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

from .case import Case

__all__ = ["check_case", "positive_number", "optional_positive_number", "count", "optional_count", "raise_problems"]


def check_case(where: str, case: Any) -> None:
    """Raises TypeError unless ``case`` is a :class:`Case`."""
    if not isinstance(case, Case):
        raise TypeError(f"{where}: case must be a drillstring.Case, not {type(case).__name__} "
                        "(load a case file with drillstring.load_case, or take a preset from drillstring.presets)")


def _real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(float(value))


def positive_number(name: str, value: Any, unit: str) -> str | None:
    """``value`` a finite number > 0 (``unit`` shown in the message)."""
    if _real(value) and float(value) > 0:
        return None
    return f"{name} = {value!r} {unit} must be a positive finite number".replace("  ", " ")


def optional_positive_number(name: str, value: Any, unit: str) -> str | None:
    """None, or a finite number > 0."""
    return None if value is None else positive_number(name, value, unit)


def count(name: str, value: Any, minimum: int = 1) -> str | None:
    """An integer ≥ ``minimum``."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool) and value >= minimum:
        return None
    return f"{name} = {value!r} must be an integer ≥ {minimum}"


def optional_count(name: str, value: Any, minimum: int = 1) -> str | None:
    """None, or an integer ≥ ``minimum``."""
    if value is None or count(name, value, minimum) is None:
        return None
    return f"{name} = {value!r} must be None or an integer ≥ {minimum}"


def raise_problems(where: str, problems: list[str | None]) -> None:
    """Raises ValueError listing every problem, one a line, under ``where``."""
    found = [p for p in problems if p]
    if found:
        raise ValueError(f"{where}:\n" + "\n".join(found))
