# SPDX-License-Identifier: MIT
"""Predictive double exponential smoothing (src/des.c) against an independent
float64 implementation of docs/filters.md (numpy, slerp by SciPy's Rotation),
and the thesis §5.2.2 claim that the Euclidean approximation (EDES: lerp and
renormalise) differs from the spherical form (SDES: slerp) by far less than a
degree on real motion."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import ROOT, SHARED
from qfilter import binding as qb
from qfilter import quat as Q

DATASETS = next(
    (d for d in (SHARED / "datasets", ROOT.parents[1] / "shared" / "datasets") if d.is_dir()),
    SHARED / "datasets",
)
FILES = {
    "vr_head": DATASETS / "vr_head_trajectory" / "optitrack_head_vr_gameplay_example0.csv",
    # BROAD: hand-held, 2 s rest then fast rotation (median ~290 deg/s at 286 Hz)
    "broad_fast": DATASETS / "broad" / "broad_07_fast_rotation_B_motion_onset.csv",
}


def load(name: str):
    d = np.genfromtxt(FILES[name], delimiter=",", names=True)
    q = np.stack([d["qw"], d["qx"], d["qy"], d["qz"]], axis=1)
    keep = ~np.isnan(q).any(axis=1)
    # the C filter sees float32: give the reference exactly those values
    return np.round(d["t"][keep] * 1e9).astype(np.int64), q[keep].astype(np.float32).astype(np.float64)


@pytest.fixture(scope="module")
def data():
    return {name: load(name) for name in FILES}


def reference_des(q: np.ndarray, alpha: float, tau: float, interp: str) -> np.ndarray:
    """docs/filters.md, float64, written from the formulas (no code shared with C)."""
    z = q / np.linalg.norm(q, axis=1, keepdims=True)
    for i in range(1, len(z)):  # sign continuity, as the guard does
        if np.dot(z[i - 1], z[i]) < 0:
            z[i] = -z[i]
    S = np.empty_like(z)
    S2 = np.empty_like(z)
    S[0] = S2[0] = z[0]
    for i in range(1, len(z)):
        S[i] = alpha * z[i] + (1 - alpha) * S[i - 1]
        S2[i] = alpha * S[i] + (1 - alpha) * S2[i - 1]
    k = alpha / (1 - alpha)
    lo, hi = np.floor(tau), np.ceil(tau)
    rho = tau - lo

    def pred(h):
        v = (2 + h * k) * S - (1 + h * k) * S2
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    q_lo, q_hi = pred(lo), pred(hi)
    if interp == "lerp":
        m = (1 - rho) * q_lo + rho * q_hi
        return m / np.linalg.norm(m, axis=1, keepdims=True)
    # slerp q_lo exp(rho log(q_lo^-1 q_hi)) on rotations (scalar-last in SciPy)
    r_lo = Rotation.from_quat(q_lo[:, [1, 2, 3, 0]])
    r_hi = Rotation.from_quat(q_hi[:, [1, 2, 3, 0]])
    rel = (r_lo.inv() * r_hi).as_rotvec()
    out = (r_lo * Rotation.from_rotvec(rho * rel)).as_quat()
    return out[:, [3, 0, 1, 2]]


def run_c(t_ns, q, alpha, tau, interp):
    st, out, _ = qb.Chain(f"des alpha={alpha} tau={tau} interp={interp}").run(t_ns, q)
    assert set(qb.STATUS[s] for s in st) == {"ok"}  # no guard event in these files
    return out


@pytest.mark.parametrize("name", list(FILES))
@pytest.mark.parametrize(
    "alpha,tau,interp",
    [(0.3, 1.0, "slerp"), (0.1, 2.5, "slerp"), (0.4, 0.5, "lerp"), (0.2, 3.0, "lerp"), (0.25, 1.75, "slerp")],
)
def test_c_equals_float64_reference(data, name, alpha, tau, interp):
    t_ns, q = data[name]
    err = Q.angle(run_c(t_ns, q, alpha, tau, interp), reference_des(q, alpha, tau, interp))
    print(f"{name} alpha={alpha} tau={tau} {interp}: max {err.max():.3g} rad")
    assert err.max() < 1e-5


def test_start_sample_and_prediction_ahead():
    """tau predicts ahead: on a constant-rate rotation the output leads the input by tau samples."""
    n, rate = 400, 0.01
    ang = rate * np.arange(n)
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14)
    q = np.hstack([np.cos(ang / 2)[:, None], np.sin(ang / 2)[:, None] * axis])
    t_ns = np.arange(n, dtype=np.int64) * 8_333_333
    for tau in (0.0, 1.0, 2.5):
        out = run_c(t_ns, q, 0.3, tau, "slerp")
        np.testing.assert_allclose(out[0], q[0], atol=1e-7)  # S = S' = q_s
        lead = 2 * np.arctan2(np.linalg.norm(out[-1, 1:]), out[-1, 0]) - ang[-1]
        assert abs(lead - rate * tau) < 1e-4


@pytest.mark.parametrize("name", list(FILES))
def test_thesis_sdes_edes_differ_by_far_less_than_a_degree(data, name):
    """Thesis §5.2.2: replacing slerp by lerp + renormalisation is a negligible
    approximation (the thesis reports an RMS increase below 3e-15 degrees on
    its data). Checked over its parameter grid, alpha 0.1..0.4 and tau in
    [0, 3], with fractions 0.25 and 0.75 (at rho = 0.5 lerp and slerp agree
    exactly by symmetry, so those would prove nothing)."""
    t_ns, q = data[name]
    worst_c = worst_ref = 0.0
    for alpha in (0.1, 0.2, 0.3, 0.4):
        for tau in (0.25, 1.75, 2.25):
            d = Q.angle(run_c(t_ns, q, alpha, tau, "slerp"), run_c(t_ns, q, alpha, tau, "lerp"))
            ref = Q.angle(reference_des(q, alpha, tau, "slerp"), reference_des(q, alpha, tau, "lerp"))
            worst_c = max(worst_c, np.degrees(d.max()))
            worst_ref = max(worst_ref, np.degrees(ref.max()))
    print(f"{name}: max |SDES - EDES| = {worst_ref:.3g} deg (float64), {worst_c:.3g} deg (C, float32)")
    assert 0 < worst_ref < 0.01  # "far less than a degree", and not identical
    assert worst_c < 0.01
