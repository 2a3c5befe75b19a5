"""The end-effectors of a multi-contact balancer: their tasks and the contact plan's state.

:class:`EndEffectors` owns, for the psi task frames of the fixed-size cQP (6.108)-(6.112),
one :class:`~wbc_bench.wbc.tasks.SupportContact`, :class:`~wbc_bench.wbc.tasks.InteractionTask`
and (for feet and point contacts) :class:`~wbc_bench.wbc.tasks.EdgeContact` each, and the
state that decides which of them is active: the support flags, the faders of the contact
transitions (6.7.3), toe-off (9.1.2), edge supports, the compliance setpoints, the support
default and feedforward wrenches (6.108, Table 6.2). :meth:`EndEffectors.update` applies
this tick's events (a fader's phase, a compliance switch, the start or end of a toe-off)
to the end-effectors they concern and then fills every cQP block in one kernel
(:meth:`~wbc_bench.wbc.tasks.TaskStack.evaluate`).

The base estimation (5.2) anchors on the supporting soles (else knee pads): the
controller passes ``anchor(name, R, x)`` (a contact supports again: anchor its pose) and
``reweight(exclude=None)`` (the set of anchoring contacts changed), and reads
:meth:`EndEffectors.estimator_weights` (Table 5.1).
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from wbc_bench.wbc.compliance import CartesianCompliance
from wbc_bench.wbc.contacts import PointContact, RectangularContact, ToeOffContact, contact_model_for, toe_off_frame
from wbc_bench.wbc.model import RobotModel, RobotState
from wbc_bench.wbc.robot_spec import RobotSpec
from wbc_bench.wbc.tasks import EdgeContact, InteractionTask, SupportContact, TaskStack
from wbc_bench.wbc.transition import ContactTransition

__all__ = ["EndEffectors"]


class _Targets(dict):
    """``EndEffectors.ee_target`` (name -> (x_d, R_d)), its entries mirrored into the
    stacked setpoints the task kernel reads: the stored tuple holds views of the arrays."""

    def __init__(self, names: Sequence[str] = (), X: np.ndarray | None = None, R: np.ndarray | None = None) -> None:
        super().__init__()
        self._idx = {n: i for i, n in enumerate(names)}
        self._X, self._R = X, R

    def __setitem__(self, name: str, value: tuple[np.ndarray, np.ndarray]) -> None:
        i = self._idx[name]
        self._X[i] = value[0]
        self._R[i] = value[1]
        super().__setitem__(name, (self._X[i], self._R[i]))

    def __reduce__(self):  # pickle: rebuild around the same arrays, then set the entries
        return (_Targets, (tuple(self._idx), self._X, self._R), None, None, iter(dict.items(self)))


class EndEffectors:
    """The task frames of a balancer, their tasks and the contact plan's state.

    Args:
        spec: the robot description (contact frames, their models and roles).
        model: the controller's dynamics model (task frames; toe-off moves a frame).
        names: the psi end-effectors (task frames) of the cQP.
        support: those that support at the start.
        compliances: ``{"support": ..., "interaction": ..., "edge": ...}`` Cartesian
            compliances (``"support"`` None: supports without compliance, reference F_def).
        weights: ``{"support": Q_sup, "interaction": Q_int}`` diagonals (6,) (Table 6.1);
            an edge weighs f_z like a support, the other DoFs like an interaction.
        cop_margin: inset (m) of the rectangular contacts' CoP bounds.
        anchor, reweight: the base estimation's callbacks (module docstring).
        estimator_weights: fixed alpha_i of the base estimation (Table 5.1) per contact
            frame, or None (the supporting soles, else knee pads, equally weighted).
    """

    def __init__(self, spec: RobotSpec, model: RobotModel, names: Sequence[str], support: Sequence[str],
                 compliances: dict[str, CartesianCompliance | None], weights: dict[str, np.ndarray],
                 cop_margin: float, anchor: Callable[[str, np.ndarray, np.ndarray], None],
                 reweight: Callable[..., None], estimator_weights: dict[str, float] | None = None) -> None:
        self.spec, self.model, self.names = spec, model, tuple(names)
        unknown = set(support) - set(self.names)
        if unknown:
            raise ValueError(f"support frames {sorted(unknown)} are not end-effectors {self.names}")
        if not 0.0 <= cop_margin < 0.04:
            raise ValueError(f"cop_margin={cop_margin} m outside [0, 0.04)")
        self._support0 = np.array([n in support for n in self.names])
        self._anchor, self._reweight = anchor, reweight
        self._est_weights = dict(estimator_weights) if estimator_weights else None
        self.index = {n: i for i, n in enumerate(self.names)}
        self.contact_models = [contact_model_for(spec.contact(n), cop_margin=cop_margin) for n in self.names]
        self.w_sup = np.asarray(weights["support"], float)
        self.w_int = np.asarray(weights["interaction"], float)
        self.w_edge = self.w_int.copy()
        self.w_edge[2] = self.w_sup[2]  # an edge: f_z balances, the other five DoFs interact
        self.stack = TaskStack([cm.n_qp_rows for cm in self.contact_models])
        self.support_task = [SupportContact(cm, self.w_sup, compliances["support"]) for cm in self.contact_models]
        self.interaction_task = [InteractionTask(self.w_int, compliances["interaction"]) for _ in self.names]
        # toe-off of a foot (9.1.2, Fig. 9.6b), or an edge support at a point contact (a hand on a rail)
        self.edge_task = {i: EdgeContact(ToeOffContact(spec.contact(n).mu if isinstance(cm, PointContact) else cm.mu,
                                                       cm.f_min), self.w_edge, compliances["edge"])
                          for i, (n, cm) in enumerate(zip(self.names, self.contact_models))
                          if isinstance(cm, (RectangularContact, PointContact))}
        self.reset()

    def reset(self) -> None:
        st = self.stack
        self.support = self._support0.copy()
        self.use_sup = [bool(x) for x in self.support]  # the compliance each uses (Python bools)
        self.transitions: dict[str, ContactTransition] = {}
        self.toe_off: dict[str, float] = {}  # end-effector -> inclination (rad) in toe-off
        self.edge_support: frozenset[str] = frozenset()  # point contacts with the 9.1.2 model
        self.edge_names: tuple[str, ...] = ()
        self.edge_active: set[str] = set()
        self._restart: dict[str, str] = {}  # "start"/"end" of a toe-off or edge: reset the setpoint
        self._settle: set[int] = set()  # end-effectors whose fader ended last tick
        self.ee_target: dict[str, tuple[np.ndarray, np.ndarray]] = _Targets(self.names, st.Xd, st.Rd)
        for a in (st.F_def_sup, st.F_def_int, st.F_ff, st.Vd):
            a[:] = 0.0
        st.has_ff[:] = st.has_vd[:] = st.fading[:] = False
        st.rows_on[:] = self.support
        for i in range(len(self.names)):
            st.assign(i, self.support_task[i] if self.support[i] else self.interaction_task[i])
        for name in self.names:
            if self.model.frame_offset(name) is not None:
                self.model.set_frame_offset(name)

    def _index(self, name: str) -> int:
        i = self.index.get(name)
        if i is None:
            raise KeyError(f"unknown end-effector {name!r}; known: {self.names}")
        return i

    # ------------------------------------------------------------- plan inputs
    def set_target(self, name: str, x: Sequence[float] | None = None, R: np.ndarray | None = None) -> None:
        """Move the setpoint of an end-effector compliance (interaction or support)."""
        self._index(name)
        if name not in self.ee_target:
            raise KeyError(f"{name!r}: setpoints exist after the first tick")
        x0, R0 = self.ee_target[name]
        self.ee_target[name] = (x0 if x is None else np.asarray(x, float).copy(),
                                R0 if R is None else np.asarray(R, float).copy())

    def set_feedforward(self, name: str, wrench: Sequence[float]) -> None:
        """Feedforward wrench (f, tau), world-aligned, that end-effector ``name`` applies on
        the environment in addition to its compliance (Table 6.2: F_def of an interaction
        end-effector; e.g. +62 N up per hand to carry a box, E2)."""
        i = self._index(name)
        self.stack.F_ff[i] = np.asarray(wrench, float)
        self.stack.has_ff[i] = bool(np.any(self.stack.F_ff[i]))

    def set_support_default(self, name: str, wrench_local: Sequence[float]) -> None:
        """Default wrench F_def_i of end-effector ``name`` as a support (6.108; contact frame,
        the wrench the environment exerts on the robot, e.g. (0, 0, 100, 0, 0, 0) for a hand
        that should carry 100 N): the fader (6.7.3) ramps to it when the end-effector
        becomes a support and from it when it is released; a change while it supports
        takes effect at once. Default: zero (the cQP distributes freely)."""
        i = self._index(name)
        w = np.asarray(wrench_local, float)
        if w.shape != (6,) or not np.isfinite(w).all():
            raise ValueError(f"support default wrench of {name} must be 6 finite numbers, got {wrench_local!r}")
        self.stack.F_def_sup[i] = w

    def set_tracked_twists(self, twists: dict[str, np.ndarray]) -> None:
        """Desired twists of tracked interaction setpoints (MCB+ 6.37); the others are regulated."""
        st = self.stack
        st.has_vd[:] = False
        for name, v in twists.items():
            i = self._index(name)
            st.Vd[i] = v
            st.has_vd[i] = True

    def set_toe_off(self, name: str, angle: float) -> None:
        """Toe-off of foot ``name`` (thesis 9.1.2, Fig. 9.6b): for ``angle`` > 0 (rad) its
        task frame moves by d_toe to the front edge of the sole and is rotated by
        beta_toe = -angle about its y-axis; the foot becomes an edge contact
        (:class:`~wbc_bench.wbc.tasks.EdgeContact`): f_z balances, the other five DoFs
        interact under the edge compliance (``MCBGains.toe_K``: the interaction
        compliance's 20 Nm/rad does not lift the heel) towards the edge where the toe-off
        began with the sole's flat orientation, so the compliance inclines the foot by
        ``angle`` (heel up). The foot leaves the base estimation while it is inclined.
        ``angle`` = 0 ends the toe-off (the frame returns to the sole, the compliance
        restarts at the current pose). Called every tick by the plan
        (``TaskTrajectory.toe_off``); it takes effect from the next tick's kinematics."""
        i = self.index.get(name)
        if i is None or not isinstance(self.contact_models[i], RectangularContact):
            raise KeyError(f"toe-off needs a foot end-effector with a rectangular contact; got {name!r}")
        angle = float(angle)
        if not 0.0 <= angle < 0.8:
            raise ValueError(f"toe-off angle={angle} rad outside [0, 0.8)")
        if angle > 0.0:
            self.model.set_frame_offset(name, *toe_off_frame(self.spec.contact(name).px[1], angle))
            if name not in self.toe_off:
                self._restart[name] = "start"
                if self.support[i] and name not in self.transitions:
                    self._reweight(exclude=name)
            self.toe_off[name] = angle
        elif name in self.toe_off:
            del self.toe_off[name]
            self.model.set_frame_offset(name)
            self._restart[name] = "end"

    def set_edge_support(self, names: Sequence[str]) -> None:
        """Point-contact end-effectors (hands) whose support follows the toe-off model of
        9.1.2 instead of (3.44) (:class:`~wbc_bench.wbc.tasks.EdgeContact`): f_z balances,
        the other five DoFs are interaction DoFs under the edge compliance
        (``MCBGains.toe_K``/``toe_D``) that holds the pose where the support began. With
        (3.44) a supporting hand's torques and tangential forces are zero and nothing
        holds its orientation, so a hand pressing on a rail rolls off; a hand that grips
        the rail (TORO's fingers, 9.1.2) holds its pose. Set by the plan
        (``TaskTrajectory.edge_support``)."""
        unknown = [n for n in names if n not in self.index]
        if unknown:
            raise KeyError(f"unknown end-effectors {unknown}; known: {self.names}")
        bad = [n for n in names if not isinstance(self.contact_models[self.index[n]], PointContact)]
        if bad:
            raise ValueError(f"edge support needs a point-contact end-effector; got {bad}")
        self.edge_support = frozenset(names)
        self.edge_names = tuple(names)

    def start_transition(self, name: str, to: str, time: float, durations: tuple[float, float, float],
                         delay: float) -> ContactTransition:
        """Start the fader (6.7.3) of ``name`` to ``"support"`` or ``"interaction"``."""
        if to not in ("support", "interaction"):
            raise ValueError(f"to={to!r}; valid: 'support', 'interaction'")
        i = self._index(name)
        to_sup = to == "support"
        if bool(self.support[i]) == to_sup or name in self.transitions:
            raise ValueError(f"{name} is already {to} or in transition")
        tr = ContactTransition(to_sup, self.contact_models[i].f_min, self.w_int, self.w_sup,
                               F_def_support=self.stack.F_def_sup[i].copy(), durations=durations,
                               start_time=time + delay)
        self.transitions[name] = tr
        if not to_sup:  # a releasing contact no longer anchors the base estimate
            self.support[i] = True
            self._reweight(exclude=name)
        return tr

    def switch(self, name: str, to: str) -> None:
        """Move ``name`` to the ``"support"`` or ``"interaction"`` task at once, without the
        fader: every cQP parameter jumps at the next tick (the torque jump 6.7.3 avoids)."""
        if to not in ("support", "interaction"):
            raise ValueError(f"to={to!r}; valid: 'support', 'interaction'")
        i = self._index(name)
        if name in self.transitions:
            raise ValueError(f"{name} is in transition")
        self.support[i] = to == "support"
        self._settle.add(i)

    def estimator_weights(self, exclude: str | None = None) -> dict[str, float]:
        """Table 5.1: soles if any supports, else knee pads; palms never (alpha = 0). A
        contact in toe-off or being released (and ``exclude``) has no weight until it is
        anchored again (5.2); fixed ``estimator_weights`` override the choice."""
        skip = set(self.toe_off) | {n for n, tr in self.transitions.items() if not tr.to_support}
        if exclude is not None:
            skip.add(exclude)
        if self._est_weights is not None:
            return {n: w for n, w in self._est_weights.items() if n not in skip}
        sup = [n for n, s in zip(self.names, self.support) if s and n not in skip]
        feet = [n for n in sup if self.spec.contact(n).role == "sole"]
        knees = [n for n in sup if self.spec.contact(n).role == "knee_pad"]
        use = feet or knees
        if not use:
            raise ValueError("the base estimator needs a supporting sole or knee pad")
        return {n: 1.0 / len(use) for n in use}

    # ------------------------------------------------------------------- tick
    def update(self, st: RobotState, time: float, carry: bool, v_cd: np.ndarray, x_cd: np.ndarray) -> float:
        """This tick's cQP blocks (``self.stack``'s A, lb, ub, W, F_def, F_ref, rows_on):
        the events of the end-effectors that have any, then every block in one kernel
        (``carry``: the interaction setpoints ride with the CoM setpoint, 6.4.2). Returns
        the potential of the interaction and edge compliances."""
        if self.transitions or self._restart or self.toe_off or self.edge_active or self.edge_support or self._settle:
            busy = set(self.transitions) | set(self._restart) | set(self.toe_off) | self.edge_active | self.edge_support
            settle, self._settle = self._settle, set()
            for i, name in enumerate(self.names):
                if name in busy or i in settle:
                    self._events(i, name, st, time)
        return self.stack.evaluate(st.frame_rot_stack, st.frame_pos_stack, st.frame_vel_stack, carry, v_cd, x_cd)

    def _events(self, i: int, name: str, st: RobotState, time: float) -> None:
        """End-effector i's task, fader override and setpoint restarts for this tick."""
        stack = self.stack
        R, x = st.frame_rot[name], st.frame_pos[name]
        if self._restart.get(name) == "end":  # toe-off over: the frame is the sole again
            del self._restart[name]
            self.ee_target[name] = (x.copy(), R.copy())
            if self.support[i] and name not in self.transitions:
                self._anchor(name, R, x)
        tr = self.transitions.get(name)
        # toe-off foot, or an edge support (hand on a rail) while it supports or fades
        edge = name in self.edge_support and i in self.edge_task and (self.support[i] or tr is not None)
        if edge != (name in self.edge_active):
            if edge:
                self.edge_active.add(name)
                self._restart[name] = "start"  # hold the pose where the support began
            else:
                self.edge_active.discard(name)
        toe = name in self.toe_off or edge
        fs = None
        if tr is None:
            stack.rows_on[i] = self.support[i]
            use_sup = bool(self.support[i])
            stack.fade(i, None)
        else:  # fader (6.7.3)
            fs = tr.state(time)
            stack.rows_on[i] = fs.rows_active
            use_sup = bool(fs.support_phase)
            if toe:  # on f_z only; the other DoFs stay interaction
                w = self.w_edge.copy()
                w[2] = fs.weight[2]
                stack.fade(i, w, fs.F_def_local)
            else:
                stack.fade(i, fs.weight, fs.F_def_local)
            if fs.done:
                self.support[i] = tr.to_support
                del self.transitions[name]
                self._settle.add(i)
                if tr.to_support:
                    self._anchor(name, R, x)
                else:
                    self._reweight()
        if use_sup is not self.use_sup[i]:  # compliance switch: restart at the current pose
            if not toe:  # (a toe-off / edge keeps its setpoint: its five DoFs interact throughout)
                self.ee_target[name] = (x.copy(), R.copy())
            self.use_sup[i] = use_sup
        if toe:
            if self._restart.get(name) == "start":  # the edge where it began, flat sole orientation
                off = self.model.frame_offset(name)  # (none for an edge support)
                self.ee_target[name] = (x.copy(), R if off is None else R @ off[1].T)
                del self._restart[name]
            stack.assign(i, self.edge_task[i])
            stack.def_sup[i] = use_sup  # the support or the interaction default, as its compliance
        elif use_sup:
            stack.assign(i, self.support_task[i])
        else:
            stack.assign(i, self.interaction_task[i])
