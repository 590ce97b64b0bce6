"""qf-tune (host_tools/qfilter/tune.py): truth-free error estimates and the CLI."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import design as qd
from qfilter import oracle as qo
from qfilter import tune as qt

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
    s = qd.Stream(np.arange(n, dtype=np.int64) * DT_NS, still)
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
    assert text[1].startswith("adaptive ") and "ahead=1" in text[1]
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
    cond = {"synthetic": {"eval": qd.Stream(t, _noisy(truth, 0.5, rng), "motion"),
                          "noises": [qd.Stream(t, still, "still")], "truth": truth}}
    rows = qt.table(cond, lookaheads=(1,))
    assert len(rows) == 1
    r = rows[0]
    for key in ("linear_oracle_deg", "adaptive_oracle_deg", "auto_deg", "adaptive_deg",
                "kalman_deg", "oneeuro_deg"):
        assert 0 < r[key] < 2.0
    assert r["adaptive_oracle_deg"] < 1.05 * r["linear_oracle_deg"]
    md = qt.table_markdown(rows)
    assert "| synthetic | 1 |" in md
