"""qf-report's data conditions and ranking: resampling, the Quest/robot alignment against
the figures the datasets README states, the lag <= 0 selection."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import SHARED
from qfilter import evaluate as qe
from qfilter import report as qr

DS = SHARED / "datasets"


def test_resample_hits_the_original_samples():
    t_ns = (np.arange(481) * (1e9 / 120)).round().astype(np.int64)
    q = Rotation.from_rotvec(np.outer(np.sin(np.arange(481) / 50.0), [0.2, 0.5, 0.1])
                             ).as_quat()[:, [3, 0, 1, 2]]
    t30, q30 = qr.resample(t_ns, q, 30)
    assert np.all(np.diff(t30) == 33_333_333)
    # every 4th 120 Hz sample is a 30 Hz sample (up to the ns rounding of the grid)
    k = np.arange(0, len(t30), 10)
    ang = qe.angle_rad(q30[k], q[4 * k])
    assert np.max(np.degrees(ang)) < 1e-4


@pytest.mark.skipif(not (DS / qr.QUEST_DIR).is_dir(), reason="datasets not available")
@pytest.mark.parametrize("dev,median,p95", [("quest2", 0.27, 0.66), ("quest_pro", 0.43, 1.02)])
def test_quest_alignment_reproduces_the_stated_residual(dev, median, p95):
    still_s, rx = qr.QUEST[dev]
    c = qr.quest_condition(DS / qr.QUEST_DIR, dev, still_s, rx)
    ev = c["eval"]
    err = np.degrees(qe.angle_rad(ev.q, c["truth"]))
    # the datasets README: median / p95 over the whole file; ours stops before the braking
    assert np.median(err) == pytest.approx(median, abs=0.02)
    assert np.percentile(err, 95) == pytest.approx(p95, abs=0.08)
    assert len(c["noises"][0].t_ns) > 300  # ~6 s of the still robot at ~72 Hz


def _row(fam, lag, nr, ov, tr):
    return dict(family=fam, lag_samples=lag, noise_reduction_pct=nr, overshoot_deg=ov,
                truth_rms_deg=tr, p1=0.0, p2=0.0, settings=fam)


def test_best_per_family_keeps_lag_le_0_and_ranks_by_truth():
    rows = [_row("PDES", 0.3, 90, 0.5, 0.4), _row("PDES", -0.2, 80, 0.9, 0.6),
            _row("PDES", -0.5, 95, 1.5, 0.9), _row("KF-A", 0.2, 99, 0.1, 0.1),
            _row("none", 1e-17, 0, 0.4, 0.5)]
    best = {r["family"]: r for r in qr.best_per_family(rows, True)}
    assert set(best) == {"PDES", "none"}  # KF-A lags; the identity's 1e-17 counts as 0
    assert best["PDES"]["truth_rms_deg"] == 0.6
    # without truth: the deviation from the ideal ranks, not noise reduction
    assert qr.best_per_family(rows, False)[0]["overshoot_deg"] == 0.9
    anylag = {r["family"]: r for r in qr.best_per_family(rows, True, None)}
    assert anylag["KF-A"]["truth_rms_deg"] == 0.1
