"""The scoring subcommands of ``wbc-bench``: evaluate, score, leaderboard, export-eurobench.

:func:`add_parsers` is called by :func:`wbc_bench.cli.main`; the implementations live in
this package.

Exit codes (:mod:`wbc_bench.scoring.errors`; :data:`EXIT_CODES_HELP`): 0 success; 1
``score`` below a bar; 2 bad input; 3 the evaluation crashed; 130 interrupted. A command
that runs episodes does it in two phases, so that the code says which one failed:

1. pre-flight (:func:`preflight`): the arguments, the policy (registered name,
   importable ``module:Class``, or an ``sb3:`` checkpoint that passes every check before
   unpickling), the protocol, the env overrides and the output paths (an existing
   results file or checkpoint must belong to this evaluation). Any error here is exit 2
   and no episode has run.
2. the episodes (:func:`run_episodes`): any exception raised while they run — an
   :class:`~wbc_bench.scoring.errors.EvaluationError` or
   :class:`~wbc_bench.scoring.errors.WorkerLost` from the runner, or any other exception
   escaping from it — is exit 3 (with its traceback on stderr), except a results or
   checkpoint file refused by the runner
   (:class:`~wbc_bench.scoring.results.ResultsError`, exit 2). ``KeyboardInterrupt`` is
   exit 130 with a one-line message (naming the checkpoint that a re-run resumes).

:func:`report_exception` maps an exception to its code and message for every
subcommand (also ``run`` and ``train`` in :mod:`wbc_bench.cli`).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import math
import os
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wbc_bench.scoring.errors import (EXIT_BAD_INPUT, EXIT_CRASHED, EXIT_INTERRUPTED, EvaluationError, WorkerLost)

__all__ = ["add_parsers", "add_trust_argument", "apply_trust", "report_exception", "check_policy",
           "check_env_overrides", "check_output_file", "preflight", "run_episodes", "EpisodePhaseCrashed",
           "EXIT_CODES_HELP", "EvaluationJob"]

#: The exit-code table, as printed by ``wbc-bench --help`` and the subcommands' help.
EXIT_CODES_HELP = """exit codes:
  0    success (score: every score at or above its bar)
  1    score only: a score below its --fail-under bar or the --baseline's score
  2    bad input, found before any episode ran: arguments, policy, protocol,
       results/baseline files, output paths
  3    the evaluation crashed: an episode raised (policy or env error, NaN action,
       controller exception) or a worker was lost; the traceback is printed
  130  interrupted (Ctrl-C); evaluate keeps its checkpoint: re-run to resume
"""


class EpisodePhaseCrashed(Exception):
    """An exception other than :class:`EvaluationError` that escaped from the episode
    phase (``__cause__`` is the original); exit 3."""


def add_trust_argument(p: argparse.ArgumentParser) -> None:
    """``--trust``: allow an ``sb3:`` checkpoint that is not a trusted file."""
    p.add_argument("--trust", action="store_true",
                   help="allow loading an sb3: checkpoint that is not tracked in this repository or whose "
                        "metadata.json records no sha256 of its files (a pickle can run code)")


def apply_trust(a: argparse.Namespace) -> None:
    """With ``--trust``, set the variable SB3Policy reads (inherited by spawned workers
    and passed to Ray workers)."""
    if getattr(a, "trust", False):
        from wbc_bench.baselines.sb3_policy import TRUST_ENV_VAR

        os.environ[TRUST_ENV_VAR] = "1"


# --------------------------------------------------------------------------- exit codes
def _bad_input_types() -> tuple[type[BaseException], ...]:
    import gymnasium as gym

    return (ValueError, TypeError, KeyError, OSError, gym.error.Error)


def report_exception(cmd: str, e: BaseException, resume_hint: str | None = None) -> int:
    """Print the message of ``e`` (and, for a crash, its traceback) to stderr and return
    the exit code: 130 for ``KeyboardInterrupt``, 3 for an :class:`EvaluationError` or
    :class:`EpisodePhaseCrashed`, 2 for bad input (``ValueError`` — which covers the
    protocol, results and checkpoint errors —, ``TypeError``, ``KeyError``, ``OSError``,
    gymnasium's errors), 3 for anything else (an unexpected crash)."""
    prog = f"wbc-bench {cmd}"
    if isinstance(e, KeyboardInterrupt):
        print(f"{prog}: interrupted" + (f"; {resume_hint}" if resume_hint else ""), file=sys.stderr)
        return EXIT_INTERRUPTED
    if isinstance(e, EvaluationError):
        if e.__cause__ is not None:
            traceback.print_exception(e.__cause__, file=sys.stderr)
        where = f" (episode {e.key})" if e.key and e.key not in str(e) else ""
        what = "a worker was lost" if isinstance(e, WorkerLost) else "the evaluation crashed"
        print(f"{prog}: error: {what}{where}: {e}", file=sys.stderr)
        return EXIT_CRASHED
    if isinstance(e, EpisodePhaseCrashed):
        cause = e.__cause__ or e
        traceback.print_exception(cause, file=sys.stderr)
        print(f"{prog}: error: the evaluation crashed: {type(cause).__name__}: {cause}", file=sys.stderr)
        return EXIT_CRASHED
    if isinstance(e, _bad_input_types()):
        msg = e.args[0] if isinstance(e, KeyError) and len(e.args) == 1 and isinstance(e.args[0], str) else e
        print(f"{prog}: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    traceback.print_exception(e, file=sys.stderr)
    print(f"{prog}: error: crashed: {type(e).__name__}: {e}", file=sys.stderr)
    return EXIT_CRASHED


def _guard(fn):
    def run(a: argparse.Namespace) -> int:
        try:
            return fn(a)
        except (Exception, KeyboardInterrupt) as e:  # noqa: BLE001 - every exception has its exit code
            return report_exception(a.cmd, e, _resume_hint(a))
    run.__doc__ = fn.__doc__
    return run


def _resume_hint(a: argparse.Namespace) -> str | None:
    ckpt = getattr(a, "_checkpoint", None)
    if ckpt is not None and Path(ckpt).is_file():
        return f"finished episodes are kept in {ckpt}: re-run the same command to resume"
    return None


# --------------------------------------------------------------------------- pre-flight
def check_policy(policy: str) -> None:
    """``ValueError`` unless ``policy`` is a registered name, an importable
    ``module:Class`` or an ``sb3:PATH`` checkpoint that passes every check before
    unpickling (:func:`~wbc_bench.baselines.sb3_policy.verify_checkpoint`: its files, the
    trust rule, the sha256 of its files; a plain model zip:
    :func:`~wbc_bench.baselines.sb3_policy.verify_plain_model`)."""
    from wbc_bench.controllers import POLICIES

    if policy in POLICIES:
        return
    if policy.startswith("sb3:"):
        from wbc_bench.baselines.sb3_policy import plain_model, verify_checkpoint, verify_plain_model

        try:
            (verify_plain_model if plain_model(policy[4:]) is not None else verify_checkpoint)(policy[4:])
        except ValueError as e:
            raise ValueError(f"cannot load policy {policy!r}: {e}") from e
        return
    mod, _, cls = policy.partition(":")
    if not mod or not cls:
        raise ValueError(f"unknown policy {policy!r}; registered: {sorted(POLICIES)} (or give 'module:Class' "
                         "or 'sb3:PATH')")
    try:
        obj = getattr(importlib.import_module(mod), cls)
    except Exception as e:  # noqa: BLE001 - an import that fails in any way is a bad policy name
        raise ValueError(f"cannot load policy {policy!r}: {type(e).__name__}: {e}") from e
    if not callable(obj):
        raise ValueError(f"policy {policy!r}: {mod}.{cls} is not callable (expected a class or factory)")


def check_env_overrides(overrides: dict[str, Any]) -> None:
    """``ValueError`` unless the ``--env`` overrides are allowed keys with valid values."""
    from wbc_bench.scoring.evaluate import ENV_OVERRIDE_KEYS

    bad = sorted(set(overrides) - set(ENV_OVERRIDE_KEYS))
    if bad:
        raise ValueError(f"--env: override(s) {bad} not allowed; valid: {list(ENV_OVERRIDE_KEYS)} "
                         "(they would change the task)")
    if "control" in overrides and overrides["control"] not in ("torque", "pd"):
        raise ValueError(f"--env control={overrides['control']!r}; valid: torque, pd")
    fs = overrides.get("frame_skip")
    if "frame_skip" in overrides and (isinstance(fs, bool) or not isinstance(fs, int) or fs < 1):
        raise ValueError(f"--env frame_skip={fs!r} must be a positive integer")
    for k in ("flat_obs", "privileged"):
        if k in overrides and not isinstance(overrides[k], bool):
            raise ValueError(f"--env {k}={overrides[k]!r} must be true or false")
    if "robot" in overrides:
        from wbc_bench.robots import list_robots

        if overrides["robot"] not in list_robots():
            raise ValueError(f"--env robot={overrides['robot']!r}; valid: {', '.join(list_robots())}")


def check_protocol_robot(proto: Any, overrides: dict[str, Any]) -> None:
    """``ValueError`` naming the categories of ``proto`` whose env does not simulate the
    ``robot`` of ``overrides`` (their scenes are built for the TORO-like body)."""
    robot = overrides.get("robot")
    if robot is None:
        return
    import gymnasium as gym

    import wbc_bench  # noqa: F401

    bad = []
    for name, cat in proto.categories.items():
        cls = gym.spec(cat.env).entry_point
        mod, _, attr = cls.partition(":")
        env_cls = getattr(importlib.import_module(mod), attr)
        ok = getattr(env_cls, "supported_robots", None)
        if ok is not None and robot not in ok:
            bad.append(f"{name} ({cat.env})")
    if bad:
        raise ValueError(f"--env robot={robot!r}: protocol {proto.name!r} has categories whose scene is built for "
                         f"the TORO-like robot: {', '.join(bad)} (protocol quick runs on every robot)")


def _check_parents(p: Path, what: str) -> None:
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"{what} {p}: {parent} is a file, not a directory")
            return


def check_output_file(path: str | Path, what: str) -> Path:
    """``path`` as a :class:`Path` if a file can be written there: not an existing
    directory, and no existing non-directory among its parents (``ValueError``)."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{what} {p}: is a directory")
    _check_parents(p, what)
    return p


def _check_output_dir(path: str | Path, what: str) -> Path:
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{what} {p}: is an existing file, not a directory")
    _check_parents(p, what)
    return p


@dataclass
class EvaluationJob:
    """What the pre-flight checked: the loaded protocol, env overrides and output paths."""

    protocol: Any
    overrides: dict[str, Any]
    out: Path
    trajectories: Path | None


def preflight(a: argparse.Namespace, out: str | Path | None, trajectories: str | None = None) -> EvaluationJob:
    """Every check of ``evaluate`` / ``score`` before an episode runs (raises on bad input).

    ``out``: the results file (``None``: ``out/eval/<policy>_<protocol>.json``, which must
    lie under ``out/eval``). An existing results file or checkpoint there must be one of
    this policy, protocol and env overrides."""
    from wbc_bench.scoring.evaluate import checkpoint_path, default_out, parse_env_overrides
    from wbc_bench.scoring.protocol import load_protocol
    from wbc_bench.scoring.results import check_header, read_results

    apply_trust(a)
    if a.workers < 1:
        raise ValueError(f"--workers {a.workers} must be >= 1")
    if a.backend == "ray" and importlib.util.find_spec("ray") is None:
        raise ValueError("the ray backend needs Ray: pip install 'wbc-bench[ray]'")
    overrides = parse_env_overrides(a.env)
    check_env_overrides(overrides)
    check_policy(a.policy)
    proto = load_protocol(a.protocol)
    check_protocol_robot(proto, overrides)
    if out is None:
        out = default_out(a.policy, proto.name)
        base = (Path("out") / "eval").resolve()
        if not out.resolve().is_relative_to(base):
            raise ValueError(f"the default results file {out} lies outside {base}: give --out")
    out = check_output_file(out, "--out")
    for f, complete in ((out, True), (checkpoint_path(out), False)):
        if f.exists():
            check_header(f, read_results(f, require_complete=complete), a.policy, proto.hash, overrides)
    traj = _check_output_dir(trajectories, "--save-trajectories") if trajectories else None
    return EvaluationJob(proto, overrides, out, traj)


def run_episodes(a: argparse.Namespace, job: EvaluationJob) -> dict:
    """Run the evaluation of a pre-flighted job; an exception from the episodes is an
    :class:`EvaluationError` (as raised) or :class:`EpisodePhaseCrashed` (anything else
    but a refused results file and ``KeyboardInterrupt``)."""
    from wbc_bench.scoring.evaluate import checkpoint_path, evaluate
    from wbc_bench.scoring.results import ResultsError

    a._checkpoint = checkpoint_path(job.out)
    try:
        return evaluate(a.policy, job.protocol, workers=a.workers, backend=a.backend, address=a.address,
                        out=job.out, save_trajectories=job.trajectories, env_overrides=job.overrides,
                        progress=not a.quiet)
    except (EvaluationError, ResultsError):
        raise
    except Exception as e:  # noqa: BLE001 - reported with its traceback, exit 3
        raise EpisodePhaseCrashed(f"{type(e).__name__}: {e}") from e


# --------------------------------------------------------------------------- commands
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


@_guard
def cmd_evaluate(a: argparse.Namespace) -> int:
    from wbc_bench.scoring.gate import check_bars, render_score

    job = preflight(a, a.out, a.save_trajectories)
    doc = run_episodes(a, job)
    if not a.quiet:
        print(render_score(check_bars(doc, {}), title="wbc-bench evaluate"), end="")
    print(f"results: {job.out}")
    return 0


@_guard
def cmd_score(a: argparse.Namespace) -> int:
    import tempfile

    from wbc_bench.scoring.gate import OVERALL, check_bars, parse_bars, render_score
    from wbc_bench.scoring.protocol import check_results_protocol
    from wbc_bench.scoring.results import read_results, source_hash

    bars = parse_bars(a.fail_under)
    if not (math.isfinite(a.tolerance) and 0.0 <= a.tolerance <= 1.0):
        raise ValueError(f"--tolerance {a.tolerance!r} must be in [0, 1]")
    baseline = read_results(a.baseline) if a.baseline else None

    def checks(out: str | Path) -> EvaluationJob:
        job = preflight(a, out)
        proto = job.protocol
        unknown = sorted(set(bars) - set(proto.categories) - {OVERALL})
        if unknown:
            raise ValueError(f"--fail-under: unknown categor{'y' if len(unknown) == 1 else 'ies'} {unknown}; "
                             f"this protocol has {sorted(proto.categories)} and {OVERALL!r}")
        if baseline is not None:
            if baseline["protocol"]["hash"] != proto.hash:
                raise ValueError(f"--baseline {a.baseline}: protocol {baseline['protocol']['name']!r} with another "
                                 f"hash than {a.protocol!r} now (the protocol or a ladder changed): "
                                 "re-run the baseline")
            check_results_protocol(a.baseline, baseline)  # the hash is the one of its own content
        return job

    if a.out is None:  # a gate scores the code as it is now: a fresh evaluation, unless --out resumes one
        with tempfile.TemporaryDirectory(prefix="wbc-bench-score-") as d:
            doc = run_episodes(a, checks(Path(d) / "results.json"))
    else:
        job = checks(a.out)
        if job.out.is_file():
            old, now = read_results(job.out).get("provenance", {}).get("source_hash"), source_hash()
            if old != now:
                raise ValueError(f"--out {a.out}: computed by other wbc-bench sources (source_hash {str(old)[:12]}, "
                                 f"now {now[:12]}); a gate scores the code as it is: delete it or drop --out")
        doc = run_episodes(a, job)
    table = check_bars(doc, bars, baseline, a.tolerance)
    print(render_score(table, a.format), end="" if a.format == "markdown" else "\n")
    return 0 if table["passed"] else 1


@_guard
def cmd_leaderboard(a: argparse.Namespace) -> int:
    from wbc_bench.scoring.leaderboard import write_leaderboard

    res = write_leaderboard(a.results, a.md, a.html)
    print(f"leaderboard: {len(res)} results from {a.results} -> {a.md}, {a.html}")
    return 0


@_guard
def cmd_export(a: argparse.Namespace) -> int:
    from wbc_bench.scoring.eurobench import export_eurobench

    runs = export_eurobench(a.results, a.out, a.trajectories, force=a.force)
    print(f"export-eurobench: {len(runs)} runs -> {a.out}")
    return 0


def _parser(sub: argparse._SubParsersAction, name: str, help: str) -> argparse.ArgumentParser:
    return sub.add_parser(name, help=help, description=help, epilog=EXIT_CODES_HELP,
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Add the scoring subcommands to the ``wbc-bench`` parser."""
    e = _parser(sub, "evaluate", "run a policy on an evaluation protocol, write a results JSON")
    _eval_args(e)
    e.add_argument("--save-trajectories", default=None, metavar="DIR",
                   help="also write one compressed .npz per episode (for export-eurobench)")
    e.set_defaults(fn=cmd_evaluate)

    s = _parser(sub, "score", "scoring table of a policy on a protocol; exit 1 below a --fail-under bar")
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

    lb = _parser(sub, "leaderboard", "merge leaderboard/results/*.json into LEADERBOARD.md and index.html "
                 "(aggregates recomputed from the episodes; a file whose stored ones differ is refused)")
    lb.add_argument("--results", default="leaderboard/results",
                    help="directory of results JSON files (must exist and hold at least one *.json)")
    lb.add_argument("--md", default="leaderboard/LEADERBOARD.md", help="Markdown output (default: %(default)s)")
    lb.add_argument("--html", default="leaderboard/index.html", help="HTML output (default: %(default)s)")
    lb.set_defaults(fn=cmd_leaderboard)

    x = _parser(sub, "export-eurobench", "write EUROBENCH-style CSV inputs and PI YAML files per run")
    x.add_argument("results", help="a results JSON")
    x.add_argument("--out", required=True, help="output directory (new or empty, unless --force)")
    x.add_argument("--force", action="store_true",
                   help="write into a non-empty --out directory, overwriting files of the same names")
    x.add_argument("--trajectories", default=None,
                   help="directory of the .npz trajectories (default: the one recorded in the results file)")
    x.set_defaults(fn=cmd_export)
