"""KneeSupport-v0 (thesis 7.3.2, E13): the knees as point contacts against rests in front of
the shins let the CoM leave the feet's support polygon."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.experiments.thesis import run_e13
from wbc_bench.wbc.contacts import PointContact
from helpers import run_policy


def test_the_scene_gives_the_knees_as_point_contacts_and_rests_at_the_gap():
    env = gym.make("wbc_bench/KneeSupport-v0")
    u = env.unwrapped
    env.reset(seed=0)
    spec, m, d = u.robot_spec, u.model, u.data
    assert {"left_knee", "right_knee"} <= set(spec.end_effectors)
    assert spec.contact("left_knee").kind == "point" and spec.contact("left_knee").f_min == 50.0
    assert spec.default_support == ("left_foot", "right_foot")
    for k in ("left_knee", "right_knee"):  # each rest's face gap ahead of its pad, parallel to it
        s = m.site(spec.contact(k).site).id
        b = m.body(f"{k}_support").id
        Rs, Rb = d.site_xmat[s].reshape(3, 3), d.xmat[b].reshape(3, 3)
        assert Rb[:, 2] @ Rs[:, 2] == pytest.approx(-1.0)
        assert (d.site_xpos[s] - d.xpos[b]) @ Rs[:, 2] == pytest.approx(u.cfg.gap, abs=1e-9)
    pol = make_policy("mcb", env)
    names = pol.ee
    assert isinstance(pol.contact_models[names.index("left_knee")], PointContact)
    with pytest.raises(ValueError, match="knee_model"):
        gym.make("wbc_bench/KneeSupport-v0", knee_model="sphere")
    with pytest.raises(ValueError, match="before switch_time"):
        gym.make("wbc_bench/KneeSupport-v0", switch_time=2.0, shift_time=1.0)


def test_a_policy_that_does_not_reach_fails_the_task():
    """pd_hold holds its posture: its CoM stays 20 cm behind the setpoint, the last step
    ends the episode as a failure (``reach_failed``)."""
    term, info = run_policy("wbc_bench/KneeSupport-v0", "pd_hold", com_shift=0.2, switch_time=0.1, shift_time=0.2,
                            shift_seconds=0.3, episode_seconds=0.6)
    assert term and info["reach_failed"] and info["com_error"][0] > 0.15


@pytest.fixture(scope="module")
def e13():
    return run_e13()


@pytest.mark.slow
def test_e13_the_knees_carry_the_com_beyond_the_feet(e13):
    """E13 (Fig. 7.6): with the knees supporting, the CoM of HMCB ("confined", the thesis'
    controller) and of MCB ends 8.6-8.7 cm beyond the soles' front edge (thesis 7.5 cm), the
    knees press 82-94 N (thesis 136-138 N: within x2); without the rests MCB falls (seed 0).
    The feet's CoP stays at the toes (HMCB 13.3 cm, MCB 11.9 cm), where the thesis' returned
    to the ankles."""
    rep = e13
    v = {q: m for q, _, m, _ in rep.rows}
    assert v["MCB without the knee rests: survives"] == 0.0
    for n in ("HMCB", "MCB"):
        assert v[f"{n}: survives and reaches"] == 1.0
        assert v[f"{n}: CoM beyond the feet's support polygon"] > 7.5 / 2
        for side in ("left", "right"):
            assert 137.0 / 2 <= v[f"{n}: knee force, {side}"] <= 137.0 * 2
        assert np.isfinite(v[f"{n}: feet CoP x at the end"])


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="E13: the feet's CoP stays at the toes (HMCB 13.3 cm, MCB 11.9 cm ahead of the "
                   "ankles, seed 0) where the thesis' returned to the ankles: its cQP was 'configured such that "
                   "mainly contact forces are generated' at the knees; the suite's cQP weights are Table 6.1's")
def test_e13_the_feet_cop_returns_to_the_ankles(e13):
    """Thesis Fig. 7.6b: once the knees carry the lean, the feet's CoP is back near the
    ankles (within 3 cm of x = 0)."""
    v = {q: m for q, _, m, _ in e13.rows}
    for n in ("HMCB", "MCB"):
        assert abs(v[f"{n}: feet CoP x at the end"]) < 3.0
