"""``ScoreWrapper``: record each step's physical quantities and report the episode's PIs.

::

    env = ScoreWrapper(gymnasium.make("wbc_bench/Stand-v0"))
    obs, info = env.reset(seed=0)
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        if term or trunc:
            print(info["pis"])          # dict of the PIs of wbc_bench.scoring.pis
            break

Per step the wrapper only appends references to the arrays the env already put in
``info`` (they are fresh copies every step) to Python lists; the PIs are computed once,
at the final step (terminated or truncated), and put in that step's ``info["pis"]``
(floats; ``nan`` where undefined). It works inside ``gymnasium.vector`` envs
(``SyncVectorEnv``/``AsyncVectorEnv``, with autoreset): the vector env batches
``info["pis"]`` like any nested info dict, with the mask ``info["_pis"]`` (or, in
``SAME_STEP`` autoreset mode, under ``info["final_info"]``).

Put it outside any wrapper that ends episodes (e.g. a ``TimeLimit``): it scores the
episodes whose end it sees.

Quantities the env's ``info`` does not carry are taken as follows:

* the ankle points of the body-sway PI: the anchor of the joint nearest to each support
  foot's contact frame (walking the kinematic tree up from the foot's body; for the
  TORO-like robot the ankle roll/pitch axis intersection), read from ``MjData.xanchor``;
* the perturbation window of the recovery-time PI: the first ``info`` key of
  ``perturbation_keys`` the env provides, active while its value is non-zero (a bool, a
  number or an array with a non-zero entry); without one, the rest posture and the
  perturbation end are the reset sample;
* the pose of a moving support surface (``info["platform_pos"]``/``["platform_quat"]``
  when the env provides them, with ``info["platform_contacts"]``, the (k,) mask of the
  contact frames on it, if not all are): the slip and (both feet on it) CoP PIs are
  measured relative to that surface;
* the force of a push (the first of :data:`FORCE_KEYS` the env provides, and
  ``push_point``): the final step's ``info["perturbation"]`` describes it as BenchBalance
  does (:func:`~wbc_bench.scoring.pis.perturbation_summary`: magnitude, duration,
  orientation, location; ``nan`` without a push), for the EUROBENCH export;
* a step whose physics diverged (``info["diverged"]``: MuJoCo reset the state) is not
  recorded: the PIs describe the run up to it, with ``diverged`` = 1 and ``success`` = 0;
* with ``keep_trajectory=True`` also the encoder angles/velocities from the observation
  (``joint_pos``/``joint_vel``) for the EUROBENCH export; :attr:`last_trajectory` then
  holds the arrays of the last finished episode.
"""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np

from wbc_bench.scoring.pis import (
    COP_FILTER_HZ,
    COP_RATE_HZ,
    PERTURBATION_LABELS,
    episode_pis,
    measured_contact_model,
    perturbation_summary,
)

__all__ = ["ScoreWrapper", "DEFAULT_PERTURBATION_KEYS", "ankle_joint_ids"]

#: ``info`` keys that mark an active perturbation (first one present wins).
DEFAULT_PERTURBATION_KEYS: tuple[str, ...] = (
    "perturbation_active", "push_active", "push_force", "perturbation_force", "external_force",
    "kick_force",  # CompliantMat-v0's and BodySwayPlatform-v0's kick (before the latter's servoed platform)
    "board_drive_velocity",  # Rocker-v0's driven board (0 when passive)
    "platform_angvel", "platform_vel",  # commanded platform velocity: non-zero while it moves
)

#: ``info`` keys with the force of a push (N, world; the first present is described in
#: ``info["perturbation"]``, BenchBalance's magnitude / duration / orientation / location).
FORCE_KEYS: tuple[str, ...] = ("push_force", "kick_force", "perturbation_force", "external_force")

#: ``info`` keys with the pose of a moving support surface (the slip PI is measured relative to it).
SURFACE_KEYS: tuple[str, ...] = ("platform_pos", "platform_quat", "platform_contacts")

_STEP_KEYS = ("time", "com_pos", "com_vel", "base_pos", "base_quat", "contact_wrench", "contact_wrench_local",
              "contact_pos", "cop", "contact_active", "fallen", "tau", "tau_ratio_max", "energy_abs",
              "energy_in", "clip_count")


def ankle_joint_ids(model: Any, bodies: Sequence[str]) -> list[int]:
    """Per body name, the id of the nearest joint at or above it in the kinematic tree."""
    out = []
    for name in bodies:
        b = model.body(name).id
        while b > 0 and model.body_jntnum[b] == 0:
            b = model.body_parentid[b]
        if b <= 0:
            raise ValueError(f"body {name!r} has no joint above it")
        out.append(int(model.body_jntadr[b] + model.body_jntnum[b] - 1))
    return out


class ScoreWrapper(gym.Wrapper):
    """Accumulates the per-step ``info`` and puts the episode's PIs in the final ``info["pis"]``.

    Args:
        env: a wbc_bench env (wrapped or not).
        perturbation_keys: ``info`` keys that mark an active perturbation (see module doc).
        cop_rate_hz: rate of the grid the CoP PIs sample the filtered CoP on (Hz; every
            control mode on one grid).
        cop_filter_hz: cut-off of the zero-phase 2nd-order Butterworth low-pass applied to
            the CoP at the control rate before that grid (Hz; see
            :func:`~wbc_bench.scoring.pis.posturography_cop`).
        settle_s: the CoP, slip and contact-margin PIs skip the first ``settle_s`` seconds
            after reset (the spawn transient; see :func:`~wbc_bench.scoring.pis.episode_pis`).
        keep_trajectory: also record the encoder joint angles/velocities and keep the
            arrays of the last episode in :attr:`last_trajectory`.
    """

    def __init__(self, env: gym.Env, *, perturbation_keys: Sequence[str] = DEFAULT_PERTURBATION_KEYS,
                 cop_rate_hz: float = COP_RATE_HZ, cop_filter_hz: float = COP_FILTER_HZ, settle_s: float = 0.2,
                 keep_trajectory: bool = False) -> None:
        super().__init__(env)
        u = env.unwrapped
        spec = u.robot_spec
        self._names = tuple(u.contact_frame_names)
        self._models = [measured_contact_model(spec.contact(n)) for n in self._names]
        self._feet = [self._names.index(n) for n in spec.default_support[:2]]
        if len(self._feet) != 2:
            raise ValueError("ScoreWrapper needs two default support feet in the robot spec")
        self._data = u.data
        self._ankle_ids = np.array(ankle_joint_ids(u.model, [spec.contact(self._names[i]).body for i in self._feet]))
        self._pert_keys = tuple(perturbation_keys)
        self.cop_rate_hz = float(cop_rate_hz)
        self.cop_filter_hz = float(cop_filter_hz)
        self.settle_s = float(settle_s)
        self._u = u
        self.keep_trajectory = bool(keep_trajectory)
        self.last_trajectory: dict[str, np.ndarray] | None = None
        self._buf: dict[str, list] = {}
        self._pert_key: str | None = None
        self._surface_keys: tuple[str, ...] = ()
        self._force_key: str | None = None
        self._has_point = False
        self._has_desired = False
        self._done = False
        self._diverged = False

    # ------------------------------------------------------------------ recording
    def _record(self, obs: Any, info: dict[str, Any]) -> None:
        b = self._buf
        for k in _STEP_KEYS:
            b[k].append(info[k])
        b["ankle_pos"].append(self._data.xanchor[self._ankle_ids])
        if self._has_desired:
            b["com_desired"].append(info["com_desired"])
        if self._pert_key is not None:
            v = info.get(self._pert_key, 0.0)
            b["perturbation"].append(bool(np.any(v)))
        for k in self._surface_keys:
            b[k].append(info[k])
        if self._force_key is not None:
            b["perturbation_force"].append(info[self._force_key])
            if self._has_point:
                b["push_point"].append(info["push_point"])
        if self.keep_trajectory:
            o = self._u.obs_as_dict(obs)
            b["joint_pos"].append(o["joint_pos"])
            b["joint_vel"].append(o["joint_vel"])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._has_desired = "com_desired" in info
        self._pert_key = next((k for k in self._pert_keys if k in info), None)
        self._surface_keys = tuple(k for k in SURFACE_KEYS if k in info)
        self._force_key = next((k for k in FORCE_KEYS if k in info and np.shape(info[k]) == (3,)), None)
        self._has_point = self._force_key == "push_force" and "push_point" in info
        keys = list(_STEP_KEYS) + ["ankle_pos"]
        if self._has_desired:
            keys.append("com_desired")
        if self._pert_key is not None:
            keys.append("perturbation")
        keys += list(self._surface_keys)
        if self._force_key is not None:
            keys += ["perturbation_force"] + (["push_point"] if self._has_point else [])
        if self.keep_trajectory:
            keys += ["joint_pos", "joint_vel"]
        self._buf = {k: [] for k in keys}
        self._done = False
        self._diverged = False
        self._record(obs, info)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._buf and not self._done:
            diverged = bool(info.get("diverged", False))
            if diverged:  # MuJoCo's reset state, not the robot's: the PIs end before it
                self._diverged = True
            else:
                self._record(obs, info)
            if terminated or truncated:
                self._done = True
                info["pis"] = self._finish()
                info["perturbation"] = self._perturbation()
        return obs, reward, terminated, truncated, info

    # ------------------------------------------------------------------ scoring
    def trajectory(self) -> dict[str, np.ndarray]:
        """The arrays recorded so far in this episode (row 0: the reset sample)."""
        return {k: np.asarray(v) for k, v in self._buf.items()}

    def _perturbation(self) -> dict[str, float]:
        """BenchBalance's description of the episode's push (:func:`perturbation_summary`;
        the location above the feet's height at reset); all ``nan`` without one."""
        b = self._buf
        s = None
        if self._force_key is not None:
            ground = float(np.mean(b["contact_pos"][0][self._feet, 2]))
            s = perturbation_summary(b["time"], b["perturbation_force"], b.get("push_point"), ground)
        return s if s is not None else {k: float("nan") for k in PERTURBATION_LABELS}

    def _finish(self) -> dict[str, float]:
        tr = self.trajectory()
        rest = end = 0
        if "perturbation" in tr and tr["perturbation"].any():
            on = np.flatnonzero(tr["perturbation"])
            rest = max(int(on[0]) - 1, 0)
            n = tr["perturbation"].shape[0]
            # still active at the last sample (a platform sine to the end): it never
            # ended, so the recovery time is undefined (an end index past the run: nan)
            end = int(on[-1]) if on[-1] < n - 1 else n
        pis = episode_pis(tr, feet=self._feet, models=self._models, cop_rate_hz=self.cop_rate_hz,
                          cop_filter_hz=self.cop_filter_hz, settle_s=self.settle_s, rest_index=rest,
                          perturbation_end_index=end, diverged=self._diverged)
        if self.keep_trajectory:
            tr["contact_frame_names"] = np.array(self._names)
            self.last_trajectory = tr
        return pis
