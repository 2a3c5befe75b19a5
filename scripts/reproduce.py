"""Print thesis vs measured numbers of the reproduced thesis experiments.

Usage: python scripts/reproduce.py [E1 ...]  (default: all implemented experiments)
"""

import sys

from wbc_bench.experiments import EXPERIMENTS


def main(ids):
    ids = ids or list(EXPERIMENTS)
    for i in ids:
        if i not in EXPERIMENTS:
            sys.exit(f"unknown experiment {i!r}; implemented: {sorted(EXPERIMENTS)}")
        print(EXPERIMENTS[i](progress=True).table())
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
