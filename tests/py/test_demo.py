"""make demo's metrics (qfilter.demo): lag estimate, RMS, golden lookup, the table."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import capture as qc
from qfilter import demo

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))


def smooth_path(n, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.03
    rv = np.stack([0.5 * np.sin(2 * np.pi * f * t + ph) for f, ph in
                   zip(rng.uniform(0.2, 1.0, 3), rng.uniform(0, 6, 3))], axis=1)
    return Rotation.from_rotvec(rv).as_quat()[:, [3, 0, 1, 2]]


def test_lag_of_a_delayed_copy_is_the_delay():
    truth = smooth_path(600)
    mask = np.ones(600, dtype=bool)
    for k in [0, 1, 3, 7]:
        out = np.roll(truth, k, axis=0)  # out[i] = truth[i - k]
        # exact at the integer minimum up to the slight asymmetry of the
        # neighbouring mean squares (different sample pairs): ~2e-4 samples
        assert abs(demo.lag_samples(out, truth, mask) - k) < 1e-3
    # half a sample: the average of two neighbours (normalised) lies between
    half = truth[:-1] + truth[1:]
    half /= np.linalg.norm(half, axis=1, keepdims=True)
    out = np.vstack([truth[:1], half])  # out[i] ~ truth[i - 0.5]
    assert abs(demo.lag_samples(out, truth, mask) - 0.5) < 0.01
    # a delayed copy with white tangent-space noise: the noise does not bias it
    rng = np.random.default_rng(4)
    noise = Rotation.from_rotvec(rng.normal(scale=np.radians(0.5), size=(600, 3)))
    noisy = (Rotation.from_quat(np.roll(truth, 2, axis=0)[:, [1, 2, 3, 0]]) * noise).as_quat()
    assert abs(demo.lag_samples(noisy[:, [3, 0, 1, 2]], truth, mask) - 2) < 0.05


def test_rms_and_angle_against_scipy():
    a = smooth_path(100, 1)
    b = smooth_path(100, 2)
    ang = demo.angle_deg(a, -b)  # sign does not matter
    want = np.degrees((Rotation.from_quat(a[:, [1, 2, 3, 0]]).inv()
                       * Rotation.from_quat(b[:, [1, 2, 3, 0]])).magnitude())
    np.testing.assert_allclose(ang, want, atol=1e-6)
    mask = np.arange(100) % 2 == 0
    assert abs(demo.rms_deg(a, b, mask) - np.sqrt(np.mean(want[mask] ** 2))) < 1e-6


def test_golden_deviation_matches_rows_by_time(tmp_path):
    t = np.arange(10, dtype=np.int64) * 30_000_000
    q = smooth_path(10)
    gold = q[::3].copy()
    turn = Rotation.from_rotvec([0, 0, np.radians(0.5)])
    gold[1] = (Rotation.from_quat(gold[1, [1, 2, 3, 0]]) * turn).as_quat()[[3, 0, 1, 2]]
    qc.write_csv(tmp_path / "cap__fam.csv", t[::3], gold)
    dev = demo.golden_deviation(tmp_path, "cap", "fam", t, q)
    assert abs(dev - 0.5) < 1e-4
    assert demo.golden_deviation(tmp_path, "cap", "other", t, q) is None
    assert demo.golden_deviation(tmp_path, "cap", "fam", t + 1, q) is None


def test_demo_prints_a_row_per_registered_family():
    families = subprocess.run([str(BUILD / "qf-replay"), "--list-filters"], capture_output=True,
                              text=True, check=True).stdout.split()
    res = subprocess.run([sys.executable, "-m", "qfilter.demo", "--build", str(BUILD),
                          str(ROOT / "captures" / "synth_short.pss")],
                         capture_output=True, text=True, cwd=ROOT / "host_tools")
    assert res.returncode == 0, res.stderr
    rows = {ln.split()[0]: ln.split() for ln in res.stdout.splitlines()[2:]}
    assert list(rows)[: len(families)] == families  # every family first, at its defaults
    assert "spfir_sym_pred" in rows and "kalman_cv_pred" in rows  # then the golden variants
    assert float(rows["spfir_sym_pred"][3]) < float(rows["spfir_sym"][3])  # prediction cuts lag
    none = rows["none"]
    assert abs(float(none[1]) - 0.2) < 0.03  # the raw stream: the simulator's 0.2 deg noise
    assert abs(float(none[3])) < 0.05  # and no lag
