# SPDX-License-Identifier: MIT
"""qf-report's data conditions and ranking: resampling, the Quest/robot alignment against
the figures the datasets README states, the lag <= 0 selection."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import SHARED
from qfilter import quat as Q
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
    ang = Q.angle(q30[k], q[4 * k])
    assert np.max(np.degrees(ang)) < 1e-4


@pytest.mark.skipif(not (DS / qr.QUEST_DIR).is_dir(), reason="datasets not available")
@pytest.mark.parametrize("dev,median,p95", [("quest2", 0.27, 0.66), ("quest_pro", 0.43, 1.02)])
def test_quest_alignment_reproduces_the_stated_residual(dev, median, p95):
    still_s, rx = qr.QUEST[dev]
    c = qr.quest_condition(DS / qr.QUEST_DIR, dev, still_s, rx)
    ev = c["eval"]
    err = np.degrees(Q.angle(ev.q, c["truth"]))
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


# ---- the plots' scales and names ------------------------------------------------------
def test_legend_names_every_family():
    for code in qr.FAMILY_ORDER:
        name = qr.family_name(code)
        assert code in name and len(name) > len(code) + 3  # a readable name, the code beside


def test_robust_limits_leave_one_outlier_out():
    rng = np.random.default_rng(1)
    v = rng.uniform(-1, 2, 200)
    lo, hi = qr._robust_limits(np.r_[v, 22.0], log=False)
    assert v.max() < hi < 4 and lo < v.min()  # the bulk inside, the 22-sample lag not
    lo, hi = qr._robust_limits(v, log=False)
    assert lo < v.min() and hi > v.max()  # nothing is cut without an outlier
    pos = rng.uniform(0.6, 2.0, 200)
    lo, hi = qr._robust_limits(np.r_[pos, 8.5], log=True)
    assert pos.max() < hi < 5 and 0 < lo < pos.min()


def test_heatmap_colour_scale_is_log_or_clipped():
    from matplotlib.colors import LogNorm

    norm, extend, how = qr._colour_norm(np.array([0.12, 0.19, 0.35, 1.4, 2.9, 5.2, 8.4, 22.0]))
    assert how == "log" and isinstance(norm, LogNorm) and extend == "neither"
    vals = np.r_[np.linspace(60, 99, 19), 10.0]
    norm, extend, how = qr._colour_norm(vals)
    assert how == "clipped" and extend in ("min", "both")
    assert norm.vmin > 10 and norm.vmin >= np.percentile(vals, 5) - 1e-9
    norm, extend, how = qr._colour_norm(np.array([-0.5, 0.0, 0.5, 1.0]))
    assert how in ("linear", "clipped")  # signed values: never a log scale


def test_pareto_draws_outliers_on_the_edge(tmp_path):
    rows = [_row("PDES", lag, 80 + lag, 0.8 + 0.1 * lag, 0.9 + 0.1 * lag)
            for lag in np.linspace(-1, 1, 30)]
    rows = [dict(r, condition="c") for r in rows]
    assert qr.pareto(rows, True, tmp_path / "a.png") == 0
    out = rows + [dict(_row("1€", 22.0, 95, 8.4, 8.5), condition="c")]
    # the 22-sample lag is beyond the lag axis of all three lag panels; its deviation and
    # error are beyond their axes too, so it sits on an edge in every panel
    assert qr.pareto(out, True, tmp_path / "b.png") == 4
    assert (tmp_path / "b.png").read_bytes()[:4] == b"\x89PNG"


def test_spectra_leave_out_the_empty_interval_column(tmp_path):
    import struct
    from types import SimpleNamespace

    from qfilter import fir_design as qd
    from qfilter import streams as qst

    rng = np.random.default_rng(2)
    n = 600
    q = Rotation.from_rotvec(rng.normal(scale=0.01, size=(n, 3))).as_quat()[:, [3, 0, 1, 2]]
    uniform = (np.arange(n) * 16_666_667).astype(np.int64)
    jitter = np.cumsum(rng.integers(25_000_000, 40_000_000, n)).astype(np.int64)
    des = SimpleNamespace(segment=128, mean_interval=False)

    def width(path):
        return struct.unpack(">I", path.read_bytes()[16:20])[0]

    a, b = tmp_path / "uniform.png", tmp_path / "jitter.png"
    qd.plot_spectra(des, [qst.Stream(uniform, q, "m")], [qst.Stream(uniform, q, "s")], a)
    qd.plot_spectra(des, [qst.Stream(jitter, q, "m")], [qst.Stream(jitter, q, "s")], b)
    assert width(a) < 0.6 * width(b)  # one column of panels instead of two
