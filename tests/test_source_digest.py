"""The sources an agent's checkpoint is tied to: the modules its env (and, for a residual
agent, MCB) runs, read from the files (wbc_bench.sources.source_closure)."""

import importlib

import pytest

pytest.importorskip("stable_baselines3")

from wbc_bench.baselines.train import env_source_digest  # noqa: E402
from wbc_bench.sources import source_closure  # noqa: E402


def test_the_digest_follows_what_the_env_and_mcb_import():
    stand = env_source_digest("wbc_bench/Stand-v0")["files"]
    assert {"envs/stand.py", "envs/base.py", "envs/physics.py", "wbc/spatial.py", "robots/toro_like.py"} <= set(stand)
    assert "controllers/mcb.py" not in stand
    assert "registration.py" not in stand and "__init__.py" not in stand  # the other envs' registry: not this task
    res = env_source_digest("wbc_bench/Push-v0", residual=True)["files"]
    assert {"envs/push.py", "baselines/residual.py", "controllers/mcb.py", "controllers/end_effectors.py",
            "wbc/tasks.py", "wbc/qp/formulation.py", "wbc/nullspace.py"} <= set(res)
    # what MCB does not run is not part of the residual task
    assert not {"controllers/hmcb.py", "wbc/hierarchy.py", "wbc/feasibility/plot.py", "scoring/leaderboard.py"} & set(res)


def test_the_closure_is_read_from_the_files_not_from_the_process():
    before = source_closure(["wbc_bench.controllers.mcb"])
    importlib.import_module("wbc_bench.controllers.hmcb")  # imported elsewhere in the process
    importlib.import_module("wbc_bench.scoring.leaderboard")
    assert source_closure(["wbc_bench.controllers.mcb"]) == before


def test_the_digest_covers_the_registration_of_the_env():
    """Another env's registration does not change an agent's digest; this env's kwargs do."""
    import gymnasium as gym

    a = env_source_digest("wbc_bench/Stand-v0")["sha256"]
    spec = gym.spec("wbc_bench/Stand-v0")
    old = dict(spec.kwargs)
    try:
        spec.kwargs["episode_seconds"] = 3.0
        assert env_source_digest("wbc_bench/Stand-v0")["sha256"] != a
    finally:
        spec.kwargs.clear()
        spec.kwargs.update(old)
    assert env_source_digest("wbc_bench/Stand-v0")["sha256"] == a
