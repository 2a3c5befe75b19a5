"""Ladder files load, validate, and give errors naming file and field."""

import pytest

from wbc_bench.ladders import LadderError, available_ladders, load_ladder


def test_all_packaged_ladders_load():
    names = available_ladders()
    assert "stand" in names
    for n in names:
        lad = load_ladder(n)
        assert len(lad.levels) >= 1
        if lad.default_level:
            lad.level(lad.default_level)


def test_stand_ladder_kwargs_merge_common():
    lad = load_ladder("stand")
    kw = lad.env_kwargs("noisy")
    assert kw == {"episode_seconds": 10.0, "sensor_noise": 3.0}


@pytest.mark.parametrize("text, field", [
    ("env: wbc_bench/Nope-v0\ndescription: x\nparameter: p\nunit: u\nlevels: [{name: a, value: 1}]\n", "env"),
    ("env: wbc_bench/Stand-v0\ndescription: x\nparameter: p\nunit: u\nlevels: []\n", "levels"),
    ("env: wbc_bench/Stand-v0\ndescription: x\nparameter: p\nunit: u\nlevels: [{name: a}]\n", "levels[0].value"),
    ("env: wbc_bench/Stand-v0\ndescription: x\nparameter: p\nunit: u\nlevls: 3\nlevels: [{name: a, value: 1}]\n", "levls"),
])
def test_bad_ladder_names_file_and_field(tmp_path, text, field):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(LadderError) as e:
        load_ladder(p)
    assert str(p) in str(e.value) and repr(field) in str(e.value)
