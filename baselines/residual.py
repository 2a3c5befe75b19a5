"""Residual RL on top of MCB: the agent adds bounded torques to the balancer's.

::

    env = make_residual_env("wbc_bench/Push-v0")          # or gym.make("wbc_bench/ResidualPush-v0")
    obs, info = env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.zeros(25))     # = 20 ticks of plain MCB

The wrapped env runs in torque mode (1 kHz). One agent action ``a`` in [-1, 1]^25 lasts
``agent_every`` physics ticks (default 20: a 50 Hz agent, the pd-mode rate); at every tick
MCB (thesis 6.1, :class:`~wbc_bench.controllers.mcb.MCB`, with its base estimator) computes
its normalized torque command u_mcb from the newest observation and the env receives

    u = clip(u_mcb + scale * a, -1, 1),     i.e. tau = u * tau_max,

so the residual torque is bounded by ``scale`` x tau_max per joint (default 10 %). A zero
residual reproduces MCB exactly (tested bitwise). The agent observes the flat sensor
observation of the last tick (the env's ``obs_keys`` order, as with ``flat_obs=True``).
Reward: the sum of the env's per-tick rewards over the agent step (the env's rewards
scale with the step duration, so returns are per second as in pd mode); ``info`` is the
last tick's, with the ``reward_<term>`` entries summed over the agent step and
``residual_ticks`` (ticks run), ``mcb_action`` (the last tick's u_mcb; NaN in the reset's
info, before any tick), ``n_clipped`` / ``clip_count`` (entries of the agent's action
outside [-1, 1], clipped: this step / since the reset; the env itself never clips, the
command above is already in range) and ``n_saturated`` (entries of u_mcb + scale a
outside [-1, 1] over the agent step's ticks, i.e. joints held at their torque limit). An
action of the wrong shape or with NaN/inf raises ``ValueError`` naming the problem.

For evaluation the same controller runs as a 1 kHz policy,
:class:`ResidualMCBPolicy` (MCB + the residual agent, holding the agent's output for
``agent_every`` ticks), in the plain torque-mode env of the evaluation protocol: the
numbers are the same as inside the wrapper (tested).
"""

from __future__ import annotations

from typing import Any, Callable

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ResidualMCBWrapper", "ResidualMCBPolicy", "make_residual_env", "flatten_obs", "resolved_mcb_kwargs"]


def resolved_mcb_kwargs(mcb_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """``mcb_kwargs`` completed with the current defaults of MCB's scalar constructor
    arguments (filters, solver, estimator settings, ...): what a checkpoint stores, so that
    its base controller is rebuilt as trained even after MCB's defaults change."""
    import inspect

    from wbc_bench.controllers.mcb import MCB

    out = {}
    for name, p in inspect.signature(MCB.__init__).parameters.items():
        if p.default is inspect.Parameter.empty or name in ("self", "env"):
            continue
        if p.default is None or isinstance(p.default, (bool, int, float, str)):
            out[name] = p.default
    unknown = set(mcb_kwargs or {}) - set(inspect.signature(MCB.__init__).parameters)
    if unknown:
        raise ValueError(f"unknown MCB arguments {sorted(unknown)}")
    out.update(mcb_kwargs or {})
    return out


def flatten_obs(env: Any, obs: Any, keys: tuple[str, ...] | None = None) -> np.ndarray:
    """A wbc_bench observation (dict or flat) as one float64 vector in ``keys`` order
    (default the env's ``obs_keys``, the order of ``flat_obs=True``)."""
    u = env.unwrapped
    if keys is None:
        if not isinstance(obs, dict):
            return np.asarray(obs, dtype=np.float64)
        keys = u.obs_keys
    d = u.obs_as_dict(obs)
    missing = [k for k in keys if k not in d]
    if missing:
        raise ValueError(f"observation lacks key(s) {missing} (has {sorted(d)})")
    return np.concatenate([np.asarray(d[k], dtype=np.float64) for k in keys])


def _check_torque_env(env: Any) -> None:
    u = env.unwrapped
    if u.cfg.control != "torque" or u.frame_skip != 1:
        raise ValueError(f"residual RL needs the env in torque mode at 1 kHz (control='torque', frame_skip=1); "
                         f"got control={u.cfg.control!r}, frame_skip={u.frame_skip}")


class ResidualMCBWrapper(gym.Wrapper):
    """MCB at 1 kHz underneath, the agent's bounded residual torques held for ``agent_every`` ticks.

    Args:
        env: a wbc_bench env with ``control="torque"`` (frame_skip 1).
        scale: residual bound as a fraction of tau_max (a = +-1 -> +-scale tau_max), in (0, 1].
        agent_every: physics ticks per agent action (>= 1).
        mcb_kwargs: keyword arguments of :class:`~wbc_bench.controllers.mcb.MCB`.
    """

    #: its actions are residuals added to MCB's commands (``make_policy`` refuses
    #: absolute-torque policies for it)
    takes_residual_actions = True

    def __init__(self, env: gym.Env, scale: float = 0.1, agent_every: int = 20,
                 mcb_kwargs: dict[str, Any] | None = None) -> None:
        super().__init__(env)
        _check_torque_env(env)
        if not (0.0 < float(scale) <= 1.0):
            raise ValueError(f"scale={scale} must be in (0, 1] (fraction of tau_max)")
        if int(agent_every) != agent_every or agent_every < 1:
            raise ValueError(f"agent_every={agent_every} must be a positive integer")
        from wbc_bench.controllers import make_policy

        self.scale = float(scale)
        self.agent_every = int(agent_every)
        self.mcb = make_policy("mcb", env, **(mcb_kwargs or {}))
        u = env.unwrapped
        self.obs_keys = tuple(u.obs_keys)
        n = sum(u._obs_sizes[k] for k in self.obs_keys)
        # the agent's spaces in float32 (RL libraries' dtype); MCB reads the env's own observation
        self.observation_space = spaces.Box(-np.inf, np.inf, (n,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (u.n_act,), np.float32)
        self.dt = u.dt * self.agent_every
        self.metadata = {**env.metadata, "render_fps": 1.0 / self.dt}  # one frame per agent step
        self._obs: Any = None
        self._res = np.zeros(u.n_act)
        #: entries of the agent's actions clipped to [-1, 1] since the last reset
        self.clip_count = 0
        #: normalized commands sent to the env at each tick of the last agent step
        self.last_commands = np.zeros((self.agent_every, u.n_act))
        #: MCB's own commands at each tick of the last agent step
        self.last_mcb_commands = np.zeros((self.agent_every, u.n_act))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.mcb.reset()
        self._obs = obs
        self.clip_count = 0
        info.update(self._wrapper_info(0, np.full(self.action_space.shape, np.nan), 0, 0))
        return flatten_obs(self.env, obs, self.obs_keys).astype(np.float32), info

    def _wrapper_info(self, ticks: int, mcb_action: np.ndarray, n_clipped: int, n_saturated: int) -> dict[str, Any]:
        """The wrapper's own ``info`` entries (the same keys after reset and step)."""
        return {"residual_ticks": ticks, "mcb_action": mcb_action, "n_clipped": n_clipped,
                "clip_count": self.clip_count, "n_saturated": n_saturated}

    def step(self, action):
        a = _checked_residual_action(action, self.action_space.shape)
        n_clipped = int(np.count_nonzero(np.abs(a) > 1.0))
        self.clip_count += n_clipped
        np.multiply(np.clip(a, -1.0, 1.0), self.scale, out=self._res)
        n_saturated = 0
        total = 0.0
        sums: dict[str, float] = {}
        obs = self._obs
        term = trunc = False
        info: dict[str, Any] = {}
        k = 0
        for k in range(self.agent_every):
            u_mcb = self.mcb(obs)
            u = residual_command(u_mcb, self._res)
            n_saturated += int(np.count_nonzero(np.abs(u_mcb + self._res) > 1.0))
            self.last_mcb_commands[k] = u_mcb
            self.last_commands[k] = u
            obs, r, term, trunc, info = self.env.step(u)
            total += float(r)
            for key, v in info.items():
                if key.startswith("reward_"):
                    sums[key] = sums.get(key, 0.0) + v
            if term or trunc:
                break
        self._obs = obs
        info.update(sums)
        info.update(self._wrapper_info(k + 1, self.last_mcb_commands[k].copy(), n_clipped, n_saturated))
        return flatten_obs(self.env, obs, self.obs_keys).astype(np.float32), total, term, trunc, info


def _checked_residual_action(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a float array, or ``ValueError`` saying what is wrong with it."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"residual action has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        bad = np.flatnonzero(~np.isfinite(a))
        raise ValueError(f"residual action contains NaN/inf at indices {bad.tolist()}")
    return a


def residual_command(u_mcb: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """The normalized torque command: clip(u_mcb + residual, -1, 1) (one definition for
    the wrapper and the evaluation policy, so they agree bitwise)."""
    return np.clip(u_mcb + residual, -1.0, 1.0)


class ResidualMCBPolicy:
    """MCB + a residual agent as a 1 kHz torque-mode policy (obs -> action, ``reset()``).

    Every ``agent_every`` ticks ``agent(obs)`` (the agent's action in [-1, 1]^25 from the
    raw env observation) is evaluated and held; each tick returns
    ``clip(mcb(obs) + scale * agent_action, -1, 1)``, exactly what
    :class:`ResidualMCBWrapper` sends to the env.
    """

    def __init__(self, env: Any, agent: Callable[[Any], np.ndarray], scale: float = 0.1, agent_every: int = 20,
                 mcb_kwargs: dict[str, Any] | None = None) -> None:
        _check_torque_env(env)
        from wbc_bench.controllers import make_policy

        self.env = env
        self.agent = agent
        self.scale = float(scale)
        self.agent_every = int(agent_every)
        self.mcb = make_policy("mcb", env, **(mcb_kwargs or {}))
        self._res = np.zeros(env.unwrapped.n_act)
        self._k = 0

    def reset(self) -> None:
        self.mcb.reset()
        self._k = 0
        self._res[:] = 0.0

    def __call__(self, obs: Any) -> np.ndarray:
        if self._k % self.agent_every == 0:
            a = np.asarray(self.agent(obs), dtype=np.float64)
            np.multiply(np.clip(a, -1.0, 1.0), self.scale, out=self._res)
        self._k += 1
        return residual_command(self.mcb(obs), self._res)


def make_residual_env(env_id: str = "wbc_bench/Push-v0", *, scale: float = 0.1, agent_every: int = 20,
                      mcb_kwargs: dict[str, Any] | None = None, **env_kwargs: Any) -> ResidualMCBWrapper:
    """``gym.make(env_id, control="torque", **env_kwargs)`` wrapped in :class:`ResidualMCBWrapper`.

    Also the entry point of the registered ``wbc_bench/Residual<Category>-v0`` ids.
    """
    import wbc_bench  # noqa: F401  (registers the envs)

    ctl = env_kwargs.pop("control", "torque")
    if ctl != "torque":
        raise ValueError(f"control={ctl!r}: residual RL runs MCB in torque mode (control='torque')")
    env = gym.make(env_id, control="torque", **env_kwargs)
    return ResidualMCBWrapper(env, scale=scale, agent_every=agent_every, mcb_kwargs=mcb_kwargs)
