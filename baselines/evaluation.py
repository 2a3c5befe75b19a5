"""Evaluation during training: the suite's PIs on fixed seeds, as a SB3 callback.

:func:`rollout_pis` runs one episode of a policy in a :class:`~wbc_bench.scoring.ScoreWrapper`
env and returns the episode's PIs (:mod:`wbc_bench.scoring.pis`), the same numbers the
evaluation runner (``wbc-bench evaluate``) records. Without the scoring package it falls
back to survival time and CoM error computed from ``info`` (``"scorer": "info-fallback"``).

:class:`EvalPIsCallback` evaluates the agent being trained every ``freq`` env steps and at
the end, with the policy built exactly like :class:`~wbc_bench.baselines.sb3_policy.SB3Policy`
builds it from a checkpoint (flatten, normalize with the current VecNormalize statistics,
deterministic ``predict``; residual agents run MCB + agent at 1 kHz), logs the PI means to
TensorBoard under ``eval/`` and appends them to ``evaluations.json`` in the run directory.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

__all__ = ["rollout_pis", "summarize", "EvalPIsCallback", "make_eval_policy", "scorer_available"]


def scorer_available() -> bool:
    try:
        from wbc_bench.scoring import ScoreWrapper  # noqa: F401
    except ImportError:
        return False
    return True


def rollout_pis(env_id: str, env_kwargs: dict[str, Any], policy_factory: Callable[[Any], Any], seed: int) -> dict:
    """One episode of ``policy_factory(env)`` on ``gym.make(env_id, **env_kwargs)`` (info_level full);
    returns its PIs (``survival_time_s``, ``com_error_rms_m``, ``fall_check``, ... as floats)
    and ``return``, the episode's undiscounted sum of the env's rewards."""
    import gymnasium as gym

    import wbc_bench  # noqa: F401

    kw = {**env_kwargs, "info_level": "full"}
    env = gym.make(env_id, **kw)
    if scorer_available():
        from wbc_bench.scoring import ScoreWrapper

        env = ScoreWrapper(env)
    try:
        pol = policy_factory(env)
        obs, info = env.reset(seed=seed)
        pol.reset()
        com0 = info["com_pos"].copy()
        err2, n, emax, ret = 0.0, 0, 0.0, 0.0
        while True:
            obs, r, term, trunc, info = env.step(pol(obs))
            ret += float(r)
            e = float(np.linalg.norm(info["com_pos"] - com0))
            err2 += e * e
            n += 1
            emax = max(emax, e)
            if term or trunc:
                break
        if "pis" in info:
            out = {k: float(v) for k, v in info["pis"].items()}
            out["scorer"] = "wbc_bench.scoring"
        else:  # no scorer: survival and CoM error from info
            out = {"fall_check": float(bool(term)), "survival_time_s": float(info["time"]),
                   "com_error_rms_m": math.sqrt(err2 / max(n, 1)), "com_error_max_m": emax,
                   "scorer": "info-fallback"}
        out["return"] = ret
        out["seed"] = seed
        return out
    finally:
        env.close()


def summarize(episodes: list[dict]) -> dict[str, float]:
    """Mean of each numeric PI over episodes (nan-aware; ``fall_rate`` = mean fall_check)."""
    keys = [k for k in episodes[0] if isinstance(episodes[0][k], float)]
    out: dict[str, float] = {}
    for k in keys:
        v = np.array([e[k] for e in episodes], dtype=float)
        out[k] = float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
    out["fall_rate"] = out.get("fall_check", float("nan"))
    out["n_episodes"] = float(len(episodes))
    return out


def make_eval_policy(env: Any, model: Any, vecnorm: Any, obs_keys: tuple[str, ...],
                     residual: dict[str, Any] | None) -> Any:
    """The policy of a live model: the same construction as :class:`SB3Policy`."""
    from wbc_bench.baselines.sb3_policy import AgentFunction

    agent = AgentFunction(env, model, vecnorm, obs_keys, deterministic=True)
    if residual is None:
        class _P:
            def reset(self) -> None:
                pass

            def __call__(self, obs: Any) -> np.ndarray:
                return agent(obs)

        return _P()
    from wbc_bench.baselines.residual import ResidualMCBPolicy

    return ResidualMCBPolicy(env, agent, scale=residual["scale"], agent_every=residual["agent_every"],
                             mcb_kwargs=residual.get("mcb_kwargs"))


try:
    from stable_baselines3.common.callbacks import BaseCallback
except ImportError:  # pragma: no cover - the rl extra is required for training
    BaseCallback = object  # type: ignore[misc,assignment]


class EvalPIsCallback(BaseCallback):  # type: ignore[misc]
    """Evaluate the PIs of the agent every ``freq`` env steps and at the end of training.

    Args:
        env_id, env_kwargs: the evaluation env (``info_level`` is set to ``"full"``).
        obs_keys: the observation keys the agent is trained on.
        residual: ``{"scale", "agent_every"}`` for a residual agent, else ``None``.
        freq: env steps between evaluations (0: only at the end).
        n_episodes: episodes per evaluation, seeds ``seed ...``.
        log_path: ``evaluations.json`` to append to (``None``: keep in memory only).
    """

    def __init__(self, env_id: str, env_kwargs: dict[str, Any], obs_keys: tuple[str, ...],
                 residual: dict[str, Any] | None, freq: int, n_episodes: int, seed: int,
                 log_path: str | Path | None = None, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.obs_keys = tuple(obs_keys)
        self.residual = residual
        self.freq = int(freq)
        self.n_episodes = int(n_episodes)
        self.seed = int(seed)
        self.log_path = Path(log_path) if log_path else None
        self.history: list[dict[str, Any]] = []
        self._next = self.freq if self.freq > 0 else None

    def evaluate(self) -> dict[str, Any] | None:
        if self.n_episodes <= 0:
            return None
        t0 = time.perf_counter()
        vecnorm = self.model.get_vec_normalize_env()

        def factory(env: Any) -> Any:
            return make_eval_policy(env, self.model, vecnorm, self.obs_keys, self.residual)

        eps = [rollout_pis(self.env_id, self.env_kwargs, factory, self.seed + i) for i in range(self.n_episodes)]
        s = summarize(eps)
        rec = {"timesteps": int(self.num_timesteps), "wall_s": time.perf_counter() - t0, "mean": s,
               "scorer": eps[0]["scorer"], "episodes": eps}
        self.history.append(rec)
        for k in ("return", "survival_time_s", "fall_rate", "torque_saturation_frac", "com_error_rms_m", "com_error_max_m", "body_sway_deg",
                  "tau_ratio_max", "energy_mech_J", "cop_path_length_m"):
            if k in s and math.isfinite(s[k]):
                self.logger.record(f"eval/{k}", s[k])
        self.logger.dump(self.num_timesteps)
        if self.verbose:
            print(f"eval @ {self.num_timesteps}: survival {s.get('survival_time_s'):.2f} s, "
                  f"fall rate {s.get('fall_rate'):.2f}, CoM rms {1000 * s.get('com_error_rms_m', float('nan')):.1f} mm")
        if self.log_path is not None:
            from wbc_bench.baselines.train import json_ready

            self.log_path.write_text(json.dumps(json_ready(self.history), indent=1) + "\n")
        return rec

    def _on_step(self) -> bool:
        if self._next is not None and self.num_timesteps >= self._next:
            self._next += self.freq
            self.evaluate()
        return True

    def _on_training_end(self) -> None:
        if not self.history or self.history[-1]["timesteps"] != self.num_timesteps:
            self.evaluate()
