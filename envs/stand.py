"""``wbc_bench/Stand-v0``: quiet stance on rigid, level ground (EUROBENCH static, thesis Fig. 10.1).

The robot starts in the ``stand`` keyframe (feet 0.2 m apart, knees bent 0.6 rad) with a
seeded uniform joint perturbation of ``init_noise`` rad and must keep standing for
``episode_seconds`` (default 10 s). No external perturbation: the category measures
quiet-stance quality (CoM error, CoP sway, energy) and is the base of the others.

Arguments: those of :class:`wbc_bench.envs.base.EnvConfig`.

Version history: v0 — initial version.
"""

from __future__ import annotations

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv

__all__ = ["StandEnv"]


class StandEnv(MultiContactBalanceEnv):
    """Quiet stance on level rigid ground."""

    config_class = EnvConfig
    description = "quiet stance on rigid level ground (EUROBENCH static balance)"
