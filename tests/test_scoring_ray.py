"""The Ray backend (a real local Ray runtime, 2 CPUs) gives the local backend's numbers."""

import pytest

from wbc_bench.scoring.evaluate import evaluate

ray = pytest.importorskip("ray")

pytestmark = pytest.mark.slow  # starting a Ray runtime takes ~10-15 s on 2 cores

PROTO = """name: tiny_ray
description: Stand-v0 for 0.4 s, zero and pd_hold
episode_seconds: 0.4
bootstrap: {reps: 200, seed: 0}
entries:
  - ladder: stand
    levels: [nominal, noisy]
    seeds: [0, 1]
"""


@pytest.fixture(scope="module")
def ray_runtime():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.mark.parametrize("policy", ["pd_hold", "zero"])
def test_ray_backend_equals_local_backend(ray_runtime, tmp_path, policy):
    (tmp_path / "p.yaml").write_text(PROTO)
    local = evaluate(policy, tmp_path / "p.yaml", out=tmp_path / "local.json", progress=False)
    remote = evaluate(policy, tmp_path / "p.yaml", backend="ray", workers=2, out=tmp_path / "ray.json", progress=False)
    assert remote["provenance"]["backend"] == "ray" and "ray" in remote["provenance"]["versions"]
    assert [e["key"] for e in remote["episodes"]] == [e["key"] for e in local["episodes"]]
    for a, b in zip(local["episodes"], remote["episodes"]):
        assert a["pis"] == b["pis"], a["key"]
    assert remote["aggregates"] == local["aggregates"]
