"""``wbc-bench export-eurobench``: EUROBENCH-style input files and PI files per run.

Layout (``/work/shared/PIS.md`` section 1; ``subject`` = the policy, ``cond`` = the
category and level, ``run`` = the seed)::

    DIR/subject_<policy>_info.yaml
    DIR/subject_<policy>_cond_<category>-<level>_run_<seed>/
        subject_<policy>_cond_<category>-<level>_run_<seed>_jointAngles.csv   time;<joint>...   (deg)
        ..._jointStates.csv     time;<joint>_pos;<joint>_vel...            (rad, rad/s)
        ..._jointTorques.csv    time;<joint>...                            (N m, applied)
        ..._wrench.csv          time;<frame>_force_x..<frame>_torque_z     (N, N m)
        ..._grf.csv             time;f_x;f_y;f_z;p_x;p_y;p_z;t_x;t_y;t_z   (N, m, N m)
        ..._com.csv             time;x;y;z;vel_x;vel_y;vel_z               (m, m/s)
        condition_<category>-<level>.yaml     controlled variables (lowercase key: value)
        pi/<pi_name>.yaml                     one file per PI: type 'scalar' or 'vector'
        pi/pi_bodysway.yaml, pi_recoverytime.yaml   (episodes with a push) BenchBalance's vectors
            [perturbation_magnitude N, _duration s, _orientation_roll/_pitch/_yaw deg (world),
             _location m (height of the application point), body_sway deg | recovery_time s]

Names keep ``_`` as the field separator: ``_`` and other characters outside
``[A-Za-z0-9.-]`` in policy, category and level names become ``-`` (``pd_hold`` ->
``pd-hold``). CSV files are ``;``-separated with one header row of labels and ``time`` (s) first; no
units row. Vectors are in the ISB frame of the EUROBENCH data format (x forward, y up,
z to the right): ``(x, y, z)_ISB = (x, z, -y)`` of wbc-bench's world frame (z up). The
wrench of each contact frame is the one the ground exerts on the robot, world-aligned
at the frame origin; ``grf`` is the resultant over the support feet with ``p`` its CoP
(:func:`~wbc_bench.scoring.pis.net_cop`) and ``t`` the free moment about the CoP. The
input files need per-step trajectories: ``wbc-bench evaluate --save-trajectories DIR``.
Joint angles are the robot's encoder readings (hinge angles, not Cardan angles).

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

from wbc_bench.scoring.pis import PERTURBATION_LABELS, PI_KEYS, net_cop
from wbc_bench.scoring.results import atomic_write_text, read_results

__all__ = ["export_eurobench", "pi_yaml", "to_isb", "EUROBENCH_NAMES", "ExportError", "check_output_dir"]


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


#: PIs exported as one vector file each: name -> (label, source PI keys).
VECTOR_PIS: dict[str, tuple[list[str], list[str]]] = {
    "body_sway": (["total", "ap", "ml"], ["body_sway_deg", "body_sway_ap_deg", "body_sway_ml_deg"]),
    "cop_path_length": (["pl", "plap", "plml"], ["cop_path_length_m", "cop_path_length_ap_m", "cop_path_length_ml_m"]),
}


#: BenchBalance's output vectors (PIS.md 4): the push's description, then the PI.
BENCHBALANCE_PIS: dict[str, str] = {"pi_bodysway": "body_sway_deg", "pi_recoverytime": "recovery_time_s"}

#: PIs also written under their EUROBENCH file names (PIS.md 1: the file name is the PI
#: name): BEAT's ``pl``, ``plap``, ``plml``, ``ea`` and DYSTURBANCE's ``Fall_check``.
EUROBENCH_NAMES: dict[str, str] = {
    "pl": "cop_path_length_m", "plap": "cop_path_length_ap_m", "plml": "cop_path_length_ml_m",
    "ea": "cop_ellipse_area_m2", "Fall_check": "fall_check",
}


def to_isb(v: np.ndarray) -> np.ndarray:
    """(..., 3) world (z up) -> ISB (x forward, y up, z right): ``(x, z, -y)``."""
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 0], v[..., 2], -v[..., 1]], axis=-1)


def _num(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ".nan"
    return repr(float(v))


def pi_yaml(value: Any, label: list[str] | None = None) -> str:
    """EUROBENCH PI file text: ``type: 'scalar'`` / ``'vector'`` and ``value`` (nan as ``.nan``)."""
    if isinstance(value, (list, tuple)):
        lines = ["type: 'vector'"]
        if label:
            lines.append("label: [" + ", ".join(label) + "]")
        lines.append("value: [" + ", ".join(_num(v) for v in value) + "]")
    else:
        lines = ["type: 'scalar'", f"value: {_num(value)}"]
    return "\n".join(lines) + "\n"


def _csv(path: Path, header: list[str], cols: list[np.ndarray]) -> None:
    M = np.column_stack([np.asarray(c, dtype=float).reshape(len(cols[0]), -1) for c in cols])
    lines = [";".join(header)]
    lines += [";".join(format(x, ".9g") for x in row) for row in M]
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


def export_eurobench(results_path: str | Path, out_dir: str | Path, trajectories: str | Path | None = None,
                     force: bool = False) -> list[Path]:
    """Write the EUROBENCH files of every episode of a results file; returns the run
    directories. ``out_dir`` must be new or empty unless ``force`` (:func:`check_output_dir`)."""
    from wbc_bench.robot import TORO_HEIGHT, toro_like_spec

    res = read_results(results_path)
    out = check_output_dir(out_dir, force)
    subj = _slug(res["policy"])
    tdir = Path(trajectories) if trajectories else (Path(res["trajectories_dir"]) if res.get("trajectories_dir") else None)
    spec = toro_like_spec()
    atomic_write_text(out / f"subject_{subj}_info.yaml",
                      f"policy: {_yaml_value(res['policy'])}\nrobot: '{spec.name}'\nmass: {spec.mass}\n"
                      f"height: {TORO_HEIGHT}\nprotocol: {_yaml_value(res['protocol']['name'])}\n"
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
        grouped = set()
        for name, (label, keys) in VECTOR_PIS.items():
            atomic_write_text(rd / "pi" / f"{name}.yaml", pi_yaml([pis.get(k) for k in keys], label))
            grouped.update(keys)
        for k in PI_KEYS:
            if k not in grouped and k in pis:
                atomic_write_text(rd / "pi" / f"{k}.yaml", pi_yaml(pis[k]))
        for alias, k in EUROBENCH_NAMES.items():
            if k in pis:
                atomic_write_text(rd / "pi" / f"{alias}.yaml", pi_yaml(pis[k]))
        pert = e.get("perturbation")
        if pert:  # a push: BenchBalance's vectors [magnitude N, duration s, roll, pitch, yaw deg, location m, PI]
            for name, k in BENCHBALANCE_PIS.items():
                label = list(PERTURBATION_LABELS) + [name[3:]]
                atomic_write_text(rd / "pi" / f"{name}.yaml",
                                  pi_yaml([pert.get(x) for x in PERTURBATION_LABELS] + [pis.get(k)], label))
        runs.append(rd)
        f = e.get("trajectory")
        if not f or tdir is None or not (tdir / f).is_file():
            missing += 1
            continue
        with np.load(tdir / f) as z:
            tr = {k: z[k] for k in z.files}
        t = tr["time"]
        jn = [str(x) for x in tr["joint_names"]]
        q, dq = tr["joint_pos"], tr["joint_vel"]
        _csv(rd / f"{prefix}_jointAngles.csv", ["time"] + jn, [t, np.degrees(q)])
        hdr = ["time"] + [f"{j}_{s}" for j in jn for s in ("pos", "vel")]
        _csv(rd / f"{prefix}_jointStates.csv", hdr, [t, np.stack([q, dq], axis=2).reshape(len(t), -1)])
        _csv(rd / f"{prefix}_jointTorques.csv", ["time"] + jn[: tr["tau"].shape[1]], [t, tr["tau"]])
        names = [str(x) for x in tr["contact_frame_names"]]
        W = tr["contact_wrench"]
        wr = np.concatenate([to_isb(W[..., :3]), to_isb(W[..., 3:])], axis=2).reshape(len(t), -1)
        hdr = ["time"] + [f"{n}_{a}_{x}" for n in names for a in ("force", "torque") for x in "xyz"]
        _csv(rd / f"{prefix}_wrench.csv", hdr, [t, wr])
        feet = [names.index(n) for n in spec.default_support[:2]]
        act = tr["contact_active"][:, feet]
        Wf, Xf = W[:, feet], tr["contact_pos"][:, feet]
        p, valid = net_cop(Wf, Xf, act)
        f_ = np.where(act[..., None], Wf[..., :3], 0.0).sum(axis=1)
        tau_o = (np.where(act[..., None], Wf[..., 3:], 0.0) + np.cross(Xf, np.where(act[..., None], Wf[..., :3], 0.0))).sum(axis=1)
        fz = np.where(valid, f_[:, 2], 1.0)
        z0 = (np.where(act, Wf[..., 2], 0.0) * Xf[..., 2]).sum(axis=1) / fz
        P = np.column_stack([p, z0])
        tau_p = tau_o - np.cross(P, f_)  # moment about the CoP: only its z part is non-zero
        P[~valid] = np.nan
        tau_p[~valid] = np.nan
        _csv(rd / f"{prefix}_grf.csv", ["time", "f_x", "f_y", "f_z", "p_x", "p_y", "p_z", "t_x", "t_y", "t_z"],
             [t, to_isb(f_), to_isb(P), to_isb(tau_p)])
        _csv(rd / f"{prefix}_com.csv", ["time", "x", "y", "z", "vel_x", "vel_y", "vel_z"],
             [t, to_isb(tr["com_pos"]), to_isb(tr["com_vel"])])
    if missing:
        print(f"export-eurobench: {missing} of {len(res['episodes'])} runs have no trajectory file "
              f"(run `wbc-bench evaluate --save-trajectories DIR`); wrote their PI files only", file=sys.stderr)
    return runs
