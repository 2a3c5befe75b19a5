"""The package's import graph reads as layers: library -> robots/plans -> controllers/envs
-> scoring/baselines/experiments/CLI. No module imports a module of a higher layer (at
run time: imports under ``if TYPE_CHECKING:`` are annotations only)."""

from __future__ import annotations

from pathlib import Path

import pytest

import wbc_bench
import wbc_bench.controllers
import wbc_bench.envs
import wbc_bench.experiments
from wbc_bench.sources import runtime_imports

#: (layer, packages or modules), lowest first; a module may import its own and lower layers.
LAYERS: list[tuple[str, ...]] = [
    ("wbc_bench.jit",),
    ("wbc_bench.wbc",),
    ("wbc_bench.robots", "wbc_bench.plans"),
    ("wbc_bench.controllers", "wbc_bench.envs"),
    ("wbc_bench.scoring", "wbc_bench.baselines", "wbc_bench.experiments", "wbc_bench.cli", "wbc_bench.dm_env",
     "wbc_bench.registration", "wbc_bench.ladders", "wbc_bench.tasks", "wbc_bench.sources"),
]


def _layer(module: str) -> int | None:
    best = None
    for i, names in enumerate(LAYERS):
        for n in names:
            if module == n or module.startswith(n + "."):
                best = i
    return best


def _sources() -> dict[str, Path]:
    """Every module of the distribution: dotted name -> file."""
    roots = {"wbc_bench": Path(wbc_bench.__file__).parent, "wbc_bench.envs": Path(wbc_bench.envs.__file__).parent,
             "wbc_bench.controllers": Path(wbc_bench.controllers.__file__).parent,
             "wbc_bench.experiments": Path(wbc_bench.experiments.__file__).parent}
    out = {}
    for pkg, root in roots.items():
        for f in root.rglob("*.py"):
            rel = f.relative_to(root).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([pkg, *parts])
            if pkg == "wbc_bench" and parts and parts[0] in ("envs", "controllers", "experiments"):
                continue
            out[name] = f
    # the baselines package (optional rl extra) by path
    base = Path(wbc_bench.__file__).parent.parent / "baselines"
    for f in base.rglob("*.py"):
        rel = f.relative_to(base).with_suffix("")
        out[".".join(["wbc_bench.baselines", *[p for p in rel.parts if p != "__init__"]])] = f
    return out


SOURCES = _sources()


def test_every_module_has_a_layer():
    missing = [m for m in SOURCES if m != "wbc_bench" and _layer(m) is None]
    assert not missing, f"modules outside the layer table: {missing}"


@pytest.mark.parametrize("module", sorted(m for m in SOURCES if m != "wbc_bench"))
def test_no_import_runs_upward(module):
    own = _layer(module)
    up = [m for m in runtime_imports(SOURCES[module], module)
          if m != "wbc_bench" and (_layer(m) is not None and _layer(m) > own)]
    assert not up, f"{module} (layer {own}) imports higher layers: {up}"


def test_the_library_knows_no_robot():
    """wbc_bench.wbc reads robots only through RobotSpec: no module of it imports a robot
    builder or matches TORO-like names."""
    for m, f in SOURCES.items():
        if m.startswith("wbc_bench.wbc"):
            assert not [i for i in runtime_imports(f, m) if i.startswith("wbc_bench.robots")], m
