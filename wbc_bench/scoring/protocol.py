"""Evaluation protocols: ``tasks/protocols/<name>.yaml``, validated on load.

A protocol is a list of entries, each a difficulty ladder (``tasks/<category>.yaml``,
see :mod:`wbc_bench.ladders`), a subset of its levels and explicit seeds. Every
(entry, level, seed) is one episode. File format::

    name: quick                     # optional; default: the file stem
    description: small enough for CI
    episode_seconds: 3.0            # optional default override of every entry
    settle_s: 0.2                   # optional; see ScoreWrapper (default 0.2 s)
    bootstrap: {reps: 2000, seed: 0}   # optional; aggregation CIs
    entries:
      - ladder: stand               # a category name or a path (relative to this file)
        levels: [nominal, noisy]    # level names, or "all" (default)
        seeds: [0, 1, 2]            # a list of ints, or {start: 0, count: 5}
        episode_seconds: 2.0        # optional override for this entry

A category may appear in at most one entry (its seeds are the runs of each of its
levels). Errors name the file and the field (:class:`ProtocolError`).

The protocol's content hash (:attr:`Protocol.hash`) covers everything that determines
the episodes (env ids, full env kwargs, seeds, level values, ``settle_s``), not file
paths, so a changed ladder file changes the hash and a moved one does not.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from wbc_bench.ladders import Ladder, LadderError, load_ladder, tasks_dir

__all__ = ["ProtocolError", "EpisodeTask", "CategorySpec", "Protocol", "load_protocol", "available_protocols",
           "protocols_dir"]


class ProtocolError(ValueError):
    """A protocol file that does not follow the schema (message names file and field)."""


@dataclass(frozen=True)
class EpisodeTask:
    """One episode of a protocol: everything a worker needs to run it."""

    category: str
    env: str
    level: str
    level_value: float
    seed: int
    env_kwargs: dict[str, Any]
    settle_s: float = 0.2

    @property
    def key(self) -> str:
        return f"{self.category}/{self.level}/seed{self.seed}"

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "category": self.category, "env": self.env, "level": self.level,
                "level_value": self.level_value, "seed": self.seed, "env_kwargs": dict(self.env_kwargs),
                "settle_s": self.settle_s}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "EpisodeTask":
        return cls(d["category"], d["env"], d["level"], float(d["level_value"]), int(d["seed"]),
                   dict(d["env_kwargs"]), float(d.get("settle_s", 0.2)))


@dataclass(frozen=True)
class CategorySpec:
    """The ladder metadata of one category as evaluated by a protocol."""

    category: str
    env: str
    description: str
    parameter: str
    unit: str
    levels: tuple[tuple[str, float], ...]
    seeds: tuple[int, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"env": self.env, "description": self.description, "parameter": self.parameter, "unit": self.unit,
                "levels": [{"name": n, "value": v} for n, v in self.levels], "seeds": list(self.seeds)}


@dataclass(frozen=True)
class Protocol:
    name: str
    description: str
    categories: dict[str, CategorySpec]
    episodes: tuple[EpisodeTask, ...]
    settle_s: float = 0.2
    bootstrap_reps: int = 2000
    bootstrap_seed: int = 0
    path: str = ""
    hash: str = field(default="")

    def to_dict(self) -> dict[str, Any]:
        """The header of a results file: name, hash and what the aggregation needs."""
        return {"name": self.name, "hash": self.hash, "description": self.description,
                "n_episodes": len(self.episodes), "settle_s": self.settle_s,
                "bootstrap": {"reps": self.bootstrap_reps, "seed": self.bootstrap_seed},
                "categories": {c: s.to_dict() for c, s in self.categories.items()}}


def protocols_dir() -> Path:
    return tasks_dir() / "protocols"


def available_protocols() -> list[str]:
    return sorted(p.stem for p in protocols_dir().glob("*.yaml"))


def _fail(path: str, fld: str, msg: str) -> ProtocolError:
    return ProtocolError(f"{path}: field {fld!r}: {msg}")


def _number(path: str, fld: str, v: Any, positive: bool = True) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _fail(path, fld, f"must be a number, got {v!r}")
    if positive and not v > 0:
        raise _fail(path, fld, f"must be > 0, got {v!r}")
    return float(v)


def _seeds(path: str, fld: str, v: Any) -> tuple[int, ...]:
    if isinstance(v, dict):
        extra = sorted(set(v) - {"start", "count"})
        if extra:
            raise _fail(path, f"{fld}.{extra[0]}", "unknown field; valid: ['count', 'start']")
        start, count = v.get("start", 0), v.get("count")
        if isinstance(start, bool) or not isinstance(start, int) or start < 0:
            raise _fail(path, f"{fld}.start", f"must be an integer >= 0, got {start!r}")
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise _fail(path, f"{fld}.count", f"required integer >= 1, got {count!r}")
        return tuple(range(start, start + count))
    if not isinstance(v, list) or not v:
        raise _fail(path, fld, "required: a non-empty list of integer seeds or {start, count}")
    for i, s in enumerate(v):
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise _fail(path, f"{fld}[{i}]", f"seed must be an integer >= 0, got {s!r}")
    if len(set(v)) != len(v):
        raise _fail(path, fld, f"duplicate seeds in {v}")
    return tuple(v)


def _canonical_hash(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def load_protocol(name_or_path: str | Path) -> Protocol:
    """Load and validate a protocol by name (``tasks/protocols/<name>.yaml``) or path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = protocols_dir() / f"{name_or_path}.yaml"
        if not p.exists():
            raise FileNotFoundError(f"no protocol {name_or_path!r}; available: {available_protocols()}")
    path = str(p)
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as e:
        raise ProtocolError(f"{path}: not valid YAML: {e}") from e
    except OSError as e:
        raise ProtocolError(f"{path}: cannot read: {e}") from e
    if not isinstance(data, dict):
        raise ProtocolError(f"{path}: top level must be a mapping")
    known = {"name", "description", "episode_seconds", "settle_s", "bootstrap", "entries"}
    extra = sorted(set(data) - known)
    if extra:
        raise _fail(path, extra[0], f"unknown field; valid: {sorted(known)}")
    name = data.get("name", p.stem)
    if not isinstance(name, str) or not name:
        raise _fail(path, "name", "must be a non-empty string")
    desc = data.get("description")
    if not isinstance(desc, str) or not desc:
        raise _fail(path, "description", "required non-empty string")
    default_secs = data.get("episode_seconds")
    if default_secs is not None:
        default_secs = _number(path, "episode_seconds", default_secs)
    settle = _number(path, "settle_s", data.get("settle_s", 0.2), positive=False)
    if settle < 0:
        raise _fail(path, "settle_s", f"must be >= 0, got {settle}")
    boot = data.get("bootstrap") or {}
    if not isinstance(boot, dict):
        raise _fail(path, "bootstrap", "must be a mapping {reps, seed}")
    extra = sorted(set(boot) - {"reps", "seed"})
    if extra:
        raise _fail(path, f"bootstrap.{extra[0]}", "unknown field; valid: ['reps', 'seed']")
    reps, bseed = boot.get("reps", 2000), boot.get("seed", 0)
    if isinstance(reps, bool) or not isinstance(reps, int) or reps < 100:
        raise _fail(path, "bootstrap.reps", f"must be an integer >= 100, got {reps!r}")
    if isinstance(bseed, bool) or not isinstance(bseed, int) or bseed < 0:
        raise _fail(path, "bootstrap.seed", f"must be an integer >= 0, got {bseed!r}")
    entries = data.get("entries")
    if not isinstance(entries, list) or not entries:
        raise _fail(path, "entries", "required non-empty list")
    categories: dict[str, CategorySpec] = {}
    episodes: list[EpisodeTask] = []
    for i, e in enumerate(entries):
        where = f"entries[{i}]"
        if not isinstance(e, dict):
            raise _fail(path, where, "must be a mapping with ladder, levels, seeds")
        extra = sorted(set(e) - {"ladder", "levels", "seeds", "episode_seconds"})
        if extra:
            raise _fail(path, f"{where}.{extra[0]}", "unknown field; valid: ['episode_seconds', 'ladder', 'levels', 'seeds']")
        lad_ref = e.get("ladder")
        if not isinstance(lad_ref, str) or not lad_ref:
            raise _fail(path, f"{where}.ladder", "required: a category name or a ladder file path")
        ref = Path(lad_ref)
        if ref.suffix in (".yaml", ".yml") and not ref.is_absolute():
            ref = p.parent / ref
        try:
            ladder: Ladder = load_ladder(ref if ref.suffix in (".yaml", ".yml") else lad_ref)
        except FileNotFoundError as err:
            raise _fail(path, f"{where}.ladder", str(err)) from None
        except LadderError as err:
            raise _fail(path, f"{where}.ladder", f"invalid ladder: {err}") from None
        cat = ladder.category
        if cat in categories:
            raise _fail(path, f"{where}.ladder", f"category {cat!r} already appears in an earlier entry")
        lv = e.get("levels", "all")
        names = [x.name for x in ladder.levels]
        if lv == "all":
            chosen = names
        elif isinstance(lv, list) and lv:
            chosen = []
            for j, n in enumerate(lv):
                if n not in names:
                    raise _fail(path, f"{where}.levels[{j}]", f"no level {n!r} in {ladder.path}; levels: {names}")
                if n in chosen:
                    raise _fail(path, f"{where}.levels[{j}]", f"duplicate level {n!r}")
                chosen.append(n)
        else:
            raise _fail(path, f"{where}.levels", "must be 'all' or a non-empty list of level names")
        order = {n: k for k, n in enumerate(names)}
        chosen = sorted(chosen, key=order.__getitem__)  # ladder order, easy to hard (dysturbance_rule)
        seeds = _seeds(path, f"{where}.seeds", e.get("seeds"))
        secs = e.get("episode_seconds", default_secs)
        if secs is not None:
            secs = _number(path, f"{where}.episode_seconds", secs)
        for n in chosen:
            kw = ladder.env_kwargs(n)
            if secs is not None:
                kw["episode_seconds"] = secs
            for s in seeds:
                episodes.append(EpisodeTask(cat, ladder.env, n, ladder.level(n).value, s, kw, settle))
        categories[cat] = CategorySpec(cat, ladder.env, ladder.description, ladder.parameter, ladder.unit,
                                       tuple((n, ladder.level(n).value) for n in chosen), seeds)
    content = {"name": name, "settle_s": settle, "bootstrap": [reps, bseed],
               "categories": {c: {k: v for k, v in s.to_dict().items() if k != "description"}
                              for c, s in categories.items()},
               "episodes": [t.to_dict() for t in episodes]}
    return Protocol(name=name, description=desc, categories=categories, episodes=tuple(episodes), settle_s=settle,
                    bootstrap_reps=reps, bootstrap_seed=bseed, path=path, hash=_canonical_hash(content))
