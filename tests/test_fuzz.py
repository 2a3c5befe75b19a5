"""Fuzzing every registered env with random valid and invalid kwargs and actions (hypothesis).

Each example builds one env from a random ladder level of its category (or the defaults)
with one kwarg replaced by a random value — of the right type and a scaled size, or of
a wrong type, NaN, inf or a huge number — and then steps it with random actions, among
them invalid ones (NaN, inf, a wrong shape, bool or complex dtype, huge values). What
must hold:

* construction either works or raises ``ValueError``/``TypeError`` (a ``TypeError``
  names the kwarg);
* an invalid action raises ``ValueError``/``TypeError`` and leaves the env usable;
* every observation and reward is finite; nothing else raises;
* an episode whose physics diverged ends (``terminated``) with ``info["diverged"]``, and
  the env's ``divergence_count`` counts exactly those episodes.

The short fuzz runs in the fast suite (derandomized: the same examples every run); the
long one (``slow``) steps the envs more than 10^5 times.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wbc_bench  # noqa: F401  (registers the envs)
from wbc_bench.ladders import available_ladders, load_ladder
from wbc_bench.registration import ENVS

ENV_IDS = sorted(ENVS)
#: kwargs the fuzz leaves alone: rendering (needs a GL context) and the episode length
#: (the events of a category's schedule must fall inside it)
SKIP_KWARGS = {"render_mode", "width", "height", "camera", "episode_seconds"}


def _levels_by_env() -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {e: [{}] for e in ENV_IDS}
    for cat in available_ladders():
        lad = load_ladder(cat)
        out.setdefault(lad.env, [{}]).extend({**lad.common, **lv.kwargs} for lv in lad.levels)
    return out


LEVELS = _levels_by_env()


def _config_fields(env_id: str) -> dict[str, tuple[Any, Any]]:
    """name -> (annotation, default) of the env's config dataclass."""
    cls = gym.spec(env_id).entry_point
    if isinstance(cls, str):
        mod, _, name = cls.partition(":")
        import importlib

        cls = getattr(importlib.import_module(mod), name)
    cfg = cls.config_class
    hints = typing.get_type_hints(cfg)
    out = {}
    for f in dataclasses.fields(cfg):
        if f.name in SKIP_KWARGS:
            continue
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)  # type: ignore[misc]
        out[f.name] = (hints.get(f.name, Any), default)
    return out


REFUSALS: list[str] = []
BAD_VALUES = ["x", "no", "false", None, [1, 2], {"a": 1}, True, float("nan"), float("inf"), -float("inf"),
              -1e9, 1e9, 2.5, -1, 0, ()]


@st.composite
def env_kwargs(draw: Any, env_id: str) -> dict[str, Any]:
    kw = dict(draw(st.sampled_from(LEVELS[env_id])))
    kw.setdefault("control", draw(st.sampled_from(["torque", "pd"])))
    fields = _config_fields(env_id)
    mode = draw(st.sampled_from(["level", "scaled", "scaled", "bad"]))
    if mode == "level":
        return kw
    name = draw(st.sampled_from(sorted(fields)))
    _, default = fields[name]
    base = kw.get(name, default)
    if mode == "scaled" and isinstance(base, (int, float)) and not isinstance(base, bool):
        scale = draw(st.sampled_from([0.5, 0.9, 1.1, 2.0, 0.0, -1.0]))
        kw[name] = type(base)(base * scale) if isinstance(base, float) else int(base * scale)
    else:
        kw[name] = draw(st.sampled_from(BAD_VALUES))
    return kw


def _bad_action(kind: str, n: int) -> Any:
    return {"nan": np.full(n, np.nan), "inf": np.r_[np.inf, np.zeros(n - 1)], "shape": np.zeros(n + 1),
            "bool": np.zeros(n, bool), "complex": np.zeros(n, complex), "none": None, "str": ["a"] * n}[kind]


def _finite_obs(obs: Any) -> bool:
    if isinstance(obs, dict):
        return all(np.all(np.isfinite(v)) for v in obs.values())
    return bool(np.all(np.isfinite(obs)))


def fuzz_episode(data: Any, env_id: str, n_steps: int) -> dict[str, int]:
    """One example: build (or be refused), then ``n_steps`` random steps with resets."""
    kw = data.draw(env_kwargs(env_id), label="kwargs")
    try:
        env = gym.make(env_id, **kw)
    except (ValueError, TypeError) as e:  # a clear refusal is fine
        msg = str(e)
        REFUSALS.append(f"{env_id} {kw}: {type(e).__name__}: {msg}")
        if isinstance(e, TypeError):
            assert any(k in msg for k in kw), f"TypeError does not name the kwarg: {msg}"
        return {"steps": 0, "refused": 1, "diverged": 0, "episodes": 0}
    u = env.unwrapped
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31 - 1), label="seed"))
    obs, _ = env.reset(seed=int(rng.integers(1 << 30)))
    assert _finite_obs(obs)
    n = u.action_space.shape[0]
    diverged = episodes = steps = 0
    for _ in range(n_steps):
        r = rng.random()
        if r < 0.03:
            kind = ["nan", "inf", "shape", "bool", "complex", "none", "str"][int(rng.integers(7))]
            with pytest.raises((ValueError, TypeError)):
                env.step(_bad_action(kind, n))
            continue
        a = rng.uniform(-1, 1, n) * (1e3 if r < 0.06 else (1e200 if r < 0.07 else 1.0))
        obs, reward, term, trunc, info = env.step(a)
        steps += 1
        assert _finite_obs(obs), f"non-finite observation at t = {info['time']}"
        assert math.isfinite(reward)
        if info["diverged"]:
            assert term and info["termination_reason"] == "diverged"
        if term or trunc:
            episodes += 1
            diverged += bool(info["diverged"])
            obs, _ = env.reset()
    assert u.divergence_count == diverged
    env.close()
    return {"steps": steps, "refused": 0, "diverged": diverged, "episodes": episodes}


@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=6, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_fuzz_env_kwargs_and_actions(env_id: str, data: Any) -> None:
    fuzz_episode(data, env_id, n_steps=60)


_TOTALS: dict[str, int] = {"steps": 0, "refused": 0, "diverged": 0, "episodes": 0}


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=55, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_fuzz_long(env_id: str, data: Any) -> None:
    """>= 10^5 steps over all envs (15 envs x 55 examples x up to 400 steps; about half the examples are refused kwargs)."""
    for k, v in fuzz_episode(data, env_id, n_steps=250).items():
        _TOTALS[k] += v


@pytest.mark.slow
def test_fuzz_long_reached_its_budget() -> None:
    """Runs after :func:`test_fuzz_long` (file order): the long fuzz took >= 10^5 steps."""
    if _TOTALS["steps"] == 0:
        pytest.skip("test_fuzz_long did not run in this session")
    print(f"fuzz totals: {_TOTALS}")
    assert _TOTALS["steps"] >= 100_000, _TOTALS
