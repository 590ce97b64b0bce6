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
    with pytest.raises(qb.QfError):
        qb.FxChain("adaptive")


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
