"""The ``reference`` entry runs, per category, the thesis controller meant for it."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.controllers.mcb_act import MCBACT
from wbc_bench.controllers.mcb_pc import MCBPC
from wbc_bench.controllers.mcb_plus import MCBPlus
from wbc_bench.controllers.mcb import MCB
from wbc_bench.controllers.hmcb import HMCB
from wbc_bench.controllers.li_mpc import LockedInertiaBalancer
from wbc_bench.controllers.lipm_mpc import LIPMBalancer


@pytest.mark.parametrize("env_id, cls", [
    ("wbc_bench/CompliantMat-v0", MCBPC), ("wbc_bench/Rocker-v0", MCBPC), ("wbc_bench/TablePush-v0", MCBACT),
    ("wbc_bench/BoxLift-v0", MCBACT), ("wbc_bench/HandSupport-v0", MCBACT), ("wbc_bench/Stairs-v0", MCBPlus),
    ("wbc_bench/Stand-v0", MCB), ("wbc_bench/Push-v0", MCB), ("wbc_bench/Slope-v0", MCB),
    ("wbc_bench/TaskCoupling-v0", MCB), ("wbc_bench/Kneel-v0", HMCB),
    ("wbc_bench/KneeSupport-v0", HMCB), ("wbc_bench/KneeRest-v0", HMCB),
    ("wbc_bench/TablePress-v0", LIPMBalancer), ("wbc_bench/WallStep-v0", LockedInertiaBalancer)])
def test_each_category_gets_its_thesis_controller(env_id, cls):
    env = gym.make(env_id)
    pol = make_policy("reference", env)
    assert type(pol.controller) is cls


def test_the_reference_takes_the_thesis_settings_of_its_category():
    """On the knees (E15) HMCB runs the "confined" hierarchy of Table 7.2; a kwarg wins."""
    env = gym.make("wbc_bench/Kneel-v0")
    assert make_policy("reference", env).controller.hierarchy == "confined"
    assert make_policy("reference", env, hierarchy="flat").controller.hierarchy == "flat"


def test_the_reference_acts_as_its_controller():
    """Lock-step with the controller it wraps: the same actions, its diagnostics."""
    env_a, env_b = gym.make("wbc_bench/Rocker-v0"), gym.make("wbc_bench/Rocker-v0")
    ref, pc = make_policy("reference", env_a), make_policy("mcb_pc", env_b)
    (oa, _), (ob, _) = env_a.reset(seed=0), env_b.reset(seed=0)
    ref.reset()
    pc.reset()
    for _ in range(300):
        a = ref(oa)
        np.testing.assert_array_equal(a, pc(ob))
        oa, *_ = env_a.step(a)
        ob, *_ = env_b.step(a)
    assert ref.diagnostics is ref.controller.diagnostics and ref.diagnostics["n_fallbacks"] == 0
    assert ref.controller_name == "mcb_pc" and ref.tanks.shape == (6,)


def test_the_committed_reference_results_are_those_of_its_controllers():
    """Every episode of leaderboard/results/reference_standard.json has the PIs of the same
    episode (category, level, seed) in the committed results of the controller it ran (the
    categories whose controller runs with other settings than its default, e.g. HMCB
    "confined" on the knees, and those of a controller that is no leaderboard entry of its
    own (LIPM-MPC, LI-MPC: they balance only their scenes) have no such file: there the
    reference's own results stand)."""
    import json
    import math
    from pathlib import Path

    from wbc_bench.controllers.reference import reference_controller_for, reference_kwargs_for
    from wbc_bench.ladders import load_ladder

    res = Path(__file__).resolve().parents[1] / "leaderboard" / "results"
    ref = json.loads((res / "reference_standard.json").read_text())
    runs: dict[str, dict] = {}
    ctl: dict[str, str] = {}
    own: set[str] = set()
    checked = 0
    for e in ref["episodes"]:
        c = e["category"]
        if c not in ctl and c not in own:
            env = gym.make(load_ladder(c).env)
            name = reference_controller_for(env)
            if reference_kwargs_for(env) or not (res / f"{name}_standard.json").exists():
                own.add(c)
            else:
                ctl[c] = name
        if c in own:
            continue
        if ctl[c] not in runs:
            doc = json.loads((res / f"{ctl[c]}_standard.json").read_text())
            runs[ctl[c]] = {(x["category"], x["level"], x["seed"]): x["pis"] for x in doc["episodes"]}
        other = runs[ctl[c]][(c, e["level"], e["seed"])]
        for k, v in e["pis"].items():
            assert v == other[k] or (isinstance(v, float) and math.isnan(v) and math.isnan(other[k])), (c, k)
        checked += 1
    assert own == {"kneel", "knee_support", "knee_rest", "table_press", "wall_step"}
    assert set(ctl.values()) == {"mcb", "mcb_plus", "mcb_pc", "mcb_act"} and checked == len(ref["episodes"]) - 85
