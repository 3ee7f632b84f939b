"""Changing a case by field path: the changes a study, a map point or the
command line's ``--set`` make to a base case (``rpm``, ``contact.mu_d``,
``stabilizers[0].od``, ``stabilizer``), applied together and validated once.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

from ..input.case import Case, Stabilizer

__all__ = ["apply_changes"]


def _set(obj: Any, changes: list[tuple[list[str | int], Any]]) -> Any:
    """A copy of `obj` with each (path, value) applied (frozen dataclasses,
    tuples). Each dataclass on the way is replaced once, with all its
    changes, so that its validation sees them together (h_min and h_max,
    say, whatever their order)."""
    direct: dict[str | int, Any] = {}
    nested: dict[str | int, list[tuple[list[str | int], Any]]] = {}
    for path, value in changes:
        if len(path) == 1:
            direct[path[0]] = value
        else:
            nested.setdefault(path[0], []).append((path[1:], value))
    heads = list(dict.fromkeys([*direct, *nested]))
    if isinstance(obj, tuple):
        items = list(obj)
        for head in heads:
            if not isinstance(head, int) or not -len(items) <= head < len(items):
                raise ValueError(f"index [{head}] is out of range (there are {len(items)})")
            item = direct.get(head, items[head])
            items[head] = _set(item, nested[head]) if head in nested else item
        return tuple(items)
    names = [f.name for f in dataclasses.fields(obj)] if dataclasses.is_dataclass(obj) else []
    for head in heads:
        if head not in names:
            raise ValueError(f"'{head}' is not a field of {type(obj).__name__} (fields: {', '.join(names)})")
    updates = {}
    for head in heads:
        item = direct.get(head, getattr(obj, head))
        updates[head] = _set(item, nested[head]) if head in nested else item
    return dataclasses.replace(obj, **updates)


def _parse_path(path: str) -> list[str | int]:
    parts: list[str | int] = []
    for token in path.split("."):
        m = re.fullmatch(r"([A-Za-z_]\w*)((?:\[\d+\])*)", token)
        if not m:
            raise ValueError(f"'{path}' is not a field path (e.g. 'contact.mu_d', 'stabilizers[0].od')")
        parts.append(m.group(1))
        parts += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return parts


def apply_changes(case: Case, changes: dict[str, Any]) -> Case:
    """The case with each change applied, validated once at the end.

    Args:
        case: the base case.
        changes: field path → value (units of the Case field: SI, rpm, kN);
            the case-file names ``operating.rpm``, ``operating.wob_kN``,
            ``operating.bit_torque`` and ``hole.diameter`` are accepted too.

    Raises:
        ValueError: naming the path that does not exist or the rule a value breaks.
    """
    from ..input.casefile import _CASE_TO_FILE

    from_file = {file_path: name for name, file_path in _CASE_TO_FILE.items()}
    parsed: list[tuple[list[str | int], Any]] = []
    for path, value in changes.items():
        try:
            path = from_file.get(path, path)  # case-file paths: operating.rpm → rpm
            if path == "stabilizer":
                if isinstance(value, dict):
                    value = Stabilizer(**value)
                parsed.append((["stabilizers"], () if value is None else (value,)))
            else:
                parsed.append((_parse_path(path), value))
        except (ValueError, TypeError) as e:
            raise ValueError(f"change {path} = {value!r}: {e}") from None
    try:
        return _set(case, parsed)
    except (ValueError, TypeError) as e:
        shown = ", ".join(f"{k} = {v!r}" for k, v in changes.items())
        raise ValueError(f"changes {shown}: {e}") from None


def describe_changes(changes: dict[str, Any]) -> str:
    """A change set in words, for tables and figure titles: ``stabilizer =
    0.231 m OD at 15 m (1 m long)``, ``stabilizer = none``, ``contact.mu_d = 0.3``."""

    def text(v: Any) -> str:
        if v is None:
            return "none"
        if isinstance(v, dict):
            v = Stabilizer(**v)
        if isinstance(v, Stabilizer):
            return f"{v.od:g} m OD at {v.distance_from_bit:g} m ({v.length:g} m long)"
        return f"{v:g}" if isinstance(v, float) else str(v)

    return ", ".join(f"{k} = {text(v)}" for k, v in changes.items())
