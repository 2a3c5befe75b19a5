"""``module:Class`` policies with faults, for the exit-code tests (not a test file).

Each is built as ``Class(env)`` and called ``policy(obs) -> action`` like the registered
policies (``wbc_bench.controllers.make_policy``).
"""

from __future__ import annotations

import numpy as np

from wbc_bench.controllers.mcb import MCB


class NaNPolicy:
    """Returns NaN actions (``env.step`` raises ``ValueError``)."""

    def __init__(self, env):
        self.shape = env.action_space.shape

    def reset(self):
        pass

    def __call__(self, obs):
        return np.full(self.shape, np.nan)


class KeyErrorPolicy:
    """Reads an observation key the env does not provide (``KeyError`` in ``__call__``)."""

    def __init__(self, env):
        self.env = env

    def reset(self):
        pass

    def __call__(self, obs):
        return obs["no_such_sensor"]


class BrokenQPController(MCB):
    """MCB whose control tick raises ``RuntimeError`` from its fourth call on (a solver
    failure inside the controller, mid-episode)."""

    def __init__(self, env, **kwargs):
        super().__init__(env, **kwargs)
        self.ticks = 0

    def _control(self, st):
        self.ticks += 1
        if self.ticks > 3:
            raise RuntimeError("QP solver failed: problem infeasible (test double)")
        return super()._control(st)


class InterruptOnSecondEpisode:
    """Zero torque; raises ``KeyboardInterrupt`` (as Ctrl-C does) in the episode of seed 1."""

    def __init__(self, env):
        self.env = env
        self.shape = env.action_space.shape

    def reset(self):
        self.seed = self.env.unwrapped.np_random_seed

    def __call__(self, obs):
        if self.seed == 1:
            raise KeyboardInterrupt
        return np.zeros(self.shape)
