"""EUROBENCH export: BEAT platform data that BEAT's formulas read back into the suite's
PIs, the files' layout and markings, and rate-independent posturography PIs."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.signal
import scipy.stats
import yaml

from wbc_bench.robots.toro_like import toro_like_spec
from wbc_bench.scoring import pis
from wbc_bench.scoring.eurobench import BEAT_PLATFORM_COLUMNS, beat_protocol, export_eurobench
from wbc_bench.scoring.evaluate import evaluate
from wbc_bench.scoring.results import read_results

PROTOCOL = """name: ebx
description: EUROBENCH export round trip - noisy stance, a platform step and tilt, a push that fells MCB
episode_seconds: 2.0
bootstrap: {reps: 100, seed: 0}
entries:
  - ladder: stand
    levels: [noisy, noisy_heavy]
    seeds: [0]
  - ladder: platform_translation
    levels: [D20]
    seeds: [0]
  - ladder: platform_tilt
    levels: [A8]
    seeds: [0]
  - ladder: push
    levels: [J45]
    seeds: [0]
    episode_seconds: 3.0
"""


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("eb")
    (d / "p.yaml").write_text(PROTOCOL)
    evaluate("mcb", d / "p.yaml", out=d / "res.json", save_trajectories=d / "traj", progress=False)
    export_eurobench(d / "res.json", d / "eb")
    res = read_results(d / "res.json")
    runs = {e["key"]: d / "eb" / f"subject_mcb_cond_{e['category'].replace('_', '-')}-{e['level'].replace('_', '-')}"
                                   f"_run_{e['seed']}" for e in res["episodes"]}
    return d, res, runs


def _read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f, delimiter=";"))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


def _info(run):
    return yaml.safe_load((run / f"{run.name}_info.yaml").read_text())


# ----------------------------------------------------------- BEAT's formulas (independent)
def _beat_fillgaps(p):
    """BEAT's ``fillgaps``: rows with a nan are interpolated by a cubic spline over the
    row index (``interp1(..., 'spline')``; no extrapolation)."""
    bad = np.isnan(p).any(axis=1)
    if not bad.any():
        return p
    from scipy.interpolate import CubicSpline

    x = np.flatnonzero(~bad)
    out = p.copy()
    out[bad] = CubicSpline(x, p[x])(np.flatnonzero(bad))
    return out


def _beat_posturography(header, data, rows=None):
    """PL, PL_AP, PL_ML, EA of BEAT's posturography routines, written from their published
    definitions: CoP columns found by name (case-insensitive) from ``CoP_x`` to
    ``CoP_y``, mm -> m, gaps filled; PL = sum sqrt(dx^2 + dy^2), PL_AP = sum |dx|, PL_ML =
    sum |dy|; EA = pi a b with a, b = sqrt(chi2_0.95(2) * sigma_i^2) of the 2x2 sample
    covariance (n - 1). ``rows``: the rows of one perturbation direction."""
    low = [h.lower() for h in header]
    cx, cy = low.index("cop_x"), low.index("cop_y")
    cop = _beat_fillgaps(data[:, cx:cy + 1]) * 0.001
    if rows is not None:
        cop = cop[rows]
    d = np.diff(cop, axis=0)
    pl = float(np.sum(np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)))
    plap, plml = float(np.sum(np.abs(d[:, 0]))), float(np.sum(np.abs(d[:, 1])))
    z = scipy.stats.chi2.ppf(0.95, 2)
    x = cop - cop.mean(axis=0)
    C = x.T @ x / (len(x) - 1)
    s = np.linalg.svd(C, compute_uv=False)
    ea = float(math.pi * math.sqrt(z * s[0]) * math.sqrt(z * s[1]))
    return pl, plap, plml, ea


def test_beat_formulas_on_the_exported_platform_data_recover_the_suites_pis(exported):
    _, res, runs = exported
    for e in res["episodes"]:
        run = runs[e["key"]]
        header, data = _read_csv(run / f"{run.name}_platformData.csv")
        assert tuple(header) == BEAT_PLATFORM_COLUMNS
        assert header.index("protocol_number") == 1  # BEAT's unperturbed routine reads it in column 2
        assert header.index("CoP_y") == header.index("CoP_x") + 1  # BEAT reads cop(:, cx:cy)
        assert np.isfinite(data).all(), e["key"]  # no gap inside, none at the end
        info = _info(run)["platform_data"]
        assert info["units"]["CoP_x"] == "mm" and info["rate_hz"] == 50.0 and info["cop_filter"]["cutoff_hz"] == 10.0
        assert round(1.0 / np.mean(np.diff(data[:, 0]))) == 50  # BEAT's fs = round(1 / mean dt)
        proto, direction = beat_protocol(e["category"], e["env_kwargs"])
        assert (data[:, 1] == proto).all() and (data[:, -1] == direction).all()
        p = e["pis"]
        pl, plap, plml, ea = _beat_posturography(header, data)
        vel = pl / (data[-1, 0] - data[0, 0])
        for got, key in ((pl, "cop_path_length_m"), (plap, "cop_path_length_ap_m"), (plml, "cop_path_length_ml_m"),
                         (ea, "cop_ellipse_area_m2"), (vel, "cop_mean_velocity_m_s")):
            assert got == pytest.approx(p[key], rel=1e-6, abs=1e-12), (e["key"], key)
        if proto in (5, 7):  # per direction: the rows of the run's direction
            plp, _, _, eap = _beat_posturography(header, data, rows=data[:, -1] == direction)
            assert plp == pytest.approx(p["cop_path_length_m"], rel=1e-6)
            for name, v in (("pi_plp", plp), ("pi_eap", eap)):
                doc = yaml.safe_load((run / "pi" / f"{name}.yaml").read_text())
                assert doc["type"] == "vector" and doc["value"][direction - 1] == pytest.approx(v, rel=1e-6)
                assert sum(np.isfinite(doc["value"])) == 1
        # the PI files under BEAT's names carry the same values and BEAT's units
        for name, key, unit in (("pi_pl", "cop_path_length_m", "m"), ("pi_plap", "cop_path_length_ap_m", "m"),
                                ("pi_plml", "cop_path_length_ml_m", "m"), ("pi_ea", "cop_ellipse_area_m2", "m^2")):
            doc = yaml.safe_load((run / "pi" / f"{name}.yaml").read_text())
            assert doc == {"type": "scalar", "measure_unit": unit, "value": pytest.approx(p[key], rel=1e-12)}


def test_the_platform_data_is_in_the_platform_frame_with_its_pose(exported):
    """On PlatformTranslation D20 the CoP of the platform file is the one a plate on the
    platform measures (the suite's frame), and the file carries the platform's 20 cm
    forward displacement; the world-frame CoP would move with the platform."""
    d, res, runs = exported
    (e,) = [e for e in res["episodes"] if e["category"] == "platform_translation"]
    run = runs[e["key"]]
    header, data = _read_csv(run / f"{run.name}_platformData.csv")
    col = {h: i for i, h in enumerate(header)}
    assert math.hypot(data[-1, col["platform_x"]], data[-1, col["platform_y"]]) == pytest.approx(200.0, abs=1.0)
    assert data[-1, col["platform_x"]] > 190.0  # along AP (forward)
    assert _info(run)["platform_data"]["cop_frame"] == "platform"
    _, world = _read_csv(run / f"{run.name}_grf.csv")  # ISB: p_x forward, in the world
    assert world[-1, 4] - world[0, 4] > 0.15  # the world CoP moved with the platform
    assert abs(data[-1, col["CoP_x"]] - data[0, col["CoP_x"]]) < 60.0  # on the plate it did not (mm)
    _, pose = _read_csv(run / f"{run.name}_platformPose.csv")
    assert pose[-1, 1] - pose[0, 1] == pytest.approx(0.2, abs=1e-3)
    (t,) = [e for e in res["episodes"] if e["category"] == "platform_tilt"]
    header, data = _read_csv(runs[t["key"]] / f"{runs[t['key']].name}_platformData.csv")
    alfa, beta = data[:, header.index("alfa")], data[:, header.index("beta")]
    theta = np.degrees(np.arccos(np.cos(alfa) * np.cos(beta)))  # BEAT's platform tilt
    assert theta.max() == pytest.approx(8.0, abs=0.3)  # the pitch amplitude
    assert np.abs(beta).max() < 0.15 * np.abs(alfa).max()  # a pitch (in the stance axes, a few deg off world x)


def test_layout_units_and_the_settle_and_fall_markings(exported):
    d, res, runs = exported
    spec = toro_like_spec()
    for e in res["episodes"]:
        run = runs[e["key"]]
        info = _info(run)
        assert info["robot"]["name"] == spec.name and info["controller"] == "mcb"
        assert info["protocol"] == {"name": "ebx", "hash": res["protocol"]["hash"]}
        assert (info["seed"], info["level"], info["category"]) == (e["seed"], e["level"], e["category"])
        assert info["trajectory"] is True and info["settle_s"] == 0.2
        assert info["valid"]["first_row"] == info["settle"]["rows_before"] == 200
        n_rows = info["rows"]["last_row"] + 1
        for typ in ("jointAngles", "jointStates", "jointTorques", "wrench", "com"):
            header, data = _read_csv(run / f"{run.name}_{typ}.csv")
            assert header[0] == "time [s]" and all(h.endswith("]") and " [" in h for h in header)
            assert data.shape == (n_rows, len(header)) and np.isfinite(data).all()
        header, grf = _read_csv(run / f"{run.name}_grf.csv")
        assert header[4] == "p_x [m]" and np.isfinite(grf[[0, -1]]).all()  # no rows without a CoP at its ends
        assert grf[-1, 0] == pytest.approx(info["grf"]["last_time_s"], abs=1e-9)
        _, plat = _read_csv(run / f"{run.name}_platformData.csv")
        assert plat[0, 0] == pytest.approx(0.2, abs=1e-9)  # starts after the settle window
        for f in (run / "pi").glob("*.yaml"):
            doc = yaml.safe_load(f.read_text())
            assert doc["type"] in ("scalar", "vector") and "value" in doc and "measure_unit" in doc, f.name
        assert not (run / "pi" / "pl.yaml").exists() and (run / "pi" / "Fall_check.yaml").is_file()
    (push,) = [e for e in res["episodes"] if e["category"] == "push"]
    assert push["pis"]["fall_check"] == 1.0  # 45 N s fells MCB
    run = runs[push["key"]]
    info = _info(run)
    assert info["fall"]["time_s"] == pytest.approx(push["pis"]["time_to_fall_s"])
    assert info["valid"]["last_row"] == info["fall"]["row"] - 1 == info["rows"]["last_row"] - 1
    header, pd_ = _read_csv(run / f"{run.name}_pushData.csv")
    assert header[1] == "contact_force [N]" and header[-1] == "fallen [bool]"
    assert pd_[:, 1].max() == pytest.approx(450.0) and pd_[-1, -1] == 1.0 and pd_[:-1, -1].max() == 0.0
    tb = yaml.safe_load((run / f"{run.name}_testbed.yaml").read_text())
    assert tb["protocol"]["id"] == 1 and tb["protocol"]["parameters"]["impulse_Ns"] == pytest.approx(45.0)
    bb = yaml.safe_load((run / "pi" / "pi_bodysway.yaml").read_text())
    assert bb["measure_unit"][0] == "N" and bb["value"][-1] == pytest.approx(push["pis"]["body_sway_deg"])


def test_results_without_trajectories_give_the_info_and_pi_files(exported, tmp_path, capsys):
    d, res, _ = exported
    empty = tmp_path / "none"
    empty.mkdir()
    runs = export_eurobench(d / "res.json", tmp_path / "eb", trajectories=empty)
    assert "wrote their info and PI files only" in capsys.readouterr().err
    for run in runs:
        assert not list(run.glob("*.csv"))
        info = _info(run)
        assert info["trajectory"] is False and "platform_data" not in info
        assert (run / "pi" / "pi_pl.yaml").is_file()


# ----------------------------------------------------------- rate independence
def _noisy_stands(exported):
    d, res, _ = exported
    for e in res["episodes"]:
        if e["category"] == "stand":
            assert e["env_kwargs"]["sensor_noise"] > 0
            with np.load(d / "traj" / e["trajectory"]) as z:
                yield e, {k: z[k] for k in z.files}


def _cop_pis(tr, rate_hz, cutoff_hz=pis.COP_FILTER_HZ):
    names = [str(x) for x in tr["contact_frame_names"]]
    feet = [names.index(n) for n in toro_like_spec().default_support[:2]]
    pc = pis.posturography_cop(tr, feet, settle_s=0.2, cop_rate_hz=rate_hz, cop_filter_hz=cutoff_hz)
    return np.array([pis.cop_path_length(pc["cop"], pc["e_ap"], pc["e_ml"])[0],
                     pis.cop_mean_velocity(pc["time"], pc["cop"]), pis.confidence_ellipse_area(pc["cop"])])


def test_posturography_pis_are_rate_independent_on_noisy_stance(exported):
    """The CoP low-passed at the control rate (10 Hz): PL, mean velocity and ellipse area
    from the 1 kHz samples and from their 100 Hz decimation agree within 5 %; without the
    filter the path length measures the noise and depends on the rate."""
    for e, tr in _noisy_stands(exported):
        full, dec = _cop_pis(tr, 1000.0), _cop_pis(tr, 100.0)
        np.testing.assert_allclose(dec, full, rtol=0.05, err_msg=e["key"])
        grid = _cop_pis(tr, pis.COP_RATE_HZ)  # the suite's PIs: the 50 Hz grid
        np.testing.assert_allclose(grid, [e["pis"][k] for k in ("cop_path_length_m", "cop_mean_velocity_m_s",
                                                                 "cop_ellipse_area_m2")], rtol=1e-12)
        np.testing.assert_allclose(grid, full, rtol=0.10, err_msg=e["key"])
        raw_full, raw_dec = _cop_pis(tr, 1000.0, 0.0), _cop_pis(tr, 100.0, 0.0)
        assert raw_full[0] > 3 * raw_dec[0]  # unfiltered: the noise's path grows with the rate


# ----------------------------------------------------------- filter pieces
@pytest.mark.parametrize("n", [2, 3, 5, 10, 40])
def test_filtfilt2_with_a_short_padlen_matches_scipy(n):
    b, a = pis.butter2_lowpass(10.0, 1000.0)
    bs, as_ = scipy.signal.butter(2, 10.0, fs=1000.0)
    x = np.random.default_rng(n).normal(size=n).cumsum()
    pad = min(9, n - 1)
    np.testing.assert_allclose(pis.filtfilt2(b, a, x, padlen=pad), scipy.signal.filtfilt(bs, as_, x, padlen=pad),
                               rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError):
        pis.filtfilt2(b, a, x, padlen=n)


def test_lowpass_segments_filters_each_supported_stretch_on_its_own():
    t = np.arange(300) * 0.001
    x = np.random.default_rng(1).normal(size=(300, 2)).cumsum(axis=0)
    x[100:103] = np.nan  # no support for 3 ms
    x[200] = np.nan
    y = pis.lowpass_segments(t, x, 10.0)
    bs, as_ = scipy.signal.butter(2, 10.0, fs=1000.0)
    assert np.isnan(y[[100, 101, 102, 200]]).all()
    for i0, i1 in ((0, 100), (103, 200), (201, 300)):
        np.testing.assert_allclose(y[i0:i1], scipy.signal.filtfilt(bs, as_, x[i0:i1], axis=0, padlen=9), atol=1e-9)
    np.testing.assert_array_equal(pis.lowpass_segments(t[::50], x[::50], 10.0), x[::50])  # 20 Hz: fs <= 2 fc
    np.testing.assert_array_equal(pis.lowpass_segments(t, x, 0.0), x)


def test_cop_mean_velocity_skips_the_time_without_support():
    t = np.arange(5) * 0.1
    p = np.array([[0.0, 0.0], [0.01, 0.0], [np.nan, np.nan], [0.5, 0.5], [0.5, 0.51]])
    assert pis.cop_mean_velocity(t, p) == pytest.approx(0.02 / 0.2)
    assert math.isnan(pis.cop_mean_velocity(t[:1], p[:1]))


def test_a_zoo_robots_results_export_that_robot(tmp_path):
    """A results file of another robot (env override robot=g1) exports that robot's name,
    mass and height in the subject file and every run's info."""
    pytest.importorskip("cmeel")
    from wbc_bench.robots import get_robot
    from wbc_bench.scoring.eurobench import export_eurobench

    src = Path(__file__).resolve().parents[1] / "leaderboard" / "results" / "mcb_quick_g1.json"
    if not src.is_file():
        pytest.skip("no committed G1 results")
    g1 = get_robot("g1")
    runs = export_eurobench(src, tmp_path / "eb")
    assert runs
    subject = next((tmp_path / "eb").glob("subject_*_info.yaml")).read_text()
    assert "robot: 'g1'" in subject and f"mass: {g1.mass}" in subject
    for run in runs[:3]:
        info = _info(run)
        assert info["robot"] == {"name": "g1", "mass_kg": pytest.approx(g1.mass), "height_m": pytest.approx(g1.height)}
