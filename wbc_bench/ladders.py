"""Difficulty ladders: ``tasks/<category>.yaml``, validated on load.

A ladder is an ordered list of levels of one environment, from easy to levels where
the reference balancer fails. File format::

    env: wbc_bench/Push-v0          # a registered id
    description: impulsive pushes at the pelvis (EUROBENCH DYSTURBANCE)
    parameter: impulse              # the quantity the ladder varies (documentation)
    unit: N s
    default_level: L2               # the documented default level (optional)
    common:                         # kwargs shared by all levels (optional)
      episode_seconds: 5.0
    levels:
      - name: L1
        value: 20.0                 # value of ``parameter`` (for plots/aggregation)
        kwargs: {impulse: 20.0}
      - name: L2
        ...

Errors name the file and the field. :func:`load_ladder` accepts a category name
(``"push"`` -> ``tasks/push.yaml`` of the package) or a path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

__all__ = ["Level", "Ladder", "LadderError", "load_ladder", "available_ladders", "tasks_dir"]


class LadderError(ValueError):
    """A ladder file that does not follow the schema (message names file and field)."""


@dataclass(frozen=True)
class Level:
    name: str
    value: float
    kwargs: dict[str, Any]


@dataclass(frozen=True)
class Ladder:
    category: str
    env: str
    description: str
    parameter: str
    unit: str
    levels: tuple[Level, ...]
    common: dict[str, Any] = field(default_factory=dict)
    default_level: str | None = None
    path: str = ""

    def level(self, key: int | str) -> Level:
        if isinstance(key, int):
            try:
                return self.levels[key]
            except IndexError:
                raise KeyError(f"{self.path}: level index {key} out of range (0..{len(self.levels) - 1})") from None
        for lv in self.levels:
            if lv.name == key:
                return lv
        raise KeyError(f"{self.path}: no level {key!r}; levels: {[lv.name for lv in self.levels]}")

    def env_kwargs(self, key: int | str) -> dict[str, Any]:
        """kwargs for ``gymnasium.make(self.env, **kwargs)`` at a level."""
        return {**self.common, **self.level(key).kwargs}


def tasks_dir() -> Path:
    """The directory of the packaged task files."""
    return Path(str(resources.files("wbc_bench.tasks")))


def available_ladders() -> list[str]:
    return sorted(p.stem for p in tasks_dir().glob("*.yaml"))


def _fail(path: str, fld: str, msg: str) -> LadderError:
    return LadderError(f"{path}: field {fld!r}: {msg}")


def load_ladder(name_or_path: str | Path) -> Ladder:
    """Load and validate a ladder by category name or file path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = tasks_dir() / f"{name_or_path}.yaml"
        if not p.exists():
            raise FileNotFoundError(f"no ladder {name_or_path!r}; available: {available_ladders()}")
    path = str(p)
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as e:
        raise LadderError(f"{path}: not valid YAML: {e}") from e
    if not isinstance(data, dict):
        raise LadderError(f"{path}: top level must be a mapping")
    known = {"env", "description", "parameter", "unit", "levels", "common", "default_level"}
    extra = sorted(set(data) - known)
    if extra:
        raise _fail(path, extra[0], f"unknown field; valid: {sorted(known)}")
    for f in ("env", "description", "parameter", "unit"):
        if not isinstance(data.get(f), str) or not data[f]:
            raise _fail(path, f, "required non-empty string")
    import gymnasium as gym

    import wbc_bench  # noqa: F401  (registers the envs)

    if data["env"] not in gym.registry:
        raise _fail(path, "env", f"{data['env']!r} is not a registered environment")
    common = data.get("common") or {}
    if not isinstance(common, dict):
        raise _fail(path, "common", "must be a mapping of env kwargs")
    levels_raw = data.get("levels")
    if not isinstance(levels_raw, list) or not levels_raw:
        raise _fail(path, "levels", "required non-empty list")
    levels, names = [], set()
    for i, lv in enumerate(levels_raw):
        where = f"levels[{i}]"
        if not isinstance(lv, dict):
            raise _fail(path, where, "must be a mapping with name, value, kwargs")
        extra = sorted(set(lv) - {"name", "value", "kwargs"})
        if extra:
            raise _fail(path, f"{where}.{extra[0]}", "unknown field; valid: ['kwargs', 'name', 'value']")
        name = lv.get("name")
        if not isinstance(name, str) or not name:
            raise _fail(path, f"{where}.name", "required non-empty string")
        if name in names:
            raise _fail(path, f"{where}.name", f"duplicate level name {name!r}")
        names.add(name)
        try:
            value = float(lv.get("value"))
        except (TypeError, ValueError):
            raise _fail(path, f"{where}.value", "required number") from None
        kw = lv.get("kwargs") or {}
        if not isinstance(kw, dict):
            raise _fail(path, f"{where}.kwargs", "must be a mapping of env kwargs")
        levels.append(Level(name, value, dict(kw)))
    default = data.get("default_level")
    if default is not None and default not in names:
        raise _fail(path, "default_level", f"{default!r} is not a level name")
    return Ladder(category=p.stem, env=data["env"], description=data["description"], parameter=data["parameter"],
                  unit=data["unit"], levels=tuple(levels), common=dict(common), default_level=default, path=path)
