"""The package's own source files as code: which ``wbc_bench`` modules a file imports at run
time, and the files that importing a set of modules runs.

Read with ``ast`` from the files (deterministic, independent of what a process happened to
import): an agent checkpoint's digest follows the code its env runs
(:func:`wbc_bench.baselines.train.env_source_digest`), and ``tests/test_architecture.py``
checks the import graph's layers with the same reading.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path
from typing import Sequence

__all__ = ["runtime_imports", "module_file", "source_closure"]


def runtime_imports(path: Path, module: str) -> list[str]:
    """The ``wbc_bench`` modules the file ``path`` of module ``module`` imports at run time:
    every ``import`` anywhere in it (functions included) except under ``if
    TYPE_CHECKING:``, relative imports resolved, and for ``from X import a`` both ``X`` and
    ``X.a`` (``a`` may be a submodule)."""
    tree = ast.parse(Path(path).read_text())
    skip = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
            for b in node.body for n in ast.walk(b)}
    pkg = module if Path(path).name == "__init__.py" else module.rpartition(".")[0]
    out: list[str] = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            out.append(base)
            out += [f"{base}.{a.name}" for a in node.names]
    return [m for m in out if m.startswith("wbc_bench")]


def module_file(name: str) -> Path | None:
    """The source file of module ``name`` (None: not a module, or not Python source)."""
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return None
    return Path(spec.origin).resolve()


def source_closure(modules: Sequence[str], exclude: Sequence[str] = ()) -> list[Path]:
    """The source files of the ``wbc_bench`` modules that importing ``modules`` runs: their
    :func:`runtime_imports` and their packages' ``__init__``, transitively, less the
    modules ``exclude`` (not followed either); sorted by module name."""
    seen: dict[str, Path] = {}
    todo = list(modules)
    while todo:
        name = todo.pop()
        if name in seen or not name.startswith("wbc_bench") or name in exclude:
            continue
        f = module_file(name)
        if f is None:
            continue
        seen[name] = f
        parts = name.split(".")
        todo += [".".join(parts[:k]) for k in range(1, len(parts))]  # the packages' __init__
        todo += runtime_imports(f, name)
    return [seen[k] for k in sorted(seen)]
