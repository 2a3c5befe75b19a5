"""Protocol files load, validate with errors naming file and field, and hash their content."""

import pytest

from wbc_bench.ladders import available_ladders
from wbc_bench.scoring.protocol import ProtocolError, available_protocols, load_protocol

LADDER = """env: wbc_bench/Stand-v0
description: synthetic ladder
parameter: mass_scale
unit: x
common: {episode_seconds: 1.0}
levels:
  - {name: a, value: 1.0, kwargs: {mass_scale: 1.0}}
  - {name: b, value: 1.2, kwargs: {mass_scale: 1.2}}
"""


def test_packaged_protocols_load_and_use_only_available_ladders():
    assert {"quick", "full"} <= set(available_protocols())
    ladders = set(available_ladders())
    for name in ("quick", "full"):
        p = load_protocol(name)
        assert p.name == name and p.episodes and p.hash.startswith("sha256:")
        assert set(p.categories) <= ladders
        assert len({t.key for t in p.episodes}) == len(p.episodes)
    # the CI protocol covers every available category, in short episodes
    quick = load_protocol("quick")
    assert all(t.env_kwargs["episode_seconds"] <= 5.0 for t in quick.episodes)


def test_temporary_ladder_by_path_levels_seeds_and_overrides(tmp_path):
    (tmp_path / "mass.yaml").write_text(LADDER)
    (tmp_path / "p.yaml").write_text("description: t\nentries:\n"
                                     "  - {ladder: mass.yaml, levels: [b], seeds: {start: 3, count: 2}, episode_seconds: 0.5}\n"
                                     "  - {ladder: stand, levels: [nominal], seeds: [0]}\n")
    p = load_protocol(tmp_path / "p.yaml")
    assert p.name == "p"
    assert [t.key for t in p.episodes] == ["mass/b/seed3", "mass/b/seed4", "stand/nominal/seed0"]
    assert p.episodes[0].env_kwargs == {"episode_seconds": 0.5, "mass_scale": 1.2}
    assert p.episodes[2].env_kwargs["episode_seconds"] == 10.0  # the ladder's own length
    assert p.categories["mass"].levels == (("b", 1.2),)
    h = p.hash
    # the hash follows the content (a ladder change), not the location
    (tmp_path / "mass.yaml").write_text(LADDER.replace("mass_scale: 1.2}", "mass_scale: 1.3}"))
    assert load_protocol(tmp_path / "p.yaml").hash != h
    (tmp_path / "mass.yaml").write_text(LADDER)
    sub = tmp_path / "moved"
    sub.mkdir()
    (sub / "mass.yaml").write_text(LADDER)
    (sub / "p.yaml").write_text((tmp_path / "p.yaml").read_text())
    assert load_protocol(sub / "p.yaml").hash == h


@pytest.mark.parametrize("text, field", [
    ("entries: [{ladder: stand, seeds: [0]}]\n", "description"),
    ("description: x\nentries: []\n", "entries"),
    ("description: x\nentires: []\nentries: [{ladder: stand, seeds: [0]}]\n", "entires"),
    ("description: x\nentries: [{ladder: nope, seeds: [0]}]\n", "entries[0].ladder"),
    ("description: x\nentries: [{ladder: stand, levels: [nominal, zzz], seeds: [0]}]\n", "entries[0].levels[1]"),
    ("description: x\nentries: [{ladder: stand, seeds: []}]\n", "entries[0].seeds"),
    ("description: x\nentries: [{ladder: stand, seeds: [0, -1]}]\n", "entries[0].seeds[1]"),
    ("description: x\nentries: [{ladder: stand, seeds: {start: 0}}]\n", "entries[0].seeds.count"),
    ("description: x\nentries: [{ladder: stand, seeds: [0], episode_seconds: -1}]\n", "entries[0].episode_seconds"),
    ("description: x\nentries: [{ladder: stand, seeds: [0], extra: 1}]\n", "entries[0].extra"),
    ("description: x\nentries: [{ladder: stand, seeds: [0]}, {ladder: stand, seeds: [1]}]\n", "entries[1].ladder"),
    ("description: x\nbootstrap: {reps: 5}\nentries: [{ladder: stand, seeds: [0]}]\n", "bootstrap.reps"),
])
def test_bad_protocol_names_file_and_field(tmp_path, text, field):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(ProtocolError) as e:
        load_protocol(p)
    assert str(p) in str(e.value) and repr(field) in str(e.value)


def test_broken_ladder_is_reported_through_the_protocol(tmp_path):
    (tmp_path / "broken.yaml").write_text(LADDER.replace("parameter: mass_scale\n", ""))
    (tmp_path / "p.yaml").write_text("description: x\nentries: [{ladder: broken.yaml, seeds: [0]}]\n")
    with pytest.raises(ProtocolError) as e:
        load_protocol(tmp_path / "p.yaml")
    msg = str(e.value)
    assert str(tmp_path / "p.yaml") in msg and "'entries[0].ladder'" in msg and "'parameter'" in msg


def test_unknown_protocol_name():
    with pytest.raises(FileNotFoundError, match="available"):
        load_protocol("nope")
