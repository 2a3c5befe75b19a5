"""Shared test helpers (imported by the test modules; not a test file)."""

from __future__ import annotations

import gymnasium as gym

import wbc_bench  # noqa: F401  (registers the envs)
from wbc_bench.controllers import make_policy


def run_policy(env_id: str, policy: str, seed: int = 0, log: list | None = None, **env_kwargs):
    """Run one episode of ``policy`` on ``env_id``; return (terminated, last info).

    ``log``, if given, receives every step's info.
    """
    env = gym.make(env_id, **env_kwargs)
    pol = make_policy(policy, env)
    obs, info = env.reset(seed=seed)
    pol.reset()
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        if log is not None:
            log.append(info)
        if term or trunc:
            return term, info


class CrashingPolicy:
    """A ``module:Class`` policy with a bug: raises on its first action (CI gate tests)."""

    def __init__(self, env):
        self.env = env

    def reset(self):
        pass

    def __call__(self, obs):
        raise RuntimeError("a bug in the policy")
