"""MCB-PC: MCB with passivity control on movable and deformable ground (thesis 6.4).

The active element of MCB is the power P_act = -v_sup^T F_sup^opt (6.73) that moving
support contacts exchange with the controller. MCB-PC splits it into the group motion
and the relative motion of the supports (6.74)-(6.76) with the weighted pseudo-inverse
of the contact map (6.75, W_sup = Q_sup):

* mean support twist  vbar = (Ad_sup)^{Q+} v_sup = (Ad_sup^T Q^-1 Ad_sup)^-1 Ad_sup^T Q^-1 v_sup,
* group-motion power  P_GM = -vbar^T F_sup^res  with F_sup^res = Ad_sup^T F_sup^opt,
* internal stress     F_sup^int = (I - (Ad_sup^T)^{Q+} Ad_sup^T) F_sup^opt (6.74),
* relative-motion power P_RM = -v_sup^T F_sup^int (6.76),

and passivates the group motion by moving the setpoints of the CoM compliance and, as one
rigid body with it, of the interaction compliances (Omega_int v_int,d = Ad_int Omega_c
v_c,d), following the simplified strategy of 6.4.3 (6.91, sigma_g = 1) with per-DoF energy
tanks (6.92, 6.93):

* a tank k with energy left absorbs the injected power (T_k -= P_GM,k dt) and the
  setpoints do not move (the controller behaves like MCB);
* an empty tank k with P_GM,k > 0 (injection) moves the setpoint with vbar_k (the robot
  "rides the elevator"), so that the power is compensated — discretised as the
  equivalent control of the sliding mode on P_GM,k = 0: the fraction of vbar_k that
  cancels the injection (see :meth:`MCBPC._passivity_control`; tested on the previous
  tick's wrench as it stands, the unit-delayed switch toggles every tick);
* with P_GM,k <= 0 (the ground drains energy) and an empty tank, the setpoint moves back
  towards its initial value if that decreases the distance d_k (6.91, second line);
  otherwise the tank refills up to T_max,k.

Tanks with zero capacity (the default) give (6.91) applied per DoF: each DoF rides on its
own power. (6.91) read literally — one decision on the total P_GM, all six DoFs ride
together — is ``passivity_law="scalar"``; it falls in E5 and E6 (see :class:`MCBPC`). The variant with gravity-compensation
switching (6.81, 6.82) is available (``gravity_switching=True``), as is the relative
compliance with variable damping (``relative_compliance=True``; (6.66), (6.67), (6.83),
see :meth:`MCBPC._relative_compliance`), off by default as in the thesis experiments
(6.4.5); its variable damper acts at once (6.83), or, with ``rm_tank_max``, through the
per-DoF energy tanks of the relative motion (6.94), (6.95). Causality is resolved by a unit
delay: the power terms
use the previous tick's F_sup^opt (6.4.2).

Sign note: the thesis defines P_GM with a minus in (6.76) and without in the text after
(6.91) and in beta_act of (6.92)/(6.93); this module uses the physical meaning throughout
(P_GM > 0 = the controller injects energy, e.g. a loaded foot moving down). The same holds
for P_RM.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from wbc_bench.wbc.compliance import CartesianCompliance
from wbc_bench.controllers.mcb import MCB
from wbc_bench.jit import kernel
from wbc_bench.wbc.model import RobotState
from wbc_bench.wbc.spatial import _rotation_error, exp_so3_kernel, shift_twist, shift_wrench

__all__ = ["MCBPC"]


def _tank_levels(init: Sequence[float], cap: Sequence[float], names: str, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Initial levels and capacities of six energy tanks (x, y, z, rx, ry, rz), validated."""
    a, b = np.asarray(init, float), np.asarray(cap, float)
    if a.shape != (6,) or b.shape != (6,):
        raise ValueError(f"{names} need 6 entries (x, y, z, rx, ry, rz)")
    if np.any(a < 0) or np.any(b < 0):
        raise ValueError(f"{what} energies must be >= 0")
    if np.any(a > b):
        raise ValueError(f"{what} initial energies must not exceed the capacities (0 <= T <= T_max, 6.92)")
    return a, b


@kernel
def _mean_support_twist(AdT, W, support, v, F_prev, vbar, F_res):  # pragma: no cover - compiled
    """(6.75) with the weights W = Q_sup of the previous cQP: vbar = (Ad^T Q^-1 Ad)^-1
    Ad^T Q^-1 v_sup over the supporting blocks, and the resultant of the previous tick's
    support wrenches F_res = Ad^T F_sup at the CoM."""
    A = np.zeros((6, 6))
    b = np.zeros(6)
    for r in range(6):
        F_res[r] = 0.0
    for i in range(support.shape[0]):
        if not support[i]:
            continue
        for c in range(6 * i, 6 * i + 6):
            qi = 1.0 / W[c]
            for r in range(6):
                a = AdT[r, c] * qi
                b[r] += a * v[c]
                for s in range(r, 6):
                    A[r, s] += a * AdT[s, c]
                F_res[r] += AdT[r, c] * F_prev[c]
    for r in range(6):
        for s in range(r + 1, 6):
            A[s, r] = A[r, s]
    x = np.linalg.solve(A, b)
    for r in range(6):
        vbar[r] = x[r]


@kernel
def _group_motion_step(AdT, W, support, v_sup, F_prev, v_prev, d, gravity_switching, sigma_prev, per_dof, mass, tanks,
                       tank_max, offset, dt, vbar, P, v_cd):  # pragma: no cover - compiled
    """One tick of MCB-PC's passivity control of the group motion (the discretisation of
    :meth:`MCBPC._passivity_control`): the weighted mean support twist vbar and the
    previous resultant (:func:`_mean_support_twist`) with the previous setpoint velocity's
    damping removed (F0 = F_res - d v_prev); the injected power per DoF P = -vbar F0
    (6.76), or with gravity switching P = -vbar (F0 - sigma_prev m g0) (6.81: F_cpl, with
    the sigma_g ``sigma_prev`` that the previous cQP ran with, whose wrench F_prev is) and
    this tick's sigma_g = 0 when P_GM^g = -vbar^T m g0 > 0 (6.82). Then, with ``per_dof`` (the tanks of 6.4.4),
    per DoF k: a tank with energy left absorbs the activity or refills (6.92); an empty
    tank with P_k > 0 rides along with the fraction min(1, P_k / (d_k vbar_k^2)) of vbar_k
    (6.93, the sliding mode on P_GM,k = 0); a draining DoF moves back (vbar_k) while that
    undoes the offset, else refills. Without (6.91, the strategy of 6.4.3): one decision
    on the total P_GM = sum_k P_k — all six DoFs ride with the fraction min(1, P_GM /
    (vbar^T D vbar)) of vbar when P_GM > 0 (the sliding mode on P_GM = 0), move back with
    vbar when P_GM <= 0 and d^T vbar < 0, else stand (``tanks`` untouched). Writes vbar,
    P (per DoF) and the setpoint twist ``v_cd``. Returns (sigma_g, whether the setpoints
    ride)."""
    F_res = np.empty(6)
    _mean_support_twist(AdT, W, support, v_sup, F_prev, vbar, F_res)
    for k in range(6):
        F_res[k] = F_res[k] - d[k] * v_prev[k]  # the setpoints at rest
    sigma = 1.0
    if gravity_switching:
        mg = mass * 9.81
        P_g = -(vbar[2] * mg)  # P_GM^g (6.77): m g0 has only a z component
        sigma = 0.0 if P_g > 0 else 1.0  # (6.82), for this tick's cQP
        F_res[2] = F_res[2] - sigma_prev * mg  # F_cpl (6.81) of the previous cQP's wrench
    for k in range(6):
        P[k] = -vbar[k] * F_res[k]
    riding = False
    if not per_dof:  # (6.91): one decision on the whole group motion, P_GM = sum_k P_k
        P0 = 0.0
        q = 0.0
        back = 0.0
        for k in range(6):
            P0 += P[k]
            q += d[k] * vbar[k] * vbar[k]
            back += offset[k] * vbar[k]
            v_cd[k] = 0.0
        if P0 > 0.0:  # injection: ride along (3rd line), sliding on P_GM = 0
            s = P0 / q if P0 < q else 1.0
        elif back < 0.0:  # draining, and moving with vbar decreases |d| (d^T d-dot < 0): move back (2nd line)
            s = 1.0
        else:  # draining, nothing to undo: the setpoints stand (1st line)
            return sigma, False
        for k in range(6):
            v_cd[k] = s * vbar[k]
        return sigma, True
    for k in range(6):
        Pk, Tk = P[k], tanks[k]
        v_cd[k] = 0.0
        if Tk > 0.0 and (Pk <= 0.0 or Tk >= Pk * dt):
            tanks[k] = min(Tk - Pk * dt, max(tank_max[k], 0.0))  # energy left: absorb / refill (6.92)
            continue
        if Pk > 0.0:  # empty tank and injection: ride along (6.91, 3rd line), sliding on P_GM,k = 0
            tanks[k] = 0.0
            q = d[k] * vbar[k] * vbar[k]
            v_cd[k] = vbar[k] * (Pk / q if Pk < q else 1.0)
        elif offset[k] * vbar[k] < 0.0:  # draining: use it to move back (2nd line)
            v_cd[k] = vbar[k]
        else:  # draining, nothing to undo: refill the tank (saturates at T_max)
            tanks[k] = min(Tk - Pk * dt, tank_max[k])
        if v_cd[k] != 0.0:
            riding = True
    return sigma, riding


@kernel
def _ride_setpoints(v, dt, x_cd, R_cd, support, Xd, Rd, x_new, R_new):  # pragma: no cover - compiled
    """Integrate the CoM setpoint with the twist v over dt (x += v_lin dt, R = exp(S(w dt))
    R) into x_new, R_new; the interaction setpoints (rows of Xd, Rd where not
    ``support``) move with it as one rigid body."""
    dR = np.empty((3, 3))
    w = np.empty(3)
    for i in range(3):
        x_new[i] = x_cd[i] + v[i] * dt
        w[i] = v[3 + i] * dt
    exp_so3_kernel(w, dR)
    for i in range(3):
        for j in range(3):
            R_new[i, j] = dR[i, 0] * R_cd[0, j] + dR[i, 1] * R_cd[1, j] + dR[i, 2] * R_cd[2, j]
    T = np.empty((3, 3))
    for k in range(support.shape[0]):
        if support[k]:
            continue
        r0, r1, r2 = Xd[k, 0] - x_cd[0], Xd[k, 1] - x_cd[1], Xd[k, 2] - x_cd[2]
        for i in range(3):
            Xd[k, i] = x_new[i] + dR[i, 0] * r0 + dR[i, 1] * r1 + dR[i, 2] * r2
            for j in range(3):
                T[i, j] = dR[i, 0] * Rd[k, 0, j] + dR[i, 1] * Rd[k, 1, j] + dR[i, 2] * Rd[k, 2, j]
        Rd[k] = T


@kernel
def _passivity_tick(AdT, W, support, v_sup, F_prev, v_prev, d, gravity_switching, sigma_prev, per_dof, mass, tanks,
                    tank_max, offset, dt, x_cd, R_cd, x_cd0, R_cd0, Xd, Rd, vbar, P, v_cd, x_new, R_new,
                    off_new):  # pragma: no cover - compiled
    """:func:`_group_motion_step`, then, if the setpoints ride, :func:`_ride_setpoints` and
    the setpoint offset from the first tick's (x_cd0, R_cd0) into ``off_new`` (one call
    per tick of :meth:`MCBPC._passivity_control`). Returns (sigma_g, riding)."""
    sigma, riding = _group_motion_step(AdT, W, support, v_sup, F_prev, v_prev, d, gravity_switching, sigma_prev,
                                       per_dof, mass, tanks, tank_max, offset, dt, vbar, P, v_cd)
    if riding:
        _ride_setpoints(v_cd, dt, x_cd, R_cd, support, Xd, Rd, x_new, R_new)
        for i in range(3):
            off_new[i] = x_new[i] - x_cd0[i]
        _rotation_error(R_new, R_cd0, off_new[3:6])
    return sigma, riding


class MCBPC(MCB):
    """MCB-PC (thesis 6.4). Args as :class:`MCB`, plus

    Args:
        tank_init: initial energy of the 6 group-motion tanks (x, y, z, rx, ry, rz), J.
        tank_max: capacity of the tanks, J (E7 uses 3 / 0.2 / 5 J for x / y / z).
        passivity_law: how the group motion is passivated. ``"per_dof"`` (default): the
            per-DoF law of the energy tanks (6.92), (6.93) — each DoF of the setpoints
            rides, moves back, absorbs or refills on its own power P_GM,k; with empty
            tanks of zero capacity (the default tanks) a DoF rides whenever its own
            P_GM,k > 0. ``"scalar"``: (6.91) read literally, the strategy of 6.4.3 — one
            decision on the total P_GM = sum_k P_GM,k, all six DoFs ride together (no
            tanks). Measured (seed 0): the scalar law falls in E5 (the rocker's flip, the
            setpoint rides 24 cm forward and pitches 12 deg with the board's rotation, while
            the thesis reports only the 2.8 cm vertical motion that the per-DoF law gives:
            3.06 cm, -24 J) and on E6's mats (3.0 s; 6.0 s with the base estimated from the
            right foot only); the per-DoF law stands E5 and E6 for 27-29 s (see
            :func:`~wbc_bench.experiments.thesis.run_e6`). The total is dominated by the weight's
            P_GM,z = -vbar_z m g, so a sinking support makes every DoF ride, including the
            rotation of the weighted mean twist (6.75) that a tilting or rolling foot gives.
    """

    carries_setpoints = True  # the CoM and interaction setpoints ride together (6.91)

    def __init__(self, env: Any, *args: Any, tank_init: Sequence[float] = (0.0,) * 6,
                 tank_max: Sequence[float] = (0.0,) * 6, gravity_switching: bool = False,
                 relative_compliance: bool = False, rel_K: tuple[float, float] = (200.0, 10.0),
                 rel_D: tuple[float, float] = (20.0, 0.5), rm_tank_init: Sequence[float] | None = None,
                 rm_tank_max: Sequence[float] | None = None, passivity_law: str = "per_dof", **kwargs: Any) -> None:
        self._tank_init, self._tank_max = _tank_levels(tank_init, tank_max, "tank_init and tank_max", "tank")
        if passivity_law not in ("scalar", "per_dof"):
            raise ValueError(f"passivity_law={passivity_law!r}: use 'per_dof' (6.93) or 'scalar' (6.91)")
        if passivity_law == "scalar" and (np.any(self._tank_init > 0) or np.any(self._tank_max > 0)):
            raise ValueError("passivity_law='scalar' (6.91) has no energy tanks: leave tank_init and tank_max "
                             "at 0 (the tanks of 6.4.4 are per DoF: passivity_law='per_dof')")
        #: the law in use: "scalar" (6.91) or "per_dof" (6.93)
        self.passivity_law = passivity_law
        self._per_dof = passivity_law == "per_dof"
        if len(rel_K) != 2 or len(rel_D) != 2 or min(rel_K) <= 0 or min(rel_D) <= 0:
            raise ValueError(f"rel_K={rel_K}, rel_D={rel_D}: need two positive numbers each (6.67: "
                             "V_RM^K positive definite, D_RM positive definite)")
        if (rm_tank_init is None) != (rm_tank_max is None):
            raise ValueError("give both rm_tank_init and rm_tank_max (or neither)")
        self._rm_tank_init = self._rm_tank_max = None
        if rm_tank_max is not None:
            self._rm_tank_init, self._rm_tank_max = _tank_levels(rm_tank_init, rm_tank_max,
                                                                 "rm_tank_init and rm_tank_max", "relative-motion tank")
            if not relative_compliance:
                raise ValueError("rm_tank_* need relative_compliance=True (the tanks drive its variable damper)")
        self.gravity_switching = gravity_switching
        self.relative_compliance = bool(relative_compliance)
        # one Cartesian compliance (ch. 4) per virtual link, parameters in the desired frame
        # "D" (so that V_RM^K depends on the relative pose only, and its wrench pair is internal)
        self.rel_cpl = CartesianCompliance(rel_K[0], rel_K[1], rel_D[0], rel_D[1], frame="D")
        assert self.rel_cpl.diagonal_fast is not None  # isotropic: see _relative_compliance
        super().__init__(env, *args, **kwargs)
        # damping of the CoM compliance per DoF (world frame "W", diagonal): the wrench a
        # moving CoM setpoint adds, d_k v_cd,k (4.10; rotation: to first order)
        self._d_setpoint = np.diag(self.com_cpl.D_prime).copy()
        self._F_RM = np.zeros(6 * len(self.ee))  # E tau_RM in contact space (6.66), all blocks
        self._support_cols: dict[tuple[int, ...], np.ndarray] = {}  # support set -> its columns
        self._F_int = np.zeros(6 * len(self.ee))
        self._rm_tau = np.zeros(6)

    def reset(self) -> None:
        super().reset()
        self.tanks = self._tank_init.copy()
        self._x_cd0: np.ndarray | None = None
        self._R_cd0: np.ndarray | None = None
        self._F_prev: np.ndarray | None = None
        self.sigma_g = 1.0
        self.setpoint_offset = np.zeros(6)  # d: setpoint minus initial setpoint (m, rad)
        self.P_GM = np.zeros(6)
        # relative compliance (6.66), (6.67), (6.83)
        self._rm_sup: tuple[int, ...] = ()  # the supports its virtual linkage connects
        self._rm_rest: list[tuple[np.ndarray, np.ndarray]] = []  # rest pose of link j in frame of support 0
        self.P_RM = 0.0  # (6.76), > 0: the active element injects into the relative motion
        self.P_RM_var = 0.0  # v_RM^T D_RM^var v_RM, drained by the variable damper (>= 0)
        self.d_RM_var = 0.0  # trace of D_RM^var (>= 0): the variable damping
        self.P_RM_cpl = 0.0  # v_RM^T tau_RM^cpl, power of the relative compliance on the robot
        self.V_RM = 0.0  # V_RM^K (6.67)
        self.E_RM_act = 0.0  # int P_RM dt
        self.E_RM_var = 0.0  # int P_RM_var dt (dissipated by the variable damper)
        self.E_RM_cpl = 0.0  # int P_RM_cpl dt (work of the relative compliance on the robot)
        self.rm_active = False
        #: energy tanks of the relative motion (6.94), per DoF; None without tanks
        self.rm_tanks = None if self._rm_tank_init is None else self._rm_tank_init.copy()
        self.P_RM_dof = np.zeros(6)  # per-DoF relative-motion power (summed over the links)
        self._rm_damped = np.zeros(6, dtype=bool)  # DoFs whose variable damper is on
        if hasattr(self, "_F_RM"):
            self._F_RM[:] = 0.0

    # --------------------------------------------------------------- the tick
    def _control(self, st: RobotState):
        if self._x_cd0 is None:
            self._x_cd0, self._R_cd0 = self.x_cd.copy(), self.R_cd.copy()
        self._passivity_control(st)
        if self.relative_compliance:
            self._relative_compliance(st, self._support_split(st))
        tau, F = super()._control(st)
        if self.relative_compliance and self._rm_sup:
            tau += st.Jp_stack.T @ self._F_RM  # (6.66): + (J'_sup)^T E tau_RM^cpl
        self._F_prev = F.copy()
        self.diagnostics.update(self.diagnostics_extra())
        return tau, F

    def _support_split(self, st: RobotState):
        """The supports' columns, contact map and the Q-weighted pieces of (6.74)-(6.76);
        None before the first QP solution (unit delay) or without a support."""
        sup = [i for i in range(len(self.ee)) if self.support[i]]
        if not sup:
            return None
        cols = self._support_cols.get(tuple(sup))
        if cols is None:  # the contact-space columns of a support set, once per set
            cols = self._support_cols[tuple(sup)] = np.concatenate([np.arange(6 * i, 6 * i + 6) for i in sup])
            cols.flags.writeable = False
        AdT_s = st.AdT_stack[:, cols]  # (6, 6 psi_sup)
        if self._F_prev is None:  # first tick: no weights and wrenches yet
            return sup, cols, AdT_s, None, None, st.frame_vel_stack[cols]
        Qinv = 1.0 / self.ees.stack.W[cols]
        A = (AdT_s * Qinv) @ AdT_s.T  # Ad^T Q^-1 Ad
        return sup, cols, AdT_s, Qinv, A, st.frame_vel_stack[cols]

    def _passivity_control(self, st: RobotState) -> None:
        """Move the setpoints by (6.91)/(6.93) with the previous tick's wrenches.

        Discretisation (the unit delay of 6.4.2): the switching test needs P_GM,k of
        this tick, which depends on the decision itself — a setpoint that rides with
        velocity v_k adds the CoM compliance's damping d_k v_k to F_sup^res,k (4.10).
        Tested on the previous tick's wrench as it stands, the decision flips every tick
        (riding makes the next P_GM,k negative, standing makes it positive again: the
        commanded support force jumped by 50-66 N per tick on the E6 mats). So the test
        uses the previous resultant with the previous setpoint velocity's damping removed,
        F0 = F_res - d v_prev (P0_k = -vbar_k F0_k: the power injected if the setpoints
        stood still), and an empty tank with P0_k > 0 rides with the fraction
        s_k = min(1, P0_k / (d_k vbar_k^2)) of vbar_k, for which P_GM,k = P0_k -
        s_k d_k vbar_k^2 = 0: the equivalent control of the sliding mode that the
        continuous-time law (6.93) has on the surface P_GM,k = 0 (s_k = 1 when even full
        riding leaves P_GM,k > 0, where (6.90) holds with equality). Passivity (6.90) holds
        exactly for the one-tick-predicted wrench; with the unit delay it holds up to what
        the wrench changes within a tick (measured on 20 000 ticks of independent random
        inputs with empty tanks: the budget is exceeded by at most 0.0015 J per DoF, 0.05 J
        scalar; with smooth inputs never). The damping of the interaction setpoints that move along (30 Ns/m
        against the CoM's ~550 Ns/m) is not part of d."""
        dt = self.env.dt
        v_prev = self.v_cd
        self.v_cd = np.zeros(6)
        if self._F_prev is None or not self.support.any():  # first tick (unit delay), or no support
            return
        # (6.75), W = Q_sup: vbar = (Ad^T Q^-1 Ad)^-1 Ad^T Q^-1 v_sup; F_res = Ad^T F_sup;
        # the power per DoF and the tanks (6.76), (6.81), (6.82), (6.91)-(6.93) in one call
        vbar, P, v_cd = np.empty(6), np.empty(6), np.empty(6)
        x_new, R_new, off = np.empty(3), np.empty((3, 3)), np.empty(6)
        # integrating the CoM setpoint when it rides; interaction setpoints move with it as
        # one rigid body (in place in the stacked targets that ee_target's entries view)
        stack = self.ees.stack
        sigma, riding = _passivity_tick(st.AdT_stack, stack.W, self.ees.support, st.frame_vel_stack, self._F_prev,
                                        v_prev, self._d_setpoint, self.gravity_switching, self.sigma_g,
                                        self._per_dof, st.mass, self.tanks, self._tank_max, self.setpoint_offset,
                                        dt, self.x_cd, self.R_cd, self._x_cd0, self._R_cd0, stack.Xd, stack.Rd,
                                        vbar, P, v_cd, x_new, R_new, off)
        if self.gravity_switching:
            self.sigma_g = sigma
        self.P_GM = P
        if not riding:
            return
        self.v_cd = v_cd
        self.x_cd, self.R_cd = x_new, R_new
        self.setpoint_offset = off

    def _relative_compliance(self, st: RobotState, split) -> None:
        """The relative compliance with variable damping, (6.66), (6.67), (6.83); writes
        E tau_RM^cpl (contact space) into ``self._F_RM``.

        Virtual linkage (3.45, Williams and Khatib 1993): the first support r is the root;
        link j (every other support) carries the generalized force tau_j in R^6, a wrench
        on support j, and E maps it to the contacts as (block j: tau_j, block r:
        -X_rj tau_j) with X_rj the transport of a wrench from x_j to x_r (the moment
        grows by (x_j - x_r) x f). Then Ad_sup^T E = 0: tau_RM never changes the overall
        support wrench (Section 3.5, the virtual linkage 3.45), so it stays out of the residuum delta_c (6.10) and out of the
        cQP, as in the thesis (it can therefore violate the contact model, 6.4.2). The
        link velocity is v_RM = E^T J'_sup qdot = E^T v_sup (the Ad_sup v_c part vanishes),
        i.e. the twist of support j relative to a frame rigidly attached to the root, at
        x_j. (The thesis writes E^T for the map to the contacts and E for the velocities
        with E in R^{6 psi_sup x 6(psi_sup - 1)}; only this transposition is dimensionally
        consistent.)

        (6.67): tau_RM^cpl = -(grad V_RM^K)^T - (D_RM + D_RM^var) v_RM, where V_RM^K and
        D_RM are those of a Cartesian compliance (ch. 4, reference frame "D") of support j
        towards its rest pose relative to the root (the relative pose when the support
        set formed), the desired frame moving rigidly with the root (v_d of 4.34).

        (6.83) with the unit delay (previous tick's F_sup^opt): if the relative-motion
        power P_RM = -v_sup^T F_sup^int > 0, the variable damper is switched on with
        E D_RM^var v_RM = -F_sup^int, i.e. D_RM^var v_RM = -(F_sup^int)_j per link (the
        link blocks of the internal stress; the root block follows since Ad^T F^int = 0).
        It drains v_RM^T D_RM^var v_RM = P_RM, exactly the injected power: -v_RM^T
        D_RM^var v_RM + P_RM = 0 in (6.78). A positive semi-definite D_RM^var with this
        product is the rank-one w w^T / (v_RM^T w) (w = D_RM^var v_RM, v_RM^T w = P_RM > 0);
        its trace is reported as the variable damping ``d_RM_var``. Else D_RM^var = 0. The
        internal stress uses the projector of (6.74)/(6.76), (I - (Ad^T)^{Q+} Ad^T); the
        thesis prints (I - Ad (Ad)^{Q+}) in (6.83), its transpose, which does not lie in
        the null space of Ad^T for Q_sup != c I and would not cancel P_RM.
        """
        F_RM = self._F_RM
        F_RM[:] = 0.0
        self.P_RM = self.P_RM_var = self.d_RM_var = self.P_RM_cpl = self.V_RM = 0.0
        self.rm_active = False
        if split is None or len(split[0]) < 2:
            self._rm_sup = ()
            return
        sup, cols, AdT_s, Qinv, A, v_sup = split
        key = tuple(sup)
        pos, rot, vel = st.frame_pos_stack, st.frame_rot_stack, st.frame_vel_stack
        r = sup[0]
        x_r, R_r, v_r = pos[r], rot[r], vel[6 * r : 6 * r + 6]
        if key != self._rm_sup:  # a new support set: the linkage rests at the current poses
            self._rm_sup = key
            self._rm_rest = [(R_r.T @ (pos[j] - x_r), R_r.T @ rot[j]) for j in sup[1:]]
        # (6.83): internal stress of the previous tick's F_sup^opt and its power (6.76)
        w_on = False
        tanks = self.rm_tanks
        if self._F_prev is not None:
            F_sup = self._F_prev[cols]
            F_int = F_sup - (Qinv[:, None] * AdT_s.T) @ np.linalg.solve(A, AdT_s @ F_sup)
            self.P_RM = P_RM = -float(v_sup @ F_int)
            Fi = self._F_int
            Fi[cols] = F_int
            w_on = P_RM > 0.0 if tanks is None else True
        tau_j = self._rm_tau
        links = []  # (j, v_RM,j)
        for j in sup[1:]:
            # v_RM,j = E_j^T v_sup = v_j - X_rj^T v_r (the root's motion rigidly carried to x_j, 3.7)
            links.append((j, vel[6 * j : 6 * j + 6] - shift_twist(v_r, x_r, pos[j])))
        damp = None  # the DoFs whose variable damper is on (tanks) or all (6.83)
        if tanks is not None and w_on:
            # (6.94), (6.95): per DoF k, P_k = -sum_j (v_RM,j)_k (F_int,j)_k (the link blocks
            # of F_int are the links' generalized forces: v_sup^T F_int = v_RM^T tau)
            P = np.zeros(6)
            for j, v_rm in links:
                P -= v_rm * self._F_int[6 * j : 6 * j + 6]
            self.P_RM_dof = P
            dt_ = self.env.dt
            damp = self._rm_damped
            damp[:] = False
            Tl, Tm, Pl = tanks.tolist(), self._rm_tank_max.tolist(), P.tolist()
            for k in range(6):
                Pk, Tk = Pl[k], Tl[k]
                if Tk > 0.0 and (Pk <= 0.0 or Tk >= Pk * dt_):  # the tank absorbs / refills
                    Tl[k] = min(Tk - Pk * dt_, Tm[k])
                elif Pk > 0.0:  # empty and injecting: the damper drains exactly P_k
                    Tl[k] = 0.0
                    damp[k] = True
                else:  # empty and draining: refill (saturates at T_max)
                    Tl[k] = min(Tk - Pk * dt_, Tm[k])
            tanks[:] = Tl
            w_on = bool(damp.any())
        P_cpl = 0.0
        for n, (j, v_rm) in enumerate(links):
            p_rel, R_rel = self._rm_rest[n]
            x_d = x_r + R_r @ p_rel
            R_d = R_r @ R_rel
            x_j = pos[j]
            # (4.10) towards the rest pose moving rigidly with the root: -(grad V)^T -
            # D (v_j - Omega_AD v_d), v_d = (v_r + w_r x (x_d - x_r), w_r) (4.34); here
            # v_j - Omega_AD v_d = v_RM,j, and with isotropic gains the fixed-setpoint
            # short path of the compliance, fed v_RM,j, gives the same wrench
            _, V_j = self.rel_cpl.wrench(x_j, rot[j], v_rm, x_d, R_d, out=tau_j)
            self.V_RM += V_j
            if w_on:
                w = self._F_int[6 * j : 6 * j + 6]  # -(D_RM^var v_RM) of link j (6.83)
                if damp is not None:
                    w = np.where(damp, w, 0.0)  # (6.95): only the DoFs whose tank is empty
                self.P_RM_var -= float(v_rm @ w)
                self.d_RM_var += float(w @ w)
                tau_j += w  # tau_RM^cpl,j = ... - D_RM^var v_RM
            P_cpl += float(v_rm @ tau_j)
            # E tau: +tau_j on support j, the transported opposite on the root
            F_RM[6 * j : 6 * j + 6] = tau_j
            F_RM[6 * r : 6 * r + 6] -= shift_wrench(tau_j, x_j, x_r)  # (3.8): moment + (x_j - x_r) x f
        if w_on:
            self.rm_active = True
            # tr(w w^T / (v_RM^T w)), v_RM^T w = the drained power > 0
            self.d_RM_var = self.d_RM_var / self.P_RM_var if self.P_RM_var > 0.0 else 0.0
        self.P_RM_cpl = P_cpl
        dt = self.env.dt
        self.E_RM_act += self.P_RM * dt
        self.E_RM_var += self.P_RM_var * dt
        self.E_RM_cpl += P_cpl * dt

    def diagnostics_extra(self) -> dict[str, Any]:
        d = {"tanks": self.tanks.copy(), "P_GM": self.P_GM.copy(), "setpoint_offset": self.setpoint_offset.copy(),
             "sigma_g": self.sigma_g}
        if self.relative_compliance:
            d.update(P_RM=self.P_RM, P_RM_var=self.P_RM_var, d_RM_var=self.d_RM_var, P_RM_cpl=self.P_RM_cpl,
                     V_RM=self.V_RM, E_RM_act=self.E_RM_act, E_RM_var=self.E_RM_var, E_RM_cpl=self.E_RM_cpl,
                     rm_active=self.rm_active, F_RM=self._F_RM.reshape(-1, 6).copy())
            if self.rm_tanks is not None:
                d.update(rm_tanks=self.rm_tanks.copy(), P_RM_dof=self.P_RM_dof.copy())
        return d
