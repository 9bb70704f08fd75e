"""The module's surface: every public name has a type stub and a docstring, and the wheel is
the abi3 one."""

import ast
import importlib.metadata
import types
from pathlib import Path

import guppy_control as gc
from conftest import ROOT


def stub_names():
    tree = ast.parse((ROOT / "python" / "guppy_control.pyi").read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return names


def public():
    """Public names, without the extension submodule maturin's package __init__ imports from."""
    return [
        name
        for name in dir(gc)
        if not name.startswith("_") and not isinstance(getattr(gc, name), types.ModuleType)
    ]


def test_every_public_name_has_a_stub():
    missing = set(public()) - stub_names()
    assert not missing, missing
    assert {"Allocator", "Params", "Controller", "Simulator", "run_scenarios", "robust", "analyze", "identify"} <= set(public())


def test_every_class_and_function_has_a_docstring():
    for name in public():
        item = getattr(gc, name)
        if callable(item):
            assert item.__doc__ and item.__doc__.strip(), name
    assert "N m" in gc.Allocator.solve.__doc__ and "FLU" in gc.Allocator.solve.__doc__


def test_the_installed_wheel_is_abi3():
    distribution = importlib.metadata.distribution("guppy-control")
    wheel = next(f for f in distribution.files if f.name == "WHEEL")
    assert "cp39-abi3" in Path(wheel.locate()).read_text()
    assert gc.__version__ == distribution.version
