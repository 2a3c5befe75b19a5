"""Linear contact models ``A F <= b`` (thesis Section 3.4) and Caron's contact wrench cone.

A contact model restricts the wrench ``^iF_i = (f_x, f_y, f_z, tau_x, tau_y, tau_z)``
[N, N m] that the environment exerts on the robot at the origin of the contact
frame T_i, expressed in T_i (z-axis normal to the surface, pointing into the
robot; x-axis to the front of a foot).  Each model has a fixed number of rows
``n_rows`` so the wrench-distribution QP has a fixed size.

Sign convention (the one of thesis (3.8) and (3.29)): a normal force ``f_z`` at
the point ``(p_x, p_y, 0)`` of the contact plane produces ``tau_x = +p_y f_z`` and
``tau_y = -p_x f_z`` about the frame origin, so the CoP is
``p_x = -tau_y / f_z``, ``p_y = +tau_x / f_z``.  The thesis' (3.31)/(3.36) print
the opposite signs (``p_x = +tau_y / f_z``, ``p_y = -tau_x / f_z``) while its
rotational-friction rows (3.38)-(3.41) use (3.29); the rows below follow (3.29)
throughout (see :class:`RectangularContact`).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wbc_bench.jit import kernel
from wbc_bench.wbc.spatial import adjoint_world, exp_so3

if TYPE_CHECKING:
    from wbc_bench.wbc.robot_spec import ContactFrame

__all__ = [
    "ContactModel",
    "RectangularContact",
    "PointContact",
    "ToeOffContact",
    "toe_off_frame",
    "toe_off_sole_pose",
    "CaronCWC",
    "CONTACT_MODELS",
    "make_contact_model",
    "world_qp_rows_kernel",
    "contact_model_for",
]

Array = NDArray[np.float64]


def _check_range(lo: float, hi: float, name: str) -> None:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{name}: bounds must be finite, got ({lo}, {hi})")
    if not lo < hi:
        raise ValueError(f"{name}: need {name}_min < {name}_max, got ({lo}, {hi})")


def _check_mu(mu: float) -> None:
    if not (math.isfinite(mu) and mu > 0.0):
        raise ValueError(f"mu must be a finite positive friction coefficient, got {mu}")


def _check_f_min(f_min: float) -> None:
    if not (math.isfinite(f_min) and f_min >= 0.0):
        raise ValueError(f"f_min must be finite and >= 0 [N], got {f_min}")


@kernel
def world_qp_rows_kernel(A, lb, ub, R, A_out, lb_out, ub_out):  # pragma: no cover - compiled
    """``A_out = [A_f R^T, A_tau R^T]``, ``lb_out = lb``, ``ub_out = ub``."""
    for r in range(A.shape[0]):
        for j in range(3):
            A_out[r, j] = A[r, 0] * R[j, 0] + A[r, 1] * R[j, 1] + A[r, 2] * R[j, 2]
            A_out[r, 3 + j] = A[r, 3] * R[j, 0] + A[r, 4] * R[j, 1] + A[r, 5] * R[j, 2]
        lb_out[r] = lb[r]
        ub_out[r] = ub[r]


def _contact_from_params(cls: type, params: dict[str, Any]) -> "ContactModel":
    """A contact model from its constructor's parameters (how :class:`ContactModel` unpickles)."""
    return cls(**params)


class ContactModel(ABC):
    """Polyhedral contact model ``A ^iF <= b`` with a fixed number of rows.

    Subclasses build ``A`` (n_rows, 6) and ``b`` (n_rows,) once in
    ``__init__`` via :meth:`_set_rows`; all queries reuse them.
    """

    n_rows: int

    def _set_rows(self, A: Array, b: Array) -> None:
        A = np.ascontiguousarray(A, dtype=float)
        b = np.ascontiguousarray(b, dtype=float)
        assert A.shape == (self.n_rows, 6) and b.shape == (self.n_rows,)
        self._A = A
        self._b = b
        self._row_norm = np.linalg.norm(A, axis=1)
        for arr in (self._A, self._b, self._row_norm):
            arr.flags.writeable = False
        self._scratch = np.empty(self.n_rows)

    @abstractmethod
    def __init__(self) -> None: ...

    def local_rows(self) -> tuple[Array, Array]:
        """``(A, b)`` acting on the wrench in the contact frame (read-only views)."""
        return self._A, self._b

    def world_rows(
        self, R: ArrayLike, A_out: Array | None = None, b_out: Array | None = None
    ) -> tuple[Array, Array]:
        """Rows acting on the world-aligned wrench at the contact-frame origin.

        ``^iF = diag(R^T, R^T) F`` with ``R`` the orientation of T_i in the world,
        so ``A_world = A diag(R^T, R^T) = [A_f R^T, A_tau R^T]`` and ``b`` is
        unchanged.  To act on a wrench given at another point ``x`` use
        ``A_world @ Ad(I, x_i - x)^T`` (thesis Section 3.6).

        Args:
            R: (3, 3) rotation of the contact frame.
            A_out: optional (n_rows, 6) array to write into.
            b_out: optional (n_rows,) array to write into.
        """
        R = np.asarray(R)
        if A_out is None:
            A_out = np.empty((self.n_rows, 6))
        if b_out is None:
            b_out = np.empty(self.n_rows)
        np.matmul(self._A[:, :3], R.T, out=A_out[:, :3])
        np.matmul(self._A[:, 3:], R.T, out=A_out[:, 3:])
        b_out[:] = self._b
        return A_out, b_out

    # ---- the rows as the wrench-distribution QP takes them: lb <= A F <= ub
    @property
    def n_qp_rows(self) -> int:
        """Rows of :meth:`world_qp_rows` (fewer than ``n_rows`` where pairs of opposite
        inequalities become one two-sided row)."""
        return self._qp_local()[0].shape[0]

    def _qp_local(self) -> tuple[Array, Array, Array]:
        """(A, lb, ub) in the contact frame; default: the one-sided rows, lb = -inf."""
        if not hasattr(self, "_qp_rows_local"):
            self._qp_rows_local = (self._A, np.full(self.n_rows, -np.inf), self._b)
        return self._qp_rows_local

    def world_qp_rows(self, R: ArrayLike, A_out: Array, lb_out: Array, ub_out: Array) -> None:
        """The same polyhedron as :meth:`world_rows`, as two-sided rows ``lb <= A F <= ub``
        on the world-aligned wrench (written into the given arrays). Active-set QP
        solvers cycle or report infeasibility when an equality is given as two opposite
        inequalities (point contact 3.44: measured 18 % failed solves with daqp, 98 %
        with quadprog on random problems); a two-sided row with lb = ub is an equality."""
        A, lb, ub = self._qp_local()
        world_qp_rows_kernel(A, lb, ub, np.asarray(R, dtype=float), A_out, lb_out, ub_out)

    def contains(self, F_local: ArrayLike, tol: float = 1e-9) -> bool:
        """True if ``A F <= b + tol`` row by row (``F`` in the contact frame, ``tol`` [N]).

        :meth:`contains` and :meth:`margin` share a scratch buffer (not thread-safe).
        """
        s = np.matmul(self._A, np.asarray(F_local, dtype=float), out=self._scratch)
        return bool(np.all(s <= self._b + tol))

    def margin(self, F_local: ArrayLike) -> float:
        """Contact-wrench margin: ``min_k (b_k - A_k F) / ||A_k||_2``.

        Each row is scaled to unit Euclidean norm, so for a wrench inside the
        polyhedron the margin is the Euclidean distance [N, with N m counted
        like N] from ``F`` to the nearest constraint hyperplane; it is
        positive inside, zero on the boundary and negative outside (then it is
        minus the largest normalised violation, a lower bound on the distance
        to the set).  Invariant under :meth:`world_rows` rotations.
        """
        s = np.matmul(self._A, np.asarray(F_local, dtype=float), out=self._scratch)
        np.subtract(self._b, s, out=s)
        np.divide(s, self._row_norm, out=s)
        return float(s.min())

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self._params().items())
        return f"{type(self).__name__}({params})"

    def _params(self) -> dict[str, Any]:
        return {}

    def __reduce_ex__(self, protocol: Any) -> Any:
        """Pickled as its constructor's parameters (:meth:`_params`), rebuilt by the
        constructor into the same rows: a few floats instead of its arrays, which keeps
        handing contacts to the helper process (:mod:`wbc_bench.wbc.feasibility.background`)
        cheap inside a control tick. A subclass without ``_params`` pickles its state."""
        if type(self)._params is ContactModel._params:
            return super().__reduce_ex__(protocol)
        return _contact_from_params, (type(self), self._params())


class RectangularContact(ContactModel):
    """Flat rectangular contact with rotational friction, thesis (3.42); 11 rows.

    Rows (0-based), with ``mt = mu / sqrt(2)`` (pyramid inscribed in the
    Coulomb cone, Fig. 3.6) and the CoP sign of (3.29) (module docstring)::

        0  -f_z                                  <= -f_min   unilaterality (3.34)
        1  px_min f_z + tau_y                     <= 0        CoP x >= px_min (3.36)
        2  -px_max f_z - tau_y                    <= 0        CoP x <= px_max
        3  py_min f_z - tau_x                     <= 0        CoP y >= py_min
        4  -py_max f_z + tau_x                    <= 0        CoP y <= py_max
        5   f_x - mt f_z                          <= 0        trans. friction x (3.37)
        6  -f_x - mt f_z                          <= 0
        7  -px_min f_y + mt px_min f_z + mt tau_y + tau_z <= 0   rot. friction,
        8   px_min f_y + mt px_min f_z + mt tau_y - tau_z <= 0   back pyramid (3.41)
        9   px_max f_y - mt px_max f_z - mt tau_y - tau_z <= 0   rot. friction,
        10 -px_max f_y - mt px_max f_z - mt tau_y + tau_z <= 0   front pyramid (3.41)

    Rows 5-10 are printed (3.42) verbatim.  Rows 1-4 differ from the printed
    (3.42) in the sign of the torque entries (which follow (3.36)) and the
    printed rows 3-4 carry the tau_x coefficient in the tau_y column (a typo).
    With the printed signs, rows 1-2 and rows 7-10 (whose pairwise sums imply
    ``px_min <= -tau_y/f_z <= px_max``) together would shrink the CoP range to
    ``[max(px_min, -px_max), min(px_max, -px_min)]`` for an off-centre frame
    (``[-0.08, 0.08]`` for ``[-0.08, 0.13]``); for a symmetric rectangle both
    sign choices give the same rows, only the pairs swap places.  Here rows 1-2 are implied by 7-10
    and kept only for the fixed layout of (3.42).

    The rotational friction model places two friction pyramids at
    ``(px_min, 0)`` and ``(px_max, 0)`` (Fig. 3.7b); it assumes the contact is
    longer than wide and neglects the width, so it is *not* always inside
    Caron's exact CWC: the yaw torque of the tangential force at a lateral
    CoP, ``-p_y f_x``, is missing.  The excess is at most
    ``mt max(|py_min|, |py_max|) f_z`` [N m]; every (3.42) wrench with
    ``tau_z -= p_y f_x`` (``p_y = tau_x / f_z``) lies in :class:`CaronCWC`.

    Args:
        px_min, px_max: contact extent along x [m] in the contact frame.
        py_min, py_max: extent along y [m]; must include 0 (the pyramids of
            Fig. 3.7b sit on the x-axis of the contact frame).
        mu: Coulomb friction coefficient mu_trans (> 0).
        f_min: minimum normal force f_z^min [N] (>= 0).
    """

    n_rows = 11

    def __init__(
        self,
        px_min: float,
        px_max: float,
        py_min: float,
        py_max: float,
        mu: float,
        f_min: float = 0.0,
    ) -> None:
        px_min, px_max, py_min, py_max = map(float, (px_min, px_max, py_min, py_max))
        mu, f_min = float(mu), float(f_min)
        _check_range(px_min, px_max, "px")
        _check_range(py_min, py_max, "py")
        if not py_min <= 0.0 <= py_max:
            raise ValueError(
                f"py range ({py_min}, {py_max}) must contain 0: the friction pyramids "
                "of (3.41) lie on the x-axis of the contact frame"
            )
        _check_mu(mu)
        _check_f_min(f_min)
        self.px_min, self.px_max, self.py_min, self.py_max = px_min, px_max, py_min, py_max
        self.mu, self.f_min = mu, f_min
        self.mu_tilde = mu / math.sqrt(2.0)
        mt = self.mu_tilde
        A = np.array(
            [
                # f_x     f_y           f_z     tau_x  tau_y  tau_z
                [0.0, 0.0, -1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, px_min, 0.0, 1.0, 0.0],
                [0.0, 0.0, -px_max, 0.0, -1.0, 0.0],
                [0.0, 0.0, py_min, -1.0, 0.0, 0.0],
                [0.0, 0.0, -py_max, 1.0, 0.0, 0.0],
                [1.0, 0.0, -mt, 0.0, 0.0, 0.0],
                [-1.0, 0.0, -mt, 0.0, 0.0, 0.0],
                [0.0, -px_min, mt * px_min, 0.0, mt, 1.0],
                [0.0, px_min, mt * px_min, 0.0, mt, -1.0],
                [0.0, px_max, -mt * px_max, 0.0, -mt, -1.0],
                [0.0, -px_max, -mt * px_max, 0.0, -mt, 1.0],
            ]
        )
        b = np.zeros(11)
        b[0] = -f_min
        self._set_rows(A, b)

    def _params(self) -> dict[str, Any]:
        return dict(px_min=self.px_min, px_max=self.px_max, py_min=self.py_min,
                    py_max=self.py_max, mu=self.mu, f_min=self.f_min)


class PointContact(ContactModel):
    """Unilateral point contact with fixed orientation, thesis (3.44); 11 rows.

    Row 0: ``-f_z <= -f_min``; rows 1-10: ``+-f_x, +-f_y, +-tau_x, +-tau_y,
    +-tau_z <= 0`` (in that order, ``+`` first), i.e. only a normal force.

    Args:
        f_min: minimum normal force [N] (>= 0).
    """

    n_rows = 11

    def __init__(self, f_min: float = 0.0) -> None:
        f_min = float(f_min)
        _check_f_min(f_min)
        self.f_min = f_min
        A = np.zeros((11, 6))
        A[0, 2] = -1.0
        for k, j in enumerate((0, 1, 3, 4, 5)):
            A[1 + 2 * k, j] = 1.0
            A[2 + 2 * k, j] = -1.0
        b = np.zeros(11)
        b[0] = -f_min
        self._set_rows(A, b)
        # QP form: f_z in [f_min, inf), f_x = f_y = tau = 0 as five equality rows
        A2 = np.zeros((6, 6))
        A2[0, 2] = 1.0
        for k, j in enumerate((0, 1, 3, 4, 5)):
            A2[1 + k, j] = 1.0
        lb2 = np.zeros(6)
        lb2[0] = f_min
        ub2 = np.zeros(6)
        ub2[0] = np.inf
        for arr in (A2, lb2, ub2):
            arr.flags.writeable = False
        self._qp_rows_local = (A2, lb2, ub2)

    def _params(self) -> dict[str, Any]:
        return dict(f_min=self.f_min)


class ToeOffContact(ContactModel):
    """Edge contact of a foot in toe-off (thesis 9.1.2, Fig. 9.6b), as a point contact.

    The thesis models the front edge of an inclined foot as a point contact (3.4.3) of
    which only the translational z-direction belongs to the balancing task; the other
    five DoFs are interaction DoFs under a Cartesian compliance (the controller gives
    them their weights and references). The rows bound only what the edge transmits::

        0  -f_z            <= -f_min   unilaterality (3.34)
        1   f_x - mt f_z   <= 0        translational friction (3.37), mt = mu / sqrt(2)
        2  -f_x - mt f_z   <= 0
        3   f_y - mt f_z   <= 0
        4  -f_y - mt f_z   <= 0

    Args:
        mu: Coulomb friction coefficient (> 0).
        f_min: minimum normal force [N] (>= 0).
    """

    n_rows = 5

    def __init__(self, mu: float, f_min: float = 0.0) -> None:
        mu, f_min = float(mu), float(f_min)
        _check_mu(mu)
        _check_f_min(f_min)
        self.mu, self.f_min = mu, f_min
        self.mu_tilde = mt = mu / math.sqrt(2.0)
        A = np.zeros((5, 6))
        A[0, 2] = -1.0
        A[1, 0], A[2, 0], A[3, 1], A[4, 1] = 1.0, -1.0, 1.0, -1.0
        A[1:5, 2] = -mt
        b = np.zeros(5)
        b[0] = -f_min
        self._set_rows(A, b)

    def _params(self) -> dict[str, Any]:
        return dict(mu=self.mu, f_min=self.f_min)


def toe_off_frame(px_max: float, angle: float) -> tuple[Array, Array]:
    """The moved task frame of a foot in toe-off (9.1.2, Fig. 9.6b): the offset d_toe =
    (px_max, 0, 0) to the front edge of the sole and the rotation R_off = R_y(beta_toe),
    beta_toe = -angle (sole frame -> moved frame; its z axis perpendicular to the floor)."""
    return np.array([float(px_max), 0.0, 0.0]), exp_so3((0.0, -float(angle), 0.0))


def toe_off_sole_pose(edge_pos: ArrayLike, R_flat: ArrayLike, angle: float, px_max: float) -> tuple[Array, Array]:
    """Sole-frame pose of a foot rolled by ``angle`` (rad, heel up) about its front edge,
    the edge at ``edge_pos`` and the flat sole orientation ``R_flat`` (the inverse of
    :func:`toe_off_frame`): R_sole = R_flat R_off^T, x_sole = x_edge - R_sole d_toe."""
    d, R_off = toe_off_frame(px_max, angle)
    R = np.asarray(R_flat, float) @ R_off.T
    return np.asarray(edge_pos, float) - R @ d, R


def caron_cwc_rows(X: float, Y: float, mu: float) -> Array:
    """The 16 rows ``A`` (``A w <= 0``) of Caron et al. (ICRA 2015) for a centred rectangle.

    Rectangle ``[-X, X] x [-Y, Y]`` (half-sizes [m]) centred at the frame
    origin, exact friction pyramid ``|f_x|, |f_y| <= mu f_z`` at each corner::

        0-1   |f_x| <= mu f_z            2-3   |f_y| <= mu f_z
        4-5   |tau_x| <= Y f_z           6-7   |tau_y| <= X f_z
        8-11  tau_z >= -mu (X+Y) f_z + |Y f_x - mu tau_x| + |X f_y - mu tau_y|
        12-15 tau_z <= +mu (X+Y) f_z - |Y f_x + mu tau_x| - |X f_y + mu tau_y|

    (each absolute value pair expanded over the sign pairs (+,+), (+,-), (-,+),
    (-,-)).  The torque is ``sum_j c_j x f_j`` about the centre, the same sign
    convention as :class:`RectangularContact`.
    """
    A = np.zeros((16, 6))
    r = 0
    for j, lever in ((0, mu), (1, mu)):  # friction
        for s in (1.0, -1.0):
            A[r, j] = s
            A[r, 2] = -lever
            r += 1
    for j, lever in ((3, Y), (4, X)):  # CoP
        for s in (1.0, -1.0):
            A[r, j] = s
            A[r, 2] = -lever
            r += 1
    for sz in (-1.0, 1.0):  # tau_z lower (sz=-1), upper (sz=+1) bound
        for s1 in (1.0, -1.0):
            for s2 in (1.0, -1.0):
                # sz*tau_z + s1*(Y f_x + sz mu tau_x) + s2*(X f_y + sz mu tau_y) <= mu (X+Y) f_z
                A[r] = (s1 * Y, s2 * X, -mu * (X + Y), s1 * sz * mu, s2 * sz * mu, sz)
                r += 1
    return A


class CaronCWC(ContactModel):
    """Exact contact wrench cone of a rectangle (Caron, Pham, Nakamura, ICRA 2015); 17 rows.

    The set of wrenches generated by forces at the 4 corners, each inside the
    friction pyramid ``|f_x|, |f_y| <= mu f_z`` (exact pyramid, no 1/sqrt(2)).
    Caron's closed form (:func:`caron_cwc_rows`, 16 rows) holds about the
    rectangle centre ``c = ((px_min+px_max)/2, (py_min+py_max)/2, 0)``; for an
    off-centre contact frame the rows are mapped with the wrench shift (3.8):
    ``F_c = Ad(I, c)^T F``, so ``A = A_c Ad(I, c)^T``.

    Rows: 0 is the unilaterality ``-f_z <= -f_min`` (redundant for
    ``f_min = 0``, kept for the fixed layout); rows 1-16 are Caron's rows in
    the order of :func:`caron_cwc_rows`.

    Args:
        px_min, px_max, py_min, py_max: rectangle [m] in the contact frame.
        mu: Coulomb friction coefficient (> 0).
        f_min: minimum normal force [N] (>= 0).
    """

    n_rows = 17

    def __init__(
        self,
        px_min: float,
        px_max: float,
        py_min: float,
        py_max: float,
        mu: float,
        f_min: float = 0.0,
    ) -> None:
        px_min, px_max, py_min, py_max = map(float, (px_min, px_max, py_min, py_max))
        mu, f_min = float(mu), float(f_min)
        _check_range(px_min, px_max, "px")
        _check_range(py_min, py_max, "py")
        _check_mu(mu)
        _check_f_min(f_min)
        self.px_min, self.px_max, self.py_min, self.py_max = px_min, px_max, py_min, py_max
        self.mu, self.f_min = mu, f_min
        X = 0.5 * (px_max - px_min)
        Y = 0.5 * (py_max - py_min)
        self.center = np.array([0.5 * (px_max + px_min), 0.5 * (py_max + py_min), 0.0])
        A = np.zeros((17, 6))
        A[0, 2] = -1.0
        A[1:] = caron_cwc_rows(X, Y, mu) @ adjoint_world(self.center).T
        b = np.zeros(17)
        b[0] = -f_min
        self._set_rows(A, b)

    def corners(self) -> Array:
        """The 4 corner points (4, 3) [m] in the contact frame."""
        return np.array(
            [[x, y, 0.0] for x in (self.px_min, self.px_max) for y in (self.py_min, self.py_max)]
        )

    def _params(self) -> dict[str, Any]:
        return dict(px_min=self.px_min, px_max=self.px_max, py_min=self.py_min,
                    py_max=self.py_max, mu=self.mu, f_min=self.f_min)


CONTACT_MODELS: dict[str, type[ContactModel]] = {
    "rectangular": RectangularContact,
    "point": PointContact,
    "caron_cwc": CaronCWC,
    "toe_off": ToeOffContact,
}


def make_contact_model(kind: str, **params: Any) -> ContactModel:
    """Build a contact model by name: ``"rectangular"``, ``"point"``, ``"caron_cwc"`` or ``"toe_off"``."""
    try:
        cls = CONTACT_MODELS[kind]
    except KeyError:
        raise ValueError(
            f"unknown contact model kind {kind!r}; choose one of {sorted(CONTACT_MODELS)}"
        ) from None
    return cls(**params)


def contact_model_for(frame: "ContactFrame", f_min: float | None = None, cop_margin: float = 0.0) -> ContactModel:
    """The thesis contact model (3.42 rectangular, 3.44 point) of a contact frame; a
    rectangle's CoP bounds shrink by ``cop_margin`` (m) on each side."""
    fm = frame.f_min if f_min is None else f_min
    if frame.kind == "rectangular":
        m = float(cop_margin)
        return RectangularContact(frame.px[0] + m, frame.px[1] - m, frame.py[0] + m, frame.py[1] - m, frame.mu, fm)
    if frame.kind == "point":
        return PointContact(fm)
    raise ValueError(f"contact frame {frame.name!r}: unknown kind {frame.kind!r}")
