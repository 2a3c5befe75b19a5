"""MCB-ACT: MCB with the automatic CoM task for high-force interaction (thesis 6.5.1).

The horizontal CoM position is no longer held by the CoM compliance but driven by the
gradient of a potential on the polyhedron P(A, b) of feasible overall support wrenches
(Sec. 3.6, :mod:`wbc_bench.wbc.feasibility`), so that the robot leans against the
interaction wrenches instead of pushing its CoP to the edge of the feet:

* (6.96) distance of the overall support wrench to face k (rows of unit norm):
  ``d_k = b_k - a_k^T F_sup,W``;
* (6.98) the overall support wrench the contacts must produce, at the world origin, as
  a function of the horizontal CoM position (the CoM compliance is neglected, as in the
  thesis): ``F_sup,W = (0, 0, m g, m g y_c, -m g x_c, 0) - sum_int Ad(I, -x_i)^T F_i``
  with F_i the interaction wrench the environment exerts on the robot (our QP variable;
  its reference is -F_int^cpl, 6.12);
* (6.99) ``V_P = sum_k 1 / d_k``; (6.100) ``F_c^P = -k_P dV_P / d(x_c, y_c)``;
* (6.101) the CoM wrench: the horizontal force from F_c^P, the other four coordinates
  from the CoM compliance, damping on all six.

Sign note: d(F_sup,W)/d x_c = m g (0, 0, 0, 0, -1, 0) and d/d y_c = m g (0, 0, 0, 1, 0,
0) follow from (6.98); the matrix printed in (6.100) has the opposite sign. With it the
gradient law would drive the support wrench *towards* the faces; this module uses the
derivative of (6.98), which makes V_P decrease along the CoM motion that F_c^P causes.

The polyhedron is built (pycddlib/Qhull) for the support contacts' poses when the support
set changes and cached per configuration; "all contact frames are stationary" (6.5.1).
Following 3.6 ("an offline computation ... as soon as the contact configuration is
known"), only the first tick builds one inside the control tick: later ones are built in
a helper process as soon as they are known — a planned support's when its transition
starts (used when its rows come on, 0.5 s later), the possible releases' when a
configuration is adopted — and an unplanned configuration's is used ``polyhedron_delay``
(0.5 s) after it appeared.
Below ``d_min`` (and outside P, d_k <= 0, e.g. after a sudden large interaction
wrench) 1/d_k is continued linearly (C1), so the gradient stays finite and points back
inside. ``d_min`` is relative to each polyhedron (default: half the nearest face's
distance at its optimum without interaction, ``d_min_ratio``): the face distances of
one foot (26-34 N) are half those of two (51 N and more), and a fixed 50 N made V_P
linear on one foot — no restoring stiffness at all. |F_c^P| is bounded by ``F_P_max``; the commanded interaction wrenches that enter
V_P are low-pass filtered (``filter_tau``). The gain k_P defaults to the value that gives the potential the CoM
compliance's horizontal stiffness at the optimum without interaction (``k_P = auto``).

Contact transitions (6.5.2): releasing a support first moves the CoM — from where it is
(the optimum of the current polyhedron, 6.102, when it has settled there; starting at the
CoM avoids a jump of F_sw) — via a point inside both polyhedra (the minimiser of
V_before + V_after, which lies in their intersection) to the optimum without the
contact (6.103), tracked by V_sw (6.104)-(6.106) with k_sw = the CoM stiffness. The
points are computed once, when the transition starts (not recomputed when the
interaction wrenches change, as the text after 6.103 asks). The fader (6.7.3) starts when
the interpolated target x_ipol has arrived (``shift_seconds`` after the start); the CoM
itself lags it. The printed (6.106) has a spurious minus sign; the code applies +F_sw. A support that is added enlarges P: the
potential switches to the new polyhedron when its rows become active.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from wbc_bench.controllers.mcb import MCB
from wbc_bench.wbc.estimation import LowPass
from wbc_bench.wbc.feasibility import FeasibleWrenchPolyhedron, background, contact_vrep, feasible_wrench_polyhedron
from wbc_bench.jit import kernel
from wbc_bench.wbc.model import RobotState
from wbc_bench.wbc.spatial import shift_wrench_kernel

__all__ = ["MCBACT", "support_wrench_at_origin", "face_slice", "optimal_com", "d_min_of"]

G = 9.81


@kernel
def _support_wrench_at_origin(mass, com_xy, F_int, x_int, F):  # pragma: no cover - compiled
    mg = mass * 9.81
    F[0], F[1], F[2] = 0.0, 0.0, mg
    F[3], F[4], F[5] = mg * com_xy[1], -mg * com_xy[0], 0.0
    origin, Fo = np.zeros(3), np.empty(6)
    for k in range(F_int.shape[0]):  # minus each interaction wrench moved to the origin (3.8)
        shift_wrench_kernel(F_int[k], x_int[k], origin, Fo)
        for j in range(6):
            F[j] -= Fo[j]


def support_wrench_at_origin(mass: float, com_xy: np.ndarray, F_int: np.ndarray, x_int: np.ndarray) -> np.ndarray:
    """(6.98): the overall support wrench at the world origin that balances gravity at the
    CoM (horizontal position ``com_xy``) and the interaction wrenches ``F_int`` (k, 6),
    exerted by the environment on the robot at the frames ``x_int`` (k, 3)."""
    F = np.empty(6)
    _support_wrench_at_origin(float(mass), np.asarray(com_xy, float), np.asarray(F_int, float).reshape(-1, 6),
                              np.asarray(x_int, float).reshape(-1, 3), F)
    return F


@kernel
def _face_potential(A, b, F, mg, d_min, dV, d2V):  # pragma: no cover - compiled
    """V_P = sum_k 1/d_k on the face distances d = b - A F (6.96), (6.99), continued
    linearly below d_min; its gradient dV (2,) and Hessian d2V (2, 2) w.r.t. the CoM's
    (x, y), with dF/dx_c = mg (0,0,0,0,-1,0), dF/dy_c = mg (0,0,0,1,0,0) (6.98)."""
    V = 0.0
    dV[0] = dV[1] = 0.0
    d2V[0, 0] = d2V[0, 1] = d2V[1, 0] = d2V[1, 1] = 0.0
    for k in range(A.shape[0]):
        d = b[k]
        for j in range(6):
            d -= A[k, j] * F[j]
        g0, g1 = -mg * A[k, 4], mg * A[k, 3]  # a_k^T dF/d(x, y)
        if d >= d_min:
            V += 1.0 / d
            slope = 1.0 / (d * d)  # -dV_k/dd_k
            curv = 2.0 / (d * d * d)
        else:
            V += 2.0 / d_min - d / (d_min * d_min)
            slope = 1.0 / (d_min * d_min)
            curv = 0.0
        dV[0] += slope * g0
        dV[1] += slope * g1
        d2V[0, 0] += curv * g0 * g0
        d2V[0, 1] += curv * g0 * g1
        d2V[1, 1] += curv * g1 * g1
    d2V[1, 0] = d2V[0, 1]
    return V


@kernel
def _automatic_com_wrench(mass, x_c, v_c, F_c, support, F_int, frame_pos, A, b, d_min, k_P, F_P_max, D,
                          switching, K_sw, x_ipol, out, F_P):  # pragma: no cover - compiled
    """The CoM wrench of MCB-ACT (6.101) in one call: the support wrench (6.98) with the
    interaction wrenches ``F_int`` of the end-effectors that do not support (at their
    ``frame_pos``), the gradient of V_P (6.99) as the horizontal force F_P = -k_P dV
    (6.100) — or, while ``switching``, F_sw = -K_sw (x_c - x_ipol) (6.105) — bounded by
    ``F_P_max``; ``out`` = F_c with (F_P - D v_c) in x, y. Returns V_P."""
    F = np.empty(6)
    inter = ~support
    _support_wrench_at_origin(mass, x_c[0:2], F_int[inter], frame_pos[inter], F)
    dV, d2V = np.empty(2), np.empty((2, 2))
    V = _face_potential(A, b, F, mass * G, d_min, dV, d2V)
    if switching:
        F_P[0] = -K_sw[0] * (x_c[0] - x_ipol[0])
        F_P[1] = -K_sw[1] * (x_c[1] - x_ipol[1])
    else:
        F_P[0] = -k_P * dV[0]
        F_P[1] = -k_P * dV[1]
    n = math.hypot(F_P[0], F_P[1])
    if n > F_P_max:  # bounded near the faces (1/d_k^2 grows without bound)
        F_P[0] *= F_P_max / n
        F_P[1] *= F_P_max / n
    for j in range(6):
        out[j] = F_c[j]
    for i in range(2):
        out[i] = F_P[i] - (D[i, 0] * v_c[0] + D[i, 1] * v_c[1])
    return V


def face_slice(mass: float, F_int: np.ndarray, x_int: np.ndarray,
               P: FeasibleWrenchPolyhedron) -> tuple[np.ndarray, np.ndarray]:
    """The face distances (6.96) of ``P`` as an affine function of the horizontal CoM:
    ``d = c - G @ (x_c, y_c)`` (from 6.98; G's rows are a_k^T dF/d(x_c, y_c))."""
    F0 = support_wrench_at_origin(mass, np.zeros(2), F_int, x_int)
    mg = mass * G
    return P.b - P.A @ F0, mg * np.stack([-P.A[:, 4], P.A[:, 3]], axis=1)


def optimal_com(polys: Sequence[FeasibleWrenchPolyhedron], mass: float, F_int: np.ndarray, x_int: np.ndarray,
                xy0: np.ndarray | None = None, iters: int = 50) -> tuple[np.ndarray, str | None]:
    """(6.102)/(6.103): argmin of V_P = sum_k 1/d_k (6.99) over the horizontal CoM
    position, and a warning (None if none). With several ``polys`` the sum of their
    potentials is minimised: a point inside their intersection (the via-point of 6.5.2).

    The optimum is that of the exact barrier (no continuation below ``d_min``, which
    only keeps the control law 6.100 finite): V_P is convex on the slice of P that
    the CoM position spans, so damped Newton with a backtracking line search that
    stays strictly inside converges. It starts from the slice's deepest point (an LP:
    max t s.t. d_k >= t), so ``xy0`` is only used when the slice is empty (then the
    least-violating point is returned, with the warning).
    """
    from scipy.optimize import linprog

    parts = [face_slice(mass, F_int, x_int, P) for P in polys]
    c = np.concatenate([p[0] for p in parts])
    Gm = np.concatenate([p[1] for p in parts])
    # deepest point of the slice: max t  s.t.  G xy + t <= c, within 2 m of the contacts'
    # centroid (keeps the LP bounded wherever the robot stands)
    o = np.mean([x[0:2] for P in polys for _, _, x in P.contacts], axis=0)
    lp = linprog(np.r_[0.0, 0.0, -1.0], A_ub=np.c_[Gm, np.ones(len(c))], b_ub=c,
                 bounds=[(o[0] - 2.0, o[0] + 2.0), (o[1] - 2.0, o[1] + 2.0), (None, None)], method="highs")
    if lp.status != 0 or lp.x[2] <= 0.0:
        warning = "the CoM slice of the polyhedron is empty"
        return (lp.x[0:2].copy() if lp.status == 0 else (np.zeros(2) if xy0 is None else np.asarray(xy0, float))), warning
    xy = lp.x[0:2].copy()

    def pot(xy: np.ndarray) -> tuple[float, np.ndarray, np.ndarray] | None:
        d = c - Gm @ xy
        if np.any(d <= 0.0):
            return None
        w = 1.0 / (d * d)
        return float(np.sum(1.0 / d)), w @ Gm, (Gm * (2.0 * w / d)[:, None]).T @ Gm

    V, dV, H = pot(xy)
    for _ in range(iters):
        step = -np.linalg.solve(H + 1e-12 * np.trace(H) * np.eye(2), dV)
        t, new = 1.0, None
        while t > 1e-10:  # Armijo backtracking, strictly inside P
            new = pot(xy + t * step)
            if new is not None and new[0] <= V + 1e-4 * t * (dV @ step):
                break
            t *= 0.5
            new = None
        if new is None:
            break
        xy = xy + t * step
        V, dV, H = new
        if np.linalg.norm(t * step) < 1e-7:
            break
    return xy, None


def d_min_of(mass: float, poly: FeasibleWrenchPolyhedron, ratio: float, fixed: float | None = None) -> float:
    """MCB-ACT's ``d_min`` for ``poly``: ``fixed``, or ``ratio`` x the nearest face's
    distance (6.96) at the optimum without interaction (6.102)."""
    if fixed is not None:
        return float(fixed)
    empty = (np.zeros((0, 6)), np.zeros((0, 3)))
    c, Gm = face_slice(mass, *empty, poly)
    d = c - Gm @ optimal_com((poly,), mass, *empty)[0]
    if not d.min() > 0.0:  # no interior CoM (cannot happen for a support that holds the robot)
        raise ValueError("the CoM slice of the support polyhedron is empty: the contacts cannot hold the robot")
    return ratio * float(d.min())


@dataclass
class _Build:
    """A configuration's (polyhedron, d_min), computed beside the loop: the contacts it is
    built from (their poses when the configuration became known), the mass for d_min, the
    first tick it may be used, the helper's job once submitted (None: not yet), and
    whether a tick will use it (a planned or an unplanned configuration, a release whose
    transition has started; not the other releases built ahead): only those are received
    ahead of their tick."""

    contacts: list
    mass: float
    first_tick: int
    job: background.Job | None = None
    used: bool = False


def warm_up_job(models: list) -> None:
    """Ahead of the first configuration: what a first build imports, loads and caches (the
    contact models' V-representations, scipy's LP, the compiled kernels)."""
    import scipy.optimize  # noqa: F401

    for m in models:
        contact_vrep(m)
    support_wrench_at_origin(1.0, np.zeros(2), np.zeros((0, 6)), np.zeros((0, 3)))  # the compiled kernels


def configuration_job(contacts: list, mass: float, ratio: float,
                      fixed: float | None) -> tuple[FeasibleWrenchPolyhedron, float]:
    """What MCB-ACT needs of a support configuration, computed beside the control loop
    (:mod:`wbc_bench.wbc.feasibility.background`): its polyhedron (cached) and ``d_min``."""
    poly = feasible_wrench_polyhedron(contacts)
    return poly, d_min_of(mass, poly, ratio, fixed)


def shift_points_job(before: FeasibleWrenchPolyhedron | list, after: FeasibleWrenchPolyhedron | list, mass: float,
                     F_int: np.ndarray, x_int: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray, str | None]:
    """The via and end points of a release's CoM shift (6.103), 6.5.2: the optimum of
    V_before + V_after (inside both) and that of V_after, and a warning (or None).
    ``before``, ``after``: the polyhedra, or their contacts (the cached polyhedra: the
    helper process built them)."""
    before, after = (P if isinstance(P, FeasibleWrenchPolyhedron) else feasible_wrench_polyhedron(P)
                     for P in (before, after))
    x_via, w1 = optimal_com((before, after), mass, F_int, x_int, x0)
    x_end, w2 = optimal_com((after,), mass, F_int, x_int, x_via)
    return x_via, x_end, w1 or w2


class MCBACT(MCB):
    """MCB-ACT (thesis 6.5.1). Args as :class:`MCB`, plus

    Args:
        k_P: gain of the gradient law (6.100) [N^2 m: V_P is in 1/N, its gradient in
            1/(N m)]; ``None``
            (default) = automatic: the potential's horizontal stiffness at the optimum
            without interaction equals the CoM compliance's (``gains.com_K``).
        d_min: distance (N) below which 1/d_k is continued linearly: keeps (6.100)
            finite near and outside the faces. ``None`` (default): relative to each
            polyhedron, ``d_min_ratio`` x the nearest face's distance at the
            polyhedron's optimum without interaction (6.102); so V_P is the exact
            barrier (6.99) wherever no face is nearer than that, on two feet (25.7 N)
            as on one (12.8 N).
        d_min_ratio: the fraction of ``d_min=None`` (in (0, 1)).
        F_P_max: bound on |F_c^P| (N); default: the CoM compliance's horizontal force at
            10 cm displacement (200 N with the default gains). Near a face the gradient
            of 1/d_k grows without bound; a spike of the commanded interaction wrench
            (contact transients) would otherwise throw the CoM.
        shift_seconds: duration of the CoM shift before a support is released (6.5.2).
        polyhedron_delay: the polyhedra are built beside the control loop (the helper
            process of :mod:`wbc_bench.wbc.feasibility.background`): a planned support's
            (``start_transition(.., "support")``) from the contact poses when the
            transition starts, used when its rows come on (after the fader's first
            phase, 6.7.3); the releases' (each support but one) from the contact poses
            when a configuration is adopted (submitted one per tick from then: a
            submission wakes the helper, 0.1-0.3 ms here; a result a tick will use is
            unpickled at the first tick without other traffic after it arrived); a
            configuration that appears unplanned is used ``polyhedron_delay``
            seconds after it appeared, the previous polyhedron until then. A release's
            CoM shift points (6.103) are computed beside the loop too, the shift
            starting ``shift_delay`` s after the transition was started. Work not
            done in time is waited for (``diagnostics["polyhedron_waits"]``,
            ``["polyhedron_wait_s"]``), so a run is the same on any machine. ``None``:
            all of it inside the tick that needs it (a build takes 20-500 ms;
            ``["polyhedron_tick_builds"]`` counts those after the first tick) and the
            shift at once. The first tick always builds its polyhedron itself.
        shift_delay: see ``polyhedron_delay``.
        carry_interaction: move the interaction setpoints horizontally with the CoM (a
            carried load: the hands go where the body leans, E8). Default False: the
            setpoints stay where the task puts them (a push, E9).
        filter_tau: time constant (s) of a first-order low-pass on the commanded
            interaction wrenches that enter V_P (0: none). Their damping part reacts to
            the hands' velocity, which the CoM motion itself causes: unfiltered, stiff
            hands (2500 N/m) holding a box made that loop oscillate and fall.
    """

    def __init__(self, env: Any, *args: Any, k_P: float | None = None, d_min: float | None = None,
                 d_min_ratio: float = 0.5, F_P_max: float | None = None, filter_tau: float = 0.05,
                 carry_interaction: bool = False, shift_seconds: float = 1.5,
                 polyhedron_delay: float | None = 0.5, shift_delay: float = 0.05, **kwargs: Any) -> None:
        if d_min is not None and not d_min > 0.0:
            raise ValueError(f"d_min must be > 0 N or None (relative to the polyhedron), got {d_min!r}")
        if not 0.0 < d_min_ratio < 1.0:
            raise ValueError(f"d_min_ratio must be in (0, 1), got {d_min_ratio!r}")
        if polyhedron_delay is not None and not polyhedron_delay >= 0.0:
            raise ValueError(f"polyhedron_delay must be >= 0 s or None (in the tick), got {polyhedron_delay!r}")
        if not shift_delay >= 0.0:
            raise ValueError(f"shift_delay must be >= 0 s, got {shift_delay!r}")
        dt = float(env.unwrapped.dt)
        self.shift_seconds = float(shift_seconds)
        self.polyhedron_delay = None if polyhedron_delay is None else float(polyhedron_delay)
        self.shift_delay = float(shift_delay) if polyhedron_delay is not None else 0.0
        self._background = polyhedron_delay is not None
        self._delay_ticks = int(round(self.polyhedron_delay / dt)) if self._background else 0
        # support mask -> its build: the releases built ahead, and the configurations of
        # planned supports (start_transition)
        self._ahead: dict[bytes, _Build] = {}
        self._planned: dict[bytes, _Build] = {}
        self.filter_tau = float(filter_tau)
        self.carry_interaction = bool(carry_interaction)
        self._k_P_arg = k_P
        self._d_min_arg = None if d_min is None else float(d_min)
        self.d_min_ratio = float(d_min_ratio)
        self.d_min = float("nan")  # set with each polyhedron (see _polyhedron)
        self._F_P_max_arg = F_P_max
        self._int_lp = LowPass.from_tau(self.filter_tau, env.unwrapped.dt) if self.filter_tau > 0.0 else None
        super().__init__(env, *args, **kwargs)
        if self._background:  # the helper up and warmed up before the first tick
            background.collect(background.submit(warm_up_job, list(self.contact_models)))

    def reset(self) -> None:
        super().reset()
        self.poly: FeasibleWrenchPolyhedron | None = None
        self._poly_support: bytes | None = None  # the support mask of the polyhedron
        self.k_P = self._k_P_arg
        self.F_P_max: float | None = None
        self._no_K = np.zeros(2)  # the switching gain / target arguments when no shift runs
        self._F_int_f = np.zeros((len(self.ee), 6))
        if self._int_lp is not None:
            self._int_lp.reset(self._F_int_f)
            self._F_int_f = self._int_lp.y
        self._carry_ref: tuple[np.ndarray, dict[str, np.ndarray]] | None = None
        self.shift: dict[str, Any] | None = None
        self._last_state: RobotState | None = None
        self.polyhedron_builds: list[float] = []  # wall times (s) of the polyhedra built inside a tick
        self._discard_ahead(planned=True)
        self._ticks = 0  # this tick's index since the reset
        self._traffic_tick = -1  # the last tick that submitted to or received from the helper
        self.diagnostics.update(polyhedron_waits=0, polyhedron_wait_s=0.0, polyhedron_tick_builds=0)

    # ------------------------------------------------------------ polyhedron
    def _contacts(self, st: RobotState, support: np.ndarray) -> list:
        """(model, R, x) of the supporting end-effectors at this tick's poses."""
        return [(self.contact_models[i], st.frame_rot[n].copy(), st.frame_pos[n].copy())
                for i, n in enumerate(self.ee) if support[i]]

    def _collect(self, job: background.Job) -> Any:
        """The job's value; a wait for it is counted."""
        if not job.collected:
            self._traffic_tick = self._ticks
        value, waited = background.collect(job)
        if waited > 0.0:
            self.diagnostics["polyhedron_waits"] += 1
            self.diagnostics["polyhedron_wait_s"] += waited
        return value

    def _configuration(self, st: RobotState, support: np.ndarray) -> tuple[FeasibleWrenchPolyhedron, float]:
        """(polyhedron, d_min) of a configuration, computed in this tick."""
        t0 = time.perf_counter()
        poly = feasible_wrench_polyhedron(self._contacts(st, support))
        self.polyhedron_builds.append(time.perf_counter() - t0)
        if self.poly is not None:
            self.diagnostics["polyhedron_tick_builds"] += 1
        return poly, self._d_min_for(st.mass, poly)

    def _submit(self, st: RobotState, support: np.ndarray, first_tick: int, now: bool = True) -> _Build:
        """Compute a configuration's (polyhedron, d_min) beside the loop, from this tick's
        contact poses: submitted now, or (``now=False``) by :meth:`_submit_next` at a later
        tick (a submission costs 0.1-0.3 ms here, mostly waking the helper: one per tick)."""
        entry = self._ahead[support.tobytes()] = _Build(self._contacts(st, support), float(st.mass), first_tick,
                                                        used=now)
        if now:
            self._job(entry)
        return entry

    def _job(self, entry: _Build) -> background.Job:
        """The build's job, submitted now if it was not yet."""
        if entry.job is None:
            entry.job = background.submit(configuration_job, entry.contacts, entry.mass, self.d_min_ratio,
                                          self._d_min_arg)
            self._traffic_tick = self._ticks
        return entry.job

    def _submit_next(self) -> bool:
        """Submit the first build that waits for its submission (one per tick); False:
        none waits."""
        for entry in self._ahead.values():
            if entry.job is None:
                self._job(entry)
                return True
        return False

    def _prefetch_next(self) -> None:
        """Unpickle one build that a tick will use and whose result has arrived, ahead of
        that tick (so that its 0.1-0.7 ms land in a tick without a switch; the job keeps it)."""
        for entry in (*self._planned.values(), *self._ahead.values()):
            if entry.used and entry.job is not None and not entry.job.collected and background.prefetch(entry.job):
                return

    def _adopt(self, st: RobotState, poly: FeasibleWrenchPolyhedron, d_min: float, support: np.ndarray) -> None:
        """Use ``poly`` from this tick on; in the background mode start computing its
        releases' (each support but one), ahead of a transition that needs them (6.5.2)."""
        self.poly, self.d_min = poly, float(d_min)
        self._poly_support = support.tobytes()
        if self.k_P is None:
            self.k_P = self._auto_gain(st.mass)
        if self.F_P_max is None:
            self.F_P_max = float(self._F_P_max_arg) if self._F_P_max_arg is not None else \
                0.1 * float(np.mean(self.gains.com_K[0:2]))
        self._discard_ahead()
        if self._background and int(np.count_nonzero(support)) > 1:
            for i in np.flatnonzero(support):  # from this tick's poses, submitted one per tick
                rest = support.copy()
                rest[i] = False
                self._submit(st, rest, self._ticks, now=False)

    def _discard_ahead(self, planned: bool = False) -> None:
        """Drop the releases built ahead (and with ``planned`` the planned supports')."""
        for entry in self._ahead.values():
            if entry.job is not None:
                background.discard(entry.job)
        self._ahead = {}
        if planned:
            for entry in self._planned.values():
                background.discard(entry.job)
            self._planned = {}

    def _polyhedron(self, st: RobotState, support: np.ndarray) -> FeasibleWrenchPolyhedron:
        """The polyhedron of this tick: that of the supports (``rows_on``) once it is
        there — a planned support's or a release's at once (built ahead), an unplanned
        configuration's ``polyhedron_delay`` after it appeared; until then the previous one."""
        support = np.asarray(support, dtype=bool)
        # at most one piece of the helper's traffic per tick beyond what this tick needs
        if self._background and self._traffic_tick != self._ticks and not self._submit_next():
            self._prefetch_next()
        key = support.tobytes()
        if key == self._poly_support:
            return self.poly
        if self.poly is None or not self._background:
            self._adopt(st, *self._configuration(st, support), support)
            if self._background:  # the helper's cache gets it too (a release's shift uses it there)
                background.discard(background.submit(feasible_wrench_polyhedron, list(self.poly.contacts)))
            return self.poly
        entry = self._planned.get(key) or self._ahead.get(key)
        if entry is None:  # an unplanned configuration: from this tick's poses, used polyhedron_delay later
            entry = self._submit(st, support, self._ticks + self._delay_ticks)
        if self._ticks >= entry.first_tick:
            self._adopt(st, *self._collect(self._job(entry)), support)
            self._planned.pop(key, None)
        return self.poly

    def _d_min_for(self, mass: float, poly: FeasibleWrenchPolyhedron) -> float:
        """``d_min`` for ``poly``: the fixed argument, or ``d_min_ratio`` x the nearest
        face's distance (6.96) at the optimum without interaction (6.102)."""
        return d_min_of(mass, poly, self.d_min_ratio, self._d_min_arg)

    def potential(self, mass: float, com_xy: np.ndarray, F_int: np.ndarray, x_int: np.ndarray,
                  poly: FeasibleWrenchPolyhedron | None = None) -> tuple[float, np.ndarray, np.ndarray]:
        """(6.96), (6.99) and the gradient/Hessian of V_P w.r.t. (x_c, y_c) for ``poly``
        (default: the current polyhedron). Returns (V_P, dV (2,), d2V (2, 2))."""
        P = self.poly if poly is None else poly
        d_min = self.d_min if P is self.poly else self._d_min_for(mass, P)  # each polyhedron's own
        F = support_wrench_at_origin(mass, com_xy, F_int, x_int)
        dV, d2V = np.empty(2), np.empty((2, 2))  # rows of A have unit norm: d_k in N (6.96)
        V = _face_potential(P.A, P.b, F, mass * G, float(d_min), dV, d2V)
        return float(V), dV, d2V

    def _auto_gain(self, mass: float) -> float:
        """k_P with the potential's mean horizontal stiffness at the optimum without
        interaction equal to that of the CoM compliance (trace of the 2x2 Hessian)."""
        empty = (np.zeros((0, 6)), np.zeros((0, 3)))
        xy = self.optimal_com(mass, *empty)
        _, _, H = self.potential(mass, xy, *empty)
        K = np.asarray(self.gains.com_K, float)[0:2]
        return float(K.sum() / max(np.trace(H), 1e-12))

    def optimal_com(self, mass: float, F_int: np.ndarray, x_int: np.ndarray, xy0: np.ndarray | None = None,
                    iters: int = 50, polys: tuple[FeasibleWrenchPolyhedron, ...] | None = None) -> np.ndarray:
        """:func:`optimal_com` of ``polys`` (default: the current polyhedron); an empty
        slice's warning goes to ``diagnostics["optimal_com_warning"]``."""
        xy, warning = optimal_com((self.poly,) if polys is None else tuple(polys), mass, F_int, x_int, xy0, iters)
        if warning:
            self.diagnostics["optimal_com_warning"] = warning
        return xy

    # ------------------------------------------------- contact transitions (6.5.2)
    def start_transition(self, name: str, to: str, durations: tuple[float, float, float] = (0.5, 0.5, 0.5),
                         delay: float = 0.0):
        """As :meth:`MCB.start_transition`; releasing a support first moves the CoM (6.5.2):
        from the current CoM (at the optimum of the current polyhedron, 6.102, once settled) via a point inside both
        polyhedra to the optimum of the one without this contact (6.103), tracked by the
        quadratic potential V_sw (6.104)-(6.106) for ``shift_seconds``; the fader starts
        after that."""
        i = self.ee.index(name) if name in self.ee else None
        if to == "support" and i is not None and self._background and self._last_state is not None \
                and self.poly is not None:
            # a planned support: its rows come on after the fader's first phase (6.7.3); its
            # polyhedron is built from now on, from the contact poses now, and used then
            mask = np.array(self.ees.stack.rows_on, dtype=bool)
            mask[i] = True
            for other, tr in self.transitions.items():  # supports planned with it (e.g. both knees)
                if tr.to_support:
                    mask[self.ee.index(other)] = True
            st = self._last_state
            entry = self._planned[mask.tobytes()] = _Build(self._contacts(st, mask), float(st.mass), self._ticks,
                                                           used=True)
            self._job(entry)
        if to == "interaction" and i is not None and self.support[i] and self._last_state is not None \
                and self.poly is not None:
            st = self._last_state
            rows = np.array(self.ees.stack.rows_on, dtype=bool)
            pending = self._ahead.get(rows.tobytes())
            if rows.tobytes() != self._poly_support and pending is not None:
                # the current configuration's polyhedron is still to come: the shift needs it now
                self._adopt(st, *self._collect(self._job(pending)), rows)
            after_mask = rows.copy()
            after_mask[i] = False
            entry = self._ahead.get(after_mask.tobytes())
            if entry is not None:  # built ahead (see _adopt): the helper has it; collected at the switch
                self._job(entry)
                entry.used = True
                after = entry.contacts
            else:
                after, d_after = self._configuration(st, after_mask)
                if self._background:  # the rows' switch uses it when it comes
                    self._ahead[after_mask.tobytes()] = _Build(list(after.contacts), float(st.mass), self._ticks,
                                                               background.Job.done_with((after, d_after)))
                    after = list(after.contacts)
            F_int, x_int = self._interaction(st, self.ees.stack.rows_on)
            x0 = st.x_c[0:2].copy()
            args = (float(st.mass), F_int.copy(), x_int.copy(), x0)
            job = (background.submit(shift_points_job, list(self.poly.contacts), after, *args)
                   if self._background else background.Job.done_with(shift_points_job(self.poly, after, *args)))
            self._traffic_tick = self._ticks
            self.shift = dict(t0=self.time + delay + self.shift_delay, T=self.shift_seconds, x0=x0, job=job,
                              points=None, name=name)
            delay = delay + self.shift_delay + self.shift_seconds
        return super().start_transition(name, to, durations, delay)

    def _shift_target(self) -> np.ndarray | None:
        """Piecewise-linear interpolation start -> via -> end (6.104), or None."""
        sh = self.shift
        if sh is None:
            return None
        s = (self.time - sh["t0"]) / sh["T"]
        if s <= 0.0:
            return None
        if sh["points"] is None:  # the shift starts: its points (computed beside the loop)
            x_via, x_end, warning = self._collect(sh["job"])
            if warning:
                self.diagnostics["optimal_com_warning"] = warning
            sh["points"] = (sh["x0"], x_via, x_end)
            self.diagnostics["shift_points"] = sh["points"]
        a, v, b = sh["points"]
        if s >= 1.0:
            if sh["name"] not in self.transitions:  # the fader is done: back to (6.101)
                self.shift = None
                return None
            return b
        return a + 2 * s * (v - a) if s < 0.5 else v + (2 * s - 1) * (b - v)

    def _interaction(self, st: RobotState, support: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx = [i for i in range(len(self.ee)) if not support[i]]
        F_int = self._F_int_f[idx] if idx else np.zeros((0, 6))
        x_int = np.array([st.frame_pos[self.ee[i]] for i in idx]) if idx else np.zeros((0, 3))
        return F_int, x_int

    # ------------------------------------------------------------------ tick
    def _control(self, st: RobotState):
        self._last_state = st
        if self.carry_interaction:
            if self._carry_ref is None:
                self._carry_ref = (st.x_c[0:2].copy(), {n: t[0].copy() for n, t in self.ee_target.items()})
            xy0, targets0 = self._carry_ref
            shift = st.x_c[0:2] - xy0
            for i, n in enumerate(self.ee):
                if not self.ees.use_sup[i] and n not in self.transitions:
                    x0 = targets0[n]
                    self.ee_target[n] = (np.r_[x0[0:2] + shift, x0[2]], self.ee_target[n][1])
        out = super()._control(st)
        self._ticks += 1
        return out

    def _com_wrench(self, st: RobotState, F_c: np.ndarray, v_c: np.ndarray) -> np.ndarray:
        support = self.ees.stack.rows_on
        poly = self._polyhedron(st, support)
        F_raw = self.ees.stack.F_ref.reshape(-1, 6)
        if self._int_lp is not None:  # first-order low-pass of the commanded interaction wrenches
            self._int_lp(F_raw)  # updates self._F_int_f (its state array) in place
        else:
            self._F_int_f[:] = F_raw
        # (6.100), or (6.105) while a shift runs: F_sw = -k_sw (x_c - x_ipol), k_sw = K_c
        # (horizontal); (6.101): horizontal force from the potential, the rest from the
        # compliance, whose damping acts on all six coordinates (frame W, diagonal D)
        target = self._shift_target()
        switching = target is not None
        out, F_P = np.empty(6), np.empty(2)
        V_P = _automatic_com_wrench(float(st.mass), st.x_c, v_c, F_c, support, self._F_int_f, st.frame_pos_stack,
                                    poly.A, poly.b, float(self.d_min), float(self.k_P), float(self.F_P_max),
                                    self.com_cpl.D_prime, switching,
                                    np.asarray(self.gains.com_K, float) if switching else self._no_K,
                                    target if switching else self._no_K, out, F_P)
        self.diagnostics["F_P"] = F_P
        self.diagnostics["V_P"] = V_P
        return out
