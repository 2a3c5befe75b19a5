"""Hardware profiles of the simulated robot: the env option ``hardware="ideal" | "toro"``.

``"ideal"`` is the robot as the envs simulate it by default: the commanded joint torque
acts in the same 1 ms physics step, exactly, with the joints' small rigid-body friction
and ideal sensors (unless ``sensor_noise`` is set).

``"toro"`` adds what separates the thesis' hardware (thesis Chapter 5, TORO: 25 joints
of DLR-KUKA LBR technology, torque-controlled through link-side joint torque sensors,
the balancer on a PREEMPT_RT computer at 1 kHz) from that ideal, each as a documented
physical mechanism and not fitted to any experiment's outcome:

* **one-tick command delay** (``command_delay`` = 1 ms): a sampled 1 kHz loop reads its
  sensors at tick k and its torques act from tick k + 1 (MuJoCo's actuator ``delay``
  with a control history; zero-order hold).
* **finite torque bandwidth** (``torque_bandwidth_hz`` = 40 Hz): each joint's torque
  controller (torque-sensor feedback around the motor and the elastic gear) follows
  its command as a first-order lag of that cut-off (MuJoCo ``filterexact`` actuator
  dynamics; the joint torque sensors measure the lagged torque). The thesis gives no
  figure for TORO's torque loop; 40 Hz is an assumed value of the order of
  torque-controlled harmonic-drive joints, not identified on TORO. The gear's
  elasticity enters only through this lag (no motor-side state is simulated). In
  ``control="pd"`` the lag is not applied (the PD law runs as MuJoCo actuator gains,
  whose filter would lag the target instead of the torque); the delay is.
* **residual joint friction** (``frictionloss``: 1 % of each joint group's largest
  torque limit, Coulomb, at the link; the ideal robot's is 0.2-0.5 %): the torque sensor
  sits behind the gear, so the torque loop divides the harmonic drive's friction (a few
  % of the rated torque) by its gain and leaves a residue of about 1 %; the thesis names
  joint friction as the cause of E1's static CoM error (< 3 cm) and of E11's coupling.
  An assumed figure, not identified on TORO, and the effect that decides most of the
  profile's results (docs/fidelity.md).
* **sensor noise** (``sensor_noise`` level 1 added to the env's ``sensor_noise``):
  :data:`wbc_bench.envs.base.SENSOR_NOISE_STD` on the encoders, joint torque sensors,
  IMU and the ankle F/T sensors.

A profile changes the simulated robot only: the controllers and their model are the
same under both profiles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

__all__ = ["HardwareProfile", "HARDWARE_PROFILES", "hardware_profile", "toro_component"]


@dataclass(frozen=True)
class HardwareProfile:
    """The actuator and sensor effects of one hardware profile.

    Attributes:
        name: the profile's name (the env's ``hardware`` value).
        command_delay: seconds from a command to the torque joints until it acts (0: the
            same physics step).
        torque_bandwidth_hz: cut-off of the first-order joint-torque lag (None: none).
        frictionloss: Coulomb joint friction per joint group (N m); None: the robot's
            default (:class:`~wbc_bench.robots.toro_like.RobotParams`).
        sensor_noise: noise level added to the env's ``sensor_noise``.
        summary: one line for tables and ``wbc-bench list``.
    """

    name: str
    command_delay: float = 0.0
    torque_bandwidth_hz: float | None = None
    frictionloss: Mapping[str, float] | None = None
    sensor_noise: float = 0.0
    summary: str = ""

    @property
    def torque_time_constant(self) -> float:
        """The torque lag's time constant 1 / (2 pi f) in seconds (0: no lag)."""
        return 0.0 if self.torque_bandwidth_hz is None else 1.0 / (2.0 * math.pi * self.torque_bandwidth_hz)

    def as_dict(self) -> dict:
        """JSON-ready description (results provenance, docs)."""
        return {"name": self.name, "command_delay_s": self.command_delay,
                "torque_bandwidth_hz": self.torque_bandwidth_hz,
                "frictionloss_Nm": dict(self.frictionloss) if self.frictionloss is not None else None,
                "sensor_noise": self.sensor_noise}


def _toro_friction() -> dict[str, float]:
    # 1 % of each group's largest torque limit (legs 176, torso 60, arms 100, wrists 20 N m)
    return {"leg": 1.76, "torso": 0.60, "arm": 1.00, "wrist": 0.20}


#: The profiles by name.
HARDWARE_PROFILES: dict[str, HardwareProfile] = {
    "ideal": HardwareProfile("ideal", summary="torques act at once and exactly; ideal sensors"),
    "toro": HardwareProfile(
        "toro", command_delay=0.001, torque_bandwidth_hz=40.0, frictionloss=_toro_friction(),
        sensor_noise=1.0,
        summary="1 ms command delay, 40 Hz torque lag, Coulomb friction 1 % of tau_max, sensor noise level 1"),
}


def toro_component(component: str) -> HardwareProfile:
    """One effect of the ``"toro"`` profile alone on the ideal robot (``"delay"``, ``"lag"``,
    ``"friction"`` or ``"noise"``), named ``"toro/<component>"``, which envs accept as
    ``hardware`` (for ablations such as ``scripts/fidelity.py``'s)."""
    t = HARDWARE_PROFILES["toro"]
    parts = {"delay": {"command_delay": t.command_delay}, "lag": {"torque_bandwidth_hz": t.torque_bandwidth_hz},
             "friction": {"frictionloss": t.frictionloss}, "noise": {"sensor_noise": t.sensor_noise}}
    if component not in parts:
        raise ValueError(f"component={component!r}; valid: {', '.join(map(repr, parts))}")
    return HardwareProfile(f"toro/{component}", summary=f"the toro profile's {component} alone", **parts[component])


def hardware_profile(name: str) -> HardwareProfile:
    """The profile called ``name`` (``"toro/<component>"``: :func:`toro_component`, in any
    process); ``ValueError`` naming the valid ones otherwise."""
    try:
        return HARDWARE_PROFILES[name]
    except (KeyError, TypeError):
        if isinstance(name, str) and name.startswith("toro/"):
            try:
                return toro_component(name.split("/", 1)[1])
            except ValueError:
                pass
        raise ValueError(f"hardware={name!r}; valid: {', '.join(repr(k) for k in HARDWARE_PROFILES)}") from None
