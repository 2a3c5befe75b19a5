"""The scoring subcommands of ``wbc-bench``: evaluate, score, leaderboard, export-eurobench.

:func:`add_parsers` is called by :func:`wbc_bench.cli.main`; the implementations live in
this package.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

__all__ = ["add_parsers", "add_trust_argument", "apply_trust"]


def add_trust_argument(p: argparse.ArgumentParser) -> None:
    """``--trust``: allow an ``sb3:`` checkpoint from outside the repository."""
    p.add_argument("--trust", action="store_true",
                   help="allow loading an sb3: checkpoint from outside the repository (a pickle can run code)")


def apply_trust(a: argparse.Namespace) -> None:
    """With ``--trust``, set the variable SB3Policy reads (inherited by spawned workers
    and passed to Ray workers)."""
    if getattr(a, "trust", False):
        from wbc_bench.baselines.sb3_policy import TRUST_ENV_VAR

        os.environ[TRUST_ENV_VAR] = "1"


def _eval_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--policy", required=True, help="registered policy name, module:Class or sb3:PATH")
    p.add_argument("--protocol", default="quick", help="protocol name (tasks/protocols/NAME.yaml) or a YAML path")
    p.add_argument("--workers", type=int, default=1, help="parallel episodes (processes or Ray CPUs)")
    p.add_argument("--backend", choices=("local", "ray"), default="local")
    p.add_argument("--address", default=None, help="Ray cluster address (ray backend; default: a local runtime)")
    p.add_argument("--out", default=None, help="results JSON (default out/eval/<policy>_<protocol>.json); "
                   "re-running resumes it")
    p.add_argument("--env", action="append", default=[], metavar="KEY=VALUE",
                   help="env kwarg for every episode: control, frame_skip, flat_obs, privileged (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_trust_argument(p)


def _evaluate(a: argparse.Namespace, trajectories: str | None = None) -> dict:
    from wbc_bench.scoring.evaluate import evaluate, parse_env_overrides

    apply_trust(a)
    return evaluate(a.policy, a.protocol, workers=a.workers, backend=a.backend, address=a.address, out=a.out,
                    save_trajectories=trajectories, env_overrides=parse_env_overrides(a.env), progress=not a.quiet)


def _guard(fn):
    def run(a: argparse.Namespace) -> int:
        try:
            return fn(a)
        except (FileNotFoundError, ValueError) as e:
            print(f"wbc-bench {a.cmd}: error: {e}", file=sys.stderr)
            return 2
        except _EvaluationCrashed as e:
            print(f"wbc-bench {a.cmd}: error: {e}", file=sys.stderr)
            return 3
    return run


@_guard
def cmd_evaluate(a: argparse.Namespace) -> int:
    from wbc_bench.scoring.evaluate import default_out
    from wbc_bench.scoring.gate import check_bars, render_score

    doc = _evaluate(a, a.save_trajectories)
    out = a.out or default_out(a.policy, doc["protocol"]["name"])
    if not a.quiet:
        print(render_score(check_bars(doc, {}), title="wbc-bench evaluate"), end="")
    print(f"results: {out}")
    return 0


@_guard
def cmd_score(a: argparse.Namespace) -> int:
    import tempfile

    from wbc_bench.scoring.gate import check_bars, parse_bars, render_score

    from wbc_bench.scoring.results import read_results, source_hash

    bars = parse_bars(a.fail_under)
    baseline = read_results(a.baseline) if a.baseline else None
    if baseline is not None:  # fail fast, before the evaluation
        from wbc_bench.scoring.protocol import load_protocol

        if baseline["protocol"]["hash"] != load_protocol(a.protocol).hash:
            raise ValueError(f"--baseline {a.baseline}: protocol {baseline['protocol']['name']!r} with another hash "
                             f"than {a.protocol!r} now (the protocol or a ladder changed): re-run the baseline")
    if a.out is None:  # a gate scores the code as it is now: a fresh evaluation, unless --out resumes one
        with tempfile.TemporaryDirectory(prefix="wbc-bench-score-") as d:
            a.out = str(Path(d) / "results.json")
            doc = _run_for_gate(a)
    else:
        if Path(a.out).is_file():
            old, now = read_results(a.out).get("provenance", {}).get("source_hash"), source_hash()
            if old != now:
                raise ValueError(f"--out {a.out}: computed by other wbc-bench sources (source_hash {str(old)[:12]}, "
                                 f"now {now[:12]}); a gate scores the code as it is: delete it or drop --out")
        doc = _run_for_gate(a)
    table = check_bars(doc, bars, baseline, a.tolerance)
    print(render_score(table, a.format), end="" if a.format == "markdown" else "\n")
    return 0 if table["passed"] else 1


def _run_for_gate(a: argparse.Namespace) -> dict:
    """The evaluation of ``score``; a crash in it (not a bad argument) is exit 3, so that
    CI tells a broken policy or env from a score below its bar (exit 1)."""
    try:
        return _evaluate(a)
    except (FileNotFoundError, ValueError):
        raise
    except Exception as e:  # noqa: BLE001 - reported, not hidden
        import traceback

        traceback.print_exc()
        raise _EvaluationCrashed(f"the evaluation crashed: {type(e).__name__}: {e}") from e


class _EvaluationCrashed(Exception):
    pass


@_guard
def cmd_leaderboard(a: argparse.Namespace) -> int:
    from wbc_bench.scoring.leaderboard import write_leaderboard

    res = write_leaderboard(a.results, a.md, a.html)
    print(f"leaderboard: {len(res)} results from {a.results} -> {a.md}, {a.html}")
    return 0


@_guard
def cmd_export(a: argparse.Namespace) -> int:
    from wbc_bench.scoring.eurobench import export_eurobench

    runs = export_eurobench(a.results, a.out, a.trajectories)
    print(f"export-eurobench: {len(runs)} runs -> {a.out}")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Add the scoring subcommands to the ``wbc-bench`` parser."""
    e = sub.add_parser("evaluate", help="run a policy on an evaluation protocol, write a results JSON")
    _eval_args(e)
    e.add_argument("--save-trajectories", default=None, metavar="DIR",
                   help="also write one compressed .npz per episode (for export-eurobench)")
    e.set_defaults(fn=cmd_evaluate)

    s = sub.add_parser("score", help="scoring table of a policy on a protocol; exit 1 below a --fail-under bar")
    _eval_args(s)
    s.set_defaults(out=None)
    for act in s._actions:
        if act.dest == "out":
            act.help = "results JSON to write or resume (default: a fresh evaluation in a temporary file)"
    s.add_argument("--fail-under", action="append", default=[], metavar="CATEGORY=VALUE",
                   help="minimum category score (or overall=VALUE for the IQM); repeatable")
    s.add_argument("--baseline", default=None, metavar="RESULTS",
                   help="results JSON of the same protocol (e.g. main's): fail where a score drops below its score")
    s.add_argument("--tolerance", type=float, default=0.0,
                   help="with --baseline: allowed drop of each score (default 0: the scores are deterministic)")
    s.add_argument("--format", choices=("markdown", "json"), default="markdown")
    s.set_defaults(fn=cmd_score)

    lb = sub.add_parser("leaderboard", help="merge leaderboard/results/*.json into LEADERBOARD.md and index.html")
    lb.add_argument("--results", default="leaderboard/results", help="directory of results JSON files")
    lb.add_argument("--md", default="leaderboard/LEADERBOARD.md", help="Markdown output (default: %(default)s)")
    lb.add_argument("--html", default="leaderboard/index.html", help="HTML output (default: %(default)s)")
    lb.set_defaults(fn=cmd_leaderboard)

    x = sub.add_parser("export-eurobench", help="write EUROBENCH-style CSV inputs and PI YAML files per run")
    x.add_argument("results", help="a results JSON")
    x.add_argument("--out", required=True, help="output directory")
    x.add_argument("--trajectories", default=None,
                   help="directory of the .npz trajectories (default: the one recorded in the results file)")
    x.set_defaults(fn=cmd_export)

