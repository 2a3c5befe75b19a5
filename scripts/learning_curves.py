"""Learning curves of the shipped agents, one figure per agent with its training seeds.

Usage: python scripts/learning_curves.py [--checkpoints baselines/checkpoints] [--out docs/img]

Reads each checkpoint's ``evaluations.json`` (the PI callback of ``wbc-bench train``: the
suite's PIs on fixed evaluation seeds at intervals during training) and draws, against
the agent steps, the evaluation episodes' mean return (the env's reward, undiscounted),
survival time (the episode length in seconds), fall rate and fraction of steps with some
joint at its torque limit: every training seed a thin line, their mean bold, the range
between the seeds shaded. The runs of one agent are the checkpoints whose names differ
only in ``_s<seed>``. Writes ``<out>/learning_curves_<agent>.png`` and prints their paths.
A checkpoint without ``evaluations.json`` (a run trained elsewhere, or copied without it) is listed
as missing.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PANELS = (("return", "return (undiscounted)"), ("survival_time_s", "survival time (s)"), ("fall_rate", "fall rate"),
          ("torque_saturation_frac", "steps with a joint at τ limit"))


def curves(checkpoints: Path) -> tuple[dict[str, dict[int, list[dict]]], list[str]]:
    """{agent: {seed: evaluations}} of the checkpoints, and the runs without evaluations."""
    out: dict[str, dict[int, list[dict]]] = {}
    missing = []
    for run in sorted(p for p in checkpoints.iterdir() if p.is_dir()):
        meta = json.loads((run / "metadata.json").read_text())
        ev = run / "evaluations.json"
        if not ev.exists():
            missing.append(run.name)
            continue
        agent = re.sub(r"_s\d+$", "", run.name)
        out.setdefault(agent, {})[int(meta["seed"])] = json.loads(ev.read_text())
    return out, missing


def plot(agent: str, seeds: dict[int, list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    fig, axes = plt.subplots(1, len(PANELS), figsize=(3.6 * len(PANELS), 3.0), constrained_layout=True)
    for ax, (key, label) in zip(axes, PANELS):
        steps = sorted({e["timesteps"] for evs in seeds.values() for e in evs})
        rows = []
        for seed, evs in sorted(seeds.items()):
            x = [e["timesteps"] for e in evs]
            y = [e["mean"].get(key) for e in evs]
            y = [np.nan if v is None else float(v) for v in y]
            ax.plot(x, y, lw=0.8, alpha=0.6, marker="o", ms=2.5, label=f"seed {seed}")
            rows.append(np.interp(steps, x, y) if len(x) > 1 else np.full(len(steps), y[0]))
        Y = np.asarray(rows)
        ax.fill_between(steps, np.nanmin(Y, axis=0), np.nanmax(Y, axis=0), alpha=0.2, color="C7", lw=0)
        ax.plot(steps, np.nanmean(Y, axis=0), color="k", lw=1.8, marker="o", ms=3.5, label="mean")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1e3:g}k"))
        ax.set_xlabel("agent steps")
        ax.set_ylabel(label)
        if key in ("fall_rate", "torque_saturation_frac"):
            ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"{agent}: {len(seeds)} training seed(s), evaluation episodes of the PI callback", fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoints", default=str(ROOT / "baselines" / "checkpoints"))
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"))
    args = ap.parse_args(argv)
    found, missing = curves(Path(args.checkpoints))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for agent, seeds in sorted(found.items()):
        path = out / f"learning_curves_{agent}.png"
        plot(agent, seeds, path)
        print(f"{path}  (seeds {sorted(seeds)})")
    if missing:
        print(f"no evaluations.json (not plotted): {', '.join(missing)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
