"""The CLI package's layout: one shared argument module, no cycles, the old paths as aliases."""

from __future__ import annotations

import ast
import importlib
import pathlib
import sys

import pytest

import pcmkit.cli
from pcmkit.cli import analysis, args, run, workspace

CLI = pathlib.Path(pcmkit.cli.__file__).parent
# the command modules and what each may import from inside the package
ALLOWED = {
    "args": set(),
    "common": {"args"},
    "solve": {"args", "common"},
    "analysis": {"args", "common"},
    "workspace": {"args", "common"},
    "run": {"args"},
}


def _package_imports(path: pathlib.Path) -> set[str]:
    """Names of the pcmkit.cli modules a file imports (relative, level 1)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:
                found.update(alias.name for alias in node.names)
    return found


@pytest.mark.parametrize("name", sorted(ALLOWED))
def test_command_modules_import_only_the_shared_modules(name):
    assert _package_imports(CLI / f"{name}.py") <= ALLOWED[name]


def test_every_module_of_the_package_is_checked():
    modules = {p.stem for p in CLI.glob("*.py")} - {"__init__", "root"}
    assert modules == set(ALLOWED)


def test_the_shared_module_imports_nothing_of_pcmkit_but_the_base_exception():
    tree = ast.parse((CLI / "args.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if (node.level, node.module) == (2, "errors"):  # pcmkit.errors, a leaf module
                continue
            assert node.level == 0 and not (node.module or "").startswith("pcmkit")
    errors = ast.parse((CLI.parent / "errors.py").read_text())
    assert not [node for node in ast.walk(errors)
                if isinstance(node, ast.ImportFrom) and node.module != "__future__"]


@pytest.mark.parametrize(("old", "new"), [
    ("pcmkit.analysis.cli", analysis),
    ("pcmkit.analysis.workspace_cli", workspace),
    ("pcmkit.drivers.cli", run),
])
def test_old_module_paths_are_deprecated_aliases(old, new, monkeypatch):
    monkeypatch.delitem(sys.modules, old, raising=False)
    with pytest.warns(DeprecationWarning, match=new.__name__):
        module = importlib.import_module(old)
    assert module.main is new.main
    for name in new.__all__:
        assert getattr(module, name) is getattr(new, name)
    assert module._PROG == "pcmkit"  # private names resolve too


def test_private_argument_module_is_the_shared_one():
    from pcmkit import _cliargs

    assert _cliargs.Range is args.Range and _cliargs.one_line is args.one_line


def test_entry_points_are_the_root_main():
    from pcmkit import __main__
    from pcmkit.cli import root

    assert pcmkit.cli.main is root.main and __main__.main is root.main
