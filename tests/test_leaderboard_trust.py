"""Leaderboard trust and output paths: recomputed aggregates, protocol hashes, missing
results directories, protocol names, export-eurobench and run output files."""

import math
from pathlib import Path

import pytest

from wbc_bench.cli import main
from wbc_bench.scoring.leaderboard import collect, first_difference
from wbc_bench.scoring.protocol import ProtocolError, load_protocol
from wbc_bench.scoring.results import ResultsError
from helpers import copy_committed_results, edit_json

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "leaderboard" / "results"


@pytest.fixture
def results(tmp_path):
    return copy_committed_results(tmp_path)


def _lb(results, tmp_path):
    return main(["leaderboard", "--results", str(results), "--md", str(tmp_path / "LB.md"),
                 "--html", str(tmp_path / "index.html")])


# --------------------------------------------------------------------------- 4a
def test_the_committed_leaderboard_regenerates(tmp_path, capsys):
    assert main(["leaderboard", "--md", str(tmp_path / "LB.md"), "--html", str(tmp_path / "index.html")]) == 0
    md = (tmp_path / "LB.md").read_text()
    for f in COMMITTED.glob("*.json"):
        assert f"`{f.name}`" in md


def test_an_edited_aggregate_is_refused_naming_the_file_and_field(results, tmp_path, capsys):
    """zero torque with a forged overall IQM of 1 would rank first: refused, nothing written."""
    def forge(d):
        d["aggregates"]["overall"]["iqm"] = 1.0
    edit_json(results / "zero_quick.json", forge)
    with pytest.raises(ResultsError, match=r"zero_quick\.json: stored aggregates differ.*aggregates\.overall\.iqm: "
                                           r"stored 1\.0, recomputed 0\.0"):
        collect(results)
    assert _lb(results, tmp_path) == 2
    assert "zero_quick.json" in capsys.readouterr().err
    assert not (tmp_path / "LB.md").exists() and not (tmp_path / "index.html").exists()


def test_edited_category_scores_and_level_statuses_are_refused(results):
    def forge(d):
        d["aggregates"]["categories"]["push"]["levels"][2]["status"] = "stable"
    edit_json(results / "pd_hold_quick.json", forge)
    with pytest.raises(ResultsError, match=r"aggregates\.categories\.push\.levels\[2\]\.status"):
        collect(results)


def test_the_rendered_scores_are_the_recomputed_ones(results):
    res = {r["_file"]: r for r in collect(results)}
    assert res["zero_quick.json"]["aggregates"]["overall"]["iqm"] == 0.0
    assert res["mcb_quick.json"]["aggregates"]["overall"]["iqm"] == pytest.approx(2 / 3)


def test_first_difference_tolerance_and_nan():
    assert first_difference({"a": None, "b": [1.0, 2.0]}, {"a": math.nan, "b": [1.0, 2.0 + 1e-14]}) is None
    assert first_difference({"a": math.nan}, {"a": None}) is None
    assert first_difference({"a": 1.0}, {"a": 1.0 + 1e-6}) == "aggregates.a: stored 1.0, recomputed 1.000001"
    assert first_difference({"a": None}, {"a": 0.0}) == "aggregates.a: stored None, recomputed 0.0"
    assert first_difference({"l": [1]}, {"l": [1, 2]}) == "aggregates.l: stored 1 items, recomputed 2"
    assert first_difference({"s": "failed"}, {"s": "stable"}) == "aggregates.s: stored 'failed', recomputed 'stable'"


def test_a_protocol_whose_hash_does_not_match_its_content_is_refused(results, tmp_path, capsys):
    """Edited level values (or episode tasks) with the original hash kept: refused."""
    def forge(d):
        d["protocol"]["categories"]["push"]["levels"][2]["value"] = 50.0
        for e in d["episodes"]:
            if e["level"] == "J35":
                e["level_value"] = 50.0
    edit_json(results / "mcb_quick.json", forge)
    with pytest.raises(ResultsError, match=r"mcb_quick\.json: field 'protocol\.hash'"):
        collect(results)
    assert _lb(results, tmp_path) == 2
    assert "protocol.hash" in capsys.readouterr().err


def test_a_dropped_episode_is_refused(results):
    def forge(d):
        d["episodes"] = [e for e in d["episodes"] if e["key"] != "push/J35/seed0"]
        d["protocol"]["n_episodes"] -= 1
    edit_json(results / "mcb_quick.json", forge)
    with pytest.raises(ResultsError, match="protocol.hash"):
        collect(results)


# --------------------------------------------------------------------------- 4b
def test_a_missing_or_empty_results_directory_writes_nothing(tmp_path, capsys):
    md, html = tmp_path / "LB.md", tmp_path / "index.html"
    md.write_text("committed leaderboard\n")
    html.write_text("committed page\n")
    argv = ["--md", str(md), "--html", str(html)]
    assert main(["leaderboard", "--results", str(tmp_path / "leaderbord" / "results")] + argv) == 2
    assert "no such directory" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("x")
    assert main(["leaderboard", "--results", str(tmp_path / "empty")] + argv) == 2
    assert "no results files" in capsys.readouterr().err
    assert md.read_text() == "committed leaderboard\n" and html.read_text() == "committed page\n"


# --------------------------------------------------------------------------- 4c
def test_protocol_names_must_be_safe(tmp_path, capsys):
    for bad in ("../../x", "a/b", "..", ".hidden", "x..y", "/etc/passwd"):
        with pytest.raises(ProtocolError, match="invalid protocol name"):
            load_protocol(bad)
    text = (REPO / "tasks" / "protocols" / "quick.yaml").read_text()
    p = tmp_path / "evil.yaml"
    p.write_text("name: ../../escape\n" + "\n".join(l for l in text.splitlines() if not l.startswith("name:")))
    with pytest.raises(ProtocolError, match=r"evil\.yaml: field 'name': invalid protocol name '\.\./\.\./escape'"):
        load_protocol(p)
    q = tmp_path / "bad name.yaml"
    q.write_text("\n".join(l for l in text.splitlines() if not l.startswith("name:")))
    with pytest.raises(ProtocolError, match="default: the file stem"):
        load_protocol(q)
    assert main(["evaluate", "--policy", "zero", "--protocol", str(p), "--quiet"]) == 2
    assert "invalid protocol name" in capsys.readouterr().err
    assert not (REPO / "escape.json").exists() and not (REPO.parent / "escape.json").exists()
    assert load_protocol("quick").name == "quick"


# --------------------------------------------------------------------------- 4d
def test_export_eurobench_refuses_an_existing_file_or_a_non_empty_directory(tmp_path, capsys):
    res = str(COMMITTED / "pd_hold_quick.json")
    f = tmp_path / "taken"
    f.write_text("x")
    assert main(["export-eurobench", res, "--out", str(f)]) == 2
    assert "is an existing file" in capsys.readouterr().err
    assert main(["export-eurobench", res, "--out", str(f / "sub")]) == 2
    out = tmp_path / "eb"
    assert main(["export-eurobench", res, "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["export-eurobench", res, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "not empty" in err and "--force" in err
    assert main(["export-eurobench", res, "--out", str(out), "--force"]) == 0


# --------------------------------------------------------------------------- 4e
@pytest.fixture
def no_episode(monkeypatch):
    import wbc_bench.cli as cli

    monkeypatch.setattr(cli, "run_episode", lambda *a, **k: pytest.fail("the episode ran"))


def _run(*extra):
    return main(["run", "wbc_bench/Stand-v0", "--seconds", "0.01", "--quiet", *extra])


def test_run_refuses_outputs_that_write_the_same_file(tmp_path, no_episode, capsys):
    assert _run("--video", str(tmp_path / "x.mp4"), "--plot", str(tmp_path / "x.png")) == 2
    assert "--video's frame PNG" in capsys.readouterr().err
    assert _run("--video", str(tmp_path / "x.png"), "--plot", str(tmp_path / "x.png")) == 2
    assert _run("--video", str(tmp_path / "x.png"), "--plot", str(tmp_path / "sub" / ".." / "x.png")) == 2
    assert not list(tmp_path.iterdir())


def test_run_refuses_to_overwrite_unless_forced(tmp_path, no_episode, capsys):
    plot = tmp_path / "com.png"
    plot.write_bytes(b"old")
    assert _run("--plot", str(plot)) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    (tmp_path / "v.png").write_bytes(b"old frame")  # the frame PNG of v.mp4
    assert _run("--video", str(tmp_path / "v.mp4")) == 2
    assert _run("--plot", str(tmp_path)) == 2  # a directory
    assert plot.read_bytes() == b"old"


def test_run_force_overwrites_the_plot(tmp_path):
    plot = tmp_path / "com.png"
    plot.write_bytes(b"old")
    assert _run("--plot", str(plot), "--force") == 0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_score_refuses_a_baseline_whose_protocol_content_was_edited(tmp_path, capsys):
    proto = tmp_path / "t.yaml"
    proto.write_text("name: t\ndescription: d\nepisode_seconds: 0.05\nbootstrap: {reps: 100, seed: 0}\n"
                     "entries:\n  - ladder: stand\n    levels: [nominal]\n    seeds: [0]\n")
    base = tmp_path / "base.json"
    assert main(["evaluate", "--policy", "pd_hold", "--protocol", str(proto), "--out", str(base), "--quiet"]) == 0
    argv = ["score", "--policy", "pd_hold", "--protocol", str(proto), "--baseline", str(base), "--quiet"]
    assert main(argv) == 0
    capsys.readouterr()
    edit_json(base, lambda d: d["episodes"][0]["env_kwargs"].update(episode_seconds=9.0))  # hash kept
    assert main(argv) == 2
    assert "base.json: field 'protocol.hash'" in capsys.readouterr().err
