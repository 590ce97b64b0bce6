# SPDX-License-Identifier: MIT
"""Independent float64 reference of the qfilter chain (guard -> smoother ->
optional predictor), written from the thesis (ch. 3-4) and docs/filters.md,
not from the C sources. It exists to produce golden results and to check the
C library against them.

Conventions as in include/qfilter/types.h: quaternions scalar-first
(w, x, y, z), Hamilton product, log returns the HALF-angle vector,
timestamps int64 ns, statuses the numeric codes of qf_status.

    status, q_out, p_out = run("spfir kernel=1,4,6,4,1 predict=1", t_ns, q, p)

Structure: the guard runs sample by sample (it is a state machine), then
every smoother is computed per *segment* (the accepted samples from one
(re)start to the next), vectorised with numpy where the filter allows it.
Rejected samples change nothing, so each segment is a plain sequence of
accepted samples; their outputs are then spread back, a rejected sample
repeating the previous output.

Settings values are rounded to float32 on parsing, exactly as the C parser
(strtof into float fields) does, so both sides compute the same filter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

# ---- status codes (include/qfilter/types.h) ---------------------------------
OK, WARMUP, RESET_JUMP, RESET_GAP = 0, 1, 2, 3
REJECT_NONFINITE, REJECT_ZERO, REJECT_NONUNIT, REJECT_TIME, REJECT_LOST = 4, 5, 6, 7, 8
ERR_NULL, ERR_PARAM, ERR_ABI = 16, 17, 18
# qf_status_str's names, this module's own copy (test_reference.py checks it
# against the C library's through the binding); golden files write them
STATUS_NAMES = {
    OK: "ok", WARMUP: "warmup", RESET_JUMP: "reset_jump", RESET_GAP: "reset_gap",
    REJECT_NONFINITE: "reject_nonfinite", REJECT_ZERO: "reject_zero",
    REJECT_NONUNIT: "reject_nonunit", REJECT_TIME: "reject_time", REJECT_LOST: "reject_lost",
    ERR_NULL: "err_null", ERR_PARAM: "err_param", ERR_ABI: "err_abi",
}

SAMPLE_POSITION = 0x1
SAMPLE_LOST = 0x2

# the guard's position range (|component| <= QF_POSITION_MAX, the float32
# value of 1e12) and the length of a restarted timeline's run before the
# guard follows it (docs/filters.md, Guard)
POSITION_MAX = float(np.float32(1e12))
RESTART_RUN = 3
# largest |max_gap_ms| the parser accepts (the ns value fits int64)
MAX_GAP_MS_LIMIT = 9.0e9

# the families of include/qfilter/families.def in order, this module's own copy
# (test_reference.py checks it against qf_family_name through the binding)
FAMILIES = ("none", "spfir", "epfir", "des", "kalman", "oneeuro", "adaptive")


class SettingsError(ValueError):
    """Settings text the C parser would refuse (QF_ERR_PARAM)."""


# ---- quaternion maths, float64, vectorised over leading axes ---------------
def qmul(a, b):
    """Hamilton product a*b of (..., 4) arrays."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def qconj(q):
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def qnormalize(q):
    q = np.asarray(q, dtype=np.float64)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def qlog(q):
    """Half-angle vector (theta/2)*n of unit quaternions (..., 4) -> (..., 3)."""
    q = np.asarray(q, dtype=np.float64)
    w = q[..., 0]
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    half = np.arctan2(s, w)
    # half/s -> 1/w as s -> 0 (w -> 1); the series keeps full precision there
    small = s < 1e-8
    safe_s = np.where(small, 1.0, s)
    k = np.where(small, 1.0 / np.where(w == 0, 1.0, w), half / safe_s)
    return v * k[..., None]


def qlog_short(q):
    """qlog of the shorter of q, -q (angle <= pi): a displacement."""
    q = np.asarray(q, dtype=np.float64)
    sign = np.where(q[..., :1] < 0, -1.0, 1.0)
    return qlog(q * sign)


def qexp(v):
    """Unit quaternion exp(v) of half-angle vectors (..., 3) -> (..., 4)."""
    v = np.asarray(v, dtype=np.float64)
    a = np.linalg.norm(v, axis=-1)
    small = a < 1e-8
    # sin(a)/a with its Taylor series below 1e-8 (exact in float64 there)
    sinc = np.where(small, 1.0 - a * a / 6.0, np.sin(a) / np.where(small, 1.0, a))
    return np.concatenate([np.cos(a)[..., None], v * sinc[..., None]], axis=-1)


def qbetween(a, b):
    """a^-1 b for unit quaternions."""
    return qmul(qconj(a), b)


def angle_deg(a, b):
    """Rotation angle in degrees between unit quaternions a and b, q ~ -q."""
    d = np.abs(np.sum(np.asarray(a) * np.asarray(b), axis=-1))
    # 2*atan2(|a^-1 b vector part|, |dot|) is accurate for tiny angles too
    rel = qmul(qconj(a), b)
    s = np.linalg.norm(rel[..., 1:], axis=-1)
    return np.degrees(2.0 * np.arctan2(s, d))


# ---- settings ---------------------------------------------------------------
def _f32(x: float) -> float:
    return float(np.float32(x))


def _parse_float(value: str) -> float:
    try:
        v = float(value)
    except ValueError:
        raise SettingsError(f"not a number: {value!r}") from None
    v = _f32(v)
    if not math.isfinite(v):
        raise SettingsError(f"not finite: {value!r}")
    return v


def _parse_int(value: str) -> int:
    try:
        return int(value, 10)
    except ValueError:
        raise SettingsError(f"not an integer: {value!r}") from None


def binomial_kernel(order: int) -> np.ndarray:
    """C(order, k) / 2^order, k = 0..order (thesis §4.2.2)."""
    if order < 0:
        raise SettingsError("binomial order < 0")
    return np.array([math.comb(order, k) for k in range(order + 1)], dtype=np.float64) / 2.0**order


def asymmetric_kernel(k: int):
    """Thesis §4.3.1: the first k+1 taps of the binomial kernel of order
    1.5k, renormalised. The original centre (index 0.75k, rounded up when
    not integral) stays the centre, so L = ceil(3k/4) past taps and
    R = k - L future taps. Returns (kernel, R)."""
    if k < 2 or k % 2 or 3 * k // 2 + 1 > 33:
        raise SettingsError("asymmetric=K needs K even, 2 <= K <= 20")
    full = binomial_kernel(3 * k // 2)
    a = full[: k + 1]
    past = -(-3 * k // 4)
    return a / a.sum(), k - past


@dataclass
class Config:
    family: str = "none"
    fam: dict = field(default_factory=dict)
    unit_tolerance: float = _f32(0.05)
    max_jump: float = _f32(math.pi / 2)
    max_gap_ns: int = 250_000_000
    predict: Optional[float] = None  # tau when the predictor is chained
    trace: int = 5
    trace_weights: str = "binomial"


# Family defaults as documented in docs/filters.md and the family headers
# (spfir.h/epfir.h, des.h, kalman.h, oneeuro.h). The golden settings spell
# every value out anyway, so golden files do not depend on these.
DEFAULTS = {
    "none": {},
    "spfir": {"kernel": binomial_kernel(4), "future": -1},
    "epfir": {"kernel": binomial_kernel(4), "future": -1},
    "des": {"alpha": _f32(0.3), "tau": 1.0, "interp": "slerp"},
    "kalman": {"model": "cv", "process": _f32(1e-3), "measure": _f32(1e-1), "tau": 0.0},
    "oneeuro": {"min_cutoff": 1.0, "beta": 30.0, "d_cutoff": 1.0, "beta_position": 500.0},
    "adaptive": {"slow": np.arange(1.0, 17.0), "fast": np.arange(1.0, 9.0), "slow_ahead": 0.0,
                 "fast_ahead": 0.0, "speed_lo": _f32(0.2), "speed_hi": _f32(1.5),
                 "speed_window": 6, "speed_lag": 0, "knots": None, "weights": {},
                 "form": "direct"},
}
ADAPTIVE_MAX_TAPS = 32  # QF_ADAPTIVE_MAX_TAPS: the window of n + 1 samples fits QF_MAX_TAPS
ADAPTIVE_MAX_KNOTS = 4  # QF_ADAPTIVE_MAX_KNOTS
ADAPTIVE_MAX_KNOT_TAPS = 2 * ADAPTIVE_MAX_TAPS // ADAPTIVE_MAX_KNOTS  # QF_ADAPTIVE_MAX_KNOT_TAPS
ADAPTIVE_MAX_ABS_WEIGHT = 256.0  # QF_ADAPTIVE_MAX_ABS_WEIGHT: bound on sum |A_k| of a set


def _set_family_key(c: Config, key: str, value: str) -> None:
    f, s = c.family, c.fam
    if f in ("spfir", "epfir"):
        if key == "kernel":
            a = np.array([_parse_float(x) for x in value.split(",")], dtype=np.float64)
            if not 1 <= len(a) <= 33:
                raise SettingsError("kernel length outside 1..QF_MAX_TAPS")
            s["kernel"] = a
        elif key == "future":
            s["future"] = _parse_int(value)
        elif key == "binomial":  # symmetric binomial: also resets future to -1
            order = _parse_int(value)
            if not 0 <= order <= 32:
                raise SettingsError("binomial order outside 0..QF_MAX_TAPS-1")
            s["kernel"], s["future"] = binomial_kernel(order), -1
        elif key == "asymmetric":
            s["kernel"], s["future"] = asymmetric_kernel(_parse_int(value))
        else:
            raise SettingsError(f"unknown {f} key {key!r}")
    elif f == "des":
        if key in ("alpha", "tau"):
            s[key] = _parse_float(value)
        elif key == "interp" and value in ("slerp", "lerp"):
            s[key] = value
        else:
            raise SettingsError(f"bad des key {key}={value}")
    elif f == "kalman":
        if key in ("process", "measure", "tau"):
            s[key] = _parse_float(value)
        elif key == "model" and value in ("cv", "ca"):
            s[key] = value
        else:
            raise SettingsError(f"bad kalman key {key}={value}")
    elif f == "oneeuro":
        if key in ("min_cutoff", "beta", "d_cutoff", "beta_position"):
            s[key] = _parse_float(value)
        else:
            raise SettingsError(f"unknown oneeuro key {key!r}")
    elif f == "adaptive" and s["knots"] is not None and key in (
            "slow", "fast", "slow_binomial", "fast_binomial", "slow_ramp", "fast_ramp"):
        raise SettingsError("adaptive kernel keys are not allowed after knots= (shared storage)")
    elif f == "adaptive":
        if key in ("slow", "fast"):
            a = np.array([_parse_float(x) for x in value.split(",")], dtype=np.float64)
            if not 1 <= len(a) <= ADAPTIVE_MAX_TAPS:
                raise SettingsError("kernel length outside 1..QF_ADAPTIVE_MAX_TAPS")
            s[key] = a
        elif key in ("slow_binomial", "fast_binomial"):
            order = _parse_int(value)
            if not 0 <= order <= ADAPTIVE_MAX_TAPS - 1:
                raise SettingsError("binomial order outside 0..QF_ADAPTIVE_MAX_TAPS-1")
            s[key.split("_")[0]] = binomial_kernel(order)
        elif key in ("slow_ramp", "fast_ramp"):
            length = _parse_int(value)
            if not 1 <= length <= ADAPTIVE_MAX_TAPS:
                raise SettingsError("ramp length outside 1..QF_ADAPTIVE_MAX_TAPS")
            s[key.split("_")[0]] = np.arange(1.0, length + 1.0)
        elif key in ("slow_ahead", "fast_ahead", "speed_lo", "speed_hi"):
            s[key] = _parse_float(value)
        elif key == "ahead":
            s["slow_ahead"] = s["fast_ahead"] = _parse_float(value)
        elif key in ("speed_window", "speed_lag"):
            s[key] = _parse_int(value)
            if key == "speed_lag" and not 0 <= s[key] <= ADAPTIVE_MAX_TAPS - 1:
                raise SettingsError("speed_lag outside 0..QF_ADAPTIVE_MAX_TAPS-1")
        elif key == "form":
            if value not in ("direct", "incremental"):
                raise SettingsError("adaptive form: direct or incremental")
            s["form"] = value
        elif key == "knots":
            a = np.array([_parse_float(x) for x in value.split(",")], dtype=np.float64)
            if not 1 <= len(a) <= ADAPTIVE_MAX_KNOTS or not np.all((a >= 0) & (a <= 180)) \
                    or np.any(np.diff(a) < 0):
                raise SettingsError("knots: 1..4 non-decreasing speeds in [0, 180]")
            if s["knots"] is None:
                s["weights"] = {}  # from the generator form: no sets yet
            s["knots"] = a
        elif key.startswith("weights") and key[7:] in [str(j) for j in range(ADAPTIVE_MAX_KNOTS)]:
            if s["knots"] is None or int(key[7:]) >= len(s["knots"]):
                raise SettingsError("weightsJ needs knots= with more than J knots first")
            a = np.array([_parse_float(x) for x in value.split(",")], dtype=np.float64)
            if not 1 <= len(a) <= ADAPTIVE_MAX_KNOT_TAPS or \
                    not np.sum(np.abs(a)) <= ADAPTIVE_MAX_ABS_WEIGHT:
                raise SettingsError("weights: 1..QF_ADAPTIVE_MAX_KNOT_TAPS, sum |A| bounded")
            s["weights"] = {**s["weights"], int(key[7:]): a}
        else:
            raise SettingsError(f"unknown adaptive key {key!r}")
    else:
        raise SettingsError(f"family {f} has no key {key!r}")


def _defaults(family: str) -> Config:
    if family not in DEFAULTS:
        raise SettingsError(f"unknown family {family!r}")
    fam = {k: (v.copy() if isinstance(v, (np.ndarray, dict)) else v)
           for k, v in DEFAULTS[family].items()}
    return Config(family=family, fam=fam)


def parse(text: str) -> Config:
    """Settings text as qf_config_parse reads it: a leading family name
    selects its defaults, then key=value tokens; '#' starts a comment."""
    c = _defaults("none")
    first = True
    for line in text.splitlines():
        line = line.split("#", 1)[0]
        for tok in line.split():
            if "=" not in tok:
                if not first:
                    raise SettingsError(f"family name {tok!r} not first")
                c = _defaults(tok)
            else:
                key, value = tok.split("=", 1)
                if key == "predict":
                    c.predict = _parse_float(value)
                elif key == "trace":
                    c.trace = _parse_int(value)
                elif key == "trace_weights":
                    if value not in ("binomial", "uniform"):
                        raise SettingsError(f"trace_weights={value}")
                    c.trace_weights = value
                elif key == "unit_tolerance":
                    c.unit_tolerance = _parse_float(value)
                elif key == "max_jump":
                    c.max_jump = _parse_float(value)
                elif key == "max_gap_ms":
                    ms = _parse_float(value)
                    if not abs(ms) <= MAX_GAP_MS_LIMIT:
                        raise SettingsError(f"max_gap_ms={value} outside +-9e9")
                    c.max_gap_ns = int(ms * 1e6)
                else:
                    _set_family_key(c, key, value)
            first = False
    _validate(c)
    return c


def _validate(c: Config) -> None:
    if not 0 < c.unit_tolerance < 1:
        raise SettingsError("unit_tolerance outside (0, 1)")
    if c.max_jump > math.pi:
        raise SettingsError("max_jump > pi")
    if c.predict is not None:
        if not 0 <= c.predict <= 64:
            raise SettingsError("predict tau outside [0, 64]")
        if not 1 <= c.trace <= 64:
            raise SettingsError("trace outside 1..QF_MAX_TRACE")
    s = c.fam
    if c.family in ("spfir", "epfir"):
        a = s["kernel"]
        total = float(np.sum(a))
        if not math.isfinite(total) or abs(total) <= 1e-6 * float(np.sum(np.abs(a))):
            raise SettingsError("kernel sums to zero")
        n = len(a)
        future = (n - 1) // 2 if s["future"] == -1 else s["future"]
        if not 0 <= future <= n - 1:
            raise SettingsError("future outside 0..length-1")
    elif c.family == "des":
        if not 0 < s["alpha"] < 1 or not 0 <= s["tau"] <= 64:
            raise SettingsError("des alpha/tau out of range")
    elif c.family == "kalman":
        if not (1e-12 <= s["process"] <= 1e12 and 1e-12 <= s["measure"] <= 1e12 and 0 <= s["tau"] <= 64):
            raise SettingsError("kalman noise/tau out of range")
    elif c.family == "adaptive" and s["knots"] is not None:
        sets = [s["weights"].get(j) for j in range(len(s["knots"]))]
        if any(a is None for a in sets) or len({len(a) for a in sets}) != 1:
            raise SettingsError("adaptive: one weight set of the same length per knot")
        n = len(sets[0])
        if not (1 <= s["speed_window"] and 0 <= s["speed_lag"] <= n - s["speed_window"]):
            raise SettingsError("speed_window + speed_lag outside 1..weights length")
    elif c.family == "adaptive":
        for k in ("slow", "fast"):
            a = s[k]
            total = float(np.sum(a))
            if not math.isfinite(total) or abs(total) <= 1e-6 * float(np.sum(np.abs(a))):
                raise SettingsError(f"adaptive {k} kernel sums to zero")
        if not (0 <= s["slow_ahead"] <= 64 and 0 <= s["fast_ahead"] <= 64):
            raise SettingsError("adaptive look-ahead outside [0, 64]")
        if not (0 <= s["speed_lo"] <= s["speed_hi"] <= 180):
            raise SettingsError("adaptive speeds outside 0 <= speed_lo <= speed_hi <= 180")
        n = max(len(s["slow"]), len(s["fast"]))
        if not (1 <= s["speed_window"] and 0 <= s["speed_lag"] <= n - s["speed_window"]):
            raise SettingsError("speed_window + speed_lag outside 1..kernel length")
    elif c.family == "oneeuro":
        if not s["min_cutoff"] > 0 or s["beta"] < 0 or not s["d_cutoff"] > 0 or s["beta_position"] < 0:
            raise SettingsError("oneeuro parameters out of range")


# ---- the guard --------------------------------------------------------------
@dataclass
class Guarded:
    """Per input sample: status, accepted mask, clean q/p (valid where
    accepted), restart mask (start or reset), has-position mask."""

    status: np.ndarray
    accepted: np.ndarray
    restart: np.ndarray
    q: np.ndarray
    p: np.ndarray
    has_p: np.ndarray


def guard(c: Config, t_ns, q, p=None, flags=None) -> Guarded:
    """Guard rules of docs/filters.md / include/qfilter/guard.h, float64.
    The status of an accepted sample here is the *guard's* verdict: WARMUP
    for a start, RESET_* for a reset, else OK (the filters refine it)."""
    t_ns = np.asarray(t_ns, dtype=np.int64)
    q = np.asarray(q, dtype=np.float64)
    n = len(t_ns)
    if flags is None:
        flags = np.full(n, SAMPLE_POSITION if p is not None else 0, dtype=np.uint32)
    flags = np.asarray(flags, dtype=np.uint32)
    p = np.zeros((n, 3)) if p is None else np.asarray(p, dtype=np.float64)
    status = np.zeros(n, dtype=np.int32)
    accepted = np.zeros(n, dtype=bool)
    restart = np.zeros(n, dtype=bool)
    has_p = np.zeros(n, dtype=bool)
    qc = np.zeros((n, 4))
    pc = np.zeros((n, 3))
    cos_half_jump = math.cos(c.max_jump / 2.0)
    started = False
    t_prev = 0
    q_prev = None
    seg_has_p = False
    p_prev = np.zeros(3)
    run, t_run = 0, 0  # the candidate run of a restarted timeline
    for i in range(n):
        fl = int(flags[i])
        with_p = bool(fl & SAMPLE_POSITION)
        qi = q[i]
        if fl & SAMPLE_LOST:
            status[i] = REJECT_LOST
            continue
        # NaN fails the comparison: one test for non-finite and out of range
        if not np.all(np.isfinite(qi)) or (with_p and not np.all(np.abs(p[i]) <= POSITION_MAX)):
            status[i] = REJECT_NONFINITE
            continue
        norm = math.sqrt(float(qi @ qi))
        if norm < 1e-6:
            status[i] = REJECT_ZERO
            continue
        if abs(norm - 1.0) > c.unit_tolerance:
            status[i] = REJECT_NONUNIT
            continue
        qi = qi / norm
        t = int(t_ns[i])
        timeline_restart = False
        if started and t <= t_prev:
            # a restarted timeline: RESTART_RUN samples in a row, each more
            # than max_gap behind the last accepted one (any amount without
            # a gap limit), each later than the previous candidate by at most
            # max_gap; a repeat of the newest candidate changes nothing
            gap = c.max_gap_ns if c.max_gap_ns > 0 else None
            if t_prev - t <= (gap or 0):
                status[i] = REJECT_TIME  # duplicate or reordering
                continue
            if run and t == t_run:
                status[i] = REJECT_TIME
                continue
            if run and t > t_run and (gap is None or t - t_run <= gap):
                run += 1
            else:
                run = 1
            t_run = t
            if run < RESTART_RUN:
                status[i] = REJECT_TIME
                continue
            timeline_restart = True
        if not started:
            st = WARMUP
        elif timeline_restart or (c.max_gap_ns > 0 and t - t_prev > c.max_gap_ns):
            st = RESET_GAP
        else:
            st = OK
        if started:
            d = float(q_prev @ qi)
            if d < 0:  # antipodal sign continuity (thesis §3.2)
                qi = -qi
                d = -d
            if st == OK and c.max_jump > 0 and d < cos_half_jump:
                st = RESET_JUMP
        if st != OK:
            restart[i] = True
            seg_has_p = False
        if with_p:
            seg_has_p = True
            p_prev = p[i].copy()
        started = True
        run = 0
        t_prev = t
        q_prev = qi
        status[i] = st
        accepted[i] = True
        qc[i] = qi
        has_p[i] = seg_has_p
        pc[i] = p_prev if seg_has_p else 0.0  # zero until this segment saw one
    return Guarded(status, accepted, restart, qc, pc, has_p)


# ---- smoothers, one segment (accepted samples since a (re)start) ------------
# Each takes the segment's times t (n,), sign-aligned unit q (n, 4) and
# positions p (n, 3) with k0 the index of the first sample carrying one
# (None: no positions). A position stream starting after the (re)start is
# filtered as if it started there (docs/filters.md). Each returns
# (q_out, p_out with zeros before k0, warm-up length W).
def _fir_taps(c: Config):
    a = np.asarray(c.fam["kernel"], dtype=np.float64)
    a = a / a.sum()
    n = len(a)
    future = (n - 1) // 2 if c.fam["future"] == -1 else c.fam["future"]
    return a, n - 1 - future, future


def _padded(x, pad):
    """The segment with `pad` copies of its first sample in front: the
    history before the start is the first sample held still."""
    return np.concatenate([np.repeat(x[:1], pad, axis=0), x], axis=0)


def _windows(x, n):
    """(N, n, d) sliding windows, oldest first, of a (N + n - 1, d) array."""
    return np.lib.stride_tricks.sliding_window_view(x, n, axis=0).transpose(0, 2, 1)


def _positions(p, k0, fn):
    """fn over the position stream p[k0:]; zero before k0."""
    out = p.copy()
    if k0 is not None:
        out[k0:] = fn(p[k0:])
    return out


def _fir_positions(a, p, k0):
    n = len(a)
    return _positions(p, k0, lambda s: np.einsum("m,imd->id", a, _windows(_padded(s, n - 1), n)))


def spfir_segment(c, t, q, p, k0):
    """Lee-Shin offset filtering in its p-signal form (eq. 3.4, 3.8):
    p_j = p_0 + sum log(q_k^-1 q_{k+1}), H(q_c) = q_c exp(sum a_m (p_{c+m} - p_c)).
    (The C library uses the equivalent b-mask form, eq. 3.10-3.12.)"""
    a, L, R = _fir_taps(c)
    n = len(a)
    qq = _padded(q, n - 1)
    omega = qlog(qbetween(qq[:-1], qq[1:]))
    psig = np.concatenate([np.zeros((1, 3)), np.cumsum(omega, axis=0)], axis=0)
    win = _windows(psig, n)  # window of sample i: padded indices i .. i+n-1
    centre = win[:, L, :]
    gain = np.einsum("m,imd->id", a, win - centre[:, None, :])
    q_out = qmul(qq[L : L + len(q)], qexp(gain))
    return q_out, _fir_positions(a, p, k0), n


def epfir_segment(c, t, q, p, k0):
    """normalise(sum a_m q_{c+m}) over the sign-aligned window; centre
    sample when the sum is degenerate."""
    a, L, R = _fir_taps(c)
    n = len(a)
    qq = _padded(q, n - 1)
    s = np.einsum("m,imd->id", a, _windows(qq, n))
    norm = np.linalg.norm(s, axis=1)
    centre = qq[L : L + len(q)]
    bad = norm < 1e-6
    q_out = np.where(bad[:, None], centre, s / np.where(bad, 1.0, norm)[:, None])
    return q_out, _fir_positions(a, p, k0), n


def _exp_smooth(x, alpha):
    """S_i = alpha x_i + (1 - alpha) S_{i-1} with S_0 = x_0."""
    out = np.empty_like(x)
    s = x[0].copy()
    b = 1.0 - alpha
    for i in range(len(x)):
        s = alpha * x[i] + b * s
        out[i] = s
    return out


def des_segment(c, t, q, p, k0):
    """Double exponential smoothing, thesis eq. 4.7 (norm, not ceiling, and
    tau >= 0; see docs/filters.md)."""
    alpha, tau, interp = c.fam["alpha"], c.fam["tau"], c.fam["interp"]
    S = _exp_smooth(q, alpha)
    S2 = _exp_smooth(S, alpha)
    k = alpha / (1.0 - alpha)

    def qhat(h):
        return (2.0 + h * k) * S - (1.0 + h * k) * S2

    lo, hi = math.floor(tau), math.ceil(tau)
    rho = tau - lo
    a_lo, a_hi = qhat(lo), qhat(hi)
    n_lo = np.linalg.norm(a_lo, axis=1)
    n_hi = np.linalg.norm(a_hi, axis=1)
    bad = (n_lo < 1e-6) | (n_hi < 1e-6)
    q_lo = a_lo / np.where(bad, 1.0, n_lo)[:, None]
    q_hi = a_hi / np.where(bad, 1.0, n_hi)[:, None]
    if rho == 0:
        out = q_lo
    elif interp == "slerp":
        out = qmul(q_lo, qexp(rho * qlog(qbetween(q_lo, q_hi))))
    else:
        mix = (1.0 - rho) * q_lo + rho * q_hi
        n_mix = np.linalg.norm(mix, axis=1)
        bad |= n_mix < 1e-6
        out = mix / np.where(bad, 1.0, n_mix)[:, None]
    out = np.where(bad[:, None], q, out)

    def pos(s):
        Sp = _exp_smooth(s, alpha)
        return (2.0 + tau * k) * Sp - (1.0 + tau * k) * _exp_smooth(Sp, alpha)

    return out, _positions(p, k0, pos), 1


def _kalman_run(z, model, process, measure):
    """Full-matrix Kalman filter, thesis eq. 4.3-4.6: state (q, v[, a]) of
    d components each, A as eq. 4.4 prints it (q += v, v += a, no 1/2),
    H selects q, Q = process*I, R = measure*I. Start x = (z_0, 0, 0),
    P = measure*I, no update on the start sample. Returns the states and
    the gain matrices K_i (K_0 = 0)."""
    n, d = z.shape
    orders = 2 if model == "cv" else 3
    T = np.eye(orders) + np.eye(orders, k=1)
    A = np.kron(T, np.eye(d))
    m = orders * d
    H = np.zeros((d, m))
    H[:, :d] = np.eye(d)
    Q = process * np.eye(m)
    Rm = measure * np.eye(d)
    x = np.zeros(m)
    x[:d] = z[0]
    P = measure * np.eye(m)
    states = np.empty((n, m))
    gains = np.zeros((n, m, d))
    states[0] = x
    I = np.eye(m)
    for i in range(1, n):
        x = A @ x
        P = A @ P @ A.T + Q
        S = H @ P @ H.T + Rm
        K = P @ H.T @ np.linalg.inv(S)
        x = x + K @ (z[i] - H @ x)
        P = (I - K @ H) @ P
        states[i] = x
        gains[i] = K
    return states, gains


def _kalman_positions(p, gains, orders):
    """Positions with the orientation filter's gains ("same gains"): the
    noise is isotropic, so every component shares the gain column
    K[q, v, a rows of component 0, column 0]. Starts at (p, 0, 0)."""
    n = len(p)
    T = np.eye(orders) + np.eye(orders, k=1)
    k = gains[:, [4 * j for j in range(orders)], 0]  # (n, orders)
    x = np.zeros((orders, 3))
    x[0] = p[0]
    out = np.empty((n, orders, 3))
    out[0] = x
    for i in range(1, n):
        x = T @ x
        x = x + np.outer(k[i], p[i] - x[0])
        out[i] = x
    return out


def kalman_segment(c, t, q, p, k0):
    s = c.fam
    tau = s["tau"]
    orders = 2 if s["model"] == "cv" else 3
    states, gains = _kalman_run(q, s["model"], s["process"], s["measure"])
    y = states[:, :4] + tau * states[:, 4:8]
    if orders == 3:
        y = y + tau * (tau - 1.0) / 2.0 * states[:, 8:12]
    norm = np.linalg.norm(y, axis=1)
    bad = norm < 1e-6
    q_out = np.where(bad[:, None], q, y / np.where(bad, 1.0, norm)[:, None])
    p_out = p.copy()
    if k0 is not None:
        xs = _kalman_positions(p[k0:], gains[k0:], orders)
        yp = xs[:, 0] + tau * xs[:, 1]
        if orders == 3:
            yp = yp + tau * (tau - 1.0) / 2.0 * xs[:, 2]
        p_out[k0:] = yp
    return q_out, p_out, 1


def _one_euro_alpha(f, dt):
    return 1.0 / (1.0 + 1.0 / (2.0 * math.pi * f * dt))


def oneeuro_segment(c, t, q, p, k0):
    """1€ filter on SO(3) as docs/filters.md states it (slerp towards the
    input by alpha(f_c), cut-off driven by the filtered full-angle speed);
    positions: the linear 1€ with beta_position."""
    s = c.fam
    mc, beta, dc, beta_p = s["min_cutoff"], s["beta"], s["d_cutoff"], s["beta_position"]
    n = len(q)
    q_out = np.empty((n, 4))
    qh = q[0].copy()
    wh = np.zeros(3)
    q_out[0] = qh
    for i in range(1, n):
        dt = (int(t[i]) - int(t[i - 1])) * 1e-9
        delta = qlog(qbetween(qh, q[i]))
        w = 2.0 * delta / dt
        wh = wh + _one_euro_alpha(dc, dt) * (w - wh)
        fc = mc + beta * float(np.linalg.norm(wh))
        qh = qmul(qh, qexp(_one_euro_alpha(fc, dt) * delta))
        q_out[i] = qh
    p_out = p.copy()
    if k0 is not None:
        ph = p[k0].copy()
        vh = np.zeros(3)
        p_out[k0] = ph
        for i in range(k0 + 1, n):
            dt = (int(t[i]) - int(t[i - 1])) * 1e-9
            v = (p[i] - ph) / dt
            vh = vh + _one_euro_alpha(dc, dt) * (v - vh)
            fcp = mc + beta_p * float(np.linalg.norm(vh))
            ph = ph + _one_euro_alpha(fcp, dt) * (p[i] - ph)
            p_out[i] = ph
    return q_out, p_out, 1


def adaptive_coefficients(kernel, ahead, n):
    """Weights A_1..A_n on the offsets x_k = log(q_i^-1 q_{i-k}) of the adaptive
    filter (docs/filters.md): the straight line fitted to the offsets by least
    squares weighted with the kernel c (by age, c_0 newest, zero-padded), read at
    age -ahead. With D = sum k c_k and V = sum c_k (k - D)^2:
    A_k = c_k (1 - (ahead + D)(k - D)/V); V = 0 (one tap) leaves A_k = c_k."""
    c = np.zeros(n + 1)
    a = np.asarray(kernel, dtype=np.float64)
    a = a / a.sum()
    c[: len(a)] = a[::-1]
    k = np.arange(n + 1)
    d = float(np.sum(k * c))
    v = float(np.sum(c * (k - d) ** 2))
    if v <= 1e-6:
        return c[1:]
    return (c * (1.0 - (ahead + d) * (k - d) / v))[1:]


def adaptive_hats(speed, knots):
    """phi_j(v) (len(v), K): the piecewise-linear hat functions of the knots,
    a partition of unity, constant beyond the end knots (docs/filters.md). At a
    repeated knot (zero span) the step goes to the later set at v >= knot."""
    v = np.asarray(speed, dtype=np.float64)
    kn = np.asarray(knots, dtype=np.float64)
    phi = np.zeros((len(v), len(kn)))
    if len(kn) == 1:
        phi[:, 0] = 1.0
        return phi
    # segment: the last inner knot not above v (0 .. K-2)
    seg = np.zeros(len(v), dtype=int)
    for j in range(1, len(kn) - 1):
        seg[v >= kn[j]] = j
    lo, hi = kn[seg], kn[seg + 1]
    span = hi - lo
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span > 0, np.clip((v - lo) / np.where(span > 0, span, 1.0), 0.0, 1.0),
                     (v >= lo).astype(np.float64))
    rows = np.arange(len(v))
    phi[rows, seg] += 1.0 - t
    phi[rows, seg + 1] += t
    return phi


def adaptive_segment(c, t, q, p, k0):
    """q_i exp(sum_k A_k(v) x_k), A(v) = sum_j phi_j(v) A^(j) (hat functions of
    the knots; the slow/fast form is the 2-knot case speed_lo, speed_hi with
    A_slow, A_fast), v = 2|log(q_{i-L}^-1 q_{i-L-M})|/M in degrees per sample;
    the history before the start is the first sample held still."""
    s = c.fam
    if s["knots"] is not None:
        knots = s["knots"]
        sets = np.stack([s["weights"][j] for j in range(len(knots))])
        n = sets.shape[1]
    else:
        n = max(len(s["slow"]), len(s["fast"]))
        knots = np.array([s["speed_lo"], s["speed_hi"]])
        sets = np.stack([adaptive_coefficients(s["slow"], s["slow_ahead"], n),
                         adaptive_coefficients(s["fast"], s["fast_ahead"], n)])
    qq = _padded(q, n)
    win = _windows(qq, n + 1)  # oldest first: win[:, n] is q_i, win[:, n - k] is q_{i-k}
    qi = win[:, n]
    m, lag = s["speed_window"], s["speed_lag"]
    if s["form"] == "incremental":
        # x_k as minus the sum of the k newest displacements w_j = log(q_{j-1}^-1 q_j)
        # (zero in the held-still history), the speed likewise over w_{i-L}..w_{i-L-M+1}
        om = np.stack([qlog_short(qbetween(win[:, n - j - 1], win[:, n - j]))
                       for j in range(n)], axis=1)  # om[:, j] = w_{i-j}
        x = -np.cumsum(om, axis=1)
        xm = -om[:, lag:lag + m].sum(axis=1)
    else:
        x = np.stack([qlog_short(qbetween(qi, win[:, n - k])) for k in range(1, n + 1)], axis=1)
        xm = qlog_short(qbetween(win[:, n - lag], win[:, n - lag - m]))
    speed = np.degrees(2.0 * np.linalg.norm(xm, axis=1) / m)
    w = adaptive_hats(speed, knots) @ sets
    q_out = qmul(qi, qexp(np.einsum("ik,ikd->id", w, x)))

    def pos(seg):
        pw = _windows(_padded(seg, n), n + 1)
        off = np.stack([pw[:, n - k] - pw[:, n] for k in range(1, n + 1)], axis=1)
        return pw[:, n] + np.einsum("ik,ikd->id", w[-len(seg):], off)

    return q_out, _positions(p, k0, pos), n + 1


def none_segment(c, t, q, p, k0):
    return q.copy(), p.copy(), 1


SEGMENT = {
    "none": none_segment,
    "spfir": spfir_segment,
    "epfir": epfir_segment,
    "des": des_segment,
    "kalman": kalman_segment,
    "oneeuro": oneeuro_segment,
    "adaptive": adaptive_segment,
}


# ---- velocity-extrapolation predictor (thesis §4.3.2) -----------------------
def trace_weights(n: int, kind: str) -> np.ndarray:
    if kind == "uniform":
        return np.full(n, 1.0 / n)
    return binomial_kernel(n - 1)


def predict_segment(c, fq, fp, k0):
    """f_i exp(tau vbar_i), vbar_i the weighted mean of the last n
    displacements v_j = log(f_{j-1}^-1 f_j) (oldest first; zero before the
    restart). Positions f_p + tau * dbar over the position outputs (the
    zero before a late position start included, as the C predictor does)."""
    n, tau = c.trace, c.predict
    w = trace_weights(n, c.trace_weights)
    v = np.zeros((len(fq) + n - 1, 3))
    v[n:] = qlog_short(qbetween(fq[:-1], fq[1:]))
    d = np.zeros((len(fq) + n - 1, 3))
    d[n:] = fp[1:] - fp[:-1]
    vbar = np.einsum("k,ikd->id", w, _windows(v, n))
    dbar = np.einsum("k,ikd->id", w, _windows(d, n))
    return qmul(fq, qexp(tau * vbar)), fp + tau * dbar


# ---- the chain --------------------------------------------------------------
def run(settings_text, t_ns, q, p=None, flags=None):
    """Run the chain described by settings_text over whole arrays.

    t_ns (N,) int64 ns; q (N, 4) scalar-first, as recorded (NaN rows,
    sign flips and non-unit values are the guard's business); p (N, 3) or
    None; flags (N,) QF_SAMPLE_* or None (then every sample carries p when
    p is given). Returns (status (N,) int32, q_out (N, 4), p_out (N, 3)).
    """
    c = parse(settings_text) if isinstance(settings_text, str) else settings_text
    g = guard(c, t_ns, q, p, flags)
    n = len(g.status)
    t_ns = np.asarray(t_ns, dtype=np.int64)
    status = g.status.copy()
    q_out = np.zeros((n, 4))
    p_out = np.zeros((n, 3))
    idx = np.flatnonzero(g.accepted)
    if len(idx):
        starts = np.flatnonzero(g.restart[idx])
        bounds = list(starts) + [len(idx)]
        seg = SEGMENT[c.family]
        for b0, b1 in zip(bounds[:-1], bounds[1:]):
            ii = idx[b0:b1]
            hp = np.flatnonzero(g.has_p[ii])
            k0 = int(hp[0]) if len(hp) else None
            fq, fp, W = seg(c, t_ns[ii], g.q[ii], g.p[ii], k0)
            count = np.arange(1, len(ii) + 1)
            st = g.status[ii].copy()
            st[1:] = np.where(count[1:] < W, WARMUP, OK)
            if st[0] == WARMUP and W <= 1:
                st[0] = OK  # a start with nothing to warm up is plain ok
            if c.predict is not None:
                fq, fp = predict_segment(c, fq, fp, k0)
                st = np.where((st == OK) & (count <= c.trace), WARMUP, st)
            status[ii] = st
            q_out[ii] = fq
            p_out[ii] = fp
    # rejected samples repeat the previous output (identity/zero at first)
    last = np.maximum.accumulate(np.where(g.accepted, np.arange(n), -1))
    have = last >= 0
    q_out = np.where(have[:, None], q_out[np.maximum(last, 0)], np.array([1.0, 0, 0, 0]))
    p_out = np.where(have[:, None], p_out[np.maximum(last, 0)], 0.0)
    return status, q_out, p_out
