"""MCB-PC (thesis 6.4): passivity control on movable/deformable ground."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy


def test_on_rigid_ground_behaves_like_mcb():
    """Rigid ground: v_sup ~ 0, so P_GM ~ 0: MCB-PC stands like MCB, setpoints barely move
    (< 2 mm, from the soft contacts' micro-motion) and the controller injects no energy."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=3.0)
    pol = make_policy("mcb_pc", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    E = 0.0
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        E += info["energy_in"]
    assert not term
    assert np.linalg.norm(pol.diagnostics["setpoint_offset"][:3]) < 0.002
    assert E < 0.05  # J


def test_tank_arguments_are_validated():
    env = gym.make("wbc_bench/Stand-v0")
    with pytest.raises(ValueError, match="6 entries"):
        make_policy("mcb_pc", env, tank_init=(1.0, 2.0))
    with pytest.raises(ValueError, match=">= 0"):
        make_policy("mcb_pc", env, tank_init=(-1.0,) * 6)


@pytest.fixture(scope="module")
def e5():
    from wbc_bench.experiments import run_e5

    return run_e5()


def test_e5_mcb_pc_drains_energy_and_rides_along(e5):
    """E5: on the flipped rocker MCB-PC drains energy (int qdot^T tau dt < 0, thesis -37 J)
    and its setpoints move by about half the foot's vertical amplitude (thesis 2.8 of 5.6 cm:
    the mean support velocity weights both feet equally)."""
    r = e5.trace["results"]
    assert e5.survived
    assert r["MCB-PC"]["E"] < -5.0
    assert r["MCB-PC"]["E"] < r["MCB"]["E"]
    assert 0.4 < r["MCB-PC"]["setpoint_dz"] / r["MCB-PC"]["foot_dz"] < 0.6
    assert r["MCB"]["setpoint_dz"] == 0.0  # MCB keeps its setpoints


@pytest.mark.xfail(reason="E5 hardware: MCB injects +11.4 J; in simulation its net energy is about "
                          "-1.5 J (no net injection): not reproduced, see the issue note", strict=False)
def test_e5_mcb_injects_energy(e5):
    assert e5.trace["results"]["MCB"]["E"] > 0.0
