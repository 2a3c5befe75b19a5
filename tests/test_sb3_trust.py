"""The sb3 checkpoint trust rule (baselines/sb3_policy.py): only files tracked by git in
the repository (or, without git, the package's checkpoints directory) load without
trust, and a checkpoint whose metadata records no sha256 of its files needs trust.

No checkpoint is unpickled here: every refusal comes before that
(:func:`~wbc_bench.baselines.sb3_policy.verify_checkpoint`)."""

import json
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest

from wbc_bench.baselines import sb3_policy
from wbc_bench.baselines.sb3_policy import (TRUST_ENV_VAR, CheckpointError, UntrustedCheckpointError,
                                            checkpoints_dir, repository_root, verify_checkpoint)
from wbc_bench.cli import main

SHIPPED = sorted(p.name for p in checkpoints_dir().iterdir() if (p / "metadata.json").is_file())
GIT = shutil.which("git") is not None and (repository_root() / ".git").exists()


@pytest.fixture(autouse=True)
def fresh_rule(monkeypatch):
    monkeypatch.delenv(TRUST_ENV_VAR, raising=False)
    sb3_policy._trust_rule.cache_clear()
    yield
    sb3_policy._trust_rule.cache_clear()


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _drop_files(run: Path, which: str | None = None) -> None:
    meta = json.loads((run / "metadata.json").read_text())
    if which is None:
        del meta["files"]
    else:
        del meta["files"][which]
    (run / "metadata.json").write_text(json.dumps(meta))


def test_the_shipped_checkpoints_load_without_trust():
    assert len(SHIPPED) >= 5
    for name in SHIPPED:
        run, meta = verify_checkpoint(name)
        assert run == checkpoints_dir() / name and set(meta["files"]) >= {"model.zip", "vecnormalize.pkl"}


@pytest.mark.skipif(not GIT, reason="needs a git checkout and git")
def test_an_untracked_copy_inside_the_repository_needs_trust(capsys):
    """out/ (and .venv/) lie inside the repository but are not tracked: not trusted."""
    inside = repository_root() / "out" / f"test_sb3_trust_{uuid.uuid4().hex[:8]}"
    try:
        run = _copy(checkpoints_dir() / SHIPPED[0], inside / "copy")
        with pytest.raises(UntrustedCheckpointError, match="not among files tracked by git.*CLI: --trust"):
            verify_checkpoint(run)
        assert verify_checkpoint(run, trust=True)[0] == run
        # the CLI refuses it before any episode: bad input
        assert main(["evaluate", "--policy", f"sb3:{run}", "--protocol", "quick", "--out",
                     str(inside / "r.json"), "--quiet"]) == 2
        assert "--trust" in capsys.readouterr().err and not (inside / "r.json.ckpt").exists()
    finally:
        shutil.rmtree(inside, ignore_errors=True)


def _git_repo(tmp_path: Path, monkeypatch) -> Path:
    root = tmp_path / "repo"
    (root / "baselines").mkdir(parents=True)
    (root / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    subprocess.run(["git", "init", "-q", str(root)], check=True)
    monkeypatch.setattr(sb3_policy, "repository_root", lambda: root)
    return root


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_tracked_files_load_untracked_ones_and_missing_digests_need_trust(tmp_path, monkeypatch):
    root = _git_repo(tmp_path, monkeypatch)
    src = checkpoints_dir() / SHIPPED[0]
    tracked = _copy(src, root / "baselines" / "tracked")
    nodigest = _copy(src, root / "baselines" / "nodigest")
    _drop_files(nodigest)
    onedigest = _copy(src, root / "baselines" / "onedigest")
    _drop_files(onedigest, "vecnormalize.pkl")
    subprocess.run(["git", "-C", str(root), "add", "baselines"], check=True)
    untracked = _copy(src, root / "baselines" / "untracked")

    assert verify_checkpoint(tracked)[0] == tracked
    with pytest.raises(UntrustedCheckpointError, match="not among files tracked by git"):
        verify_checkpoint(untracked)
    with pytest.raises(UntrustedCheckpointError, match=r"nodigest/metadata\.json: has no field 'files'.*--trust"):
        verify_checkpoint(nodigest)
    with pytest.raises(UntrustedCheckpointError, match=r"records no sha256 of vecnormalize\.pkl"):
        verify_checkpoint(onedigest)
    assert verify_checkpoint(nodigest, trust=True)[0] == nodigest
    # a recorded digest is checked with or without trust
    (tracked / "vecnormalize.pkl").write_bytes(b"replaced")
    for trust in (False, True):
        with pytest.raises(CheckpointError, match="sha256 differs"):
            verify_checkpoint(tracked, trust=trust)


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_a_symlink_to_an_outside_file_is_judged_by_its_target(tmp_path, monkeypatch):
    root = _git_repo(tmp_path, monkeypatch)
    outside = _copy(checkpoints_dir() / SHIPPED[0], tmp_path / "outside")
    link = root / "baselines" / "link"
    link.mkdir()
    for f in ("model.zip", "vecnormalize.pkl", "metadata.json"):
        (link / f).symlink_to(outside / f)
    subprocess.run(["git", "-C", str(root), "add", "baselines"], check=True)  # tracked symlinks
    with pytest.raises(UntrustedCheckpointError):
        verify_checkpoint(link)


def test_without_git_only_the_packages_checkpoints_directory_is_trusted(tmp_path, monkeypatch):
    """An installed package (no git checkout): the package's own checkpoints only."""
    ck = tmp_path / "pkg" / "checkpoints"
    shipped = _copy(checkpoints_dir() / SHIPPED[0], ck / "shipped")
    monkeypatch.setattr(sb3_policy, "repository_root", lambda: tmp_path / "pkg")
    monkeypatch.setattr(sb3_policy, "checkpoints_dir", lambda: ck)
    assert verify_checkpoint(shipped)[0] == shipped
    elsewhere = _copy(shipped, tmp_path / "pkg" / "elsewhere")
    with pytest.raises(UntrustedCheckpointError, match="shipped checkpoints under"):
        verify_checkpoint(elsewhere)
    _drop_files(shipped)
    with pytest.raises(UntrustedCheckpointError, match="has no field 'files'"):
        verify_checkpoint(shipped)


def test_git_is_asked_once_per_process(monkeypatch):
    calls = []
    real = sb3_policy._git_tracked
    monkeypatch.setattr(sb3_policy, "_git_tracked", lambda root: calls.append(root) or real(root))
    for _ in range(3):
        for name in SHIPPED:
            verify_checkpoint(name)
    assert len(calls) == 1
