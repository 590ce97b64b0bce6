# SPDX-License-Identifier: MIT
"""The C Kalman filter (one shared 2x2 / 3x3 covariance, src/kalman.c) against
filterpy's KalmanFilter with the FULL 8- and 12-state matrices of thesis
eq. 4.4-4.6: F as eq. 4.4 prints it, H = [I4 0 (0)], Q = process*I,
R = measure*I, P0 = measure*I, x0 = (z0, 0, ...), predict()+update(z) per later
sample, output normalise(H x) (or the model's tau-step prediction).

The input is a real head trajectory (OptiTrack, 120 Hz) with extra noise and
random sign flips, so the guard's normalisation and sign continuity are
exercised too; the oracle does both itself in float64."""
from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from conftest import ROOT, SHARED
from qfilter import binding as qb
from qfilter import quat as Q

# /work/shared seen from the main checkout (ROOT/../shared) or from a
# worktree one level deeper (ROOT/../../shared)
DATASETS = next(
    (d for d in (SHARED / "datasets", ROOT.parents[1] / "shared" / "datasets") if d.is_dir()),
    SHARED / "datasets",
)
VR_FILE = DATASETS / "vr_head_trajectory" / "optitrack_head_vr_gameplay_example0.csv"
N = 3000


@pytest.fixture(scope="module")
def noisy_motion():
    d = np.genfromtxt(VR_FILE, delimiter=",", names=True, max_rows=N)
    rng = np.random.default_rng(7)
    q = np.stack([d["qw"], d["qx"], d["qy"], d["qz"]], axis=1)
    q = q + rng.normal(0, 0.002, q.shape)  # about 0.2 degrees of extra noise
    q *= rng.uniform(0.99, 1.01, (N, 1))  # slightly off unit, within the guard's 5 %
    q[rng.random(N) < 0.1] *= -1  # antipodal representatives
    p = np.stack([d["px"], d["py"], d["pz"]], axis=1) + rng.normal(0, 1e-3, (N, 3))
    t_ns = np.round(d["t"] * 1e9).astype(np.int64)
    # the C filter sees float32 values: give the oracle exactly those
    return t_ns, q.astype(np.float32).astype(np.float64), p.astype(np.float32).astype(np.float64)


def guard_like(q: np.ndarray) -> np.ndarray:
    """What the guard hands the filter: unit length, sign-aligned to the previous."""
    z = q / np.linalg.norm(q, axis=1, keepdims=True)
    for i in range(1, len(z)):
        if np.dot(z[i - 1], z[i]) < 0:
            z[i] = -z[i]
    return z


def full_filter(dim: int, model: str, process: float, measure: float) -> KalmanFilter:
    """filterpy filter for dim components with the eq. 4.4 transition."""
    order = 2 if model == "cv" else 3
    n = order * dim
    kf = KalmanFilter(dim_x=n, dim_z=dim)
    F = np.eye(n)
    for blk in range(order - 1):  # q <- q + v, v <- v + a (eq. 4.4, no 1/2)
        F[blk * dim:(blk + 1) * dim, (blk + 1) * dim:(blk + 2) * dim] = np.eye(dim)
    kf.F = F
    kf.H = np.hstack([np.eye(dim), np.zeros((dim, n - dim))])
    kf.Q = process * np.eye(n)
    kf.R = measure * np.eye(dim)
    kf.P = measure * np.eye(n)
    return kf


def oracle(z: np.ndarray, model: str, process: float, measure: float, tau: float) -> np.ndarray:
    dim = z.shape[1]
    kf = full_filter(dim, model, process, measure)
    kf.x = np.concatenate([z[0], np.zeros(kf.dim_x - dim)]).reshape(-1, 1)
    w = np.zeros(kf.dim_x)
    w[:dim] = 1  # rows of the tau-step prediction: x_q + tau x_v + tau(tau-1)/2 x_a
    out = np.empty_like(z)
    for i in range(len(z)):
        if i > 0:
            kf.predict()
            kf.update(z[i].reshape(-1, 1))
        x = kf.x.ravel()
        pred = x[:dim] + tau * x[dim:2 * dim]
        if model == "ca":
            pred = pred + 0.5 * tau * (tau - 1) * x[2 * dim:3 * dim]
        out[i] = pred
    return out


CASES = [
    ("cv", 1e-3, 1e-1, 0.0),
    ("ca", 1e-3, 1e-1, 0.0),
    ("cv", 3e-4, 1.0, 2.0),
    ("ca", 2e-2, 1e-2, 1.5),
]


@pytest.mark.parametrize("model,process,measure,tau", CASES)
def test_shared_covariance_equals_full_filterpy(noisy_motion, model, process, measure, tau):
    t_ns, q, _ = noisy_motion
    ch = qb.Chain(f"kalman model={model} process={process} measure={measure} tau={tau}")
    st, q_c, _ = ch.run(t_ns, q)
    assert set(qb.STATUS[s] for s in st) == {"ok"}
    ref = oracle(guard_like(q), model, process, measure, tau)
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    err = Q.angle(q_c, ref)
    print(f"{model} Q={process} R={measure} tau={tau}: max {err.max():.3g} rad, "
          f"rms {np.sqrt(np.mean(err**2)):.3g} rad over {N} samples")
    # float32 against float64: measured 4.1e-7 rad at most (the full rotation angle)
    assert err.max() < 1e-6
    # and the comparison is not vacuous: the filter really changes the signal
    assert Q.angle(q_c, guard_like(q)).max() > 1e-3


@pytest.mark.parametrize("model,process,measure,tau", CASES[:2] + CASES[3:])
def test_positions_equal_full_filterpy(noisy_motion, model, process, measure, tau):
    t_ns, q, p = noisy_motion
    ch = qb.Chain(f"kalman model={model} process={process} measure={measure} tau={tau}")
    _, _, p_c = ch.run(t_ns, q, p)
    ref = oracle(p, model, process, measure, tau)
    err = np.abs(p_c - ref).max()
    scale = np.abs(p).max()
    print(f"{model} positions: max |dp| {err:.3g} m (|p| up to {scale:.2f} m)")
    assert err < 1e-6 * scale
    assert np.abs(p_c - p).max() > 1e-4
