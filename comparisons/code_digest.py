"""Which code a run's row stands for: a digest of the source its numbers depend on.

A results row is reused on a rerun only while the code that computed it is unchanged (as
its scenario must be, ``Scenario.digest``). The digest of a method label covers:

- the shared problem (``gaitbench.problems``: model, constraints, evaluator and its
  tolerances) and the log writer (``gaitbench.logs``);
- the method registry (``gaitbench.methods``' own modules) and, of the package of the
  label's method and of every method its guess comes from (``MethodLabel.guess_from``,
  followed to its end: ``pmp`` starts from ``collocation-paper``, so collocation's code is
  in ``pmp``'s digest), the modules a solve can reach: the package's ``__init__`` and its
  run function's module, and every module of ``gaitbench.methods`` that these import,
  at any depth, function-level imports included (``_reachable``). A benchmark or
  diagnosis script of the package that the method never imports
  (``methods/collocation/bench.py``) is left out, so editing it leaves finished runs
  valid;
- the comparison modules that build and run a job (labels, guesses, jobs), the table of
  labels (``specs.SPECS``) excepted: of it, only the label's own entry and those of its
  guess chain (method, options, guess) count, so adding or changing one label leaves
  the rows of the others valid;
- the versions of Python and of the numerical packages (casadi, numpy, scipy, cvxpy, osqp,
  clarabel).

Source is compared as Python syntax trees without docstrings (``ast.dump``), so a change of
comments, docstrings or layout does not make a finished run stale; any other change does,
even one that turns out not to change a number (the digest cannot know).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import sys
from collections.abc import Iterable
from pathlib import Path

from .environment import versions
from .specs import guess_chain

_SHARED_PACKAGES = ("gaitbench.problems", "gaitbench.logs")
_SHARED_MODULES = ("gaitbench.comparisons.specs", "gaitbench.comparisons.guess",
                   "gaitbench.comparisons.jobs", "gaitbench.comparisons.results")
_LABEL_TABLES = {"gaitbench.comparisons.specs.py": ("SPECS",)}
"""Module-level tables of labels left out of a file's digest; ``label_digest`` adds the
entries a row depends on."""
_NUMERICAL = ("casadi", "numpy", "scipy", "cvxpy", "osqp", "clarabel")
DIGEST_CHARS = 12
"""Hex characters kept (48 bits)."""


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if not isinstance(body, list):
            continue
        # every string statement, not only the first: attribute docstrings too
        node.body = [s for s in body if not (isinstance(s, ast.Expr)
                                             and isinstance(s.value, ast.Constant)
                                             and isinstance(s.value.value, str))] \
            or [ast.Pass()]
    return tree


def _drop_assignments(tree: ast.Module, names: tuple[str, ...]) -> ast.Module:
    """``tree`` without its module-level assignments to any of ``names``."""
    def assigns(stmt):
        targets = stmt.targets if isinstance(stmt, ast.Assign) else (
            [stmt.target] if isinstance(stmt, ast.AnnAssign) else [])
        return any(isinstance(t, ast.Name) and t.id in names for t in targets)
    tree.body = [s for s in tree.body if not assigns(s)]
    return tree


@functools.cache
def file_digest(path: Path, drop: tuple[str, ...] = ()) -> str:
    """Digest of one source file's syntax tree without its docstrings and its module-level
    assignments to the names in ``drop`` (of its bytes if it does not parse)."""
    data = path.read_bytes()
    try:
        tree = _drop_assignments(ast.parse(data, filename=str(path)), drop)
        text = ast.dump(_strip_docstrings(tree))
    except (SyntaxError, ValueError):
        return hashlib.sha256(data).hexdigest()
    return hashlib.sha256(text.encode()).hexdigest()


def _module_files(name: str, *, package: bool) -> dict[str, Path]:
    """Source files of module ``name`` (every ``*.py`` under it when ``package``), keyed by
    their name inside the module (``gaitbench.problems/model.py``), which does not depend
    on where the package is installed."""
    module = sys.modules.get(name)
    if module is None:
        import importlib

        module = importlib.import_module(name)
    file = getattr(module, "__file__", None)
    if not file:
        return {}
    path = Path(file)
    if package and path.name == "__init__.py":
        return {f"{name}/{p.relative_to(path.parent).as_posix()}": p
                for p in path.parent.rglob("*.py")}
    return {f"{name}.py": path}


def _module_path(name: str) -> Path | None:
    """Source file of module ``name`` inside ``gaitbench.methods`` (None if there is none)."""
    import gaitbench.methods as root

    parts = name.split(".")
    if parts[:2] != ["gaitbench", "methods"]:
        return None
    base = Path(root.__file__).parent.joinpath(*parts[2:])
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def _imported(name: str, path: Path) -> set[str]:
    """Absolute names of every module that ``path`` (module ``name``) imports, anywhere in
    the file, with the submodule candidates of ``from X import a`` (``X.a``)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.add(target)
            out.update(f"{target}.{alias.name}" for alias in node.names)
    return out


def _reachable(start: Iterable[str]) -> dict[str, Path]:
    """Modules of ``gaitbench.methods`` reachable by imports from ``start`` (names), with
    every parent package (importing a submodule runs its package's ``__init__``)."""
    todo, seen = list(start), {}
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_path(name)
        if path is None:
            continue
        seen[name] = path
        parts = name.split(".")
        todo += [".".join(parts[:k]) for k in range(3, len(parts))]
        todo += sorted(_imported(name, path))
    return seen


def _key(name: str) -> str:
    """``gaitbench.methods.collocation/method.py`` for module ``...collocation.method``:
    the key of ``_module_files`` (a package's files under its name, a module as
    ``name.py``)."""
    parts = name.split(".")
    package = ".".join(parts[:3])
    root = _module_path(package) if len(parts) > 2 else None
    if root is None or root.name != "__init__.py":
        return f"{name}.py"
    return f"{package}/{_module_path(name).relative_to(root.parent).as_posix()}"


def _method_files(method: str) -> dict[str, Path]:
    """The registry's modules and, of the package (or, outside gaitbench, the module) of
    ``method``'s run function, the modules a solve can reach (``_reachable``)."""
    from gaitbench.methods import registry
    from gaitbench.methods.registry import MethodError

    try:
        module = registry.get(method).run.__module__
    except MethodError:  # not installed: its rows fail, and say why
        return {}
    files = {**_module_files("gaitbench.methods", package=False),
             **_module_files(registry.__name__, package=False)}
    parts = module.split(".")
    if parts[:2] == ["gaitbench", "methods"] and len(parts) >= 3:
        reach = _reachable([".".join(parts[:3]), module])
        files.update({_key(name): path for name, path in reach.items()
                      if name.count(".") >= 2})
    else:
        files.update(_module_files(module, package=False))
    return files


def methods_of(label: str, specs: dict) -> list[str]:
    """Registry names of ``label``'s method and of the methods of its guess chain."""
    names: list[str] = []
    for spec in guess_chain(specs[label], specs):
        if spec.method not in names:
            names.append(spec.method)
    return names


@functools.cache
def _digest(methods: frozenset[str]) -> str:
    files: dict[str, Path] = {}
    for name in _SHARED_PACKAGES:
        files.update(_module_files(name, package=True))
    for name in _SHARED_MODULES:
        files.update(_module_files(name, package=False))
    for method in methods:
        files.update(_method_files(method))
    h = hashlib.sha256(versions(_NUMERICAL).encode())
    for key in sorted(files):
        digest = file_digest(files[key], _LABEL_TABLES.get(key, ()))
        h.update(f"\0{key}\0{digest}".encode())
    return h.hexdigest()[:DIGEST_CHARS]


def code_digest(methods: Iterable[str]) -> str:
    """Digest of the code and package versions behind a run of ``methods`` (registry
    names: the label's method and its guesses' methods, ``methods_of``). Computed once per
    process for each set of methods."""
    return _digest(frozenset(methods))


def label_digest(label: str, specs: dict) -> str:
    """``code_digest`` of a label's method and its guess chain (``specs``: label ->
    ``MethodLabel``), with the method, options and guess of each label of the chain (its
    name and description do not count)."""
    chain = [(s.method, sorted((k, repr(v)) for k, v in s.options.items()), s.guess_from)
             for s in guess_chain(specs[label], specs)]
    h = hashlib.sha256(f"{code_digest(methods_of(label, specs))}\0{chain!r}".encode())
    return h.hexdigest()[:DIGEST_CHARS]
