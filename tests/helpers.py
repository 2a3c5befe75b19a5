"""Shared test helpers (imported by the test modules; not a test file)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym

import wbc_bench  # noqa: F401  (registers the envs)
from wbc_bench.controllers import make_policy


def run_policy(env_id: str, policy: str, seed: int = 0, log: list | None = None, **env_kwargs):
    """Run one episode of ``policy`` on ``env_id``; return (terminated, last info).

    ``log``, if given, receives every step's info.
    """
    env = gym.make(env_id, **env_kwargs)
    pol = make_policy(policy, env)
    obs, info = env.reset(seed=seed)
    pol.reset()
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        if log is not None:
            log.append(info)
        if term or trunc:
            return term, info


class CrashingPolicy:
    """A ``module:Class`` policy with a bug: raises on its first action (CI gate tests)."""

    def __init__(self, env):
        self.env = env

    def reset(self):
        pass

    def __call__(self, obs):
        raise RuntimeError("a bug in the policy")


# -- policies for the worker-failure tests (tests/test_scoring_workers.py) ---------------------------
# They behave like ``pd_hold`` in the test process (pid ``$WBC_TEST_MAIN_PID``) and misbehave on
# their first action in any other process (a spawned local worker or a Ray worker).


def in_worker() -> bool:
    """True in a process other than the test process (``$WBC_TEST_MAIN_PID``)."""
    import os

    main_pid = os.environ.get("WBC_TEST_MAIN_PID")
    return main_pid is not None and os.getpid() != int(main_pid)


class _PDHold:
    def __init__(self, env):
        self.env = env
        self.inner = make_policy("pd_hold", env)
        self.first = True

    def reset(self):
        self.inner.reset()

    def misbehave(self, obs):
        """Called on the first action in a worker; returns an action or None."""

    def __call__(self, obs):
        if self.first:
            self.first = False
            if in_worker():
                act = self.misbehave(obs)
                if act is not None:
                    return act
        return self.inner(obs)


class KilledAlwaysPolicy(_PDHold):
    """pd_hold whose first action in a worker process SIGKILLs that process."""

    def misbehave(self, obs):
        import os
        import signal

        os.kill(os.getpid(), signal.SIGKILL)


class KilledOncePolicy(_PDHold):
    """pd_hold that SIGKILLs its worker process once: on its first action in a worker, if
    the file ``$WBC_TEST_KILL_MARKER`` does not exist yet (it creates it, atomically)."""

    def misbehave(self, obs):
        import os
        import signal

        try:
            os.close(os.open(os.environ["WBC_TEST_KILL_MARKER"], os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except (KeyError, FileExistsError):
            return None
        os.kill(os.getpid(), signal.SIGKILL)


class RaisesInWorkerPolicy(_PDHold):
    """pd_hold that raises RuntimeError on its first action in a worker process."""

    def misbehave(self, obs):
        raise RuntimeError("a bug in the policy, in a worker")


class NaNInWorkerPolicy(_PDHold):
    """pd_hold whose first action in a worker process is NaN (env.step raises ValueError)."""

    def misbehave(self, obs):
        import numpy as np

        return np.full(self.env.action_space.shape, np.nan)


# -- scoring fixtures shared by the evaluation, CLI and leaderboard tests ---------------------------
#: A two-episode protocol: Stand-v0 for 0.4 s (zero torque falls at ~0.3 s).
TINY_PROTOCOL = """name: tiny
description: Stand-v0 for 0.4 s (zero torque falls at ~0.3 s)
episode_seconds: 0.4
bootstrap: {reps: 200, seed: 0}
entries:
  - ladder: stand
    levels: [nominal]
    seeds: [0, 1]
"""

#: The committed leaderboard results.
COMMITTED_RESULTS = Path(__file__).resolve().parents[1] / "leaderboard" / "results"


def copy_committed_results(tmp_path: Path) -> Path:
    """A copy of the committed results directory under ``tmp_path`` (to edit)."""
    d = tmp_path / "results"
    shutil.copytree(COMMITTED_RESULTS, d)
    return d


def edit_json(path: Path, fn) -> None:
    """Apply ``fn`` to the JSON document in ``path`` and write it back."""
    doc = json.loads(path.read_text())
    fn(doc)
    path.write_text(json.dumps(doc))


def random_state(mj, qpos_stand, rng):
    """A random state of a floating-base robot: ``qpos_stand`` with the base moved (0.3 m
    std) and turned (uniform quaternion), every joint uniform in its range; velocities
    N(0, 1). Returns (qpos, qvel)."""
    import numpy as np

    qpos = np.array(qpos_stand, float)
    qpos[0:3] += rng.normal(0, 0.3, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    for j in range(1, mj.njnt):
        lo, hi = mj.jnt_range[j]
        qpos[mj.jnt_qposadr[j]] = rng.uniform(lo, hi)
    return qpos, rng.normal(0, 1.0, mj.nv)


def _rel(a, b):
    import numpy as np

    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))


def assert_model_matches_mujoco(mj, d, model, qpos, qvel, tol: float = 1e-8) -> None:
    """The controllers' Pinocchio model and MuJoCo agree at (qpos, qvel) to ``tol``: mass
    matrix, bias forces (both velocity conventions), CoM, its velocity and Jacobian, and
    every task frame's Jacobian (Pinocchio's and the tick's compiled one), position and
    orientation (DESIGN.md's MuJoCo <-> Pinocchio conventions)."""
    import mujoco
    import numpy as np
    import pinocchio as pin

    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_forward(mj, d)
    q, v = model.q_from_mujoco(qpos), model.v_from_mujoco(qpos, qvel)
    st = model.update(q, v)
    T = model.mujoco_velocity_map(q)  # qvel_mj = T v_pin (in Pinocchio joint order)
    perm = np.r_[0:6, model._mj_dadr]  # MuJoCo dof index of each Pinocchio dof
    M_mj = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, d, M_mj)
    M_mj = M_mj[np.ix_(perm, perm)]
    h_mj = d.qfrc_bias[perm]
    # generalized forces are dual to velocities: M_pin = T^T M_mj T. T depends on the base
    # orientation, so the bias forces pick up the term of Tdot: h_pin = T^T (h_mj + M_mj Tdot v)
    M_pin = np.triu(model.data.M) + np.triu(model.data.M, 1).T
    assert _rel(M_pin, T.T @ M_mj @ T) < tol
    Tdot_v = np.zeros(mj.nv)
    Tdot_v[0:3] = T[0:3, 0:3] @ np.cross(v[3:6], v[0:3])
    h_bar = st.h_bar  # the bias forces are computed on first read of a lazy quantity
    assert _rel(model.data.nle, T.T @ (h_mj + M_mj @ Tdot_v)) < tol
    # for v_bar (world base velocities) MuJoCo's map is diag(I, R_b^T, I), whose derivative
    # vanishes on v_bar: h_bar = diag(I, R_b, I) h_mj
    Tm_T = np.eye(mj.nv)
    Tm_T[3:6, 3:6] = st.R_b
    assert _rel(h_bar, Tm_T @ h_mj) < tol
    base = mj.body(model.spec.base_body).id
    np.testing.assert_allclose(st.xdot_c, d.subtree_linvel[base], atol=1e-9)
    # CoM and its Jacobian (MuJoCo: subtree of the root body)
    assert _rel(st.x_c, d.subtree_com[base]) < tol
    jac_com = np.zeros((3, mj.nv))
    mujoco.mj_jacSubtreeCom(mj, d, jac_com, base)
    assert _rel(model.data.Jcom, jac_com[:, perm] @ T) < tol
    # task-frame Jacobians (world-aligned at the site origin)
    for name in model.frames:
        site = mj.site(model.spec.contact(name).site).id
        jp, jr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        mujoco.mj_jacSite(mj, d, jp, jr, site)
        J_mj = np.vstack([jp, jr])[:, perm] @ T
        J_pin = pin.getFrameJacobian(model.pin_model, model.data, model._frame_ids[name], pin.LOCAL_WORLD_ALIGNED)
        assert _rel(J_pin, J_mj) < tol, name
        k = model.frames.index(name)  # the tick's own Jacobian (compiled, from the joint Jacobians)
        assert _rel(model._buf["J_stack"][6 * k : 6 * k + 6], J_mj) < tol, name
        np.testing.assert_allclose(st.frame_pos[name], d.site_xpos[site], atol=1e-10)
        np.testing.assert_allclose(st.frame_rot[name], d.site_xmat[site].reshape(3, 3), atol=1e-10)
