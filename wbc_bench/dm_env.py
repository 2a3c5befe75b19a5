"""dm_env adapter: the wbc-bench tasks as ``dm_env.Environment`` for dm_control/Acme users.

::

    from wbc_bench import dm_env as wbc_dm_env
    env = wbc_dm_env.load("wbc_bench/Push-v0", control="pd", seed=0)
    ts = env.reset()                      # TimeStep(FIRST, reward=None, discount=None, obs)
    while not ts.last():
        ts = env.step(policy(ts.observation))

``load(env_id, seed=None, **kwargs)`` builds ``gymnasium.make(env_id, **kwargs)`` (any
registered id, including ``wbc_bench/ResidualPush-v0``) and wraps it (needs the ``dm``
extra, ``pip install 'wbc-bench[dm]'``):

* ``observation_spec()``: an ``OrderedDict`` of ``specs.Array`` per observation key (the
  env's ``obs_keys`` order, dm_control style), or one ``specs.Array`` named
  ``"observations"`` for a flat (``Box``) observation;
* ``action_spec()``: ``specs.BoundedArray((25,), float64, -1, 1)`` (the env's action space);
* ``reward_spec()``: a float64 scalar; ``discount_spec()``: a float64 scalar in [0, 1];
* ``reset()`` -> ``TimeStep(FIRST)``; ``step(a)`` -> ``MID``, or ``LAST`` with discount 0
  when the robot fell (Gymnasium ``terminated``) and discount 1 at the time limit
  (``truncated``); ``step()`` on a fresh env or after ``LAST`` resets (dm_env contract).

Seeding: the first reset uses ``seed``; later resets continue the env's RNG stream (as
``gymnasium``'s ``reset(seed=None)``), so a loaded env with a seed is reproducible.
:attr:`DmEnvAdapter.last_info` is the ``info`` dict of the last Gymnasium call (the
physical quantities for scoring), :attr:`DmEnvAdapter.gym_env` the wrapped env.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np

try:
    import dm_env
    from dm_env import specs
except ImportError as e:  # an optional extra
    raise ImportError("wbc_bench.dm_env needs the dm-env package: pip install 'wbc-bench[dm]'") from e

__all__ = ["DmEnvAdapter", "load"]


def _spec_of(space: Any, name: str) -> specs.Array:
    from gymnasium import spaces

    if not isinstance(space, spaces.Box):
        raise TypeError(f"observation {name!r}: unsupported space {space!r} (expected Box)")
    if np.all(np.isinf(space.low)) and np.all(np.isinf(space.high)):
        return specs.Array(space.shape, space.dtype, name=name)
    return specs.BoundedArray(space.shape, space.dtype, space.low, space.high, name=name)


class DmEnvAdapter(dm_env.Environment):
    """A Gymnasium wbc-bench env behind the ``dm_env.Environment`` interface.

    Args:
        env: a Gymnasium env (e.g. from ``gymnasium.make``) with a ``Dict`` of ``Box`` or a
            ``Box`` observation and a ``Box`` action space.
        seed: seed of the first reset (``None``: unseeded).
    """

    def __init__(self, env: Any, seed: int | None = None) -> None:
        from gymnasium import spaces

        self.gym_env = env
        self._seed = seed
        self._first_reset = True
        self._needs_reset = True
        self.last_info: dict[str, Any] = {}
        osp = env.observation_space
        if isinstance(osp, spaces.Dict):
            keys = getattr(env.unwrapped, "obs_keys", tuple(osp.spaces))
            self._keys: tuple[str, ...] | None = tuple(keys)
            self._obs_spec: Any = OrderedDict((k, _spec_of(osp.spaces[k], k)) for k in self._keys)
        else:
            self._keys = None
            self._obs_spec = _spec_of(osp, "observations")
        asp = env.action_space
        if not isinstance(asp, spaces.Box):
            raise TypeError(f"unsupported action space {asp!r} (expected Box)")
        self._act_spec = specs.BoundedArray(asp.shape, asp.dtype, asp.low, asp.high, name="action")

    # ------------------------------------------------------------------ specs
    def observation_spec(self) -> Any:
        return self._obs_spec

    def action_spec(self) -> specs.BoundedArray:
        return self._act_spec

    def reward_spec(self) -> specs.Array:
        return specs.Array((), np.float64, name="reward")

    def discount_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((), np.float64, 0.0, 1.0, name="discount")

    # ------------------------------------------------------------------ loop
    def _obs(self, obs: Any) -> Any:
        if self._keys is None:
            return np.asarray(obs)
        return OrderedDict((k, np.asarray(obs[k])) for k in self._keys)

    def reset(self) -> dm_env.TimeStep:
        seed = self._seed if self._first_reset else None
        self._first_reset = False
        obs, info = self.gym_env.reset(seed=seed)
        self.last_info = info
        self._needs_reset = False
        return dm_env.restart(self._obs(obs))

    def step(self, action: Any) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        obs, reward, terminated, truncated, info = self.gym_env.step(np.asarray(action, dtype=self._act_spec.dtype))
        self.last_info = info
        o, r = self._obs(obs), float(reward)
        if terminated:
            self._needs_reset = True
            return dm_env.termination(r, o)  # discount 0: the robot fell
        if truncated:
            self._needs_reset = True
            return dm_env.truncation(r, o, 1.0)  # time limit: the future still counts
        return dm_env.transition(r, o, 1.0)

    def close(self) -> None:
        self.gym_env.close()

    @property
    def physics(self) -> Any:
        """The MuJoCo ``(model, data)`` of the underlying env (read-only use)."""
        u = self.gym_env.unwrapped
        return u.model, u.data


def load(env_id: str, seed: int | None = None, **kwargs: Any) -> DmEnvAdapter:
    """``dm_env`` version of ``gymnasium.make(env_id, **kwargs)``; ``seed`` seeds the first reset."""
    import gymnasium as gym

    import wbc_bench  # noqa: F401  (registers the envs)

    return DmEnvAdapter(gym.make(env_id, **kwargs), seed=seed)
