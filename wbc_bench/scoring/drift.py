"""Drift checks: do fresh results, and the pages rendered from results, match the committed ones?

::

    from wbc_bench.scoring.drift import compare_results, leaderboard_drift, rerun_drift
    compare_results("leaderboard/results/mcb_quick.json", "out/eval/mcb_quick.json")
    # -> [] or ["push/J28/seed1: pis.time_to_fall_s: 2.861 != 2.87 (rel diff 3.1e-03)", ...]
    rerun_drift("leaderboard/results/mcb_quick.json", workers=2)   # evaluate afresh, then compare
    leaderboard_drift()   # -> [] or ["leaderboard/index.html: differs from ... (first at line 12: ...)"]

:func:`compare_results` compares two results documents (or files) episode by episode:
the protocol (name, hash), the policy and its env overrides, the episode keys, each
episode's task (:data:`~wbc_bench.scoring.protocol.TASK_FIELDS`) and every PI, a number
within ``rel``/``abs_tol`` (``math.isclose``; a missing value — ``nan``, stored as
``null`` — matches only a missing value). Provenance, ``wall_s`` and the stored
aggregates are not compared: the aggregates follow from the PIs (the leaderboard
recomputes and checks them), the rest depends on the machine and the run.

:func:`rerun_drift` evaluates a results file's policy afresh on the shipped protocol of
its name (``tasks/protocols/<name>.yaml``, which must still have the file's hash) and
compares the new results with the file.

:func:`leaderboard_drift` renders the Markdown and HTML pages from a results directory
(:func:`~wbc_bench.scoring.leaderboard.collect`, which verifies every file's aggregates
and protocol hash) with the source line of the committed pages and compares them byte
for byte with the committed files; ``out_dir`` keeps the rendered pages.

Both return a list of differences, one line each (empty: no drift), so a test, a script
or a CI step can print them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from wbc_bench.scoring.protocol import TASK_FIELDS
from wbc_bench.scoring.results import read_results, sanitize

__all__ = ["compare_results", "rerun_drift", "leaderboard_drift", "DEFAULT_REL"]

#: Default relative tolerance of :func:`compare_results`: fixed seeds give the same PIs
#: on one machine kind and package set, up to the last bits of a float.
DEFAULT_REL = 1e-9


def _doc(x: str | Path | dict[str, Any]) -> tuple[str, dict[str, Any]]:
    if isinstance(x, dict):
        return "<document>", sanitize(x)
    return str(x), read_results(x)


def _num_diff(a: Any, b: Any, rel: float, abs_tol: float) -> str | None:
    """Why two stored PI values differ, or None (``None`` is a missing value: nan)."""
    if a is None or b is None:
        return None if a is None and b is None else f"{a!r} != {b!r}"
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)) or not isinstance(b, (int, float)):
        return None if a == b else f"{a!r} != {b!r}"
    if math.isnan(a) and math.isnan(b):
        return None
    if math.isclose(a, b, rel_tol=rel, abs_tol=abs_tol):
        return None
    d = abs(a - b) / max(abs(a), abs(b))
    return f"{a!r} != {b!r} (rel diff {d:.1e})"


def compare_results(a: str | Path | dict[str, Any], b: str | Path | dict[str, Any], *, rel: float = DEFAULT_REL,
                    abs_tol: float = 0.0, labels: tuple[str, str] | None = None) -> list[str]:
    """The differences between results ``a`` (e.g. the committed file) and ``b`` (a fresh
    run), one line each; ``[]`` when every episode's task and PIs agree.

    Args:
        a, b: results files (read and validated by
            :func:`~wbc_bench.scoring.results.read_results`) or results documents (as
            :func:`~wbc_bench.scoring.evaluate.evaluate` returns them).
        rel, abs_tol: tolerance of a numeric PI (``math.isclose``).
        labels: the names of ``a`` and ``b`` in the lines (default: the file paths, or
            ``"<document>"``).
    Returns:
        Lines ``"<episode key>: <field>: <a value> != <b value>"``, and lines naming a
        protocol, policy or override mismatch and the episodes only one side has.
    """
    name_a, da = _doc(a)
    name_b, db = _doc(b)
    if labels is not None:
        name_a, name_b = labels
    out: list[str] = []
    pa, pb = da["protocol"], db["protocol"]
    for k in ("name", "hash"):
        if pa.get(k) != pb.get(k):
            out.append(f"protocol.{k}: {pa.get(k)!r} != {pb.get(k)!r}")
    for k in ("policy", "env_overrides"):
        if da.get(k) != db.get(k):
            out.append(f"{k}: {da.get(k)!r} != {db.get(k)!r}")
    ea = {e["key"]: e for e in da["episodes"]}
    eb = {e["key"]: e for e in db["episodes"]}
    only_a = [k for k in ea if k not in eb]
    only_b = [k for k in eb if k not in ea]
    if only_a:
        out.append(f"episodes only in {name_a}: {only_a}")
    if only_b:
        out.append(f"episodes only in {name_b}: {only_b}")
    for key, x in ea.items():
        y = eb.get(key)
        if y is None:
            continue
        for f in TASK_FIELDS:
            if x.get(f) != y.get(f):
                out.append(f"{key}: {f}: {x.get(f)!r} != {y.get(f)!r}")
        pis_a, pis_b = x.get("pis") or {}, y.get("pis") or {}
        for k in sorted(set(pis_a) | set(pis_b)):
            if k not in pis_a or k not in pis_b:
                out.append(f"{key}: pis.{k}: only in {name_a if k in pis_a else name_b}")
                continue
            why = _num_diff(pis_a[k], pis_b[k], rel, abs_tol)
            if why:
                out.append(f"{key}: pis.{k}: {why}")
    return out


def rerun_drift(committed: str | Path, *, workers: int = 1, out: str | Path | None = None, rel: float = DEFAULT_REL,
                abs_tol: float = 0.0) -> list[str]:
    """Evaluate the policy of the results file ``committed`` afresh and compare
    (:func:`compare_results`); ``[]`` when every episode's PIs agree.

    The protocol is the shipped one of the file's protocol name; when its hash differs
    from the file's, nothing runs and the one line returned says so (the file is of
    another version of the protocol: regenerate it).

    Args:
        committed: a results file (e.g. ``leaderboard/results/mcb_quick.json``).
        workers: parallel episodes (the PIs do not depend on it).
        out: where the fresh results go (a new file; default: a temporary file,
            removed afterwards).
        rel, abs_tol: tolerance of a numeric PI.
    """
    import tempfile

    from wbc_bench.scoring.evaluate import evaluate
    from wbc_bench.scoring.protocol import load_protocol

    data = read_results(committed)
    proto = load_protocol(data["protocol"]["name"])
    if proto.hash != data["protocol"]["hash"]:
        return [f"protocol.hash: {committed} has {data['protocol']['hash']}, the shipped protocol "
                f"{proto.name!r} ({proto.path}) has {proto.hash}: regenerate the file"]
    with tempfile.TemporaryDirectory(prefix="wbc-drift-") as tmp:
        dest = Path(out) if out is not None else Path(tmp) / Path(committed).name
        fresh = evaluate(data["policy"], proto, workers=workers, out=dest,
                         env_overrides=data.get("env_overrides") or {}, progress=False)
    return compare_results(committed, fresh, rel=rel, abs_tol=abs_tol, labels=(str(committed), "the fresh run"))


def _first_diff_line(a: bytes, b: bytes) -> str:
    la, lb = a.splitlines(), b.splitlines()
    for i, (x, y) in enumerate(zip(la, lb), 1):
        if x != y:
            return f"first at line {i}: {x[:120]!r} != {y[:120]!r}"
    return f"{len(la)} != {len(lb)} lines" if len(la) != len(lb) else "line endings differ"


def leaderboard_drift(results_dir: str | Path = "leaderboard/results", md: str | Path = "leaderboard/LEADERBOARD.md",
                      html: str | Path = "leaderboard/index.html", *, source: str = "leaderboard/results/*.json",
                      out_dir: str | Path | None = None) -> list[str]:
    """The differences between the pages rendered from ``results_dir`` and the committed
    ``md`` and ``html`` files (byte for byte), one line per differing file; ``[]`` when
    both match.

    Args:
        results_dir: the results files to render (every ``*.json``; an invalid one is a
            :class:`~wbc_bench.scoring.results.ResultsError`).
        md, html: the committed pages.
        source: the results glob the pages name in their header (``wbc-bench
            leaderboard`` writes its ``--results`` directory there; the committed pages
            name ``leaderboard/results/*.json``).
        out_dir: where to write the rendered ``LEADERBOARD.md`` and ``index.html``
            (default: a temporary directory, removed afterwards).
    """
    import tempfile

    from wbc_bench.scoring.leaderboard import collect, render_html, render_markdown
    from wbc_bench.scoring.results import atomic_write_text

    results = collect(results_dir)
    out: list[str] = []
    with tempfile.TemporaryDirectory(prefix="wbc-leaderboard-") as tmp:
        d = Path(out_dir) if out_dir is not None else Path(tmp)
        for committed, text, name in ((Path(md), render_markdown(results, source), "LEADERBOARD.md"),
                                      (Path(html), render_html(results, source), "index.html")):
            atomic_write_text(d / name, text)  # as `wbc-bench leaderboard` writes it
            new = (d / name).read_bytes()
            try:
                old = committed.read_bytes()
            except OSError as e:
                out.append(f"{committed}: cannot read: {e}")
                continue
            if old != new:
                out.append(f"{committed}: differs from the page rendered from {results_dir} "
                           f"({_first_diff_line(old, new)}); regenerate with `wbc-bench leaderboard`")
    return out
