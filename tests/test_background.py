"""The helper process of the control tick's heavy work (wbc_bench.wbc.feasibility.background)
and MCB-ACT's use of it: results equal the in-tick ones, a wait is measured and counted,
failures are raised with their cause, and a run is the same however long the helper takes."""

import os
import pickle
import signal
import time

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.controllers.mcb_act import configuration_job
from wbc_bench.robots.toro_like import SOLE_PX, SOLE_PY
from wbc_bench.wbc.contacts import RectangularContact
from wbc_bench.wbc.feasibility import background, feasible_wrench_polyhedron
from wbc_bench.wbc.feasibility.polyhedron import _build_robustly


def _feet(dx: float = 0.0) -> list:
    model = RectangularContact(SOLE_PX[0], SOLE_PX[1], SOLE_PY[0], SOLE_PY[1], 0.5, 50.0)
    return [(model, np.eye(3), np.array([dx, 0.1, 0.0])), (model, np.eye(3), np.array([dx, -0.1, 0.0]))]


def test_a_polyhedron_built_in_the_helper_equals_the_local_build():
    contacts = _feet(0.013)
    job = background.submit(_build_robustly, contacts, None)
    poly, _ = background.collect(job)
    local = _build_robustly(contacts, None)
    assert background.helper_pid() not in (None, os.getpid())
    assert poly.n_facets == local.n_facets > 20
    np.testing.assert_array_equal(poly.A, local.A)
    np.testing.assert_array_equal(poly.b, local.b)
    assert not poly.A.flags.writeable and poly.A.flags.c_contiguous  # as a local build's
    assert background.collect(job) == (poly, 0.0)  # collected once, kept


def test_a_result_is_unpickled_by_collect_not_on_arrival():
    """The reader thread keeps an arrived result as bytes: unpickling it (a polyhedron:
    0.1-0.7 ms) happens in the tick that collects it, not in whichever tick the reader
    thread takes the GIL from."""
    job = background.submit(configuration_job, _feet(), 60.0, 0.5, None)
    h = job.helper
    t0 = time.time()
    while job.id not in h.results and time.time() - t0 < 30.0:
        time.sleep(0.01)
    assert isinstance(h.results[job.id], bytes) and len(h.results[job.id]) > 10_000
    (poly, d_min), waited = background.collect(job)
    assert waited == 0.0 and poly.n_facets > 20 and d_min > 0.0 and job.id not in h.results


def test_prefetch_receives_an_arrived_result_and_keeps_its_exception_for_collect():
    slow = background.submit(time.sleep, 0.5)
    assert not background.ready(slow) and not background.prefetch(slow)  # still running: nothing to do
    bad = background.submit(feasible_wrench_polyhedron, [])  # raises in the helper
    t0 = time.time()
    while not background.ready(bad) and time.time() - t0 < 30.0:
        time.sleep(0.01)
    assert background.prefetch(bad) and bad.collected  # received, without raising
    for _ in range(2):  # raised at every collect
        with pytest.raises(ValueError, match="at least one contact"):
            background.collect(bad)
    assert background.collect(slow)[0] is None


def test_collect_returns_the_time_it_waited():
    job = background.submit(time.sleep, 0.3)
    _, waited = background.collect(job)
    assert 0.2 < waited < 5.0
    job = background.submit(time.sleep, 0.0)
    time.sleep(0.5)  # done meanwhile: no wait
    assert background.collect(job)[1] == 0.0


def test_a_failed_call_raises_its_exception_and_the_helper_goes_on():
    with pytest.raises(ValueError, match="at least one contact"):
        background.collect(background.submit(feasible_wrench_polyhedron, []))
    skipped = background.submit(time.sleep, 0.05)
    background.discard(skipped)  # thrown away on arrival
    assert background.collect(background.submit(configuration_job, _feet(), 60.0, 0.5, None))[0][1] > 0.0


def test_a_dead_helper_is_named_and_replaced():
    job = background.submit(time.sleep, 10.0)
    pid = background.helper_pid()
    os.kill(pid, signal.SIGKILL)
    with pytest.raises(background.HelperError, match=f"pid {pid}.*before it returned job"):
        background.collect(job)
    poly, _ = background.collect(background.submit(_build_robustly, _feet(), None))  # a new helper
    assert background.helper_pid() != pid and poly.n_facets > 20
    copy = pickle.loads(pickle.dumps(background.submit(time.sleep, 0.0)))
    with pytest.raises(background.HelperError, match="another process"):
        background.collect(copy)


# ------------------------------------------------------------------ MCB-ACT
def _hand_switch(policy_kwargs: dict, before=None) -> tuple[np.ndarray, dict]:
    """HandSupport-v0 (hand added at 1 s, right foot released at 3 s) for 3.6 s."""
    env = gym.make("wbc_bench/HandSupport-v0", episode_seconds=3.6, info_level="minimal")
    pol = make_policy("mcb_act", env, **policy_kwargs)
    obs, _ = env.reset(seed=0)
    pol.reset()
    qpos, done = [], False
    while not done:
        if before is not None:
            before(pol)
        obs, _, term, trunc, info = env.step(pol(obs))
        done = term or trunc
        qpos.append(env.unwrapped.data.qpos.copy())
    assert not info["fallen"]
    return np.array(qpos), dict(pol.diagnostics, builds=list(pol.polyhedron_builds), support=pol.support.copy())


@pytest.fixture(scope="module")
def switch_runs():
    return {"background": _hand_switch({}), "in_tick": _hand_switch({"polyhedron_delay": None})}


def test_mcb_act_builds_only_the_first_polyhedron_in_a_tick(switch_runs):
    q, d = switch_runs["background"]
    assert len(d["builds"]) == 1 and d["polyhedron_tick_builds"] == 0
    assert "shift_points" in d  # the release's shift started (points from the helper)
    q0, d0 = switch_runs["in_tick"]
    assert d0["polyhedron_tick_builds"] >= 2  # the hand's configuration, the release's
    # the same balance: the hand's polyhedron from the poses at its transition's start, the shift 50 ms later
    assert np.abs(q[-1, :3] - q0[-1, :3]).max() < 5e-3


def test_a_slow_helper_changes_nothing_but_the_waits(switch_runs):
    """Long jobs queued ahead of the controller's own (before its first tick, and before
    the hand becomes a support at 1 s) make the helper late for them: MCB-ACT waits
    (counted) and moves exactly as with a prompt helper."""
    def slow_helper(pol):
        if pol._ticks in (0, 990):
            background.discard(background.submit(time.sleep, 1.0))

    q_fast, d_fast = switch_runs["background"]
    q_slow, d_slow = _hand_switch({}, before=slow_helper)
    assert d_slow["polyhedron_waits"] >= 1 and d_slow["polyhedron_wait_s"] > d_fast["polyhedron_wait_s"] + 0.5
    np.testing.assert_array_equal(q_slow, q_fast)


# ------------------------------------------------------------------ LI-MPC
LI_MPC = "wbc_bench.controllers.li_mpc:LockedInertiaBalancer"


def _wall_step(policy_kwargs: dict, before=None) -> tuple[np.ndarray, dict]:
    env = gym.make("wbc_bench/WallStep-v0", episode_seconds=0.4, info_level="minimal")
    pol = make_policy(LI_MPC, env, **policy_kwargs)
    obs, _ = env.reset(seed=0)
    pol.reset()
    qpos, done, k = [], False, 0
    while not done:
        if before is not None:
            before(k)
        obs, _, term, trunc, info = env.step(pol(obs))
        done, k = term or trunc, k + 1
        qpos.append(env.unwrapped.data.qpos.copy())
    return np.array(qpos), dict(pol.diagnostics)


def test_li_mpc_solve_delay_is_checked_and_automatic():
    env = gym.make("wbc_bench/WallStep-v0")
    from wbc_bench.controllers.li_mpc import LockedInertiaBalancer

    assert LockedInertiaBalancer(env).solve_delay == pytest.approx(0.01)  # 20 Hz: beside the loop
    assert LockedInertiaBalancer(env, rate_hz=1000.0).solve_delay is None  # every tick: in it
    with pytest.raises(ValueError, match="solve_delay"):
        LockedInertiaBalancer(env, solve_delay=0.05)  # not before the next solve


def test_li_mpc_plans_beside_the_loop_and_a_slow_helper_changes_nothing_but_the_waits():
    q_fast, d_fast = _wall_step({})
    q_tick, d_tick = _wall_step({"solve_delay": None})
    assert d_fast["mpc_solves"] == d_tick["mpc_solves"] == 8 and d_fast["mpc_failures"] == 0
    # the plan 10 ms late: the same stance within 1 mm while the robot settles on the wall
    assert 0.0 < np.abs(q_fast[:, :3] - q_tick[:, :3]).max() < 1e-3

    def slow_helper(k):
        if k % 50 == 49:  # a long job queued just ahead of each solve
            background.discard(background.submit(time.sleep, 0.05))

    q_slow, d_slow = _wall_step({}, before=slow_helper)
    assert d_slow["mpc_waits"] >= 5 and d_slow["mpc_wait_s"] > 0.1
    np.testing.assert_array_equal(q_slow, q_fast)
