"""The thesis experiments reproduced in simulation (``scripts/reproduce.py``), outside the
core package: they compose envs and controllers. :mod:`wbc_bench.experiments.thesis`
holds E1-E10 and E18."""

from wbc_bench.experiments.thesis import EXPERIMENTS, PLOTS, Reproduction  # noqa: F401

__all__ = ["EXPERIMENTS", "PLOTS", "Reproduction"]
