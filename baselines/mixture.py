"""A training env that draws one balance category per episode.

::

    env = gym.make("wbc_bench/BalanceMixture-v0", control="pd", flat_obs=True)
    obs, info = env.reset(seed=0)       # info["env_id"]: the category drawn for this episode

An agent trained on one category specialises: PPO on Push-v0 keeps the push ladder and
loses most of the others when trained longer (baselines/README.md). The mixture holds one
instance of each of ``env_ids`` (built once, with the keyword arguments common to all plus
each env's own from ``per_env``) and at every reset draws one of them with the
mixture's RNG (weights ``weights``, default uniform) and resets it with a seed drawn from
the same RNG: a seeded reset gives the same sequence of categories and episodes. Steps go
to the drawn env; the observation and action spaces (and the observation keys) must be
the same for all, else the constructor raises ``ValueError`` naming the env that differs.
Attributes the mixture does not define (``obs_keys``, ``dt``, ``cfg``, ``obs_as_dict``,
...) are those of the env of the current episode, so the training code reads them as from
a category env.

The default set, :data:`BALANCE_ENV_IDS`, are the standing-balance categories with the
plain robot observation (no task command in it: the categories of the standard protocol
that a policy of the robot's sensors alone can address): rigid, inclined, irregular,
moving and compliant ground and pushes. Each env runs at its own default level; the
scored levels are those of the protocols' ladders (``tasks/ladders``), which the mixture
does not draw from. Train on it with an evaluation env of its own (the config's
``eval.env``): the scorer reads one env's simulation.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import gymnasium as gym
import numpy as np

__all__ = ["BALANCE_ENV_IDS", "CategoryMixtureEnv"]

#: the standing-balance categories of the default mixture (one id per category)
BALANCE_ENV_IDS: tuple[str, ...] = (
    "wbc_bench/Stand-v0", "wbc_bench/Push-v0", "wbc_bench/PlatformTilt-v0", "wbc_bench/PlatformTranslation-v0",
    "wbc_bench/Slope-v0", "wbc_bench/RoughTerrain-v0", "wbc_bench/Ridge-v0", "wbc_bench/CompliantMat-v0",
    "wbc_bench/Rocker-v0", "wbc_bench/BodySwayPlatform-v0",
)


class CategoryMixtureEnv(gym.Env):
    """One of ``env_ids`` per episode (see the module docstring).

    Args:
        env_ids: registered ``wbc_bench`` env ids (at least one, no repeats).
        weights: per env, the probability of drawing it (normalized; default uniform).
        per_env: per env id, keyword arguments of that env only (e.g. Push-v0's
            ``direction``); they override the common ones.
        **common: keyword arguments of every env (``control``, ``flat_obs``, reward
            weights, ...).
    """

    metadata = {"render_modes": []}

    def __init__(self, env_ids: Sequence[str] = BALANCE_ENV_IDS, weights: Sequence[float] | None = None,
                 per_env: Mapping[str, Mapping[str, Any]] | None = None, **common: Any) -> None:
        import wbc_bench  # noqa: F401  (registers the ids)

        self.env_ids = tuple(env_ids)
        if not self.env_ids:
            raise ValueError("CategoryMixtureEnv: env_ids is empty")
        if len(set(self.env_ids)) != len(self.env_ids):
            raise ValueError(f"CategoryMixtureEnv: env_ids has repeats: {list(self.env_ids)} (use weights)")
        per_env = {k: dict(v) for k, v in (per_env or {}).items()}
        unknown = sorted(set(per_env) - set(self.env_ids))
        if unknown:
            raise ValueError(f"CategoryMixtureEnv: per_env kwargs for envs not in env_ids: {unknown}")
        w = np.ones(len(self.env_ids)) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (len(self.env_ids),) or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(f"CategoryMixtureEnv: weights must be {len(self.env_ids)} finite numbers >= 0 "
                             f"with a positive sum, got {weights!r}")
        self.weights = w / w.sum()
        self.envs: list[gym.Env] = []
        try:
            for eid in self.env_ids:
                self.envs.append(gym.make(eid, **{**common, **per_env.get(eid, {})}))
        except BaseException:
            self.close()
            raise
        first = self.envs[0]
        self.observation_space = first.observation_space
        self.action_space = first.action_space
        keys0 = tuple(getattr(first.unwrapped, "obs_keys", ()))
        for eid, e in zip(self.env_ids[1:], self.envs[1:]):
            keys = tuple(getattr(e.unwrapped, "obs_keys", ()))
            if e.observation_space != first.observation_space or e.action_space != first.action_space or keys != keys0:
                self.close()
                raise ValueError(f"CategoryMixtureEnv: {eid} has other spaces than {self.env_ids[0]} "
                                 f"(observation {e.observation_space} vs {first.observation_space}, action "
                                 f"{e.action_space} vs {first.action_space}, keys equal: {keys == keys0})")
        self.current = 0  # index of this episode's env
        self.draws = np.zeros(len(self.env_ids), dtype=np.int64)  # episodes per env since construction

    def __getattr__(self, name: str) -> Any:
        # only for attributes the mixture lacks: those of the current episode's env
        if name.startswith("__") or name in ("envs", "current"):
            raise AttributeError(name)
        return getattr(self.envs[self.current].unwrapped, name)

    @property
    def env_id(self) -> str:
        """The id of the current episode's env."""
        return self.env_ids[self.current]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        self.current = int(self.np_random.choice(len(self.envs), p=self.weights))
        self.draws[self.current] += 1
        sub_seed = int(self.np_random.integers(2**31 - 1))
        obs, info = self.envs[self.current].reset(seed=sub_seed, options=options)
        info["env_id"] = self.env_ids[self.current]
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.envs[self.current].step(action)
        info["env_id"] = self.env_ids[self.current]
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        for e in self.__dict__.get("envs", ()):
            e.close()
