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

A protocol name (the ``name`` field, else the file stem, and a ``NAME`` given to
:func:`load_protocol`) matches :data:`PROTOCOL_NAME_PATTERN` — letters, digits, ``_``,
``.`` and ``-``, starting with a letter or digit, without ``..`` — because it names
files (``tasks/protocols/<name>.yaml``, ``out/eval/<policy>_<name>.json``).

The protocol's content hash (:attr:`Protocol.hash`) covers everything that determines
the episodes (env ids, full env kwargs, seeds, level values, ``settle_s``), not file
paths, so a changed ladder file changes the hash and a moved one does not. A results
file stores everything the hash covers (its ``protocol`` header and the task fields of
its episodes), so :func:`results_protocol_hash` recomputes it from the file alone and
:func:`check_results_protocol` refuses a file whose stored hash does not match.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from wbc_bench.ladders import Ladder, LadderError, load_ladder, tasks_dir
from wbc_bench.scoring.results import ResultsError

__all__ = ["ProtocolError", "EpisodeTask", "CategorySpec", "Protocol", "load_protocol", "available_protocols",
           "protocols_dir", "PROTOCOL_NAME_PATTERN", "check_protocol_name", "protocol_hash", "results_protocol_hash",
           "missing_hash_field",
           "check_results_protocol", "TASK_FIELDS"]

#: A protocol name: it names files, so no path separators and no ``..``.
PROTOCOL_NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.-]*"
_NAME_RE = re.compile(PROTOCOL_NAME_PATTERN + r"\Z")

#: The fields of an episode record that come from its :class:`EpisodeTask` (and enter the hash).
TASK_FIELDS = ("key", "category", "env", "level", "level_value", "seed", "env_kwargs", "settle_s")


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


def check_protocol_name(name: Any, where: str | None = None) -> str:
    """``name`` if it is a safe protocol name (:data:`PROTOCOL_NAME_PATTERN`, no ``..``),
    else :class:`ProtocolError` (prefixed with ``where``, e.g. the file and field)."""
    if not isinstance(name, str) or not _NAME_RE.match(name) or ".." in name:
        raise ProtocolError(f"{where + ': ' if where else ''}invalid protocol name {name!r}: a protocol name names "
                            f"files, so it must match {PROTOCOL_NAME_PATTERN} without '..' "
                            "(letters, digits, '_', '.', '-')")
    return name


def _canonical_hash(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def protocol_hash(name: str, settle_s: float, bootstrap_reps: int, bootstrap_seed: int,
                  categories: dict[str, dict[str, Any]], episodes: list[dict[str, Any]]) -> str:
    """The content hash of a protocol.

    Args:
        categories: per category its :meth:`CategorySpec.to_dict` (``description`` is ignored).
        episodes: the :meth:`EpisodeTask.to_dict` of every episode, in protocol order
            (only :data:`TASK_FIELDS` are used).
    """
    content = {"name": name, "settle_s": settle_s, "bootstrap": [bootstrap_reps, bootstrap_seed],
               "categories": {c: {k: v for k, v in s.items() if k != "description"} for c, s in categories.items()},
               "episodes": [{k: e[k] for k in TASK_FIELDS} for e in episodes]}
    return _canonical_hash(content)


def results_protocol_hash(header: dict[str, Any], episodes: list[dict[str, Any]]) -> str | None:
    """The protocol hash recomputed from a results file's ``protocol`` header and episode
    records (stored in protocol order), or ``None`` when a field it needs is missing."""
    try:
        boot = header["bootstrap"]
        cats = header["categories"]
        if not isinstance(cats, dict) or not all(isinstance(s, dict) for s in cats.values()):
            return None
        if not all(isinstance(e, dict) and all(k in e for k in TASK_FIELDS) for e in episodes):
            return None
        return protocol_hash(header["name"], header["settle_s"], boot["reps"], boot["seed"], cats, episodes)
    except (KeyError, TypeError):
        return None


def missing_hash_field(data: dict[str, Any]) -> str | None:
    """The first field (dotted path) that the protocol hash covers and ``data`` lacks
    (:func:`results_protocol_hash`), or ``None``."""
    header = data["protocol"]
    for k in ("settle_s", "bootstrap", "categories"):
        if k not in header:
            return f"protocol.{k}"
    boot = header["bootstrap"]
    for k in ("reps", "seed"):
        if not isinstance(boot, dict) or k not in boot:
            return f"protocol.bootstrap.{k}"
    cats = header["categories"]
    if not isinstance(cats, dict):
        return "protocol.categories"
    for c, spec in cats.items():
        if not isinstance(spec, dict):
            return f"protocol.categories.{c}"
    for i, e in enumerate(data["episodes"]):
        for k in TASK_FIELDS:
            if k not in e:
                return f"episodes[{i}].{k}"
    return None


def check_results_protocol(path: str | Path, data: dict[str, Any]) -> None:
    """Refuse (:class:`~wbc_bench.scoring.results.ResultsError` naming ``path``) a results
    document that lacks a field the protocol hash covers (:func:`missing_hash_field`),
    whose stored protocol hash differs from the one recomputed from its stored protocol
    content and episode tasks, or whose ``n_episodes`` is not its episode count."""
    header, episodes = data["protocol"], data["episodes"]
    missing = missing_hash_field(data)
    if missing:
        raise ResultsError(f"{path}: field {missing!r} missing: the protocol hash covers it, so the file's protocol "
                           "hash cannot be checked (edited, or not written by wbc-bench evaluate)")
    n = header.get("n_episodes")
    if n is not None and n != len(episodes):
        raise ResultsError(f"{path}: field 'protocol.n_episodes': {n!r}, but the file has {len(episodes)} episodes")
    h = results_protocol_hash(header, episodes)
    if h is None or h != header["hash"]:
        raise ResultsError(f"{path}: field 'protocol.hash': stored {header['hash']}, but its stored protocol and "
                           f"episode tasks hash to {h} (the file was edited)")


def load_protocol(name_or_path: str | Path) -> Protocol:
    """Load and validate a protocol by name (``tasks/protocols/<name>.yaml``) or path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        check_protocol_name(str(name_or_path))  # (or a path to a .yaml file)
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
    check_protocol_name(name, f"{path}: field 'name'" + ("" if "name" in data else " (default: the file stem)"))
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
    h = protocol_hash(name, settle, reps, bseed, {c: s.to_dict() for c, s in categories.items()},
                      [t.to_dict() for t in episodes])
    return Protocol(name=name, description=desc, categories=categories, episodes=tuple(episodes), settle_s=settle,
                    bootstrap_reps=reps, bootstrap_seed=bseed, path=path, hash=h)
