"""Command-line interface: ``wbc-bench list``, ``run``, the scoring commands and ``train``.

The scoring commands ``evaluate``, ``score``, ``leaderboard`` and ``export-eurobench`` are
implemented in :mod:`wbc_bench.scoring.commands`; ``train`` (stable-baselines3 agents) in
:mod:`wbc_bench.baselines.train`.

``wbc-bench run ENV [--policy NAME] [--seconds S] [--seed N] [--video FILE] [--plot FILE]
[--env-kwarg KEY=VALUE ...] [--json] [--quiet] [--trust] [--force]`` runs one episode
(defaults: ``pd_hold``, 10 s, seed 0) with a progress bar and prints a summary (survived,
CoM error, max torque ratio, energy). ``--video`` writes an MP4 and a PNG of its middle
frame beside it (``FILE`` with the suffix ``.png``), or only a PNG of the last frame when
the name ends in ``.png``; ``--plot`` writes a PNG of CoM and CoP over time. Before the
episode runs, ``run`` refuses (exit 2) an output path that already exists unless
``--force`` (alias ``--overwrite``), and two outputs that would write the same file
(``--video x.mp4 --plot x.png``); ``--trust`` allows an ``sb3:PATH`` checkpoint that is not
tracked in this repository (a pickle can run code).

Exit codes (every subcommand; :mod:`wbc_bench.scoring.errors`): 0 success, 1 ``score``
below a bar, 2 bad input found before an episode ran, 3 a crash while episodes ran
(``run``: an exception in the episode loop), 130 interrupted — see
:data:`wbc_bench.scoring.commands.EXIT_CODES_HELP` and
:func:`wbc_bench.scoring.commands.report_exception`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

__all__ = ["main", "run_episode", "check_run_outputs", "video_outputs"]


def _cmd_list_robots() -> int:
    from rich.console import Console
    from rich.table import Table

    from wbc_bench.robots import zoo
    from wbc_bench.robots.catalog import get_robot, list_robots

    t = Table(title="robots (env kwarg robot=)")
    for col in ("name", "robot", "mass (kg)", "torque joints", "files"):
        t.add_column(col)
    for name in list_robots():
        try:
            r = get_robot(name)
            t.add_row(name, r.title, f"{r.mass:.1f}", str(len(r.joints)),
                      "built in" if name not in zoo.ZOO else f"example-robot-data {zoo.ZOO[name].package}")
        except zoo.RobotDataMissing as e:
            t.add_row(name, zoo.ZOO[name].title, "-", "-", f"missing: {e}")
    Console().print(t)
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from wbc_bench.controllers import available_policies
    from wbc_bench.registration import ENVS, RESIDUAL_ENVS, TRAINING_ENVS

    if getattr(args, "robots", False):
        return _cmd_list_robots()

    t = Table(title="wbc-bench environments")
    t.add_column("id")
    t.add_column("description")
    for env_id, (_, desc) in sorted(ENVS.items()):
        t.add_row(env_id, desc)
    for env_id, (_, desc) in sorted(RESIDUAL_ENVS.items()):  # residual RL (baselines/residual.py)
        t.add_row(env_id, desc)
    for env_id, (_, desc) in sorted(TRAINING_ENVS.items()):  # training only (baselines/mixture.py)
        t.add_row(env_id, desc)
    p = Table(title="reference policies")
    p.add_column("name")
    p.add_column("description")
    for name, desc in available_policies().items():
        p.add_row(name, desc)
    c = Console()
    c.print(t)
    c.print(p)
    return 0


def video_outputs(video: str | None) -> list[Path]:
    """The files ``--video FILE`` writes: FILE, and for a movie its frame ``FILE.png``."""
    if not video:
        return []
    path = Path(video)
    return [path] if path.suffix.lower() == ".png" else [path, path.with_suffix(".png")]


def check_run_outputs(video: str | None, plot: str | None, force: bool = False) -> None:
    """``ValueError`` if two outputs of ``run`` would write the same file, an output is a
    directory or lies below a file, or (unless ``force``) an output already exists."""
    from wbc_bench.scoring.commands import check_output_file

    vids = video_outputs(video)
    outs = [(f"--video {p}" if i == 0 else f"--video's frame PNG {p}", p) for i, p in enumerate(vids)]
    outs += [(f"--plot {plot}", Path(plot))] if plot else []
    seen: dict[Path, str] = {}
    for what, p in outs:
        check_output_file(p, what.rsplit(" ", 1)[0])
        key = p.resolve()
        if key in seen:
            raise ValueError(f"{what} and {seen[key]} are the same file; choose other names")
        seen[key] = what
        if p.exists() and not force:
            raise ValueError(f"{what}: the file exists; pass --force to overwrite it")


def run_episode(env_id: str, policy: str, seconds: float, seed: int = 0, video: str | None = None,
                fps: int = 30, progress: bool = True, env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run one episode and return its summary (and the recorded trajectory under ``"trace"``).

    Building the env and the policy raises as they do; an exception in the episode loop
    (the policy, ``env.step``, rendering) is re-raised as
    :class:`~wbc_bench.scoring.errors.EvaluationError` (``__cause__`` the original)."""
    import gymnasium as gym
    from tqdm import tqdm

    import wbc_bench  # noqa: F401  (registers the envs)
    from wbc_bench.controllers import make_policy
    from wbc_bench.scoring.errors import EvaluationError

    kwargs = dict(env_kwargs or {})
    kwargs["episode_seconds"] = seconds
    if video:
        kwargs.setdefault("render_mode", "rgb_array")
    env = gym.make(env_id, **kwargs)
    try:
        u = env.unwrapped
        pol = make_policy(policy, env)
        obs, info = env.reset(seed=seed)
        pol.reset()
        com0 = info["com_pos"].copy()
        frames: list[np.ndarray] = []
        frame_every = max(1, int(round(1.0 / (fps * u.dt))))
        trace = {"time": [], "com": [], "cop": []}
        feet = [u.contact_frame_names.index(n) for n in u.robot_spec.default_support]
        ratio = e_abs = e_in = 0.0
        term = trunc = False
        steps = 0
        with tqdm(total=u.max_steps, desc=f"{env_id} / {policy}", unit="step", disable=not progress,
                  mininterval=0.5) as bar:
            try:
                while not (term or trunc):
                    obs, _, term, trunc, info = env.step(pol(obs))
                    steps += 1
                    ratio = max(ratio, info["tau_ratio_max"])
                    e_abs += info["energy_abs"]
                    e_in += info["energy_in"]
                    trace["time"].append(info["time"])
                    trace["com"].append(info["com_pos"])
                    fp = u.quantities.frame_pos()[feet]
                    fz = info["contact_wrench"][feet, 2]
                    cop = (fz[:, None] * (fp[:, :2] + info["cop"][feet])).sum(0) / max(fz.sum(), 1e-9)
                    trace["cop"].append(cop)
                    if video and steps % frame_every == 0:
                        frames.append(env.render())
                    bar.update(1)
            except Exception as e:  # noqa: BLE001 - a crash of the episode, not a bad argument
                key = f"{env_id}/seed{seed}"
                raise EvaluationError(f"episode {key} crashed at step {steps + 1}: {type(e).__name__}: {e}",
                                      key=key, cause_type=type(e).__name__) from e
        com = np.array(trace["com"])
        err = np.linalg.norm(com - com0, axis=1)
        summary = {
            "env": env_id, "policy": policy, "seed": seed, "env_kwargs": dict(env_kwargs or {}),
            "survived": not term, "time": float(info["time"]),
            "com_error_rms_m": float(np.sqrt(np.mean(err**2))), "com_error_max_m": float(err.max()),
            "tau_ratio_max": float(ratio), "energy_abs_J": float(e_abs), "energy_in_J": float(e_in),
            "clipped_actions": int(info["clip_count"]),
        }
        if video:
            path = Path(video)
            path.parent.mkdir(parents=True, exist_ok=True)
            if not frames:
                frames.append(env.render())
            if path.suffix.lower() == ".png":
                import imageio.v3 as iio

                iio.imwrite(path, frames[-1])
            else:
                import imageio.v2 as imageio

                with imageio.get_writer(path, fps=fps, macro_block_size=8) as w:
                    for f in frames:
                        w.append_data(f)
                import imageio.v3 as iio

                iio.imwrite(path.with_suffix(".png"), frames[len(frames) // 2])
            summary["video"] = str(path)
    finally:
        env.close()
    summary["trace"] = {k: np.asarray(v) for k, v in trace.items()}
    return summary


def plot_trace(summary: dict[str, Any], path: str) -> None:
    """CoM and overall CoP (world x/y) over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = summary["trace"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(tr["time"], tr["com"][:, i], label="CoM")
        ax.plot(tr["time"], tr["cop"][:, i], label="CoP (both feet)", alpha=0.7)
        ax.set_ylabel(f"{'xy'[i]} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend()
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{summary['env']} / {summary['policy']} (seed {summary['seed']})")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _parse_env_kwargs(items: Sequence[str] | None) -> dict[str, Any]:
    """``["table_mass=25", "axis=roll"]`` -> ``{"table_mass": 25, "axis": "roll"}`` (values
    parsed as YAML scalars/lists: numbers, booleans, ``null``, ``[1, 2]``)."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--env-kwarg {item!r}: expected KEY=VALUE")
        out[key.strip()] = yaml.safe_load(value)
    return out


def _cmd_run(a: argparse.Namespace) -> int:
    import gymnasium as gym
    from rich.console import Console
    from rich.table import Table

    import wbc_bench  # noqa: F401  (registers the envs)
    from wbc_bench.scoring.commands import apply_trust, check_policy

    apply_trust(a)
    env_kwargs = _parse_env_kwargs(a.env_kwarg)  # pre-flight: everything that needs no episode
    gym.spec(a.env)
    check_policy(a.policy)
    check_run_outputs(a.video, a.plot, a.force)

    s = run_episode(a.env, a.policy, a.seconds, seed=a.seed, video=a.video, progress=not a.quiet,
                    env_kwargs=env_kwargs)
    if a.plot:
        plot_trace(s, a.plot)
    trace = s.pop("trace")
    del trace
    if a.json:
        print(json.dumps(s, indent=2))
        return 0
    t = Table(title=f"{s['env']} / {s['policy']} / seed {s['seed']}")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("survived", "yes" if s["survived"] else f"no (fell at {s['time']:.3f} s)")
    t.add_row("simulated time", f"{s['time']:.3f} s")
    t.add_row("CoM error RMS / max", f"{1000 * s['com_error_rms_m']:.2f} / {1000 * s['com_error_max_m']:.2f} mm")
    t.add_row("max |tau| / tau_max", f"{100 * s['tau_ratio_max']:.1f} %")
    t.add_row("mechanical energy  int|tau qdot|", f"{s['energy_abs_J']:.2f} J")
    t.add_row("injected energy  int qdot^T tau", f"{s['energy_in_J']:.2f} J")
    if "video" in s:
        t.add_row("video", s["video"])
    if a.plot:
        t.add_row("plot", a.plot)
    Console().print(t)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    from wbc_bench.scoring.commands import EXIT_CODES_HELP, report_exception

    p = argparse.ArgumentParser(prog="wbc-bench", description=__doc__.splitlines()[0].replace("``", "'"),
                                epilog=EXIT_CODES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    lp = sub.add_parser("list", help="list the environments and reference policies (--robots: the robots)")
    lp.add_argument("--robots", action="store_true", help="list the robots an env can simulate (robot=)")
    lp.set_defaults(fn=_cmd_list)
    r = sub.add_parser("run", help="run one episode of ENV with a policy",
                       description="run one episode of ENV with a policy", epilog=EXIT_CODES_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("env", help="environment id, e.g. wbc_bench/Stand-v0")
    r.add_argument("--policy", default="pd_hold",
                   help="registered policy name, module:Class or sb3:PATH (default: %(default)s)")
    r.add_argument("--seconds", type=float, default=10.0, help="episode length (simulated s)")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--video", default=None, help="write an MP4 (or .png) of the episode; an MP4 also writes "
                   "its middle frame as FILE with the suffix .png")
    r.add_argument("--plot", default=None, help="write a PNG plot of CoM and CoP")
    r.add_argument("--force", "--overwrite", action="store_true", dest="force",
                   help="overwrite existing --video/--plot files (default: refuse, exit 2)")
    r.add_argument("--json", action="store_true", help="print the summary as JSON")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--env-kwarg", action="append", default=[], metavar="KEY=VALUE",
                   help="environment keyword argument (repeatable), e.g. --env-kwarg table_mass=25")
    from wbc_bench.scoring.commands import add_parsers as add_scoring_parsers
    from wbc_bench.scoring.commands import add_trust_argument

    add_trust_argument(r)
    r.set_defaults(fn=_cmd_run)

    add_scoring_parsers(sub)  # evaluate, score, leaderboard, export-eurobench (wbc_bench/scoring/)
    from wbc_bench.baselines.train import add_train_parser

    add_train_parser(sub)  # train (wbc_bench/baselines/; needs the rl extra)
    a = p.parse_args(argv)
    try:
        return a.fn(a)
    except (Exception, KeyboardInterrupt) as e:  # noqa: BLE001 - every exception has its exit code
        return report_exception(a.cmd, e)


if __name__ == "__main__":
    sys.exit(main())
