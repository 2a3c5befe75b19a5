"""Registration of the ``wbc_bench/<Category>-v0`` Gymnasium ids (data only, no imports).

Time limits are handled by the envs themselves (``episode_seconds``), since an action
lasts 1 ms (torque mode) or 20 ms (pd mode); hence no ``max_episode_steps`` here.
"""

from __future__ import annotations

import gymnasium as gym

#: id -> (entry point, one-line description)
ENVS: dict[str, tuple[str, str]] = {
    "wbc_bench/Stand-v0": ("wbc_bench.envs.stand:StandEnv", "quiet stance on rigid level ground (EUROBENCH static balance)"),
}
# Category envs of issue [C] are added below as they land.


def register_envs() -> None:
    for env_id, (entry, _) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, disable_env_checker=False)
