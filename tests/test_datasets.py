"""Tests of sktactile.datasets: API, cache, determinism, skin model, physical sanity, slip.

Tests marked slow run the MuJoCo scene (``pytest -m slow``); the default run tests the cache
and the Bunch on a stand-in generator without MuJoCo (``test_fetch_cache_logic_without_mujoco``).
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from sktactile.datasets import (  # noqa: E402
    OpenPalmSlipSimulation,
    clear_data_home,
    fetch_bottle_rotation,
    get_data_home,
    make_bottle_rotation,
)
from sktactile.datasets._bottle_rotation import GENERATOR_VERSION  # noqa: E402
from sktactile.datasets._contents import get_content  # noqa: E402
from sktactile.datasets._simulation import simulate_rotation_trial  # noqa: E402
from sktactile.datasets._skin import _line_profile, quantise  # noqa: E402
from sktactile.preprocessing import TekscanLayout, TekscanSectioner  # noqa: E402

LAYOUT = TekscanLayout.allegro()


def _channels(tactile):
    return (
        TekscanSectioner()
        .fit_transform(tactile.reshape(-1, tactile.shape[-1]))
        .reshape(tactile.shape[:-1] + (39,))
    )


# ------------------------------------------------------------------ light import
def test_import_is_light():
    code = (
        "import sys, sktactile.datasets; "
        "bad = [m for m in ('mujoco', 'librosa', 'optuna', 'matplotlib', 'numba', 'torch') "
        "if m in sys.modules]; print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# ------------------------------------------------------------------ data home
def test_get_data_home_env_and_explicit(tmp_path, monkeypatch):
    monkeypatch.setenv("SKTACTILE_DATA", str(tmp_path / "env_home"))
    assert get_data_home() == str(tmp_path / "env_home")
    assert (tmp_path / "env_home").is_dir()
    assert get_data_home(tmp_path / "explicit") == str(tmp_path / "explicit")


def test_clear_data_home(tmp_path):
    (tmp_path / "a.npz").write_bytes(b"x")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b").write_bytes(b"y")
    clear_data_home(tmp_path)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"material": "honey"}, "'material' parameter.*among.*gummies"),
        ({"material": "water", "n_trials": -1}, "'n_trials' parameter"),
        ({"material": "water", "n_trials": 0}, "'n_trials' parameter"),
        ({"material": "water", "n_rotations": 0}, "'n_rotations' parameter"),
        ({"material": "water", "period": 0.0}, "'period' parameter"),
        ({"material": "water", "period": -3.0}, "'period' parameter"),
        ({"material": "water", "amplitude_deg": 120.0}, "'amplitude_deg' parameter"),
    ],
)
def test_make_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_bottle_rotation(**kwargs)


def test_fetch_bad_input(tmp_path):
    with pytest.raises(ValueError, match="'material' parameter"):
        fetch_bottle_rotation("honey", data_home=tmp_path)
    with pytest.raises(ValueError, match="'random_state' parameter"):
        fetch_bottle_rotation("water", data_home=tmp_path, random_state=None)


# ------------------------------------------------------------------ shapes, determinism
@pytest.fixture(scope="module")
def short_water():
    return make_bottle_rotation(
        "water", n_trials=2, n_rotations=1, period=1.0, random_state=3, n_jobs=1
    )


@pytest.mark.slow
def test_bunch_contents(short_water):
    d = short_water
    assert d.tactile.shape == (2, 100, 1050) and d.tactile.dtype == np.uint8
    assert d.tactile_rate == 100 and d.audio_rate == 16000
    assert d.audio.shape == (2, 16000) and d.audio.dtype == np.float32
    assert d.wrist_angle.shape == (2, 100)
    np.testing.assert_allclose(d.time_s[[0, -1]], [0.01, 1.0])
    assert d.layout == LAYOUT
    assert d.material == "water"
    assert d.params["n_trials"] == 2 and len(d.params["trials"]) == 2
    assert "equivalent mechanical models" in d.DESCR
    assert np.isfinite(d.audio).all()


@pytest.mark.slow
def test_wrist_follows_program(short_water):
    # 1 s period, 60 deg: the measured angle tracks 60 sin(2 pi t) within 2 degrees
    t = short_water.time_s
    target = 60 * np.sin(2 * np.pi * t)
    assert np.abs(short_water.wrist_angle - target).max() < 2.0


@pytest.mark.slow
def test_deterministic_and_parallel_identical(short_water):
    again = make_bottle_rotation(
        "water", n_trials=2, n_rotations=1, period=1.0, random_state=3, n_jobs=2
    )
    for k in ("tactile", "audio", "wrist_angle"):
        assert np.array_equal(short_water[k], again[k]), k
    assert short_water.params == again.params
    # the two trials differ (re-grasp), and another seed gives other data
    assert not np.array_equal(short_water.tactile[0], short_water.tactile[1])
    other = make_bottle_rotation("water", n_trials=1, n_rotations=1, period=1.0, random_state=4)
    assert not np.array_equal(other.tactile[0], short_water.tactile[0])


# ------------------------------------------------------------------ cache
def _fetch(home, **kw):
    kw = {"n_trials": 1, "n_rotations": 1, "period": 0.3, **kw}
    return fetch_bottle_rotation("rice", data_home=home, **kw)


def test_fetch_cache_logic_without_mujoco(tmp_path, stand_in_simulator):
    # the default run's cover of the cache: the same checks on stand-in trials
    _check_cache_roundtrip(tmp_path)
    _check_corrupt_cache(tmp_path / "corrupt")


@pytest.mark.slow
def test_fetch_cache_roundtrip(tmp_path):
    _check_cache_roundtrip(tmp_path)


def _check_cache_roundtrip(tmp_path):
    with pytest.raises(OSError, match="generate_if_missing=False"):
        _fetch(tmp_path, generate_if_missing=False)
    first = _fetch(tmp_path)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert len(files) == 2 and files[0].endswith(".json") and files[1].endswith(".npz")
    name = Path(first.filename).name
    version = f"v{GENERATOR_VERSION}"
    for token in ("rice", "t1", "r1", "p0.3", "a60", "g1.5", "s0", version, "mujoco"):
        assert token in name
    with np.load(first.filename, allow_pickle=False) as z:  # no object arrays inside
        assert sorted(z.files) == ["audio", "tactile", "wrist_angle"]
    meta = json.loads(Path(first.filename).with_suffix(".json").read_text())
    assert meta["material"] == "rice" and len(meta["sha256"]) == 64
    second = _fetch(tmp_path, generate_if_missing=False)
    for k in ("tactile", "audio", "wrist_angle"):
        assert np.array_equal(first[k], second[k])
    assert second.params == first.params
    # another parameter, another file
    _fetch(tmp_path, period=0.4)
    assert len(list(tmp_path.iterdir())) == 4


@pytest.mark.slow
def test_fetch_corrupt_cache(tmp_path):
    _check_corrupt_cache(tmp_path)


def _check_corrupt_cache(tmp_path):
    tmp_path.mkdir(exist_ok=True)
    first = _fetch(tmp_path)
    path = Path(first.filename)
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(OSError, match="corrupt: checksum mismatch"):
        _fetch(tmp_path, generate_if_missing=False)
    with pytest.warns(UserWarning, match="corrupt.*regenerating"):
        again = _fetch(tmp_path)
    assert np.array_equal(again.tactile, first.tactile)
    # a truncated npz with a consistent-looking json is reported, not unpickled
    path.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(OSError, match="corrupt"):
        _fetch(tmp_path, generate_if_missing=False)


@pytest.mark.slow
def test_fetch_quick_preset(tmp_path, monkeypatch):
    monkeypatch.setenv("SKTACTILE_DATA", str(tmp_path))
    d = fetch_bottle_rotation("gummies", quick=True, period=0.5)
    assert d.tactile.shape == (2, 100, 1050)  # 2 trials x 2 rotations x 0.5 s
    assert Path(d.filename).parent == tmp_path


# ------------------------------------------------------------------ skin model
@pytest.mark.parametrize("f1, f2", [(1.0, 1.0), (1.0, 2.0), (2.0, 1.0), (1.0, 0.2), (0.0, 3.0)])
def test_line_profile_keeps_resultant_and_moment(f1, f2):
    p1, p2 = np.array([0.0, 10.0]), np.array([40.0, 10.0])
    pts, w = _line_profile(p1, p2, f1, f2, 2.3)
    assert (w >= 0).all()
    np.testing.assert_allclose(w.sum(), f1 + f2)
    cop = (w[:, None] * pts).sum(0) / w.sum()
    # the two-point centre of pressure, within half a sample spacing
    np.testing.assert_allclose(cop, [40.0 * f2 / (f1 + f2), 10.0], atol=1.2)


def test_quantise_calibration():
    counts = quantise(np.array([-1.0, 0.0, 0.0034, 0.0036, 0.007, 0.7, 1.785, 5.0]))
    assert counts.dtype == np.uint8
    assert counts.tolist() == [0, 0, 0, 1, 1, 100, 255, 255]


# ------------------------------------------------------------------ physical sanity
@pytest.fixture(scope="module")
def references():
    out = {}
    for m in ("empty", "rigid", "water"):
        d = make_bottle_rotation(m, n_trials=1, n_rotations=1, period=3.0, random_state=0)
        out[m] = _channels(d.tactile)[0, 50:]  # skip the first half second
    return out


@pytest.mark.slow
def test_forces_plausible_and_cop_inside(references):
    for m, ch in references.items():
        palm_force = ch[:, 2]
        assert 3.0 < palm_force.mean() < 40.0, m
        assert palm_force.max() < 60.0, m
        for k, name in enumerate(LAYOUT.section_names):
            outline = LAYOUT.outlines_mm[k]
            x, y = ch[:, 3 * k], ch[:, 3 * k + 1]
            assert (x >= 0).all() and (x <= outline[:, 0].max()).all(), (m, name)
            assert (y >= 0).all() and (y <= outline[:, 1].max()).all(), (m, name)


@pytest.mark.slow
def test_heavier_content_more_force(references):
    total = {m: ch[:, 2::3].sum(1).mean() for m, ch in references.items()}
    # 0.7 kg more weight: palm + fingers carry more
    assert total["rigid"] > total["empty"] + 3.0
    assert references["rigid"][:, 2].mean() > references["empty"][:, 2].mean() + 3.0


@pytest.fixture(scope="module")
def same_grasp():
    # water and a rigid fill of the same mass (700 g) in the same re-grasp (same trial seed:
    # same placement, torque, friction): what differs is the water's own motion
    out = {}
    for m in ("rigid", "water"):
        o = simulate_rotation_trial(m, 5, n_rotations=1, period=3.0, amplitude_deg=60.0)
        out[m] = {"ch": _channels(o["tactile"][None])[0, 50:], "x": o["content_x_mm"][50:],
                  "angle": o["wrist_angle"][50:]}
    return out


@pytest.mark.slow
def test_content_motion_moves_palm_cop(same_grasp):
    rigid, water = same_grasp["rigid"], same_grasp["water"]
    assert np.ptp(rigid["x"]) == 0.0
    assert np.ptp(water["x"]) > 60.0  # the water runs along the bottle (+-45 mm travel)
    diff = water["ch"][:, 0] - rigid["ch"][:, 0]  # palm CoP x beyond the rigid fill (mm)
    # statics: the moving mass displaced by x along the palm adds a moment
    # m g cos(angle) x, which moves the palm CoP by that moment over the palm force if the
    # palm carries all of it (the fingers carry the rest)
    m = get_content("water").moving_mass_kg
    full_palm = m * 9.81 * np.cos(np.deg2rad(water["angle"])) * water["x"] / rigid["ch"][:, 2]
    assert np.corrcoef(diff, full_palm)[0, 1] > 0.9
    slope = np.polyfit(full_palm, diff, 1)[0]
    assert 0.5 < slope <= 1.0, slope
    # and the sensor resolves it clearly: more than three taxel pitches peak to peak
    assert np.ptp(diff) > 3 * LAYOUT.pitch_mm, np.ptp(diff)


@pytest.mark.slow
def test_content_moment_budget_closes():
    # where the water's moment m g cos(angle) x goes (beyond a rigid fill of the same mass,
    # same re-grasp), from the simulator's own contact forces: the palm's pressure carries
    # most of it (its CoP moves), the fingers carry the rest by friction along their
    # contacts (shear, which a pressure skin cannot see); the fingers' normal forces carry
    # none, as constant-torque fingers press with a set force; and the parts add up
    runs = {m: simulate_rotation_trial(m, 5, n_rotations=1, period=3.0, amplitude_deg=60.0,
                                       contact_moments=True) for m in ("rigid", "water")}
    water = runs["water"]
    moment = (get_content("water").moving_mass_kg * 9.81
              * np.cos(np.deg2rad(water["wrist_angle"])) * water["content_x_mm"] / 1000)[50:]
    extra = (water["contact_moments"] - runs["rigid"]["contact_moments"])[50:]
    palm_n, finger_n, palm_s, finger_s = (np.polyfit(moment, extra[:, j], 1)[0]
                                          for j in range(4))
    assert 0.6 < palm_n < 0.95, palm_n
    assert 0.1 < finger_s < 0.4, finger_s
    assert abs(finger_n) < 0.1 and abs(palm_s) < 0.1, (finger_n, palm_s)
    assert 0.9 < palm_n + finger_n + palm_s + finger_s < 1.15
    assert np.corrcoef(moment, extra.sum(1))[0, 1] > 0.95


@pytest.mark.slow
def test_empty_cop_follows_rotation(references):
    # empty bottle: the CoP follows only the rotation, a first harmonic of the wrist phase
    # explains it; the content's own motion (water) adds what the rotation does not explain
    t = (np.arange(300) + 1)[50:] / 100.0
    basis = np.c_[np.ones_like(t), np.sin(2 * np.pi * t / 3), np.cos(2 * np.pi * t / 3)]

    def r2(x):
        resid = x - basis @ np.linalg.lstsq(basis, x, rcond=None)[0]
        return 1 - resid.var() / x.var()

    r2s = {m: r2(ch[:, 0]) for m, ch in references.items()}
    assert r2s["empty"] > 0.9, r2s
    assert r2s["water"] < r2s["empty"] - 0.05, r2s


@pytest.mark.slow
def test_cop_smooth(references):
    # the rigid and empty fills move only with the wrist (a ~35 mm swing in 3 s: ~0.4 mm
    # per 10 ms frame at the CoP's fastest): no frame-to-frame jumps or chatter from
    # contacts switching on the palm's skin strips (before the foam-like skin contact:
    # +-2 mm in a ~3-frame pattern, jumps of 6 mm); the second difference (change of the
    # CoP's velocity from frame to frame, quantisation noise included) stays below 1 mm
    for m in ("rigid", "empty"):
        x = references[m][:, 0]
        assert np.abs(np.diff(x)).max() < 1.5, m
        assert np.abs(np.diff(x, 2)).max() < 1.0, m
        assert np.abs(np.diff(references[m][:, 2])).max() < 0.3, m  # palm force (N)


# ------------------------------------------------------------------ slip scene
def _run_slip(close_at=None, **kw):
    sim = OpenPalmSlipSimulation("water", random_state=0, **kw)
    sim.reset()
    slipped_at = None
    while not sim.done:
        sim.step()
        if close_at is not None and sim.time_s >= close_at and not sim.closing:
            sim.close()
        if sim.slipped and slipped_at is None:
            slipped_at = sim.time_s
    return sim, slipped_at


@pytest.mark.slow
@pytest.mark.parametrize("direction", ["thumb", "ring"])
def test_slip_without_closing(direction):
    sim, slipped_at = _run_slip(first_direction=direction)
    assert sim.slipped
    # the first 10 degree tilt does not slip it; the 45 degree one does
    assert 2.5 < slipped_at < 5.0
    assert abs(sim.wrist_angle_deg) > 40


@pytest.mark.slow
def test_slip_caught_when_closing_in_time_not_when_late():
    sim, _ = _run_slip(close_at=1.0)
    assert not sim.slipped
    late, _ = _run_slip(close_at=4.5)
    assert late.slipped


def test_slip_sim_errors():
    sim = OpenPalmSlipSimulation("water")
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()
    with pytest.raises(ValueError, match="first_direction"):
        OpenPalmSlipSimulation(first_direction="left").reset()
    with pytest.raises(ValueError, match="Unknown material 'oil'.*'water'"):
        OpenPalmSlipSimulation("oil").reset()


@pytest.mark.slow
def test_slip_sim_deterministic():
    a = OpenPalmSlipSimulation("rice", random_state=1)
    b = OpenPalmSlipSimulation("rice", random_state=1)
    fa, fb = a.reset(), b.reset()
    for _ in range(30):
        fa, fb = a.step(), b.step()
    assert np.array_equal(fa, fb)


@pytest.mark.slow
def test_held_bottle_rests_on_the_palm():
    # the training recordings of the slip study: welded where it settled, loading the palm
    sim = OpenPalmSlipSimulation("water", hold_bottle=True, random_state=0)
    frames = [sim.reset()] + [sim.step() for _ in range(300)]
    palm = TekscanSectioner().fit_transform(np.array(frames))[:, :3]
    assert palm[:, 2].min() > 5.0  # newtons: a ~0.85 kg bottle lying on the palm
    assert not sim.slipped
    assert 2.0 < np.ptp(palm[:, 0]) < 20.0  # the content moves the CoP, the bottle stays
