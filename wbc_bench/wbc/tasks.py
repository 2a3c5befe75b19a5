"""End-effector tasks of the fixed-size wrench cQP (thesis 6.1.1, 6.7.1, (6.108)-(6.112); 9.1.2).

Each of the psi end-effectors of the cQP is, at any instant, in one task, and a task
contributes to the cQP through one interface: the rows and bounds of its contact model
(6.111), the diagonal of its weight Q_i (Table 6.1), the source of its default wrench
F_def_i (6.108) and its reference wrench F_ref,i = F_def_i - F_cpl,i with the compliance
wrench of its Cartesian compliance (ch. 4; sign: see :mod:`wbc_bench.wbc.qp`):

* :class:`SupportContact`: a surface (3.42) or point (3.44) contact whose rows are active,
  weight Q_sup, reference F_def - F_cpl with the support compliance (6.107), or F_def
  without it;
* :class:`InteractionTask`: no rows, weight Q_int, reference F_def - F_cpl with the
  interaction compliance (6.12), whose setpoint may move (a tracked twist, MCB+ 6.37, or
  the twist a moving CoM setpoint carries to it, MCB-PC 6.4.2);
* :class:`EdgeContact`: the toe-off model of 9.1.2 (Fig. 9.6b): the edge as a point
  contact (:class:`~wbc_bench.wbc.contacts.ToeOffContact` rows) of which f_z balances
  (weight Q_sup, reference F_def), the other five DoFs interact under the edge
  compliance. A foot in toe-off (its frame moved to the front edge of the sole) and a hand
  gripping a rail are both edge contacts.

:class:`TaskStack` holds the cQP's per-end-effector arrays stacked (rows, bounds,
weights, default and reference wrenches) and the packed parameters of each end-effector's
current task; :meth:`TaskStack.evaluate` fills every block in one compiled kernel
(:func:`task_blocks_kernel`) per control tick. A controller changes an end-effector's task
with :meth:`TaskStack.assign` (a contact switch, a toe-off) and overrides its weight and
default wrench while the fader of 6.7.3 runs (:meth:`TaskStack.fade`).
"""

from __future__ import annotations

from typing import ClassVar, Sequence

import numpy as np

from wbc_bench.jit import kernel
from wbc_bench.wbc.compliance import CartesianCompliance, _reference_diagonal_kernel
from wbc_bench.wbc.contacts import ContactModel, world_qp_rows_kernel
from wbc_bench.wbc.spatial import rotate_wrench_kernel, shift_twist_kernel

__all__ = ["EndEffectorTask", "SupportContact", "InteractionTask", "EdgeContact", "TaskStack", "task_blocks_kernel"]

#: task flags (packed per end-effector): contact rows; compliance reference (else F_def);
#: its potential counts into the storage function; its setpoint may move; f_z balances
ROWS, COMPLIANCE, POTENTIAL, MOVING_SETPOINT, FZ_BALANCES = 1, 2, 4, 8, 16


class EndEffectorTask:
    """One end-effector's task in the cQP: what it contributes (see the module docstring).

    Args:
        weight: (6,) diagonal of Q_i (Table 6.1).
        compliance: its Cartesian compliance (ch. 4), or None (reference = F_def). It must
            have the diagonal short path (``CartesianCompliance.diagonal_fast``: diagonal
            gains in frame "W", or isotropic ones in any frame), which the kernel evaluates.
        rows: the contact model whose rows (6.111) the task adds while they are active,
            or None.
    """

    flags: ClassVar[int] = 0
    #: whether the default wrench is the support default (6.108) or the interaction one
    support_default: ClassVar[bool] = True

    def __init__(self, weight: Sequence[float], compliance: CartesianCompliance | None = None,
                 rows: ContactModel | None = None) -> None:
        self.weight = np.array(weight, dtype=float)
        if self.weight.shape != (6,) or not np.all(self.weight > 0.0):
            raise ValueError(f"{type(self).__name__}: weight must be 6 positive numbers, got {weight!r}")
        if compliance is not None and compliance._p_fast is None:
            raise ValueError(f"{type(self).__name__}: the compliance needs diagonal gains in frame 'W' or "
                             "isotropic gains (CartesianCompliance.diagonal_fast)")
        self.compliance = compliance
        self.rows = rows
        self.code = type(self).flags | (COMPLIANCE if compliance is not None else 0) | (ROWS if rows is not None else 0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(weight={self.weight.tolist()}, rows={self.rows!r})"


class SupportContact(EndEffectorTask):
    """A supporting contact (6.1.1): the contact model's rows (3.42 surface, 3.44 point),
    weight Q_sup, reference F_def - F_cpl with the support compliance (6.107) that
    counteracts slip from the contact pose (``compliance=None``: reference F_def)."""

    def __init__(self, rows: ContactModel, weight: Sequence[float], compliance: CartesianCompliance | None) -> None:
        super().__init__(weight, compliance, rows)


class InteractionTask(EndEffectorTask):
    """An interaction end-effector (6.1.1, 6.12): no rows, weight Q_int, reference F_def -
    F_cpl with the interaction compliance; its potential is part of the storage function
    (6.23), its setpoint may move (a desired twist)."""

    flags = POTENTIAL | MOVING_SETPOINT
    support_default = False

    def __init__(self, weight: Sequence[float], compliance: CartesianCompliance) -> None:
        super().__init__(weight, compliance, None)


class EdgeContact(EndEffectorTask):
    """The toe-off model of 9.1.2 (Fig. 9.6b) at an edge: the edge's point-contact rows
    (``rows``: a :class:`~wbc_bench.wbc.contacts.ToeOffContact`), f_z in the balancing
    task (weight ``weight[2]``, usually Q_sup's, reference F_def,z), the other five DoFs
    interaction DoFs under ``compliance`` (weights Q_int)."""

    flags = POTENTIAL | FZ_BALANCES

    def __init__(self, rows: ContactModel, weight: Sequence[float], compliance: CartesianCompliance) -> None:
        super().__init__(weight, compliance, rows)


@kernel
def task_blocks_kernel(flags, rows_on, row_off, rows_loc, p, weights, wrenches, carry, v_cd, x_cd,
                       Rs, P, Vf, Xd, Rd, A, lb, ub, W, F_def, F_ref):  # pragma: no cover - compiled
    """Every end-effector block of the cQP for this tick (see :class:`TaskStack` for the
    packed inputs).

    Per end-effector i with its task's flags: the contact rows (6.111), rotated to the
    world (its task's local rows, the rest of its block unbounded), if the task has rows
    and ``rows_on[i]``; its weights W_i (the fader's while it fades); its default wrench
    F_def_i (contact frame -> world-aligned, the fader's or the support / interaction
    default, less the feedforward wrench the robot applies, 6.108, Table 6.2); its
    reference F_ref,i = F_def_i - F_cpl,i (6.12, 6.107) with the compliance's setpoint
    twist (a tracked one, or the one a moving CoM setpoint carries to the setpoint if
    ``carry``: x_d moves with (v_cd at x_cd), 6.4.2); an edge's f_z reference is F_def,z
    (9.1.2). Returns the potential of the tasks that count into the storage function
    (6.23)."""
    V = 0.0
    vd = np.zeros(6)
    for i in range(flags.shape[1]):
        c = flags[0, i]
        o = 6 * i
        R = Rs[i]
        if (c & 1) and rows_on[i]:
            r0, r1 = row_off[i], row_off[i + 1]
            k = r0 + flags[1, i]
            world_qp_rows_kernel(rows_loc[r0:k, 0:6], rows_loc[r0:k, 6], rows_loc[r0:k, 7], R, A[r0:k], lb[r0:k],
                                 ub[r0:k])
            for r in range(k, r1):
                for j in range(6):
                    A[r, j] = 0.0
                lb[r] = -np.inf
                ub[r] = np.inf
        if flags[3, i]:  # fading: the fader's weight and default wrench
            for j in range(6):
                W[o + j] = weights[i, 6 + j]
            rotate_wrench_kernel(R, weights[i, 12:18], F_def[o:o + 6])
        else:
            for j in range(6):
                W[o + j] = weights[i, j]
            rotate_wrench_kernel(R, wrenches[0 if flags[2, i] else 1, i], F_def[o:o + 6])
        if flags[4, i]:
            for j in range(6):
                F_def[o + j] -= wrenches[2, i, j]
        base, ref = F_def[o:o + 6], F_ref[o:o + 6]
        if c & 2:
            moving = False
            if c & 8:
                if flags[5, i]:
                    for j in range(6):
                        vd[j] = wrenches[3, i, j]
                    moving = True
                elif carry:
                    shift_twist_kernel(v_cd, x_cd, Xd[i], vd)
                    moving = True
            Vi = _reference_diagonal_kernel(P[i], R, Vf[o:o + 6], Xd[i], Rd[i], vd, moving, False, p[i], p[i, 12],
                                            base, ref)
            if c & 4:
                V += Vi
            if c & 16:
                ref[2] = base[2]
        else:
            for j in range(6):
                ref[j] = base[j]
    return V


class TaskStack:
    """The cQP's per-end-effector arrays, stacked, and each end-effector's current task.

    Args:
        rows_per_ee: the number of two-sided cQP rows of each end-effector's block (its
            largest contact model's; a task with fewer rows leaves the rest unbounded).

    Arrays the cQP reads (:class:`~wbc_bench.wbc.qp.WrenchDistributionQP`): ``A``, ``lb``,
    ``ub`` (the rows lb <= A F <= ub of all blocks), ``W`` (diagonal of the weights),
    ``F_def``, ``F_ref`` (6 psi), ``rows_on`` (whose rows are active). Inputs a controller
    sets (views of the packed arrays the kernel reads): ``F_def_sup``, ``F_def_int``
    (psi, 6: the default wrenches in the contact frames), ``F_ff``/``has_ff`` (feedforward
    wrenches, world-aligned), ``Vd``/``has_vd`` (tracked setpoint twists), ``Xd``/``Rd``
    (the compliance setpoints); :meth:`assign` packs a task (``code``, ``n_rows``,
    ``def_sup``, ``W_task``, its rows and compliance), :meth:`fade` the fader's override
    (``fading``, ``W_fade``, ``F_fade``).
    """

    #: the packed arrays' named views (rebound after unpickling)
    _VIEWS = ("code", "n_rows", "def_sup", "fading", "has_ff", "has_vd", "W_task", "W_fade", "F_fade", "F_def_sup",
              "F_def_int", "F_ff", "Vd")

    def __init__(self, rows_per_ee: Sequence[int]) -> None:
        psi = len(rows_per_ee)
        self.psi = psi
        self.row_off = np.r_[0, np.cumsum(rows_per_ee)].astype(np.int64)
        nr = int(self.row_off[-1])
        self.A, self.lb, self.ub = np.zeros((nr, 6)), np.full(nr, -np.inf), np.zeros(nr)
        self.rows_loc = np.zeros((nr, 8))  # each task's local rows: A (6 columns), lb, ub
        self.rows_loc[:, 6], self.rows_loc[:, 7] = -np.inf, np.inf
        self.rows_on = np.zeros(psi, dtype=bool)
        self.p = np.zeros((psi, 13))  # the compliance's packed diagonal gains and tr(K_co)
        self.flags = np.zeros((6, psi), dtype=np.int64)  # code, n_rows, def_sup, fading, has_ff, has_vd
        self.weights = np.ones((psi, 18))  # W_task, W_fade, F_fade
        self.weights[:, 12:] = 0.0
        self.wrenches = np.zeros((4, psi, 6))  # F_def_sup, F_def_int, F_ff, Vd
        self.Xd, self.Rd = np.zeros((psi, 3)), np.tile(np.eye(3), (psi, 1, 1))
        self.W, self.F_def, self.F_ref = np.ones(6 * psi), np.zeros(6 * psi), np.zeros(6 * psi)
        self.tasks: list[EndEffectorTask | None] = [None] * psi
        self._bind()

    def _bind(self) -> None:
        f, w, F = self.flags, self.weights, self.wrenches
        self.code, self.n_rows, self.def_sup, self.fading, self.has_ff, self.has_vd = f
        self.W_task, self.W_fade, self.F_fade = w[:, 0:6], w[:, 6:12], w[:, 12:18]
        self.F_def_sup, self.F_def_int, self.F_ff, self.Vd = F
        self._args = ((f, self.rows_on, self.row_off, self.rows_loc, self.p, w, F),
                      (self.Xd, self.Rd, self.A, self.lb, self.ub, self.W, self.F_def, self.F_ref))

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS and k != "_args"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind()  # pickling copies views apart from their base: bind them again

    def assign(self, i: int, task: EndEffectorTask) -> None:
        """Make ``task`` end-effector i's task (packs its parameters)."""
        if task is self.tasks[i]:
            return
        r0, r1 = int(self.row_off[i]), int(self.row_off[i + 1])
        if task.rows is not None:
            A, lb, ub = task.rows._qp_local()
            k = A.shape[0]
            if k > r1 - r0:
                raise ValueError(f"end-effector {i}: {type(task.rows).__name__} has {k} cQP rows, its block {r1 - r0}")
            self.rows_loc[r0:r0 + k, 0:6], self.rows_loc[r0:r0 + k, 6], self.rows_loc[r0:r0 + k, 7] = A, lb, ub
            self.n_rows[i] = k
        cpl = task.compliance
        if cpl is not None:
            self.p[i, :12] = cpl._p_fast
            self.p[i, 12] = cpl._tr_K_co
        self.code[i] = task.code
        self.W_task[i] = task.weight
        self.def_sup[i] = task.support_default
        self.tasks[i] = task

    def fade(self, i: int, weight: np.ndarray | None, F_def_local: np.ndarray | None = None) -> None:
        """Override end-effector i's weight and default wrench (contact frame) for this
        tick (the fader of 6.7.3); ``weight=None`` ends the override."""
        if weight is None:
            self.fading[i] = False
            return
        self.fading[i] = True
        self.W_fade[i] = weight
        self.F_fade[i] = F_def_local

    def evaluate(self, frame_rot: np.ndarray, frame_pos: np.ndarray, frame_vel: np.ndarray, carry: bool,
                 v_cd: np.ndarray, x_cd: np.ndarray) -> float:
        """Fill every block for this tick from the task frames' poses (psi, 3, 3), (psi,
        3) and stacked twists (6 psi); ``carry``: the interaction setpoints ride with the
        CoM setpoint moving with ``v_cd`` at ``x_cd``. Returns the potential of the
        interaction and edge compliances."""
        a = self._args
        return task_blocks_kernel(*a[0], carry, v_cd, x_cd, frame_rot, frame_pos, frame_vel, *a[1])
