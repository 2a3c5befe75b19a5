"""``wbc-bench leaderboard``: merge ``leaderboard/results/*.json`` into Markdown and HTML.

Generated files (never edited by hand), with the same tables:

* ``leaderboard/LEADERBOARD.md`` — per protocol, a header (protocol, hash, whether it is
  the shipped ``tasks/protocols/<name>.yaml`` of this checkout, caveats), the overall
  table (IQM of the category scores with 95 % CIs) and one table per category (score with
  CI, max survived level value, fall rate, diverged runs, PI means), then the fall rate of
  every ladder level, and the provenance of every results file;
* ``leaderboard/index.html`` — one self-contained static page (it loads nothing: no
  files, fonts or network): the tables as HTML and, as inline SVG drawn here, per
  protocol the scores with their 95 % CIs of every policy and category, and per category
  a heat map of the fall rate over the ladder levels and strip plots of the per-episode
  values of the PIs in :data:`FIGURE_PIS`. Its only script makes the tables sortable by
  a click on a column header; the content does not need it.

Both are pure functions of the results files and of the shipped protocol files (the
"shipped protocol" line): the same inputs give byte-identical output.

Only results of the same protocol (name and content hash) are compared in one table.

Nothing in a results file is taken on trust: :func:`collect` recomputes every aggregate
from the per-episode records (:func:`~wbc_bench.scoring.aggregate.aggregate`) and
refuses a file whose stored ``aggregates`` differ from the recomputation (numbers within
:data:`REL_TOL`/:data:`ABS_TOL`, NaN/None equal to NaN/None; :func:`first_difference`),
whose stored protocol hash differs from the hash of its stored protocol content
(:func:`~wbc_bench.scoring.protocol.check_results_protocol`), or that lacks a field the
hash covers (so that the hash cannot be recomputed); the error names the file and the
first differing or missing field. :func:`write_leaderboard` refuses a missing results
directory or one without any ``*.json`` file, and then writes nothing.
"""

from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path
from typing import Any

from wbc_bench.scoring.results import ResultsError, atomic_write_text, read_results, sanitize

__all__ = ["collect", "render_markdown", "render_html", "write_leaderboard", "PI_COLUMNS", "FIGURE_PIS", "PALETTE",
           "policy_label", "verify_aggregates", "first_difference", "REL_TOL", "ABS_TOL"]

#: Tolerance of the comparison of stored and recomputed aggregates (``math.isclose``).
REL_TOL, ABS_TOL = 1e-9, 1e-12

#: PIs shown in the tables: key -> (header, scale, format). Means over the category's episodes.
PI_COLUMNS: dict[str, tuple[str, float, str]] = {
    "com_error_rms_m": ("CoM err RMS (mm)", 1e3, ".2f"),
    "body_sway_deg": ("sway (deg)", 1.0, ".3f"),
    "recovery_time_s": ("recovery (s)", 1.0, ".2f"),
    "cop_path_length_m": ("CoP path (mm)", 1e3, ".1f"),
    "cop_ellipse_area_m2": ("CoP ellipse (mm²)", 1e6, ".2f"),
    "contact_slip_max_m": ("slip (mm)", 1e3, ".2f"),
    "contact_margin_min_N": ("contact margin (N)", 1.0, ".1f"),
    "tau_ratio_max": ("max τ/τmax", 1.0, ".2f"),
    "torque_saturation_frac": ("at τ limit (%)", 100.0, ".1f"),
    "qp_fallback_ticks": ("QP fallbacks", 1.0, ".1f"),
    "energy_mech_J": ("E mech (J)", 1.0, ".2f"),
    "energy_injected_J": ("E in (J)", 1.0, ".2f"),
}

CAVEATS = [
    "Simulation only (MuJoCo 1 kHz, TORO-like model, not DLR's TORO); numbers are not hardware numbers.",
    "Category score = fraction of the protocol's ladder levels *not failed* under the DYSTURBANCE rule "
    "(a level fails when >= 30 % of its seeds fall; a run whose physics diverged counts as a fall and is "
    "counted in the 'diverged' column). Overall = interquartile mean (IQM) of the category "
    "scores; with < 4 categories the IQM is the plain mean.",
    "95 % CIs: stratified bootstrap over seeds within each (category, level), percentile method, seeded "
    "(see each results file). Few seeds give wide or degenerate ([x, x]) intervals.",
    "PI columns are means over all episodes of the category, falls included; the CoP, slip and contact-margin "
    "PIs skip the first settle_s after reset (spawn transient). Definitions: docs/pis.md.",
    "A ladder saturated by a policy (score 1) says nothing about where it fails; max survived is then the "
    "largest tested value.",
]


def _caveats(robot: str) -> list[str]:
    """:data:`CAVEATS` for the tables of ``robot``: another robot than the TORO-like one is
    named, and its ladders are the protocol's absolute values (written for the TORO-like)."""
    if robot == DEFAULT_ROBOT:
        return CAVEATS
    return [f"Simulation only (MuJoCo 1 kHz, the zoo model `{robot}` built from its published URDF: "
            "docs/robots.md); numbers are not hardware numbers.",
            *CAVEATS[1:],
            "The protocol's ladders and the category notes below were written for the TORO-like robot: the "
            "levels are the same absolute values (a push's impulse in N s is a larger velocity change for a "
            "lighter robot) and the notes' limits are the TORO-like robot's. Push limits per robot, scaled to "
            "its mass: docs/robots.md."]


#: The robot of results without a ``robot`` env override.
DEFAULT_ROBOT = "toro_like"


def result_robot(data: dict[str, Any]) -> str:
    """The simulated robot of a results file (``env_overrides["robot"]``, default the TORO-like)."""
    return (data.get("env_overrides") or {}).get("robot", DEFAULT_ROBOT)


def policy_label(data: dict[str, Any]) -> str:
    """The policy and its env overrides; the robot is not in the label (each robot has its
    own tables)."""
    ov = {k: v for k, v in (data.get("env_overrides") or {}).items() if k != "robot"}
    return data["policy"] + (f" ({', '.join(f'{k}={v}' for k, v in sorted(ov.items()))})" if ov else "")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _missing(v: Any) -> bool:
    """None or NaN (a results file stores NaN as null)."""
    return v is None or (isinstance(v, float) and math.isnan(v))


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 80 else r[:77] + "..."


def first_difference(stored: Any, recomputed: Any, where: str = "aggregates") -> str | None:
    """The first field where ``stored`` differs from ``recomputed`` (dotted path, both
    values), or ``None``. Numbers compare within :data:`REL_TOL`/:data:`ABS_TOL`; None
    and NaN equal each other; lists must have the same length. A mapping key present on
    one side only is no difference (a field that another wbc-bench version adds or
    drops): the pages show the recomputed values, so such a key cannot change them."""
    if isinstance(recomputed, dict):
        if not isinstance(stored, dict):
            return f"{where}: stored {_short(stored)}, recomputed a mapping"
        for k, v in recomputed.items():
            if k in stored:
                d = first_difference(stored[k], v, f"{where}.{k}")
                if d:
                    return d
        return None
    if isinstance(recomputed, list):
        if not isinstance(stored, list) or len(stored) != len(recomputed):
            return (f"{where}: stored {len(stored)} items, recomputed {len(recomputed)}" if isinstance(stored, list)
                    else f"{where}: stored {_short(stored)}, recomputed a list")
        for i, (a, b) in enumerate(zip(stored, recomputed)):
            d = first_difference(a, b, f"{where}[{i}]")
            if d:
                return d
        return None
    if _missing(stored) and _missing(recomputed):
        return None
    if _is_number(stored) and _is_number(recomputed) and not _missing(stored) and not _missing(recomputed):
        if math.isclose(float(stored), float(recomputed), rel_tol=REL_TOL, abs_tol=ABS_TOL):
            return None
    elif type(stored) is type(recomputed) and stored == recomputed:
        return None
    return f"{where}: stored {_short(stored)}, recomputed {_short(recomputed)}"


def verify_aggregates(path: str | Path, data: dict[str, Any]) -> dict[str, Any]:
    """The aggregates of a results document recomputed from its episodes; raises
    :class:`ResultsError` naming ``path`` and the first differing field if the stored
    ``aggregates`` disagree, if the stored protocol hash does not match its content, or if
    a field that the hash covers is missing."""
    from wbc_bench.scoring.aggregate import aggregate
    from wbc_bench.scoring.protocol import check_results_protocol

    if "aggregates" not in data:
        raise ResultsError(f"{path}: corrupt results file (field 'aggregates' missing)")
    check_results_protocol(path, data)
    try:
        agg = sanitize(aggregate(data["protocol"], data["episodes"]))
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        raise ResultsError(f"{path}: corrupt results file (its aggregates cannot be recomputed from its episodes: "
                           f"{type(e).__name__}: {e})") from e
    diff = first_difference(data["aggregates"], agg)
    if diff:
        raise ResultsError(f"{path}: stored aggregates differ from the ones recomputed from its episodes, first at "
                           f"{diff} (edited, or written by another wbc-bench version: re-run wbc-bench evaluate)")
    return agg


def collect(results_dir: str | Path) -> list[dict[str, Any]]:
    """All complete results files of a directory (``*.json``), validated, with their
    aggregates recomputed from the episodes (:func:`verify_aggregates`); errors name the file."""
    out = []
    for p in sorted(Path(results_dir).glob("*.json")):
        data = read_results(p)
        data["aggregates"] = verify_aggregates(p, data)
        data["_file"] = p.name
        data["_label"] = policy_label(data)
        out.append(data)
    return out


# --------------------------------------------------------------------------- grouping
def _shipped_status(proto: dict[str, Any]) -> bool | None:
    """Whether ``proto`` (a results header) has the hash of the shipped protocol of its
    name (``tasks/protocols/<name>.yaml`` of this checkout): True, False (another
    version of it, or the shipped file does not load), or None (no such file)."""
    from wbc_bench.scoring.protocol import load_protocol, protocols_dir

    f = protocols_dir() / f"{proto['name']}.yaml"
    if not f.is_file():
        return None
    try:
        shipped = load_protocol(f)
    except (ValueError, OSError):  # ProtocolError, LadderError: the shipped file does not load
        return False
    return shipped.name == proto["name"] and shipped.hash == proto["hash"]


def _groups(results: list[dict[str, Any]]) -> list[tuple[dict[str, Any], list[dict[str, Any]], bool | None]]:
    """(protocol header, its results ranked by overall IQM, shipped status) per protocol
    (name, hash) and robot (results on different robots are never ranked together), sorted
    by name, the default robot first, then hash; duplicate policy labels get their file name.
    The header carries the group's ``robot``."""
    groups: dict[tuple[str, bool, str, str], list] = {}
    for r in results:
        rob = result_robot(r)
        groups.setdefault((r["protocol"]["name"], rob != DEFAULT_ROBOT, rob, r["protocol"]["hash"]), []).append(r)
    out = []
    for key, rs in sorted(groups.items()):
        labels = [r["_label"] for r in rs]
        for r in rs:
            if labels.count(r["_label"]) > 1:
                r["_label"] = f"{r['_label']} [{r['_file']}]"
        rs.sort(key=lambda r: (-(r["aggregates"]["overall"]["iqm"] or 0.0), r["_label"]))
        out.append(({**rs[0]["protocol"], "robot": key[2]}, rs, _shipped_status(rs[0]["protocol"])))
    return out


def _group_anchor(gi: int, proto: dict[str, Any]) -> str:
    """The HTML id of a group: ``p<i>-<protocol>`` (plus ``-<robot>`` for another robot)."""
    rob = proto.get("robot", DEFAULT_ROBOT)
    return _anchor(f"p{gi}", proto["name"], *(() if rob == DEFAULT_ROBOT else (rob,)))


def _group_title(proto: dict[str, Any]) -> str:
    """``Protocol `quick``` (TORO-like robot) or ``Protocol `quick`, robot `talos```."""
    rob = proto.get("robot", DEFAULT_ROBOT)
    return f"Protocol `{proto['name']}`" + ("" if rob == DEFAULT_ROBOT else f", robot `{rob}`")


# --------------------------------------------------------------------------- tables (shared by both pages)
def _f(v: Any, fmt: str = ".3f", scale: float = 1.0) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return format(float(v) * scale, fmt)


def _ci(ci: Any) -> str:
    return "–" if not ci else f"[{_f(ci[0], '.2f')}, {_f(ci[1], '.2f')}]"


class _Code(str):
    """A table cell shown as code (Markdown backticks, HTML ``<code>``)."""


class _Table:
    """A table of text cells; ``policies`` names the policy of each row (its first cell)."""

    def __init__(self, kind: str, header: list[str], rows: list[list[str]], policies: list[str]):
        self.kind, self.header, self.rows, self.policies = kind, header, rows, policies


def _shipped_line(proto: dict[str, Any], shipped: bool | None) -> str:
    f = f"tasks/protocols/{proto['name']}.yaml"
    if shipped is True:
        return f"shipped protocol: yes, the content hash of `{f}` in this checkout"
    if shipped is False:
        return (f"shipped protocol: **no**, not the content hash of `{f}` in this checkout (results of another "
                "version of the protocol: not comparable with results of the shipped one)")
    return f"shipped protocol: no `{f}` in this checkout (a custom protocol)"


def _overall_table(rs: list[dict[str, Any]]) -> _Table:
    rows = []
    for r in rs:
        o, pv = r["aggregates"]["overall"], r["provenance"]
        rows.append([_Code(r["_label"]), _f(o["iqm"], ".3f"), _ci(o["ci95"]), _f(o.get("mean"), ".3f"),
                     str(len(r["episodes"])), (pv.get("git_commit") or "–")[:10],
                     pv.get("versions", {}).get("wbc-bench", "–"), _Code(r["_file"])])
    return _Table("overall", ["policy", "IQM", "95 % CI", "mean", "episodes", "commit", "wbc-bench", "file"], rows,
                  [r["_label"] for r in rs])


def _agent_family(r: dict[str, Any]) -> tuple | None:
    """The key of a learned agent's training runs that differ only in their seed (its run
    name without ``_s<seed>``, algorithm, env, env kwargs, budget and the evaluation's env
    overrides); None for a policy that is not a trained agent with a seed."""
    ag = r.get("agent")
    if not ag or ag.get("plain") or ag.get("seed") is None:
        return None
    return (re.sub(r"_s\d+$", "", str(ag.get("run"))), ag.get("algo"), ag.get("env_id"),
            json.dumps(ag.get("env_kwargs"), sort_keys=True), ag.get("timesteps"),
            json.dumps(r.get("env_overrides") or {}, sort_keys=True))


def training_seed_rows(rs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per learned-agent family of one protocol's results: its training seeds' scores
    (:func:`~wbc_bench.scoring.aggregate.aggregate_training_seeds`), ranked by IQM."""
    from wbc_bench.scoring.aggregate import aggregate_training_seeds

    fams: dict[tuple, list[dict[str, Any]]] = {}
    for r in rs:
        k = _agent_family(r)
        if k is not None:
            fams.setdefault(k, []).append(r)
    out = []
    for k, members in fams.items():
        members = sorted(members, key=lambda r: r["agent"]["seed"])
        seeds = [m["agent"]["seed"] for m in members]
        if len(set(seeds)) != len(seeds):  # the same seed evaluated twice: not a seed population
            continue
        agg = aggregate_training_seeds(members[0]["protocol"], [(m["agent"]["seed"], m["episodes"]) for m in members])
        ov = json.loads(k[5])
        label = f"{k[0]} ({k[4]} steps" + "".join(f", {a}={b}" for a, b in sorted(ov.items())) + ")"
        out.append({"label": label, **agg, "agents": [m["agent"] for m in members]})
    out.sort(key=lambda a: (-(a["iqm"] or 0.0), a["label"]))
    return out


TRAINING_SEEDS_NOTE = ("Each learned agent over its training seeds (one results file per seed): a level's fall rate is "
                       "the mean of the seeds' fall rates, scores and IQM as above; the 95 % CI is a stratified "
                       "bootstrap over the training seeds within each (category, level), as rliable resamples runs, "
                       "so it carries the training-seed variance (one seed: a degenerate interval).")


def _training_seeds_table(rs: list[dict[str, Any]]) -> _Table | None:
    rows_ = training_seed_rows(rs)
    if not rows_:
        return None
    rows = [[_Code(a["label"]), ", ".join(str(s) for s in a["training_seeds"]), _f(a["iqm"], ".3f"), _ci(a["ci95"]),
             _f(a["mean"], ".3f"), " / ".join(_f(v, ".3f") for v in a["per_seed_iqm"]), str(a["n_episodes"]),
             _seeds_training_cost(a["agents"])]
            for a in rows_]
    return _Table("training_seeds", ["agent", "training seeds", "IQM", "95 % CI", "mean", "IQM per seed", "episodes",
                                     "training per seed"], rows, [a["label"] for a in rows_])


def _category_order(rs: list[dict[str, Any]], c: str) -> list[dict[str, Any]]:
    return sorted(rs, key=lambda r: (-(r["aggregates"]["categories"][c]["score"] or 0.0), r["_label"]))


def _category_table(rs: list[dict[str, Any]], c: str, spec: dict[str, Any]) -> _Table:
    hdr = ["policy", "score", "95 % CI", f"max survived ({spec['unit']})", "fall rate", "diverged"]
    hdr += [h for h, _, _ in PI_COLUMNS.values()]
    rows, order = [], _category_order(rs, c)
    for r in order:
        a = r["aggregates"]["categories"][c]
        row = [_Code(r["_label"]), _f(a["score"], ".3f"), _ci(a["ci95"]), _f(a["max_survived"], "g"),
               _f(a["fall_rate"], ".2f"), str(a["n_diverged"])]
        row += [_f(a["pis"][k]["mean"], fmt, sc) for k, (_, sc, fmt) in PI_COLUMNS.items()]
        rows.append(row)
    return _Table("category", hdr, rows, [r["_label"] for r in order])


def _levels_table(rs: list[dict[str, Any]], c: str, spec: dict[str, Any]) -> _Table:
    names = [lv["name"] for lv in spec["levels"]]
    hdr = ["policy"] + [f"{lv['name']} ({_f(lv['value'], 'g')})" for lv in spec["levels"]]
    rows = []
    for r in rs:
        lv = {x["name"]: x for x in r["aggregates"]["categories"][c]["levels"]}
        rows.append([_Code(r["_label"])] + [f"{_f(lv[n]['fall_rate'], '.2f')} {lv[n]['status']}" for n in names])
    return _Table("levels", hdr, rows, [r["_label"] for r in rs])


def _agent_cell(r: dict[str, Any]) -> str:
    ag = r.get("agent")
    if not ag:
        return "–"
    model = str((ag.get("files") or {}).get("model.zip") or "–")[:10]
    same = {True: "yes", False: "**no**"}.get(ag.get("env_source_matches"), "–")
    return (f"{ag.get('algo', '?')}, {ag.get('timesteps', '?')} steps, {_training_cost(ag)}, model.zip {model}; "
            f"trained on these sim sources: {same}")


def _seeds_training_cost(agents: list[dict[str, Any]]) -> str:
    """``18 / 17 / 21 min, 0.61 / 0.58 / 0.70 CPU-h``: each training seed's learning wall time
    and CPU time (``–`` where a seed's provenance does not record it)."""
    walls = [ag.get("learn_wall_s") for ag in agents]
    cpus = [ag.get("cpu_hours") for ag in agents]
    if all(w is None for w in walls) and all(c is None for c in cpus):
        return "not recorded"
    return (" / ".join(_minutes(w) for w in walls) + " min, "
            + " / ".join(_f(c, ".2f") for c in cpus) + " CPU-h")


def _minutes(seconds: float | None) -> str:
    return _f(None if seconds is None else seconds / 60.0, ".0f")


def _training_cost(ag: dict[str, Any]) -> str:
    """``learned in 18 min, 0.61 CPU-h`` from an agent's provenance (``–`` for what it does
    not record)."""
    wall, cpu = ag.get("learn_wall_s"), ag.get("cpu_hours")
    if wall is None and cpu is None:
        return "training time not recorded"
    return f"learned in {_minutes(wall)} min, {_f(cpu, '.2f')} CPU-h"


def _provenance_table(rs: list[dict[str, Any]]) -> _Table:
    rows = []
    for r in rs:
        pv = r["provenance"]
        v = pv.get("versions", {})
        src = str(pv.get("source_hash") or "–").removeprefix("sha256:")[:12]
        if pv.get("source_hash_at_start"):
            src += " (mixed: the sources changed before the run was resumed)"
        versions = ", ".join(f"{k} {v[k]}" for k in ("wbc-bench", "mujoco", "numpy") if k in v)
        versions += f", python {pv.get('python', '?')}"
        machine = f"{pv.get('machine', '?')}, {pv.get('cpu_count', '?')} CPUs, {pv.get('platform', '?')}"
        run = f"{pv.get('finished', '?')}, {pv.get('backend', '?')} x{pv.get('workers', '?')}, " \
              f"{_f(pv.get('wall_s_last_run'), '.0f')} s"
        rows.append([_Code(r["_label"]), (pv.get("git_commit") or "–")[:10], src, versions, machine, run,
                     _agent_cell(r)])
    return _Table("provenance", ["policy", "commit", "sources", "versions", "machine", "finished, backend, wall",
                                 "agent"], rows, [r["_label"] for r in rs])


def _category_line(spec: dict[str, Any]) -> str:
    return (f"{spec.get('description', '')} — env `{spec['env']}`, ladder parameter `{spec['parameter']}` "
            f"({spec['unit']}).")


def _hardware_line(rs: list[dict[str, Any]]) -> str:
    """Which hardware profile (the envs' ``hardware`` kwarg) the results' episodes ran on."""
    used: dict[str, int] = {}
    for r in rs:
        for e in r.get("episodes", []):
            hw = (e.get("env_kwargs") or {}).get("hardware", "ideal")
            used[hw] = used.get(hw, 0) + 1
    if len(used) == 1:
        return (f"hardware profile: `{next(iter(used))}` in every episode (env kwarg `hardware`; the thesis "
                "experiments on both profiles: docs/fidelity.md)")
    return "hardware profiles: " + ", ".join(f"`{k}` in {n} episodes" for k, n in sorted(used.items()))


def _protocol_bullets(proto: dict[str, Any], shipped: bool | None, rs: list[dict[str, Any]]) -> list[str]:
    n = proto.get("n_episodes", "?")
    rob = proto.get("robot", DEFAULT_ROBOT)
    return [f"content hash: `{proto['hash']}`",
            _shipped_line(proto, shipped),
            f"robot: `{rob}` (env kwarg `robot`; one set of tables per robot, never ranked together: "
            "docs/robots.md)",
            _hardware_line(rs),
            f"{n} episodes per policy; categories: "
            + ", ".join(f"`{c}` ({len(s['levels'])} levels x {len(s.get('seeds', []))} seeds, {s['env']})"
                        for c, s in proto["categories"].items()),
            f"bootstrap: {proto.get('bootstrap', {}).get('reps', '?')} replicates, seed "
            f"{proto.get('bootstrap', {}).get('seed', '?')}"]


# --------------------------------------------------------------------------- Markdown
def _md_table(t: _Table) -> list[str]:
    lines = ["| " + " | ".join(t.header) + " |", "|" + "|".join("---" for _ in t.header) + "|"]
    lines += ["| " + " | ".join((f"`{x}`" if isinstance(x, _Code) else x).replace("|", "\\|") for x in r) + " |"
              for r in t.rows]
    return lines


def render_markdown(results: list[dict[str, Any]], source: str = "leaderboard/results/*.json") -> str:
    L = ["# wbc-bench leaderboard", "",
         f"<!-- GENERATED by `wbc-bench leaderboard` from {source}; do not edit by hand. -->", "",
         "The same tables with figures (scores with CIs, fall-rate heat maps, PI distributions): "
         "[index.html](index.html).", ""]
    if not results:
        return "\n".join(L + ["No results yet.", ""])
    for proto, rs, shipped in _groups(results):
        L += [f"## {_group_title(proto)}", "", f"{proto.get('description', '')}", ""]
        L += [f"- {b}" for b in _protocol_bullets(proto, shipped, rs)]
        L += ["", "Caveats:", ""]
        L += [f"- {c}" for c in _caveats(proto["robot"])]
        L += ["", "### Overall", ""]
        L += _md_table(_overall_table(rs))
        ts = _training_seeds_table(rs)
        if ts is not None:
            L += ["", "### Learned agents over their training seeds", "", TRAINING_SEEDS_NOTE, ""]
            L += _md_table(ts)
        for c, spec in proto["categories"].items():
            L += ["", f"### Category `{c}`", "", _category_line(spec), ""]
            L += _md_table(_category_table(rs, c, spec))
            L += ["", "Fall rate per level (status under the 30 % rule):", ""]
            L += _md_table(_levels_table(rs, c, spec))
        L += ["", "### Provenance", "", PROVENANCE_NOTE, ""]
        L += _md_table(_provenance_table(rs))
        L += [""]
    return "\n".join(L) + "\n"


PROVENANCE_NOTE = ("What each results file records of the run that produced it (`provenance`, `agent`): the "
                   "wbc-bench commit and the sha256 of its installed sources (`source_hash`, which also covers "
                   "uncommitted changes), package versions, machine, when and how it ran.")


# --------------------------------------------------------------------------- SVG figures
#: PIs drawn as per-episode strip plots in every category of the HTML page (those that
#: separate controllers: CoM tracking, contact margin, energy, torque use).
FIGURE_PIS: tuple[str, ...] = ("com_error_rms_m", "contact_margin_min_N", "energy_mech_J", "tau_ratio_max")

#: Policy colours of the figures (Tableau 10), in ranking order; repeated beyond 10.
PALETTE = ("#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7", "#9c755f",
           "#bab0ac")

_E = html.escape
_FONT = 11.0          # px, labels
_CHAR_W = 0.62        # mean glyph width / font size of a sans-serif font (layout estimate)


def _tw(s: str, size: float = _FONT) -> float:
    """Estimated width (px) of ``s`` at font size ``size``."""
    return len(s) * size * _CHAR_W


def _n(v: float) -> str:
    """An SVG coordinate: one decimal, no trailing ``.0``."""
    s = f"{v:.1f}"
    return s[:-2] if s.endswith(".0") else ("0" if s == "-0" else s)


def _fig_labels(labels: list[str], max_chars: int = 40) -> dict[str, str]:
    """Figure labels: ``sb3:DIR/NAME`` shortened to ``sb3:NAME`` (unless two would
    coincide), and at most ``max_chars`` characters."""
    def short(lab: str) -> str:
        if lab.startswith("sb3:"):
            head, sep, rest = lab.partition(" ")
            return "sb3:" + head[4:].rstrip("/").rsplit("/", 1)[-1] + sep + rest
        return lab
    s = {lab: short(lab) for lab in labels}
    vals = list(s.values())
    out = {}
    for lab in labels:
        t = s[lab] if vals.count(s[lab]) == 1 else lab
        out[lab] = t if len(t) <= max_chars else t[:max_chars - 1] + "…"
    return out


def _svg(w: float, h: float, title: str, body: list[str], cls: str) -> str:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" class="{cls}" role="img" width="{_n(w)}" height="{_n(h)}" '
            f'viewBox="0 0 {_n(w)} {_n(h)}" font-family="DejaVu Sans,Verdana,Arial,sans-serif" font-size="{_FONT:g}">'
            f'<title>{_E(title)}</title>' + "".join(body) + "</svg>")


def _text(x: float, y: float, s: str, anchor: str = "start", size: float | None = None, extra: str = "") -> str:
    a = "" if anchor == "start" else f' text-anchor="{anchor}"'
    fs = "" if size is None else f' font-size="{size:g}"'
    return f'<text x="{_n(x)}" y="{_n(y)}"{a}{fs}{extra}>{_E(s)}</text>'


def _wrap_words(name: str, width: float, size: float, max_lines: int = 3) -> list[str]:
    """``name`` split after ``_`` and at spaces into lines of at most ``width`` px (estimated)."""
    parts = re.findall(r"[^_ ]*_|[^_ ]+| ", name)
    lines = [""]
    for p in parts:
        if lines[-1].strip() and _tw(lines[-1] + p.rstrip(), size) > width and len(lines) < max_lines:
            lines.append(p.lstrip())
        else:
            lines[-1] += p
    return [x.strip() for x in lines if x.strip()]


def _svg_scores(proto: dict[str, Any], rs: list[dict[str, Any]], colors: dict[str, str],
                labels: dict[str, str]) -> str:
    """Scores (bars) with 95 % CIs (whiskers) of every policy (rows) and category
    (columns, after the overall IQM)."""
    cats = list(proto["categories"])
    cols = [("overall (IQM)", None)] + [(c, c) for c in cats]
    CW, RH, hs = 84.0, 22.0, 10.5
    ML = max([_tw(labels[r["_label"]]) for r in rs] + [80.0]) + 14
    heads = [_wrap_words(name, CW - 6, hs) for name, _ in cols]
    HH = 12 + 12 * max(len(h) for h in heads)
    notes = ("bar: score in [0, 1], the fraction of ladder levels survived (overall: IQM of the category scores)",
             "whisker: 95 % bootstrap CI")
    W, H = max(ML + CW * len(cols) + 6, _tw(notes[0], 10) + 12), HH + RH * len(rs) + 44
    TW = CW - 36  # track width
    b = [f'<rect x="0" y="0" width="{_n(W)}" height="{_n(H)}" fill="#fff"/>']
    for j, lines in enumerate(heads):
        x = ML + CW * j + 4
        for i, line in enumerate(lines):
            b.append(_text(x, 14 + 12 * i, line, size=hs, extra=' font-weight="bold"'))
    b.append(f'<line x1="{_n(ML + CW)}" x2="{_n(ML + CW)}" y1="4" y2="{_n(HH + RH * len(rs))}" stroke="#999"/>')
    for i, r in enumerate(rs):
        y = HH + RH * i
        lab = r["_label"]
        if i % 2 == 0:
            b.append(f'<rect x="0" y="{_n(y)}" width="{_n(W)}" height="{_n(RH)}" fill="#f6f6f6"/>')
        b.append(f'<g><title>{_E(lab)}</title>{_text(6, y + 15, labels[lab])}</g>')
        for j, (name, c) in enumerate(cols):
            a = r["aggregates"]["overall"] if c is None else r["aggregates"]["categories"][c]
            v, ci = (a["iqm"] if c is None else a["score"]), a["ci95"]
            x0 = ML + CW * j + 4
            X = lambda q: x0 + TW * max(0.0, min(1.0, float(q)))  # noqa: E731
            tip = f"{lab} — {name}: score {_f(v, '.3f')}, 95 % CI {_ci(ci)}"
            g = [f'<title>{_E(tip)}</title>',
                 f'<rect x="{_n(x0)}" y="{_n(y + 7)}" width="{_n(TW)}" height="8" fill="#e4e4e4"/>']
            if not _missing(v):
                g.append(f'<rect x="{_n(x0)}" y="{_n(y + 7)}" width="{_n(max(0.8, X(v) - x0))}" height="8" '
                         f'fill="{colors[lab]}"/>')
            if ci and not _missing(ci[0]) and not _missing(ci[1]):
                a_, b_ = X(ci[0]), X(ci[1])
                g.append(f'<path d="M{_n(a_)} {_n(y + 11)}H{_n(b_)}M{_n(a_)} {_n(y + 5)}v12M{_n(b_)} {_n(y + 5)}v12" '
                         'stroke="#222" stroke-width="1.3" fill="none"/>')
            g.append(_text(x0 + TW + 4, y + 15, _f(v, ".2f"), size=10))
            b.append("<g>" + "".join(g) + "</g>")
    yb = HH + RH * len(rs)
    for k, note in enumerate(notes):
        b.append(_text(6, yb + 18 + 13 * k, note, size=10, extra=' fill="#555"'))
    return _svg(W, H, f"Protocol {proto['name']}: scores with 95 % CIs per policy and category", b, "fig-scores")


def _heat_color(p: float) -> str:
    """Fall rate → fill: light grey (0) → orange (0.3, the failure threshold) → dark red (1)."""
    stops = ((0.0, (247, 247, 247)), (0.3, (253, 174, 97)), (1.0, (178, 24, 43)))
    p = max(0.0, min(1.0, p))
    for (p0, c0), (p1, c1) in zip(stops, stops[1:]):
        if p <= p1:
            t = (p - p0) / (p1 - p0)
            return "#" + "".join(f"{round(a + (bb - a) * t):02x}" for a, bb in zip(c0, c1))
    return "#b2182b"


def _svg_heatmap(c: str, spec: dict[str, Any], rs: list[dict[str, Any]], labels: dict[str, str]) -> str:
    """Fall rate per policy (rows) and ladder level (columns); failed levels outlined."""
    levels = spec["levels"]
    CW = max([_tw(lv["name"], 10.5) + 12 for lv in levels] + [_tw(_f(lv["value"], "g"), 10) + 12 for lv in levels]
             + [52.0])
    RH, HH = 22.0, 36.0
    ML = max([_tw(labels[r["_label"]]) for r in rs] + [80.0]) + 14
    legend = "fall rate; outlined: failed level (≥ 30 % of its runs fell)"
    W = max(ML + CW * len(levels) + 8, 172 + _tw(legend, 10) + 10)
    H = HH + RH * len(rs) + 40
    b = [f'<rect x="0" y="0" width="{_n(W)}" height="{_n(H)}" fill="#fff"/>']
    for j, lv in enumerate(levels):
        xc = ML + CW * j + CW / 2
        b.append(_text(xc, 14, lv["name"], "middle", 10.5, ' font-weight="bold"'))
        b.append(_text(xc, 28, _f(lv["value"], "g"), "middle", 10, ' fill="#555"'))
    for i, r in enumerate(rs):
        y, lab = HH + RH * i, r["_label"]
        b.append(f'<g><title>{_E(lab)}</title>{_text(6, y + 15, labels[lab])}</g>')
        by = {x["name"]: x for x in r["aggregates"]["categories"][c]["levels"]}
        for j, lv in enumerate(levels):
            o = by.get(lv["name"], {})
            p, st = o.get("fall_rate"), o.get("status", "–")
            x = ML + CW * j
            tip = (f"{lab} — {c} {lv['name']} ({_f(lv['value'], 'g')} {spec['unit']}): fall rate {_f(p, '.2f')} "
                   f"of {o.get('n_runs', 0)} runs, {st}")
            fill = "#dddddd" if _missing(p) else _heat_color(float(p))
            failed = st == "failed"
            stroke = ' stroke="#111" stroke-width="2"' if failed else ' stroke="#fff" stroke-width="1"'
            dark = not _missing(p) and float(p) > 0.6
            b.append(f'<g><title>{_E(tip)}</title><rect x="{_n(x + 1)}" y="{_n(y + 1)}" width="{_n(CW - 2)}" '
                     f'height="{_n(RH - 2)}" fill="{fill}"{stroke}/>'
                     + _text(x + CW / 2, y + 15, _f(p, ".2f"), "middle", 10,
                             (' fill="#fff"' if dark else "") + (' font-weight="bold"' if failed else "")) + "</g>")
    yb = HH + RH * len(rs) + 12
    for k in range(11):
        b.append(f'<rect x="{_n(6 + 14 * k)}" y="{_n(yb)}" width="14" height="9" fill="{_heat_color(k / 10)}"/>')
    b.append(_text(6, yb + 22, "0", size=9.5, extra=' fill="#555"'))
    b.append(_text(6 + 14 * 3, yb + 22, "0.3", size=9.5, extra=' fill="#555"'))
    b.append(_text(6 + 14 * 10, yb + 22, "1", size=9.5, extra=' fill="#555"'))
    b.append(_text(172, yb + 9, legend, size=10, extra=' fill="#555"'))
    return _svg(W, H, f"{c}: fall rate per ladder level ({spec['parameter']}, {spec['unit']})", b, "fig-heatmap")


def _nice_ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    """Round tick values (1, 2, 5 x 10^k steps) covering [lo, hi]."""
    span = hi - lo
    raw = span / max(1, n - 1)
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw - 1e-12 * mag)
    t0, t1 = math.floor(lo / step + 1e-9), math.ceil(hi / step - 1e-9)
    return [round(k * step, 12) for k in range(t0, t1 + 1)]


def _tick_label(v: float, step: float | None = None) -> str:
    if v == 0:
        return "0"
    if step is not None:
        d = max(0, -math.floor(math.log10(step) + 1e-9))
        return f"{v:.{d}f}"
    k = round(math.log10(abs(v)))
    return f"{v:g}" if -3 <= k <= 4 else f"1e{k}"


def _axis(vals: list[float]) -> tuple[str, Any, list[float], list[str]]:
    """The x axis of a strip plot: (kind, value -> [0, 1], ticks, tick labels). Linear,
    unless the finite values span more than two decades: then logarithmic (all positive)
    or symmetric-logarithmic (``sign(v) log10(1 + |v|/c)``, linear within ``c`` of 0)."""
    lo, hi = min(vals), max(vals)
    nz = sorted(abs(v) for v in vals if v != 0)
    big = max(abs(lo), abs(hi))
    if nz and big / nz[0] > 100:
        if lo > 0:
            a, b = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
            ticks = [10.0 ** k for k in range(a, b + 1)]
            return "log", lambda v: (math.log10(v) - a) / (b - a), ticks, [_tick_label(t) for t in ticks]
        top = math.ceil(math.log10(big))
        c = 10.0 ** max(math.floor(math.log10(nz[0])), top - 5)
        T = lambda v: math.copysign(math.log10(1 + abs(v) / c), v)  # noqa: E731
        mags = [c * 10.0 ** k for k in range(0, top - round(math.log10(c)) + 1)]
        ticks = ([-m for m in reversed(mags) if m <= -lo * 1.5] + [0.0] + [m for m in mags if m <= hi * 1.5])
        t0 = T(min(lo, ticks[0]))
        t1 = T(max(hi, ticks[-1]))
        if t1 - t0 < 1e-12:
            t0, t1 = t0 - 1, t1 + 1
        return "symlog", lambda v: (T(v) - t0) / (t1 - t0), ticks, [_tick_label(t) for t in ticks]
    if hi - lo < 1e-12 * max(1.0, abs(hi)):
        lo, hi = lo - max(0.5, abs(lo) * 0.1), hi + max(0.5, abs(hi) * 0.1)
    ticks = _nice_ticks(lo, hi)
    lo, hi = ticks[0], ticks[-1]
    step = ticks[1] - ticks[0] if len(ticks) > 1 else None
    return "linear", lambda v: (v - lo) / (hi - lo), ticks, [_tick_label(t, step) for t in ticks]


def _svg_strip(c: str, key: str, rs: list[dict[str, Any]], colors: dict[str, str], labels: dict[str, str]) -> str:
    """Per-episode values of PI ``key`` in category ``c``: one row per policy, a dot per
    episode (square: the robot fell or the physics diverged), a black tick at the mean of
    all episodes (:func:`_axis` picks a linear, log or symmetric-log scale)."""
    head, scale, fmt = PI_COLUMNS[key]
    series = []
    for r in rs:
        pts = [(float(e["pis"][key]) * scale, bool(e["pis"].get("fall_check")) or bool(e["pis"].get("diverged")))
               for e in r["episodes"] if e["category"] == c and not _missing(e["pis"].get(key))]
        series.append((r["_label"], pts))
    vals = [v for _, pts in series for v, _ in pts]
    RH, HT, HB = 20.0, 24.0, 30.0
    ML = max([_tw(labels[lab]) for lab, _ in series] + [80.0]) + 14
    W = max(ML + 300.0, 560.0)
    H = HT + RH * len(series) + HB
    x0, x1 = ML + 6, W - 14
    if not vals:
        title = f"{c}: {head}"
        b = [f'<rect x="0" y="0" width="{_n(W)}" height="{_n(H)}" fill="#fff"/>',
             _text(6, 15, title, size=11.5, extra=' font-weight="bold"'),
             _text(x0, HT + 14, "no finite values", size=10.5, extra=' fill="#777"')]
        return _svg(W, H, title + ": no finite values", b, "fig-strip")
    kind, U, ticks, tlab = _axis(vals)
    X = lambda v: x0 + (x1 - x0) * U(v)  # noqa: E731
    title = f"{c}: {head}" + {"linear": "", "log": " (log scale)", "symlog": " (symmetric log scale)"}[kind]
    b = [f'<rect x="0" y="0" width="{_n(W)}" height="{_n(H)}" fill="#fff"/>',
         _text(6, 15, title, size=11.5, extra=' font-weight="bold"')]
    yb = HT + RH * len(series)
    placed: list[float] = []  # tick labels at least 26 px apart: 0 and the largest magnitudes first
    for t, s in sorted(zip(ticks, tlab), key=lambda ts: (ts[0] != 0, -abs(ts[0]))):
        if any(abs(X(t) - q) < 26 for q in placed):
            continue
        placed.append(X(t))
        b.append(f'<line x1="{_n(X(t))}" x2="{_n(X(t))}" y1="{_n(HT)}" y2="{_n(yb + 3)}" stroke="#e6e6e6"/>')
        b.append(_text(X(t), yb + 14, s, "middle", 9.5, ' fill="#555"'))
    b.append(_text(x1, yb + 26, f"{head}; dot: an episode, square: it fell, tick: mean", "end", 9.5, ' fill="#555"'))
    for i, (lab, pts) in enumerate(series):
        yc = HT + RH * i + RH / 2
        if i % 2 == 0:
            b.append(f'<rect x="0" y="{_n(yc - RH / 2)}" width="{_n(W)}" height="{_n(RH)}" fill="#f6f6f6"/>')
        b.append(f'<g><title>{_E(lab)}</title>{_text(6, yc + 4, labels[lab])}</g>')
        if not pts:
            b.append(_text(x0, yc + 4, "–", size=10, extra=' fill="#777"'))
            continue
        dot = lambda k, v: f"M{round(X(v))} {round(yc) + 2 * ((k % 5) - 2)}h0"  # noqa: E731 (jittered by index)
        up = "".join(dot(k, v) for k, (v, fell) in enumerate(pts) if not fell)
        down = "".join(dot(k, v) for k, (v, fell) in enumerate(pts) if fell)
        vs = sorted(v for v, _ in pts)
        mean = sum(vs) / len(vs)
        med = vs[len(vs) // 2] if len(vs) % 2 else 0.5 * (vs[len(vs) // 2 - 1] + vs[len(vs) // 2])
        n_fell = sum(f for _, f in pts)
        tip = (f"{lab} — {c}, {head}: {len(pts)} episodes ({n_fell} fell); mean {_f(mean, fmt)}, median "
               f"{_f(med, fmt)}, min {_f(vs[0], fmt)}, max {_f(vs[-1], fmt)}")
        g = [f"<title>{_E(tip)}</title>"]
        if up:
            g.append(f'<path d="{up}" stroke="{colors[lab]}" stroke-width="6" stroke-linecap="round" '
                     'stroke-opacity="0.8" fill="none"/>')
        if down:
            g.append(f'<path d="{down}" stroke="#555" stroke-width="5" stroke-linecap="square" '
                     'stroke-opacity="0.75" fill="none"/>')
        if kind != "log" or mean > 0:
            g.append(f'<path d="M{_n(X(mean))} {_n(yc - 8)}v16" stroke="#111" stroke-width="1.6"/>')
        b.append("<g>" + "".join(g) + "</g>")
    return _svg(W, H, title, b, "fig-strip")


# --------------------------------------------------------------------------- HTML
_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;margin:1.5em auto;max-width:1560px;color:#222;padding:0 1em;line-height:1.35}
h1{font-size:1.6em;margin-bottom:.2em}h2{margin-top:1.8em;border-bottom:2px solid #bbb}h3{margin-top:1.5em;border-bottom:1px solid #e3e3e3}
h4{margin:1em 0 .3em;font-size:1em}
table{border-collapse:collapse;margin:.4em 0;font-size:.82em}th,td{border:1px solid #ddd;padding:2px 6px;text-align:right;vertical-align:top}
thead th{background:#f0f0f0;font-weight:600}th.txt{text-align:left}
tbody th{text-align:left;font-weight:normal;min-width:16em;max-width:24em}td{white-space:nowrap}td.txt.wrap{white-space:normal;min-width:9em}
tbody tr:nth-child(even){background:#fafafa}td.failed{color:#a50f15;font-weight:600}td.txt{text-align:left}
.scroll{overflow-x:auto;max-width:100%}.note{color:#555;font-size:.9em}
.figs{display:flex;flex-wrap:wrap;gap:.8em;align-items:flex-start;margin:.5em 0}
figure{margin:0}svg{max-width:100%;height:auto;border:1px solid #e6e6e6}
code{background:#f4f4f4;padding:0 3px;font-size:.95em}nav ul{margin:.2em 0}nav li{margin:.15em 0}
"""

_JS = """(function(){
function key(r,i){var s=r.cells[i].textContent.trim(),v=parseFloat(s);return isNaN(v)?s:v;}
document.querySelectorAll('table.sortable').forEach(function(t){
 var body=t.tBodies[0];
 Array.prototype.forEach.call(t.tHead.rows[0].cells,function(th,i){
  th.style.cursor='pointer';th.title='sort';
  th.addEventListener('click',function(){
   var asc=th.getAttribute('data-sort')!=='asc';th.setAttribute('data-sort',asc?'asc':'desc');
   var rows=Array.prototype.slice.call(body.rows);
   rows.sort(function(a,b){var x=key(a,i),y=key(b,i);
    var c=typeof x===typeof y?(x<y?-1:x>y?1:0):(typeof x==='number'?-1:1);return asc?c:-c;});
   rows.forEach(function(r){body.appendChild(r);});
  });
 });
});
document.body.setAttribute('data-sortable','1');
})();"""


def _html_inline(s: str) -> str:
    """Escape ``s`` and render its Markdown-style ```code```, ``**bold**`` and ``*italic*`` spans."""
    out = []
    for i, part in enumerate(_E(s).split("`")):
        if i % 2:
            out.append(f"<code>{part}</code>")
        else:
            part = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", part)
            out.append(re.sub(r"\*(\S(?:.*?\S)?)\*", r"<em>\1</em>", part))
    return "".join(out)


def _html_label(label: str) -> str:
    """A policy label with line-break opportunities after ``/`` and before `` (``."""
    return _E(label).replace("/", "/<wbr>").replace(" (", " <wbr>(")


def _html_table(t: _Table) -> str:
    text_col = [j == 0 or t.kind == "provenance" or any(isinstance(r[j], _Code) for r in t.rows)
                for j in range(len(t.header))]
    head = "".join(('<th scope="col" class="txt">' if tc else '<th scope="col">') + f"{_E(h)}</th>"
                   for h, tc in zip(t.header, text_col))
    rows = []
    for pol, r in zip(t.policies, t.rows):
        cells = [f'<th scope="row"><code>{_html_label(r[0])}</code></th>']
        for x in r[1:]:
            if isinstance(x, _Code):
                cells.append(f'<td class="txt"><code>{_E(x)}</code></td>')
            elif t.kind == "levels" and x.endswith(" failed"):
                cells.append(f'<td class="failed">{_E(x)}</td>')
            elif t.kind == "provenance":
                cells.append(f'<td class="txt wrap">{_html_inline(x)}</td>')
            else:
                cells.append(f"<td>{_E(x)}</td>")
        rows.append(f'<tr class="policy-row" data-policy="{_E(pol)}">' + "".join(cells) + "</tr>")
    return (f'<div class="scroll"><table class="{t.kind} sortable"><thead><tr>{head}</tr></thead><tbody>'
            + "".join(rows) + "</tbody></table></div>")


def _anchor(*parts: str) -> str:
    return "-".join("".join(ch if ch.isalnum() or ch in "_.-" else "_" for ch in p) for p in parts)


def render_html(results: list[dict[str, Any]], source: str = "leaderboard/results/*.json") -> str:
    """The static page: the tables of :func:`render_markdown` plus inline SVG figures."""
    P: list[str] = []
    groups = _groups(results)
    P.append("<header><h1>wbc-bench leaderboard</h1>"
             f'<p class="note">Generated by <code>wbc-bench leaderboard</code> from <code>{_E(source)}</code>; '
             "the same tables as <code>LEADERBOARD.md</code>, with figures. A static page: it needs no JavaScript "
             "(a script only makes the tables sortable by a click on a column header).</p></header>")
    if not groups:
        P.append("<p>No results yet.</p>")
    else:
        nav = []
        for gi, (proto, rs, _) in enumerate(groups):
            pid = _group_anchor(gi, proto)
            cats = ", ".join(f'<a href="#{_anchor(pid, c)}">{_E(c)}</a>' for c in proto["categories"])
            nav.append(f'<li><a href="#{pid}">{_html_inline(_group_title(proto))}</a> ({len(rs)} results): '
                       f'<a href="#{pid}-overall">overall</a>, {cats}, <a href="#{pid}-provenance">provenance</a></li>')
        P.append("<nav><ul>" + "".join(nav) + "</ul></nav>")
    for gi, (proto, rs, shipped) in enumerate(groups):
        pid = _group_anchor(gi, proto)
        colors = {r["_label"]: PALETTE[i % len(PALETTE)] for i, r in enumerate(rs)}
        labels = _fig_labels([r["_label"] for r in rs])
        P.append(f'<section class="protocol" id="{pid}" data-protocol="{_E(proto["name"])}" '
                 f'data-robot="{_E(proto["robot"])}">')
        P.append(f'<h2>{_html_inline(_group_title(proto))}</h2><p>{_E(proto.get("description", ""))}</p>')
        P.append("<ul>" + "".join(f"<li>{_html_inline(x)}</li>" for x in _protocol_bullets(proto, shipped, rs)) + "</ul>")
        P.append('<p class="note">Caveats:</p><ul class="note">' + "".join(f"<li>{_html_inline(c)}</li>"
                                                                            for c in _caveats(proto["robot"])) + "</ul>")
        P.append(f'<h3 id="{pid}-overall">Overall</h3>' + _html_table(_overall_table(rs)))
        ts = _training_seeds_table(rs)
        if ts is not None:
            P.append(f'<h3 id="{pid}-training-seeds">Learned agents over their training seeds</h3>'
                     f'<p class="note">{_E(TRAINING_SEEDS_NOTE)}</p>' + _html_table(ts))
        P.append('<div class="figs"><figure>' + _svg_scores(proto, rs, colors, labels) + "</figure></div>")
        for c, spec in proto["categories"].items():
            cid = _anchor(pid, c)
            P.append(f'<section class="category" id="{cid}" data-category="{_E(c)}">')
            P.append(f"<h3>Category <code>{_E(c)}</code></h3><p>{_html_inline(_category_line(spec))}</p>")
            P.append(_html_table(_category_table(rs, c, spec)))
            P.append("<h4>Fall rate per level (status under the 30 % rule)</h4>"
                     '<div class="figs"><div>' + _html_table(_levels_table(rs, c, spec)) + "</div><figure>"
                     + _svg_heatmap(c, spec, rs, labels) + "</figure></div>")
            P.append("<h4>Per-episode PIs</h4>"
                     '<div class="figs">' + "".join(f"<figure>{_svg_strip(c, k, rs, colors, labels)}</figure>"
                                                    for k in FIGURE_PIS) + "</div>")
            P.append("</section>")
        P.append(f'<h3 id="{pid}-provenance">Provenance</h3><p class="note">{_html_inline(PROVENANCE_NOTE)}</p>'
                 + _html_table(_provenance_table(rs)))
        P.append("</section>")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            "<title>wbc-bench leaderboard</title>"
            "<!-- GENERATED by `wbc-bench leaderboard`; do not edit by hand. Self-contained: no external resources. -->"
            f"<style>{_CSS}</style></head><body>\n" + "\n".join(P) + f"\n<script>{_JS}</script></body></html>\n")


def write_leaderboard(results_dir: str | Path = "leaderboard/results", md: str | Path = "leaderboard/LEADERBOARD.md",
                      html_path: str | Path = "leaderboard/index.html") -> list[dict[str, Any]]:
    """Read every results file of ``results_dir`` and (atomically) write the Markdown and
    HTML pages. A missing directory, one without any ``*.json`` file or an invalid file
    (:func:`collect`) is a :class:`ResultsError`, and nothing is written."""
    d = Path(results_dir)
    if not d.is_dir():
        raise ResultsError(f"--results {d}: no such directory" if not d.exists() else f"--results {d}: not a directory")
    if not any(d.glob("*.json")):
        raise ResultsError(f"--results {d}: no results files (*.json) in it; nothing written")
    results = collect(d)
    src = f"{Path(results_dir).as_posix()}/*.json"
    atomic_write_text(md, render_markdown(results, src))
    atomic_write_text(html_path, render_html(results, src))
    return results
