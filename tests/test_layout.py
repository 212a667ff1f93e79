"""The layout's import rule (README, ``methods/__init__.py``): the problem knows nothing of
methods; each method package imports only ``problems/`` (and the registry, to reach other
methods by name), never another method, the comparisons or the logs."""

from __future__ import annotations

import ast
from pathlib import Path

import gaitbench.methods
import gaitbench.problems

METHODS = ("collocation", "pmp", "scp")


def _imports(path: Path, package: str) -> set[str]:
    """Absolute names of the modules ``path`` imports (relative ones resolved in
    ``package``)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                out.add(f"{base}.{node.module}" if node.module else base)
            else:
                out.add(node.module)
    return out


def _offending(root: Path, package: str, forbidden: tuple[str, ...]) -> list[str]:
    bad = []
    for path in sorted(root.rglob("*.py")):
        for name in _imports(path, package):
            if any(name == f or name.startswith(f + ".") for f in forbidden):
                bad.append(f"{path.relative_to(root.parent)} imports {name}")
    return bad


def test_a_method_package_imports_no_other_method_nor_comparisons_nor_logs():
    root = Path(gaitbench.methods.__file__).parent
    for pkg in METHODS:
        others = tuple(f"gaitbench.methods.{m}" for m in METHODS if m != pkg)
        assert _offending(root / pkg, f"gaitbench.methods.{pkg}",
                          (*others, "gaitbench.comparisons", "gaitbench.logs")) == []


def test_the_problem_imports_no_method_nor_comparisons_nor_logs():
    root = Path(gaitbench.problems.__file__).parent
    assert _offending(root, "gaitbench.problems", (
        "gaitbench.methods", "gaitbench.comparisons", "gaitbench.logs")) == []


def test_the_rule_check_sees_a_cross_import(tmp_path):
    """The check itself: a module of one method that imports another is caught, relative
    or absolute."""
    pkg = tmp_path / "pmp"
    pkg.mkdir()
    (pkg / "a.py").write_text("from ..collocation import x\n")
    (pkg / "b.py").write_text("import gaitbench.methods.scp.method\n")
    found = _offending(pkg, "gaitbench.methods.pmp",
                       ("gaitbench.methods.collocation", "gaitbench.methods.scp"))
    assert found == ["pmp/a.py imports gaitbench.methods.collocation",
                     "pmp/b.py imports gaitbench.methods.scp.method"]
