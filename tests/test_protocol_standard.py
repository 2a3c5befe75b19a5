"""The standard protocol (tasks/protocols/standard.yaml) covers every category of the full
protocol and every ladder, with >= 5 seeds and >= 3 distinct levels per category, within
its compute budget. No episode runs."""

import gymnasium as gym
import pytest

import wbc_bench  # noqa: F401  (registers the envs)
from wbc_bench.ladders import available_ladders, load_ladder
from wbc_bench.scoring.protocol import load_protocol


@pytest.fixture(scope="module")
def standard():
    return load_protocol("standard")


def test_standard_covers_every_category_of_full_and_every_ladder(standard):
    full = load_protocol("full")
    assert set(standard.categories) == set(full.categories)
    assert set(available_ladders()) <= set(standard.categories), "a new ladder needs an entry in standard.yaml"
    assert len(standard.categories) >= 14
    for c, spec in standard.categories.items():
        assert spec.env == full.categories[c].env


def test_standard_has_five_seeds_per_level_and_distinct_levels(standard):
    for c, spec in standard.categories.items():
        assert len(spec.seeds) >= 5, c
        assert len(spec.levels) >= 3, c  # one survived by all, one failed by MCB, and between
        runs = [t for t in standard.episodes if t.category == c]
        for name, _ in spec.levels:
            assert sorted(t.seed for t in runs if t.level == name) == sorted(spec.seeds), (c, name)
        kws = {repr(sorted(load_ladder(c).env_kwargs(n).items())) for n, _ in spec.levels}
        assert len(kws) == len(spec.levels), f"{c}: two levels with the same env kwargs"
    assert len({t.key for t in standard.episodes}) == len(standard.episodes)


def test_standard_fits_its_compute_budget(standard):
    # 2845 simulated seconds, which MCB runs in ~9 min on one core (standard.yaml's
    # header); 2900 s keeps it well inside the budget of 30 min
    secs = {}
    for t in standard.episodes:
        k = (t.env, repr(sorted(t.env_kwargs.items())))
        if k not in secs:
            s = t.env_kwargs.get("episode_seconds")
            if s is None:  # the category's own length (e.g. stairs: its contact schedule)
                env = gym.make(t.env, **t.env_kwargs)
                s = env.unwrapped.cfg.episode_seconds
                env.close()
            secs[k] = float(s)
    total = sum(secs[(t.env, repr(sorted(t.env_kwargs.items())))] for t in standard.episodes)
    assert total <= 2900.0, total
