# SPDX-License-Identifier: MIT
"""qf-synth: determinism and the stated signal properties (thesis §4.1),
checked on the bundled default capture and its truth."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import capture as qc
from qfilter import quat as Q
from qfilter import synth

CAPTURES = ROOT / "captures"


def rot(q):
    """SciPy rotations from scalar-first quaternions (SciPy is scalar-last)."""
    return Rotation.from_quat(np.asarray(q)[..., [1, 2, 3, 0]])


@pytest.fixture(scope="module")
def default():
    cap = qc.read(CAPTURES / "synth_default.pss")
    truth = qc.read(CAPTURES / "synth_default.truth.csv")
    return cap, truth


@pytest.mark.parametrize("preset", ["default", "short"])
def test_same_seed_gives_byte_identical_files(tmp_path, preset):
    a = synth.write(synth.PRESETS[preset], tmp_path / "a")
    b = synth.write(synth.PRESETS[preset], tmp_path / "b")
    for x, y in zip(a, b):
        assert x.read_bytes() == y.read_bytes()
    # and the committed captures are what `make captures` produces
    name = f"synth_{preset}"
    assert a[0].read_bytes() == (CAPTURES / f"{name}.pss").read_bytes()
    assert a[1].read_bytes() == (CAPTURES / f"{name}.truth.csv").read_bytes()


def test_other_seed_differs(tmp_path):
    a = synth.write(synth.PRESETS["short"], tmp_path / "a")
    cfg = synth.SynthConfig(seed=99, duration_s=12.0, dropouts=2)
    b = synth.write(cfg, tmp_path / "b")
    assert a[0].read_bytes() != b[0].read_bytes()


def test_console_script_writes_files(tmp_path):
    res = subprocess.run([sys.executable, "-m", "qfilter.synth", "--preset", "short",
                          "--duration", "2", "--out", str(tmp_path / "s")],
                         capture_output=True, text=True, cwd=ROOT / "host_tools")
    assert res.returncode == 0, res.stderr
    cap = qc.read(tmp_path / "s.pss")
    assert cap.ndev == 2 and 50 <= len(cap) <= 81  # 2 s at 25..40 Hz


def test_bundled_sizes_within_budget():
    total = sum(p.stat().st_size for p in CAPTURES.glob("synth_*"))
    assert total <= 600_000


def test_layout_matches_table_4_3(default):
    cap, truth = default
    assert cap.format == "pss" and cap.ndev == 2 and cap.p is not None
    assert len(cap) == len(truth)
    assert np.array_equal(cap.t_ns, truth.t_ns)
    duration = (cap.t_ns[-1] - cap.t_ns[0]) * 1e-9
    assert 59.9 <= duration <= 60.0


def test_sample_intervals_jitter_like_the_pss(default):
    cap, _ = default
    dt = np.diff(cap.t_ns) * 1e-9
    assert dt.min() >= 0.025 - 1e-12 and dt.max() <= 0.040 + 1e-12
    # thesis table 4.4: mean interval 0.027-0.037 s, stdev about 0.005 s
    assert 0.030 <= dt.mean() <= 0.036
    assert 0.003 <= dt.std() <= 0.007
    assert np.all(cap.t_ns % 100_000 == 0)  # 0.1 ms resolution of the format


def test_noise_rms_is_stated_value(default):
    cap, truth = default
    q = cap.q[:, 1]
    ok = ~np.isnan(q[:, 0])
    ang = (rot(q[ok]).inv() * rot(truth.q[ok, 0])).magnitude()
    rms = np.degrees(np.sqrt(np.mean(ang**2)))
    # 0.2 deg RMS; with ~1800 samples the estimate's relative spread is ~2 %
    assert abs(rms - 0.2) < 0.01


def test_noise_is_white(default):
    cap, truth = default
    q = cap.q[:, 1]
    ok = ~np.isnan(q[:, 0])
    err = (rot(truth.q[ok, 0]).inv() * rot(q[ok])).as_rotvec()
    for k in range(3):
        e = err[:, k] - err[:, k].mean()
        lag1 = np.dot(e[1:], e[:-1]) / np.dot(e, e)
        assert abs(lag1) < 0.08  # white: no correlation between neighbours


def test_device_0_is_held_still(default):
    cap, _ = default
    q0 = cap.q[:, 0]
    ok = ~np.isnan(q0[:, 0])
    mean = rot(q0[ok]).mean()
    spread = np.degrees((mean.inv() * rot(q0[ok])).magnitude())
    assert spread.max() < 1.0  # noise only


def test_motion_is_hand_like(default):
    _, truth = default
    r = rot(truth.q[:, 0])
    dt = np.diff(truth.t_ns) * 1e-9
    speed = (r[:-1].inv() * r[1:]).magnitude() / dt
    # table 4.4: moving sets have mean angular speed 0.24-0.54 rad/s; plateaus are slow
    assert 0.2 <= speed.mean() <= 0.8
    assert np.mean(speed < 0.1) > 0.2
    assert speed.max() > 2.0  # quick turns


def test_angular_velocity_power_mostly_below_8_hz():
    cfg = synth.PRESETS["default"]
    rng = np.random.default_rng(cfg.seed)
    synth.sample_times_ns(cfg, rng)  # same draw order as simulate()
    hand = synth.HandMotion(cfg, rng)
    t = np.arange(0.0, cfg.duration_s, 0.001)
    r = rot(hand.orientation(t))
    w = (r[:-1].inv() * r[1:]).as_rotvec() / 0.001
    power = np.abs(np.fft.rfft(w, axis=0)) ** 2
    f = np.fft.rfftfreq(len(w), 0.001)
    assert power[f < 8].sum() / power.sum() > 0.99


def test_raw_signs_flip_like_matrix_conversion(default):
    cap, truth = default
    q = cap.q[:, 1]
    dots = np.sum(q[1:] * q[:-1], axis=1)
    assert np.sum(dots[~np.isnan(dots)] < 0) >= 2  # antipodal flips in the raw stream
    t = truth.q[:, 0]
    assert np.all(np.sum(t[1:] * t[:-1], axis=1) > 0)  # truth is sign-continuous
    # every raw quaternion has its largest component positive (Shepperd's method)
    ok = ~np.isnan(q[:, 0])
    big = q[ok][np.arange(ok.sum()), np.argmax(np.abs(q[ok]), axis=1)]
    assert np.all(big > 0)


def test_matrix_to_quat_is_a_rotation_inverse():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    back = Q.from_matrix(Q.to_matrix(q))
    np.testing.assert_allclose(np.abs(np.sum(q * back, axis=1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(Q.to_matrix(q), rot(q).as_matrix(), atol=1e-12)


def test_dropouts_are_nan_records(default):
    cap, truth = default
    nan1 = np.isnan(cap.q[:, 1, 0])
    assert 4 <= nan1.sum() <= 16
    lines = [ln for ln in (CAPTURES / "synth_default.truth.csv").read_text().splitlines()
             if not ln.startswith("#")]
    col = lines[0].split(",").index("dropout")
    drop = np.array([ln.split(",")[col] == "1" for ln in lines[1:]])
    assert np.array_equal(drop, nan1)
    assert np.isnan(cap.p[nan1, 1]).all()
    assert np.isnan(cap.q[:, 0, 0]).sum() >= 1
    assert not np.isnan(truth.q).any()


# ---- the head preset (make demo's capture) ----------------------------------------------
def _speeds(t_ns, q):
    r = rot(q)
    return np.degrees((r[:-1].inv() * r[1:]).magnitude() / (np.diff(t_ns) * 1e-9))


@pytest.fixture(scope="module")
def head():
    return synth.simulate(synth.PRESETS["head"])


def test_head_preset_is_a_60_hz_tracker_with_the_stated_noise(head):
    dt = np.diff(head["t_ns"]) * 1e-6
    assert abs(np.mean(dt) - 1000 / 60) < 0.05 and dt.min() >= 15.6 and dt.max() <= 17.8
    for d in range(2):
        ok = ~head["dropout"][:, d]
        err = np.degrees((rot(head["q_true"][ok, d]).inv() * rot(head["q_meas"][ok, d])).magnitude())
        assert abs(np.sqrt(np.mean(err ** 2)) - 0.5) < 0.03
    assert 1 <= head["dropout"][:, 1].sum() <= 9  # 3 runs of 1-3 samples (may overlap)


def test_head_preset_moves_like_the_optitrack_head_recording(head):
    from conftest import SHARED

    sp = _speeds(head["t_ns"], head["q_true"][:, 1])
    rest = head["rest"][1:] & head["rest"][:-1]
    active = ~(head["rest"][1:] | head["rest"][:-1])
    assert 0.2 < rest.mean() < 0.5  # held still about a third of the time
    assert np.sqrt(np.mean(sp[rest] ** 2)) < 1.0  # deg/s: a residual sway only
    got = np.percentile(sp[active], [50, 90, 99])
    # the recording's figures at 60 Hz (every 2nd sample of the 120 Hz file): 11.7 / 44 / 124
    want = np.array([11.7, 43.9, 123.5])
    rec = SHARED / "datasets" / "vr_head_trajectory" / "optitrack_head_vr_gameplay_example0.csv"
    if rec.is_file():  # measure them rather than trust the copy above
        c = qc.read(rec)
        want = np.percentile(_speeds(c.t_ns[::2], c.q[::2, 0]), [50, 90, 99])
        assert np.allclose(want, [11.7, 43.9, 123.5], rtol=0.02)
    assert np.all(got > 0.6 * want) and np.all(got < 1.6 * want), (got, want)
    # yaw (the head frame's y axis) carries most of the motion, as in the recording
    r = rot(head["q_true"][:, 1])
    w = (r[:-1].inv() * r[1:]).as_rotvec()[active]
    axis_rms = np.sqrt(np.mean(w ** 2, axis=0))
    assert np.argmax(axis_rms) == 1 and axis_rms[1] > 1.5 * max(axis_rms[0], axis_rms[2])


def test_head_truth_file_marks_the_rest_samples(tmp_path):
    pss, truth = synth.write(synth.PRESETS["head"], tmp_path / "h")
    lines = [ln for ln in truth.read_text().splitlines() if not ln.startswith("#")]
    assert lines[0] == "t,qw,qx,qy,qz,px,py,pz,dropout,rest"
    rest = np.array([ln.split(",")[-1] == "1" for ln in lines[1:]])
    np.testing.assert_array_equal(rest, synth.simulate(synth.PRESETS["head"])["rest"])
    assert qc.read(pss).ndev == 2
