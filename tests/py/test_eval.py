# SPDX-License-Identifier: MIT
"""qf-eval metrics (thesis §5.1) on cases with known answers, the JSON CLI, a sweep."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import capture as qc
from qfilter import fir_design as qd
from qfilter import streams as qst
from qfilter import evaluate as qe
from qfilter import metrics as qm
from qfilter import sweep as qs

CAP = ROOT / "captures" / "synth_default.pss"
TRUTH = ROOT / "captures" / "synth_default.truth.csv"


@pytest.fixture(scope="module")
def synth():
    cap = qc.read(CAP)
    truth = qm.align_truth(cap.t_ns, qc.read(TRUTH, "csv"))
    des = qd.design([qst.Stream(cap.t_ns, cap.q[:, 1], "s")], [qst.Stream(cap.t_ns, cap.q[:, 0], "n")])
    return qm.Evaluator(cap.t_ns, cap.q[:, 1], des.constraints, truth=truth)


def _smooth_motion(n=600, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 30.0
    rv = np.stack([0.6 * np.sin(2 * np.pi * f * t + p) for f, p in
                   zip(rng.uniform(0.2, 1.0, 3), rng.uniform(0, 6, 3))], axis=1)
    return Rotation.from_rotvec(rv).as_quat()[:, [3, 0, 1, 2]]


@pytest.mark.parametrize("k", [0, 1, 2, 3, 5])
def test_pure_delay_of_k_samples_has_lag_k(k):
    q = _smooth_motion()
    out = np.concatenate([np.repeat(q[:1], k, axis=0), q[: len(q) - k]])
    mask = np.zeros(len(q), dtype=bool)
    mask[k + 30:] = True
    assert qm.lag_samples(out, q, mask) == pytest.approx(k, abs=0.01)


def test_delay_through_the_c_chain(synth):
    # kernel (1, 0, 0) with two future taps emits q_{i-2}: a pure delay of 2 samples
    # (of accepted samples: the capture without its dropout rows, which would
    # otherwise shift the row index against the sample index)
    v = synth.valid
    ev = qm.Evaluator(synth.t_ns[v], synth.q[v], synth.constraints)
    assert ev.evaluate("spfir kernel=1,0,0 future=2")["lag_samples"] == pytest.approx(2, abs=0.01)
    assert ev.evaluate("spfir kernel=1,0,0,0 future=3")["lag_samples"] == pytest.approx(3, abs=0.01)


def test_prediction_gives_negative_lag():
    # constant rotation rate: the predictor extrapolates exactly, tau samples ahead
    n = 300
    t_ns = (np.arange(n) * 33_333_333).astype(np.int64)
    q = Rotation.from_rotvec(np.outer(np.arange(n) * 0.02, [0.3, 0.8, 0.52])).as_quat()[:, [3, 0, 1, 2]]
    cons = qd.Constraints(1.0, 0.3, 2.5, (1.0, -0.4))
    ev = qm.Evaluator(t_ns, q, cons)
    assert ev.evaluate("none predict=2 trace=1")["lag_samples"] == pytest.approx(-2, abs=0.02)


def test_identity_filter_has_zero_noise_reduction(synth):
    res = synth.evaluate("none")
    assert abs(res["noise_reduction_pct"]) < 0.01
    assert res["lag_samples"] == pytest.approx(0, abs=0.01)
    # the simulator's noise is 0.2 deg RMS rotation angle (docs/captures.md)
    assert res["truth_rms_deg"] == pytest.approx(0.2, abs=0.01)


def test_gain_equal_to_the_target_scores_100_and_identity_0():
    cons = qd.Constraints(1.2, 0.4, 2.2, (1.1, -0.5))
    om = np.linspace(0, np.pi, 129)
    assert qm.noise_reduction_from_gain(om, cons.target(om), cons) == pytest.approx(100.0)
    assert qm.noise_reduction_from_gain(om, np.ones_like(om), cons) == pytest.approx(0.0)
    # gains above 1 are clipped (overshoot is measured separately, step 5)
    assert qm.noise_reduction_from_gain(om, np.full_like(om, 3.0), cons) == pytest.approx(0.0)
    # below the line between the bands there is no penalty (step 7)
    g = cons.target(om)
    between = (om > cons.omega_slope) & (om < cons.omega_zero)
    g[between] *= 0.5
    assert qm.noise_reduction_from_gain(om, g, cons) == pytest.approx(100.0)
    # a gain missing the pass band loses
    assert qm.noise_reduction_from_gain(om, np.zeros_like(om), cons) < 50


def test_ideal_filter_has_zero_overshoot_and_the_target_gain(synth):
    ok = np.where(synth.ideal_ok, qm.STATUS_OK, 1)
    res = synth.metrics(ok, np.where(np.isfinite(synth.ideal), synth.ideal, synth.q_held))
    assert res["overshoot_deg"] == pytest.approx(0.0, abs=1e-12)
    # the ideal filter's gain is its design target: high noise reduction, no lag
    assert res["noise_reduction_pct"] > 90
    assert res["lag_samples"] == pytest.approx(0, abs=0.05)


def test_smoothing_reduces_noise_and_lags(synth):
    none = synth.evaluate("none")
    fir = synth.evaluate("spfir binomial=4")
    assert fir["noise_reduction_pct"] > none["noise_reduction_pct"] + 10
    assert fir["lag_samples"] == pytest.approx(2, abs=0.2)  # symmetric 5 taps: delay 2


def test_json_cli():
    res = subprocess.run([sys.executable, "-m", "qfilter.evaluate", "--json", str(CAP),
                          "--device", "1", "--filter", "des", "--alpha", "0.3", "--tau=1",
                          "--truth", str(TRUTH)], capture_output=True, text=True,
                         cwd=ROOT / "host_tools", check=True)
    obj = json.loads(res.stdout)
    assert set(obj) == {"noise_reduction_pct", "lag_samples", "overshoot_deg", "truth_rms_deg"}
    assert all(np.isfinite(v) for v in obj.values())
    bad = subprocess.run([sys.executable, "-m", "qfilter.evaluate", "--json", str(CAP),
                          "--filter", "des", "--alpha", "7"], capture_output=True, text=True,
                         cwd=ROOT / "host_tools")
    assert bad.returncode == 1 and "qf-eval:" in bad.stderr


def test_settings_follow_replay_order():
    assert qe.settings_from_options("des", None, [("alpha", "0.3")]) == "des\nalpha=0.3"
    assert qe.settings_from_options(None, "# c\nspfir kernel=1,2,1\n", [("predict", "1")]) \
        == "# c\nspfir kernel=1,2,1\n\npredict=1"
    with pytest.raises(ValueError):
        qe.settings_from_options("des", "spfir kernel=1", [])


def test_sweep_on_two_workers(synth):
    cond = {"s": dict(t_ns=synth.t_ns, q=synth.q, truth=synth.truth,
                      constraints=synth.constraints.to_dict(), segment=synth.segment)}
    jobs = [qs.Job("s", "PDES", "alpha", a, "tau", 0, f"des alpha={a}") for a in (0.2, 0.4)]
    rows = qs.run(jobs, cond, workers=2, progress=False)
    direct = [synth.evaluate(j.settings) for j in jobs]
    for r, d in zip(rows, direct):
        assert r["noise_reduction_pct"] == pytest.approx(d["noise_reduction_pct"])
    # more smoothing: more noise reduction, more lag
    assert rows[0]["noise_reduction_pct"] > rows[1]["noise_reduction_pct"]
    assert rows[0]["lag_samples"] > rows[1]["lag_samples"]
