"""LIPM-MPC: the interaction-aware balancer of thesis 8.1 (Ott et al. 2013, Fig. 8.1).

The lower body is balanced by the LIPM's model-predictive controller (8.10)-(8.15), which
outputs the desired combined CoP of the feet p_Feet; the position-based ZMP controller
(8.18), (8.19) integrates the CoP error into the CoM setpoint; the upper body is a
Cartesian compliance of each hand, a separate controller whose forces the lower body does
not know. The disturbance the hands' contacts exert comes from the momentum-based
observer (8.5)-(8.9) and enters the MPC through K_e (8.15), (8.16); ``use_disturbance=
False`` is the thesis' comparison K_e = 0.

Composition in the suite's torque-controlled framework: the lower body is
:class:`~wbc_bench.controllers.mcb.MCB` with the feet as its only end-effectors, whose CoM
compliance follows the ZMP controller's setpoint (the torque-level counterpart of the
thesis' position-controlled lower body, which reached the CoM setpoint by inverse
kinematics); the upper body adds tau_upper = J_hand^T F_hand^cpl (the hands' compliance
wrenches, 4.10, mapped by the joint columns of their Jacobians) to MCB's torques. The
observer runs on the estimated state (5.2), the measured joint torques and the ankle F/T
sensors.

Parameters the thesis does not give (documented choices): the MPC's N = 20, T = 50 ms and
weights (:class:`~wbc_bench.wbc.lipm.LIPMMPC`), the observer's K_obsv = 50 1/s, the ZMP
controller's m omega0^2 K_ZMP = 5 1/s.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from wbc_bench.controllers.mcb import MCB
from wbc_bench.wbc.compliance import CartesianCompliance
from wbc_bench.wbc.disturbance_observer import MomentumObserver, lipm_disturbance
from wbc_bench.wbc.lipm import LIPM, LIPMMPC
from wbc_bench.wbc.model import RobotState
from wbc_bench.plans.trajectory import TaskTrajectory

__all__ = ["LIPMBalancer"]


class _LowerBodyPlan:
    """The env's plan without the upper body's end-effectors (they are the upper-body
    controller's): what MCB, the lower body, follows; the removed setpoints are kept."""

    def __init__(self, plan: Any, upper: Sequence[str]) -> None:
        self._plan, self._upper = plan, tuple(upper)
        self.upper: dict[str, Any] = {}

    @property
    def world_origin(self) -> tuple[float, float, float]:
        return self._plan.world_origin

    def trajectory(self) -> TaskTrajectory | None:
        tr = self._plan.trajectory()
        if tr is None:
            return None
        ee = dict(tr.ee)
        for name in self._upper:
            if name in ee:
                self.upper[name] = ee.pop(name)
        F_def = {k: v for k, v in tr.F_def.items() if k not in self._upper}
        support = {k: v for k, v in tr.support.items() if k not in self._upper}
        return TaskTrajectory(com=tr.com, ee=ee, q_d=tr.q_d, F_def=F_def, support=support, toe_off=tr.toe_off,
                              edge_support=tr.edge_support, F_def_support=tr.F_def_support)


class LIPMBalancer(MCB):
    """LIPM-MPC with disturbance observer (thesis 8.1). Args as :class:`MCB` (its
    ``end_effectors`` are the feet), plus

    Args:
        use_disturbance: K_e != 0 (True) or K_e = 0 (the thesis' comparison, E16).
        mpc: the LIPM's MPC (default: :class:`LIPMMPC` on the robot's mass and its CoM
            height at the first tick).
        observer_gain: K_obsv of (8.7) (1/s).
        zmp_rate: m omega0^2 K_ZMP of (8.19) (1/s): the CoM setpoint's speed per metre of
            CoP error.
        hands: the upper body's end-effectors (Cartesian compliances, gains ``int_K`` /
            ``int_D`` of :class:`MCBGains`).
    """

    def __init__(self, env: Any, *args: Any, use_disturbance: bool = True, mpc: LIPMMPC | None = None,
                 observer_gain: float = 50.0, zmp_rate: float = 5.0,
                 hands: Sequence[str] = ("left_hand", "right_hand"), **kwargs: Any) -> None:
        u = env.unwrapped
        feet = tuple(n for n in u.robot_spec.default_support if u.robot_spec.contact(n).role == "sole")
        if len(feet) != len(u.robot_spec.default_support):
            raise ValueError("LIPM-MPC balances on the feet only (thesis 8.1.1: a flat floor, the feet the "
                             f"supports); this scene supports on {u.robot_spec.default_support}")
        kwargs.setdefault("end_effectors", feet)
        self.hands = tuple(hands)
        self._lower_plan = _LowerBodyPlan(kwargs.pop("plan", None) or u.plan_source(), self.hands)
        super().__init__(env, *args, plan=self._lower_plan, **kwargs)
        self.use_disturbance = bool(use_disturbance)
        self.zmp_rate = float(zmp_rate)
        self.settle_time = 5.0 / float(observer_gain)
        pm = self.model.pin_model
        self.dist_observer = MomentumObserver(pm, self.act, gain=observer_gain, dt=float(self.env.dt))
        self._ft = dict(self.spec.ft_sites)
        self._palm = [self.spec.contact(h).site for h in self.hands]
        g = self.gains
        self.upper_cpl = CartesianCompliance(g.int_K[0], g.int_K[1], g.int_D[0], g.int_D[1], frame="D")
        self._obs: Mapping[str, np.ndarray] | None = None
        self.mpc: LIPMMPC | None = mpc

    def _extra_reads(self) -> list[str]:
        """The observer's inputs: the measured joint torques and the ankle F/T sensors."""
        return ["joint_torque", *(f"{n}_ft" for n in self.spec.ft_sites)]

    def reset(self) -> None:
        super().reset()
        if hasattr(self, "dist_observer"):
            self.dist_observer.reset()
            self._lower_plan.upper.clear()
        self._origin: np.ndarray | None = None
        self._hand_rel: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._plan0: dict[str, np.ndarray] = {}

    def _state(self, o: Mapping[str, np.ndarray]) -> RobotState:
        self._obs = o
        return super()._state(o)

    def _control(self, st: RobotState) -> tuple[np.ndarray, np.ndarray]:
        o = self._obs
        obsv = self.dist_observer
        obsv.update(st.q, st.v, np.asarray(o["joint_torque"], float),
                    ft={self._ft[n]: o[f"{n}_ft"] for n in self._ft})
        if self._origin is None:  # the first tick: the LIPM's origin under the CoM setpoint
            self._origin = np.array([self.x_cd[0], self.x_cd[1], float(self.plan.world_origin[2])])
            if self.mpc is None:
                self.mpc = LIPMMPC(LIPM(height=float(st.x_c[2] - self._origin[2]), mass=self.model.mass))
        org = self._origin
        F_int = obsv.interaction_wrenches(self._palm)
        e = lipm_disturbance(F_int, obsv.frame_positions(self._palm), org)  # (8.16)
        if self.time < self.settle_time:
            e[:] = 0.0  # the observer's start-up (the reset's drop onto the floor)
        zeta = np.r_[st.x_c[0:2] - org[0:2], st.xdot_c[0:2]]
        p_des = org[0:2] + self.mpc.control(zeta, e, use_disturbance=self.use_disturbance)  # (8.15)
        p_ext = self._measured_cop()
        if p_ext is not None:  # (8.19) with the LIPM's physical sign (see the module docstring)
            self.x_cd[0:2] += (self.zmp_rate * float(self.env.dt)) * (p_ext - p_des)
        tau, F = super()._control(st)
        tau += self._upper_body_torques(st)
        self.diagnostics.update(p_des=p_des, p_measured=p_ext, lipm_disturbance=e, F_int_observed=F_int)
        return tau, F

    def _measured_cop(self) -> np.ndarray | None:
        """The feet's combined CoP on the floor (world x, y) from the F/T sensors (the
        ground wrenches of the observer's last update: their torque about the origin),
        None without load."""
        obsv, org = self.dist_observer, self._origin
        W = np.array([obsv.support_wrenches[s] for s in self._ft.values()])
        P = obsv.frame_positions(list(self._ft.values()))
        f = W[:, 0:3].sum(axis=0)
        if f[2] < 1.0:
            return None
        tau = np.r_[lipm_disturbance(W, P, org), 0.0]
        # the CoP on the floor plane through the origin: zero moment about it (x, y)
        return org[0:2] + np.array([-tau[1], tau[0]]) / f[2]

    def _upper_body_torques(self, st: RobotState) -> np.ndarray:
        """tau_upper = J^T F_cpl of each hand's compliance (4.10), joint columns of the
        hand's Jacobian (Pinocchio order, the joint part). The setpoints are relative to
        the hip (thesis 8.1.5: "stabilized the position and orientation of the hands with
        respect to the hip"): the hand's pose in the hip frame at the first tick, moved by
        the plan's displacement of its setpoint since then (world axes at the first tick,
        carried by the hip)."""
        obsv = self.dist_observer
        d = obsv.data
        tau = np.zeros(self.n)
        R_b, x_b = st.R_b, st.x_b
        for h, s in zip(self.hands, self._palm):
            fid = obsv.frame_id(s)
            J = obsv.jacobian(s)
            x, R = d.oMf[fid].translation, d.oMf[fid].rotation
            if h not in self._hand_rel:  # the first tick: the hand in the hip frame
                self._hand_rel[h] = (R_b.T @ (x - x_b), R_b.T @ R, R_b.copy())
            r0, Rr0, R_b0 = self._hand_rel[h]
            ft = self._lower_plan.upper.get(h)
            dx = np.zeros(3)
            if ft is not None:
                if h not in self._plan0:
                    self._plan0[h] = np.asarray(ft.pos, float).copy()
                dx = np.asarray(ft.pos, float) - self._plan0[h]
            x_d = x_b + R_b @ (r0 + R_b0.T @ dx)
            R_d = R_b @ Rr0
            F, _ = self.upper_cpl.wrench(x, R, J @ st.v, x_d, R_d)
            tau += J[:, 6:].T @ F
            self.diagnostics[f"{h}_error"] = x_d - x
            self.diagnostics[f"{h}_F_cpl"] = F[:3].copy()
        return tau
