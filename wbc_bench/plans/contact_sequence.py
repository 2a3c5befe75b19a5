"""Quasi-static contact sequences for multi-contact motions (thesis 9.1.2, 6.7.3).

A :class:`ContactSequence` is a list of timed :class:`Phase` objects. Each phase holds
the contact plan (which end-effectors support), the CoM target and the swing targets of
the interaction end-effectors; :meth:`ContactSequence.trajectory` turns it into the
trajectory interface of Table 6.2 (with its contact plan ``TaskTrajectory.support``),
which MCB follows: it moves its CoM setpoint, starts the fader (6.7.3) when the plan
changes, and tracks the swing foot with its interaction compliance.

:func:`stair_climb_sequence` generates the phases of a quasi-static "step-to" stair
climb from the stair geometry: for every step, each foot in turn (right first)

1. ``shift``: CoM over the stance foot (checked against its static support polygon,
   Sec. 3.6, :func:`wbc_bench.wbc.feasibility.static_support_polygon`),
2. ``release``: the swing foot becomes an interaction task (the fader unloads it),
3. ``swing``: the swing foot rises to the step height + clearance, moves over the next
   tread and lowers onto it (three minimum-jerk segments); ``land``: the target holds
   while the foot arrives,
4. ``place``: the swing foot becomes a support again,

and finally the CoM moves between both feet on the new step.

With ``toe_off`` > 0 the rear foot rolls onto the front edge of its sole while the CoM
shifts over the front foot (9.1.2, Fig. 9.6b; ``TaskTrajectory.toe_off``, followed by
:meth:`wbc_bench.controllers.mcb.MCB.set_toe_off`).

Each CoM target is checked against the stance foot's static support polygon here; the
whole-body posture at the end of each phase (IK keyframes) and its joint torques are
checked by :func:`wbc_bench.plans.keyframes.stair_keyframes` (``Phase.feet`` are its targets).

With a :class:`Rail`, the rail hand grips the rail as an extra support (9.1.2, Fig. 9.4):
it reaches the rail after ``stand``, and before a foot's cycle re-grips ahead when its
grip lags (``hrelease``, ``hmove``, ``hgrasp``), with the edge model and a default load.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import numpy as np

from wbc_bench.wbc.contacts import ContactModel, toe_off_sole_pose
from wbc_bench.wbc.feasibility import static_support_polygon
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory

__all__ = ["Phase", "Rail", "ContactSequence", "stair_climb_sequence", "stair_climb_duration", "STAIR_TIMING", "min_jerk"]


def min_jerk(s: float) -> tuple[float, float, float]:
    """Minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 on s in [0, 1] and its first two
    derivatives with respect to s (clamped outside the interval)."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (s ** 3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2, 60 * s * (1 - s) * (1 - 2 * s))


@dataclass
class Phase:
    """One phase of a contact sequence, from ``t0`` for ``duration`` seconds.

    ``com`` moves (minimum jerk) from ``com_from`` to ``com`` during the phase; each
    entry of ``swing`` is a list of waypoints that the end-effector passes through in
    equal time slices (minimum jerk per slice); ``support`` is the contact plan.
    """

    name: str
    t0: float
    duration: float
    support: dict[str, bool]
    com_from: np.ndarray
    com: np.ndarray
    swing: dict[str, list[np.ndarray]] = field(default_factory=dict)
    rot: dict[str, np.ndarray] = field(default_factory=dict)
    #: toe-off inclination (rad) of a foot, (from, to) over the phase (minimum jerk)
    toe: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: planned sole-site positions of the feet on the ground during the phase (a foot
    #: in toe-off: where it stands flat; a landing foot: its tread), for keyframes
    feet: dict[str, np.ndarray] = field(default_factory=dict)
    #: planned grip points of the hands that support during the phase (a hand on a rail)
    hands: dict[str, np.ndarray] = field(default_factory=dict)
    #: forward pitch (rad) of the hip, (from, to) over the phase (minimum jerk)
    pitch: tuple[float, float] = (0.0, 0.0)

    @property
    def t1(self) -> float:
        return self.t0 + self.duration


@dataclass
class Rail:
    """A hand rail for :func:`stair_climb_sequence`: the centre line of its top surface,
    ``origin + s direction``, and the palm orientation ``rot`` of a hand that grips it
    (z: the contact normal of Sec. 3.4.3; Stairs-v0 uses the world's vertical, the
    closed fingers carrying the share along the sloped bar).

    ``hand`` grips the rail ``ahead`` (m, in x) of the mean CoM target of each foot's
    cycle, but at most ``reach`` ahead of the CoM where it grips, and moves to a new grip
    before a cycle when the grip is more than ``regrasp`` (m) away: released with the
    fader (6.7.3), lifted by ``lift`` along the normal, moved, pressed ``press`` into the
    rail, and loaded again. While it grips, its default wrench (6.108) is ``load`` (N) along
    the contact normal ``rot`` z: the share of the weight the plan gives the rail (the cQP with
    F_def = 0 gives a supporting hand little more than f_min)."""

    hand: str
    origin: np.ndarray
    direction: np.ndarray
    rot: np.ndarray
    ahead: float = 0.0
    reach: float = 0.20
    load: float = 100.0
    lift: float = 0.08
    press: float = 0.01
    regrasp: float = 0.03

    def at_x(self, x: float) -> np.ndarray:
        """The point of the top-surface centre line at world x."""
        d = np.asarray(self.direction, float)
        return np.asarray(self.origin, float) + (float(x) - self.origin[0]) / d[0] * d


@dataclass
class ContactSequence:
    """Timed phases; ``carry`` maps interaction frames that are not part of the sequence
    (e.g. the free hands) to their positions at the start: their setpoints follow the
    CoM target's displacement from ``carry_ref`` along ``carry_axes`` (Table 6.2), instead
    of staying where the robot started."""

    phases: list[Phase]
    carry: dict[str, np.ndarray] = field(default_factory=dict)
    carry_ref: np.ndarray = field(default_factory=lambda: np.zeros(3))
    carry_axes: np.ndarray = field(default_factory=lambda: np.ones(3))
    #: feet with a toe-off plan: ``TaskTrajectory.toe_off`` lists them in every phase
    toe_feet: tuple[str, ...] = ()
    #: point-contact end-effectors supported with the edge model (``TaskTrajectory.edge_support``)
    edge_support: tuple[str, ...] = ()
    #: support default wrenches (contact frame) of end-effectors (``TaskTrajectory.F_def_support``)
    F_def_support: dict[str, np.ndarray] = field(default_factory=dict)
    #: keyframe postures (joint angles in the order of ``posture_joints``) at the end of
    #: phases, by phase name (whole-body IK, :func:`wbc_bench.plans.keyframes.stair_keyframes`):
    #: ``TaskTrajectory.q_d`` blends from one to the next over each phase (minimum jerk)
    postures: dict[str, np.ndarray] = field(default_factory=dict)
    posture_joints: tuple[str, ...] = ()
    #: hip orientation at the start: with it, ``TaskTrajectory.com.rot`` is the phases'
    #: forward pitch about the world y-axis applied to it (R_cd of the CoM compliance)
    hip_rot0: np.ndarray | None = None
    #: static default distribution of the feet (6.108): this weight (N, m g) minus the
    #: world-vertical default loads of the supporting hands (``hand_vertical``) is shared
    #: by the supporting feet by the lever rule on the CoM target (the point of the line
    #: between their support points nearest to it); ``TaskTrajectory.F_def_support``
    #: lists it for each supporting foot as f_z along its contact normal. None: the feet
    #: get no default (the cQP's near-zero support weights spread the load evenly, with
    #: internal forces between the feet when the CoM is over one of them)
    feet_weight: float | None = None
    hand_vertical: dict[str, float] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.phases[-1].t1 if self.phases else 0.0

    def phase_at(self, t: float) -> tuple[int, Phase]:
        for k, ph in enumerate(self.phases):
            if t < ph.t1:
                return k, ph
        return len(self.phases) - 1, self.phases[-1]

    def trajectory(self, t: float) -> TaskTrajectory:
        """Table 6.2 at time t: CoM target, swing-foot targets and the contact plan."""
        k, ph = self.phase_at(t)
        s = min(1.0, max(0.0, (t - ph.t0) / ph.duration))
        b, db, ddb = min_jerk(s)
        T = ph.duration
        dcom = ph.com - ph.com_from
        com = FrameTrajectory(pos=ph.com_from + b * dcom, vel=np.r_[db / T * dcom, 0, 0, 0],
                              acc=np.r_[ddb / T ** 2 * dcom, 0, 0, 0])
        if self.hip_rot0 is not None:  # hip pitch about the world y-axis: R = R_y(p) R_0
            p0, p1 = ph.pitch
            p = p0 + b * (p1 - p0)
            c, s_ = np.cos(p), np.sin(p)
            com.rot = np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]]) @ self.hip_rot0
            com.vel[4] = db / T * (p1 - p0)
            com.acc[4] = ddb / T ** 2 * (p1 - p0)
        tr = TaskTrajectory(com=com, support=dict(ph.support), edge_support=self.edge_support or None,
                            F_def_support={n: w.copy() for n, w in self.F_def_support.items()})
        if self.feet_weight is not None:
            self._feet_default(ph, com.pos, tr.F_def_support)
        if self.postures and ph.name in self.postures:
            prev = next((self.postures[p.name] for p in reversed(self.phases[:k]) if p.name in self.postures),
                        self.postures[ph.name])
            q = prev + b * (self.postures[ph.name] - prev)
            tr.q_d = dict(zip(self.posture_joints, q.tolist()))
        for name in self.toe_feet:
            a0, a1 = ph.toe.get(name, (0.0, 0.0))
            tr.toe_off[name] = a0 + b * (a1 - a0)
        for name, pts in ph.swing.items():
            n = len(pts) - 1
            u = s * n
            j = min(int(u), n - 1)
            bj, dbj, ddbj = min_jerk(u - j)
            Tj = T / n
            d = pts[j + 1] - pts[j]
            tr.ee[name] = FrameTrajectory(pos=pts[j] + bj * d, rot=ph.rot.get(name),
                                          vel=np.r_[dbj / Tj * d, 0, 0, 0], acc=np.r_[ddbj / Tj ** 2 * d, 0, 0, 0])
        if self.carry:
            ax = self.carry_axes
            dx, vel, acc = ax * (com.pos - self.carry_ref), com.vel * np.r_[ax, 0, 0, 0], com.acc * np.r_[ax, 0, 0, 0]
            for name, p0 in self.carry.items():
                if name not in tr.ee:
                    tr.ee[name] = FrameTrajectory(pos=p0 + dx, vel=vel, acc=acc)
        return tr

    def _feet_default(self, ph: Phase, c: np.ndarray, out: dict[str, np.ndarray]) -> None:
        """Lever-rule shares of ``feet_weight`` (see the field) for the supporting feet."""
        feet = [n for n in ("left_foot", "right_foot") if ph.support.get(n) and n in ph.feet]
        if not feet:
            return
        w = self.feet_weight - sum(v for n, v in self.hand_vertical.items() if ph.support.get(n))
        w = max(w, 0.0)
        if len(feet) == 1:
            out[feet[0]] = np.array([0.0, 0.0, w, 0.0, 0.0, 0.0])
            return
        pa, pb = (ph.feet[n][0:2] for n in feet)
        d = pb - pa
        s = float(np.clip((c[0:2] - pa) @ d / max(float(d @ d), 1e-9), 0.0, 1.0))
        out[feet[0]] = np.array([0.0, 0.0, (1.0 - s) * w, 0.0, 0.0, 0.0])
        out[feet[1]] = np.array([0.0, 0.0, s * w, 0.0, 0.0, 0.0])


#: default phase durations (s) of :func:`stair_climb_sequence`
STAIR_TIMING = dict(t_start=1.0, t_shift=1.5, t_release=1.6, t_swing=2.4, t_land=0.6, t_place=1.6, t_end=2.0)


def stair_climb_duration(n_steps: int, **timing: float) -> float:
    """Length (s) of :func:`stair_climb_sequence` for ``n_steps`` with these durations."""
    T = {**STAIR_TIMING, **timing}
    return T["t_start"] + n_steps * (2 * (T["t_shift"] + T["t_release"] + T["t_swing"] + T["t_land"] + T["t_place"])
                                     + T["t_shift"]) + T["t_end"]


def stair_climb_sequence(feet0: dict[str, np.ndarray], feet_rot: dict[str, np.ndarray], com0: np.ndarray,
                         first_riser_x: float, step_height: float, step_depth: float, n_steps: int,
                         foot_px: tuple[float, float], foot_model: ContactModel | None = None, mass: float = 76.4,
                         t_start: float = 1.0, t_shift: float = 1.5,
                         t_release: float = 1.6, t_swing: float = 2.4, t_land: float = 0.6, t_place: float = 1.6,
                         t_end: float = 2.0,
                         clearance: float = 0.05, com_margin: float = 0.01, com_speed: float = 0.1,
                         com_dip: float = 0.0, press: float = 0.01, heel_shift: float = -0.05,
                         toe_shift: float = 0.04, land_ahead: float = 0.02,
                         polygon_check: bool = True,
                         carried: dict[str, np.ndarray] | None = None,
                         toe_off: float = 0.0, toe_rise: float | None = None,
                         resume: tuple[int, int] | None = None, t0: float = 0.0, com_start: np.ndarray | None = None,
                         h_com: float | None = None, rail: Rail | None = None, t_reach: float = 4.0,
                         t_hmove: float = 2.5, t_grasp: float = 1.6, hand0: np.ndarray | None = None,
                         lean: float = 0.0, hip_rot0: np.ndarray | None = None,
                         feet_default: bool = False) -> ContactSequence:
    """Phases of a quasi-static step-to climb of ``n_steps`` steps (see module docstring).

    Args:
        feet0: sole-site positions of ``left_foot`` and ``right_foot`` at the start.
        feet_rot: their orientations (kept during the climb).
        com0: CoM at the start (its height above the soles is kept).
        first_riser_x: x of the first riser (m); tread k spans
            [first_riser_x + (k-1) step_depth, first_riser_x + k step_depth] at height
            k step_height.
        foot_px: sole extent (p_x min, max) about the sole site: the foot is centred on
            the tread.
        t_*: phase durations (s); the fader of 6.7.3 takes 1.5 s (release / place must
            be longer).
        clearance: swing height above the higher of the two treads (m).
        com_speed: mean CoM speed (m/s) that bounds the duration of a shift from below.
        com_dip: the CoM is this much lower than its standing height while it shifts over
            a foot with the other foot still a step below (the rear leg stays reachable).
        press: the landing target lies this far below the tread (m): the compliant foot
            touches down before the fader loads it.
        heel_shift: x offset (m) of the CoM target from the sole site when the stance foot
            is ahead of the swing foot (negative: towards the heel), without toe-off (with
            it, the longer rear leg reaches a CoM over the front sole site).
        toe_shift: x offset (m) of the CoM target from the stance sole site while the other
            foot swings (positive: towards the toe; the swing foot lands a tread ahead).
        land_ahead: the landing target lies this far (m) ahead of the tread centre: the
            swing foot's interaction compliance touches down 2.5-4 cm behind its target
            (measured with MCB+, 5-10 cm steps), and a heel over the riser edge tips the
            foot when it is loaded.
        toe_off: inclination (rad) of the rear foot's toe-off (9.1.2, Fig. 9.6b); 0: none.
            With it, the rear foot rolls onto the front edge of its sole while the CoM
            shifts over the front foot (phase ``shift``, held in ``release``), which
            lengthens the rear leg: the CoM shifts ``toe_rise`` higher, so the front knee
            is less bent when it takes the weight (thesis: 96 % -> 76 % of its torque).
        toe_rise: extra CoM height (m) of that shift; default: the rise of the ankle about
            the toe edge, ``foot_px[1] sin(toe_off)``, at most ``step_height - 0.05`` (with
            the full rise, MCB+ stretches the rear knee straight on a 5 cm step and falls).
        foot_model: contact model of a sole (for the static-balance check).
        mass: robot mass (kg) for the static support polygon.
        com_margin: required distance (m) of the CoM target inside the stance foot's
            static support polygon (3.52-3.56) when ``polygon_check`` and ``foot_model``.
        carried: positions at the start of interaction frames that move with the CoM
            (the free hands): :attr:`ContactSequence.carry`, forward and up with the CoM
            target (not sideways: the CoM sways over each stance foot, a hand next to a
            rail would hit it). Without it, their setpoints stay where the climb started
            and their compliances pull the climbing robot back (0.8 m after three steps).
        resume: (step k, foot j) to re-plan from: the phases of step k's foot j (0: right,
            1: left) on, starting at ``t0`` with the CoM target ``com_start`` and the CoM
            height ``h_com`` above the feet of the original plan, from the measured
            ``feet0`` (the thesis' planner updates its plan after each step, 9.1.2).
        rail: a hand rail as an extra support (9.1.2, Fig. 9.4): the rail hand reaches it
            after ``stand`` (phases ``hmove0``, ``hgrasp0``: ``t_reach`` s from its position
            in ``carried``, then the fader, ``t_grasp`` s) and re-grips before a foot's cycle
            when its grip lags (``hrelease``, ``hmove``, ``hgrasp``: ``t_grasp``, ``t_hmove``,
            ``t_grasp`` s; see :class:`Rail`); it supports with the edge model
            (:attr:`ContactSequence.edge_support`). ``hand0``: its measured grip when
            re-planning (``resume``) while it supports.
        lean: forward pitch (rad) of the hip while the weight shifts onto a foot a tread
            above the other and that foot carries it (ramped in its ``shift``, held through
            ``release``/``swing``/``land``/``place``, back to upright in ``centre``): the
            trunk's forward lean of human stair ascent, which moves the load from the
            front knee to the hip (static front-knee torque on 18 cm with toe-off, hips
            upright: 1.00 of its limit; lean 0.3 rad: 0.82, :mod:`wbc_bench.plans.keyframes`).
            Needs ``hip_rot0``, the hip orientation at the start (R_cd follows
            ``TaskTrajectory.com.rot``).
        feet_default: give the supporting feet a static default distribution of the
            weight (``mass`` g, less the rail's default load) by the lever rule on the CoM
            target (:attr:`ContactSequence.feet_weight`, 6.108): without it the cQP's
            near-zero support weights spread the load evenly over both feet, which, with
            the CoM over the lower foot after a placement, puts both CoPs on their heel
            edges with internal forces of ~50-70 N between the feet (the upper foot slides
            back ~4 cm per second on 18 cm steps).
    Raises:
        ValueError: a CoM target is not statically balanced on its stance foot.
    """
    if n_steps < 1 or step_depth <= foot_px[1] - foot_px[0]:
        raise ValueError(f"need n_steps >= 1 and a tread deeper than the foot ({foot_px[1] - foot_px[0]:.3f} m)")
    feet = {n: np.asarray(p, float).copy() for n, p in feet0.items()}
    if h_com is None:
        h_com = float(com0[2] - np.mean([p[2] for p in feet.values()]))
    phases: list[Phase] = []
    t = float(t0)
    support = {"left_foot": True, "right_foot": True}
    com = np.asarray(com0 if com_start is None else com_start, float).copy()
    carried = dict(carried or {})
    hand = rail.hand if rail is not None else None
    rots = dict(feet_rot)
    grasp: np.ndarray | None = None  # where the rail hand grips (top surface), while it does
    if hand is not None:
        rots[hand] = np.asarray(rail.rot, float)
        hand_start = carried.pop(hand, None)
        if resume is not None and hand0 is not None:
            grasp = np.asarray(hand0, float).copy()
        elif hand_start is None:
            raise ValueError(f"rail: the start position of {hand} is needed (in carried)")
        support[hand] = grasp is not None

    if not 0.0 <= toe_off < 0.8:
        raise ValueError(f"toe_off={toe_off} rad outside [0, 0.8)")
    if toe_rise is None:  # measured: with the full rise a 5 cm step overstretches the rear knee
        toe_rise = min(foot_px[1] * float(np.sin(toe_off)), max(0.0, step_height - 0.05))

    if lean and hip_rot0 is None:
        raise ValueError("lean needs hip_rot0, the hip orientation at the start")
    if not 0.0 <= lean < 0.6:
        raise ValueError(f"lean={lean} rad outside [0, 0.6)")
    pitch = 0.0

    def add(name, dur, sup, com_to, swing=None, toe=None, airborne=False, pitch_to=None):
        nonlocal t, com, pitch
        p_from = pitch
        pitch = pitch if pitch_to is None else float(pitch_to)
        if swing is None:  # a CoM shift: at most com_speed (m/s) on average
            dur = max(dur, float(np.linalg.norm(np.asarray(com_to)[0:2] - com[0:2])) / com_speed)
        on_ground = {n: p.copy() for n, p in feet.items() if not (airborne and n in (swing or {}))}
        grips = {hand: grasp.copy()} if hand is not None and sup.get(hand) and grasp is not None else {}
        phases.append(Phase(name, t, dur, dict(sup), com.copy(), np.asarray(com_to, float).copy(), swing or {},
                            {n: rots[n] for n in (swing or {})}, dict(toe or {}), on_ground, grips, (p_from, pitch)))
        t += dur
        com = np.asarray(com_to, float).copy()

    def move_hand(g_new: np.ndarray, tag: str) -> None:
        """Release the rail hand (if it grips), move it over the rail to g_new, grip."""
        nonlocal grasp, support
        n_up = np.asarray(rail.rot, float)[:, 2]  # the contact normal: lift and press along it
        if grasp is not None:
            support = {**support, hand: False}
            add(f"hrelease{tag}", t_grasp, support, com)
            pts = [grasp - rail.press * n_up, grasp + rail.lift * n_up, g_new + rail.lift * n_up,
                   g_new - rail.press * n_up]
            dur = t_hmove
        else:  # from the hanging arm: up beside the body (inside the rail), then over it
            p = np.asarray(hand_start, float)
            inward = np.array([0.0, -0.08 * np.sign(g_new[1] - p[1]), 0.0])  # keep the fingers off the rail
            pts = [p, np.array([p[0], p[1], g_new[2] + rail.lift]) + inward, g_new + rail.lift * n_up,
                   g_new - rail.press * n_up]
            dur = t_reach
        add(f"hmove{tag}", dur, support, com, {hand: pts})
        grasp = np.asarray(g_new, float).copy()
        support = {**support, hand: True}
        g_press = grasp - rail.press * n_up
        add(f"hgrasp{tag}", t_grasp, support, com, {hand: [g_press, g_press]})

    if resume is None:
        add("stand", t_start, support, com)
    x_site = -0.5 * (foot_px[0] + foot_px[1])  # sole-site offset that centres the foot on a tread
    for k in range(1 if resume is None else resume[0], n_steps + 1):
        x_tread = first_riser_x + (k - 0.5) * step_depth + x_site + land_ahead
        z_tread = k * step_height
        for j, (swing, stance) in enumerate((("right_foot", "left_foot"), ("left_foot", "right_foot"))):
            if resume is not None and (k, j) < tuple(resume):
                continue
            # over the stance foot, at the height of the *lower* foot: raising the hips onto
            # the upper foot while the rear foot still stands below overstretches the rear
            # leg (its heel lifts: what toe-off, 9.1.2, allows); towards the heel of a
            # stance foot that is ahead of the other: shortens the reach of the rear leg
            ahead = feet[stance][0] > feet[swing][0] + 0.05
            poly = (static_support_polygon([(foot_model, feet_rot[stance], feet[stance])], mass)
                    if polygon_check and foot_model is not None else None)

            def check_balanced(xy: np.ndarray) -> None:
                """The CoM target lies com_margin inside the stance foot's static support polygon."""
                if poly is not None and not poly.margin(xy) >= com_margin:
                    raise ValueError(f"step {k}, {swing}: CoM target {xy.round(3)} is not statically balanced on "
                                     f"the {stance} (support-polygon margin {poly.margin(xy):.3f} m)")

            toe = ahead and toe_off > 0.0  # the rear foot rolls onto its toe while the CoM shifts
            xy = feet[stance][0:2] + (np.array([heel_shift, 0.0]) if ahead and not toe else 0.0)
            target_com = np.r_[xy, min(p[2] for p in feet.values()) + h_com - com_dip + (toe_rise if toe else 0.0)]
            check_balanced(target_com[0:2])
            # the released rear leg no longer limits the hips: rise onto the stance foot
            # ... and lean towards the stance foot's toe: the swing foot lands a tread ahead
            high_com = np.r_[feet[stance][0:2] + np.array([toe_shift, 0.0]), feet[stance][2] + h_com]
            check_balanced(high_com[0:2])
            if hand is not None and not (resume is not None and (k, j) == tuple(resume) and grasp is not None):
                g_new = rail.at_x(min(0.5 * (target_com[0] + high_com[0]) + rail.ahead, com[0] + rail.reach))
                if grasp is None or float(np.linalg.norm(g_new - grasp)) > rail.regrasp:
                    move_hand(g_new, f"{k}_{swing}" if grasp is not None else "0")
            if toe:
                # first flat, until the CoM is ahead of the rear foot's front edge (an edge
                # contact transmits no pitch torque: 9.1.2 starts a toe-off with little
                # load on the rear foot), then rolling onto the toe while it rises
                x_edge = float(feet[swing][0] + foot_px[1] + 0.02)
                lam = (x_edge - com[0]) / (target_com[0] - com[0]) if target_com[0] > x_edge > com[0] else 0.0
                mid = com + lam * (np.r_[target_com[0:2], com[2]] - com)
                add(f"shift{k}_{swing}", t_shift, support, mid, pitch_to=lean)
                add(f"toe{k}_{swing}", t_shift, support, target_com, toe={swing: (0.0, toe_off)})
            else:
                add(f"shift{k}_{swing}", t_shift, support, target_com, pitch_to=lean if ahead else None)
            support = {**support, swing: False}
            add(f"release{k}_{swing}", t_release, support, target_com, toe={swing: (toe_off, toe_off)} if toe else None)
            p0 = feet[swing].copy()
            if toe:  # the sole site after rolling about the front edge (heel up)
                R = feet_rot[swing]
                p0 = toe_off_sole_pose(p0 + R @ np.array([foot_px[1], 0.0, 0.0]), R, toe_off, foot_px[1])[0]
            p1 = np.array([x_tread, p0[1], z_tread])
            z_clear = max(p0[2], p1[2]) + clearance
            pts = [p0, np.array([p0[0], p0[1], z_clear]), np.array([p1[0], p1[1], z_clear]), p1]
            add(f"swing{k}_{swing}", t_swing, support, high_com, {swing: pts}, airborne=True)
            # land: hold the target (``press`` below the tread, so the foot touches down
            # before the fader loads it) until the lagging foot has arrived
            p_press = p1 - np.array([0.0, 0.0, press])
            feet[swing] = p1
            add(f"land{k}_{swing}", t_land, support, high_com, {swing: [p1, p_press]})
            support = {**support, swing: True}
            add(f"place{k}_{swing}", t_place, support, high_com, {swing: [p_press, p_press]})
        mid = 0.5 * (feet["left_foot"] + feet["right_foot"])
        add(f"centre{k}", t_shift, support, np.r_[mid[0:2], mid[2] + h_com], pitch_to=0.0)
    add("stand_top", t_end, support, com)
    carry = {n: np.asarray(p, float).copy() for n, p in carried.items()}
    return ContactSequence(phases, carry, np.asarray(com0, float).copy(), np.array([1.0, 0.0, 1.0]),
                           tuple(feet) if toe_off > 0.0 else (), (hand,) if hand is not None else (),
                           {hand: np.array([0.0, 0.0, rail.load, 0.0, 0.0, 0.0])} if hand is not None else {},
                           hip_rot0=None if hip_rot0 is None else np.asarray(hip_rot0, float).copy(),
                           feet_weight=mass * 9.81 if feet_default else None,
                           hand_vertical={hand: float(np.asarray(rail.rot, float)[2, 2] * rail.load)}
                           if hand is not None else {})
