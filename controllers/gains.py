"""The parameters of MCB and its variants (thesis Table 6.1 and the compliances of ch. 4, 6.2, 6.7.1, 9.1.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc_bench.wbc.qp import QP_WEIGHTS

__all__ = ["MCBGains", "damping_for"]


def damping_for(K: np.ndarray, m: float, zeta: float) -> np.ndarray:
    """Damping 2 zeta sqrt(K m) of a spring K on a mass (or inertia) m with ratio zeta."""
    return 2.0 * zeta * np.sqrt(np.asarray(K, float) * m)


@dataclass
class MCBGains:
    """Compliance, null-space and cQP parameters of MCB (SI units).

    Stiffnesses are diagonal (world frame "W" for the CoM; "D" for end-effectors);
    damping follows from the damping ratio ``zeta`` with the robot mass (translation)
    and ``hip_inertia`` (rotation) unless given. Weights: diagonal of Q_c, Q_int, Q_sup
    (force and torque entries), Table 6.1: Q_c >> Q_int >> Q_sup.
    """

    com_K: tuple[float, float, float] = (2000.0, 2000.0, 3000.0)  # N/m
    hip_K: tuple[float, float, float] = (400.0, 400.0, 200.0)  # Nm/rad
    zeta: float = 0.7
    hip_inertia: float = 6.0  # kg m^2, for the hip damping
    int_K: tuple[float, float] = (300.0, 20.0)  # N/m, Nm/rad
    int_D: tuple[float, float] = (30.0, 1.0)  # Ns/m, Nms/rad
    sup_K: tuple[float, float] = (1000.0, 20.0)  # support compliance (6.107)
    sup_D: tuple[float, float] = (20.0, 0.5)
    toe_K: tuple[float, float] = (300.0, 150.0)  # edge / toe-off: the five interaction DoFs (9.1.2)
    toe_D: tuple[float, float] = (30.0, 4.0)
    pose_K: float = 30.0  # Nm/rad, null space (6.33)
    pose_D: float = 3.0  # Nms/rad
    Q_c: tuple[float, float] = QP_WEIGHTS["Q_c"]
    Q_int: tuple[float, float] = QP_WEIGHTS["Q_int"]
    Q_sup: tuple[float, float] = QP_WEIGHTS["Q_sup"]
    null_damping: float = 1e-6  # damping of the projector's inverse
