"""The leaderboard: Markdown tables, a self-contained HTML page that renders in headless Chromium."""

import json
import shutil
import subprocess

import pytest

from wbc_bench.scoring.evaluate import evaluate
from wbc_bench.scoring.leaderboard import collect, render_markdown, write_leaderboard
from wbc_bench.scoring.results import ResultsError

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


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def test_markdown_has_one_table_per_category_and_every_policy(board):
    md = (board / "LEADERBOARD.md").read_text()
    assert md.startswith("# wbc-bench leaderboard")
    assert "do not edit by hand" in md and "Caveats" in md and "content hash" in md
    assert md.count("### Category `stand`") == 1
    for pol in POLICIES:
        assert md.count(f"| `{pol}` |") == 3  # overall, category, levels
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


@pytest.mark.skipif(_chromium() is None, reason="chromium is not installed (apt-get install chromium)")
def test_html_renders_every_policy_row_in_headless_chromium(board, tmp_path):
    cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
           "--dump-dom", (board / "index.html").as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    assert 'data-rendered="1"' in dom  # the page's script ran to its end
    for pol in POLICIES:
        # overall, category and level tables each have a row per policy
        assert dom.count(f'class="policy-row" data-policy="{pol}"') == 3
    assert dom.count("<svg") >= 1 + 1 + len(("stand",)) * 10  # overall + score plots + PI distributions
