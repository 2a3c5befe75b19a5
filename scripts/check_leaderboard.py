"""Check that the committed leaderboard is current (what tests/test_leaderboard_drift.py checks).

    python scripts/check_leaderboard.py                      # quick re-run of mcb, pd_hold + pages
    python scripts/check_leaderboard.py --rerun mcb_quick.json sb3_ppo_Push-v0_s0_quick.json
    python scripts/check_leaderboard.py --rerun              # pages only

Re-runs the named results files of ``--results`` (their policy on the shipped protocol of
their name, wbc_bench.scoring.drift.rerun_drift) and compares every episode's PIs, then
regenerates the pages from ``--results`` and compares them byte for byte with ``--md`` and
``--html``. Prints one line per difference; exit status 1 if there is any, else 0.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default=str(ROOT / "leaderboard" / "results"), help="results directory")
    ap.add_argument("--md", default=str(ROOT / "leaderboard" / "LEADERBOARD.md"))
    ap.add_argument("--html", default=str(ROOT / "leaderboard" / "index.html"))
    ap.add_argument("--rerun", nargs="*", default=["mcb_quick.json", "pd_hold_quick.json"],
                    help="results files (names in --results) to re-run and compare (default: %(default)s)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rel", type=float, default=None, help="relative tolerance of a PI (default 1e-9)")
    a = ap.parse_args(argv)
    from wbc_bench.scoring.drift import DEFAULT_REL, leaderboard_drift, rerun_drift

    rel = DEFAULT_REL if a.rel is None else a.rel
    bad = 0
    for name in a.rerun:
        f = Path(a.results) / name
        diffs = rerun_drift(f, workers=a.workers, rel=rel)
        print(f"{f}: {'ok' if not diffs else f'{len(diffs)} differences'}")
        for d in diffs:
            print(f"  {d}")
        bad += len(diffs)
    diffs = leaderboard_drift(a.results, a.md, a.html)
    print(f"pages: {'ok' if not diffs else f'{len(diffs)} differ'}")
    for d in diffs:
        print(f"  {d}")
    bad += len(diffs)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
