"""``wbc-bench score``: the scoring table of a policy on a protocol, and a CI gate.

``--fail-under CATEGORY=VALUE`` (repeatable; ``overall=VALUE`` for the IQM) makes the
command exit 1 when that score is below the bar, 0 when every bar is met; bad input (an
unknown category, a malformed, out-of-range or repeated bar, a results file made by
other sources, a baseline of another protocol or whose protocol hash does not match its
content) exits 2 before any episode runs, an evaluation that crashed exits 3, an
interrupted one 130 (:mod:`wbc_bench.scoring.errors`, :mod:`wbc_bench.scoring.commands`).

``--baseline FILE`` (a results file of the same protocol, e.g. the main branch's or
another policy's) adds a relative gate: every category and the overall IQM must score at
least the baseline's minus ``--tolerance`` (default 0: the scores of a fixed protocol
and fixed seeds are deterministic, so any drop is a regression).

The scores are recomputed from the results' episodes (:func:`check_bars` does not trust
a file's stored ``aggregates``), and ``score --out FILE`` refuses a complete FILE that
other wbc-bench sources produced (``provenance.source_hash``): a gate scores the code as
it is now.
"""

from __future__ import annotations

import json
import math
from typing import Any, Sequence

__all__ = ["parse_bars", "check_bars", "render_score", "OVERALL"]

OVERALL = "overall"


def parse_bars(items: Sequence[str] | None) -> dict[str, float]:
    """``["stand=0.9", "overall=0.5"]`` -> ``{"stand": 0.9, "overall": 0.5}``."""
    bars: dict[str, float] = {}
    for it in items or ():
        k, sep, v = it.partition("=")
        try:
            val = float(v)
        except ValueError:
            val = math.nan
        if not sep or not k or not math.isfinite(val):
            raise ValueError(f"--fail-under {it!r}: expected CATEGORY=NUMBER, e.g. stand=0.9")
        if not 0.0 <= val <= 1.0:
            raise ValueError(f"--fail-under {it!r}: scores lie in [0, 1], a bar of {val:g} "
                             f"{'always passes' if val < 0 else 'never passes'}")
        k = k.strip()
        if k in bars:
            raise ValueError(f"--fail-under: {k!r} given twice ({bars[k]:g} and {val:g})")
        bars[k] = val
    return bars


def check_bars(results: dict[str, Any], bars: dict[str, float], baseline: dict[str, Any] | None = None,
               tolerance: float = 0.0) -> dict[str, Any]:
    """Per category (and ``overall``): score, CI, bar and whether it passes; the scores
    recomputed from ``results["episodes"]`` (not the file's stored aggregates). With a
    ``baseline`` results document (same protocol hash, else ``ValueError``) each row also
    needs score >= the baseline's score - ``tolerance``."""
    from wbc_bench.scoring.aggregate import aggregate

    agg = aggregate(results["protocol"], results["episodes"])
    base = None
    if baseline is not None:
        if baseline["protocol"]["hash"] != results["protocol"]["hash"]:
            raise ValueError(f"--baseline: protocol {baseline['protocol']['name']!r} ({baseline['protocol']['hash'][:19]}…) "
                             f"is not the evaluated one, {results['protocol']['name']!r} "
                             f"({results['protocol']['hash'][:19]}…): scores of different protocols do not compare")
        if not (math.isfinite(tolerance) and 0.0 <= tolerance <= 1.0):
            raise ValueError(f"--tolerance {tolerance!r} must be in [0, 1]")
        b = aggregate(baseline["protocol"], baseline["episodes"])
        base = {c: a["score"] for c, a in b["categories"].items()} | {OVERALL: b["overall"]["iqm"]}
    unknown = sorted(set(bars) - set(agg["categories"]) - {OVERALL})
    if unknown:
        raise ValueError(f"--fail-under: unknown categor{'y' if len(unknown) == 1 else 'ies'} {unknown}; "
                         f"this protocol has {sorted(agg['categories'])} and {OVERALL!r}")
    rows: dict[str, Any] = {}
    for c, a in agg["categories"].items():
        rows[c] = {"score": a["score"], "ci95": a["ci95"], "max_survived": a["max_survived"], "unit": a["unit"],
                   "parameter": a["parameter"], "fall_rate": a["fall_rate"], "bar": bars.get(c)}
    o = agg["overall"]
    rows[OVERALL] = {"score": o["iqm"], "ci95": o["ci95"], "max_survived": None, "unit": "", "parameter": "IQM",
                     "fall_rate": None, "bar": bars.get(OVERALL)}
    for c, r in rows.items():
        s = r["score"]
        r["passed"] = None if r["bar"] is None else bool(s is not None and s >= r["bar"] - 1e-12)
        r["baseline"] = None if base is None else base.get(c)
        if base is not None:  # a baseline without a score here (None) is no bar; a candidate without one fails
            ok = r["baseline"] is None or bool(s is not None and s >= r["baseline"] - tolerance - 1e-12)
            r["passed"] = ok if r["passed"] is None else (r["passed"] and ok)
    return {"policy": results["policy"], "protocol": results["protocol"]["name"],
            "protocol_hash": results["protocol"]["hash"], "rows": rows,
            "baseline": None if baseline is None else baseline["policy"], "tolerance": tolerance,
            "passed": all(r["passed"] is not False for r in rows.values())}


def _f(v: Any, fmt: str) -> str:
    return "–" if v is None else format(v, fmt)


def render_score(table: dict[str, Any], fmt: str = "markdown", title: str = "wbc-bench score") -> str:
    """The score table as Markdown (headed ``title: `policy` on protocol ...``) or JSON."""
    if fmt == "json":
        return json.dumps(table, indent=1)
    if fmt != "markdown":
        raise ValueError(f"--format {fmt!r}; valid: markdown, json")
    L = [f"{title}: `{table['policy']}` on protocol `{table['protocol']}` ({table['protocol_hash'][:19]}…)"
         + (f", baseline `{table['baseline']}` (tolerance {table['tolerance']:g})" if table.get("baseline") else ""), "",
         "| category | score | 95 % CI | max survived | fall rate | fail-under | baseline | status |",
         "|---|---|---|---|---|---|---|---|"]
    for c, r in table["rows"].items():
        ci = "–" if not r["ci95"] else f"[{r['ci95'][0]:.2f}, {r['ci95'][1]:.2f}]"
        ms = "–" if r["max_survived"] is None else f"{r['max_survived']:g} {r['unit']}"
        st = "–" if r["passed"] is None else ("pass" if r["passed"] else "**FAIL**")
        name = f"{c} (IQM)" if c == OVERALL else c
        L.append(f"| {name} | {_f(r['score'], '.3f')} | {ci} | {ms} | {_f(r['fall_rate'], '.2f')} | "
                 f"{_f(r['bar'], 'g')} | {_f(r.get('baseline'), '.3f')} | {st} |")
    if any(r["passed"] is not None for r in table["rows"].values()):
        L += ["", "result: " + ("PASS" if table["passed"] else
                                "FAIL (a category is below its --fail-under bar or the baseline's score)")]
    return "\n".join(L) + "\n"
