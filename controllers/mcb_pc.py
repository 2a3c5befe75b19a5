"""MCB-PC: MCB with passivity control on movable and deformable ground (thesis 6.4).

The active element of MCB is the power P_act = -v_sup^T F_sup^opt (6.73) that moving
support contacts exchange with the controller. MCB-PC splits it into the group motion
and the relative motion of the supports (6.74)-(6.76) with the weighted pseudo-inverse
of the contact map (6.75, W_sup = Q_sup):

* mean support twist  vbar = (Ad_sup)^{Q+} v_sup = (Ad_sup^T Q^-1 Ad_sup)^-1 Ad_sup^T Q^-1 v_sup,
* group-motion power  P_GM = -vbar^T F_sup^res  with F_sup^res = Ad_sup^T F_sup^opt,

and passivates the group motion by moving the setpoints of the CoM compliance and, as one
rigid body with it, of the interaction compliances (Omega_int v_int,d = Ad_int Omega_c
v_c,d), following the simplified strategy of 6.4.3 (6.91, sigma_g = 1) with per-DoF energy
tanks (6.92, 6.93):

* a tank k with energy left absorbs the injected power (T_k -= P_GM,k dt) and the
  setpoints do not move (the controller behaves like MCB);
* an empty tank k with P_GM,k > 0 (injection) moves the setpoint with vbar_k (the robot
  "rides the elevator"), so that the power is compensated;
* with P_GM,k <= 0 (the ground drains energy) and an empty tank, the setpoint moves back
  towards its initial value if that decreases the distance d_k (6.91, second line);
  otherwise the tank refills up to T_max,k.

Tanks with zero capacity give exactly (6.91). The variant with gravity-compensation
switching (6.81, 6.82) is available (``gravity_switching=True``), as is the relative
compliance with variable damping (6.66, 6.67, 6.83), off by default as in the thesis
experiments. Causality is resolved by a unit delay: the power terms use the previous
tick's F_sup^opt (6.4.2).

Sign note: the thesis defines P_GM with a minus in (6.76) and without in the text after
(6.91) and in beta_act of (6.92)/(6.93); this module uses the physical meaning throughout
(P_GM > 0 = the controller injects energy, e.g. a loaded foot moving down).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from wbc_bench.controllers.mcb import G0, MCB
from wbc_bench.model import RobotState
from wbc_bench.spatial import exp_so3, rotation_error

__all__ = ["MCBPC"]


class MCBPC(MCB):
    """MCB-PC (thesis 6.4). Args as :class:`MCB`, plus

    Args:
        tank_init: initial energy of the 6 group-motion tanks (x, y, z, rx, ry, rz), J.
        tank_max: capacity of the tanks, J (E7 uses 3 / 0.2 / 5 J for x / y / z).
        gravity_switching: use (6.81)/(6.82) (disable gravity compensation when P_GM^g > 0)
            instead of the simplified (6.91).
        relative_compliance: add the relative compliance with variable damping (6.66).
    """

    def __init__(self, env: Any, *args: Any, tank_init: Sequence[float] = (0.0,) * 6,
                 tank_max: Sequence[float] = (0.0,) * 6, gravity_switching: bool = False,
                 relative_compliance: bool = False, **kwargs: Any) -> None:
        self._tank_init = np.asarray(tank_init, float)
        self._tank_max = np.asarray(tank_max, float)
        if self._tank_init.shape != (6,) or self._tank_max.shape != (6,):
            raise ValueError("tank_init and tank_max need 6 entries (x, y, z, rx, ry, rz)")
        if np.any(self._tank_init < 0) or np.any(self._tank_max < 0):
            raise ValueError("tank energies must be >= 0")
        if relative_compliance:
            raise NotImplementedError(
                "the relative compliance (6.66, 6.67, 6.83) is not implemented yet; the thesis "
                "experiments run MCB-PC without it (6.4.5)")
        self.gravity_switching = gravity_switching
        super().__init__(env, *args, **kwargs)

    def reset(self) -> None:
        super().reset()
        self.tanks = self._tank_init.copy()
        self._x_cd0: np.ndarray | None = None
        self._R_cd0: np.ndarray | None = None
        self._F_prev: np.ndarray | None = None
        self.sigma_g = 1.0
        self.setpoint_offset = np.zeros(6)  # d: setpoint minus initial setpoint (m, rad)
        self.P_GM = np.zeros(6)

    # --------------------------------------------------------------- the tick
    def _control(self, st: RobotState):
        if self._x_cd0 is None:
            self._x_cd0, self._R_cd0 = self.x_cd.copy(), self.R_cd.copy()
        self._passivity_control(st)
        tau, F = super()._control(st)
        self._F_prev = F.copy()
        self.diagnostics.update(self.diagnostics_extra())
        return tau, F

    def _passivity_control(self, st: RobotState) -> None:
        """Move the setpoints by (6.91)/(6.93) with the previous tick's wrenches."""
        dt = self.env.dt
        self.v_cd = np.zeros(6)
        if self._F_prev is None:
            return
        sup = [i for i in range(len(self.ee)) if self.support[i]]
        if not sup:
            return
        AdT = st.AdT_stack
        cols = np.concatenate([np.arange(6 * i, 6 * i + 6) for i in sup])
        AdT_s = AdT[:, cols]  # (6, 6 psi_sup)
        Qinv = 1.0 / self._W[cols]
        v_sup = st.frame_vel_stack[cols]
        F_sup = self._F_prev[cols]
        # (6.75), W = Q_sup: vbar = (Ad^T Q^-1 Ad)^-1 Ad^T Q^-1 v_sup
        A = (AdT_s * Qinv) @ AdT_s.T
        vbar = np.linalg.solve(A, (AdT_s * Qinv) @ v_sup)
        F_res = AdT_s @ F_sup
        if self.gravity_switching:
            F_g = st.mass * G0
            P_g = -vbar @ F_g  # P_GM^g (6.77)
            self.sigma_g = 0.0 if P_g > 0 else 1.0  # (6.82)
            F_cpl = F_res - self.sigma_g * F_g
            P = -vbar * F_cpl  # P_GM^cpl per DoF (6.81)
        else:
            P = -vbar * F_res  # P_GM per DoF (6.76), injected power
        self.P_GM = P
        d = self.setpoint_offset
        v_cd = np.zeros(6)
        for k in range(6):
            if self.tanks[k] > 0.0 and (P[k] <= 0.0 or self.tanks[k] >= P[k] * dt):
                # energy left: the tank absorbs the activity / refills (6.92)
                self.tanks[k] = min(self.tanks[k] - P[k] * dt, max(self._tank_max[k], 0.0))
                continue
            if P[k] > 0.0:  # empty tank and injection: ride along (6.91, 3rd line)
                self.tanks[k] = 0.0
                v_cd[k] = vbar[k]
            elif d[k] * vbar[k] < 0.0:  # draining: use it to move back (2nd line)
                v_cd[k] = vbar[k]
            else:  # draining, nothing to undo: refill the tank (saturates at T_max)
                self.tanks[k] = min(self.tanks[k] - P[k] * dt, self._tank_max[k])
        if not v_cd.any():
            return
        self.v_cd = v_cd
        # integrate the CoM setpoint; interaction setpoints move with it as one rigid body
        x_old = self.x_cd.copy()
        self.x_cd = self.x_cd + v_cd[0:3] * dt
        dR = exp_so3(v_cd[3:6] * dt)
        self.R_cd = dR @ self.R_cd
        for i, name in enumerate(self.ee):
            if self.support[i]:
                continue
            x_i, R_i = self.ee_target[name]
            self.ee_target[name] = (x_old + v_cd[0:3] * dt + dR @ (x_i - x_old), dR @ R_i)
        self.setpoint_offset = np.r_[self.x_cd - self._x_cd0, rotation_error(self.R_cd, self._R_cd0)]

    def diagnostics_extra(self) -> dict[str, Any]:
        return {"tanks": self.tanks.copy(), "P_GM": self.P_GM.copy(), "setpoint_offset": self.setpoint_offset.copy(),
                "sigma_g": self.sigma_g}
