"""Print thesis vs measured numbers of the reproduced thesis experiments.

Usage: python scripts/reproduce.py [--plot DIR] [E1 ...]  (default: all implemented
experiments). ``--plot DIR`` also writes the figure of each experiment that has one
(``wbc_bench.experiments.thesis.PLOTS``, e.g. E7 like thesis Fig. 6.12) as ``DIR/<id>.png``.
"""

import argparse
import os
import sys

from wbc_bench.experiments.thesis import EXPERIMENTS, PLOTS


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ids", nargs="*", help=f"experiments (default: all of {sorted(EXPERIMENTS)})")
    ap.add_argument("--plot", metavar="DIR", help="write the experiments' figures into DIR")
    args = ap.parse_args(argv)
    ids = args.ids or list(EXPERIMENTS)
    for i in ids:
        if i not in EXPERIMENTS:
            sys.exit(f"unknown experiment {i!r}; implemented: {sorted(EXPERIMENTS)}")
    if args.plot:
        os.makedirs(args.plot, exist_ok=True)
    for i in ids:
        rep = EXPERIMENTS[i](progress=True)
        print(rep.table())
        if args.plot and i in PLOTS:
            path = os.path.join(args.plot, f"{i}.png")
            PLOTS[i](rep, path)
            print(f"figure: {path}")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
