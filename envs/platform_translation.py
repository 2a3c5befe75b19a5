"""``wbc_bench/PlatformTranslation-v0``: stance on a platform that translates horizontally (active).

What it models
    Both feet stand on a 0.9 m x 0.9 m rigid plate (top surface ``platform_height``
    above the floor) that translates horizontally along ``direction`` (deg, 0 = +x
    forward, 90 = +y left), carrying the feet by friction. The displacement follows a
    sinusoid (continuous, amplitude/frequency; peak acceleration A (2 pi f)^2) or a
    sudden step or ramp (default: a 0.3 m minimum-jerk step in T = 1 s, peak
    acceleration 5.77 A / T^2 = 1.73 m/s^2). See :mod:`wbc_bench.envs.platform` for the
    profiles and why the plate is a prescribed-motion slide joint rather than a mocap
    body (a mocap plate would not drag the feet along).

    Note on sinusoids: MCB's CoM compliance (2000 N/m on 76.4 kg) has its natural
    frequency at 0.82 Hz, so a 1 Hz platform sine excites it — MCB falls at 0.1 m,
    1 Hz where the stiff ``pd_hold`` survives up to 0.08 m (seed 0, 4 s). The default
    and the ladder therefore use the sudden (step) profile.

Reference
    EUROBENCH BEAT (sinusoidal/step surface translations, AP and ML) and COMTEST
    (sway response to surface translations), ``shared/PIS.md`` sections 2 and 5; thesis
    Fig. 10.1 category "surface translations" (continuous and sudden, active).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    ===================  =====  =======  ============================================
    name                 unit   default  meaning
    ===================  =====  =======  ============================================
    ``direction``        deg    0.0      translation direction (world, 0 = +x)
    ``profile``          -      "step"   "sine", "step" or "ramp"
    ``amplitude``        m      0.3      amplitude (sine) or final displacement
                                         (step/ramp), in [0, 0.5]
    ``frequency``        Hz     1.0      sine frequency, in (0, 5]
    ``start_time``       s      0.5      motion onset, in [0, episode)
    ``duration``         s      1.0      step/ramp duration, in [0.01, 10]
    ``fade_in``          s      1.0      sine amplitude fade-in, in [0, 10]
    ``platform_height``  m      0.15     top surface above the floor, in [0.05, 0.5]
    ===================  =====  =======  ============================================

    ``ground_friction`` (inherited) is the plate's friction.

Info keys added
    ``platform_disp`` (m) measured displacement along ``direction``,
    ``platform_disp_cmd`` (m) the profile value, ``platform_vel`` (m/s) the profile's
    velocity, ``platform_pos`` (3,) world position of the plate's top centre.

Version history
    v0 — initial version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco
import numpy as np

from wbc_bench.envs.platform import PLATFORM_ARMATURE, MovingPlatformEnv, PlatformConfig

__all__ = ["PlatformTranslationConfig", "PlatformTranslationEnv"]


@dataclass
class PlatformTranslationConfig(PlatformConfig):
    """Keyword arguments of :class:`PlatformTranslationEnv` (see the module docstring)."""

    direction: float = 0.0
    profile: str = "step"
    amplitude: float = 0.3
    frequency: float = 1.0
    duration: float = 1.0

    AMPLITUDE_RANGE: ClassVar[tuple[float, float]] = (0.0, 0.5)
    AMPLITUDE_UNIT: ClassVar[str] = "m"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not math.isfinite(self.direction):
            raise ValueError(f"direction={self.direction} deg must be finite (any value, taken mod 360)")


class PlatformTranslationEnv(MovingPlatformEnv):
    """Stance on a platform translating horizontally (sine, step or ramp)."""

    config_class = PlatformTranslationConfig
    description = "platform translating under both feet: sine/step/ramp (EUROBENCH BEAT / COMTEST)"
    supported_robots = None

    def _add_platform_joint(self, body: mujoco.MjsBody) -> None:
        r = math.radians(self.cfg.direction)
        self._axis = np.array([math.cos(r), math.sin(r), 0.0])
        j = body.add_joint(name="platform_joint", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=self._axis.tolist())
        j.armature = PLATFORM_ARMATURE

    def _task_info(self) -> dict[str, Any]:
        x, v = self.profile(float(self.data.time))
        return {
            "platform_disp": float(self._qpos[self._padr]),
            "platform_disp_cmd": x,
            "platform_vel": v,
            "platform_pos": self._xpos[self._pbody].copy(),
        }
