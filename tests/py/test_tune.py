# SPDX-License-Identifier: MIT
"""qf-tune (host_tools/qfilter/tuning.py, its CLI tune.py): truth-free error estimates and the CLI."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import streams as qst
from qfilter import oracle as qo
from qfilter import quat as Q
from qfilter import tuning as qt

DT_NS = 16_666_667


def _wxyz(rot):
    return rot.as_quat()[:, [3, 0, 1, 2]]


def _noisy(q, deg, rng):
    v = rng.normal(size=(len(q), 3)) * np.radians(deg) / np.sqrt(3)
    return _wxyz(Rotation.from_quat(q[:, [1, 2, 3, 0]]) * Rotation.from_rotvec(v))


def _motion(n, rng):
    t = np.arange(n) / 60.0
    rv = np.stack([0.6 * np.sin(1.3 * t), 0.4 * np.sin(0.7 * t + 1), 0.2 * np.cos(2.1 * t)], 1)
    return _wxyz(Rotation.from_rotvec(rv))


def test_noise_variance_of_a_still_capture():
    rng = np.random.default_rng(1)
    n = 20000
    still = _noisy(np.tile([1.0, 0, 0, 0], (n, 1)), 0.7, rng)
    s = qst.Stream(np.arange(n, dtype=np.int64) * DT_NS, still)
    assert np.degrees(np.sqrt(qt.noise_variance(s))) == pytest.approx(0.7, rel=0.02)


@pytest.mark.parametrize("h", [0, 1, 2])
@pytest.mark.parametrize("settings", ["none", "adaptive", "kalman model=cv process=0.001 "
                                      "measure=0.1 tau=1", "oneeuro min_cutoff=1 beta=3 "
                                      "predict=1 trace=5"])
def test_estimate_matches_the_truth_error(settings, h):
    # white noise: the truth-free estimate equals the error to the truth up to
    # sampling noise (SURE for h = 0, the independent future sample for h >= 1)
    rng = np.random.default_rng(2)
    n = 8000
    truth = _motion(n, rng)
    meas = _noisy(truth, 0.8, rng)
    t = np.arange(n, dtype=np.int64) * DT_NS
    noise3 = np.radians(0.8) ** 2
    idx = np.arange(40, n - 2)
    est = qt.estimate_error(settings, t, meas, noise3, h, idx)
    _, out = qt.run_chain(settings, t, meas)
    true = qo.score(out, truth, h, idx)
    assert est == pytest.approx(true, rel=0.04)


def test_qf_tune_writes_settings_and_header(tmp_path):
    # the bundled capture: device 0 still, device 1 moved; no truth is passed
    cap = ROOT / "captures" / "synth_short.pss"
    out = subprocess.run([sys.executable, "-m", "qfilter.tune", "--rest", f"{cap}:0",
                          "--motion", f"{cap}:1", "--lookahead", "33ms", "--families",
                          "adaptive", "--out", str(tmp_path / "mytracker")],
                         capture_output=True, text=True, cwd=ROOT / "host_tools", check=True)
    assert "look-ahead 1 samples" in out.stdout
    text = (tmp_path / "mytracker.settings").read_text().splitlines()
    # a grid candidate (ahead=1) or the fitted knot weights
    assert text[1].startswith("adaptive ") and ("ahead=1" in text[1] or " knots=" in text[1])
    header = (tmp_path / "mytracker.h").read_text()
    assert f'QF_TUNED_SETTINGS[] = "{text[1]}"' in header
    from qfilter import binding as qb

    qb.Chain(text[1])  # the C library accepts the recommendation


def test_table_on_a_synthetic_condition():
    # the table of docs/tuning.md §5 on a short synthetic capture: every column filled,
    # the adaptive oracle no worse than the linear one beyond sampling noise
    rng = np.random.default_rng(4)
    n = 1600
    truth = _motion(n, rng)
    t = np.arange(n, dtype=np.int64) * DT_NS
    still = _noisy(np.tile(truth[0], (n, 1)), 0.5, rng)
    cond = {"synthetic": {"eval": qst.Stream(t, _noisy(truth, 0.5, rng), "motion"),
                          "noises": [qst.Stream(t, still, "still")], "truth": truth}}
    rows = qt.table(cond, lookaheads=(1,))
    assert len(rows) == 1
    r = rows[0]
    for key in ("linear_oracle_deg", "adaptive_oracle_deg", "auto_deg", "adaptive_deg",
                "kalman_deg", "oneeuro_deg"):
        assert 0 < r[key] < 2.0
    assert r["adaptive_oracle_deg"] < 1.05 * r["linear_oracle_deg"]
    md = qt.table_markdown(rows)
    assert "| synthetic | 1 |" in md


# ---- the fitted adaptive candidate: knot weights without truth --------------

def _varying_motion(n):
    # plateaus and quick turns: the speed (hence the knot weights) matters
    t = np.arange(n) / 60.0
    env = 0.5 + 0.5 * np.sin(0.21 * t) ** 3
    rv = np.stack([0.6 * np.sin(1.3 * t) * env, 0.4 * np.sin(0.7 * t + 1),
                   0.3 * np.cos(2.9 * t) * env ** 2], 1)
    return _wxyz(Rotation.from_rotvec(rv))


@pytest.fixture(scope="module")
def white_capture():
    rng = np.random.default_rng(3)
    n, deg = 16000, 0.8
    truth = _varying_motion(n)
    return dict(truth=truth, meas=_noisy(truth, deg, rng), noise3=np.radians(deg) ** 2,
                t=np.arange(n, dtype=np.int64) * DT_NS, fit=np.arange(40, n // 2),
                test=np.arange(n // 2, n - 3))


def _heldout(c, fit, h):
    st, out = qt.run_chain(fit.settings(), c["t"], c["meas"])
    return qo.score(out, c["truth"], h, c["test"], st == 0), out


@pytest.mark.parametrize("h", [0, 1])
def test_no_truth_fit_recovers_the_truth_fit(white_capture, h):
    # Both fits solve normal equations with the same Gram matrix; they differ only in
    # the right-hand side, whose difference has zero mean with white noise (h = 1: the
    # future sample's noise; h = 0: the cross-moment noise3/4 replacing Σ x·y). The
    # remaining difference is sampling noise of order p/N (60 weights, 24000 rows:
    # about 0.25 % excess error each); 1 % on the held-out truth error and 0.1 × the
    # filter's error on the output difference leave room for that, not for a bias
    # (the h = 0 fit with a speed that sees the newest sample is 26 % worse, below).
    c = white_capture
    free = qt.fit_knot_weights(c["meas"], h, c["fit"], c["noise3"])
    truth_fit = qt.fit_knot_weights(c["meas"], h, c["fit"], target=c["truth"],
                                    speed_lag=free.speed_lag, knots_deg=free.knots_deg)
    assert free.speed_lag == (1 if h == 0 else 0)
    e_free, out_free = _heldout(c, free, h)
    e_truth, out_truth = _heldout(c, truth_fit, h)
    assert e_free < 1.01 * e_truth
    diff = np.degrees(np.sqrt(np.mean(Q.angle(out_free[c["test"]],
                                                   out_truth[c["test"]]) ** 2)))
    assert diff < 0.1 * e_truth
    # and the fitted filter really smooths/predicts: well below the raw stream's error
    raw = qo.score(c["meas"], c["truth"], h, c["test"])
    assert e_truth < 0.8 * raw


def test_h0_moment_needs_a_speed_blind_to_the_newest_sample(white_capture):
    # with speed_lag=0 the speed contains n_i, E[|n_i|² | s_i] != E|n|² within a knot's
    # support, and the truth-free h = 0 fit is biased
    c = white_capture
    biased = qt.fit_knot_weights(c["meas"], 0, c["fit"], c["noise3"], speed_lag=0)
    truth_fit = qt.fit_knot_weights(c["meas"], 0, c["fit"], target=c["truth"], speed_lag=0,
                                    knots_deg=biased.knots_deg)
    assert _heldout(c, biased, 0)[0] > 1.1 * _heldout(c, truth_fit, 0)[0]


def test_fitted_settings_round_trip_and_match_the_reference(white_capture, tmp_path):
    # the settings text parses in the C library (qf_config_parse via the binding) and in
    # the independent float64 reference, and both run the same filter
    from qfilter import reference as ref

    c = white_capture
    fit = qt.fit_knot_weights(c["meas"], 1, c["fit"], c["noise3"])
    text = fit.settings()
    assert text.count("weights") == qt.FIT_KNOTS and "knots=" in text
    n = 3000
    st, out = qt.run_chain(text, c["t"][:n], c["meas"][:n])
    rst, rq, _ = ref.run(text, c["t"][:n], c["meas"][:n], np.zeros((n, 3)))
    np.testing.assert_array_equal(st, rst)
    assert np.max(np.degrees(Q.angle(out, rq))) < 1e-3
    # the written weights are the fitted ones to float32 precision
    parsed = ref.parse(text).fam
    for j in range(qt.FIT_KNOTS):
        np.testing.assert_allclose(parsed["weights"][j], fit.weights[j], rtol=1e-6, atol=1e-9)
    # knots and weights are float32 in the library (and the reference parser)
    np.testing.assert_allclose(parsed["knots"], fit.knots_deg, rtol=1e-7)
    # qf-tune's outputs: the settings file and the C header carry the text unchanged
    paths = qt.write_outputs([qt.Estimate(text, "adaptive", 0.5)], tmp_path / "fit", 1, 0.8)
    assert paths["settings"].read_text().splitlines()[1] == text
    assert f'QF_TUNED_SETTINGS[] = "{text}";' in paths["header"].read_text()


def test_cross_fitted_estimate_tracks_the_truth_error(white_capture):
    # the candidate's 2-fold cross-fitted estimate (no truth) against its true error on
    # the same samples: within the estimators' accuracy on white noise (test above: 4 %)
    c = white_capture
    motion = qst.Stream(c["t"][:8000], c["meas"][:8000])
    idx = np.arange(40, 8000)
    for h in (0, 1):
        est = qt.fitted_candidate(motion, c["noise3"], h, idx)
        st, out = qt.run_chain(est.settings, c["t"], c["meas"])
        true = qo.score(out, c["truth"], h, c["test"], st == 0)
        assert est.rms_deg == pytest.approx(true, rel=0.06)
