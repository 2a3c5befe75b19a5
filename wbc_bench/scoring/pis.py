"""Performance indicators (PIs): pure functions of per-step arrays.

Every function takes plain numpy arrays (one row per recorded sample, oldest first) and
returns floats; none reads an env. :class:`~wbc_bench.scoring.wrapper.ScoreWrapper`
records the arrays from the step ``info`` and calls :func:`episode_pis`; the category
PIs (:func:`dysturbance_rule`) combine the ``fall_check`` of many runs. The formulas are
those of the EUROBENCH protocols as *defined* (``/work/shared/PIS.md``), not as some
reference implementations compute them (several have bugs, flagged where relevant).

Undefined values (e.g. the time to fall of a run that did not fall, an ellipse from
fewer than 3 samples) are ``nan``; the results JSON stores them as ``null``.

The table of all PIs (definition, unit, source) is ``docs/pis.md``; keep it in sync.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wbc_bench.wbc.contacts import ContactModel, PointContact, RectangularContact
from wbc_bench.wbc.spatial import shift_wrenches

__all__ = [
    "CHI2_95_2DOF",
    "RECOVERY_VELOCITY_THRESHOLD",
    "FAIL_THRESHOLD",
    "fall_check",
    "time_to_fall",
    "com_tracking_error",
    "stance_axes",
    "sway_angles",
    "body_sway",
    "sway_velocity",
    "butter2_lowpass",
    "filtfilt2",
    "recovery_time",
    "perturbation_summary",
    "PERTURBATION_LABELS",
    "net_cop",
    "decimate",
    "COP_FILTER_HZ",
    "COP_RATE_HZ",
    "lowpass_segments",
    "cop_pi_samples",
    "posturography_cop",
    "cop_path_length",
    "cop_mean_velocity",
    "confidence_ellipse_area",
    "contact_slip",
    "quat_to_matrix",
    "measured_contact_model",
    "contact_wrench_margin",
    "max_torque_ratio",
    "mechanical_energy",
    "injected_energy",
    "LevelOutcome",
    "dysturbance_rule",
    "to_surface_frame",
    "episode_pis",
    "PI_KEYS",
    "CONTROLLER_PI_KEYS",
    "torque_saturation_fraction",
]

Array = NDArray[np.float64]

#: chi^2 quantile of 2 degrees of freedom at 0.95 (BEAT ``ea``): -2 ln(0.05) = 5.991.
CHI2_95_2DOF: float = -2.0 * math.log(0.05)
#: Sway velocity below which a perturbed body counts as recovered (BenchBalance), rad/s.
RECOVERY_VELOCITY_THRESHOLD: float = 0.015
#: Cut-off of the 2nd-order Butterworth low-pass on the sway velocity (BenchBalance), Hz.
RECOVERY_FILTER_HZ: float = 10.0
#: Cut-off of the zero-phase 2nd-order Butterworth low-pass applied to the CoP before the
#: posturography PIs (path lengths, mean velocity, ellipse area), Hz.
COP_FILTER_HZ: float = 10.0
#: Rate of the grid the posturography PIs sample the filtered CoP on (Hz): the pd-mode
#: control rate, so that every control mode is scored on the same samples.
COP_RATE_HZ: float = 50.0
#: DYSTURBANCE failure rule: a condition with a fall rate >= this is failed.
FAIL_THRESHOLD: float = 0.30


# --------------------------------------------------------------------------- survival
def fall_check(fallen: ArrayLike) -> float:
    """DYSTURBANCE ``Fall_check``: 1.0 if the robot fell during the run, else 0.0.

    Args:
        fallen: (T,) per-step fall flags (``info["fallen"]``).
    Unit: 1. Source: DYSTURBANCE ``Fall_check`` (the ``fallen`` flag of the run).
    """
    return float(np.any(np.asarray(fallen, dtype=bool)))


def time_to_fall(time: ArrayLike, fallen: ArrayLike) -> float:
    """Time of the first sample flagged ``fallen`` (s); ``nan`` if the robot did not fall.

    Unit: s. Source: wbc-bench (time of the DYSTURBANCE fall event).
    """
    f = np.asarray(fallen, dtype=bool)
    if not f.any():
        return math.nan
    return float(np.asarray(time, dtype=float)[int(np.argmax(f))])


# --------------------------------------------------------------------------- CoM
def com_tracking_error(com: ArrayLike, com_ref: ArrayLike) -> tuple[float, float]:
    """RMS and max of the Euclidean CoM error ``e_t = ||c_t - c_ref,t||`` (m).

    ``RMS = sqrt(mean_t e_t^2)``, ``max = max_t e_t``.

    Args:
        com: (T, 3) CoM positions (m).
        com_ref: (T, 3) desired CoM (``info["com_desired"]``) or (3,) a constant one
            (the CoM at reset when the env gives no desired CoM).
    Unit: m. Source: wbc-bench (thesis' CoM error plots, e.g. Fig. 6.7).
    """
    c = np.asarray(com, dtype=float)
    if c.shape[0] == 0:
        return math.nan, math.nan
    e = np.linalg.norm(c - np.asarray(com_ref, dtype=float), axis=-1)
    return float(np.sqrt(np.mean(e * e))), float(e.max())


# --------------------------------------------------------------------------- body sway
def stance_axes(left_foot_xy: ArrayLike, right_foot_xy: ArrayLike) -> tuple[Array, Array]:
    """Horizontal unit vectors (AP, ML) of a stance: ML from the right to the left foot.

    ``e_ml = (p_l - p_r) / ||p_l - p_r||`` (horizontal), ``e_ap = (e_ml,y, -e_ml,x)``
    (forward, so that (e_ap, e_ml, z) is right-handed). For the ``stand`` keyframe:
    e_ap = world x, e_ml = world y.
    """
    d = np.asarray(left_foot_xy, dtype=float)[:2] - np.asarray(right_foot_xy, dtype=float)[:2]
    n = float(np.hypot(d[0], d[1]))
    if n < 1e-9:
        return np.array([1.0, 0.0]), np.array([0.0, 1.0])
    e_ml = d / n
    return np.array([e_ml[1], -e_ml[0]]), e_ml


def sway_angles(com: ArrayLike, ankle: ArrayLike, e_ap: ArrayLike, e_ml: ArrayLike) -> Array:
    """(T, 2) sagittal and frontal angles of the ankle->CoM line from the vertical (rad).

    With ``d = c - a`` (a: the ankle-axis mid-point): ``theta_ap = atan2(d.e_ap, d_z)``
    (sagittal plane), ``theta_ml = atan2(d.e_ml, d_z)`` (frontal plane).
    """
    d = np.asarray(com, dtype=float) - np.asarray(ankle, dtype=float)
    dz = d[:, 2]
    dh = d[:, :2]
    return np.stack([np.arctan2(dh @ np.asarray(e_ap, float), dz), np.arctan2(dh @ np.asarray(e_ml, float), dz)],
                    axis=1)


def body_sway(com: ArrayLike, ankle: ArrayLike, e_ap: ArrayLike, e_ml: ArrayLike,
              rest_index: int = 0) -> tuple[float, float, float]:
    """BenchBalance ``pi_bodysway``: largest angle of the CoM-ankle-axis line from rest (deg).

    The line is ``d_t = c_t - a_t`` (CoM minus the ankle-axis mid-point); the rest line is
    ``d_r`` at ``rest_index`` (the sample before the perturbation). Returns
    ``(total, ap, ml)``: ``total = max_t angle(d_t, d_r)`` (3-D angle), ``ap`` / ``ml`` =
    ``max_t |theta_t - theta_r|`` of the sagittal / frontal plane angles of
    :func:`sway_angles` (BenchBalance uses the sagittal one for AP pushes, the frontal
    one for lateral pushes). Samples before ``rest_index`` are ignored.

    Unit: deg. Source: BenchBalance ``pi_bodysway``.
    """
    c = np.asarray(com, dtype=float)[rest_index:]
    a = np.asarray(ankle, dtype=float)[rest_index:]
    if c.shape[0] == 0:
        return math.nan, math.nan, math.nan
    d = c - a
    dr = d[0]
    cosang = (d @ dr) / np.maximum(np.linalg.norm(d, axis=1) * np.linalg.norm(dr), 1e-12)
    total = float(np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)).max()))
    th = sway_angles(c, a, e_ap, e_ml)
    dth = np.abs(th - th[0]).max(axis=0)
    return total, float(np.degrees(dth[0])), float(np.degrees(dth[1]))


def butter2_lowpass(cutoff_hz: float, fs: float) -> tuple[Array, Array]:
    """2nd-order Butterworth low-pass ``(b, a)``: the bilinear transform with pre-warping.

    Identical to ``scipy.signal.butter(2, cutoff_hz, fs=fs)`` (tested); written out
    because importing ``scipy.signal`` costs ~1-2 s per worker process.
    """
    k = math.tan(math.pi * cutoff_hz / fs)
    n = 1.0 / (1.0 + math.sqrt(2.0) * k + k * k)
    b0 = k * k * n
    return np.array([b0, 2.0 * b0, b0]), np.array([1.0, 2.0 * (k * k - 1.0) * n, (1.0 - math.sqrt(2.0) * k + k * k) * n])


def _biquad(b: Array, a: Array, x: list[float], y0: float) -> list[float]:
    """Direct form II transposed, initial state = steady state of a constant input ``y0``."""
    b0, b1, b2 = (float(v) for v in b)
    _, a1, a2 = (float(v) for v in a)
    z2 = (b2 - a2) * y0
    z1 = (b1 - a1) * y0 + z2
    out = [0.0] * len(x)
    for i, xi in enumerate(x):
        yi = b0 * xi + z1
        z1 = b1 * xi - a1 * yi + z2
        z2 = b2 * xi - a2 * yi
        out[i] = yi
    return out


def filtfilt2(b: Array, a: Array, x: ArrayLike, padlen: int = 9) -> Array:
    """Zero-phase forward-backward filtering of a biquad, as ``scipy.signal.filtfilt`` (tested).

    Odd extension of ``padlen`` samples at both ends (default ``3 * 3 = 9``, scipy's
    default) and the ``lfilter_zi`` steady-state initial conditions; ``x`` (T,) with
    T > ``padlen``.
    """
    x = np.asarray(x, dtype=float)
    n = int(padlen)
    T = x.shape[0]
    if n >= T:
        raise ValueError(f"filtfilt2: padlen={n} needs more than {n} samples, got {T}")
    head = 2 * x[0] - x[n:0:-1] if n else x[:0]
    tail = 2 * x[-1] - x[-2:-(n + 2):-1] if n else x[:0]
    ext = np.concatenate([head, x, tail]).tolist()
    fwd = _biquad(b, a, ext, ext[0])
    bwd = _biquad(b, a, fwd[::-1], fwd[-1])
    return np.asarray(bwd[::-1][n:n + T])


def lowpass_segments(time: ArrayLike, x: ArrayLike, cutoff_hz: float = COP_FILTER_HZ) -> Array:
    """(T, m) ``x`` low-passed zero-phase, each run of finite rows on its own (rows with a
    ``nan`` stay ``nan``).

    The filter is :func:`butter2_lowpass` at ``cutoff_hz`` for the sampling rate
    ``fs = 1 / mean(diff(time))``, run forward and backward (:func:`filtfilt2`, zero
    phase: the PIs are computed offline). Each maximal run of consecutive finite rows
    (a sample without support splits the signal) is filtered separately with an odd
    extension of ``min(9, n - 1)`` samples (scipy's ``filtfilt`` with that ``padlen``);
    a single-sample run is kept as it is. ``x`` is returned unfiltered when
    ``cutoff_hz`` is not positive or ``fs <= 2 cutoff_hz`` (the filter would be above
    the Nyquist frequency).
    """
    t = np.asarray(time, dtype=float)
    y = np.array(x, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if t.shape[0] < 2 or not cutoff_hz or cutoff_hz <= 0:
        return y
    fs = 1.0 / float(np.mean(np.diff(t)))
    if fs <= 2.0 * cutoff_hz:
        return y
    b, a = butter2_lowpass(cutoff_hz, fs)
    ok = np.isfinite(y).all(axis=1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    for i0, i1 in zip(edges[::2], edges[1::2]):
        n = int(i1 - i0)
        if n < 2:
            continue
        for j in range(y.shape[1]):
            y[i0:i1, j] = filtfilt2(b, a, y[i0:i1, j], padlen=min(9, n - 1))
    return y


def sway_velocity(time: ArrayLike, angles: ArrayLike, cutoff_hz: float = RECOVERY_FILTER_HZ) -> Array:
    """(T,) magnitude of the sway angular velocity, low-passed (rad/s).

    Each plane angle of ``angles`` (T, m) is differentiated (central differences,
    ``np.gradient``) and low-passed with a 2nd-order Butterworth filter of ``cutoff_hz``
    (BenchBalance: 10 Hz), applied forward and backward (zero phase: the PI is computed
    offline; :func:`filtfilt2`); the magnitude ``sqrt(sum_planes omega^2)`` is returned.
    The filter is skipped when the sampling rate is below 2 x ``cutoff_hz`` or the signal
    has 10 samples or fewer (documented limitation).
    """
    t = np.asarray(time, dtype=float)
    th = np.asarray(angles, dtype=float)
    if th.ndim == 1:
        th = th[:, None]
    if t.shape[0] < 2:
        return np.zeros(t.shape[0])
    w = np.gradient(th, t, axis=0)
    fs = 1.0 / float(np.mean(np.diff(t)))
    if fs > 2.0 * cutoff_hz and t.shape[0] > 10:
        b, a = butter2_lowpass(cutoff_hz, fs)
        w = np.stack([filtfilt2(b, a, w[:, j]) for j in range(w.shape[1])], axis=1)
    return np.sqrt(np.sum(w * w, axis=1))


def recovery_time(time: ArrayLike, angles: ArrayLike, end_index: int = 0,
                  threshold: float = RECOVERY_VELOCITY_THRESHOLD,
                  cutoff_hz: float = RECOVERY_FILTER_HZ) -> float:
    """BenchBalance ``pi_recoverytime``: time after the perturbation until the body is still (s).

    The sway velocity of :func:`sway_velocity` must drop below ``threshold`` (0.015
    rad/s) and stay below it: the result is ``t_k - t_end`` for the first sample
    ``k >= end_index`` from which on every sample is below the threshold (``t_end`` =
    ``time[end_index]``, the end of the perturbation). ``nan`` if the velocity is still
    above the threshold at the last sample (not recovered within the run). "Stays below"
    makes the PI well defined where the velocity crosses zero during the push itself.

    Unit: s. Source: BenchBalance ``pi_recoverytime`` (threshold and filter).
    """
    t = np.asarray(time, dtype=float)
    if t.shape[0] == 0 or end_index >= t.shape[0]:
        return math.nan
    v = sway_velocity(t, angles, cutoff_hz)[end_index:]
    above = np.flatnonzero(v >= threshold)
    if above.size == 0:
        return 0.0
    k = int(above[-1]) + 1
    if k >= v.shape[0]:
        return math.nan
    return float(t[end_index + k] - t[end_index])


#: BenchBalance's description of a push (PIS.md 4: the first six entries of its output
#: vectors ``[perturbation_magnitude, _duration, _orientation_roll/_pitch/_yaw, _location,
#: body_sway | recovery_time]``), the keys of :func:`perturbation_summary`.
PERTURBATION_LABELS: tuple[str, ...] = (
    "perturbation_magnitude", "perturbation_duration", "perturbation_orientation_roll",
    "perturbation_orientation_pitch", "perturbation_orientation_yaw", "perturbation_location",
)


def perturbation_summary(time: ArrayLike, force: ArrayLike, point: ArrayLike | None = None,
                         ground_height: float = 0.0) -> dict[str, float] | None:
    """BenchBalance's description of a push, measured from the force the env applied.

    ``force[k]`` is the mean force over the step that ends at ``time[k]`` (``info
    ["push_force"]`` / ``["kick_force"]``, world). Returns ``None`` if no force acted,
    else (keys :data:`PERTURBATION_LABELS`): magnitude = the largest |F| (N), duration =
    the time it acted (s), orientation = the direction of the delivered impulse J = sum F
    dt: roll 0 (a force has none), pitch = its elevation atan2(J_z, |J_xy|) and yaw =
    atan2(J_y, J_x) in the world (deg; yaw 0 = forward, 90 = to the left), location = the
    height of the application point (``point``, e.g. ``info["push_point"]``, at the
    force's first sample) above ``ground_height`` (m; ``nan`` without ``point``).

    Source: BenchBalance (PIS.md 4: the perturbation's magnitude, duration, orientation
    and location head its output vectors).
    """
    t = np.asarray(time, dtype=float)
    F = np.asarray(force, dtype=float).reshape(-1, 3)
    n = np.linalg.norm(F, axis=1)
    on = n > 0.0
    if t.shape[0] < 2 or not on[1:].any():
        return None
    dt = np.diff(t)
    on[0] = False  # the reset sample: no step ended there
    J = (F[1:] * dt[:, None])[on[1:]].sum(axis=0)
    k = int(np.flatnonzero(on)[0])
    loc = math.nan if point is None else float(np.asarray(point, dtype=float).reshape(-1, 3)[k, 2] - ground_height)
    return {
        "perturbation_magnitude": float(n.max()),
        "perturbation_duration": float(dt[on[1:]].sum()),
        "perturbation_orientation_roll": 0.0,
        "perturbation_orientation_pitch": math.degrees(math.atan2(J[2], math.hypot(J[0], J[1]))),
        "perturbation_orientation_yaw": math.degrees(math.atan2(J[1], J[0])),
        "perturbation_location": loc,
    }


# --------------------------------------------------------------------------- CoP
def net_cop(wrench: ArrayLike, pos: ArrayLike, active: ArrayLike) -> tuple[Array, NDArray[np.bool_]]:
    """(T, 2) CoP of the summed support wrench of the active frames, and its validity, in
    the frame of the inputs (the world, or a moving surface's: :func:`to_surface_frame`).

    Per sample, the world-aligned wrenches ``(f_i, tau_i)`` at the frame origins ``x_i``
    of the active frames are summed about the world origin, ``f = sum f_i``,
    ``tau = sum (tau_i + x_i x f_i)``, and the CoP is the point of the horizontal plane
    ``z = z0`` (``z0``: the f_z-weighted mean height of the active frames) where the
    horizontal moment vanishes: ``p_x = (z0 f_x - tau_y) / f_z``,
    ``p_y = (z0 f_y + tau_x) / f_z``. A sample is valid if any frame is active.

    Args:
        wrench: (T, k, 6) ``info["contact_wrench"]`` (N, N m).
        pos: (T, k, 3) ``info["contact_pos"]`` (m).
        active: (T, k) ``info["contact_active"]``.
    """
    W = np.asarray(wrench, dtype=float)
    X = np.asarray(pos, dtype=float)
    m = np.asarray(active, dtype=bool)[..., None]
    f = np.where(m, W[..., :3], 0.0)
    tau = shift_wrenches(np.concatenate([f, np.where(m, W[..., 3:], 0.0)], axis=-1), X, 0.0)[..., 3:]  # at the origin
    F = f.sum(axis=1)
    T = tau.sum(axis=1)
    fz_i = f[..., 2]
    fz = F[:, 2]
    valid = m[..., 0].any(axis=1) & (fz > 1e-9)
    safe = np.where(valid, fz, 1.0)
    z0 = (fz_i * X[..., 2]).sum(axis=1) / safe
    p = np.stack([(z0 * F[:, 0] - T[:, 1]) / safe, (z0 * F[:, 1] + T[:, 0]) / safe], axis=1)
    p[~valid] = np.nan
    return p, valid


def decimate(time: ArrayLike, rate_hz: float) -> NDArray[np.intp]:
    """Indices of the samples on a ``1/rate_hz`` grid (at most one per grid cell).

    The first sample of each grid cell ``floor(t * rate_hz + 1e-6)`` is kept, so a
    1 kHz and a 50 Hz recording of the same motion give the same 50 Hz samples.
    """
    t = np.asarray(time, dtype=float)
    if t.shape[0] == 0:
        return np.zeros(0, dtype=np.intp)
    cell = np.floor(t * rate_hz + 1e-6).astype(np.int64)
    keep = np.ones(t.shape[0], dtype=bool)
    keep[1:] = cell[1:] != cell[:-1]
    return np.flatnonzero(keep)


def cop_pi_samples(time: ArrayLike, cop_xy: ArrayLike, rate_hz: float = COP_RATE_HZ,
                   cutoff_hz: float = COP_FILTER_HZ) -> tuple[Array, Array]:
    """The CoP samples the posturography PIs use: ``(time, cop)`` on the ``rate_hz`` grid.

    The CoP ``cop_xy`` (N, 2), sampled at the control rate (every env step), is first
    low-passed by :func:`lowpass_segments` (zero-phase 2nd-order Butterworth,
    ``cutoff_hz``) and then decimated to the ``rate_hz`` grid (:func:`decimate`). The
    filter removes what lies above the cut-off before decimation (no aliasing): the PIs
    of a 1 kHz CoP on a 1 kHz and on a 100 Hz grid agree (tested within 5 % on noisy
    quiet stance), while unfiltered the path length of a noisy CoP grows with the rate.
    A CoP recorded at a low rate (a pd-mode run's instantaneous 50 Hz samples) is
    aliased when it is recorded; filtering it afterwards cannot undo that.
    """
    t = np.asarray(time, dtype=float)
    p = lowpass_segments(t, cop_xy, cutoff_hz)
    idx = decimate(t, rate_hz)
    return t[idx], p[idx]


def posturography_cop(tr: dict[str, np.ndarray], feet: Sequence[int], *, settle_s: float = 0.0,
                      cop_rate_hz: float = COP_RATE_HZ, cop_filter_hz: float = COP_FILTER_HZ,
                      ) -> dict[str, Any]:
    """The CoP of a recorded run as the posturography PIs use it (see :func:`episode_pis`).

    The net CoP of the two ``feet`` (:func:`net_cop`) at every sample with
    ``time >= settle_s``, in the frame of the moving support surface when the run
    records one (``platform_pos``, optionally ``platform_quat``) and both feet stand on
    it (``platform_contacts``; otherwise in the world frame), filtered and decimated by
    :func:`cop_pi_samples`.

    Returns a dict: ``time`` (N,) and ``cop`` (N, 2) the PI samples (m; ``nan`` rows:
    no support), ``e_ap``/``e_ml`` the stance axes (:func:`stance_axes`, from the feet at
    reset), ``surface_frame`` (bool: the CoP is in the surface's frame), ``start_index``
    (the first recorded sample after the settle window), ``raw_time`` / ``raw_cop`` the
    unfiltered CoP at every sample from ``start_index`` on.
    """
    t = np.asarray(tr["time"], dtype=float)
    pos = tr["contact_pos"]
    fi = list(feet)
    e_ap, e_ml = stance_axes(pos[0, fi[0]], pos[0, fi[1]])
    i0 = min(int(np.searchsorted(t, settle_s - 1e-9)), len(t) - 1)
    q = slice(i0, None)
    on = np.asarray(tr["platform_contacts"][0], bool) if "platform_contacts" in tr else np.ones(pos.shape[1], bool)
    surface = "platform_pos" in tr and bool(on[fi].all())
    sp = tr["platform_pos"][q] if surface else None
    sq = tr["platform_quat"][q] if surface and "platform_quat" in tr else None
    pos_s, wrench_s = to_surface_frame(pos[q][:, fi], sp, sq, wrench=tr["contact_wrench"][q][:, fi])
    raw, _ = net_cop(wrench_s, pos_s, tr["contact_active"][q][:, fi])
    tg, cop = cop_pi_samples(t[q], raw, cop_rate_hz, cop_filter_hz)
    return {"time": tg, "cop": cop, "e_ap": e_ap, "e_ml": e_ml, "surface_frame": surface,
            "start_index": i0, "raw_time": t[q], "raw_cop": raw}


def cop_path_length(cop_xy: ArrayLike, e_ap: ArrayLike = (1.0, 0.0),
                    e_ml: ArrayLike = (0.0, 1.0)) -> tuple[float, float, float]:
    """BEAT ``pl``, ``plap``, ``plml``: CoP path length (m).

    ``pl = sum_k sqrt(dx_k^2 + dy_k^2)``, ``plap = sum_k |dx_k|``, ``plml = sum_k |dy_k|``
    with ``dx``/``dy`` the increments along AP (``e_ap``) and ML (``e_ml``). Rows with a
    ``nan`` (CoP undefined, e.g. no support) split the path: increments across them are
    not counted. (The BEAT code uses ``sqrt(sum dx^2)`` for the static ``plap``: a bug.)

    Args:
        cop_xy: (N, 2) CoP samples (m), normally decimated to a fixed rate.
    Unit: m. Source: BEAT ``pl``/``plap``/``plml``.
    """
    p = np.asarray(cop_xy, dtype=float)
    if p.shape[0] < 2:
        return (0.0, 0.0, 0.0) if p.shape[0] == 1 and np.isfinite(p).all() else (math.nan,) * 3
    d = np.diff(p, axis=0)
    d = d[np.isfinite(d).all(axis=1)]
    if d.shape[0] == 0 and not np.isfinite(p).all(axis=1).any():
        return (math.nan,) * 3
    dap = d @ np.asarray(e_ap, float)
    dml = d @ np.asarray(e_ml, float)
    return float(np.hypot(dap, dml).sum()), float(np.abs(dap).sum()), float(np.abs(dml).sum())


def cop_mean_velocity(time: ArrayLike, cop_xy: ArrayLike) -> float:
    """Mean CoP velocity (sway velocity): path length over the time it took (m/s).

    ``v = sum_k ||p_{k+1} - p_k|| / sum_k (t_{k+1} - t_k)`` over the increments between
    two finite samples (as in :func:`cop_path_length`, the time across a gap without
    support is not counted); ``nan`` without such an increment.

    Unit: m/s. Source: posturography's mean sway velocity (path length / duration);
    BEAT has no velocity PI.
    """
    t = np.asarray(time, dtype=float)
    p = np.asarray(cop_xy, dtype=float)
    if p.shape[0] < 2:
        return math.nan
    d = np.diff(p, axis=0)
    ok = np.isfinite(d).all(axis=1)
    dt = float(np.diff(t)[ok].sum())
    if not ok.any() or dt <= 0.0:
        return math.nan
    return float(np.hypot(d[ok, 0], d[ok, 1]).sum() / dt)


def confidence_ellipse_area(cop_xy: ArrayLike, chi2: float = CHI2_95_2DOF) -> float:
    """BEAT ``ea``: area of the 95 % confidence ellipse of the CoP samples (m^2).

    ``EA = pi * chi2 * sqrt(lambda_1 lambda_2)``, with ``lambda_i`` the eigenvalues of the
    sample covariance (``ddof = 1``) of the finite samples and ``chi2`` = the 0.95
    quantile of chi^2 with 2 degrees of freedom (5.991). ``nan`` with fewer than 3
    samples.

    Unit: m^2. Source: BEAT ``ea``.
    """
    p = np.asarray(cop_xy, dtype=float)
    p = p[np.isfinite(p).all(axis=1)]
    if p.shape[0] < 3:
        return math.nan
    lam = np.linalg.eigvalsh(np.cov(p, rowvar=False, ddof=1))
    return float(math.pi * chi2 * math.sqrt(max(float(lam[0] * lam[1]), 0.0)))


# --------------------------------------------------------------------------- contacts
def quat_to_matrix(q: ArrayLike) -> Array:
    """(..., 4) unit quaternions (w, x, y, z) -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def to_surface_frame(pos: ArrayLike, surface_pos: ArrayLike | None = None, surface_quat: ArrayLike | None = None,
                     wrench: ArrayLike | None = None, on_surface: ArrayLike | None = None) -> tuple[Array, Array | None]:
    """Frame positions (and world-aligned wrenches at them) in the frame of a moving
    support surface: ``p_rel = R_s^T (p - x_s)``, ``(f, tau)_rel = (R_s^T f, R_s^T tau)``
    (what a force plate fixed to the surface measures); unchanged where the surface pose
    is not given, and for the frames that do not stand on it (``on_surface``).

    Args:
        pos: (T, k, 3) frame positions (``info["contact_pos"]``).
        surface_pos: optional (T, 3) surface origin (``info["platform_pos"]``).
        surface_quat: optional (T, 4) surface orientation (w, x, y, z) (``info["platform_quat"]``).
        wrench: optional (T, k, 6) world-aligned wrenches at ``pos`` (``info["contact_wrench"]``).
        on_surface: optional (k,) mask of the frames on the surface (``info["platform_contacts"]``;
            default: all): e.g. the rocker under one foot, the other on a fixed pedestal.
    Returns:
        (positions, wrenches or None) in the surface frame.
    """
    X0 = X = np.asarray(pos, dtype=float)
    W0 = W = None if wrench is None else np.asarray(wrench, dtype=float)
    if surface_pos is not None:
        X = X - np.asarray(surface_pos, dtype=float)[:, None, :]
    if surface_quat is not None:
        R = quat_to_matrix(surface_quat)  # (T, 3, 3)
        X = np.einsum("tji,tkj->tki", R, X)  # R^T x
        if W is not None:
            W = np.concatenate([np.einsum("tji,tkj->tki", R, W[..., :3]),
                                np.einsum("tji,tkj->tki", R, W[..., 3:])], axis=-1)
    if on_surface is not None and (surface_pos is not None or surface_quat is not None):
        off = ~np.asarray(on_surface, dtype=bool)
        if off.any():
            X = X.copy()
            X[:, off] = X0[:, off]
            if W is not None:
                W = W.copy()
                W[:, off] = W0[:, off]
    return X, W


def contact_slip(pos: ArrayLike, active: ArrayLike, surface_pos: ArrayLike | None = None,
                 surface_quat: ArrayLike | None = None, on_surface: ArrayLike | None = None) -> float:
    """Support-contact slip: max horizontal displacement of an active frame from its touchdown (m).

    For each frame and each interval in which it is active, the horizontal distance of the
    frame origin from where it was at the first sample of that interval; the PI is the max
    over frames, intervals and samples (0 if no frame is ever active). Positions are taken
    relative to the supporting surface when its pose is given (a moving platform:
    ``p_rel = R_s^T (p - x_s)``; "horizontal" then means the surface's x-y plane),
    otherwise in the world frame.

    Args:
        pos: (T, k, 3) frame positions (``info["contact_pos"]``).
        active: (T, k) ``info["contact_active"]``.
        surface_pos: optional (T, 3) surface origin (``info["platform_pos"]``).
        surface_quat: optional (T, 4) surface orientation (w, x, y, z) (``info["platform_quat"]``).
        on_surface: optional (k,) mask of the frames on the surface (default: all; the
            others' slip is measured in the world frame).
    Unit: m. Source: wbc-bench (issue [D]; feet must not slide, thesis 3.4).
    """
    X, _ = to_surface_frame(pos, surface_pos, surface_quat, on_surface=on_surface)
    A = np.asarray(active, dtype=bool)
    T = X.shape[0]
    if T == 0 or not A.any():
        return 0.0
    idx = np.arange(T)[:, None]
    prev = np.zeros_like(A)
    prev[1:] = A[:-1]
    rise = A & ~prev
    start = np.maximum.accumulate(np.where(rise, idx, 0), axis=0)  # (T, k)
    k = np.arange(A.shape[1])[None, :]
    d = X[:, :, :2] - X[start, k, :2]
    dist = np.hypot(d[..., 0], d[..., 1])
    return float(dist[A].max())


def measured_contact_model(frame) -> ContactModel:
    """The thesis contact model of a :class:`~wbc_bench.wbc.robot_spec.ContactFrame` for the measured check.

    Rectangular frames (feet, knee pads): :class:`RectangularContact` (3.42) with the
    frame's ``px``/``py`` rectangle and ``mu``; point frames (hands): :class:`PointContact`
    (3.44). ``f_min = 0``: the measured wrench only has to be physically feasible for the
    model (the controllers' f_min is a safety margin of theirs, not a physical limit).
    """
    if frame.kind == "rectangular":
        return RectangularContact(frame.px[0], frame.px[1], frame.py[0], frame.py[1], frame.mu, 0.0)
    if frame.kind == "point":
        return PointContact(0.0)
    raise ValueError(f"contact frame {frame.name!r}: unknown kind {frame.kind!r}")


def contact_wrench_margin(local_wrench: ArrayLike, active: ArrayLike,
                          models: Sequence[ContactModel]) -> tuple[float, float]:
    """Measured contact-wrench margin to the contact model, and the fraction of violations.

    Per active frame i and sample t: ``m_it = ContactModel.margin(F_it)`` =
    ``min_rows (b - A F) / ||A_row||`` of the measured local wrench ``F_it``
    (``info["contact_wrench_local"]``), positive inside the model's polyhedron. Returns
    ``(min_{i,t active} m_it, fraction of active (i, t) with m_it < 0)``; ``(nan, nan)``
    if no frame is ever active. Vectorized over samples, identical to calling
    :meth:`~wbc_bench.wbc.contacts.ContactModel.margin` per sample (tested).

    Unit: N (rows normalized; N m counted like N), 1. Source: thesis 3.4 (3.42, 3.44);
    wbc-bench.
    """
    W = np.asarray(local_wrench, dtype=float)
    A = np.asarray(active, dtype=bool)
    mins, n_act, n_bad = [], 0, 0
    for i, model in enumerate(models):
        sel = A[:, i]
        if not sel.any():
            continue
        Am, b = model.local_rows()
        m = ((b[None, :] - W[sel, i, :] @ Am.T) / np.linalg.norm(Am, axis=1)[None, :]).min(axis=1)
        mins.append(float(m.min()))
        n_act += m.shape[0]
        n_bad += int(np.count_nonzero(m < 0.0))
    if not mins:
        return math.nan, math.nan
    return min(mins), n_bad / n_act


# --------------------------------------------------------------------------- effort
def max_torque_ratio(tau_ratio_max: ArrayLike) -> float:
    """Max joint-torque ratio ``max_t max_j |tau_j| / tau_max,j`` over the run (1).

    Source: wbc-bench (thesis 6.14 torque limits; Fig. 9.6 uses % of the limit).
    """
    r = np.asarray(tau_ratio_max, dtype=float)
    return float(r.max()) if r.size else math.nan


def torque_saturation_fraction(tau_ratio_max: ArrayLike, tol: float = 1e-9) -> float:
    """Fraction of the steps in which some joint torque reached its limit:
    ``max_j |tau_j| / tau_max,j >= 1 - tol`` (``info["tau_ratio_max"]``; an action of
    +-1 in torque mode, or the PD clamped at tau_max in pd mode). ``nan`` without steps.

    Unit: 1. Source: wbc-bench (the torque limits (6.112) the cQP is meant to respect).
    """
    r = np.asarray(tau_ratio_max, dtype=float)
    return float(np.mean(r >= 1.0 - tol)) if r.size else math.nan


def mechanical_energy(energy_abs: ArrayLike) -> float:
    """Mechanical energy of the joints ``int sum_j |tau_j qdot_j| dt`` (J), sum of ``info["energy_abs"]``.

    Source: wbc-bench (cost of transport style effort measure).
    """
    return float(np.sum(np.asarray(energy_abs, dtype=float)))


def injected_energy(energy_in: ArrayLike) -> float:
    """Energy the controller injects ``int qdot^T tau dt`` (J), sum of ``info["energy_in"]``.

    Positive: net energy flows from the actuators into the robot. Source: thesis
    Fig. 6.10 (passivity measure of MCB vs MCB-PC).
    """
    return float(np.sum(np.asarray(energy_in, dtype=float)))


# --------------------------------------------------------------------------- category
@dataclass(frozen=True)
class LevelOutcome:
    """One ladder level under the DYSTURBANCE rule."""

    name: str
    value: float
    n_runs: int
    fall_rate: float
    status: str  # "stable" (p = 0), "partial" (0 < p < 0.30) or "failed" (p >= 0.30)


def dysturbance_rule(names: Sequence[str], values: Sequence[float], falls: Sequence[Sequence[float]],
                     threshold: float = FAIL_THRESHOLD) -> tuple[list[LevelOutcome], float, float]:
    """DYSTURBANCE failure rule over a ladder: level statuses, stability margin, max survived.

    Per level (condition) the fall rate ``p = mean(Fall_check)`` over its runs gives the
    status ``stable`` (p = 0), ``partial`` (0 < p < ``threshold``) or ``failed``
    (p >= ``threshold``, 0.30; ``Global_stability_margins.m``). The levels are given in
    ladder order, from easy to hard. The global **stability margin** is the value of the
    first failed level (for a ladder whose value grows with difficulty, as an impulse or
    an amplitude, this is DYSTURBANCE's *minimum failing amplitude*; ladder order also
    covers ladders whose value falls with difficulty, e.g. a friction coefficient);
    ``nan`` if no level failed (the ladder is saturated). The **max survived** value is
    that of the last level before the first failed one — e.g. the max survived push
    impulse (N s) or platform amplitude — ``nan`` if the first level failed. Levels
    without runs (``falls`` empty) have the status ``missing`` and are skipped.

    Args:
        names, values: level names and their ladder values, easy to hard.
        falls: per level, the ``fall_check`` (0/1) of each run.
    Returns:
        (outcomes, margin, max_survived).
    Source: DYSTURBANCE ``Global_stability_margins.m`` (as specified in PIS.md 3).
    """
    out: list[LevelOutcome] = []
    for n, v, f in zip(names, values, falls, strict=True):
        f = np.asarray(f, dtype=float)
        p = float(f.mean()) if f.size else math.nan
        status = "stable" if p == 0.0 else ("failed" if p >= threshold - 1e-12 else "partial")
        if f.size == 0:
            status = "missing"
        out.append(LevelOutcome(str(n), float(v), int(f.size), p, status))
    margin = max_survived = math.nan
    for o in out:
        if o.status == "failed":
            margin = o.value
            break
        if o.status != "missing":
            max_survived = o.value
    return out, margin, max_survived


# --------------------------------------------------------------------------- one episode
#: Keys of :func:`episode_pis`, in table order.
PI_KEYS: tuple[str, ...] = (
    "fall_check", "success", "time_to_fall_s", "survival_time_s",
    "com_error_rms_m", "com_error_max_m",
    "body_sway_deg", "body_sway_ap_deg", "body_sway_ml_deg", "recovery_time_s",
    "cop_path_length_m", "cop_path_length_ap_m", "cop_path_length_ml_m", "cop_mean_velocity_m_s",
    "cop_ellipse_area_m2",
    "contact_slip_max_m", "contact_margin_min_N", "contact_violation_frac",
    "tau_ratio_max", "energy_mech_J", "energy_injected_J",
    "n_steps", "clipped_actions", "diverged", "torque_saturation_frac",
)

#: PIs of the controller's own health, from the policy's ``diagnostics`` (the evaluation
#: runner adds them to each episode's PIs; ``nan`` for a policy that does not report them).
CONTROLLER_PI_KEYS: tuple[str, ...] = ("qp_fallback_ticks", "qp_ls_fallback_ticks", "null_space_fallback_ticks",
                                       "estimator_faults", "bad_obs_ticks")


def episode_pis(tr: dict[str, np.ndarray], *, feet: Sequence[int], models: Sequence[ContactModel],
                cop_rate_hz: float = COP_RATE_HZ, cop_filter_hz: float = COP_FILTER_HZ, settle_s: float = 0.0,
                rest_index: int = 0, perturbation_end_index: int = 0, diverged: bool = False) -> dict[str, float]:
    """All per-episode PIs of one recorded run (row 0: the reset sample, then one row per step).

    Args:
        tr: arrays ``time`` (T,), ``fallen`` (T,), ``com_pos`` (T,3), optional
            ``com_desired`` (T,3), ``ankle_pos`` (T,2,3) (the two ankle points of
            ``feet``), ``contact_wrench``/``contact_wrench_local`` (T,k,6),
            ``contact_pos`` (T,k,3), ``contact_active`` (T,k), ``tau_ratio_max``,
            ``energy_abs``, ``energy_in`` (T,), ``clip_count`` (T,); optional
            ``platform_pos`` (T,3) / ``platform_quat`` (T,4) of a moving support surface
            and ``platform_contacts`` (T,k) (the frames on it; default all): the slip PI
            is then measured relative to it, and the CoP PIs too when both feet stand on
            it (the orientation is used only together with the position).
        feet: indices (into the k contact frames) of the left and right support feet.
        models: the measured contact model of each contact frame.
        cop_rate_hz: rate of the grid the CoP PIs sample the filtered CoP on (every
            control mode is scored on the same grid; default 50 Hz, the pd-mode rate).
        cop_filter_hz: cut-off of the zero-phase 2nd-order Butterworth low-pass applied
            to the CoP at the recorded rate before the grid (default 10 Hz;
            :func:`posturography_cop`).
        settle_s: the CoP, contact-slip and contact-margin PIs ignore the samples with
            ``time < settle_s`` (the spawn transient after reset, identical for every
            policy); all other PIs use the whole run.
        rest_index, perturbation_end_index: sample of the rest posture before the
            perturbation and of the end of the perturbation (0: the reset sample).
        diverged: the run ended because the physics diverged (``tr`` holds the samples
            before it): ``diverged`` = 1 and ``success`` = 0, the other PIs describe
            the run up to the divergence.
    Returns:
        a dict with the keys :data:`PI_KEYS` (floats; ``nan`` where undefined).
    """
    t = tr["time"]
    steps = slice(1, None)  # the reset sample has no action
    fallen = tr["fallen"][steps]
    fc = fall_check(fallen)
    ref = tr["com_desired"][steps] if "com_desired" in tr else tr["com_pos"][0]
    rms, emax = com_tracking_error(tr["com_pos"][steps], ref)
    pos = tr["contact_pos"]
    e_ap, e_ml = stance_axes(pos[0, feet[0]], pos[0, feet[1]])
    ankle = tr["ankle_pos"].mean(axis=1)
    sway, sway_ap, sway_ml = body_sway(tr["com_pos"], ankle, e_ap, e_ml, rest_index)
    rec = math.nan
    if not fc:
        ang = sway_angles(tr["com_pos"], ankle, e_ap, e_ml)
        rec = recovery_time(t, ang, perturbation_end_index)
    fi = list(feet)
    q = slice(min(int(np.searchsorted(t, settle_s - 1e-9)), len(t) - 1), None)  # after the settle window
    act = tr["contact_active"][q]
    # relative to a moving surface only when its origin is known (a rotation about an
    # unknown origin would add a spurious displacement): the slip of each frame on the
    # surface under it; the CoP likewise (posturography_cop: a force plate on the
    # platform, as in BEAT, when both feet stand on it)
    surface = (tr["platform_pos"][q], tr["platform_quat"][q] if "platform_quat" in tr else None) \
        if "platform_pos" in tr else (None, None)
    on = np.asarray(tr["platform_contacts"][0], bool) if "platform_contacts" in tr else np.ones(pos.shape[1], bool)
    pc = posturography_cop(tr, fi, settle_s=settle_s, cop_rate_hz=cop_rate_hz, cop_filter_hz=cop_filter_hz)
    cop = pc["cop"]
    pl, plap, plml = cop_path_length(cop, e_ap, e_ml)
    vel = cop_mean_velocity(pc["time"], cop)
    ea = confidence_ellipse_area(cop)
    margin, viol = contact_wrench_margin(tr["contact_wrench_local"][q], act, models)
    ttf = time_to_fall(t[steps], fallen)
    return {
        "fall_check": fc,
        "success": 0.0 if diverged else 1.0 - fc,
        "time_to_fall_s": ttf,
        "survival_time_s": float(ttf if fc else t[-1]),
        "com_error_rms_m": rms,
        "com_error_max_m": emax,
        "body_sway_deg": sway,
        "body_sway_ap_deg": sway_ap,
        "body_sway_ml_deg": sway_ml,
        "recovery_time_s": rec,
        "cop_path_length_m": pl,
        "cop_path_length_ap_m": plap,
        "cop_path_length_ml_m": plml,
        "cop_mean_velocity_m_s": vel,
        "cop_ellipse_area_m2": ea,
        "contact_slip_max_m": contact_slip(pos[q], act, *surface, on_surface=on),
        "contact_margin_min_N": margin,
        "contact_violation_frac": viol,
        "tau_ratio_max": max_torque_ratio(tr["tau_ratio_max"][steps]),
        "energy_mech_J": mechanical_energy(tr["energy_abs"]),
        "energy_injected_J": injected_energy(tr["energy_in"]),
        "n_steps": float(len(t) - 1),
        "clipped_actions": float(tr["clip_count"][-1]) if len(tr["clip_count"]) else 0.0,
        "diverged": float(bool(diverged)),
        "torque_saturation_frac": torque_saturation_fraction(tr["tau_ratio_max"][steps]),
    }
