"""``wbc_bench/CompliantMat-v0``: stance on soft gym mats (EUROBENCH compliant terrain; thesis E3, E6).

What it models
    A pile of gym mats (thesis 6.1.3, footnote 2: three layers of 2 m x 2 m x 8 cm compound
    foam, 20 kg/m^3) lying on the floor; its top surface is at z = ``thickness``. Under
    the feet the foam is a *Pasternak bed of spring-damper tiles*: a grid of ``tile_size`` square columns
    (default 2.5 cm), each a body on a vertical slide joint with the column's
    Kelvin-Voigt stiffness k = E a^2 / h and damping c = eta a^2 / h (E = ``stiffness``,
    eta = ``damping``, h = ``thickness``, a = ``tile_size``), coupled by the foam's shear:
    a spring G_p (N/m) between the deflections of every two edge-adjacent tiles (MuJoCo
    fixed tendons), the discrete form of p = k_w w - G_p laplace(w). G_p follows from the
    foam with Vlasov's two-parameter model of a layer on a rigid floor, G_p = G h / 3 =
    E h / (6 (1 + nu)) (nu = ``poisson_ratio``, 0.2; 2333 N/m at the default), so the
    deflection spreads beyond a sole over lambda = h / sqrt(6 (1 + nu)) = 8.9 cm
    (:func:`spreading_length`); the bed reaches 2 lambda beyond the soles (621 tiles for
    both feet), and only the tiles within 8 cm (toe, heel) / 5 cm (sides) of a sole can
    touch it (one sphere per tile, radius a/2, top at the tile top; ~36 under a sole).
    A foot therefore *sinks* in proportion to its load and *tilts locally*, and the heel,
    toe or an edge lifts off once the CoP leaves the middle of the sole. ``shear=False``
    gives a Winkler bed of independent columns (with ``stiffness=250`` it sinks about as
    far as the default bed, see below). Below the
    tiles lies a rigid bottom (the densified foam, below the tiles' lowest reach at 80 %
    compression); the rest of the mats is rigid (static boxes with the mats' top
    surface) and only matters for falls. Tiles never collide with each other; only the
    soles collide with the tiles (explicit contact pairs: the tiles stay out of
    MuJoCo's broad phase, which otherwise sorts the adjacent tile bodies every step, ~100
    us); a knee or hand falling into the patch reaches its rigid bottom. Tiles, bottom
    and mats count as ground for the fall check.

    Why the shear layer (measured): a Winkler bed underestimates how hard it
    is to roll a narrow sole on a thick layer. Its roll-to-vertical stiffness ratio is
    b^2/12 (7.5e-4 m^2 for the 9.5 cm wide sole); an elastic half-space's is ~5e-3 m^2
    (rocking vs vertical stiffness of a 2.2:1 rectangular footing). On the Winkler bed
    at E = 250 kPa (16 Nm/rad of roll per sole) MCB's feet have a 2.4 Hz in-phase roll
    mode, unstable without joint friction (+-20 deg) and a ~2.5 deg stick-slip limit
    cycle with the 0.3 Nm ankle friction, which MCB-PC's group-motion estimate (6.75)
    reads as CoM motion (~0.9 cm per deg): E6's MCB-PC falls at 13 s and E7's 0.2 J y
    tank empties within 1.5 s. The Pasternak bed at the same static sink has 4.4x the roll and
    2x the pitch stiffness of a sole (static model, ``tests/test_compliant_mat.py``); MCB's
    feet on it stay within 0.55 deg (1.2 deg without joint friction), and the calibrated
    modulus E = 70 kPa lies in the range of real 20 kg/m^3 foam (30-100 kPa), where the
    Winkler bed needs 250 kPa to sink the thesis' 1-4 cm.

    Numerics: a tile moves max(10 g, 0.7 c dt, (k + 8 G_p) dt^2) (:func:`tile_mass`; 27 g
    at the default; the 2.5 cm x 2.5 cm x 24 cm foam column itself weighs 3 g). MuJoCo integrates the joint damping
    implicitly but solves the contacts with the undamped inertia, so a light, strongly
    damped tile (c dt / m >> 1) makes the tile-sole contacts oscillate (measured: a
    20 kg block on 10 g tiles at eta = 15 kPa s vibrates by 1.1 mm peak-to-peak forever,
    and 3 g tiles under the robot make the contact forces chatter by 15-40 N per step;
    both vanish for c dt / m <= 2). The tile-sole contact is a thin soft skin
    (solref :data:`TILE_CONTACT_SOLREF` = (0.01 s, 1), < 0.5 mm deep) in series with the
    column. MuJoCo's default pyramidal friction is used: a sole tilted 6 deg creeps
    < 0.01 mm/s; noslip iterations would double the step cost and make the contact
    forces chatter (measured).

    Why tiles (measured, ``tests/test_compliant_mat.py``): a MuJoCo soft contact
    (solref/solimp) is a constraint whose softness is defined in acceleration units,
    scaled by the effective mass: a foot-sized box sinks 22.6 mm into a plane with
    solref (0.05, 1) whether it weighs 2, 20 or 76 kg (10.3 mm for any load with the
    direct-stiffness form solref = (-30000, -1000)); its four corner contacts do tilt the
    box under a torque, but by 0.25 deg under 5 Nm at 38 kg and 0.13 deg at 76 kg
    (stiffer with more load) — no foam behaves so. The tile bed sinks 4.0 / 7.7 / 14.4
    mm under 10 / 20 / 38.2 kg (nearly linear, as a foam in its linear range; the
    Winkler bed at 250 kPa: 4.4 / 8.7 / 16.4 mm) and a 5 Nm torque tilts a 38 kg block
    on the Winkler bed by its analytic value. MuJoCo flex (FEM) bodies would add 3 DoF
    per node; a patch with the needed 2.5 cm resolution through the 24 cm depth has
    ~1000 nodes (~3000 DoF), too slow at 1 kHz.

    Numerics of the shear springs: tendon springs are integrated explicitly; a tile of
    27 g between four of them (4 G_p = 9.3 kN/m) has omega dt = 0.6 < 2 at the 1 ms step.
    Cost (``benchmarks/bench_envs.py``, MCB standing): mj_step 10.8-11.5x Stand-v0's, the
    Winkler bed's 6.75x (the 381 extra tile bodies, and the 1192 tendons: ~100 us).

    Calibration (default E = 70 kPa, nu = 0.2, h = 0.24 m, eta = 15 kPa s): the standing
    robot sinks 1.8 cm (static, sole sites, under MCB; the level-sole statics of the bed
    for 375 N per foot, both feet: 1.59 cm), a rigid foot-sized block of 38.2 kg sinks
    1.44 cm (the bed's static model: 1.39 cm), one of 20 kg 0.77 cm (:func:`static_sink`,
    tested) — in the 1-4 cm of the thesis' photographs. The damping acts on the columns
    only (the Winkler bed's eta, whose vertical mode under the robot has a damping ratio
    of ~0.7: "dead" landing mats).

    Initial state: the tiles under the soles start pre-compressed to the static sink of
    an even load (half the simulated robot's weight per foot on the mats) and the robot
    starts that much lower (``stance_origin``), so there is no drop at t = 0; the tilt
    that puts each foot's CoP under the CoM settles in the first ~0.5 s.

    Termination: besides the base env's fall rule, a sole tilted by more than
    ``max_foot_tilt`` (default 40 deg) has lost its footing and ends the episode as a
    fall (the soles may otherwise end up 10-20 cm deep in the foam, rolled over, with the
    pelvis still high). So does a sole on the mats with a corner outside the simulated
    patch (``info["foot_off_mat"]``): only the tiles within 8 cm (fore-aft) / 5 cm
    (sideways) of the soles collide (the cost of the bed), beyond them the visual tiles
    would let the foot drop 22 cm to the floor.

Variants (``variant``)
    ``"both_feet"`` (default, E3/E7): both feet on the mats. ``"left_foot"`` (E6): the left
    foot on the mats, the right foot on a rigid pedestal whose top is at the loaded mats'
    height (both soles level in the initial stance). Either may get a kick from the left:
    a force on the torso towards -y of ``kick_impulse`` N s spread over ``kick_duration``
    s from ``kick_time`` (thesis Fig. 6.5).

Reference
    Thesis 6.1.3 Fig. 6.5 (E3: both feet on mats, kick from the left; MCB survives),
    6.4.5 Fig. 6.11 (E6: left foot on mats, right on a pedestal; MCB oscillates with a
    growing amplitude on the hardware — not reproduced here: with the right foot on the
    rigid pedestal MCB stands still on the mats, as it does on the Winkler bed
    (``shear=False``) down to E = 120 kPa and eta = 5 kPa s),
    Fig. 6.12 (E7); EUROBENCH / Torricelli et al. (2015) "compliant terrain" (static
    environment, thesis Fig. 10.1).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    ==================  ========  ==========  =============================================
    name                unit      default     meaning
    ==================  ========  ==========  =============================================
    ``variant``         -         both_feet   ``"both_feet"`` or ``"left_foot"`` (see above)
    ``stiffness``       kPa       70.0        foam compressive modulus E, in [20, 2000]
    ``damping``         kPa s     15.0        foam viscosity eta (Kelvin-Voigt), in [0, 50]
    ``thickness``       m         0.24        mat pile height h, in [0.04, 0.5]
    ``tile_size``       m         0.025       tile edge a, in [0.02, 0.03]
    ``kick_impulse``    N s       0.0         kick from the left (towards -y), in [0, 200]
    ``kick_time``       s         1.0         start of the kick, in [0, episode_seconds)
    ``kick_duration``   s         0.1         duration of the kick, in [0.02, 0.5]
    ``max_foot_tilt``   deg       40.0        sole tilt that ends the episode, in [10, 90]
    ``stance_width``    m         None        lateral distance of the sole sites (None: the
                                              robot's nominal, TORO-like 0.2), in [0.16,
                                              0.40]: both hips abducted, soles level
                                              (:func:`~wbc_bench.envs.stance.stance_width_posture`)
    ``shear``           -         True        the foam's shear layer (Pasternak bed); False:
                                              Winkler bed (independent columns)
    ``poisson_ratio``   -         0.2         foam Poisson ratio nu (G_p, lambda), [0, 0.45]
    ==================  ========  ==========  =============================================

    ``ground_friction`` (inherited) is the friction of the mats and the pedestal.
    ``fall_height`` is measured from the mats' top surface.

Info keys added
    ``mat_sink`` (2,) sink of the left and right sole sites below the mats' unloaded
    top surface (m; the pedestal's foot: below the pedestal top), ``foot_tilt`` (2,)
    angle between each sole's normal and the vertical (rad), ``mat_max_compression``
    (m) largest tile compression, ``kick_force`` (3,) force of the kick on the torso
    now (N, world frame), ``mat_stiffness`` (kPa), ``mat_thickness`` (m).

Version history
    v0 — initial version.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.envs.push import push_force_step
from wbc_bench.envs.scene import add_static_box
from wbc_bench.envs.stance import stance_width_posture
from wbc_bench.robots.toro_like import FOOT_LENGTH, FOOT_WIDTH, HIP_Y

__all__ = ["CompliantMatConfig", "CompliantMatEnv", "FoamBed", "TorsoKick", "static_sink", "shear_parameter",
           "spreading_length", "bed_margins", "MAT_VARIANTS"]

MAT_VARIANTS = ("both_feet", "left_foot")
#: Margin beyond the sole of the tiles that can touch it: along the foot (toe and heel)
#: and sideways (m).
PATCH_MARGIN_X, PATCH_MARGIN_Y = 0.08, 0.05
#: A Pasternak bed extends this many load-spreading lengths (lambda, :func:`spreading_length`)
#: beyond the soles (the deflection decays as ~exp(-r / lambda)).
SHEAR_MARGIN = 2.0
#: Half size of the mat pile in x and y (2 m x 2 m).
MAT_HALF = 1.0
#: Tiles bottom out at this fraction of the thickness (foam densification).
MAX_COMPRESSION = 0.8
G = 9.81
TIMESTEP = 0.001  # physics step of the suite (s)
#: Moving mass of one tile: max(TILE_MASS, TILE_DAMPING_STEP x c x dt) (kg); see the module
#: docstring (numerics of the 1 ms step with implicit joint damping).
TILE_MASS = 0.01
TILE_DAMPING_STEP = 0.7
#: solref of the tile-sole contact (a thin soft skin in series with the foam column).
TILE_CONTACT_SOLREF = (0.01, 1.0)
TILE_CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
FOAM_RGBA = (0.25, 0.45, 0.75, 1.0)
TILE_RGBA = (0.45, 0.66, 0.95, 1.0)


def tile_mass(k: float, c: float, shear: float) -> float:
    """Moving mass of one tile (kg): the largest of :data:`TILE_MASS`, the damping bound
    ``TILE_DAMPING_STEP c dt`` (c dt / m <= 1.4 against the contact chatter of light,
    strongly damped tiles) and the spring bound ``(k + 8 G_p) dt^2``: MuJoCo integrates
    the column and shear springs explicitly, and the bed's stiffest mode (the grid
    Laplacian's largest eigenvalue is 8, a checkerboard) then has omega dt <= 1, inside
    the explicit scheme's stability limit of 2. The spring bound matters only for stiff
    beds (0.54 kg at E = 2000 kPa, h = 0.24 m, nu = 0.2); at the default (k = 182 N/m,
    G_p = 2333 N/m: 19 g) the damping bound's 27 g holds."""
    return max(TILE_MASS, TILE_DAMPING_STEP * c * TIMESTEP, (k + 8.0 * shear) * TIMESTEP ** 2)


@dataclass(frozen=True)
class TorsoKick:
    """A rectangular force pulse on the torso: ``impulse`` N s over ``duration`` s from
    ``start`` s, along the horizontal unit vector ``direction`` (world)."""

    impulse: float
    start: float
    duration: float
    direction: tuple[float, float, float] = (0.0, -1.0, 0.0)

    def force(self, t: float, dt: float) -> np.ndarray:
        """The pulse's mean force over the physics step [t, t + dt), with t taken on the
        step grid (``data.time`` accumulates rounding): the steps deliver the impulse
        exactly (Push-v0's :func:`~wbc_bench.envs.push.push_force_step`). Comparing the
        raw ``data.time`` with the window counted 101 steps of a 0.1 s kick at t = 1 s."""
        if self.impulse <= 0.0:
            return np.zeros(3)
        mag = push_force_step("rect", self.impulse, self.duration, self.start, round(t / dt) * dt, dt)
        return np.asarray(self.direction, float) * mag


class FoamBed:
    """A patch of spring-damper tiles (a Winkler or Pasternak foam bed) and its geometry.

    Args:
        name: prefix of the tile bodies/joints/tendons/geoms.
        center: (x, y) of the patch centre; ``nx`` x ``ny`` tiles of edge ``a``.
        top: height of the unloaded top surface (m).
        stiffness_pa, damping_pas: foam modulus E (Pa) and viscosity eta (Pa s).
        thickness: foam height h (m); friction: surface friction.
        shear: Pasternak shear parameter G_p (N/m): a spring of this stiffness between the
            deflections of every two edge-adjacent tiles (p = k_w w - G_p laplace(w),
            discretised: the shear force between two columns is G_p (w_i - w_j),
            independent of the tile size); 0: a Winkler bed (independent columns).
    """

    def __init__(self, name: str, center: tuple[float, float], nx: int, ny: int, a: float, top: float,
                 stiffness_pa: float, damping_pas: float, thickness: float, friction: float,
                 shear: float = 0.0) -> None:
        self.name, self.a, self.top, self.h = name, a, top, thickness
        self.k = stiffness_pa * a * a / thickness  # N/m per tile
        self.c = damping_pas * a * a / thickness  # N s/m per tile
        self.shear = float(shear)
        self.mass = tile_mass(self.k, self.c, self.shear)
        self.r = 0.5 * a
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        self.xy = np.stack([center[0] + (ix.ravel() - 0.5 * (nx - 1)) * a,
                            center[1] + (iy.ravel() - 0.5 * (ny - 1)) * a], axis=1)
        self.n = self.xy.shape[0]
        self.nx, self.ny = nx, ny
        self.friction = friction
        self.half_extent = (0.5 * nx * a, 0.5 * ny * a)
        self.center = center
        idx = np.arange(self.n).reshape(nx, ny)
        #: (m, 2) indices of the edge-adjacent tile pairs (the shear springs)
        self.edges = np.concatenate([np.stack([idx[:-1].ravel(), idx[1:].ravel()], axis=1),
                                     np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], axis=1)])

    def stiffness_matrix(self) -> "scipy.sparse.csc_matrix":
        """(n, n) static stiffness of the bed: k I plus G_p times the grid Laplacian."""
        import scipy.sparse as sparse

        i, j = self.edges[:, 0], self.edges[:, 1]
        diag = np.full(self.n, self.k)
        np.add.at(diag, i, self.shear)
        np.add.at(diag, j, self.shear)
        off = np.full(i.size, -self.shear)
        rows = np.concatenate([i, j, np.arange(self.n)])
        cols = np.concatenate([j, i, np.arange(self.n)])
        return sparse.csc_matrix((np.concatenate([off, off, diag]), (rows, cols)), shape=(self.n, self.n))

    def _deflection(self, K, C: np.ndarray):
        """The bed's static deflection w(w_C) with the tiles ``C`` held at w_C and the
        others free (they follow through the shear springs: w_F = -K_FF^-1 K_FC w_C);
        w_C may be a vector or a matrix of columns."""
        import scipy.sparse.linalg as spla

        F = np.setdiff1d(np.arange(self.n), C)
        lu = spla.splu(K[F][:, F].tocsc()) if F.size else None
        K_FC = K[F][:, C]

        def deflection(w_C: np.ndarray) -> np.ndarray:
            w = np.zeros((self.n,) + np.shape(w_C)[1:])
            w[C] = w_C
            if lu is not None:
                w[F] = -lu.solve(K_FC @ w_C)
            return w

        return deflection

    def sole_stiffness(self, rect_center: np.ndarray, half: tuple[float, float]) -> tuple[float, float, float]:
        """Small-motion stiffness of a rigid level sole bonded to the tiles whose centres
        lie under it: vertical (N/m), roll about the sole's long axis x and pitch about y
        (N m/rad); the other tiles follow through the shear springs."""
        K = self.stiffness_matrix()
        dx, dy = self.xy[:, 0] - rect_center[0], self.xy[:, 1] - rect_center[1]
        C = np.flatnonzero((np.abs(dx) < half[0]) & (np.abs(dy) < half[1]))
        deflection = self._deflection(K, C)
        y, x = dy[C], dx[C]
        loads = (K @ deflection(np.stack([np.ones(C.size), y, x], axis=1)))[C]  # (|C|, 3)
        return float(loads[:, 0].sum()), float(loads[:, 1] @ y), float(loads[:, 2] @ x)

    def add_to(self, spec: mujoco.MjSpec, sole_geoms: tuple[str, ...],
               contact_region: tuple[float, float, float, float] | None = None) -> None:
        """Add the tiles, the shear springs (fixed tendons, if ``shear`` > 0) and one
        explicit contact pair per (sole geom, tile) for the tiles whose centre lies in
        ``contact_region`` = (x0, x1, y0, y1) (default: all): the tiles are outside
        MuJoCo's broad phase (contype = conaffinity = 0), which would otherwise spend ~100
        us per step sorting the 200+ adjacent tile bodies (measured); the outer tiles of a
        Pasternak bed only carry the load spreading and never touch a sole."""
        wb = spec.worldbody
        h, r = self.h, self.r
        if contact_region is None:
            touch = np.ones(self.n, dtype=bool)
        else:
            x0, x1, y0, y1 = contact_region
            x, y = self.xy[:, 0], self.xy[:, 1]
            touch = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        self.touch = touch
        for i, (x, y) in enumerate(self.xy):
            b = wb.add_body(name=f"{self.name}_tile{i}", pos=[float(x), float(y), self.top])
            b.gravcomp = 1.0
            b.explicitinertial = True
            b.mass = self.mass
            b.inertia = [1e-6, 1e-6, 1e-6]
            j = b.add_joint(name=f"{self.name}_tile{i}_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
            j.stiffness = [self.k, 0.0, 0.0]  # linear (MuJoCo 4: [k, polynomial terms])
            j.damping = [self.c, 0.0, 0.0]
            j.range = [-MAX_COMPRESSION * h, 0.5 * h]
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            v = b.add_geom(name=f"{self.name}_tile{i}_vis", type=mujoco.mjtGeom.mjGEOM_BOX,
                           size=[0.48 * self.a, 0.48 * self.a, 0.5 * h], pos=[0, 0, -0.5 * h],
                           rgba=list(TILE_RGBA if sum(divmod(i, self.ny)) % 2 else FOAM_RGBA))
            v.contype = v.conaffinity = 0
            v.mass = 0.0
            if not touch[i]:  # an outer tile: no contact sphere (it only spreads the load)
                continue
            g = b.add_geom(name=f"{self.name}_tile{i}_col", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                           pos=[0, 0, -r], group=3, rgba=[0.2, 0.4, 0.7, 0.5])
            g.contype = g.conaffinity = 0
            for sole in sole_geoms:
                p = spec.add_pair(name=f"{self.name}_tile{i}_{sole}", geomname1=sole, geomname2=g.name)
                p.condim = 3
                p.friction = [self.friction, self.friction, 0.005, 0.0001, 0.0001]
                p.solref = list(TILE_CONTACT_SOLREF)
                p.solimp = list(TILE_CONTACT_SOLIMP)
        if self.shear > 0.0:
            for e, (i, j) in enumerate(self.edges.tolist()):
                t = spec.add_tendon(name=f"{self.name}_shear{e}")
                t.wrap_joint(f"{self.name}_tile{i}_z", 1.0)
                t.wrap_joint(f"{self.name}_tile{j}_z", -1.0)
                t.stiffness = [self.shear, 0.0, 0.0]
                t.springlength = [0.0, 0.0]

    # ------------------------------------------------------------ statics
    def _edge_drop(self, rect_center: np.ndarray, half: tuple[float, float]) -> np.ndarray:
        """Per tile: how far below the tile top its sphere touches a level sole covering the
        rectangle (NaN where the sphere does not reach under the sole)."""
        dx = np.maximum(np.abs(self.xy[:, 0] - rect_center[0]) - half[0], 0.0)
        dy = np.maximum(np.abs(self.xy[:, 1] - rect_center[1]) - half[1], 0.0)
        delta = np.hypot(dx, dy)
        out = np.full(self.n, np.nan)
        ok = delta < self.r
        out[ok] = self.r - np.sqrt(self.r**2 - delta[ok] ** 2)
        return out

    def level_soles_state(self, rects: list[tuple[np.ndarray, tuple[float, float]]], loads: list[float]
                          ) -> tuple[np.ndarray, np.ndarray]:
        """Static sinks s_k of level rigid soles (rectangles (centre, half sizes)) carrying
        ``loads`` N, and the tile positions q (m, <= 0) of that equilibrium.

        Tiles whose sphere reaches under sole k are pushed to w_i = s_k - drop_i; the others
        are free and follow through the shear springs (w_F = -K_FF^-1 K_FC w_C). For a
        contact set C the loads are linear in s (the Schur complement of K); tiles that
        would pull on a sole leave C, free tiles that would rise into a sole join it, and
        the solve repeats (an active set; Winkler: one pass)."""
        K = self.stiffness_matrix()
        drops = np.array([self._edge_drop(c, h) for c, h in rects])  # (nsoles, n), NaN: out of reach
        reach = ~np.isnan(drops)
        owner = np.full(self.n, -1)
        for k in range(len(rects)):
            if np.any(reach[k] & (owner >= 0)):
                raise ValueError(f"{self.name}: two soles share tiles")
            owner[reach[k]] = k
        drop = np.where(owner >= 0, np.nan_to_num(drops).max(axis=0), np.nan)
        loads_a = np.asarray(loads, float)
        active = owner >= 0
        for _ in range(50):
            C = np.flatnonzero(active)
            S = np.zeros((C.size, len(rects)))
            S[np.arange(C.size), owner[C]] = 1.0
            deflection = self._deflection(K, C)
            Schur = (K @ deflection(np.eye(C.size)))[C]  # loads on C per unit deflection of C
            A = S.T @ Schur @ S
            if np.linalg.matrix_rank(A) < len(rects):
                raise ValueError(f"{self.name}: a sole does not cover any tile")
            s = np.linalg.solve(A, loads_a + S.T @ Schur @ drop[C])
            w = deflection(s[owner[C]] - drop[C])
            f = K @ w
            pulls = active & ((w < 0.0) | (f < 0.0))
            rises = ~active & (owner >= 0) & (w > s[np.maximum(owner, 0)] - np.nan_to_num(drop) + 1e-12)
            if not pulls.any() and not rises.any():
                break
            active = (active & ~pulls) | rises
        if np.any(w > MAX_COMPRESSION * self.h):
            raise ValueError(f"{self.name}: the mats bottom out under {loads_a.max():.0f} N (too soft or too thin)")
        return s, -w

    def level_sole_state(self, rect_center: np.ndarray, half: tuple[float, float], load: float
                         ) -> tuple[float, np.ndarray]:
        """:meth:`level_soles_state` for one sole: its sink s and the tile positions q."""
        s, q = self.level_soles_state([(np.asarray(rect_center, float), half)], [load])
        return float(s[0]), q


def shear_parameter(stiffness_pa: float, thickness: float, poisson_ratio: float) -> float:
    """Pasternak shear parameter G_p (N/m) of a foam layer of modulus E on a rigid floor:
    Vlasov's two-parameter foundation with a deflection decaying linearly through the
    depth, G_p = G h / 3 = E h / (6 (1 + nu)) (Vlasov and Leont'ev 1966)."""
    return stiffness_pa * thickness / (6.0 * (1.0 + poisson_ratio))


def spreading_length(thickness: float, poisson_ratio: float) -> float:
    """Load-spreading length lambda = sqrt(G_p / k_w) = h / sqrt(6 (1 + nu)) (m) of the
    Pasternak bed (k_w = E / h): the deflection beside a loaded sole decays as exp(-r/lambda)."""
    return thickness / math.sqrt(6.0 * (1.0 + poisson_ratio))


def bed_margins(thickness: float, poisson_ratio: float | None) -> tuple[float, float]:
    """How far (m) a bed reaches beyond the soles along x and y: the contact margins
    (:data:`PATCH_MARGIN_X`, :data:`PATCH_MARGIN_Y`), for a Pasternak bed (``poisson_ratio``
    given) at least :data:`SHEAR_MARGIN` spreading lengths."""
    if poisson_ratio is None:
        return PATCH_MARGIN_X, PATCH_MARGIN_Y
    lam = SHEAR_MARGIN * spreading_length(thickness, poisson_ratio)
    return max(PATCH_MARGIN_X, lam), max(PATCH_MARGIN_Y, lam)


def static_sink(load_kg: float, stiffness: float = 70.0, thickness: float = 0.24, damping: float = 15.0,
                tile_size: float = 0.025, seconds: float = 3.0, poisson_ratio: float | None = 0.2) -> float:
    """Measured static sink (m) of a rigid foot-sized block (0.21 m x 0.095 m) of
    ``load_kg`` kg resting on a tile bed with the given foam parameters (kPa, m, kPa s):
    the mat calibration's "known test load". ``poisson_ratio``: a Pasternak bed (shear
    layer, as the env's default ``shear=True``) with this nu; None: a Winkler bed."""
    a = tile_size
    mx, my = bed_margins(thickness, poisson_ratio)
    G_p = 0.0 if poisson_ratio is None else shear_parameter(stiffness * 1e3, thickness, poisson_ratio)
    nx = int(math.ceil((FOOT_LENGTH + 2 * mx) / a))
    ny = int(math.ceil((FOOT_WIDTH + 2 * my) / a))
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    bed = FoamBed("bed", (0.0, 0.0), nx, ny, a, thickness, stiffness * 1e3, damping * 1e3, thickness, 1.0,
                  shear=G_p)
    bed.add_to(spec, ("block",), (-FOOT_LENGTH / 2 - PATCH_MARGIN_X, FOOT_LENGTH / 2 + PATCH_MARGIN_X,
                                  -FOOT_WIDTH / 2 - PATCH_MARGIN_Y, FOOT_WIDTH / 2 + PATCH_MARGIN_Y))
    half = [FOOT_LENGTH / 2, FOOT_WIDTH / 2, 0.015]
    b = spec.worldbody.add_body(name="block", pos=[0.0, 0.0, thickness + half[2]])
    b.add_freejoint()
    b.add_geom(name="block", type=mujoco.mjtGeom.mjGEOM_BOX, size=half, mass=load_kg)
    m = spec.compile()
    d = mujoco.MjData(m)
    n = int(seconds / m.opt.timestep)
    bid, z = m.body("block").id, []
    for k in range(n):
        mujoco.mj_step(m, d)
        if k >= n - 1000:
            z.append(d.xpos[bid, 2])
    return float(thickness - (np.mean(z) - half[2]))  # mean over the last second


@dataclass
class CompliantMatConfig(EnvConfig):
    """Keyword arguments of :class:`CompliantMatEnv` (see the module docstring)."""

    variant: str = "both_feet"
    stiffness: float = 70.0
    damping: float = 15.0
    thickness: float = 0.24
    tile_size: float = 0.025
    kick_impulse: float = 0.0
    kick_time: float = 1.0
    kick_duration: float = 0.1
    max_foot_tilt: float = 40.0
    stance_width: float | None = None
    shear: bool = True
    poisson_ratio: float = 0.2

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.variant not in MAT_VARIANTS:
            raise ValueError(f"variant={self.variant!r}; valid: {list(MAT_VARIANTS)}")
        check_range("stiffness", self.stiffness, 20.0, 2000.0, "kPa")
        check_range("damping", self.damping, 0.0, 50.0, "kPa s")
        check_range("thickness", self.thickness, 0.04, 0.5, "m")
        check_range("tile_size", self.tile_size, 0.02, 0.03, "m")
        check_range("kick_impulse", self.kick_impulse, 0.0, 200.0, "N s")
        check_range("kick_duration", self.kick_duration, 0.02, 0.5, "s")
        check_range("max_foot_tilt", self.max_foot_tilt, 10.0, 90.0, "deg")
        if self.stance_width is None:
            from wbc_bench.robots.catalog import get_robot

            self.stance_width = get_robot(self.robot).stance_width
        check_range("stance_width", self.stance_width, 0.16, 0.40, "m")
        check_range("poisson_ratio", self.poisson_ratio, 0.0, 0.45, "")
        if not isinstance(self.shear, bool):
            raise TypeError(f"shear={self.shear!r} must be a bool")
        if not (math.isfinite(self.kick_time) and self.kick_time >= 0.0):
            raise ValueError(f"kick_time={self.kick_time} s must be finite and >= 0")
        if self.kick_impulse > 0.0 and self.kick_time >= self.episode_seconds:
            raise ValueError(f"kick_time={self.kick_time} s outside [0, episode_seconds={self.episode_seconds}) s")


@functools.lru_cache(maxsize=None)
def _sole_box(robot_name: str) -> tuple[float, float, float]:
    """(x of the foot's contact box centre from the sole site, its half length, its half
    width) of ``robot_name``'s left foot, from its nominal model (TORO-like: 0.025, 0.105,
    0.0475 m)."""
    from wbc_bench.robots.catalog import get_robot
    from wbc_bench.robots.toro_like import RobotParams

    robot = get_robot(robot_name)
    frame = robot.spec().contact("left_foot")
    m = robot.build(RobotParams()).compile()
    g, site = m.geom(frame.geoms[0]).id, m.site(frame.site).id
    if m.geom_bodyid[g] != m.site_bodyid[site] or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
        raise ValueError(f"{robot_name}: the foot's contact geom must be a box on the sole site's body")
    return float(m.geom_pos[g][0] - m.site_pos[site][0]), float(m.geom_size[g][0]), float(m.geom_size[g][1])


def _foot_rect(side: str, half_width: float = HIP_Y, robot: str = "toro_like") -> tuple[np.ndarray, tuple[float, float]]:
    """Centre (x, y) and half sizes of a sole in the stance (sole sites at y = +-half_width)."""
    y = half_width if side == "left" else -half_width
    x, hx, hy = _sole_box(robot)
    return np.array([x, y]), (hx, hy)


class CompliantMatEnv(MultiContactBalanceEnv):
    """Stance on soft gym mats (tile-bed foam), optionally with a kick from the left."""

    config_class = CompliantMatConfig
    description = "stance on soft gym mats (foam tile bed), kick from the left (thesis E3, E6)"
    supported_robots = None

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m = self.model
        # tiles start at the static equilibrium of the nominal stance
        adr = np.array([m.jnt_qposadr[m.joint(f"{self.bed.name}_tile{i}_z").id] for i in range(self.bed.n)])
        self._tile_qadr = adr
        m.key_qpos[self._key_stand, adr] = self._q_tiles0
        mask = self.quantities.ground_geom.copy()
        bodies = np.array([m.body(f"{self.bed.name}_tile{i}").id for i in range(self.bed.n)])
        mask[np.isin(m.geom_bodyid, bodies)] = True
        self.quantities.set_ground_geoms(mask)
        self.quantities.fall_height = self.cfg.fall_height + self.cfg.thickness
        self._torso = int(m.site_bodyid[m.site(self.robot_spec.imu_site).id])  # the kicked body: the chest
        self._soles = [m.site(self.robot_spec.contact(n).site).id for n in ("left_foot", "right_foot")]
        c = self.cfg
        self.kick = TorsoKick(c.kick_impulse, c.kick_time, c.kick_duration)
        self._kick_now = np.zeros(3)
        self._cos_tilt_max = math.cos(math.radians(c.max_foot_tilt))
        # the soles on the mats and their corners (sole-site frame): off the colliding patch = fall
        self._mat_soles = self._soles if c.variant == "both_feet" else self._soles[:1]
        fr = self.robot_spec.contact("left_foot")
        self._sole_corners = np.array([[x, y] for x in fr.px for y in fr.py]).T  # (2, 4)
        x0, x1, y0, y1 = self._contact_region
        self._region_lo, self._region_hi = np.array([x0, y0]), np.array([x1, y1])

    # ---------------------------------------------------------------- scene
    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        c = self.cfg
        h, a = c.thickness, c.tile_size
        feet = ("left", "right") if c.variant == "both_feet" else ("left",)
        rects = [_foot_rect(s, 0.5 * c.stance_width, c.robot) for s in feet]
        # the tiles that can touch a sole: the soles plus margins
        sx0 = min(r[0][0] - r[1][0] for r in rects)
        sx1 = max(r[0][0] + r[1][0] for r in rects)
        sy0 = min(r[0][1] - r[1][1] for r in rects)
        sy1 = max(r[0][1] + r[1][1] for r in rects)
        region = (sx0 - PATCH_MARGIN_X, sx1 + PATCH_MARGIN_X, sy0 - PATCH_MARGIN_Y, sy1 + PATCH_MARGIN_Y)
        self._contact_region = region
        # the bed: a Pasternak bed reaches SHEAR_MARGIN spreading lengths further (the left-foot
        # variant's mats end between the feet: there the bed ends with the contact region)
        mx, my = bed_margins(h, c.poisson_ratio if c.shear else None)
        G_p = shear_parameter(c.stiffness * 1e3, h, c.poisson_ratio) if c.shear else 0.0
        x0, x1, y1 = sx0 - mx, sx1 + mx, sy1 + my
        y0 = sy0 - (my if c.variant == "both_feet" else PATCH_MARGIN_Y)
        nx, ny = int(math.ceil((x1 - x0) / a - 1e-9)), int(math.ceil((y1 - y0) / a - 1e-9))
        center = (0.5 * (x0 + x1), 0.5 * (y0 + y1))
        self.bed = FoamBed("mat", center, nx, ny, a, h, c.stiffness * 1e3, c.damping * 1e3, h, c.ground_friction,
                           shear=G_p)
        foot_geoms = tuple(self.robot_spec.contact(f"{s}_foot").geoms[0] for s in feet)
        self.bed.add_to(spec, foot_geoms, region)
        # nominal stance: half the simulated robot's weight on each foot (both soles at once:
        # the shear layer couples them)
        load = 0.5 * self.robot.mass * c.mass_scale * G
        sinks, q0 = self.bed.level_soles_state(rects, [load] * len(rects))
        self.static_sink0 = float(np.mean(sinks))
        self._q_tiles0 = q0
        self._surface = h - self.static_sink0  # the soles' height in the stand keyframe
        # the rigid rest of the mats around the patch (static boxes, top at h)
        hx, hy = self.bed.half_extent
        cx, cy = center
        if c.variant == "both_feet":
            mat_y = (-MAT_HALF, MAT_HALF)
        else:  # the mats' right edge runs between the feet; the right foot stands on a pedestal
            mat_y = (cy - hy, cy - hy + 2 * MAT_HALF)
        self._add_mat_frame(spec, (cx - hx, cx + hx), (cy - hy, cy + hy), (-MAT_HALF, MAT_HALF), mat_y, h,
                            c.ground_friction)
        # the densified bottom of the foam under the patch, below the tiles' lowest reach
        zb = (1.0 - MAX_COMPRESSION) * h - a
        if zb > 0.0:
            add_static_box(spec, "mat_bottom", (hx, hy, 0.5 * zb), (cx, cy, 0.5 * zb), friction=c.ground_friction,
                           rgba=(0.15, 0.25, 0.45, 1))
        if c.variant == "left_foot":
            (rx, ry), (rhx, rhy) = _foot_rect("right", 0.5 * c.stance_width, c.robot)
            ped_half = (rhx + 0.15, 0.5 * (cy - hy - 0.005 - (ry - rhy - 0.12)))
            ped_y = cy - hy - 0.005 - ped_half[1]
            top = self._surface
            add_static_box(spec, "pedestal", (ped_half[0], ped_half[1], 0.5 * top), (rx, ped_y, 0.5 * top),
                           friction=c.ground_friction, rgba=(0.55, 0.5, 0.45, 1))

    @staticmethod
    def _add_mat_frame(spec, px, py, mx, my, h, friction) -> None:
        """Static boxes filling the mat area [mx] x [my] outside the patch [px] x [py]."""
        pieces = [
            ((mx[0], px[0]), my),  # behind the patch
            ((px[1], mx[1]), my),  # in front
            (px, (my[0], py[0])),  # right of the patch
            (px, (py[1], my[1])),  # left of the patch
        ]
        for i, ((x0, x1), (y0, y1)) in enumerate(pieces):
            if x1 - x0 < 1e-6 or y1 - y0 < 1e-6:
                continue
            add_static_box(spec, f"mat_rigid{i}", (0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * h),
                           (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * h), friction=friction, rgba=FOAM_RGBA)

    def _stand_offset(self) -> tuple[float, float, float]:
        return (0.0, 0.0, float(self._surface))

    def _posture_overrides(self) -> dict[str, float]:
        if abs(self.cfg.stance_width - self.robot.stance_width) < 1e-9:
            return {}
        if self.cfg.robot != "toro_like":
            raise ValueError(f"stance_width={self.cfg.stance_width}: another stance than the robot's nominal "
                             f"({self.robot.stance_width:.3f} m) needs the TORO-like robot's leg geometry")
        return stance_width_posture(self.cfg.stance_width)

    # ---------------------------------------------------------------- task
    def _before_substep(self) -> None:
        f = self.kick.force(self.data.time, self.dt_physics)
        self.data.xfrc_applied[self._torso, 0:3] = f
        self._kick_now = f

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        self.data.xfrc_applied[:] = 0.0
        self._kick_now = np.zeros(3)

    def _info(self, with_energy: bool) -> dict[str, Any]:
        info = super()._info(with_energy)
        d = self.data
        off = self._foot_off_mat()
        info["foot_off_mat"] = off
        if not info["fallen"] and (off or d.site_xmat[self._soles, 8].min() < self._cos_tilt_max):
            info["fallen"] = True  # a sole tilted beyond max_foot_tilt, or off the patch, has lost its footing
        return info

    def _foot_off_mat(self) -> bool:
        """Whether a sole on the mats has a corner outside the colliding tile patch (xy)."""
        d = self.data
        for s in self._mat_soles:
            R = d.site_xmat[s].reshape(3, 3)
            c = d.site_xpos[s, 0:2, None] + R[0:2, 0:2] @ self._sole_corners
            if (c < self._region_lo[:, None]).any() or (c > self._region_hi[:, None]).any():
                return True
        return False

    def _task_info(self) -> dict[str, Any]:
        d = self.data
        z = d.site_xpos[self._soles, 2]
        R = d.site_xmat[self._soles].reshape(-1, 3, 3)
        tilt = np.arccos(np.clip(R[:, 2, 2], -1.0, 1.0))
        ref = np.array([self.cfg.thickness, self.cfg.thickness if self.cfg.variant == "both_feet" else self._surface])
        return {
            "mat_sink": ref - z,
            "foot_tilt": tilt,
            "mat_max_compression": float(-d.qpos[self._tile_qadr].min()),
            "kick_force": self._kick_now.copy(),
            "mat_stiffness": self.cfg.stiffness,
            "mat_thickness": self.cfg.thickness,
        }
