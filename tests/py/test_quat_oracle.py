# SPDX-License-Identifier: MIT
"""Quaternion maths of libqfilter against SciPy's Rotation (an oracle nobody
here wrote) at >= 10^6 random and edge-case points per function.

SciPy is scalar-LAST (x, y, z, w); qfilter is scalar-first. SciPy's rotation
vector is the FULL angle, qfilter's log the HALF angle: log q = rotvec / 2.
Every reference is computed in float64 from the very float32 inputs the C
code saw, so the errors below are the C code's own. The arrays go through
the test-only batch shim build/libqf_batch.so (tests/c/tool_batch.c), one
ctypes call per function.

Run with `pytest -s` to see the error table.
"""
import ctypes as C
import os

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as R

from conftest import ROOT

N = 1_000_000
RNG = np.random.default_rng(20261214)
ERRORS = {}  # function -> (max abs error, points)

_path = os.environ.get("QF_BATCH_LIB") or str(ROOT / "build" / "libqf_batch.so")
if not os.path.exists(_path):
    raise RuntimeError(f"{_path} missing: build it with `make build/libqf_batch.so` (make test-py does)")
batch = C.CDLL(_path)
_fp = np.ctypeslib.ndpointer(dtype=np.float32, flags="C_CONTIGUOUS")
_ip = np.ctypeslib.ndpointer(dtype=np.int32, flags="C_CONTIGUOUS")
for name, args in {
    "qf_batch_log": [_fp, _fp],
    "qf_batch_exp": [_fp, _fp],
    "qf_batch_mul": [_fp, _fp, _fp],
    "qf_batch_slerp": [_fp, _fp, _fp, _fp],
    "qf_batch_angle": [_fp, _fp, _fp],
    "qf_batch_rotate": [_fp, _fp, _fp],
    "qf_batch_to_matrix": [_fp, _fp],
    "qf_batch_from_matrix": [_fp, C.c_int, _fp, _ip],
}.items():
    f = getattr(batch, name)
    f.restype = None
    f.argtypes = args + [C.c_size_t]


def f32(a):
    return np.ascontiguousarray(a, dtype=np.float32)


def c_log(q):
    q = f32(q)
    out = np.empty((len(q), 3), np.float32)
    batch.qf_batch_log(q, out, len(q))
    return out


def c_exp(v):
    v = f32(v)
    out = np.empty((len(v), 4), np.float32)
    batch.qf_batch_exp(v, out, len(v))
    return out


def c_mul(a, b):
    a, b = f32(a), f32(b)
    out = np.empty((len(a), 4), np.float32)
    batch.qf_batch_mul(a, b, out, len(a))
    return out


def c_slerp(a, b, t):
    a, b, t = f32(a), f32(b), f32(t)
    out = np.empty((len(a), 4), np.float32)
    batch.qf_batch_slerp(a, b, t, out, len(a))
    return out


def c_angle(a, b):
    a, b = f32(a), f32(b)
    out = np.empty(len(a), np.float32)
    batch.qf_batch_angle(a, b, out, len(a))
    return out


def c_rotate(q, v):
    q, v = f32(q), f32(v)
    out = np.empty((len(q), 3), np.float32)
    batch.qf_batch_rotate(q, v, out, len(q))
    return out


def c_to_matrix(q):
    q = f32(q)
    out = np.empty((len(q), 9), np.float32)
    batch.qf_batch_to_matrix(q, out, len(q))
    return out.reshape(-1, 3, 3)


def c_from_matrix(m, stride):
    m = f32(m)
    n = m.shape[0]
    out = np.empty((n, 4), np.float32)
    st = np.empty(n, np.int32)
    batch.qf_batch_from_matrix(m, stride, out, st, n)
    return st, out


def scipy_rot(q_wxyz):
    q = np.asarray(q_wxyz, np.float64)
    return R.from_quat(q[:, [1, 2, 3, 0]])


def wxyz(rot):
    return rot.as_quat()[:, [3, 0, 1, 2]]


def sign_free_err(a, b):
    """max |a - b| with each row of b taken as +b or -b, whichever is nearer"""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.minimum(np.abs(a - b).max(axis=1), np.abs(a + b).max(axis=1))


def unit_rows(n, dim):
    x = RNG.normal(size=(n, dim))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def random_quats(n):
    """Uniform rotations, both signs, plus edge cases: tiny angles (down to
    denormal vector parts and exact zero), half angles near pi/2 (w ~ 0),
    axis-aligned 180 degrees."""
    q = unit_rows(n, 4)
    k = n // 10
    axis = unit_rows(3 * k, 3)
    tiny = 10.0 ** RNG.uniform(-45, -3, k)
    q[:k] = np.column_stack([np.ones(k), axis[:k] * tiny[:, None]])
    near = 10.0 ** RNG.uniform(-9, -1, k) * RNG.choice([-1, 1], k)
    q[k : 2 * k] = np.column_stack([near, axis[k : 2 * k] * np.sqrt(1 - near**2)[:, None]])
    q[2 * k : 2 * k + 6] = [[1, 0, 0, 0], [-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0.6, 0.8, 0]]
    return f32(q)


def record(name, err, n):
    err = float(np.max(err))
    ERRORS[name] = (err, n)
    return err


def test_log_vs_rotvec():
    q = random_quats(N)
    got = c_log(q).astype(np.float64)
    ref = scipy_rot(q).as_rotvec() / 2  # SciPy normalises; shortest arc, |rotvec| <= pi
    err = np.abs(got - ref).max(axis=1)
    # exactly 180 degrees (w = 0): +v and -v are the same rotation
    w0 = q[:, 0] == 0
    err[w0] = np.minimum(err[w0], np.abs(got[w0] + ref[w0]).max(axis=1))
    assert record("log", err, len(q)) < 4e-7
    assert np.all(np.linalg.norm(got, axis=1) <= np.pi / 2 + 3e-7)
    # relative accuracy at tiny angles: log q = v to float precision
    k = N // 10
    scale = np.abs(ref[:k]).max(axis=1)
    nz = scale > 0
    rel = np.abs(got[:k] - ref[:k]).max(axis=1)[nz] / scale[nz]
    assert rel.max() < 5e-7


def random_vecs(n):
    """Half-angle vectors: a quarter with |v| in the fast path (<= pi/4), a
    quarter in pi/4..pi, the rest log-uniform over 1e-40..1.6e7, plus zero
    and the quadrant boundaries k pi/2."""
    length = 10.0 ** RNG.uniform(-40, 7.2, n)
    length[: n // 4] = RNG.uniform(0, np.pi / 4, n // 4)
    length[n // 4 : n // 2] = RNG.uniform(np.pi / 4, np.pi, n // 4)  # one-quadrant path and beyond
    k = np.arange(1, 1001)
    length[n // 2 : n // 2 + 3000] = np.concatenate([k * np.pi / 2, k * np.pi / 2 + 1e-4, k * np.pi / 2 - 1e-4])
    v = unit_rows(n, 3) * length[:, None]
    v[-1] = 0
    return f32(v)


def test_exp_vs_rotvec():
    v = random_vecs(N)
    got = c_exp(v).astype(np.float64)
    v64 = v.astype(np.float64)
    ref = wxyz(R.from_rotvec(2 * v64))
    err = sign_free_err(got, ref)
    assert record("exp", err, len(v)) < 4e-7
    # exp is exact, not only up to sign: w = cos|v| (numpy oracle)
    assert np.abs(got[:, 0] - np.cos(np.linalg.norm(v64, axis=1))).max() < 4e-7
    norm_err = np.abs(np.linalg.norm(got, axis=1) - 1)
    ERRORS["exp |q|-1"] = (float(norm_err.max()), len(v))
    assert norm_err.max() < 1e-6


def test_exp_huge_and_bad_input_is_unit():
    v = f32(np.concatenate([unit_rows(1000, 3) * 10.0 ** RNG.uniform(7.3, 38, 1000)[:, None],
                            [[np.nan, 0, 0], [np.inf, 0, 0], [0, -np.inf, 1], [3e38, 3e38, 3e38]]]))
    got = c_exp(v)
    assert np.all(np.isfinite(got))
    assert np.abs(np.linalg.norm(got.astype(np.float64), axis=1) - 1).max() < 1e-6


def test_log_exp_roundtrip():
    # log(exp v) = v for |v| < pi/2
    v = f32(unit_rows(N, 3) * RNG.uniform(0, 0.9999 * np.pi / 2, N)[:, None])
    back = c_log(c_exp(v))
    assert record("log(exp v) - v", np.abs(back - v).max(axis=1), N) < 5e-7


def test_product_vs_composition():
    a, b = random_quats(N), f32(unit_rows(N, 4))
    got = c_mul(a, b)
    # a*b: apply b first, as qfilter. SciPy normalises its inputs and the
    # float32 ones are unit only to ~1e-7: qf_quat_mul is the plain product,
    # so scale the reference back by |a| |b|.
    scale = np.linalg.norm(a.astype(np.float64), axis=1) * np.linalg.norm(b.astype(np.float64), axis=1)
    ref = wxyz(scipy_rot(a) * scipy_rot(b)) * scale[:, None]
    assert record("mul", sign_free_err(got, ref), N) < 5e-7


def test_slerp_vs_rotvec_composition():
    a, b = f32(unit_rows(N, 4)), random_quats(N)
    t = RNG.uniform(-1, 2, N)
    t[: N // 10] = RNG.uniform(0, 1, N // 10)
    t[:4] = [0, 1, 0.5, -1]
    t = f32(t)
    got = c_slerp(a, b, t)
    ra, rb = scipy_rot(a), scipy_rot(b)
    ref = ra * R.from_rotvec(t.astype(np.float64)[:, None] * (ra.inv() * rb).as_rotvec())
    rot_err = (scipy_rot(got).inv() * ref).magnitude()
    # Error budget from the parts: the rotation angle is twice the quaternion
    # half angle, so rotation error <= 2 (|t| e_log + e_exp + e_mul + e_norm)
    # with e_log ~ 3.1e-7, e_exp ~ 2.3e-7, e_mul ~ 1.3e-7 (tests above):
    # ~ 6.2e-7 |t| + 7e-7 rad.
    bound = 7e-7 * (1 + np.abs(t))
    ERRORS["slerp (rotation error / (1+|t|))"] = (float((rot_err / (1 + np.abs(t))).max()), N)
    assert np.all(rot_err < bound)
    # also against SciPy's own Slerp, on t in [0, 1]
    from scipy.spatial.transform import Slerp

    m = 20000
    s = Slerp([0, 1], R.concatenate([ra[0], rb[0]]))
    tt = np.linspace(0, 1, m)
    got2 = c_slerp(np.repeat(a[:1], m, 0), np.repeat(b[:1], m, 0), f32(tt))
    assert (scipy_rot(got2).inv() * s(tt)).magnitude().max() < 1e-6
    assert np.abs(np.linalg.norm(got.astype(np.float64), axis=1) - 1).max() < 3e-7


def test_angle_vs_relative_rotvec():
    a, b = f32(unit_rows(N, 4)), random_quats(N)
    got = c_angle(a, b).astype(np.float64)
    ref = (scipy_rot(a).inv() * scipy_rot(b)).magnitude()
    # 2 x (atan2 error ~2.2e-7 + rounding of a^-1 b ~1.3e-7)
    assert record("angle", np.abs(got - ref), N) < 7e-7
    # tiny relative rotations (1e-18 .. 1e-3 rad): relative accuracy, which
    # acos(|dot|) cannot give (it returns 0 below ~3e-4 rad in float). The
    # pairs are a and a d with a in {1, i, j, k}, so the float32 product is
    # exact and no input rounding hides the angle.
    m = 100000
    small = 10.0 ** RNG.uniform(-18, -3, m)
    d = f32(wxyz(R.from_rotvec(unit_rows(m, 3) * small[:, None])))
    qa = f32(np.eye(4)[RNG.integers(0, 4, m)])
    qb = c_mul(qa, d)
    got = c_angle(qa, qb).astype(np.float64)
    ref = (scipy_rot(qa).inv() * scipy_rot(qb)).magnitude()
    rel = np.abs(got - ref) / ref
    ERRORS["angle, tiny (relative)"] = (float(rel.max()), m)
    assert rel.max() < 1e-6


def test_rotate_vs_apply():
    q = f32(unit_rows(N, 4))
    v = f32(RNG.normal(size=(N, 3)))
    got = c_rotate(q, v)
    v64 = v.astype(np.float64)
    ref = scipy_rot(q).apply(v64)
    rel = np.abs(got - ref).max(axis=1) / np.linalg.norm(v64, axis=1)
    assert record("rotate (error / |v|)", rel, N) < 6e-7


def test_to_matrix_vs_as_matrix():
    q = random_quats(N)
    got = c_to_matrix(q)
    ref = scipy_rot(q).as_matrix()
    assert record("to_matrix", np.abs(got - ref).reshape(N, 9).max(axis=1), N) < 5e-7


def edge_matrices():
    axes = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -1, 0], [0, 1, 1], [1, 0, 1],
                     [1, 1, 1], [-1, 1, 1], [1, 2, 3]], float)
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = [np.pi, np.pi - 1e-6, np.pi - 1e-3, np.pi / 2, 1e-7, 0.0]
    rv = np.concatenate([axes * a for a in angles])
    return R.from_rotvec(rv).as_matrix()


def test_from_matrix_vs_scipy():
    rots = R.concatenate([R.from_matrix(edge_matrices()), R.random(N, random_state=7)])
    m32 = f32(rots.as_matrix())
    st, got = c_from_matrix(m32.reshape(-1, 9), 3)
    assert np.all(st == 0)
    assert np.all(got[:, 0] >= 0)
    # against the generating rotations (includes the float32 rounding of
    # the matrix entries) ...
    assert record("from_matrix (vs generating q)", sign_free_err(got, wxyz(rots)), len(rots)) < 1e-6
    # ... and against SciPy's from_matrix of the very float32 matrices
    # (slow in SciPy: a subset, edge cases first)
    k = 100000
    ref = wxyz(R.from_matrix(m32[:k].astype(np.float64)))
    assert record("from_matrix (vs SciPy from_matrix)", sign_free_err(got[:k], ref), k) < 5e-7
    # 3x4 [R | t] blocks give the same quaternions
    m34 = np.concatenate([m32, RNG.normal(size=(len(m32), 3, 1)) * 100], axis=2)
    st4, got4 = c_from_matrix(m34.reshape(-1, 12), 4)
    assert np.all(st4 == 0) and np.array_equal(got4, got)
    # round trip through to_matrix
    back = c_to_matrix(got)
    assert record("to_matrix(from_matrix(m)) - m", np.abs(back - m32).reshape(len(rots), 9).max(axis=1),
                  len(rots)) < 1e-6


def test_from_matrix_rejects():
    good = R.random(1000, random_state=3).as_matrix()
    reflect = -good
    scaled = 1.05 * good
    skew = good.copy()
    skew[:, 0, 1] += 0.05
    nan = good.copy()
    nan[:, 1, 2] = np.nan
    inf = good.copy()
    inf[:, 2, 0] = np.inf
    for bad, want in [(reflect, 6), (scaled, 6), (skew, 6), (nan, 4), (inf, 4)]:
        st, q = c_from_matrix(f32(bad).reshape(-1, 9), 3)
        assert np.all(st == want)
        assert np.all(q == [1, 0, 0, 0])  # identity on rejection
    # within tolerance: accepted, unit, and the rotation of the nearest rotation
    near = good * 1.002
    st, q = c_from_matrix(f32(near).reshape(-1, 9), 3)
    assert np.all(st == 0)
    assert np.abs(sign_free_err(q, wxyz(R.from_matrix(good)))).max() < 1e-6


def test_zzz_report_errors():
    """Prints the error table (runs last in this file)."""
    assert ERRORS, "no errors recorded"
    print("\nqfilter quaternion maths vs SciPy Rotation (max abs error, points):")
    for name, (err, n) in ERRORS.items():
        print(f"  {name:38s} {err:10.3g}  {n}")
