# SPDX-License-Identifier: MIT
"""Thesis identities of the FIR filters (ch. 3, §4.3), checked through the
binding against float64 numpy/SciPy written here from the equations, not from
the C code (the quaternion maths is qfilter.quat, itself tested against SciPy's
Rotation in test_quat.py)."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation as Rot

from qfilter import binding as qb
from qfilter import quat as Q

MS = 1_000_000


def angle(a: Rot, b: Rot) -> np.ndarray:
    return (a.inv() * b).magnitude()


def smooth_rotations(n, seed, step=0.02):
    """Random smooth motion: a low-pass random angular velocity, integrated."""
    rng = np.random.default_rng(seed)
    w = np.zeros(3)
    r = Rot.from_rotvec(rng.normal(size=3))
    out = []
    for _ in range(n):
        w = 0.9 * w + 0.1 * rng.normal(scale=step, size=3)
        r = r * Rot.from_rotvec(w)
        out.append(r)
    return Rot.concatenate(out)


def run(settings, rots, positions=None):
    ch = qb.Chain(settings)
    t = (np.arange(len(rots)) + 1) * MS
    return ch.run(t, Q.from_rotation(rots), positions)


def lee_shin_absolute(q, kernel, future):
    """Eq. 3.4 and 3.8: p_{k+1} = p_k + log(q_k^-1 q_{k+1}) over the whole
    (sign-aligned) sequence, H_c = q_c exp(sum_m a_m (p_{c+m} - p_c)), with the
    samples before the first held at it; output i is for centre c = i - R."""
    a = np.asarray(kernel, dtype=np.float64)
    a = a / a.sum()
    n = len(a)
    L = n - 1 - future
    pad = np.concatenate([np.repeat(q[:1], n, axis=0), q])
    for i in range(1, len(pad)):  # sign continuity, as the guard does
        if np.dot(pad[i - 1], pad[i]) < 0:
            pad[i] = -pad[i]
    p = np.concatenate([np.zeros((1, 3)), np.cumsum(Q.log(Q.between(pad[:-1], pad[1:])), axis=0)])
    out = []
    for i in range(len(q)):
        c = n + i - future  # index of the centre in pad
        gain = (a[:, None] * (p[c - L:c + future + 1] - p[c])).sum(axis=0)
        out.append(Q.mul(pad[c], Q.exp(gain)))
    return np.array(out)


@pytest.mark.parametrize("kernel,future", [
    ("1,4,6,4,1", -1), ("1,6,15,20,15", 1), ("1,2,1", -1), ("9,12,14,12,9", -1),
    ("1,1,1,1", -1), ("1,3,3,1,0.5,2", 0)])
def test_b_mask_equals_absolute_form(kernel, future):
    rots = smooth_rotations(300, seed=len(kernel) + future)
    taps = [float(v) for v in kernel.split(",")]
    r = (len(taps) - 1) // 2 if future == -1 else future
    st, q, _ = run(f"spfir kernel={kernel} future={future}", rots)
    want = lee_shin_absolute(Q.from_rotation(rots), taps, r)
    err = angle(Q.to_rotation(q), Q.to_rotation(want))
    assert err.max() < 1e-6
    assert [qb.STATUS[s] for s in st[:len(taps) - 1]] == ["warmup"] * (len(taps) - 1)
    assert set(qb.STATUS[s] for s in st[len(taps) - 1:]) == {"ok"}


@pytest.mark.parametrize("settings,delay", [
    ("spfir", 2), ("spfir binomial=2", 1), ("spfir kernel=1,1,1,1,1,1,1", 3),
    ("spfir binomial=8", 4)])
def test_symmetric_kernel_passes_constant_velocity(settings, delay):
    axis = np.array([0.2, -0.7, 0.4])
    rots = Rot.from_rotvec(np.outer(0.04 * np.arange(120), axis / np.linalg.norm(axis)))
    rots = Rot.from_rotvec([0.3, 0.1, -2.0]) * rots
    _, q, _ = run(settings, rots)
    n = 2 * delay + 1
    err = angle(Q.to_rotation(q[n - 1:]), rots[n - 1 - delay:len(rots) - delay])
    assert err.max() < 2e-6


@pytest.mark.parametrize("settings", ["spfir", "spfir asymmetric=4", "epfir",
                                      "spfir kernel=0.5,-0.25,1,0.5 future=1"])
def test_coordinate_invariance(settings):
    rots = smooth_rotations(200, seed=3)
    g = Rot.from_rotvec([1.1, -0.4, 2.2])
    _, q_plain, _ = run(settings, rots)
    _, q_moved, _ = run(settings, g * rots)
    err = angle(g * Q.to_rotation(q_plain), Q.to_rotation(q_moved))
    assert err.max() < 2e-6


def test_epfir_close_to_spfir_on_small_steps():
    rots = smooth_rotations(400, seed=9, step=0.01)
    for kernel in ["binomial=4", "asymmetric=4", "kernel=1,2,3,2,1"]:
        _, qs, _ = run(f"spfir {kernel}", rots)
        _, qe, _ = run(f"epfir {kernel}", rots)
        err = np.degrees(angle(Q.to_rotation(qs), Q.to_rotation(qe)))
        assert err.max() < 0.01  # "far less than 0.1 degree"
        assert err.max() > 0  # they are different filters


def test_bad_settings_raise():
    for s in ["spfir kernel=1,-1", "spfir future=5", "spfir kernel=1,2 future=2",
              "spfir asymmetric=3", "epfir binomial=40", "spfir kernel=", "spfir taps=3"]:
        with pytest.raises(qb.QfError):
            qb.Chain(s)


def test_positions_through_kernel():
    rots = smooth_rotations(50, seed=1)
    rng = np.random.default_rng(4)
    pos = np.cumsum(rng.normal(size=(50, 3)), axis=0)
    _, _, p = run("spfir kernel=1,2,3,4", rots, pos)  # L = 2, R = 1
    a = np.array([1, 2, 3, 4]) / 10
    pad = np.concatenate([np.repeat(pos[:1], 3, axis=0), pos])
    want = np.array([a @ pad[i:i + 4] for i in range(50)])
    np.testing.assert_allclose(p, want, atol=2e-5)


# ---- the velocity-extrapolation predictor (§4.3.2) --------------------------

def constant_velocity(n, rate=0.03):
    axis = np.array([0.5, 0.5, -0.7])
    return Rot.from_rotvec(np.outer(rate * np.arange(n), axis / np.linalg.norm(axis)))


@pytest.mark.parametrize("weights", ["binomial", "uniform"])
def test_predict_compensates_delay(weights):
    rots = constant_velocity(60)
    st, q, _ = run(f"spfir predict=2 trace=5 trace_weights={weights}", rots)
    err = angle(Q.to_rotation(q[10:]), rots[10:])
    assert err.max() < 2e-6
    # warm-up: W = 5 of the smoother, n + 1 = 6 samples of the predictor
    # (the 6th sample completes it)
    assert [qb.STATUS[s] for s in st[:6]] == ["warmup"] * 5 + ["ok"]


def weighted_prediction(f, w, tau):
    """f_i exp(tau sum_k w_k v_{i-n+1+k}), v_j = log(f_{j-1}^-1 f_j), zeros
    before the start (docs/filters.md)."""
    n = len(w)
    v = np.concatenate([np.zeros((n, 3)), Q.log(Q.between(f[:-1], f[1:]))])
    out = [f[0]]
    for i in range(1, len(f)):
        vbar = w @ v[i:i + n]
        out.append(Q.mul(f[i], Q.exp(tau * vbar)))
    return np.array(out)


def test_predict_weights_binomial_vs_uniform():
    rots = smooth_rotations(120, seed=21, step=0.03)
    _, filtered, _ = run("spfir", rots)
    n = 5
    binom = np.array([1, 4, 6, 4, 1]) / 16
    unif = np.full(n, 1 / n)
    _, qb_, _ = run(f"spfir predict=1.5 trace={n} trace_weights=binomial", rots)
    _, qu, _ = run(f"spfir predict=1.5 trace={n} trace_weights=uniform", rots)
    eb = angle(Q.to_rotation(qb_), Q.to_rotation(weighted_prediction(filtered, binom, 1.5)))
    eu = angle(Q.to_rotation(qu), Q.to_rotation(weighted_prediction(filtered, unif, 1.5)))
    assert eb.max() < 2e-6 and eu.max() < 2e-6
    assert angle(Q.to_rotation(qb_), Q.to_rotation(qu)).max() > 1e-4  # the weights matter


def test_predict_peek_equals_step():
    rots = smooth_rotations(40, seed=5)
    t = (np.arange(40) + 1) * MS
    for tau in [0.0, 0.7, 2.0, 5.5]:
        stepper = qb.Chain(f"epfir predict={tau} trace=3")
        probe = qb.Chain("epfir predict=0 trace=3")
        for i, q in enumerate(Q.from_rotation(rots)):
            _, q_step, _ = stepper.step(t[i], q, (i * 0.01, 0, 1))
            probe.step(t[i], q, (i * 0.01, 0, 1))
            st, q_peek, p_peek = probe.peek(tau)
            assert qb.STATUS[st] == "ok"
            assert angle(Q.to_rotation(q_step), Q.to_rotation(q_peek)) < 1e-6
    assert qb.STATUS[qb.Chain("spfir").peek(1.0)[0]] == "err_param"


def test_predict_restart_on_reset():
    rots = constant_velocity(30)
    ch = qb.Chain("spfir predict=2 trace=3")
    t = (np.arange(30) + 1) * MS
    q = Q.from_rotation(rots)
    for i in range(20):
        ch.step(t[i], q[i])
    st, out, _ = ch.step(t[19] + 300 * MS, q[20])  # gap: filter and predictor restart
    assert qb.STATUS[st] == "reset_gap"
    assert angle(Q.to_rotation(out), rots[20]) < 1e-6
