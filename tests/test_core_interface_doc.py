"""docs/core-interface.md lists the core's parameters as the core declares them.

The parameter table between the markers is generated from
``drillstring._core.parameters()`` (the ``settings!`` tables of
rust/model/params.rs and rust/simulation.rs): key, unit, default and meaning
are written once, in the core. ``python tests/test_core_interface_doc.py``
rewrites the table after a change there; the test fails until it is rewritten.
"""

from __future__ import annotations

import sys
from pathlib import Path

import drillstring as ds
from drillstring import _core

DOC = Path(__file__).resolve().parents[1] / "docs" / "core-interface.md"
BEGIN = "<!-- parameters: generated from _core.parameters() by tests/test_core_interface_doc.py -->"
END = "<!-- end of generated parameters -->"


def _shown(default: object) -> str:
    """A default as the table writes it (TOML-like)."""
    if isinstance(default, str):
        return f'"{default}"'
    if isinstance(default, bool):
        return str(default).lower()
    if isinstance(default, float):
        return f"{default:g}"
    return str(default)


def table() -> str:
    """The Markdown table of the core's settings."""
    rows = ["| key | unit | default | meaning |", "|---|---|---|---|"]
    for p in _core.parameters():
        unit = "–" if p["unit"] == "" else p["unit"]
        rows.append(f"| `{p['key']}` | {unit} | {_shown(p['default'])} | {p['doc']} |")
    return "\n".join(rows)


def rewritten(text: str) -> str:
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{table()}\n{END}{tail}"


def test_doc_table_is_the_cores():
    """The documented parameters are exactly the core's, with its units and
    defaults (no second copy to drift)."""
    text = DOC.read_text()
    assert BEGIN in text and END in text, "markers of the generated table"
    assert text == rewritten(text), "docs/core-interface.md is stale: run python tests/test_core_interface_doc.py"


def test_case_hands_over_every_core_parameter():
    """Case.to_core sends every core parameter under its core name, plus the
    grid-side hole diameter and the disturbance lists, and nothing else
    (except the settings of a Solver rather than of a case,
    solver.SOLVER_SETTINGS); a default case sends the core's own defaults."""
    keys = {p["key"] for p in _core.parameters()} - set(ds.solver.SOLVER_SETTINGS)
    case = ds.presets.paper_bha()
    _, params = case.to_core()
    assert set(params) == keys | {"hole_diameter", "kicks", "pushes"}
    defaults = {p["key"]: p["default"] for p in _core.parameters() if p["key"] in keys}
    _, params = ds.Case(sections=case.sections).to_core()
    # Exact: rpm 100 and 70 kN convert back to the core's rad/s and N bit for bit.
    assert {k: params[k] for k in keys} == defaults


if __name__ == "__main__":
    DOC.write_text(rewritten(DOC.read_text()))
    print(f"rewrote the parameter table of {DOC}", file=sys.stderr)
