# SPDX-License-Identifier: MIT
"""The 1€ filter against the reference implementation by its authors (PyPI
`OneEuroFilter` 0.2.x, Casiez & Roussel, OneEuroFilter/OneEuroFilter.py).

What the package does (read from its source) and how it maps to ours:
  alpha(cutoff) = 1 / (1 + tau/te), tau = 1/(2π cutoff), te = 1/freq — the
    same as docs/filters.md's 1/(1 + 1/(2π f dt));
  dx = (x - x̂_prev) * freq, x̂_prev = lastFilteredValue(), i.e. the derivative
    from the previous FILTERED value (as ours), 0 on the first sample;
  edx low-passed with alpha(dcutoff), starting at the first dx (= 0): our
    ω̂ = 0 start; cutoff = mincutoff + beta |edx|; x̂ = alpha x + (1-alpha) x̂.
  freq = 1/(t - t_prev) only `if self.__lasttime and timestamp and
    timestamp > self.__lasttime`: a timestamp of exactly 0.0 counts as
    "none" (so the streams here start at t = 1 s), and a repeated or
    backward timestamp silently keeps the old rate (where qfilter rejects
    the sample). The package works in float64, qfilter in float32.
"""
import numpy as np
import pytest
from OneEuroFilter import OneEuroFilter
from scipy.spatial.transform import Rotation as R

from conftest import SHARED
from qfilter import binding as qb

RATE = 120.0


def _timestamps(n, seed):
    """120 Hz with ±1 ms jitter, from t = 1 s, integer ns."""
    rng = np.random.default_rng(seed)
    t = 1.0 + np.arange(n) / RATE + rng.uniform(-1e-3, 1e-3, n)
    return np.round(t * 1e9).astype(np.int64)


def _reference(x, t_ns, mincutoff, beta, dcutoff):
    f = OneEuroFilter(freq=RATE, mincutoff=mincutoff, beta=beta, dcutoff=dcutoff)
    return np.array([f(float(v), float(t) * 1e-9) for v, t in zip(x, t_ns)])


def _signal(n, seed):
    """Smooth motion with fast and slow phases plus white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    return 0.4 * np.sin(1.3 * t) + 0.2 * np.sin(5.0 * t) * (t > 2) + 0.01 * rng.normal(size=n)


@pytest.mark.parametrize("beta", [0.0, 0.7, 5.0])
def test_position_path_matches_reference(beta):
    n = 1200
    t_ns = _timestamps(n, 1)
    x = _signal(n, 2)
    settings = f"oneeuro min_cutoff=1.3 beta_position={beta} d_cutoff=0.8"
    st, _, p = qb.Chain(settings).run(t_ns, np.tile([1.0, 0, 0, 0], (n, 1)),
                                      np.stack([x, np.zeros(n), np.zeros(n)], axis=1))
    assert all(qb.STATUS[s] == "ok" for s in st)
    ref = _reference(x, t_ns, 1.3, beta, 0.8)
    err = np.max(np.abs(p[:, 0] - ref))
    # float32 state and inputs (|x| < 1, eps 6e-8) against float64, measured
    # 1.5e-7: the recursion is a contraction, rounding stays at a few ulps
    assert err < 5e-7, err
    assert np.all(p[:, 1:] == 0.0)
    # the filter does something: the output is not the input
    assert np.max(np.abs(ref - x)) > 1e-2


@pytest.mark.parametrize("beta", [0.0, 0.5, 30.0])
def test_fixed_axis_rotation_is_scalar_filter_on_angle(beta):
    """For q = (cos θ/2, sin θ/2 n) with fixed n: 2 log(q̂⁻¹ q) = (θ − θ̂) n, so
    ω is (θ − θ̂)/dt along n, |ω̂| = |edx|, and the slerp moves θ̂ by
    alpha (θ − θ̂): exactly the scalar 1€ filter on θ."""
    n = 1200
    t_ns = _timestamps(n, 3)
    theta = 3.0 * _signal(n, 4)  # |θ| < 2 rad, up to ~3 rad/s
    axis = np.array([0.3, -0.5, 0.81])
    axis /= np.linalg.norm(axis)
    q = np.concatenate([np.cos(theta / 2)[:, None], np.sin(theta / 2)[:, None] * axis], axis=1)
    settings = f"oneeuro min_cutoff=1 beta={beta} d_cutoff=1"
    st, qo, _ = qb.Chain(settings).run(t_ns, q)
    assert all(qb.STATUS[s] == "ok" for s in st)
    along = qo[:, 1:] @ axis
    theta_out = 2.0 * np.arctan2(along, qo[:, 0])
    off_axis = np.linalg.norm(qo[:, 1:] - along[:, None] * axis, axis=1)
    assert np.max(off_axis) < 1e-6
    ref = _reference(theta, t_ns, 1.0, beta, 1.0)
    err = np.max(np.abs(theta_out - ref))
    # float32 quaternion products and log/exp (measured 4e-7 rad with libm),
    # damped by the filter
    assert err < 2e-6, err
    assert np.max(np.abs(ref - theta)) > 1e-2


def test_repeated_timestamp_rejected_not_poisoning():
    """The package keeps its old rate on a repeated timestamp; qfilter
    rejects the sample and continues exactly as without it."""
    n = 400
    t_ns = _timestamps(n, 5)
    x = _signal(n, 6)
    q = np.tile([1.0, 0, 0, 0], (n, 1))
    pos = np.stack([x, np.zeros(n), np.zeros(n)], axis=1)
    _, _, clean = qb.Chain("oneeuro").run(t_ns, q, pos)
    ch = qb.Chain("oneeuro")
    out = []
    for i in range(n):
        st, _, p = ch.step(t_ns[i], q[i], pos[i])
        out.append(p)
        if i == 100:
            st2, _, p2 = ch.step(t_ns[i], q[i], pos[i] + 0.5)
            assert qb.STATUS[st2] == "reject_time"
            np.testing.assert_array_equal(p2, p)
    out = np.array(out)
    assert np.all(np.isfinite(out))
    np.testing.assert_array_equal(out, clean)


HEAD_CSV = SHARED / "datasets/vr_head_trajectory/optitrack_head_vr_gameplay_example0.csv"


def _head_recording(rows):
    if not HEAD_CSV.exists():
        pytest.skip(f"{HEAD_CSV} not present (shared/ beside the repository)")
    d = np.genfromtxt(HEAD_CSV, delimiter=",", skip_header=1, max_rows=rows)
    t_ns = np.round((d[:, 0] - d[0, 0] + 1.0) * 1e9).astype(np.int64)
    return t_ns, d[:, 1:5], d[:, 5:8]


def test_defaults_beat_raw_on_head_motion():
    """The defaults' claim (src/oneeuro.c): on real 120 Hz head motion with
    0.5° / 1 mm RMS noise they beat the raw stream and their neighbours."""
    t_ns, q, p = _head_recording(3000)
    rng = np.random.default_rng(1)
    truth = R.from_quat(q[:, [1, 2, 3, 0]])
    noisy = truth * R.from_rotvec(rng.normal(0, np.deg2rad(0.5) / np.sqrt(3), (len(q), 3)))
    qn = noisy.as_quat()[:, [3, 0, 1, 2]]
    pn = p + rng.normal(0, 0.001 / np.sqrt(3), p.shape)

    def errors(settings):
        _, qo, po = qb.Chain(settings).run(t_ns, qn, pn)
        ang = (truth.inv() * R.from_quat(qo[:, [1, 2, 3, 0]])).magnitude()
        return np.sqrt(np.mean(ang**2)), np.sqrt(np.mean(np.sum((po - p) ** 2, axis=1)))

    raw_q = np.sqrt(np.mean((truth.inv() * noisy).magnitude() ** 2))
    raw_p = np.sqrt(np.mean(np.sum((pn - p) ** 2, axis=1)))
    eq, ep = errors("oneeuro")
    assert eq < 0.8 * raw_q and ep < 0.9 * raw_p, (eq, raw_q, ep, raw_p)
    for slower in ("beta=3 beta_position=50", "beta=300 beta_position=5000"):
        sq, sp = errors("oneeuro " + slower)
        assert eq < sq and ep < sp, (slower, eq, sq, ep, sp)
