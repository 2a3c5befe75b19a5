"""``wbc-bench export-eurobench``: EUROBENCH input files and PI files per run.

The export follows the conventions of the EUROBENCH testbeds each category mirrors
(:data:`CATEGORY_TESTBEDS`; ``docs/eurobench.md`` has the table and how to run
EUROBENCH's own PI code on the files). Layout (``/work/shared/PIS.md`` section 1;
``subject`` = the policy, ``cond`` = the category and level, ``run`` = the seed)::

    DIR/subject_<policy>_info.yaml                     the robot and the controller
    DIR/<run>/                                         <run> = subject_<policy>_cond_<category>-<level>_run_<seed>
        <run>_info.yaml             robot, controller, protocol, seed, level, testbed, valid sample ranges
        condition_<category>-<level>.yaml              controlled variables (lowercase key: value)
        pi/<name>.yaml              one file per PI: type, measure_unit, [label,] value
      with a recorded trajectory (``wbc-bench evaluate --save-trajectories DIR``):
        <run>_platformData.csv      BEAT platform data: the CoP samples of the posturography PIs
        <run>_platformPose.csv      (moving support surface) its pose at every step
        <run>_pushData.csv          (a push) the applied force at every step
        <run>_testbed.yaml          (a push) DYSTURBANCE-style testbed/protocol description
        <run>_jointAngles.csv, _jointStates.csv, _jointTorques.csv, _wrench.csv, _grf.csv, _com.csv

**BEAT platform data** (``pi_beat``'s ``posturographic_routine_*`` read it by column
name): ``time;protocol_number;alfa;beta;gamma;platform_x;platform_y;platform_z;CoP_x;CoP_y;
pert_direction``. Its rows are exactly the samples the suite's CoP PIs use
(:func:`~wbc_bench.scoring.pis.posturography_cop`): the net foot CoP after the settle
window, low-passed (zero-phase 2nd-order Butterworth, 10 Hz, at the control rate) and
decimated to 50 Hz, in the frame of the platform when both feet stand on one (a force
plate on the platform), else in the world, from its first to its last sample with foot
support (a gap without support inside the run is a row of ``nan`` CoP, which BEAT's
``fillgaps`` interpolates). ``CoP_x``/``CoP_y`` (mm) are the CoP along the stance's AP
(forward) and ML (to the left) axes; ``alfa``/``beta``/``gamma`` (rad) the platform's
rotation since reset about the ML axis (pitch, positive: toes down), the AP axis (roll,
positive: left side up) and the vertical (yaw), ``platform_x/_y/_z`` (mm) its
displacement since reset along AP, ML and up (0 on fixed ground). ``protocol_number`` is
the BEAT protocol the run mirrors (3 static, 4 compliant/unlocked surface, 5 step
perturbation, 7 sinusoidal perturbation; 3 for a category without a BEAT counterpart:
the suite's CoP PIs are BEAT's static-balance formulas over the run), ``pert_direction``
the direction index of a protocol 5/7 run on every row (5: 1..8 = N..NW, N forward, E to
the right; 7: 1 AP, 2 ML), else 0. BEAT's formulas on this file (path length, AP/ML
path, 95 % ellipse) give the suite's ``cop_*`` PIs (tested).

**Robot CSVs**: ``;``-separated, one header row whose labels carry their units
(``time [s];left_hip_pitch [deg]``...), every recorded sample from the reset on (the
settle window and a fall are marked in ``<run>_info.yaml``, ``valid``). Vectors are in
the ISB frame of the EUROBENCH data format (x forward, y up, z to the right):
``(x, y, z)_ISB = (x, z, -y)`` of wbc-bench's world frame (z up). ``jointAngles`` (deg)
and ``jointStates`` (rad, rad/s) are the encoder readings (hinge angles, not Cardan
angles); ``jointTorques`` (Nm) the applied torques; ``wrench`` the wrench the ground
exerts on the robot at each contact frame, world-aligned at the frame origin; ``grf`` its
resultant over the support feet, ``p`` the (unfiltered, world) CoP of
:func:`~wbc_bench.scoring.pis.net_cop` and ``t`` the free moment about it, from the first
to the last sample with foot support (no rows without a CoP at its ends); ``com`` the
whole-body CoM. ``platformPose``: ``x,y,z`` (m, ISB) and the quaternion ``qw,qx,qy,qz``
(ISB axes) of the support surface's frame. ``pushData`` (DYSTURBANCE's
``contact_force [N]`` and BenchBalance's push description): the force the env applied
(N, ISB), its magnitude, its application point (m, ISB; when the env reports it) and the
``fallen`` flag (0/1) of every sample.

**PI files**: ``type`` (``'scalar'``/``'vector'``), ``measure_unit``, ``label`` (vectors)
and ``value`` (``.nan`` where undefined). Every PI of the results under its wbc-bench
name (``body_sway`` and ``cop_path_length`` as vectors), and under the names of the
protocols that define it: BEAT's ``pi_pl``, ``pi_plap``, ``pi_plml``, ``pi_ea`` (and for
protocol 5/7 runs ``pi_plp``/``pi_eap``, labelled by direction, the run's direction
filled), DYSTURBANCE's ``Fall_check``, and for the runs with a push BenchBalance's
``pi_bodysway`` / ``pi_recoverytime`` vectors ``[perturbation_magnitude N, _duration s,
_orientation_roll/_pitch/_yaw deg (world; yaw 0 = forward), _location m (height of the
application point above the soles), body_sway deg | recovery_time s]``. A results file
without trajectories gives the info, condition and PI files only.

Names keep ``_`` as the field separator: ``_`` and other characters outside
``[A-Za-z0-9.-]`` in policy, category and level names become ``-`` (``pd_hold`` ->
``pd-hold``).

``DIR`` must be a new or empty directory; an existing non-empty one is refused
(:class:`ExportError`) unless ``force=True`` (CLI ``--force``), which overwrites the
files of the same names and leaves any other file in ``DIR`` as it is. A ``DIR`` that is
an existing file (or lies below one) is always refused. Nothing is written before these
checks and the reading of the results file pass.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wbc_bench.scoring.pis import (
    CONTROLLER_PI_KEYS,
    COP_FILTER_HZ,
    COP_RATE_HZ,
    PERTURBATION_LABELS,
    PI_KEYS,
    net_cop,
    posturography_cop,
    quat_to_matrix,
)
from wbc_bench.scoring.results import atomic_write_text, read_results
from wbc_bench.wbc.spatial import shift_wrenches

__all__ = ["export_eurobench", "pi_yaml", "to_isb", "EUROBENCH_NAMES", "PI_UNITS", "CATEGORY_TESTBEDS",
           "BEAT_PLATFORM_COLUMNS", "beat_protocol", "platform_angles", "ExportError", "check_output_dir"]


class ExportError(ValueError):
    """An output directory that cannot or must not be written (names the path)."""


def check_output_dir(out: str | Path, force: bool = False) -> Path:
    """``out`` as a :class:`Path` if it can be the export directory: not an existing file,
    no existing file among its parents, and (unless ``force``) not a non-empty directory."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ExportError(f"--out {out}: is an existing file, not a directory")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ExportError(f"--out {out}: {parent} is an existing file, not a directory")
            break
    if out.is_dir() and not force and any(out.iterdir()):
        raise ExportError(f"--out {out}: directory is not empty; choose a new directory or pass --force to "
                          "overwrite the files of the same names")
    return out


#: Unit of each PI (the ``measure_unit`` of its file; ``-``: dimensionless).
PI_UNITS: dict[str, str] = {
    "fall_check": "-", "success": "-", "time_to_fall_s": "s", "survival_time_s": "s",
    "com_error_rms_m": "m", "com_error_max_m": "m",
    "body_sway_deg": "deg", "body_sway_ap_deg": "deg", "body_sway_ml_deg": "deg", "recovery_time_s": "s",
    "cop_path_length_m": "m", "cop_path_length_ap_m": "m", "cop_path_length_ml_m": "m",
    "cop_mean_velocity_m_s": "m/s", "cop_ellipse_area_m2": "m^2",
    "contact_slip_max_m": "m", "contact_margin_min_N": "N", "contact_violation_frac": "-",
    "tau_ratio_max": "-", "energy_mech_J": "J", "energy_injected_J": "J",
    "n_steps": "-", "clipped_actions": "-", "diverged": "-", "torque_saturation_frac": "-",
    "qp_fallback_ticks": "-", "qp_ls_fallback_ticks": "-", "null_space_fallback_ticks": "-",
    "estimator_faults": "-", "bad_obs_ticks": "-",
}

#: PIs exported as one vector file each: name -> (label, source PI keys).
VECTOR_PIS: dict[str, tuple[list[str], list[str]]] = {
    "body_sway": (["total", "ap", "ml"], ["body_sway_deg", "body_sway_ap_deg", "body_sway_ml_deg"]),
    "cop_path_length": (["pl", "plap", "plml"], ["cop_path_length_m", "cop_path_length_ap_m", "cop_path_length_ml_m"]),
}

#: BenchBalance's output vectors (PIS.md 4): the push's description, then the PI.
BENCHBALANCE_PIS: dict[str, str] = {"pi_bodysway": "body_sway_deg", "pi_recoverytime": "recovery_time_s"}

#: PIs also written under their EUROBENCH file names: BEAT's (``pi_beat`` writes
#: ``pi_pl.yaml``, ``pi_plap.yaml``, ``pi_plml.yaml``, ``pi_ea.yaml``) and DYSTURBANCE's
#: ``Fall_check.yaml``.
EUROBENCH_NAMES: dict[str, str] = {
    "pi_pl": "cop_path_length_m", "pi_plap": "cop_path_length_ap_m", "pi_plml": "cop_path_length_ml_m",
    "pi_ea": "cop_ellipse_area_m2", "Fall_check": "fall_check",
}

#: BEAT's per-direction PIs of the perturbation protocols: name -> (PI key, unit).
BEAT_DIRECTION_PIS: dict[str, tuple[str, str]] = {"pi_plp": ("cop_path_length_m", "m"),
                                                  "pi_eap": ("cop_ellipse_area_m2", "m^2")}

#: Direction labels of BEAT's step (5) and sinusoidal (7) perturbation protocols.
BEAT_DIRECTIONS: dict[int, list[str]] = {5: ["N", "NE", "E", "SE", "S", "SW", "W", "NW"],
                                         7: ["AP", "ML", "V", "M"]}

#: BEAT protocol names (``eurobench_protocol:data/beat.yaml``).
BEAT_PROTOCOLS: dict[int, str] = {3: "static balance - even surface", 4: "static balance - uneven surface",
                                  5: "step perturbation - even surface", 7: "sinusoidal perturbation"}

#: Columns of the BEAT platform-data file, in order.
BEAT_PLATFORM_COLUMNS: tuple[str, ...] = ("time", "protocol_number", "alfa", "beta", "gamma", "platform_x",
                                          "platform_y", "platform_z", "CoP_x", "CoP_y", "pert_direction")

#: Per category, the EUROBENCH testbeds (and their protocols) it mirrors.
CATEGORY_TESTBEDS: dict[str, dict[str, Any]] = {
    "stand": {"testbeds": ["BEAT"], "mirrors": "BEAT protocol 3, static balance on the locked platform"},
    "push": {"testbeds": ["DYSTURBANCE", "BenchBalance"],
             "mirrors": "DYSTURBANCE protocol 1 (impulsive disturbance) and BenchBalance's push, a force pulse "
                        "on the pelvis instead of a pendulum"},
    "platform_tilt": {"testbeds": ["BEAT"],
                      "mirrors": "BEAT protocol 7 (sinusoidal perturbation; a step/ramp profile: protocol 5)"},
    "platform_translation": {"testbeds": ["BEAT"],
                             "mirrors": "BEAT protocol 5 (step perturbation, position control), the step being a "
                                        "translation of the platform instead of a tilt"},
    "compliant_mat": {"testbeds": ["BEAT", "BenchBalance"],
                      "mirrors": "BEAT protocol 4 (stance on a compliant surface) with a BenchBalance lateral kick"},
    "body_sway": {"testbeds": ["BEAT", "BenchBalance"],
                  "mirrors": "BEAT protocol 4 (stance on an unlocked platform; here sway-referenced) after a "
                             "BenchBalance push"},
    "slope": {"testbeds": ["BenchBalance"], "mirrors": "BenchBalance push, on an incline"},
    "hand_support": {"testbeds": ["BenchBalance"], "mirrors": "BenchBalance push, on one foot and one hand"},
    "box_lift": {"testbeds": ["CSIC box lifting"], "mirrors": "CSIC box lifting (bearing weight)"},
}

_BEAT_CATEGORY = {"stand": 3, "compliant_mat": 4, "body_sway": 4, "platform_translation": 5}


def beat_protocol(category: str, env_kwargs: dict[str, Any] | None = None) -> tuple[int, int]:
    """``(protocol_number, pert_direction)`` of a run's BEAT platform data.

    Stand: 3; compliant mat and body-sway platform: 4; platform translation: 5 (a sine
    profile: 7) with the direction of the translation (5: the 8 cardinal directions, N =
    forward (``direction`` 0 deg), E = to the right; 7: 1 = AP, 2 = ML); platform tilt: 7
    (a step or ramp profile: 5) with 1 = AP (pitch) / 2 = ML (roll) (5: N = toes down, E =
    right side down); every other category 3 (no BEAT counterpart; BEAT's static-balance
    formulas are the suite's CoP PIs), direction 0.
    """
    kw = env_kwargs or {}
    if category == "platform_tilt":
        roll = kw.get("axis", "pitch") == "roll"
        if kw.get("profile", "sine") == "sine":
            return 7, 2 if roll else 1
        return 5, 3 if roll else 1  # pitch +: toes down (N); roll +: left side up, right down (E)
    if category == "platform_translation":
        phi = float(kw.get("direction", 0.0))
        if kw.get("profile", "step") == "sine":
            return 7, 2 if round(phi / 90.0) % 2 else 1
        return 5, int(round((-phi % 360.0) / 45.0)) % 8 + 1  # clockwise from forward: N, NE (forward-right), ...
    return _BEAT_CATEGORY.get(category, 3), 0


def to_isb(v: np.ndarray) -> np.ndarray:
    """(..., 3) world (z up) -> ISB (x forward, y up, z right): ``(x, z, -y)``."""
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 0], v[..., 2], -v[..., 1]], axis=-1)


def platform_angles(quat: np.ndarray, e_ap: np.ndarray, e_ml: np.ndarray) -> np.ndarray:
    """(T, 3) BEAT's ``alfa, beta, gamma`` (rad) of a surface's orientation ``quat`` (T, 4).

    The rotation since the first sample, ``R = R_t R_0^T``, expressed in the stance
    basis ``(e_ap, e_ml, z)`` and decomposed as ``Rz(gamma) Ry(alfa) Rx(beta)``: ``alfa``
    about the ML axis (pitch, the AP tilt), ``beta`` about the AP axis (roll, the ML
    tilt), ``gamma`` about the vertical; ``acos(cos alfa cos beta)`` is the tilt of the
    surface normal (BEAT's theta).
    """
    R = quat_to_matrix(quat)
    R = R @ R[0].T
    B = np.array([[e_ap[0], e_ml[0], 0.0], [e_ap[1], e_ml[1], 0.0], [0.0, 0.0, 1.0]])
    Rs = B.T @ R @ B
    alfa = np.arctan2(-Rs[:, 2, 0], np.hypot(Rs[:, 2, 1], Rs[:, 2, 2]))
    beta = np.arctan2(Rs[:, 2, 1], Rs[:, 2, 2])
    gamma = np.arctan2(Rs[:, 1, 0], Rs[:, 0, 0])
    return np.stack([alfa, beta, gamma], axis=1)


def _num(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ".nan"
    return repr(float(v))


def pi_yaml(value: Any, label: list[str] | None = None, unit: str | list[str] | None = None) -> str:
    """EUROBENCH PI file text: ``type: 'scalar'`` / ``'vector'``, ``measure_unit`` (one
    string, or a list for a vector of mixed units), ``label`` (vectors) and ``value``
    (nan as ``.nan``)."""
    lines = ["type: 'vector'" if isinstance(value, (list, tuple)) else "type: 'scalar'"]
    if unit is not None:
        lines.append("measure_unit: " + ("[" + ", ".join(f"'{u}'" for u in unit) + "]" if isinstance(unit, list)
                                         else f"'{unit}'"))
    if isinstance(value, (list, tuple)):
        if label:
            lines.append("label: [" + ", ".join(f"'{x}'" for x in label) + "]")
        lines.append("value: [" + ", ".join(_num(v) for v in value) + "]")
    else:
        lines.append(f"value: {_num(value)}")
    return "\n".join(lines) + "\n"


def _csv(path: Path, header: list[str], cols: list[np.ndarray], fmt: str = ".9g") -> None:
    """A ``;``-separated CSV: the header row, then one row per sample; the first column
    (time) is rounded to 1 ns, ``-0`` written as ``0``."""
    cols = [np.round(np.asarray(cols[0], dtype=float), 9)] + list(cols[1:])
    M = np.column_stack([np.asarray(c, dtype=float).reshape(len(cols[0]), -1) for c in cols]) + 0.0
    lines = [";".join(header)]
    lines += [";".join(format(x, fmt) for x in row) for row in M]
    atomic_write_text(path, "\n".join(lines) + "\n")


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9.-]+", "-", str(s)).strip("-")


def _yaml_value(v: Any) -> str:
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return _num(v) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return "'" + v.replace("'", "''") + "'"
    return json.dumps(v)


def _plain(v: Any) -> Any:
    """``v`` with numpy scalars as Python numbers (for ``yaml.safe_dump``)."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v)
    return v


def _dump(path: Path, doc: dict[str, Any]) -> None:
    atomic_write_text(path, yaml.safe_dump(_plain(doc), sort_keys=False, default_flow_style=None, width=100))


def _pi_files(rd: Path, pis: dict[str, Any], pert: dict[str, Any] | None, beat: tuple[int, int]) -> None:
    grouped = set()
    for name, (label, keys) in VECTOR_PIS.items():
        atomic_write_text(rd / "pi" / f"{name}.yaml",
                          pi_yaml([pis.get(k) for k in keys], label, PI_UNITS[keys[0]]))
        grouped.update(keys)
    for k in PI_KEYS + CONTROLLER_PI_KEYS:
        if k not in grouped and k in pis:
            atomic_write_text(rd / "pi" / f"{k}.yaml", pi_yaml(pis[k], unit=PI_UNITS.get(k)))
    for alias, k in EUROBENCH_NAMES.items():
        if k in pis:
            atomic_write_text(rd / "pi" / f"{alias}.yaml", pi_yaml(pis[k], unit=PI_UNITS[k]))
    proto, d = beat
    if proto in BEAT_DIRECTIONS and d:
        labels = BEAT_DIRECTIONS[proto]
        for name, (k, unit) in BEAT_DIRECTION_PIS.items():
            v = [math.nan] * len(labels)
            v[d - 1] = pis.get(k)
            atomic_write_text(rd / "pi" / f"{name}.yaml", pi_yaml(v, labels, unit))
    if pert:  # a push: BenchBalance's vectors [magnitude N, duration s, roll, pitch, yaw deg, location m, PI]
        for name, k in BENCHBALANCE_PIS.items():
            label = list(PERTURBATION_LABELS) + [name[3:]]
            atomic_write_text(rd / "pi" / f"{name}.yaml",
                              pi_yaml([pert.get(x) for x in PERTURBATION_LABELS] + [pis.get(k)], label,
                                      ["N", "s", "deg", "deg", "deg", "m", PI_UNITS[k]]))


def _rows(t: np.ndarray, i0: int, i1: int) -> dict[str, Any]:
    return {"first_row": int(i0), "last_row": int(i1), "first_time_s": round(float(t[i0]), 9),
            "last_time_s": round(float(t[i1]), 9)}


def _trajectory_files(rd: Path, prefix: str, tr: dict[str, np.ndarray], e: dict[str, Any], spec: Any,
                      beat: tuple[int, int], settle_s: float) -> dict[str, Any]:
    """Write the CSVs of one run; returns the ``<run>_info.yaml`` entries they need."""
    t = tr["time"]
    T = len(t)
    jn = [str(x) for x in tr["joint_names"]]
    q, dq = tr["joint_pos"], tr["joint_vel"]
    _csv(rd / f"{prefix}_jointAngles.csv", ["time [s]"] + [f"{j} [deg]" for j in jn], [t, np.degrees(q)])
    hdr = ["time [s]"] + [f"{j}_{s} [{u}]" for j in jn for s, u in (("pos", "rad"), ("vel", "rad/s"))]
    _csv(rd / f"{prefix}_jointStates.csv", hdr, [t, np.stack([q, dq], axis=2).reshape(T, -1)])
    _csv(rd / f"{prefix}_jointTorques.csv", ["time [s]"] + [f"{j} [Nm]" for j in jn[: tr["tau"].shape[1]]],
         [t, tr["tau"]])
    names = [str(x) for x in tr["contact_frame_names"]]
    W = tr["contact_wrench"]
    wr = np.concatenate([to_isb(W[..., :3]), to_isb(W[..., 3:])], axis=2).reshape(T, -1)
    hdr = ["time [s]"] + [f"{n}_{a}_{x} [{u}]" for n in names for a, u in (("force", "N"), ("torque", "Nm"))
                          for x in "xyz"]
    _csv(rd / f"{prefix}_wrench.csv", hdr, [t, wr])
    _csv(rd / f"{prefix}_com.csv", ["time [s]", "x [m]", "y [m]", "z [m]", "vel_x [m/s]", "vel_y [m/s]", "vel_z [m/s]"],
         [t, to_isb(tr["com_pos"]), to_isb(tr["com_vel"])])
    files = [f"{prefix}_{k}.csv" for k in ("jointAngles", "jointStates", "jointTorques", "wrench", "com")]

    # grf: the resultant of the support feet (world) from the first to the last sample with support
    feet = [names.index(n) for n in spec.default_support[:2]]
    act = tr["contact_active"][:, feet]
    Wf, Xf = W[:, feet], tr["contact_pos"][:, feet]
    p, valid = net_cop(Wf, Xf, act)
    fa = np.where(act[..., None], Wf[..., :3], 0.0)
    f_ = fa.sum(axis=1)
    tau_o = shift_wrenches(np.concatenate([fa, np.where(act[..., None], Wf[..., 3:], 0.0)], axis=-1), Xf,
                           0.0)[..., 3:].sum(axis=1)  # the feet's moments about the origin
    fz = np.where(valid, f_[:, 2], 1.0)
    z0 = (np.where(act, Wf[..., 2], 0.0) * Xf[..., 2]).sum(axis=1) / fz
    P = np.column_stack([p, z0])
    tau_p = tau_o - np.cross(P, f_)  # moment about the CoP: only its z part is non-zero
    P[~valid] = np.nan
    tau_p[~valid] = np.nan
    info: dict[str, Any] = {"control_rate_hz": float(round(1.0 / float(np.mean(np.diff(t))), 6)) if T > 1 else None}
    fallen = np.asarray(tr["fallen"], bool)
    fall_row = int(np.argmax(fallen)) if fallen[1:].any() else None
    i0 = min(int(np.searchsorted(t, settle_s - 1e-9)), T - 1)
    last = fall_row - 1 if fall_row is not None else T - 1
    info["rows"] = {"files": files, **_rows(t, 0, T - 1)}
    info["valid"] = {"description": "rows after the settle window (the spawn transient the CoP, slip and margin "
                                    "PIs skip) and before the fall",
                     **(_rows(t, i0, last) if last >= i0 else {"first_row": None, "last_row": None})}
    info["settle"] = {"settle_s": float(settle_s), "rows_before": int(i0)}
    info["fall"] = {"row": fall_row, "time_s": None if fall_row is None else round(float(t[fall_row]), 9)}
    sup = np.flatnonzero(valid)
    if sup.size:
        s0, s1 = int(sup[0]), int(sup[-1])
        _csv(rd / f"{prefix}_grf.csv", ["time [s]", "f_x [N]", "f_y [N]", "f_z [N]", "p_x [m]", "p_y [m]", "p_z [m]",
                                        "t_x [Nm]", "t_y [Nm]", "t_z [Nm]"],
             [t[s0:s1 + 1], to_isb(f_)[s0:s1 + 1], to_isb(P)[s0:s1 + 1], to_isb(tau_p)[s0:s1 + 1]])
        info["grf"] = {"file": f"{prefix}_grf.csv", "description": "rows with foot support (first to last)",
                       **_rows(t, s0, s1), "rows_without_support_inside": int(s1 - s0 + 1 - np.count_nonzero(valid[s0:s1 + 1]))}
    else:
        info["grf"] = {"file": None, "description": "no sample with foot support"}

    # the support surface's pose at every step
    moving = "platform_pos" in tr
    if moving:
        xs = tr["platform_pos"]
        qs = tr["platform_quat"] if "platform_quat" in tr else np.tile([1.0, 0.0, 0.0, 0.0], (T, 1))
        qi = np.column_stack([qs[:, :1], to_isb(qs[:, 1:])])
        _csv(rd / f"{prefix}_platformPose.csv", ["time [s]", "x [m]", "y [m]", "z [m]", "qw [-]", "qx [-]", "qy [-]",
                                                 "qz [-]"], [t, to_isb(xs), qi])
        info["platform_pose"] = {"file": f"{prefix}_platformPose.csv", "quaternion_recorded": "platform_quat" in tr}

    # BEAT platform data: the samples of the CoP PIs
    proto, d = beat
    pc = posturography_cop(tr, feet, settle_s=settle_s, cop_rate_hz=COP_RATE_HZ, cop_filter_hz=COP_FILTER_HZ)
    tg, cop = pc["time"], pc["cop"]
    ok = np.flatnonzero(np.isfinite(cop).all(axis=1))
    beat_info: dict[str, Any] = {
        "file": f"{prefix}_platformData.csv", "protocol_number": proto,
        "protocol_name": BEAT_PROTOCOLS.get(proto),
        "pert_direction": d, "pert_direction_label": BEAT_DIRECTIONS[proto][d - 1] if d else None,
        "rate_hz": COP_RATE_HZ,
        "cop_filter": {"type": "butterworth", "order": 2, "cutoff_hz": COP_FILTER_HZ, "zero_phase": True,
                       "applied_at": "the control rate, before decimation to rate_hz"},
        "cop_frame": "platform" if pc["surface_frame"] else "world",
        "axes": {"CoP_x": "AP, forward", "CoP_y": "ML, to the left",
                 "e_ap_world": [float(x) for x in pc["e_ap"]], "e_ml_world": [float(x) for x in pc["e_ml"]]},
        "units": {"time": "s", "CoP_x": "mm", "CoP_y": "mm", "alfa": "rad", "beta": "rad", "gamma": "rad",
                  "platform_x": "mm", "platform_y": "mm", "platform_z": "mm"},
    }
    if ok.size:
        k0, k1 = int(ok[0]), int(ok[-1]) + 1
        tg, cop = tg[k0:k1], cop[k0:k1]
        idx = pc["start_index"] + np.searchsorted(pc["raw_time"], tg - 1e-9)  # rows of tg in the recording
        if moving:
            ang = platform_angles(qs, pc["e_ap"], pc["e_ml"])[idx]
            dx = (xs - xs[0])[idx]
            disp = np.column_stack([dx[:, :2] @ pc["e_ap"], dx[:, :2] @ pc["e_ml"], dx[:, 2]]) * 1e3
        else:
            ang = np.zeros((len(tg), 3))
            disp = np.zeros((len(tg), 3))
        xy = np.column_stack([cop @ pc["e_ap"], cop @ pc["e_ml"]]) * 1e3
        n = len(tg)
        _csv(rd / f"{prefix}_platformData.csv", list(BEAT_PLATFORM_COLUMNS),
             [tg, np.full(n, proto), ang, disp, xy, np.full(n, d)], fmt=".15g")
        beat_info.update(_rows(tg, 0, n - 1))
        beat_info.pop("first_row"), beat_info.pop("last_row")
        beat_info["n_rows"] = n
        beat_info["rows_without_support_inside"] = int(n - np.count_nonzero(np.isfinite(xy).all(axis=1)))
    else:
        beat_info["file"] = None
    info["platform_data"] = beat_info

    # the push: DYSTURBANCE's contact force and BenchBalance's description
    if "perturbation_force" in tr and np.any(tr["perturbation_force"]):
        F = tr["perturbation_force"]
        cols = [t, np.linalg.norm(F, axis=1), to_isb(F)]
        hdr = ["time [s]", "contact_force [N]", "force_x [N]", "force_y [N]", "force_z [N]"]
        if "push_point" in tr:
            cols.append(to_isb(tr["push_point"]))
            hdr += ["point_x [m]", "point_y [m]", "point_z [m]"]
        cols.append(fallen.astype(float))
        hdr.append("fallen [bool]")
        _csv(rd / f"{prefix}_pushData.csv", hdr, cols)
        info["push_data"] = {"file": f"{prefix}_pushData.csv"}
        files.append(f"{prefix}_pushData.csv")
    return info


def _testbed_yaml(e: dict[str, Any], pert: dict[str, Any], rate: float | None) -> dict[str, Any]:
    """DYSTURBANCE-style ``testbed.yaml`` of a push (protocol 1, impulsive disturbance)."""
    params = {k: pert.get(k) for k in PERTURBATION_LABELS}
    params["impulse_Ns"] = (pert.get("perturbation_magnitude") or math.nan) * (pert.get("perturbation_duration")
                                                                              or math.nan)
    return {"protocol": {"id": 1, "name": "impulsive_disturbance",
                         "notes": "a rectangular force pulse applied by the simulator (no pendulum)",
                         "parameters": params},
            "perturbation": {"env": e.get("env"), "env_kwargs": e.get("env_kwargs")},
            "sampling_frequency": rate}


def export_eurobench(results_path: str | Path, out_dir: str | Path, trajectories: str | Path | None = None,
                     force: bool = False) -> list[Path]:
    """Write the EUROBENCH files of every episode of a results file; returns the run
    directories. ``out_dir`` must be new or empty unless ``force`` (:func:`check_output_dir`)."""
    from wbc_bench.robots import get_robot

    res = read_results(results_path)
    out = check_output_dir(out_dir, force)
    subj = _slug(res["policy"])
    tdir = Path(trajectories) if trajectories else (Path(res["trajectories_dir"]) if res.get("trajectories_dir") else None)
    rob = get_robot((res.get("env_overrides") or {}).get("robot", "toro_like"))  # the robot the episodes ran
    robot = {"name": rob.name, "mass_kg": float(rob.mass), "height_m": float(rob.height)}
    atomic_write_text(out / f"subject_{subj}_info.yaml",
                      f"policy: {_yaml_value(res['policy'])}\nrobot: '{rob.name}'\nmass: {rob.mass}\n"
                      f"height: {rob.height}\nprotocol: {_yaml_value(res['protocol']['name'])}\n"
                      f"protocol_hash: '{res['protocol']['hash']}'\n")
    cats = res["protocol"]["categories"]
    runs, missing = [], 0
    for e in res["episodes"]:
        cond = f"{_slug(e['category'])}-{_slug(e['level'])}"
        prefix = f"subject_{subj}_cond_{cond}_run_{e['seed']}"
        rd = out / prefix
        c = cats.get(e["category"], {})
        cond_lines = {"env": e.get("env"), "category": e["category"], "level": e["level"],
                      "level_value": e.get("level_value"), "parameter": c.get("parameter"), "unit": c.get("unit"),
                      "seed": e["seed"], "policy": res["policy"]}
        cond_lines.update({str(k).lower(): v for k, v in sorted((e.get("env_kwargs") or {}).items())})
        cond_lines.update({str(k).lower(): v for k, v in sorted((res.get("env_overrides") or {}).items())})
        atomic_write_text(rd / f"condition_{cond}.yaml", "".join(f"{k}: {_yaml_value(v)}\n" for k, v in cond_lines.items()))
        pis = e["pis"]
        pert = e.get("perturbation")
        beat = beat_protocol(e["category"], {**(e.get("env_kwargs") or {}), **(res.get("env_overrides") or {})})
        _pi_files(rd, pis, pert, beat)
        settle_s = float(e.get("settle_s", res["protocol"].get("settle_s", 0.2)))
        tb = CATEGORY_TESTBEDS.get(e["category"], {"testbeds": [], "mirrors": "no EUROBENCH testbed"})
        info: dict[str, Any] = {
            "run": prefix, "robot": robot, "controller": res["policy"],
            "protocol": {"name": res["protocol"]["name"], "hash": res["protocol"]["hash"]},
            "category": e["category"], "level": e["level"], "level_value": e.get("level_value"),
            "parameter": c.get("parameter"), "unit": c.get("unit"), "seed": e["seed"], "env": e.get("env"),
            "env_kwargs": e.get("env_kwargs") or {}, "env_overrides": res.get("env_overrides") or {},
            "testbeds": tb["testbeds"], "mirrors": tb["mirrors"],
            "beat_protocol_number": beat[0], "beat_pert_direction": beat[1],
            "fall_check": pis.get("fall_check"), "time_to_fall_s": pis.get("time_to_fall_s"),
            "diverged": pis.get("diverged"), "settle_s": settle_s,
            "cop_pis": {"filter": f"zero-phase 2nd-order Butterworth low-pass, {COP_FILTER_HZ:g} Hz, at the control "
                                  "rate", "rate_hz": COP_RATE_HZ},
        }
        f = e.get("trajectory")
        has_tr = bool(f) and tdir is not None and (tdir / f).is_file()
        info["trajectory"] = has_tr
        if has_tr:
            with np.load(tdir / f) as z:
                tr = {k: z[k] for k in z.files}
            info.update(_trajectory_files(rd, prefix, tr, e, rob.spec(), beat, settle_s))
            if pert and "push_data" in info:
                _dump(rd / f"{prefix}_testbed.yaml", _testbed_yaml(e, pert, info.get("control_rate_hz")))
        else:
            missing += 1
        _dump(rd / f"{prefix}_info.yaml", info)
        runs.append(rd)
    if missing:
        print(f"export-eurobench: {missing} of {len(res['episodes'])} runs have no trajectory file "
              f"(run `wbc-bench evaluate --save-trajectories DIR`); wrote their info and PI files only", file=sys.stderr)
    return runs
