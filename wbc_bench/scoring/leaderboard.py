"""``wbc-bench leaderboard``: merge ``leaderboard/results/*.json`` into Markdown and HTML.

Generated files (never edited by hand):

* ``leaderboard/LEADERBOARD.md`` — per protocol, a header (protocol, hash, caveats), the
  overall table (IQM of the category scores with 95 % CIs) and one table per category
  (score with CI, max survived level value, fall rate, PI means), then the fall rate of
  every ladder level;
* ``leaderboard/index.html`` — one self-contained page (inline CSS, inline JS, the data
  embedded as JSON; no network access): the same tables built by the page's script,
  SVG plots of the scores with CIs per category and policy, and per-episode PI
  distributions (strip plots).

Only results of the same protocol (name and content hash) are compared in one table.

Nothing in a results file is taken on trust: :func:`collect` recomputes every aggregate
from the per-episode records (:func:`~wbc_bench.scoring.aggregate.aggregate`) and
refuses a file whose stored ``aggregates`` differ from the recomputation (numbers within
:data:`REL_TOL`/:data:`ABS_TOL`, NaN/None equal to NaN/None; :func:`first_difference`),
or whose stored protocol hash
differs from the hash of its stored protocol content
(:func:`~wbc_bench.scoring.protocol.check_results_protocol`); the error names the file
and the first differing field. :func:`write_leaderboard` refuses a missing results
directory or one without any ``*.json`` file, and then writes nothing.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import Any

from wbc_bench.scoring.pis import PI_KEYS
from wbc_bench.scoring.results import ResultsError, atomic_write_text, read_results, sanitize

__all__ = ["collect", "render_markdown", "render_html", "write_leaderboard", "PI_COLUMNS", "policy_label",
           "verify_aggregates", "first_difference", "REL_TOL", "ABS_TOL"]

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


def policy_label(data: dict[str, Any]) -> str:
    ov = data.get("env_overrides") or {}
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
    ``aggregates`` disagree, or if the stored protocol hash does not match its content."""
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


def _groups(results: list[dict[str, Any]]) -> list[tuple[dict[str, Any], list[dict[str, Any]]]]:
    groups: dict[tuple[str, str], list] = {}
    for r in results:
        groups.setdefault((r["protocol"]["name"], r["protocol"]["hash"]), []).append(r)
    out = []
    for _, rs in sorted(groups.items()):
        labels = [r["_label"] for r in rs]
        for r in rs:
            if labels.count(r["_label"]) > 1:
                r["_label"] = f"{r['_label']} [{r['_file']}]"
        rs.sort(key=lambda r: (-(r["aggregates"]["overall"]["iqm"] or 0.0), r["_label"]))
        out.append((rs[0]["protocol"], rs))
    return out


def _f(v: Any, fmt: str = ".3f", scale: float = 1.0) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return format(float(v) * scale, fmt)


def _ci(ci: Any) -> str:
    return "–" if not ci else f"[{_f(ci[0], '.2f')}, {_f(ci[1], '.2f')}]"


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def render_markdown(results: list[dict[str, Any]], source: str = "leaderboard/results/*.json") -> str:
    L = ["# wbc-bench leaderboard", "",
         f"<!-- GENERATED by `wbc-bench leaderboard` from {source}; do not edit by hand. -->", ""]
    if not results:
        return "\n".join(L + ["No results yet.", ""])
    for proto, rs in _groups(results):
        n = proto.get("n_episodes", "?")
        L += [f"## Protocol `{proto['name']}`", "",
              f"{proto.get('description', '')}", "",
              f"- content hash: `{proto['hash']}`",
              f"- {n} episodes per policy; categories: "
              + ", ".join(f"`{c}` ({len(s['levels'])} levels x {len(s.get('seeds', []))} seeds, {s['env']})"
                          for c, s in proto["categories"].items()),
              f"- bootstrap: {proto.get('bootstrap', {}).get('reps', '?')} replicates, seed "
              f"{proto.get('bootstrap', {}).get('seed', '?')}", "", "Caveats:", ""]
        L += [f"- {c}" for c in CAVEATS]
        L += ["", "### Overall", ""]
        rows = []
        for r in rs:
            o = r["aggregates"]["overall"]
            pv = r["provenance"]
            rows.append([f"`{r['_label']}`", _f(o["iqm"], ".3f"), _ci(o["ci95"]), _f(o.get("mean"), ".3f"),
                         str(len(r["episodes"])), (pv.get("git_commit") or "–")[:10],
                         pv.get("versions", {}).get("wbc-bench", "–"), f"`{r['_file']}`"])
        L += _md_table(["policy", "IQM", "95 % CI", "mean", "episodes", "commit", "wbc-bench", "file"], rows)
        for c, spec in proto["categories"].items():
            L += ["", f"### Category `{c}`", "",
                  f"{spec.get('description', '')} — env `{spec['env']}`, ladder parameter `{spec['parameter']}` "
                  f"({spec['unit']}).", ""]
            hdr = ["policy", "score", "95 % CI", f"max survived ({spec['unit']})", "fall rate", "diverged"]
            hdr += [h for h, _, _ in PI_COLUMNS.values()]
            rows = []
            for r in sorted(rs, key=lambda r: (-(r["aggregates"]["categories"][c]["score"] or 0.0), r["_label"])):
                a = r["aggregates"]["categories"][c]
                row = [f"`{r['_label']}`", _f(a["score"], ".3f"), _ci(a["ci95"]), _f(a["max_survived"], "g"),
                       _f(a["fall_rate"], ".2f"), str(a["n_diverged"])]
                row += [_f(a["pis"][k]["mean"], fmt, sc) for k, (_, sc, fmt) in PI_COLUMNS.items()]
                rows.append(row)
            L += _md_table(hdr, rows)
            L += ["", "Fall rate per level (status under the 30 % rule):", ""]
            names = [lv["name"] for lv in spec["levels"]]
            hdr = ["policy"] + [f"{lv['name']} ({_f(lv['value'], 'g')})" for lv in spec["levels"]]
            rows = []
            for r in rs:
                lv = {x["name"]: x for x in r["aggregates"]["categories"][c]["levels"]}
                rows.append([f"`{r['_label']}`"] + [f"{_f(lv[n]['fall_rate'], '.2f')} {lv[n]['status']}" for n in names])
            L += _md_table(hdr, rows)
        L += [""]
    return "\n".join(L) + "\n"


def _page_data(results: list[dict[str, Any]]) -> dict[str, Any]:
    groups = []
    for proto, rs in _groups(results):
        pols = []
        for r in rs:
            pols.append({
                "label": r["_label"], "file": r["_file"], "overall": r["aggregates"]["overall"],
                "commit": r["provenance"].get("git_commit"),
                "categories": {c: {k: v for k, v in a.items() if k != "pis"} | {
                    "pi_means": {k: a["pis"][k]["mean"] for k in PI_COLUMNS}}
                    for c, a in r["aggregates"]["categories"].items()},
                "episodes": [{"c": e["category"], "l": e["level"], "s": e["seed"],
                              "pis": {k: e["pis"].get(k) for k in PI_KEYS}} for e in r["episodes"]],
            })
        groups.append({"protocol": proto, "policies": pols})
    return sanitize({"groups": groups, "pi_columns": {k: list(v) for k, v in PI_COLUMNS.items()},
                     "pi_keys": list(PI_KEYS), "caveats": CAVEATS})


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:1200px;color:#222;padding:0 1em}
h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}h3{margin-top:1.2em}
table{border-collapse:collapse;margin:.5em 0;font-size:.88em}th,td{border:1px solid #ddd;padding:3px 7px;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
.note{color:#555;font-size:.9em}.plots{display:flex;flex-wrap:wrap;gap:1em}svg{background:#fff;border:1px solid #eee}
code{background:#f5f5f5;padding:0 3px}
"""

_JS = r"""
(function(){
const D = JSON.parse(document.getElementById('lb-data').textContent);
const root = document.getElementById('app');
const COLORS = ['#1f77b4','#d62728','#2ca02c','#ff7f0e','#9467bd','#8c564b','#e377c2','#7f7f7f','#bcbd22','#17becf'];
const NS = 'http://www.w3.org/2000/svg';
function el(tag, attrs, text){const e=document.createElement(tag); for(const k in (attrs||{})) e.setAttribute(k, attrs[k]); if(text!==undefined) e.textContent=text; return e;}
function sv(tag, attrs, text){const e=document.createElementNS(NS, tag); for(const k in (attrs||{})) e.setAttribute(k, attrs[k]); if(text!==undefined) e.textContent=text; return e;}
function fmt(v, f, s){ if(v===null||v===undefined||!isFinite(v)) return '\u2013'; v=v*(s||1); const m=/\.(\d+)f/.exec(f||''); return m? v.toFixed(+m[1]) : String(+v.toPrecision(6)); }
function ci(c){ return c? '['+fmt(c[0],'.2f')+', '+fmt(c[1],'.2f')+']' : '\u2013'; }
function table(header, rows, cls){ const t=el('table',{'class':cls||''}); const h=el('tr'); header.forEach(x=>h.appendChild(el('th',{},x))); t.appendChild(h);
  rows.forEach(r=>{ const tr=el('tr',{'class':'policy-row','data-policy':r.policy}); r.cells.forEach(x=>tr.appendChild(el('td',{},x))); t.appendChild(tr); }); return t; }
function barChart(title, items){ // items: {label, value, ci, color}
  const W=420, rowH=26, H=40+rowH*items.length, x0=150, x1=W-20; const s=sv('svg',{width:W,height:H,viewBox:'0 0 '+W+' '+H});
  s.appendChild(sv('text',{x:8,y:18,'font-size':13,'font-weight':'bold'},title));
  const X=v=>x0+(x1-x0)*Math.max(0,Math.min(1,v));
  [0,0.25,0.5,0.75,1].forEach(g=>{ s.appendChild(sv('line',{x1:X(g),x2:X(g),y1:26,y2:H-8,stroke:'#eee'})); s.appendChild(sv('text',{x:X(g)-8,y:H-1,'font-size':9,fill:'#777'},String(g))); });
  items.forEach((it,i)=>{ const y=30+i*rowH; s.appendChild(sv('text',{x:8,y:y+14,'font-size':11},it.label.length>22? it.label.slice(0,21)+'\u2026':it.label));
    if(it.value!==null&&isFinite(it.value)) s.appendChild(sv('rect',{x:x0,y:y+3,width:Math.max(1,X(it.value)-x0),height:rowH-10,fill:it.color,opacity:0.75,'data-policy':it.label}));
    if(it.ci){ const a=X(it.ci[0]), b=X(it.ci[1]), m=y+rowH/2-2; s.appendChild(sv('line',{x1:a,x2:b,y1:m,y2:m,stroke:'#000','stroke-width':1.5}));
      [a,b].forEach(q=>s.appendChild(sv('line',{x1:q,x2:q,y1:m-5,y2:m+5,stroke:'#000','stroke-width':1.5}))); }
  }); return s; }
function stripPlot(title, series, scale){ // series: {label, color, values}
  const W=420, rowH=26, H=50+rowH*series.length, x0=150, x1=W-20; const s=sv('svg',{width:W,height:H,viewBox:'0 0 '+W+' '+H});
  s.appendChild(sv('text',{x:8,y:18,'font-size':13,'font-weight':'bold'},title));
  let all=[]; series.forEach(r=>r.values.forEach(v=>{ if(v!==null&&isFinite(v)) all.push(v*scale); }));
  if(!all.length){ s.appendChild(sv('text',{x:x0,y:40,'font-size':11,fill:'#777'},'no finite values')); return s; }
  let lo=Math.min(...all), hi=Math.max(...all); if(hi-lo<1e-12){ lo-=1; hi+=1; }
  const X=v=>x0+(x1-x0)*(v-lo)/(hi-lo);
  [lo,(lo+hi)/2,hi].forEach(g=>{ s.appendChild(sv('line',{x1:X(g),x2:X(g),y1:26,y2:H-16,stroke:'#eee'})); s.appendChild(sv('text',{x:X(g)-12,y:H-4,'font-size':9,fill:'#777'},(+g.toPrecision(3)).toString())); });
  series.forEach((r,i)=>{ const y=32+i*rowH+rowH/2; s.appendChild(sv('text',{x:8,y:y+4,'font-size':11},r.label.length>22? r.label.slice(0,21)+'\u2026':r.label));
    r.values.forEach((v,j)=>{ if(v===null||!isFinite(v)) return; const c=sv('circle',{cx:X(v*scale),cy:y+((j%5)-2)*2,r:3.5,fill:r.color,opacity:0.7}); c.appendChild(sv('title',{},fmt(v*scale,'g'))); s.appendChild(c); });
  }); return s; }
root.appendChild(el('h1',{},'wbc-bench leaderboard'));
const cav=el('ul',{'class':'note'}); D.caveats.forEach(c=>cav.appendChild(el('li',{},c))); root.appendChild(cav);
if(!D.groups.length) root.appendChild(el('p',{},'No results yet.'));
D.groups.forEach((g,gi)=>{
  const P=g.protocol, pols=g.policies; const color={}; pols.forEach((p,i)=>color[p.label]=COLORS[i%COLORS.length]);
  const sec=el('section',{'id':'protocol-'+P.name}); root.appendChild(sec);
  sec.appendChild(el('h2',{},'Protocol '+P.name));
  sec.appendChild(el('p',{'class':'note'},(P.description||'')+' \u2014 hash '+P.hash+', '+P.n_episodes+' episodes per policy.'));
  sec.appendChild(el('h3',{},'Overall (IQM of category scores)'));
  sec.appendChild(table(['policy','IQM','95 % CI','mean','episodes','commit'], pols.map(p=>({policy:p.label, cells:[p.label, fmt(p.overall.iqm,'.3f'), ci(p.overall.ci95), fmt(p.overall.mean,'.3f'), String(p.episodes.length), (p.commit||'\u2013').slice(0,10)]})), 'overall'));
  const plots=el('div',{'class':'plots'}); sec.appendChild(plots);
  plots.appendChild(barChart('overall IQM', pols.map(p=>({label:p.label, value:p.overall.iqm, ci:p.overall.ci95, color:color[p.label]}))));
  Object.keys(P.categories).forEach(c=>plots.appendChild(barChart('score: '+c, pols.map(p=>({label:p.label, value:p.categories[c].score, ci:p.categories[c].ci95, color:color[p.label]})))));
  Object.keys(P.categories).forEach(c=>{
    const spec=P.categories[c];
    sec.appendChild(el('h3',{},'Category '+c));
    sec.appendChild(el('p',{'class':'note'},(spec.description||'')+' \u2014 env '+spec.env+', parameter '+spec.parameter+' ('+spec.unit+').'));
    const hdr=['policy','score','95 % CI','max survived ('+spec.unit+')','fall rate','diverged'].concat(Object.values(D.pi_columns).map(x=>x[0]));
    sec.appendChild(table(hdr, pols.map(p=>{ const a=p.categories[c]; return {policy:p.label, cells:[p.label, fmt(a.score,'.3f'), ci(a.ci95), fmt(a.max_survived,'g'), fmt(a.fall_rate,'.2f'), String(a.n_diverged)].concat(Object.entries(D.pi_columns).map(([k,v])=>fmt(a.pi_means[k], v[2], v[1])))}; }), 'category'));
    const lvh=['policy'].concat(spec.levels.map(l=>l.name+' ('+fmt(l.value,'g')+')'));
    sec.appendChild(table(lvh, pols.map(p=>{ const m={}; p.categories[c].levels.forEach(l=>m[l.name]=l); return {policy:p.label, cells:[p.label].concat(spec.levels.map(l=>fmt(m[l.name].fall_rate,'.2f')+' '+m[l.name].status))}; }), 'levels'));
    const dist=el('div',{'class':'plots'}); sec.appendChild(dist);
    Object.entries(D.pi_columns).forEach(([k,v])=>dist.appendChild(stripPlot(c+': '+v[0], pols.map(p=>({label:p.label, color:color[p.label], values:p.episodes.filter(e=>e.c===c).map(e=>e.pis[k])})), v[1])));
  });
});
document.body.setAttribute('data-rendered','1');
})();
"""


def render_html(results: list[dict[str, Any]]) -> str:
    data = json.dumps(_page_data(results), separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    rows = "".join(f"<li>{html.escape(r['_label'])} ({html.escape(r['protocol']['name'])})</li>" for r in results)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            "<title>wbc-bench leaderboard</title>"
            "<!-- GENERATED by `wbc-bench leaderboard`; do not edit by hand. Self-contained: no external resources. -->"
            f"<style>{_CSS}</style></head><body>"
            f"<div id=\"app\"></div><noscript><p>This page draws its tables with JavaScript; policies: <ul>{rows}</ul>"
            "See LEADERBOARD.md.</p></noscript>"
            f"<script type=\"application/json\" id=\"lb-data\">{data}</script>"
            f"<script>{_JS}</script></body></html>\n")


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
    atomic_write_text(md, render_markdown(results, f"{Path(results_dir).as_posix()}/*.json"))
    atomic_write_text(html_path, render_html(results))
    return results
