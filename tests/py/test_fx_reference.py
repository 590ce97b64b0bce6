# SPDX-License-Identifier: MIT
"""The fixed-point chain (qf_fx_chain, binding.FxChain) against the float64
reference (qfilter.reference.run, same settings text) over every bundled
capture and every CSV of the shared datasets. Target of issue 8: the
largest angular deviation of every fixed-point filter <= 0.01 degree;
statuses identical. Run with -s for the table (per filter: largest
deviation over the bundled captures and over the datasets)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, SHARED
from qfilter import binding as qb
from qfilter import golden as gd
from qfilter import reference as ref

MAX_DEG = 0.01

# qf-tune's shape, as the profiling firmware's adaptive_fit rows
# (port/cortex-m/filters.c)
ADAPTIVE_FIT = (
    "adaptive knots=0.2,0.6,1.5,4 "
    "weights0=0.1125,0.105,0.0975,0.09,0.0825,0.075,0.0675,0.06,0.0525,0.045,0.0375,0.03,"
    "0.0225,0.015,0.0075 "
    "weights1=0.0875,0.08167,0.07583,0.07,0.06417,0.05833,0.0525,0.04667,0.04083,0.035,"
    "0.02917,0.02333,0.0175,0.01167,0.005833 "
    "weights2=0.05,0.04667,0.04333,0.04,0.03667,0.03333,0.03,0.02667,0.02333,0.02,0.01667,"
    "0.01333,0.01,0.006667,0.003333 "
    "weights3=0.01875,0.0175,0.01625,0.015,0.01375,0.0125,0.01125,0.01,0.00875,0.0075,"
    "0.00625,0.005,0.00375,0.0025,0.00125 "
    "speed_window=4 speed_lag=1")

# every fixed-point family, the predictor after the guard alone and after
# both FIRs, the firmware's profiled settings, asymmetric and causal kernels, both DES
# interpolations, both Kalman models, the 1€ filter (defaults; and another cutoff
# trade-off with the predictor)
SETTINGS = {
    "none": "none",
    "none_pred": "none predict=2 trace=4 trace_weights=uniform",
    "spfir": "spfir",
    "spfir5_pred": "spfir kernel=1,4,6,4,1 predict=2 trace=5",
    "spfir_asym_pred": "spfir asymmetric=4 predict=1 trace=5",
    "spfir_causal": "spfir kernel=1,2,3,4 future=0",
    "epfir5": "epfir kernel=1,4,6,4,1",
    "epfir_asym_pred": "epfir kernel=1,6,15,20,15 future=1 predict=1 trace=5",
    "des": "des alpha=0.3 tau=1",
    "sdes": "des alpha=0.5 tau=1.5 interp=slerp",
    "edes": "des alpha=0.5 tau=1.5 interp=lerp",
    "kalman_cv": "kalman model=cv process=0.001 measure=0.1",
    "kalman_ca": "kalman model=ca process=0.0001 measure=0.01 tau=1.5",
    "oneeuro": "oneeuro",
    "oneeuro_pred": "oneeuro min_cutoff=0.5 beta=3 d_cutoff=2 beta_position=50 predict=2 trace=5",
    # alpha = 0.0026 at rest (120 Hz): q̂ integrates its rounding over ~400
    # samples (with beta = 0 fast motion drives the lag to 180 degrees, where
    # the short arc flips and the float builds diverge from float64 as well)
    "oneeuro_slow": "oneeuro min_cutoff=0.05 beta=30 d_cutoff=2 beta_position=500",
    # the adaptive filter in its incremental form (the one with a fixed-point
    # build): the generator's defaults, qf-tune's shape (4 knots x 15
    # offsets, int32 tangent sums), a look-ahead of 12 (sum |B| > 9.9: int64
    # sums) and one with the predictor
    "adaptive_inc": "adaptive form=incremental",
    "adaptive_fit_inc": ADAPTIVE_FIT + " form=incremental",
    "adaptive_inc_ahead12": "adaptive form=incremental ahead=12 speed_lo=0.5 speed_hi=3",
    "adaptive_inc_pred": "adaptive form=incremental slow_ramp=10 fast_ramp=4 predict=2 trace=5",
}


def _sources():
    bundled = sorted((ROOT / "captures").glob("*.pss"))
    datasets = sorted(Path(SHARED, "datasets").rglob("*.csv"))
    return bundled, datasets


_BUNDLED, _DATASETS = _sources()
_CAPTURES = {}
_RESULTS = {}


def _capture(path):
    if path not in _CAPTURES:
        _CAPTURES[path] = gd.read_capture(path)
    return _CAPTURES[path]


def _deviation(text, path):
    cap = _capture(path)
    st_r, q_r, p_r = ref.run(text, cap.t_ns, cap.q, cap.p)
    st_f, q_f, p_f = qb.FxChain(text).run(cap.t_ns, cap.q, cap.p)
    mismatches = int(np.sum(st_r != st_f))
    deg = float(np.max(ref.angle_deg(q_r, q_f))) if len(q_r) else 0.0
    pos = float(np.max(np.abs(p_r - p_f))) if cap.p is not None and len(p_r) else 0.0
    return deg, mismatches, pos


def test_sources_present():
    assert _BUNDLED, "no bundled captures"
    assert _DATASETS, f"no datasets under {SHARED}"


@pytest.mark.parametrize("name", list(SETTINGS))
def test_fixed_point_matches_reference(name):
    text = SETTINGS[name]
    row = {}
    for label, files in (("bundled", _BUNDLED), ("datasets", _DATASETS)):
        worst, worst_src, mism, pos = 0.0, "", 0, 0.0
        for path in files:
            deg, m, dp = _deviation(text, path)
            if deg >= worst:
                worst, worst_src = deg, path.name
            mism += m
            pos = max(pos, dp)
        row[label] = (worst, worst_src, mism, pos)
        assert mism == 0, f"{name}: {mism} statuses differ from the reference ({label})"
        assert worst <= MAX_DEG, f"{name}: {worst:.3g} deg on {worst_src} ({label})"
        assert pos <= 1e-4, f"{name}: position off by {pos:.3g} m ({label})"
    _RESULTS[name] = row
    print(f"\n{name:<16} bundled {row['bundled'][0]:.2e} deg  datasets {row['datasets'][0]:.2e} deg"
          f" ({row['datasets'][1]})  max |dp| {max(row['bundled'][3], row['datasets'][3]):.1e} m")


def test_family_without_fixed_point_build():
    """The adaptive filter's direct form (the float default) has no
    fixed-point build; its incremental form has (SETTINGS above)."""
    with pytest.raises(qb.QfError):
        qb.FxChain("adaptive")
    with pytest.raises(qb.QfError):
        qb.FxChain("adaptive form=direct")
    qb.FxChain("adaptive form=incremental")


def test_fixed_point_kernels_through_the_binding():
    """log/exp/mul of the binding's fixed-point kernels against SciPy's
    rotations (an oracle nobody here wrote)."""
    from scipy.spatial.transform import Rotation as R

    rng = np.random.default_rng(8)
    rots = R.random(200, random_state=rng)
    for i in range(0, 200, 2):
        a, b = rots[i], rots[i + 1]
        qa = np.roll(a.as_quat(), 1)  # scalar first
        qb_ = np.roll(b.as_quat(), 1)
        m = qb.lib.qf_fx_quat_mul(qb.fx_quat(qa), qb.fx_quat(qb_)).to_np()
        want = np.roll((a * b).as_quat(), 1)
        assert min(np.abs(m - want).max(), np.abs(m + want).max()) < 4e-9
        v = qb.lib.qf_fx_quat_log(qb.fx_quat(qa)).to_np()
        rv = a.as_rotvec() / 2.0  # half-angle vector, angle <= pi
        assert np.abs(v - rv).max() < 2e-8
        e = qb.lib.qf_fx_quat_exp(qb.fx_vec3(rv)).to_np()
        assert min(np.abs(e - qa).max(), np.abs(e + qa).max()) < 2e-8


def _one_euro_authors(x, t_ns, mincutoff, beta, dcutoff):
    """The authors' reference package (PyPI OneEuroFilter, float64)."""
    from OneEuroFilter import OneEuroFilter

    f = OneEuroFilter(freq=120.0, mincutoff=mincutoff, beta=beta, dcutoff=dcutoff)
    return np.array([f(float(v), float(t) * 1e-9) for v, t in zip(x, t_ns)])


@pytest.mark.parametrize("beta", [0.0, 0.5, 30.0])
def test_fixed_point_oneeuro_against_authors_package(beta):
    """The fixed-point 1€ filter against the authors' package (an oracle
    nobody here wrote): a rotation about a fixed axis is exactly the scalar
    1€ filter on the angle (docs/filters.md), and a position along x is the
    scalar filter on x. 120 Hz with ±1 ms jitter, from t = 1 s (the package
    takes t = 0 as "no timestamp")."""
    rng = np.random.default_rng(81)
    n = 1200
    t_s = 1.0 + np.arange(n) / 120.0 + rng.uniform(-1e-3, 1e-3, n)
    t_ns = np.round(t_s * 1e9).astype(np.int64)
    s = np.arange(n) / 120.0
    x = 0.4 * np.sin(1.3 * s) + 0.2 * np.sin(5.0 * s) * (s > 2) + 0.01 * rng.normal(size=n)
    theta = 3.0 * x
    axis = np.array([0.3, -0.5, 0.81])
    axis /= np.linalg.norm(axis)
    q = np.concatenate([np.cos(theta / 2)[:, None], np.sin(theta / 2)[:, None] * axis], axis=1)
    p = np.stack([x, np.zeros(n), np.zeros(n)], axis=1)
    st, qo, po = qb.FxChain(f"oneeuro min_cutoff=1 beta={beta} d_cutoff=1 "
                            f"beta_position={beta}").run(t_ns, q, p)
    assert all(qb.STATUS[k] == "ok" for k in st)
    along = qo[:, 1:] @ axis
    theta_out = 2.0 * np.arctan2(along, qo[:, 0])
    err_angle = np.max(np.abs(theta_out - _one_euro_authors(theta, t_ns, 1.0, beta, 1.0)))
    err_pos = np.max(np.abs(po[:, 0] - _one_euro_authors(x, t_ns, 1.0, beta, 1.0)))
    print(f"\nfixed-point oneeuro beta={beta}: angle {err_angle:.2e} rad, position {err_pos:.2e} m")
    # angle: the float32 output rounding (6e-8 relative) and the
    # fixed-point steps (~1e-8 rad each, damped); measured <= 1.2e-7 rad.
    # Positions: p̂ is kept in Q11.20 (ulp 9.5e-7 m) and rounded every step;
    # with e <- (1 - alpha) e + u, u uniform in ±0.5 ulp and alpha ~ 0.05
    # (1 Hz at 120 Hz) the error has sigma ~ 0.9 ulp, about 3 ulp at most
    # over 1200 samples: measured <= 2.9e-6 m (a floored product, biased by
    # half an ulp per step, gave 1.2e-5 m)
    assert err_angle < 5e-7, err_angle
    assert err_pos < 4e-6, err_pos
