"""The envs' hardware profiles (``hardware="ideal" | "toro"``, envs/hardware.py): the ideal
one is the default robot, the TORO-like one delays each torque command by one 1 ms tick
and lags it with the profile's first-order torque loop, exactly; the balancer stands on it."""

import math

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.hardware import HARDWARE_PROFILES, hardware_profile
from wbc_bench.experiments.thesis import _hw, current_hardware, hardware
from wbc_bench.robots.toro_like import JOINTS, RobotParams


def test_ideal_is_the_default_robot():
    a = gym.make("wbc_bench/Stand-v0").unwrapped
    b = gym.make("wbc_bench/Stand-v0", hardware="ideal").unwrapped
    for name in ("actuator_delay", "actuator_dyntype", "actuator_dynprm", "dof_frictionloss", "dof_damping",
                 "dof_armature"):
        assert np.array_equal(getattr(a.model, name), getattr(b.model, name)), name
    assert a.model.na == 0 and a.model.nhistory == 0 and a.hardware.name == "ideal"


def test_unknown_profile_is_named():
    with pytest.raises(ValueError, match="hardware='tor'; valid: 'ideal', 'toro'"):
        gym.make("wbc_bench/Stand-v0", hardware="tor")
    with pytest.raises(ValueError, match="command_delay"):
        RobotParams(command_delay=-1e-3)


def test_a_toro_component_is_a_profile_name_in_any_process():
    """"toro/<c>" resolves without registration (a fresh worker process knows it too)."""
    import subprocess
    import sys

    assert hardware_profile("toro/delay").command_delay == HARDWARE_PROFILES["toro"].command_delay
    assert hardware_profile("toro/friction").command_delay == 0.0
    assert set(HARDWARE_PROFILES) == {"ideal", "toro"}
    with pytest.raises(ValueError, match="hardware='toro/gears'"):
        hardware_profile("toro/gears")
    code = ("import gymnasium as gym, wbc_bench; e = gym.make('wbc_bench/Stand-v0', hardware='toro/lag').unwrapped; "
            "print(e.hardware.name, e.model.na)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["toro/lag", "25"]


def test_toro_torque_is_delayed_one_tick_and_lagged_first_order():
    """A held step command to the left knee: the applied torque is 0 at the command's tick
    (the delay) and then follows tau (1 - exp(-t / T)) with T = 1 / (2 pi 40 Hz), as a
    continuous first-order lag sampled at 1 kHz (to 1e-9 N m)."""
    env = gym.make("wbc_bench/Stand-v0", hardware="toro").unwrapped
    hw = hardware_profile("toro")
    assert hw.torque_time_constant == pytest.approx(1 / (2 * math.pi * 40.0))
    T = float(env.model.actuator_dynprm[0, 0])  # the model's (MJCF's 9 digits of it)
    assert T == pytest.approx(hw.torque_time_constant, rel=1e-6)
    env.reset(seed=0)
    knee = [j.name for j in JOINTS].index("left_knee")
    a = np.zeros(25)
    a[knee] = 0.5
    tau_cmd = 0.5 * JOINTS[knee].tau_max
    applied = []
    for _ in range(8):
        *_, info = env.step(a)
        applied.append(info["tau"][knee])
    # tick 0: the delayed command is the reset's (0); tick 1 starts the lag from 0
    expect = [0.0, 0.0] + [tau_cmd * (1 - math.exp(-k * env.dt_physics / T)) for k in range(1, 7)]
    assert np.allclose(applied, expect, rtol=0, atol=1e-9), (applied, expect)
    # the joint torque sensor measures the lagged torque (with the profile's sensor noise, 0.2 N m)
    obs, *_ = env.step(a)
    assert abs(obs["joint_torque"][knee] - tau_cmd * (1 - math.exp(-7 * env.dt_physics / T))) < 1.5


def test_toro_pd_mode_starts_from_the_reset_targets():
    """pd mode: the delay's history holds the reset's targets (the nominal posture), so the
    first tick pulls no joint towards zero: the zero action stands as in the ideal robot."""
    tau = {}
    for hw in ("ideal", "toro"):
        env = gym.make("wbc_bench/Stand-v0", control="pd", hardware=hw, init_noise=0.0).unwrapped
        env.reset(seed=0)
        *_, info = env.step(np.zeros(25))
        tau[hw] = info["tau"]
    # the same torques but for the joints' friction (a target of 0 would be ~1000 N m at a knee)
    assert np.abs(tau["toro"] - tau["ideal"]).max() < 2 * HARDWARE_PROFILES["toro"].frictionloss["leg"]
    assert env.model.actuator_dyntype[0] == 0  # the torque lag is a torque-mode effect


def test_mcb_stands_on_the_toro_profile():
    """MCB on Stand-v0 with the TORO-like hardware: stands 3 s, the CoM within 1 cm of its
    setpoint (the thesis' static error with joint friction: < 3 cm, E1)."""
    env = gym.make("wbc_bench/Stand-v0", hardware="toro", episode_seconds=3.0)
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    err = []
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        err.append(float(np.linalg.norm(pol.diagnostics["com_error"])))
        if term or trunc:
            break
    assert not term and info["time"] == pytest.approx(3.0)
    assert max(err[500:]) < 0.01, max(err[500:])
    assert pol.diagnostics["qp_ok"]


def test_the_experiments_run_on_the_profile_of_the_context():
    assert current_hardware() == "ideal" and _hw({"a": 1}) == {"a": 1}
    with hardware("toro"):
        assert _hw({"a": 1}) == {"a": 1, "hardware": "toro"}
    assert current_hardware() == "ideal"
    with pytest.raises(ValueError, match="valid"):
        with hardware("nope"):
            pass
    assert {"ideal", "toro"} <= set(HARDWARE_PROFILES)



# ------------------------------------------------------------------ the thesis experiments on toro
# (docs/fidelity.md, scripts/fidelity.py: every experiment on both profiles; numbers seed 0)
def _on_toro(eid: str, **kwargs):
    from wbc_bench.experiments.thesis import EXPERIMENTS

    with hardware("toro"):
        return EXPERIMENTS[eid](**kwargs)


@pytest.mark.slow
def test_e7_on_toro_the_tanks_empty_in_the_thesis_order_and_the_com_drifts_forward():
    """E7 (Fig. 6.12) on the TORO-like hardware: the y tank (0.2 J) empties first, then the
    x tank (3 J), and after it the CoM drifts to the front, as on TORO (thesis: ~5 s, ~25 s;
    here 1.2 s and 5.5 s: the joints' friction drains them, docs/fidelity.md)."""
    rep = _on_toro("E7")
    t = rep.trace["times"]
    assert t["y"] < t["x"] < 40.0
    drift = [v for q, _, v, _ in rep.rows if q.startswith("CoM x drift after the x tank")][0]
    assert drift > 1.0  # cm, to the front


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="E6 on toro: MCB on the mats still stands still (growth 0.9, CoM 1 mm "
                   "peak-to-peak); the thesis' growing oscillation (2.6 cm, 10 deg) is not reproduced by a 1 ms "
                   "delay, a 40 Hz torque lag, friction or noise")
def test_e6_on_toro_mcb_oscillation_grows():
    from wbc_bench.experiments.thesis import VERDICTS

    assert VERDICTS["E6"](_on_toro("E6"))[0] == "yes"


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="E5 on toro: MCB injects +3.6 J on the flipped rocker (ideal +1.2 J, thesis "
                   "+11.4 J): the torque lag and the friction add to it, not by a factor of 3")
def test_e5_on_toro_mcb_injects_the_thesis_energy():
    from wbc_bench.experiments.thesis import VERDICTS

    assert VERDICTS["E5"](_on_toro("E5"))[0] == "yes"


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="E4 at A = 8 cm on toro: MCB stands (thesis: falls at ~5.1 s), as on the "
                   "ideal robot")
def test_e4_8cm_on_toro_mcb_falls_and_mcb_plus_stands():
    from wbc_bench.experiments.thesis import VERDICTS

    assert VERDICTS["E4"](_on_toro("E4", amplitude=0.08))[0] == "yes"


def test_the_fidelity_page_is_rendered_from_its_json_with_the_verdicts_of_the_code():
    """docs/fidelity.md is what scripts/fidelity.py --render makes of docs/fidelity.json (the
    verdicts recomputed from the rows by VERDICTS), and every experiment ran on both profiles."""
    import importlib.util
    import json
    from pathlib import Path

    from wbc_bench.experiments.thesis import EXPERIMENTS, VERDICTS

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("fidelity", root / "scripts" / "fidelity.py")
    fid = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fid)
    doc = json.loads((root / "docs" / "fidelity.json").read_text())
    assert fid.render(doc) == (root / "docs" / "fidelity.md").read_text()
    ran = {(r["id"], r["hardware"]) for r in doc["results"]}
    assert set(VERDICTS) == set(EXPERIMENTS)
    assert {(e, p) for e in EXPERIMENTS for p in ("ideal", "toro")} <= ran
