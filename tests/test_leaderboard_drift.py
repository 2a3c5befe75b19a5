"""The committed leaderboard is current: the quick protocol re-run for mcb, pd_hold and the
shipped PPO agent (seed 0, from its committed checkpoint), and for MCB on the zoo robot G1,
gives the committed per-episode PIs, and the pages regenerated from leaderboard/results/ are the
committed pages byte for byte (wbc_bench/scoring/drift.py).

The two drift tests fail when the sources changed the PIs or the page rendering since the
committed files were written: regenerate them (for every committed results file, delete
it, since evaluate reuses an existing file, and run ``wbc-bench evaluate --policy P
--protocol quick --workers 2 --out leaderboard/results/P_quick.json``; then ``wbc-bench
leaderboard``) and commit them with the change. With ``WBC_BENCH_LEADERBOARD_DIR=DIR``
they check DIR (``DIR/results/``, ``DIR/LEADERBOARD.md``, ``DIR/index.html``) instead of
``leaderboard/``. ``python scripts/check_leaderboard.py`` runs the same checks outside
pytest.
"""

import copy
import json
import os
import platform
from pathlib import Path

import pytest

from wbc_bench.scoring.drift import compare_results, leaderboard_drift, rerun_drift
from wbc_bench.scoring.results import ResultsError
from helpers import COMMITTED_RESULTS, copy_committed_results

ROOT = Path(__file__).resolve().parents[1]
#: The leaderboard checked: the committed one, or the layout (results/, LEADERBOARD.md,
#: index.html) in $WBC_BENCH_LEADERBOARD_DIR, e.g. a freshly regenerated copy.
LEADERBOARD = Path(os.environ.get("WBC_BENCH_LEADERBOARD_DIR") or ROOT / "leaderboard")
RESULTS = LEADERBOARD / "results"
MD, HTML = LEADERBOARD / "LEADERBOARD.md", LEADERBOARD / "index.html"


def _report(lines: list[str], n: int = 40) -> str:
    more = f"\n... and {len(lines) - n} more" if len(lines) > n else ""
    return "\n".join(lines[:n]) + more


@pytest.mark.parametrize("name", ["mcb_quick", "pd_hold_quick", "sb3_ppo_Push-v0_s0_quick", "mcb_quick_g1"])
def test_quick_rerun_matches_committed_results(name, tmp_path):
    """(mcb_quick_g1: a zoo robot's table, env override robot=g1; needs the robots extra.)"""
    committed = RESULTS / f"{name}.json"
    if name.endswith("_g1"):
        pytest.importorskip("cmeel")
    data = json.loads(committed.read_text())
    machine = data["provenance"].get("machine")
    if machine and machine != platform.machine():
        pytest.skip(f"{committed.name} was computed on {machine}, this is {platform.machine()}: "
                    "PIs are bit-reproducible on one machine kind only")
    diffs = rerun_drift(committed, workers=2, out=tmp_path / committed.name)
    assert not diffs, (f"{len(diffs)} differences between {committed} (committed, sources "
                       f"{data['provenance'].get('source_hash')}, git {data['provenance'].get('git_commit')}) and a "
                       f"fresh run of the code as it is:\n{_report(diffs)}\n"
                       "If the change is intended, regenerate the committed results and pages (module docstring).")


def test_leaderboard_pages_match_committed(tmp_path):
    diffs = leaderboard_drift(RESULTS, MD, HTML, out_dir=tmp_path)
    assert not diffs, _report(diffs) + f"\n(the regenerated pages: {tmp_path})"


# ------------------------------------------------------------------ the comparison itself
@pytest.fixture(scope="module")
def doc():
    return json.loads((COMMITTED_RESULTS / "mcb_quick.json").read_text())


def test_compare_results_same_document_has_no_difference(doc):
    assert compare_results(doc, copy.deepcopy(doc)) == []
    assert compare_results(COMMITTED_RESULTS / "mcb_quick.json", doc) == []


def test_compare_results_names_episode_and_pi(doc):
    b = copy.deepcopy(doc)
    e = b["episodes"][7]
    e["pis"]["com_error_rms_m"] *= 1 + 1e-6
    e["pis"]["energy_mech_J"] = None  # a missing value (nan) only matches a missing value
    b["episodes"][3]["pis"]["fall_check"] = 1.0 - b["episodes"][3]["pis"]["fall_check"]
    b["episodes"][5]["wall_s"] += 1.0  # not a PI: machine dependent
    b["provenance"]["created"] = "x"
    diffs = compare_results(doc, b)
    assert len(diffs) == 3, diffs
    assert any(d.startswith(f"{e['key']}: pis.com_error_rms_m: ") and "rel diff 1.0e-06" in d for d in diffs)
    assert any(d.startswith(f"{e['key']}: pis.energy_mech_J: ") and d.endswith("!= None") for d in diffs)
    assert any(d.startswith(f"{b['episodes'][3]['key']}: pis.fall_check: ") for d in diffs)
    a = copy.deepcopy(doc)
    a["episodes"][7]["pis"]["energy_mech_J"] = None
    assert not any("energy_mech_J" in d for d in compare_results(a, b))
    # within a looser tolerance the relative change is no difference
    assert not any("com_error_rms_m" in d for d in compare_results(doc, b, rel=1e-5))


def test_compare_results_names_protocol_policy_and_missing_episodes(doc):
    b = copy.deepcopy(doc)
    b["protocol"]["hash"] = "sha256:0"
    b["policy"] = "pd_hold"
    gone = b["episodes"].pop(0)["key"]
    b["episodes"][0]["env_kwargs"] = {**b["episodes"][0]["env_kwargs"], "sensor_noise": 9.0}
    diffs = compare_results(doc, b)
    assert any(d.startswith("protocol.hash: ") for d in diffs)
    assert any(d.startswith("policy: 'mcb' != 'pd_hold'") for d in diffs)
    assert any(d.startswith("episodes only in <document>: ") and gone in d for d in diffs)
    assert any(d.startswith(f"{b['episodes'][0]['key']}: env_kwargs: ") for d in diffs)


def test_leaderboard_drift_regenerates_byte_for_byte_and_names_the_page(tmp_path):
    res = copy_committed_results(tmp_path)
    pages = tmp_path / "pages"
    assert len(leaderboard_drift(res, tmp_path / "no.md", tmp_path / "no.html", out_dir=pages)) == 2
    md, html = pages / "LEADERBOARD.md", pages / "index.html"
    assert leaderboard_drift(res, md, html) == []  # rendering is deterministic, the source line fixed
    html.write_bytes(html.read_bytes().replace(b"</body>", b" </body>"))
    diffs = leaderboard_drift(res, md, html)
    assert len(diffs) == 1 and diffs[0].startswith(f"{html}: differs") and "first at line" in diffs[0]
    (res / "extra.json").write_text("{}")
    with pytest.raises(ResultsError):
        leaderboard_drift(res, md, html)
