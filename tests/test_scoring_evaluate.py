"""evaluate -> leaderboard -> score round trip, resume, kill-and-resume, file errors, export."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from wbc_bench.cli import main
from wbc_bench.scoring.evaluate import checkpoint_path, evaluate
from wbc_bench.scoring.results import ResultsError, read_results
from helpers import TINY_PROTOCOL as TINY



@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    (d / "tiny.yaml").write_text(TINY)
    res = d / "results"
    for pol in ("zero", "pd_hold"):
        assert main(["evaluate", "--policy", pol, "--protocol", str(d / "tiny.yaml"), "--out",
                     str(res / f"{pol}.json"), "--quiet"]) == 0
    return d


def _pis(doc):
    return {e["key"]: e["pis"] for e in doc["episodes"]}


def test_results_file_schema(tiny):
    doc = read_results(tiny / "results" / "pd_hold.json")
    assert doc["schema"] == "wbc-bench/results" and doc["schema_version"] == 1 and doc["complete"]
    assert doc["policy"] == "pd_hold" and doc["protocol"]["name"] == "tiny"
    assert doc["protocol"]["hash"].startswith("sha256:")
    assert {"wbc-bench", "mujoco", "gymnasium", "numpy"} <= set(doc["provenance"]["versions"])
    assert "git_commit" in doc["provenance"]
    assert [(e["category"], e["env"], e["level"], e["seed"]) for e in doc["episodes"]] == [
        ("stand", "wbc_bench/Stand-v0", "nominal", 0), ("stand", "wbc_bench/Stand-v0", "nominal", 1)]
    assert doc["aggregates"]["categories"]["stand"]["score"] == 1.0
    zero = read_results(tiny / "results" / "zero.json")
    assert zero["aggregates"]["categories"]["stand"]["score"] == 0.0
    assert all(e["pis"]["fall_check"] == 1.0 and e["pis"]["recovery_time_s"] is None for e in zero["episodes"])
    assert not checkpoint_path(tiny / "results" / "pd_hold.json").exists()


def test_round_trip_leaderboard_and_score_gate(tiny, capsys):
    res = tiny / "results"
    md, html = tiny / "LEADERBOARD.md", tiny / "index.html"
    assert main(["leaderboard", "--results", str(res), "--md", str(md), "--html", str(html)]) == 0
    text = md.read_text()
    assert "GENERATED" in text and "Protocol `tiny`" in text and "### Category `stand`" in text
    assert "`pd_hold`" in text and "`zero`" in text
    assert "<script" in html.read_text() and "http" not in html.read_text().replace("http://www.w3.org/2000/svg", "")
    capsys.readouterr()
    # the gate: pd_hold passes the bar, zero torque (falls) is a regression -> exit 1
    args = ["--protocol", str(tiny / "tiny.yaml"), "--quiet", "--fail-under", "stand=0.5"]
    assert main(["score", "--policy", "pd_hold", "--out", str(res / "pd_hold.json")] + args) == 0
    out = capsys.readouterr().out
    assert "| stand | 1.000 |" in out and "pass" in out
    assert main(["score", "--policy", "zero", "--out", str(res / "zero.json"), "--format", "json"] + args) == 1
    table = json.loads(capsys.readouterr().out)
    assert table["rows"]["stand"]["passed"] is False and table["passed"] is False
    assert main(["score", "--policy", "pd_hold", "--out", str(res / "pd_hold.json"), "--protocol",
                 str(tiny / "tiny.yaml"), "--quiet", "--fail-under", "overall=1.0"]) == 0
    # a bar on an unknown category is a usage error
    assert main(["score", "--policy", "pd_hold", "--out", str(res / "pd_hold.json")] + args[:3]
                + ["--fail-under", "nope=0.5"]) == 2
    assert "unknown category" in capsys.readouterr().err
    # out-of-range and repeated bars are usage errors (a bar of -1 would always pass)
    for bad in (["stand=-1"], ["stand=1.5"], ["stand=0.5", "stand=0.9"]):
        argv = ["score", "--policy", "pd_hold", "--out", str(res / "pd_hold.json")] + args[:3]
        assert main(argv + [x for b in bad for x in ("--fail-under", b)]) == 2
    assert "--fail-under" in capsys.readouterr().err


def test_the_gate_against_a_baseline_results_file(tiny, tmp_path, capsys):
    """--baseline: a score below the baseline's fails (zero torque against pd_hold), one
    at or above it passes; a baseline of another protocol is a usage error."""
    res = tiny / "results"
    common = ["--protocol", str(tiny / "tiny.yaml"), "--quiet"]
    assert main(["score", "--policy", "zero", "--out", str(res / "zero.json"), "--baseline",
                 str(res / "pd_hold.json")] + common) == 1
    out = capsys.readouterr().out
    assert "baseline `pd_hold`" in out and "| stand | 0.000 |" in out and "| 1.000 | **FAIL** |" in out
    assert main(["score", "--policy", "pd_hold", "--out", str(res / "pd_hold.json"), "--baseline",
                 str(res / "zero.json"), "--format", "json"] + common) == 0
    t = json.loads(capsys.readouterr().out)
    assert t["rows"]["stand"]["baseline"] == 0.0 and t["rows"]["stand"]["passed"] is True and t["passed"]
    assert main(["score", "--policy", "zero", "--out", str(res / "zero.json"), "--baseline",
                 str(res / "pd_hold.json"), "--tolerance", "1.0"] + common) == 0  # any drop allowed
    doc = json.loads((res / "pd_hold.json").read_text())
    doc["protocol"]["hash"] = "sha256:" + "0" * 64
    other = tmp_path / "other.json"
    other.write_text(json.dumps(doc))
    assert main(["score", "--policy", "pd_hold", "--out", str(res / "pd_hold.json"), "--baseline", str(other)]
                + common) == 2
    assert "re-run the baseline" in capsys.readouterr().err


def test_the_gate_recomputes_scores_and_refuses_stale_results(tiny, tmp_path, capsys):
    """A complete results file is not taken on trust: its stored aggregates are ignored
    (zero torque with forged 'score 1.0' aggregates still fails), and one computed by other
    wbc-bench sources is refused (exit 2) instead of being passed without a run."""
    doc = json.loads((tiny / "results" / "zero.json").read_text())
    doc["aggregates"]["categories"]["stand"]["score"] = 1.0
    doc["aggregates"]["overall"]["iqm"] = 1.0
    forged = tmp_path / "zero.json"
    forged.write_text(json.dumps(doc))
    args = ["score", "--policy", "zero", "--protocol", str(tiny / "tiny.yaml"), "--quiet", "--fail-under", "stand=0.5"]
    assert main(args + ["--out", str(forged)]) == 1
    assert "**FAIL**" in capsys.readouterr().out
    doc["provenance"]["source_hash"] = "sha256:older"
    stale = tmp_path / "stale.json"
    stale.write_text(json.dumps(doc))
    assert main(args + ["--out", str(stale)]) == 2
    assert "other wbc-bench sources" in capsys.readouterr().err


def test_a_crashing_evaluation_is_exit_3_not_a_regression(tiny, capsys):
    """CI must tell a broken policy from a score below its bar (exit 1)."""
    assert main(["score", "--policy", "helpers:CrashingPolicy", "--protocol", str(tiny / "tiny.yaml"),
                 "--quiet", "--fail-under", "stand=0.5"]) == 3
    assert "the evaluation crashed: RuntimeError: a bug in the policy" in capsys.readouterr().err
    assert main(["score", "--policy", "no_such_module:Policy", "--protocol", str(tiny / "tiny.yaml"),
                 "--quiet", "--fail-under", "stand=0.5"]) == 2  # a bad argument


def test_rerun_skips_finished_episodes(tiny):
    out = tiny / "results" / "pd_hold.json"
    before = out.read_text()
    doc = evaluate("pd_hold", tiny / "tiny.yaml", out=out, progress=False)
    assert out.read_text() == before and len(doc["episodes"]) == 2


def test_two_local_workers_give_the_same_numbers(tiny):
    doc = evaluate("pd_hold", tiny / "tiny.yaml", workers=2, out=tiny / "w2" / "pd_hold.json", progress=False)
    assert _pis(doc) == _pis(read_results(tiny / "results" / "pd_hold.json"))


def test_corrupt_and_foreign_files_are_errors_naming_them(tiny, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "wbc-bench/results", "schema_version": 1, "poli')
    with pytest.raises(ResultsError, match="bad.json.*corrupt"):
        evaluate("pd_hold", tiny / "tiny.yaml", out=bad, progress=False)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"hello": 1}))
    with pytest.raises(ResultsError, match="other.json.*not a wbc-bench results file"):
        evaluate("pd_hold", tiny / "tiny.yaml", out=other, progress=False)
    with pytest.raises(ResultsError, match="zero.json.*foreign.*policy 'zero'"):
        evaluate("pd_hold", tiny / "tiny.yaml", out=tiny / "results" / "zero.json", progress=False)
    (tmp_path / "tiny2.yaml").write_text(TINY.replace("0.4", "0.3"))
    with pytest.raises(ResultsError, match="pd_hold.json.*foreign.*protocol"):
        evaluate("pd_hold", tmp_path / "tiny2.yaml", out=tiny / "results" / "pd_hold.json", progress=False)
    # a corrupt checkpoint is named too
    ck = tmp_path / "c.json.ckpt"
    ck.write_text("{not json")
    with pytest.raises(ResultsError, match="c.json.ckpt"):
        evaluate("pd_hold", tiny / "tiny.yaml", out=tmp_path / "c.json", progress=False)
    # the CLI turns them into exit code 2
    assert main(["evaluate", "--policy", "pd_hold", "--protocol", str(tiny / "tiny.yaml"), "--out", str(bad),
                 "--quiet"]) == 2


def test_kill_mid_evaluation_leaves_no_partial_json_and_rerun_completes(tmp_path):
    proto = tmp_path / "six.yaml"
    proto.write_text(TINY.replace("seeds: [0, 1]", "seeds: [0, 1, 2, 3, 4, 5]").replace("name: tiny", "name: six"))
    out = tmp_path / "res" / "pd_hold.json"
    ckpt = checkpoint_path(out)
    cmd = [sys.executable, "-m", "wbc_bench.cli", "evaluate", "--policy", "pd_hold", "--protocol", str(proto),
           "--out", str(out), "--quiet"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        t0 = time.time()
        while time.time() - t0 < 60:
            if ckpt.exists() and len(json.loads(ckpt.read_text())["episodes"]) >= 2:
                break
            assert p.poll() is None, p.stderr.read().decode()
            time.sleep(0.02)
        os.kill(p.pid, signal.SIGKILL)
    finally:
        p.wait(timeout=30)
    assert p.returncode == -signal.SIGKILL
    assert not out.exists()
    assert sorted(x.name for x in out.parent.iterdir() if x.name.endswith(".json")) == []
    part = read_results(ckpt, require_complete=False)
    assert part["complete"] is False and 2 <= len(part["episodes"]) < 6
    done_before = {e["key"]: e for e in part["episodes"]}
    doc = evaluate("pd_hold", proto, out=out, progress=False)
    assert doc["complete"] and len(doc["episodes"]) == 6
    for e in doc["episodes"]:
        if e["key"] in done_before:
            assert e == done_before[e["key"]]  # kept, not re-run
    assert not ckpt.exists() and not list(out.parent.glob(".*.tmp"))
    assert read_results(out)["aggregates"]["categories"]["stand"]["levels"][0]["n_runs"] == 6


def test_export_eurobench_files(tiny, tmp_path):
    traj = tmp_path / "traj"
    out = tmp_path / "res.json"
    evaluate("pd_hold", tiny / "tiny.yaml", out=out, save_trajectories=traj, progress=False)
    assert len(list(traj.glob("*.npz"))) == 2
    assert main(["export-eurobench", str(out), "--out", str(tmp_path / "eb")]) == 0
    runs = sorted((tmp_path / "eb").glob("subject_pd-hold_cond_stand-nominal_run_*"))
    assert [r.name[-5:] for r in runs] == ["run_0", "run_1"]
    r = runs[0]
    for typ in ("jointAngles", "jointStates", "jointTorques", "wrench", "grf", "com"):
        f = r / f"{r.name}_{typ}.csv"
        lines = f.read_text().splitlines()
        header = lines[0].split(";")
        assert header[0] == "time [s]" and len(lines) == 402  # header + reset sample + 400 steps
        assert all(len(x.split(";")) == len(header) for x in lines[1:])
    ja = (r / f"{r.name}_jointAngles.csv").read_text().splitlines()
    assert ja[0].split(";")[1:4] == ["left_hip_yaw [deg]", "left_hip_roll [deg]", "left_hip_pitch [deg]"]
    assert float(ja[1].split(";")[3]) == pytest.approx(np.degrees(-0.3), abs=1.0)  # deg
    grf = np.array([[float(v) for v in x.split(";")] for x in (r / f"{r.name}_grf.csv").read_text().splitlines()[1:]])
    assert grf[-1, 2] == pytest.approx(76.4 * 9.81, rel=0.05)  # ISB: y up carries the weight
    assert (r / "condition_stand-nominal.yaml").is_file()
    assert yaml.safe_load((r / "condition_stand-nominal.yaml").read_text())["seed"] == 0
    res = read_results(out)
    for name in ("fall_check", "com_error_rms_m", "tau_ratio_max", "energy_injected_J"):
        d = yaml.safe_load((r / "pi" / f"{name}.yaml").read_text())
        assert d["type"] == "scalar" and d["value"] == pytest.approx(res["episodes"][0]["pis"][name])
    d = yaml.safe_load((r / "pi" / "cop_path_length.yaml").read_text())
    assert d["type"] == "vector" and d["label"] == ["pl", "plap", "plml"] and len(d["value"]) == 3
    for alias, name in (("pi_pl", "cop_path_length_m"), ("pi_ea", "cop_ellipse_area_m2"), ("Fall_check", "fall_check")):
        d = yaml.safe_load((r / "pi" / f"{alias}.yaml").read_text())  # the EUROBENCH file names too
        assert d["type"] == "scalar" and d["value"] == pytest.approx(res["episodes"][0]["pis"][name])
    assert (tmp_path / "eb" / "subject_pd-hold_info.yaml").is_file() and (r / f"{r.name}_info.yaml").is_file()
    assert not (r / "pi" / "pi_bodysway.yaml").exists()  # no push: no BenchBalance vector


PUSH = """name: tinypush
description: the ladder's 10 N s push (at 1 s), 1.5 s episodes
episode_seconds: 1.5
bootstrap: {reps: 200, seed: 0}
entries:
  - ladder: push
    levels: [J10]
    seeds: [0]
"""


def test_export_writes_benchbalance_vectors_for_a_push(tmp_path):
    """A push episode carries BenchBalance's description of the push (measured from the
    force the env applied) and the export writes ``pi_bodysway`` / ``pi_recoverytime`` as
    its labelled vectors (PIS.md 4)."""
    proto = tmp_path / "p.yaml"
    proto.write_text(PUSH)
    out = tmp_path / "res.json"
    evaluate("pd_hold", proto, out=out, progress=False)
    e = read_results(out)["episodes"][0]
    p = e["perturbation"]
    assert p["perturbation_magnitude"] == pytest.approx(100.0)  # 10 N s over 0.1 s
    assert p["perturbation_duration"] == pytest.approx(0.1)
    assert p["perturbation_orientation_yaw"] == pytest.approx(0.0) and p["perturbation_orientation_pitch"] == 0.0
    assert 0.9 < p["perturbation_location"] < 1.0  # the pelvis origin, ~0.95 m above the soles
    assert main(["export-eurobench", str(out), "--out", str(tmp_path / "eb")]) == 0
    (r,) = (tmp_path / "eb").glob("subject_pd-hold_cond_push-J10_run_0")
    for name, key in (("pi_bodysway", "body_sway_deg"), ("pi_recoverytime", "recovery_time_s")):
        d = yaml.safe_load((r / "pi" / f"{name}.yaml").read_text())
        assert d["type"] == "vector" and d["label"][0] == "perturbation_magnitude" and len(d["value"]) == 7
        assert d["label"][-1] == name[3:]
        assert d["value"][:2] == pytest.approx([100.0, 0.1])
        v = e["pis"][key]  # (None in the JSON: nan, e.g. not recovered within the run)
        assert np.isnan(d["value"][-1]) if v is None else d["value"][-1] == pytest.approx(v)


def test_episodes_record_the_controller_health_and_torque_saturation(tiny):
    """Every episode carries the controller-health PIs from the policy's diagnostics (no
    QP in pd_hold: qp_fallback_ticks nan; no bad observation: 0) and the fraction of
    steps at a torque limit (zero torque: never at the limit)."""
    pd = read_results(tiny / "results" / "pd_hold.json")
    zero = read_results(tiny / "results" / "zero.json")
    for e in pd["episodes"] + zero["episodes"]:
        assert e["pis"]["bad_obs_ticks"] == 0.0 and e["pis"]["qp_fallback_ticks"] is None
    assert all(e["pis"]["torque_saturation_frac"] == 0.0 for e in zero["episodes"])
    assert pd["aggregates"]["categories"]["stand"]["pis"]["bad_obs_ticks"]["mean"] == 0.0


def test_mcb_reports_its_qp_fallbacks():
    import gymnasium as gym

    from wbc_bench.controllers import make_policy
    from wbc_bench.scoring.evaluate import controller_pis

    env = gym.make("wbc_bench/Stand-v0")
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(20):
        obs, *_ = env.step(pol(obs))
    assert controller_pis(pol) == {"qp_fallback_ticks": 0.0, "qp_ls_fallback_ticks": 0.0,
                                   "null_space_fallback_ticks": 0.0, "estimator_faults": 0.0, "bad_obs_ticks": 0.0}
    pol.qp.n_fallbacks = 3  # what a failed solve does (wrench_qp: the last optimal solution is used)
    obs, *_ = env.step(pol(obs))
    assert controller_pis(pol)["qp_fallback_ticks"] == 3.0
