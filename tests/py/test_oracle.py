# SPDX-License-Identifier: MIT
"""The oracle bounds (host_tools/qfilter/oracle.py) on cases with known answers."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import oracle as qo
from qfilter import quat as Q


def _wxyz(rot):
    return rot.as_quat()[:, [3, 0, 1, 2]]


def constant_velocity(n=600, deg_per_sample=1.3, axis=(0.3, -0.5, 0.8)):
    ax = np.asarray(axis) / np.linalg.norm(axis)
    return _wxyz(Rotation.from_rotvec(np.outer(np.arange(n) * np.radians(deg_per_sample), ax)))


def noisy(q, deg, rng):
    v = rng.normal(size=(len(q), 3)) * np.radians(deg) / np.sqrt(3)
    return _wxyz(Rotation.from_quat(q[:, [1, 2, 3, 0]]) * Rotation.from_rotvec(v))


@pytest.mark.parametrize("h", [0, 1, 2])
def test_noise_free_constant_velocity_is_predicted_exactly(h):
    q = constant_velocity()
    orc = qo.fit(q, q, h, taps=6, bands=3)
    assert orc.linear_deg < 1e-6
    assert orc.adaptive_deg < 1e-6
    # SciPy's own extrapolation is the target: h steps of the constant rotation
    if h:
        est = orc.estimates["linear"][orc.test_index]
        want = q[orc.test_index + h]
        assert np.max(Q.angle(est, want)) < 1e-8


def test_pure_delay_truth_is_fitted_exactly():
    rng = np.random.default_rng(3)
    meas = noisy(constant_velocity(800, 0.7), 2.0, rng)
    delay = 3
    truth = meas[np.maximum(np.arange(len(meas)) - delay, 0)]
    orc = qo.fit(meas, truth, 0, taps=8, bands=2)
    assert orc.linear_deg < 1e-6
    want = np.zeros(7)
    want[delay - 1] = 1.0  # weight 1 on x_3 = log(q_i^-1 q_{i-3})
    np.testing.assert_allclose(orc.linear_weights, want, atol=1e-9)


def test_static_noise_oracle_averages_like_the_mean():
    # truth constant, white noise: the best N-tap causal filter is the running mean,
    # whose error is sigma/sqrt(N) (the oracle fits it only approximately)
    rng = np.random.default_rng(5)
    n, taps, deg = 6000, 8, 1.0
    truth = np.tile([1.0, 0, 0, 0], (n, 1))
    meas = noisy(truth, deg, rng)
    orc = qo.fit(meas, truth, 0, taps=taps, bands=2)
    assert orc.linear_deg == pytest.approx(deg / np.sqrt(taps), rel=0.08)
    np.testing.assert_allclose(orc.linear_weights, np.full(taps - 1, 1 / taps), atol=0.03)


def test_adaptive_oracle_wins_when_the_best_filter_depends_on_speed():
    # plateaus and fast turns: heavy smoothing is right on the plateaus, none in turns
    rng = np.random.default_rng(7)
    n = 8000
    rate = np.where((np.arange(n) // 200) % 2 == 0, 0.0, np.radians(6.0))
    ang = np.cumsum(rate * (1 + 0.5 * np.sin(np.arange(n) / 37.0)))
    truth = _wxyz(Rotation.from_rotvec(np.outer(ang, [0, 0, 1])))
    meas = noisy(truth, 0.5, rng)
    orc = qo.fit(meas, truth, 1, taps=10, bands=4)
    assert orc.adaptive_deg < 0.95 * orc.linear_deg


def test_score_and_relative():
    q = constant_velocity(200)
    idx = np.arange(100, 190)
    assert qo.score(q, q, 0, idx) == pytest.approx(0.0, abs=1e-9)
    # the held sample against the truth one step ahead: 1.3 deg per sample
    assert qo.score(q, q, 1, idx) == pytest.approx(1.3, rel=1e-6)
    orc = qo.fit(noisy(q, 0.5, np.random.default_rng(1)), q, 0, taps=4, bands=2)
    r = qo.relative(2 * orc.linear_deg, orc)
    assert r["vs_linear_oracle"] == pytest.approx(2.0)
    assert r["vs_adaptive_oracle"] == pytest.approx(2 * orc.linear_deg / orc.adaptive_deg)


def test_qf_eval_reports_the_oracles():
    cap = ROOT / "captures" / "synth_short.pss"
    truth = ROOT / "captures" / "synth_short.truth.csv"
    out = subprocess.run([sys.executable, "-m", "qfilter.evaluate", "--json", str(cap),
                          "--device", "1", "--truth", str(truth), "--filter", "kalman",
                          "--oracle", "--lookahead", "1", "--oracle-taps", "6"],
                         capture_output=True, text=True, cwd=ROOT / "host_tools", check=True)
    res = json.loads(out.stdout)
    assert res["lookahead"] == 1
    assert res["oracle_adaptive_deg"] <= res["oracle_linear_deg"] * 1.2
    assert res["vs_linear_oracle"] == pytest.approx(
        res["heldout_truth_rms_deg"] / res["oracle_linear_deg"])


def test_evaluator_adds_the_oracle_ratios_for_the_report():
    from qfilter import capture as qc
    from qfilter import fir_design as qd
    from qfilter import streams as qst
    from qfilter import metrics as qm

    cap = qc.read(ROOT / "captures" / "synth_default.pss")
    truth = qm.align_truth(cap.t_ns, qc.read(ROOT / "captures" / "synth_default.truth.csv",
                                             "csv"))
    q = cap.q[:, 1]
    cons = qd.design([qst.Stream(cap.t_ns, q)], [qm.residual_noise(cap.t_ns, q, truth)]
                     ).constraints
    plain = qm.Evaluator(cap.t_ns, q, cons, truth=truth).evaluate("kalman")
    assert "vs_linear_oracle" not in plain  # qf-eval's default keys stay as they were
    ev = qm.Evaluator(cap.t_ns, q, cons, truth=truth, with_oracle=True)
    res = ev.evaluate("kalman")
    assert res["vs_linear_oracle"] == pytest.approx(res["heldout_truth_rms_deg"]
                                                    / ev.oracle.linear_deg)
    assert res["vs_adaptive_oracle"] == pytest.approx(res["heldout_truth_rms_deg"]
                                                      / ev.oracle.adaptive_deg)
