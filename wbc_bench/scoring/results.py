"""The results file: schema, atomic writes, validation and provenance.

One JSON file per (policy, protocol) evaluation::

    {
      "schema": "wbc-bench/results",  "schema_version": 1,
      "complete": true,                     # false only inside checkpoints
      "policy": "mcb",                      # name or module:Class
      "env_overrides": {},                  # e.g. {"control": "pd"} for pd-mode agents
      "protocol": {"name", "hash", "description", "n_episodes", "settle_s",
                   "bootstrap": {"reps", "seed"},
                   "categories": {cat: {"env", "description", "parameter", "unit",
                                        "levels": [{"name", "value"}], "seeds": [...]}}},
      "provenance": {"versions": {package: version}, "python", "platform", "machine",
                     "cpu_count", "git_commit", "source_hash", "created", "finished",
                     "backend", "workers", "wall_s_last_run", "episode_wall_s_total"},
      "trajectories_dir": absolute path or null,   # evaluate --save-trajectories
      "episodes": [{"key", "category", "env", "level", "level_value", "seed",
                    "env_kwargs", "settle_s", "pis": {PI: value or null},
                    "wall_s", "trajectory": file name or null}],
      "aggregates": {"categories": {...}, "overall": {...}}   # wbc_bench.scoring.aggregate
    }

Writes are atomic (a temporary file in the same directory, fsync, ``os.replace``), so a
reader never sees a half-written file. ``nan``/``inf`` are stored as ``null``.
"""

from __future__ import annotations

import json
import math
import os
import platform
import tempfile
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["SCHEMA", "SCHEMA_VERSION", "ResultsError", "atomic_write_text", "atomic_write_json", "read_results",
           "sanitize", "package_versions", "git_commit", "source_hash", "now_iso", "check_header"]

SCHEMA = "wbc-bench/results"
SCHEMA_VERSION = 1

_UMASK = os.umask(0o022)
os.umask(_UMASK)

_PACKAGES = ("wbc-bench", "gymnasium", "mujoco", "numpy", "scipy", "pin", "daqp", "osqp", "quadprog", "pyyaml")


class ResultsError(ValueError):
    """A results or checkpoint file that is corrupt or belongs to another evaluation (names the file)."""


def sanitize(obj: Any) -> Any:
    """JSON-ready copy: numpy scalars/arrays to Python, nan/inf to None, tuples to lists,
    other objects (paths, enums) to their text."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): sanitize(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [sanitize(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return sanitize(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)  # paths, enums, ...: their text


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (temp file in the same directory + ``os.replace``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; results are shared files
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_json(path: str | Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(sanitize(obj), indent=1, allow_nan=False) + "\n")


def read_results(path: str | Path, *, require_complete: bool = True) -> dict[str, Any]:
    """Read and validate a results (or checkpoint) file; :class:`ResultsError` names the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ResultsError(f"{path}: cannot read: {e}") from e
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ResultsError(f"{path}: corrupt results file (not valid JSON: {e})") from e
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ResultsError(f"{path}: not a wbc-bench results file (field 'schema' is not {SCHEMA!r})")
    if data.get("schema_version") != SCHEMA_VERSION:
        raise ResultsError(f"{path}: unsupported schema_version {data.get('schema_version')!r} "
                           f"(this wbc-bench reads {SCHEMA_VERSION})")
    for k, typ in (("policy", str), ("protocol", dict), ("episodes", list), ("provenance", dict)):
        if not isinstance(data.get(k), typ):
            raise ResultsError(f"{path}: corrupt results file (field {k!r} missing or not a {typ.__name__})")
    for k in ("name", "hash", "categories"):
        if k not in data["protocol"]:
            raise ResultsError(f"{path}: corrupt results file (field 'protocol.{k}' missing)")
    for i, e in enumerate(data["episodes"]):
        if not isinstance(e, dict) or not {"key", "category", "level", "seed", "pis"} <= set(e):
            raise ResultsError(f"{path}: corrupt results file (field 'episodes[{i}]' incomplete)")
    if require_complete and not data.get("complete"):
        raise ResultsError(f"{path}: incomplete results file (field 'complete' is not true)")
    return data


def check_header(path: str | Path, data: dict[str, Any], policy: str, protocol_hash: str,
                 env_overrides: dict[str, Any]) -> None:
    """Raise :class:`ResultsError` if ``data`` is from another policy, protocol or env override."""
    if data["policy"] != policy:
        raise ResultsError(f"{path}: foreign results file: policy {data['policy']!r}, not {policy!r} "
                           "(choose another --out or delete it)")
    if data["protocol"]["hash"] != protocol_hash:
        raise ResultsError(f"{path}: foreign results file: protocol {data['protocol']['name']!r} with hash "
                           f"{data['protocol']['hash']}, not {protocol_hash} (the protocol or a ladder changed; "
                           "choose another --out or delete it)")
    if (data.get("env_overrides") or {}) != env_overrides:
        raise ResultsError(f"{path}: foreign results file: env_overrides {data.get('env_overrides')!r}, "
                           f"not {env_overrides!r}")


def package_versions(extra: tuple[str, ...] = ()) -> dict[str, str]:
    out = {}
    for p in _PACKAGES + extra:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            pass
    return out


def git_commit(start: str | Path | None = None) -> str | None:
    """The commit of the checkout holding the package, read from ``.git`` (no ``git`` process)."""
    here = Path(start) if start else Path(__file__).resolve()
    for d in [here, *here.parents]:
        g = d / ".git"
        if g.is_file():  # worktree / submodule: "gitdir: <path>"
            txt = g.read_text().strip()
            if txt.startswith("gitdir:"):
                g = (d / txt.split(":", 1)[1].strip()).resolve()
        if not g.is_dir():
            continue
        try:
            head = (g / "HEAD").read_text().strip()
        except OSError:
            return None
        if not head.startswith("ref:"):
            return head or None
        ref = head.split(":", 1)[1].strip()
        for base in (g, Path(str(g).split("/worktrees/")[0]) if "/worktrees/" in str(g) else g):
            f = base / ref
            if f.is_file():
                return f.read_text().strip() or None
            packed = base / "packed-refs"
            if packed.is_file():
                for line in packed.read_text().splitlines():
                    parts = line.split()
                    if len(parts) == 2 and parts[1] == ref:
                        return parts[0]
        return None
    return None


def source_hash() -> str:
    """sha256 of the installed wbc-bench sources (``*.py``, ``*.yaml`` of its packages).

    Identifies the code that produced a results file even when the working tree has
    uncommitted changes (which :func:`git_commit` cannot see).
    """
    import hashlib
    from importlib import resources

    h = hashlib.sha256()
    for pkg in ("wbc_bench", "wbc_bench.envs", "wbc_bench.controllers", "wbc_bench.baselines", "wbc_bench.tasks"):
        try:
            root = Path(str(resources.files(pkg)))
        except ModuleNotFoundError:
            continue
        files = sorted(p for ext in ("*.py", "*.yaml") for p in root.rglob(ext) if "__pycache__" not in p.parts)
        for f in files:
            h.update(f"{pkg}/{f.relative_to(root).as_posix()}\0".encode())
            h.update(f.read_bytes())
    return "sha256:" + h.hexdigest()


def now_iso() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def platform_info() -> dict[str, str]:
    return {"python": platform.python_version(), "platform": platform.platform(),
            "machine": platform.machine(), "cpu_count": str(os.cpu_count())}
