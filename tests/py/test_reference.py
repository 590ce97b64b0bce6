# SPDX-License-Identifier: MIT
"""The float64 reference (host_tools/qfilter/reference.py) against oracles
nobody here wrote (SciPy Rotation, scipy.signal, filterpy, OneEuroFilter),
against the thesis's identities (b mask vs p signal, eq. 3.8 vs 3.12), the
guard rules on hand-made cases, and against the C library through the
binding for every family that is registered in this build."""
import math

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation as Rot

from qfilter import reference as ref

DEG = math.pi / 180


def to_sf(q_scalar_last):
    return np.asarray(q_scalar_last)[..., [3, 0, 1, 2]]


def to_sl(q_scalar_first):
    return np.asarray(q_scalar_first)[..., [1, 2, 3, 0]]


def random_walk(n, rate=0.02, seed=0, dt_ns=8_000_000, noise=0.0):
    """A smooth random rotation walk sampled every dt_ns, plus white noise."""
    rng = np.random.default_rng(seed)
    vel = np.cumsum(rng.normal(0, rate, (n, 3)), axis=0) * 0.1
    rot = Rot.from_rotvec(np.cumsum(vel, axis=0) * 0.05)
    if noise:
        rot = rot * Rot.from_rotvec(rng.normal(0, noise, (n, 3)))
    q = to_sf(rot.as_quat())
    t = (1_000_000_000 + np.arange(n) * dt_ns).astype(np.int64)
    return t, q


def align(q):
    """Sequential sign continuity (each sample in the hemisphere of the last)."""
    out = np.array(q, dtype=float)
    for i in range(1, len(out)):
        if out[i] @ out[i - 1] < 0:
            out[i] = -out[i]
    return out


def c_chain(settings):
    """qb.Chain(settings), or skip when the family is not registered in the
    C build this test runs against (qf_config_parse: unknown family)."""
    qb = pytest.importorskip("qfilter.binding")
    family = settings.split()[0]
    try:
        qb.Chain(family)
    except qb.QfError:
        pytest.skip(f"family {family!r} is not registered in this C build (not merged yet)")
    return qb.Chain(settings)


# ---- quaternion maths against SciPy ------------------------------------------
def test_its_own_family_and_status_names_agree_with_the_c_library():
    """The reference keeps its own copies on purpose (it is independent of the C
    code); they must still be the names the library gives (qf_family_name,
    qf_status_str through the binding), code for code and in qf_family order."""
    from qfilter import binding as qb

    assert ref.FAMILIES == qb.FAMILIES
    assert ref.STATUS_NAMES == qb.STATUS
    codes = {ref.OK: "ok", ref.WARMUP: "warmup", ref.RESET_JUMP: "reset_jump",
             ref.RESET_GAP: "reset_gap", ref.REJECT_NONFINITE: "reject_nonfinite",
             ref.REJECT_ZERO: "reject_zero", ref.REJECT_NONUNIT: "reject_nonunit",
             ref.REJECT_TIME: "reject_time", ref.REJECT_LOST: "reject_lost",
             ref.ERR_NULL: "err_null", ref.ERR_PARAM: "err_param", ref.ERR_ABI: "err_abi"}
    assert {c: qb.status_str(c) for c in codes} == codes
    assert qb.status_str(9) == "unknown" and 9 not in ref.STATUS_NAMES


def test_quaternion_maths_matches_scipy_rotation():
    rng = np.random.default_rng(3)
    a = Rot.random(200, random_state=4)
    b = Rot.random(200, random_state=5)
    qa, qb_ = to_sf(a.as_quat()), to_sf(b.as_quat())
    prod = ref.qmul(qa, qb_)
    expect = to_sf((a * b).as_quat())
    np.testing.assert_allclose(prod * np.sign(prod[:, :1] * expect[:, :1]), expect, atol=1e-12)
    # log is the half-angle vector of the rotation (w >= 0 branch)
    short = qa * np.sign(qa[:, :1])
    np.testing.assert_allclose(ref.qlog(short), a.as_rotvec() / 2, atol=1e-12)
    v = rng.normal(0, 1, (200, 3))
    np.testing.assert_allclose(
        np.abs(np.sum(ref.qexp(v) * to_sf(Rot.from_rotvec(2 * v).as_quat()), axis=1)), 1, atol=1e-12
    )
    np.testing.assert_allclose(ref.angle_deg(qa, qb_), np.degrees((a.inv() * b).magnitude()), atol=1e-9)
    np.testing.assert_allclose(ref.angle_deg(qa, -qa), 0, atol=1e-12)
    # exp/log round trip near zero (series branches)
    tiny = np.array([[1e-12, -2e-12, 3e-13], [1e-9, 0, 0], [0, 0, 0]])
    np.testing.assert_allclose(ref.qlog(ref.qexp(tiny)), tiny, rtol=1e-12, atol=1e-25)


# ---- guard ------------------------------------------------------------------------
def test_guard_rules_on_hand_made_samples():
    q0 = np.array([math.cos(0.1), math.sin(0.1), 0, 0])
    q1 = np.array([math.cos(0.12), math.sin(0.12), 0, 0])
    jump = ref.qmul(q1, [math.cos(50 * DEG), 0, math.sin(50 * DEG), 0])  # 100 deg away
    ms = 1_000_000
    rows = [
        (10 * ms, q0, 0, ref.OK),  # start (W = 1 for none: ok)
        (20 * ms, q1 * 1.04, 0, ref.OK),  # renormalised, within tolerance
        (30 * ms, -q1, 0, ref.OK),  # sign flip is silent
        (40 * ms, q1, ref.SAMPLE_LOST, ref.REJECT_LOST),
        (50 * ms, [np.nan, 0, 0, 1], 0, ref.REJECT_NONFINITE),
        (60 * ms, [np.inf, 0, 0, 0], 0, ref.REJECT_NONFINITE),
        (70 * ms, [1e-7, 0, 0, 0], 0, ref.REJECT_ZERO),
        (80 * ms, q1 * 1.06, 0, ref.REJECT_NONUNIT),
        (30 * ms, q1, 0, ref.REJECT_TIME),  # equal to the last accepted time
        (29 * ms, q1, 0, ref.REJECT_TIME),
        (90 * ms, jump, 0, ref.RESET_JUMP),
        (341 * ms, jump, 0, ref.RESET_GAP),  # 251 ms after the last accepted
        (590 * ms, jump, 0, ref.OK),  # 249 ms: no gap
    ]
    t = np.array([r[0] for r in rows], dtype=np.int64)
    q = np.array([r[1] for r in rows], dtype=np.float64)
    flags = np.array([r[2] for r in rows], dtype=np.uint32)
    st, qo, po = ref.run("none", t, q, flags=flags)
    assert list(st) == [r[3] for r in rows]
    np.testing.assert_allclose(qo[0], q0)
    np.testing.assert_allclose(qo[1], q1, atol=1e-15)
    np.testing.assert_allclose(qo[2], q1, atol=1e-15)  # flipped back for continuity
    for i in range(3, 10):  # rejections repeat the previous output
        np.testing.assert_array_equal(qo[i], qo[2])
    np.testing.assert_allclose(np.abs(qo[10] @ jump), 1, atol=1e-15)
    assert np.all(po == 0)


def test_guard_outputs_identity_before_first_acceptance_and_honours_settings():
    t = np.array([1, 2, 3, 4], dtype=np.int64) * 10_000_000
    q = np.array([[np.nan] * 4, [0, 0, 0, 0], [1.2, 0, 0, 0], [1.2, 0, 0, 0]])
    st, qo, po = ref.run("none", t, q, p=np.zeros((4, 3)))
    assert list(st[:3]) == [ref.REJECT_NONFINITE, ref.REJECT_ZERO, ref.REJECT_NONUNIT]
    np.testing.assert_array_equal(qo[:3], [[1, 0, 0, 0]] * 3)
    st, _, _ = ref.run("none unit_tolerance=0.3", t, q)
    assert st[3] == ref.OK
    # max_jump <= 0 and max_gap_ms <= 0 disable the resets
    tt = np.array([0, 10, 1000], dtype=np.int64) * 1_000_000
    qq = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0]], dtype=float)
    st, _, _ = ref.run("none", tt, qq)
    assert list(st) == [ref.OK, ref.RESET_JUMP, ref.RESET_GAP]
    st, _, _ = ref.run("none max_jump=0 max_gap_ms=0", tt, qq)
    assert list(st) == [ref.OK, ref.OK, ref.OK]


def test_positions_repeat_last_and_reject_nonfinite():
    t = np.arange(1, 6, dtype=np.int64) * 10_000_000
    q = np.tile([1.0, 0, 0, 0], (5, 1))
    p = np.array([[1, 2, 3], [np.nan, 0, 0], [2, 2, 2], [9, 9, 9], [3, 3, 3]], dtype=float)
    flags = np.array([1, 1, 1, 0, 1], dtype=np.uint32)
    st, _, po = ref.run("none", t, q, p, flags)
    assert list(st) == [ref.OK, ref.REJECT_NONFINITE, ref.OK, ref.OK, ref.OK]
    np.testing.assert_array_equal(po, [[1, 2, 3], [1, 2, 3], [2, 2, 2], [2, 2, 2], [3, 3, 3]])


def test_settings_parser_refuses_what_the_contract_forbids():
    for bad in [
        "nosuch",
        "none foo=1",
        "spfir kernel=1,-1",
        "spfir kernel=1,2,1 future=3",
        "des alpha=1",
        "des interp=cubic",
        "kalman model=cj",
        "none predict=65",
        "none trace=0 predict=1",
        "none unit_tolerance=1",
        "spfir asymmetric=3",
        "none none",
        "none max_jump=3.2",
    ]:
        with pytest.raises(ref.SettingsError):
            ref.parse(bad)
    c = ref.parse("# comment\nspfir binomial=2 future=0\n predict=2 # tail\n max_gap_ms=100")
    assert c.family == "spfir" and c.predict == 2 and c.max_gap_ns == 100_000_000
    np.testing.assert_array_equal(c.fam["kernel"], [0.25, 0.5, 0.25])


def test_asymmetric_kernel_is_truncated_binomial():
    a, future = ref.asymmetric_kernel(4)  # thesis §4.3.1 / §5.2: order 6, first 5 taps
    np.testing.assert_allclose(a, np.array([1, 6, 15, 20, 15]) / 57)
    assert future == 1


# ---- Lee–Shin spfir -------------------------------------------------------------------
def spfir_b_mask(q, a, R):
    """Independent eq. 3.10-3.12 form: b mask over omega, q_s held before start."""
    a = np.asarray(a, float) / np.sum(a)
    n = len(a)
    L = n - 1 - R
    b = {}
    for m in range(0, R):
        b[m] = sum(a[L + j] for j in range(m + 1, R + 1))
    for m in range(-L, 0):
        b[m] = -sum(a[L + j] for j in range(-L, m + 1))
    out = []
    hist = [q[0]] * (n - 1)
    for i in range(len(q)):
        hist.append(q[i])
        window = hist[-n:]  # q_{c-L} .. q_{c+R}
        omega = [ref.qlog(ref.qbetween(window[k], window[k + 1])) for k in range(n - 1)]
        gain = sum((b[m] * omega[m + L] for m in range(-L, R)), np.zeros(3))
        out.append(ref.qmul(window[L], ref.qexp(gain)))
    return np.array(out)


@pytest.mark.parametrize("kernel,R", [([1, 4, 6, 4, 1], 2), ([1, 6, 15, 20, 15], 1), ([2, -1, 3, 5], 0), ([1, 2, 3], 2)])
def test_spfir_p_signal_equals_b_mask(kernel, R):
    t, q = random_walk(120, rate=0.3, seed=7)
    text = f"spfir kernel={','.join(map(str, kernel))} future={R}"
    st, qo, _ = ref.run(text, t, q)
    expect = spfir_b_mask(align(q), kernel, R)
    assert np.max(ref.angle_deg(qo, expect)) < 1e-9
    W = len(kernel)
    assert list(st) == [ref.WARMUP] * (W - 1) + [ref.OK] * (len(t) - W + 1)


def test_spfir_keeps_constant_velocity_and_delays_by_R():
    """A symmetric kernel leaves a constant-rate rotation unchanged up to the
    delay R (sum a_m (p_{c+m} - p_c) = omega * sum a_m m = 0)."""
    n = 60
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    ang = 0.07 * np.arange(n)
    q = to_sf(Rot.from_rotvec(ang[:, None] * axis).as_quat())
    t = (np.arange(n) * 10_000_000 + 1).astype(np.int64)
    _, qo, _ = ref.run("spfir kernel=1,4,6,4,1", t, q)
    assert np.max(ref.angle_deg(qo[4:], q[2:-2])) < 1e-9
    _, qo, _ = ref.run("spfir kernel=1", t, q)
    assert np.max(ref.angle_deg(qo, q)) < 1e-12


def test_fir_positions_are_the_plain_convolution():
    t, q = random_walk(50, seed=2)
    p = np.random.default_rng(2).normal(0, 1, (50, 3))
    a = np.array([1, 3, 3, 1]) / 8
    for fam in ("spfir", "epfir"):
        _, _, po = ref.run(f"{fam} kernel=1,3,3,1 future=1", t, q, p)
        pad = np.concatenate([np.repeat(p[:1], 3, axis=0), p])
        expect = np.stack([np.convolve(pad[:, k], a[::-1], mode="valid") for k in range(3)], axis=1)
        np.testing.assert_allclose(po, expect, atol=1e-12)


# ---- epfir ---------------------------------------------------------------------------------
def test_epfir_is_normalised_weighted_mean_of_aligned_window():
    t, q = random_walk(40, rate=0.5, seed=9)
    flipped = q * np.where(np.arange(40) % 3 == 0, -1, 1)[:, None]
    _, qo, _ = ref.run("epfir kernel=1,2,1 future=1", t, flipped)
    aligned = align(q)
    pad = np.concatenate([aligned[:1], aligned[:1], aligned])
    s = 0.25 * pad[:-2] + 0.5 * pad[1:-1] + 0.25 * pad[2:]
    expect = s / np.linalg.norm(s, axis=1, keepdims=True)
    assert np.max(ref.angle_deg(qo, expect)) < 1e-9
    # small spread: close to the tangent-space filter
    _, qs, _ = ref.run("spfir kernel=1,2,1 future=1", t, flipped)
    assert np.max(ref.angle_deg(qo, qs)) < 0.5


# ---- des ------------------------------------------------------------------------------------
def test_des_matches_lfilter_and_laviola_formula():
    t, q = random_walk(80, rate=0.4, seed=11, noise=0.01)
    q = align(q)
    alpha = float(np.float32(0.3))
    k = alpha / (1 - alpha)
    S = lfilter([alpha], [1, -(1 - alpha)], q, axis=0, zi=np.array([(1 - alpha) * q[0]] * 1))[0]
    S2 = lfilter([alpha], [1, -(1 - alpha)], S, axis=0, zi=np.array([(1 - alpha) * q[0]] * 1))[0]
    for tau in (0, 2):
        raw = (2 + tau * k) * S - (1 + tau * k) * S2
        expect = raw / np.linalg.norm(raw, axis=1, keepdims=True)
        for interp in ("slerp", "lerp"):
            st, qo, _ = ref.run(f"des alpha=0.3 tau={tau} interp={interp}", t, q)
            assert np.max(ref.angle_deg(qo, expect)) < 1e-9
            assert np.all(st == ref.OK)
    # fractional tau lies between the integer predictions, slerp vs lerp nearly equal
    _, q15s, _ = ref.run("des alpha=0.3 tau=1.5 interp=slerp", t, q)
    _, q15l, _ = ref.run("des alpha=0.3 tau=1.5 interp=lerp", t, q)
    _, q1, _ = ref.run("des alpha=0.3 tau=1 interp=slerp", t, q)
    _, q2, _ = ref.run("des alpha=0.3 tau=2 interp=slerp", t, q)
    half = ref.angle_deg(q1, q2) / 2
    np.testing.assert_allclose(ref.angle_deg(q15s, q1), half, atol=1e-9)
    np.testing.assert_allclose(ref.angle_deg(q15s, q2), half, atol=1e-9)
    assert np.max(ref.angle_deg(q15s, q15l)) < 1e-3


# ---- kalman --------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["cv", "ca"])
def test_kalman_matches_filterpy(model):
    from filterpy.kalman import KalmanFilter

    t, q = random_walk(60, rate=0.4, seed=13, noise=0.02)
    q = align(q)
    p = np.cumsum(np.random.default_rng(1).normal(0, 0.01, (60, 3)), axis=0)
    process, measure, tau = float(np.float32(0.002)), float(np.float32(0.05)), 1.5
    st, qo, po = ref.run(f"kalman model={model} process=0.002 measure=0.05 tau={tau}", t, q, p)
    assert np.all(st == ref.OK)
    orders = 2 if model == "cv" else 3
    T = np.eye(orders) + np.eye(orders, k=1)
    for z, d, out in ((q, 4, qo), (p, 3, po)):
        kf = KalmanFilter(dim_x=orders * d, dim_z=d)
        kf.F = np.kron(T, np.eye(d))
        kf.H = np.hstack([np.eye(d), np.zeros((d, (orders - 1) * d))])
        kf.Q = process * np.eye(orders * d)
        kf.R = measure * np.eye(d)
        kf.P = measure * np.eye(orders * d)
        kf.x = np.concatenate([z[0], np.zeros((orders - 1) * d)])
        rows = [kf.x.copy()]
        for zi in z[1:]:
            kf.predict()
            kf.update(zi)
            rows.append(kf.x.copy())
        x = np.array(rows)
        y = x[:, :d] + tau * x[:, d : 2 * d]
        if orders == 3:
            y += tau * (tau - 1) / 2 * x[:, 2 * d :]
        if d == 4:
            y = y / np.linalg.norm(y, axis=1, keepdims=True)
            assert np.max(ref.angle_deg(out, y)) < 1e-9
        else:
            np.testing.assert_allclose(out, y, atol=1e-12)


# ---- oneeuro -----------------------------------------------------------------------------------
def test_oneeuro_on_one_axis_matches_casiez_reference():
    """About a fixed axis the SO(3) filter is the scalar 1€ filter on the
    full angle (and, for positions along x, on x)."""
    from OneEuroFilter import OneEuroFilter

    rng = np.random.default_rng(5)
    n = 200
    dt = 0.01 + rng.uniform(-0.003, 0.003, n)
    ts = 1.0 + np.cumsum(dt)
    t_ns = np.round(ts * 1e9).astype(np.int64)
    ts = t_ns * 1e-9
    theta = np.cumsum(rng.normal(0, 0.05, n)) + 0.5 * np.sin(ts * 3)
    axis = np.array([2.0, -1.0, 0.5]) / np.linalg.norm([2.0, -1.0, 0.5])
    q = ref.qexp(theta[:, None] / 2 * axis)
    p = np.zeros((n, 3))
    p[:, 0] = np.cumsum(rng.normal(0, 0.02, n))
    st, qo, po = ref.run("oneeuro min_cutoff=1.5 beta=0.25 d_cutoff=2 beta_position=4", t_ns, q, p)
    f = OneEuroFilter(100.0, mincutoff=float(np.float32(1.5)), beta=0.25, dcutoff=2.0)
    fp = OneEuroFilter(100.0, mincutoff=float(np.float32(1.5)), beta=4.0, dcutoff=2.0)
    th = np.array([f(theta[i], ts[i]) for i in range(n)])
    px = np.array([fp(p[i, 0], ts[i]) for i in range(n)])
    expect = ref.qexp(th[:, None] / 2 * axis)
    assert np.max(ref.angle_deg(qo, expect)) < 1e-9
    np.testing.assert_allclose(po[:, 0], px, atol=1e-12)
    assert np.all(st == ref.OK)


# ---- predictor ------------------------------------------------------------------------------------
@pytest.mark.parametrize("weights", ["binomial", "uniform"])
def test_predictor_extrapolates_constant_rate_exactly(weights):
    n = 40
    axis = np.array([0.0, 0.6, 0.8])
    ang = 0.05 * np.arange(n)
    q = to_sf(Rot.from_rotvec(ang[:, None] * axis).as_quat())
    p = np.outer(np.arange(n), [0.1, 0.0, -0.2])
    t = (np.arange(n) * 10_000_000 + 5).astype(np.int64)
    tau, trace = 2.5, 4
    st, qo, po = ref.run(f"none predict={tau} trace={trace} trace_weights={weights}", t, q, p)
    ahead = to_sf(Rot.from_rotvec((ang + tau * 0.05)[:, None] * axis).as_quat())
    assert np.max(ref.angle_deg(qo[trace:], ahead[trace:])) < 1e-9
    np.testing.assert_allclose(po[trace:], p[trace:] + tau * np.array([0.1, 0, -0.2]), atol=1e-12)
    assert list(st) == [ref.WARMUP] * trace + [ref.OK] * (n - trace)
    np.testing.assert_allclose(qo[0], q[0])  # restart: output = input


def test_predictor_warmup_counts_from_a_reset_and_keeps_reset_status():
    t, q = random_walk(30, seed=3)
    q[15:] = ref.qmul(q[15:], [0, 1, 0, 0])  # 180 degree jump
    st, _, _ = ref.run("spfir kernel=1,1,1 future=0 predict=1 trace=3", t, q)
    assert st[15] == ref.RESET_JUMP
    # n = 3 displacements seen at the 4th sample since the restart
    assert list(st[16:18]) == [ref.WARMUP] * 2 and st[18] == ref.OK
    assert list(st[:3]) == [ref.WARMUP] * 3 and st[3] == ref.OK


# ---- against the C library -------------------------------------------------------------------------
C_SETTINGS = [
    "none",
    "none predict=2 trace=4 trace_weights=uniform",
    "spfir kernel=1,4,6,4,1 future=-1",
    "spfir kernel=1,6,15,20,15 future=1 predict=1 trace=5",
    "spfir asymmetric=4",
    "epfir kernel=1,4,6,4,1 future=2",
    "epfir kernel=1,2,3,4 future=0 predict=1.5 trace=3",
    "des alpha=0.4 tau=1.5 interp=slerp",
    "des alpha=0.4 tau=1.5 interp=lerp",
    "kalman model=cv process=0.001 measure=0.05 tau=0",
    "kalman model=ca process=0.0005 measure=0.05 tau=1.5",
    "oneeuro min_cutoff=1 beta=0.5 d_cutoff=1 beta_position=0",
    "oneeuro min_cutoff=2 beta=0.1 d_cutoff=1 beta_position=1 predict=1 trace=4",
    # the documented defaults of each family
    "spfir",
    "epfir",
    "des",
    "kalman",
    "oneeuro",
    "spfir binomial=2",
    "epfir kernel=1,2,3,4",  # even length, symmetric default: L = R + 1
    "spfir asymmetric=8 predict=0.5 trace=2",
    "des alpha=0.2 tau=3 interp=lerp",
    "none max_jump=0.5 max_gap_ms=40 unit_tolerance=0.25",
]


def hard_sequence(n=600, seed=21):
    """Noisy motion with every guard case: NaN, zero, non-unit, repeated
    time, sign flips, a jump, a gap, and positions."""
    t, q = random_walk(n, rate=0.5, seed=seed, noise=0.004)
    rng = np.random.default_rng(seed)
    q = q * np.where(rng.random(n) < 0.2, -1, 1)[:, None]
    q[40] = np.nan
    q[41] = 0
    q[42] *= 1.3
    q[43] *= 1.02
    t[60] = t[59]
    q[300:] = ref.qmul(q[300:], [math.cos(1.2), 0, 0, math.sin(1.2)])
    t[450:] += 300_000_000
    p = np.cumsum(rng.normal(0, 0.003, (n, 3)), axis=0)
    p[200] = np.nan
    # the C library sees float32: give the reference the same numbers
    return t, q.astype(np.float32).astype(float), p.astype(np.float32).astype(float)


@pytest.mark.parametrize("settings", C_SETTINGS)
def test_reference_agrees_with_c_library(settings):
    ch = c_chain(settings)
    t, q, p = hard_sequence()
    st_r, q_r, p_r = ref.run(settings, t, q, p)
    st_c, q_c, p_c = ch.run(t, q, p)
    mism = np.flatnonzero(st_r != st_c)
    assert len(mism) == 0, f"status differs at {mism[:8]}: ref {st_r[mism[:8]]} C {st_c[mism[:8]]}"
    dev = np.max(ref.angle_deg(q_r, q_c))
    assert dev < 1e-3, f"largest angular deviation {dev:.3g} deg"
    assert np.max(np.abs(p_r - p_c)) < 1e-5


@pytest.mark.parametrize("settings", [s for s in C_SETTINGS if "predict" not in s] + ["spfir predict=1 trace=3"])
def test_late_position_start_agrees_with_c_library(settings):
    """Positions that appear only some samples after the (re)start, samples
    without a position afterwards (they repeat the last), lost samples."""
    ch = c_chain(settings)
    t, q, p = hard_sequence(n=500, seed=5)
    flags = np.full(len(t), ref.SAMPLE_POSITION, dtype=np.uint32)
    flags[:25] = 0  # first position at sample 25
    flags[300:310] = 0  # after the jump reset at 300: positions from 310
    flags[120:125] = 0  # missing positions later in a segment: repeated
    flags[[70, 71, 400]] |= ref.SAMPLE_LOST  # the tracker says: lost
    st_r, q_r, p_r = ref.run(settings, t, q, p, flags)
    rows = [
        ch.step(t[i], q[i], p[i] if flags[i] & ref.SAMPLE_POSITION else None, int(flags[i] & ref.SAMPLE_LOST))
        for i in range(len(t))
    ]
    assert st_r[70] == st_r[400] == ref.REJECT_LOST
    st_c = np.array([r[0] for r in rows])
    q_c = np.array([r[1] for r in rows])
    p_c = np.array([r[2] for r in rows])
    assert np.array_equal(st_r, st_c)
    assert np.max(ref.angle_deg(q_r, q_c)) < 1e-3
    bad = np.flatnonzero(np.any(np.abs(p_r - p_c) > 1e-5, axis=1))
    assert len(bad) == 0, f"positions differ from row {bad[:5]}: ref {p_r[bad[:2]]} C {p_c[bad[:2]]}"


@pytest.mark.parametrize(
    "settings",
    [
        "spfir kernel=1,-1",
        "spfir kernel=1,2,1 future=3",
        "spfir asymmetric=3",
        "spfir asymmetric=22",
        "spfir binomial=33",
        "epfir kernel=1,nan",
        "des alpha=1",
        "des alpha=0",
        "des tau=65",
        "des interp=cubic",
        "kalman model=cj",
        "kalman process=0",
        "kalman measure=1e13",
        "oneeuro min_cutoff=0",
        "oneeuro beta=-1",
        "none predict=65",
        "none trace=0 predict=1",
        "none unit_tolerance=1",
        "none max_jump=3.2",
        "none foo=1",
        "spfir spfir",
    ],
)
def test_reference_refuses_what_the_c_parser_refuses(settings):
    qb = pytest.importorskip("qfilter.binding")
    c_chain(settings.split()[0])  # skips families not registered in this build
    with pytest.raises(qb.QfError):
        qb.Chain(settings)
    with pytest.raises(ref.SettingsError):
        ref.parse(settings)


def test_guard_follows_a_restarted_timeline():
    """docs/filters.md, Guard: three samples in a row more than max_gap behind
    the last accepted one, each at most max_gap after the previous, restart
    with reset_gap; duplicates, reordering within max_gap, descending or
    sparse far-behind samples and interrupted runs never do."""
    ms = 1_000_000
    R, T = ref.REJECT_TIME, ref.RESET_GAP
    rows = [
        (1000 * ms, ref.OK),
        (9_000_000_000_000 * ms, T),  # far future: a gap
        (1010 * ms, R), (1020 * ms, R), (1030 * ms, T),  # the stream's own time again
        (1030 * ms, R),  # duplicate
        (1040 * ms, ref.OK),
        (790 * ms, R), (790 * ms, R),  # exactly max_gap behind: reordering, never counts
        (789 * ms, R), (500 * ms, R), (400 * ms, R),  # far behind, but descending
        (100 * ms, R), (351 * ms, R), (602 * ms, R),  # steps beyond max_gap: new runs
        (1050 * ms, ref.OK),  # ends any run
        (10 * ms, R), (20 * ms, R), (1060 * ms, ref.OK), (30 * ms, R), (40 * ms, R),  # interrupted
        (50 * ms, T),  # ... but this is the third in a row
    ]
    t = np.array([r[0] for r in rows], dtype=np.int64)
    q = np.tile([1.0, 0, 0, 0], (len(rows), 1))
    st, _, _ = ref.run("none", t, q)
    assert list(st) == [r[1] for r in rows]
    # without a gap limit, any amount behind counts
    st, _, _ = ref.run("none max_gap_ms=0", np.array([10, 20, 5, 6, 7, 8]) * ms, q[:6])
    assert list(st) == [ref.OK, ref.OK, R, R, T, ref.OK]


def test_guard_position_range():
    """|p| <= QF_POSITION_MAX (float32 1e12) per component; beyond, and NaN/Inf:
    reject_nonfinite. The max_gap_ms setting is range-checked (int64 ns)."""
    lim = float(np.float32(1e12))
    ps = [[lim, -lim, 0], [np.nextafter(lim, np.inf), 0, 0], [0, -3e38, 0], [0, 0, np.nan], [1, 2, 3]]
    t = np.arange(1, 6, dtype=np.int64) * 1_000_000
    q = np.tile([1.0, 0, 0, 0], (5, 1))
    st, _, po = ref.run("none", t, q, np.array(ps, dtype=np.float64))
    nf = ref.REJECT_NONFINITE
    assert list(st) == [ref.OK, nf, nf, nf, ref.OK]
    np.testing.assert_array_equal(po[2], [lim, -lim, 0])
    for bad in ("-1e30", "1e30", "9.1e9", "-9.1e9"):
        with pytest.raises(ref.SettingsError):
            ref.parse(f"none max_gap_ms={bad}")
    assert ref.parse("none max_gap_ms=-9e9").max_gap_ns == int(float(np.float32(-9e9)) * 1e6)
