"""Contact transitions without torque jumps: the fader of thesis 6.7.3 (Fig. 6.19).

The fixed-size cQP (6.108)-(6.112) assigns an end-effector to the support or the
interaction task only through its parameters: the default wrench F_def_i, the weight Q_i
and whether its contact-model rows are active (b_i finite). The fader moves these
parameters continuously.

Interaction -> support (phases of Fig. 6.19):

1. ramp F_def_i from 0 to (0, 0, f_min, 0, 0, 0) (contact frame), weight Q_int, rows off:
   the compliance presses the end-effector against the surface;
2. switch the contact-model rows on (an insignificant discontinuity, the commanded
   wrench already satisfies them);
3. lower the weight from Q_int to Q_sup (geometric interpolation: the weights span
   decades, Table 6.1), so F_i may leave F_def_i;
4. ramp F_def_i from (0, 0, f_min, 0, 0, 0) to the support default wrench.

Support -> interaction runs the phases backwards (4, 3, 2, 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ContactTransition", "FaderState"]


@dataclass(frozen=True)
class FaderState:
    """Parameters of one end-effector at one instant."""

    F_def_local: np.ndarray  # (6,) default wrench in the contact frame
    weight: np.ndarray  # (6,) diagonal of Q_i
    rows_active: bool  # contact model (6.111) enforced
    support_phase: bool  # True once the weight has started to drop (support compliance)
    done: bool


def _smooth(s: float) -> float:
    """C1 ramp 0 -> 1 (cubic smoothstep), so the torques have no kinks either."""
    s = min(1.0, max(0.0, s))
    return s * s * (3.0 - 2.0 * s)


class ContactTransition:
    """Fader for one end-effector (6.7.3).

    Args:
        to_support: direction of the transition.
        f_min: minimum normal force of the contact model (N).
        w_int, w_sup: (6,) diagonal weights of the interaction and support task.
        F_def_support: (6,) the support default wrench (contact frame) at the end.
        durations: (T_press, T_weight, T_distribute) in seconds for phases 1, 3 and 4.
        start_time: the controller time at which phase 1 (or 4 when releasing) starts.
    """

    def __init__(self, to_support: bool, f_min: float, w_int: np.ndarray, w_sup: np.ndarray,
                 F_def_support: np.ndarray | None = None, durations: tuple[float, float, float] = (0.5, 0.5, 0.5),
                 start_time: float = 0.0) -> None:
        if any(d <= 0 for d in durations):
            raise ValueError(f"durations={durations} must be positive")
        self.to_support = to_support
        self.F_press = np.array([0.0, 0.0, f_min, 0.0, 0.0, 0.0])
        self.F_sup = np.zeros(6) if F_def_support is None else np.asarray(F_def_support, float)
        self.w_int = np.asarray(w_int, float)
        self.w_sup = np.asarray(w_sup, float)
        self.T = tuple(float(d) for d in durations)
        self.t0 = float(start_time)

    @property
    def duration(self) -> float:
        return sum(self.T)

    def _weight(self, s: float) -> np.ndarray:
        # geometric interpolation from w_int (s=0) to w_sup (s=1)
        return self.w_int * (self.w_sup / self.w_int) ** s

    def state(self, t: float) -> FaderState:
        """Parameters at controller time ``t``."""
        T1, T3, T4 = self.T
        tau = t - self.t0
        if not self.to_support:  # run the phases backwards in time
            tau = self.duration - tau
        if tau <= 0.0:
            s = _smooth(tau / T1)
            return FaderState(s * self.F_press, self.w_int.copy(), False, False, not self.to_support)
        if tau < T1:
            return FaderState(_smooth(tau / T1) * self.F_press, self.w_int.copy(), False, False, False)
        if tau < T1 + T3:
            s = _smooth((tau - T1) / T3)
            return FaderState(self.F_press.copy(), self._weight(s), True, True, False)
        if tau < T1 + T3 + T4:
            s = _smooth((tau - T1 - T3) / T4)
            return FaderState((1 - s) * self.F_press + s * self.F_sup, self.w_sup.copy(), True, True, False)
        return FaderState(self.F_sup.copy(), self.w_sup.copy(), True, True, self.to_support)
