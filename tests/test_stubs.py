"""The type stubs of the compiled core (python/drillstring/_core.pyi) match
the module that is built: the same public names, properties where the core
has getters and methods where it has methods, with the same parameters (a
stubtest for the few things a pyo3 class exposes)."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import drillstring
from drillstring import _core

STUB = Path(drillstring.__file__).with_name("_core.pyi")


def _stub_classes() -> dict[str, dict[str, ast.AST]]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    out: dict[str, dict[str, ast.AST]] = {"<module>": {}}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            out[node.name] = {n.name if not isinstance(n, ast.AnnAssign) else n.target.id: n  # type: ignore[union-attr]
                              for n in node.body if isinstance(n, (ast.FunctionDef, ast.AnnAssign))}
            out["<module>"][node.name] = node
        elif isinstance(node, ast.AnnAssign):
            out["<module>"][node.target.id] = node  # type: ignore[union-attr]
        elif isinstance(node, ast.FunctionDef):
            out["<module>"][node.name] = node
    return out


def test_module_names_match():
    stub = _stub_classes()
    compiled = {n for n in dir(_core) if not n.startswith("_")}
    assert set(stub["<module>"]) == compiled


def test_solver_members_match_in_name_kind_and_parameters():
    members = _stub_classes()["Solver"]
    compiled = {n for n in dir(_core.Solver) if not n.startswith("_")}
    assert set(members) - {"__init__"} == compiled
    for name in compiled:
        attr = inspect.getattr_static(_core.Solver, name)
        node = members[name]
        is_property = isinstance(node, ast.FunctionDef) and any(
            isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list)
        assert is_property == (type(attr).__name__ == "getset_descriptor"), name
        if not is_property:
            runtime = [p for p in inspect.signature(getattr(_core.Solver, name)).parameters if p not in ("self", "$self")]
            stubbed = [a.arg for a in node.args.args[1:]]  # type: ignore[union-attr]
            assert runtime == stubbed, name
    init = members["__init__"]
    runtime = list(inspect.signature(_core.Solver).parameters)
    assert runtime == [a.arg for a in init.args.args[1:]]  # type: ignore[union-attr]


def test_the_package_is_marked_typed():
    assert STUB.with_name("py.typed").is_file()
