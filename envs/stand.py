"""``wbc_bench/Stand-v0``: quiet stance on rigid, level ground (EUROBENCH static, thesis Fig. 10.1).

The robot starts in the ``stand`` keyframe (feet 0.2 m apart, knees bent 0.6 rad) with a
seeded uniform joint perturbation of ``init_noise`` rad and must keep standing for
``episode_seconds`` (default 10 s). No external perturbation: the category measures
quiet-stance quality (CoM error, CoP sway, energy) and is the base of the others.

Arguments: those of :class:`wbc_bench.envs.base.EnvConfig`.

Contacts: exact friction (elliptic cones, frictional impedance 100x the normal one;
:func:`~wbc_bench.envs.stance.use_exact_friction`), as Push-v0 and the other
friction-critical scenes: MuJoCo's default soft pyramidal friction lets a loaded sole
creep.

Version history: v0 — initial version.
"""

from __future__ import annotations

from typing import Any

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv
from wbc_bench.envs.stance import use_exact_friction

__all__ = ["StandEnv"]


class StandEnv(MultiContactBalanceEnv):
    """Quiet stance on level rigid ground."""

    config_class = EnvConfig
    description = "quiet stance on rigid level ground (EUROBENCH static balance)"
    supported_robots = None

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        use_exact_friction(self.model)
