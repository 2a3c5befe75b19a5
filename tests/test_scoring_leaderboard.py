"""The leaderboard: Markdown tables and a static HTML page of real (short) evaluations,
readable in headless Chromium with JavaScript off; and the rules of docs/submitting.md
that tests/test_leaderboard_trust.py does not cover: the documented CLI path for an
outside ``module:Class`` policy, the fields the protocol hash covers, incomplete files,
results of another version of a shipped protocol, duplicate labels and provenance."""

import json
import re
import shutil
from pathlib import Path

import pytest

from test_leaderboard_page import (body_attrs, needs_chromium, parse, policies_and_categories_of_markdown,
                                   run_chromium)
from wbc_bench.cli import main
from wbc_bench.scoring.aggregate import aggregate
from wbc_bench.scoring.evaluate import evaluate
from wbc_bench.scoring.leaderboard import FIGURE_PIS, collect, render_markdown, write_leaderboard
from wbc_bench.scoring.protocol import results_protocol_hash
from wbc_bench.scoring.results import ResultsError, sanitize
from helpers import copy_committed_results, edit_json

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "leaderboard" / "results"

PROTO = """name: lb
description: Stand-v0 for 0.35 s
episode_seconds: 0.35
bootstrap: {reps: 200, seed: 0}
entries:
  - ladder: stand
    levels: [nominal]
    seeds: [0, 1]
"""
POLICIES = ("zero", "pd_hold")


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    d = tmp_path_factory.mktemp("lb")
    (d / "p.yaml").write_text(PROTO)
    for pol in POLICIES:
        evaluate(pol, d / "p.yaml", out=d / "results" / f"{pol}.json", progress=False)
    write_leaderboard(d / "results", d / "LEADERBOARD.md", d / "index.html")
    return d


def test_markdown_has_one_table_per_category_and_every_policy(board):
    md = (board / "LEADERBOARD.md").read_text()
    assert md.startswith("# wbc-bench leaderboard")
    assert "do not edit by hand" in md and "Caveats" in md and "content hash" in md
    assert md.count("### Category `stand`") == 1
    for pol in POLICIES:
        assert md.count(f"| `{pol}` |") == 4  # overall, category, levels, provenance
    # generated output is a pure function of the results files
    assert render_markdown(collect(board / "results"), f"{(board / 'results').as_posix()}/*.json") == md


def test_html_is_self_contained(board):
    page = (board / "index.html").read_text()
    assert "<script src" not in page and "<link" not in page and "@import" not in page
    assert "https://" not in page


def test_incomplete_or_foreign_files_in_the_results_dir_are_errors(board, tmp_path):
    shutil.copytree(board / "results", tmp_path / "r")
    (tmp_path / "r" / "junk.json").write_text(json.dumps({"schema": "other"}))
    with pytest.raises(ResultsError, match="junk.json"):
        collect(tmp_path / "r")


def test_the_html_tables_are_static(board):
    p = parse((board / "index.html").read_text())
    for pol in POLICIES:
        assert sum(1 for t, a in p.tags if t == "tr" and a.get("data-policy") == pol) == 4
    assert [s["class"] for s in p.svgs] == ["fig-scores", "fig-heatmap"] + ["fig-strip"] * len(FIGURE_PIS)
    assert all(s["title"] for s in p.svgs)


@needs_chromium
def test_html_renders_every_category_policy_and_figure_in_chromium_without_javascript(board, tmp_path):
    dom = run_chromium(board / "index.html", tmp_path / "p1", "--dump-dom").stdout
    assert "data-sortable" not in body_attrs(dom)  # JavaScript was off
    p = parse(dom)
    text = re.sub(r"\s+", " ", "".join(p.text))
    assert "Category stand" in text and "Protocol lb" in text
    for pol in POLICIES:
        # overall, category, level and provenance tables each have a row per policy
        assert dom.count(f'class="policy-row" data-policy="{pol}"') == 4
    assert len(p.svgs) == 2 + len(FIGURE_PIS) and all(s["title"] for s in p.svgs)
    assert "stand: fall rate per ladder level (sensor_noise, x SENSOR_NOISE_STD)" in [s["title"] for s in p.svgs]
    # the Markdown twin has the same categories and policies
    pols, cats = policies_and_categories_of_markdown((board / "LEADERBOARD.md").read_text())
    assert cats == [a["data-category"] for t, a in p.tags if t == "section" and "data-category" in a] == ["stand"]
    assert pols == {a["data-policy"] for t, a in p.tags if t == "tr" and "data-policy" in a} == set(POLICIES)
    shot = tmp_path / "page.png"
    run_chromium(board / "index.html", tmp_path / "p2", "--window-size=1280,2400", f"--screenshot={shot}")
    from PIL import Image

    im = Image.open(shot).convert("L")
    assert im.size == (1280, 2400) and sum(im.histogram()[:128]) > 0.005 * 1280 * 2400


@needs_chromium
def test_with_javascript_the_tables_become_sortable_and_the_content_is_the_same(board, tmp_path):
    on = run_chromium(board / "index.html", tmp_path / "on", "--dump-dom", javascript=True).stdout
    off = run_chromium(board / "index.html", tmp_path / "off", "--dump-dom").stdout
    assert 'data-sortable="1"' in body_attrs(on)
    strip = lambda d: re.sub(r' (data-sortable="1"|style="cursor: pointer;"|title="sort")', "", d)  # noqa: E731
    assert strip(on) == strip(off)


# --------------------------------------------------------------------------- docs/submitting.md
@pytest.fixture
def results(tmp_path):
    return copy_committed_results(tmp_path)


def test_the_documented_cli_path_for_an_outside_policy(tmp_path, capsys):
    """wbc-bench evaluate --policy module:Class -> results JSON -> wbc-bench leaderboard."""
    (tmp_path / "p.yaml").write_text(PROTO)
    res = tmp_path / "results"
    out = res / "pd_hold_as_module_lb.json"
    assert main(["evaluate", "--policy", "wbc_bench.controllers.baselines:PDHoldPolicy", "--protocol",
                 str(tmp_path / "p.yaml"), "--out", str(out), "--quiet"]) == 0
    assert main(["leaderboard", "--results", str(res), "--md", str(tmp_path / "LB.md"),
                 "--html", str(tmp_path / "index.html")]) == 0
    doc = json.loads(out.read_text())
    pv = doc["provenance"]
    assert doc["policy"] == "wbc_bench.controllers.baselines:PDHoldPolicy" and doc["complete"] is True
    assert doc["protocol"]["hash"].startswith("sha256:") and pv["source_hash"].startswith("sha256:")
    assert {"wbc-bench", "mujoco", "numpy"} <= set(pv["versions"]) and pv["machine"] and pv["cpu_count"]
    assert "git_commit" in pv and "platform" in pv and "python" in pv and pv["finished"]
    md = (tmp_path / "LB.md").read_text()
    assert md.count("| `wbc_bench.controllers.baselines:PDHoldPolicy` |") == 4
    assert "shipped protocol: no `tasks/protocols/lb.yaml` in this checkout (a custom protocol)" in md
    assert pv["source_hash"].removeprefix("sha256:")[:12] in md


@pytest.mark.parametrize("field", ["settle_s", "bootstrap", "episode.env_kwargs", "episode.level_value"])
def test_a_file_without_a_field_that_the_protocol_hash_covers_is_refused(results, tmp_path, field):
    """Without it the hash cannot be recomputed, so an edited protocol could pass: refused."""
    def forge(d):
        d["protocol"]["categories"]["push"]["levels"][2]["value"] = 50.0  # shown as 'max survived'
        if field.startswith("episode."):
            del d["episodes"][3][field.split(".")[1]]
        else:
            del d["protocol"][field]
    edit_json(results / "mcb_quick.json", forge)
    want = f"episodes[3].{field.split('.')[1]}" if field.startswith("episode.") else f"protocol.{field}"
    with pytest.raises(ResultsError, match=rf"mcb_quick\.json: field '{re.escape(want)}' missing"):
        collect(results)
    assert main(["leaderboard", "--results", str(results), "--md", str(tmp_path / "LB.md"),
                 "--html", str(tmp_path / "index.html")]) == 2
    assert not (tmp_path / "LB.md").exists()


def test_an_incomplete_results_file_is_refused(results):
    edit_json(results / "pd_hold_quick.json", lambda d: d.update(complete=False))
    with pytest.raises(ResultsError, match=r"pd_hold_quick\.json: incomplete results file"):
        collect(results)


def test_results_of_another_version_of_a_shipped_protocol_get_their_own_marked_section(results):
    """A self-consistent file of a changed 'quick' (an easier push level, the hash and
    aggregates recomputed) is not compared with the shipped quick's results."""
    def other_version(d):
        d["protocol"]["categories"]["push"]["levels"][2]["value"] = 5.0
        for e in d["episodes"]:
            if e["level"] == "J35":
                e["level_value"] = 5.0
        d["protocol"]["hash"] = results_protocol_hash(d["protocol"], d["episodes"])
        d["aggregates"] = sanitize(aggregate(d["protocol"], d["episodes"]))
    edit_json(results / "mcb_quick.json", other_version)
    md = render_markdown(collect(results))
    toro = [s for s in md.split("## Protocol ")[1:] if s.startswith("`quick`\n")]  # the default robot's
    assert len(toro) == 2
    assert sum("shipped protocol: yes, the content hash of `tasks/protocols/quick.yaml`" in s for s in toro) == 1
    assert sum("shipped protocol: **no**, not the content hash of `tasks/protocols/quick.yaml`" in s
               for s in toro) == 1
    other = md.split("shipped protocol: **no**")[1].split("## Protocol")[0]
    assert "| `mcb` |" in other and "| `pd_hold` |" not in other


def test_two_results_of_one_policy_are_told_apart_by_their_file_names(results):
    shutil.copy(results / "mcb_quick.json", results / "mcb_rerun.json")
    md = render_markdown(collect(results))
    assert "| `mcb [mcb_quick.json]` |" in md and "| `mcb [mcb_rerun.json]` |" in md


def test_the_pages_show_every_files_provenance(results):
    md = render_markdown(collect(results))
    # one provenance table per protocol section: a file's row is in its protocol's table
    # one per (protocol, robot): "`quick`" (the default robot) or "`quick`, robot `g1`"
    sections = {s.split("\n", 1)[0]: s for s in md.split("## Protocol ")[1:]}
    for f in results.glob("*.json"):
        d = json.loads(f.read_text())
        pv = d["provenance"]
        robot = (d.get("env_overrides") or {}).get("robot")
        title = f"`{d['protocol']['name']}`" + (f", robot `{robot}`" if robot else "")
        prov = sections[title].split("### Provenance")[1]
        row = next(line for line in prov.splitlines()
                   if line.startswith(tuple("| `" + d["policy"] + end for end in ("`", " [", " ("))))
        assert pv["git_commit"][:10] in row and pv["source_hash"][7:19] in row
        assert f"mujoco {pv['versions']['mujoco']}" in row and f"{pv['cpu_count']} CPUs" in row
        if d.get("agent"):
            assert d["agent"]["files"]["model.zip"][:10] in row


def test_results_on_another_robot_get_their_own_tables_and_are_never_ranked_with_the_default(results):
    """A result whose env overrides name another robot is its own section ("Protocol `quick`,
    robot `g1`"), with the robot bullet, the policy label without the robot; the
    default robot's section keeps its title and its rows."""
    for f in results.glob("*_quick_g1.json"):  # the committed G1 results: this test makes its own
        f.unlink()
    shutil.copy(results / "mcb_quick.json", results / "mcb_g1_quick.json")
    edit_json(results / "mcb_g1_quick.json", lambda d: d.update(env_overrides={"robot": "g1"}))
    md = render_markdown(collect(results))
    assert md.count("## Protocol `quick`, robot `g1`") == 1
    g1 = md.split("## Protocol `quick`, robot `g1`")[1].split("## Protocol")[0]
    assert "- robot: `g1`" in g1 and "| `mcb` |" in g1 and "| `pd_hold` |" not in g1
    default = md.split("## Protocol `quick`\n")[1].split("## Protocol")[0]
    assert "- robot: `toro_like`" in default and "mcb_g1_quick.json" not in default


def test_learned_agents_show_their_training_cost(results):
    """The agent provenance's learning wall time and CPU time (metadata wall_time_s.learn,
    cpu_hours) appear per seed in the training-seeds table and in the provenance cell."""
    for s, (wall, cpu) in enumerate([(600.0, 0.31), (1260.0, 0.6), (None, None)]):
        def add(d, wall=wall, cpu=cpu):
            d["agent"].update(learn_wall_s=wall, cpu_hours=cpu)
        edit_json(results / f"sb3_ppo_Push-v0_s{s}_quick.json", add)
    md = render_markdown(collect(results))
    quick = md.split("## Protocol `quick`\n")[1].split("## Protocol")[0]
    row = next(line for line in quick.splitlines() if line.startswith("| `ppo_Push-v0 ("))
    assert row.endswith("| 10 / 21 / – min, 0.31 / 0.60 / – CPU-h |")
    assert "learned in 10 min, 0.31 CPU-h" in quick and "training time not recorded" in quick
