"""Physical quantities of a MuJoCo scene with the robot, by name lookup.

One helper (STYLE.md #4) used by the env's ``info``, by rewards and by scorers, so that
no quantity is computed twice in two ways: CoM position/velocity, base pose, the
measured contact wrench at each contact frame and its CoP, and the fall check.

Contact wrenches are taken from MuJoCo's ``cfrc_ext`` (all contact and applied forces
on the contact frame's body, in MuJoCo's com-based coordinates at the robot's subtree
CoM) and shifted to the contact frame's origin, in the thesis' convention (3.2, 6.1.1):
``F = (f, tau)``, world-aligned at the frame origin, the wrench the environment exerts
on the robot (ground reaction). They must be read right after the constraint forces
were computed (``mj_step2``), before the kinematics are advanced (``mj_step1``).
"""

from __future__ import annotations

from typing import Sequence

import mujoco
import numpy as np

from wbc_bench.jit import kernel
from wbc_bench.wbc.robot_spec import ContactFrame
from wbc_bench.wbc.spatial import shift_wrench_kernel

__all__ = ["PhysicsQuantities", "any_bad_contact_pair", "contact_wrenches_kernel", "local_wrenches_and_cop_kernel"]


@kernel
def contact_wrenches_kernel(cfrc_ext, frame_body, com, site_xpos, frame_site, out):  # pragma: no cover
    """out[i] = (f, tau_c + (c - x_i) x f) from cfrc_ext = (tau_c, f) of each frame's body
    (the wrench at the body's subtree CoM c shifted to the frame's site x_i, 3.8)."""
    F = np.empty(6)
    for i in range(frame_body.shape[0]):
        b = frame_body[i]
        F[0], F[1], F[2] = cfrc_ext[b, 3], cfrc_ext[b, 4], cfrc_ext[b, 5]
        F[3], F[4], F[5] = cfrc_ext[b, 0], cfrc_ext[b, 1], cfrc_ext[b, 2]
        shift_wrench_kernel(F, com, site_xpos[frame_site[i]], out[i])


@kernel
def local_wrenches_and_cop_kernel(W, site_xmat, frame_site, f_threshold, local, cop):  # pragma: no cover
    """Wrenches rotated into the contact frames (diag(R^T, R^T) W) and their CoP
    (p_x = -tau_y / f_z, p_y = tau_x / f_z; 0 where f_z < f_threshold)."""
    for i in range(W.shape[0]):
        s = frame_site[i]
        for j in range(3):  # R^T w: column j of R (site_xmat is row-major R)
            local[i, j] = site_xmat[s, j] * W[i, 0] + site_xmat[s, 3 + j] * W[i, 1] + site_xmat[s, 6 + j] * W[i, 2]
            local[i, 3 + j] = site_xmat[s, j] * W[i, 3] + site_xmat[s, 3 + j] * W[i, 4] + site_xmat[s, 6 + j] * W[i, 5]
        fz = local[i, 2]
        if fz >= f_threshold:
            cop[i, 0] = -local[i, 4] / fz
            cop[i, 1] = local[i, 3] / fz
        else:
            cop[i, 0] = 0.0
            cop[i, 1] = 0.0


@kernel
def any_bad_contact_pair(geom, bad):  # pragma: no cover - compiled
    """True if a contact's geom pair (rows of ``geom``) is marked in the table ``bad``."""
    for k in range(geom.shape[0]):
        if bad[geom[k, 0], geom[k, 1]]:
            return True
    return False


class PhysicsQuantities:
    """Name-resolved views on ``MjData`` for one robot in a scene.

    Args:
        model, data: the MuJoCo model and data of the scene.
        contact_frames: frames whose measured contact wrench is reported.
        root_body: the robot's floating base body.
        allowed_contact_geoms: robot geoms that may touch the ground (others -> fall).
        fall_height: the robot has fallen if the base is below this height (m) above
            its initial height minus its stand height, see :meth:`fallen`.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        contact_frames: Sequence[ContactFrame],
        root_body: str = "pelvis",
        allowed_contact_geoms: Sequence[str] = (),
        fall_height: float = 0.55,
    ) -> None:
        self.m, self.d = model, data
        self.frames = tuple(contact_frames)
        self.root = model.body(root_body).id
        self.frame_site = np.array([model.site(f.site).id for f in self.frames], dtype=np.int64)
        self.frame_body = np.array([model.body(f.body).id for f in self.frames], dtype=np.int64)
        self.fall_height = float(fall_height)
        # robot geoms: those in the subtree of the root body
        robot_bodies = np.zeros(model.nbody, dtype=bool)
        for b in range(model.nbody):
            r = b
            while r > 0 and r != self.root:
                r = model.body_parentid[r]
            robot_bodies[b] = r == self.root
        self.robot_geom = robot_bodies[model.geom_bodyid]
        allowed = np.zeros(model.ngeom, dtype=bool)
        for g in allowed_contact_geoms:
            allowed[model.geom(g).id] = True
        self.forbidden_geom = self.robot_geom & ~allowed
        # "ground": static geoms of the world body and of bodies welded to it (mocap
        # platforms are not ground: they move)
        self.ground_geom = (model.geom_bodyid == 0)
        self._update_bad_pairs()
        k = len(self.frames)
        self._buf6 = np.zeros((k, 6))
        # hot-path views on MjData (they alias its buffers for the data's lifetime)
        self._cfrc_ext = data.cfrc_ext
        self._subtree_com = data.subtree_com
        self._site_xpos = data.site_xpos
        self._site_xmat = data.site_xmat

    def _update_bad_pairs(self) -> None:
        """(ngeom, ngeom) table: True for (forbidden robot geom, ground geom) pairs."""
        f, g = self.forbidden_geom, self.ground_geom
        self._bad_pair = np.outer(f, g) | np.outer(g, f)

    def set_ground_geoms(self, mask: np.ndarray) -> None:
        """Replace the set of geoms that count as ground for the fall check (e.g. add
        moving platforms or deformable mats)."""
        self.ground_geom = np.asarray(mask, dtype=bool).copy()
        self._update_bad_pairs()

    # ------------------------------------------------------------------ state
    def com_pos(self) -> np.ndarray:
        """Robot CoM position (m), world frame."""
        return self.d.subtree_com[self.root].copy()

    def base_pos(self) -> np.ndarray:
        return self.d.xpos[self.root].copy()

    def base_quat(self) -> np.ndarray:
        """Base orientation quaternion (w, x, y, z)."""
        return self.d.xquat[self.root].copy()

    def frame_pos(self) -> np.ndarray:
        """(k, 3) positions of the contact frames."""
        return self._site_xpos.take(self.frame_site, axis=0)

    # --------------------------------------------------------------- contacts
    def contact_wrenches(self, out: np.ndarray | None = None) -> np.ndarray:
        """(k, 6) measured wrench (f, tau) at each contact frame, world-aligned.

        Valid right after ``mj_step2``/``mj_forward`` (cfrc_ext and the kinematics of the
        same instant). Includes every external force on the frame's body. The torque is
        shifted from the subtree CoM c to the frame origin x_i: tau_i = tau_c + (c - x_i)
        x f. Elementwise numpy on preallocated buffers: this runs once per env step.
        """
        out = self._buf6 if out is None else out
        contact_wrenches_kernel(self._cfrc_ext, self.frame_body, self._subtree_com[self.root], self._site_xpos,
                          self.frame_site, out)
        return out

    def local_wrenches(self, W: np.ndarray) -> np.ndarray:
        """Rotate world-aligned wrenches (k, 6) into the contact frames."""
        return self.local_wrenches_and_cop(W)[0]

    def local_wrenches_and_cop(self, W: np.ndarray, f_threshold: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`local_wrenches` of ``W`` and their (k, 2) centre of pressure in each
        contact frame, 0 where f_z < ``f_threshold`` (fresh arrays), in one pass.

        From the definition (3.29)-(3.30) (tau_x = int y sigma, tau_y = -int x sigma):
        p_x = -tau_y / f_z, p_y = tau_x / f_z. (The printed eq. 3.31 has the opposite
        sign, which contradicts 3.29 and 3.38; see ``wbc_bench.wbc.contacts``.)
        """
        k = W.shape[0]
        local, cop = np.empty((k, 6)), np.empty((k, 2))
        local_wrenches_and_cop_kernel(np.ascontiguousarray(W, dtype=float), self._site_xmat, self.frame_site,
                                float(f_threshold), local, cop)
        return local, cop

    def forbidden_contact(self) -> bool:
        """True if a robot geom other than the allowed ones touches the ground."""
        if self.d.ncon == 0:
            return False
        return bool(any_bad_contact_pair(self.d.contact.geom, self._bad_pair))
