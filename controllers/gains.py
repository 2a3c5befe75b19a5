"""The parameters of MCB and its variants (thesis Table 6.1 and the compliances of ch. 4, 6.2, 6.7.1, 9.1.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc_bench.wbc.qp import QP_WEIGHTS

__all__ = ["MCBGains", "damping_for", "gains_for_robot"]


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


def gains_for_robot(robot) -> MCBGains:
    """MCB's parameters for a :class:`~wbc_bench.robots.catalog.Robot`: Table 6.1's (TORO's)
    for the TORO-like robot; for another robot of mass m and nominal CoM height h (above
    the soles), the same values scaled so that every compliance keeps TORO's natural
    frequency: translational stiffness and damping (CoM, interaction, support, edge)
    with m / m_T, rotational ones (hip, interaction, support, edge, the null-space
    posture) and the hip inertia with m h^2 / (m_T h_T^2), the inertia of the body
    about its feet. The cQP weights and ``zeta`` stay.
    """
    from wbc_bench.robots.catalog import get_robot

    ref = get_robot("toro_like")
    if robot.name == ref.name:
        return MCBGains()
    g = MCBGains()
    t = robot.mass / ref.mass
    r = robot.mass * robot.com_height ** 2 / (ref.mass * ref.com_height ** 2)

    def tr(v):  # (translational, rotational) pairs
        return (v[0] * t, v[1] * r)

    return MCBGains(
        com_K=tuple(k * t for k in g.com_K), hip_K=tuple(k * r for k in g.hip_K), zeta=g.zeta,
        hip_inertia=g.hip_inertia * r, int_K=tr(g.int_K), int_D=tr(g.int_D), sup_K=tr(g.sup_K), sup_D=tr(g.sup_D),
        toe_K=tr(g.toe_K), toe_D=tr(g.toe_D), pose_K=g.pose_K * r, pose_D=g.pose_D * r,
        Q_c=g.Q_c, Q_int=g.Q_int, Q_sup=g.Q_sup, null_damping=g.null_damping)
