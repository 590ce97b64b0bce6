"""Thin ctypes binding to libqfilter.so. Nothing here re-implements a filter:
every number comes from the C library.

The shared library is found through $QFILTER_LIB, else build/libqfilter.so
next to the repository root.
"""
from __future__ import annotations

import ctypes as C
import os
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[2]


def _load() -> C.CDLL:
    path = os.environ.get("QFILTER_LIB") or str(_ROOT / "build" / "libqfilter.so")
    return C.CDLL(path)


lib = _load()


class Quat(C.Structure):
    _fields_ = [("w", C.c_float), ("x", C.c_float), ("y", C.c_float), ("z", C.c_float)]

    def to_np(self) -> np.ndarray:
        return np.array([self.w, self.x, self.y, self.z], dtype=np.float64)


class Vec3(C.Structure):
    _fields_ = [("x", C.c_float), ("y", C.c_float), ("z", C.c_float)]

    def to_np(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z], dtype=np.float64)


class Sample(C.Structure):
    _fields_ = [("t_ns", C.c_int64), ("q", Quat), ("p", Vec3), ("flags", C.c_uint32)]


class Pose(C.Structure):
    _fields_ = [("q", Quat), ("p", Vec3)]


SAMPLE_POSITION = 0x1
SAMPLE_LOST = 0x2

STATUS = {
    0: "ok", 1: "warmup", 2: "reset_jump", 3: "reset_gap", 4: "reject_nonfinite",
    5: "reject_zero", 6: "reject_nonunit", 7: "reject_time", 8: "reject_lost",
    16: "err_null", 17: "err_param", 18: "err_abi",
}


def _sig(name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


_sig("qf_status_str", C.c_char_p, C.c_int)
_sig("qf_quat_mul", Quat, Quat, Quat)
_sig("qf_quat_conj", Quat, Quat)
_sig("qf_quat_between", Quat, Quat, Quat)
_sig("qf_quat_dot", C.c_float, Quat, Quat)
_sig("qf_quat_norm", C.c_float, Quat)
_sig("qf_quat_normalize", C.c_int, Quat, C.POINTER(Quat))
_sig("qf_quat_log", Vec3, Quat)
_sig("qf_quat_exp", Quat, Vec3)
_sig("qf_quat_slerp", Quat, Quat, Quat, C.c_float)
_sig("qf_quat_angle", C.c_float, Quat, Quat)
_sig("qf_quat_continuous", Quat, Quat, Quat)
_sig("qf_quat_rotate", Vec3, Quat, Vec3)
_sig("qf_quat_from_matrix", C.c_int, C.POINTER(C.c_float), C.c_int, C.POINTER(Quat))
_sig("qf_quat_to_matrix", None, Quat, C.POINTER(C.c_float))
_sig("qf_chain_sizeof", C.c_size_t)
_sig("qf_config_defaults", C.c_int, C.c_void_p, C.c_int)
_sig("qf_config_parse", C.c_int, C.c_void_p, C.c_char_p, C.POINTER(C.c_size_t))
_sig("qf_chain_init", C.c_int, C.c_void_p, C.c_void_p)
_sig("qf_chain_reset", None, C.c_void_p)
_sig("qf_chain_step", C.c_int, C.c_void_p, C.POINTER(Sample), C.POINTER(Pose))
_sig("qf_chain_peek", C.c_int, C.c_void_p, C.c_float, C.POINTER(Pose))


def status_str(code: int) -> str:
    return lib.qf_status_str(code).decode()


def quat(a) -> Quat:
    a = [float(v) for v in a]
    return Quat(*a)


def vec3(a) -> Vec3:
    a = [float(v) for v in a]
    return Vec3(*a)


# Quaternion maths, one point per call (scalar-first arrays, float64 out).
# For bulk work use the filters; the tests use the test-only batch shim.
def quat_mul(a, b) -> np.ndarray:
    return lib.qf_quat_mul(quat(a), quat(b)).to_np()


def quat_log(q) -> np.ndarray:
    """Half-angle vector of the shortest rotation, |result| <= pi/2."""
    return lib.qf_quat_log(quat(q)).to_np()


def quat_exp(v) -> np.ndarray:
    return lib.qf_quat_exp(vec3(v)).to_np()


def quat_slerp(a, b, t: float) -> np.ndarray:
    return lib.qf_quat_slerp(quat(a), quat(b), float(t)).to_np()


def quat_angle(a, b) -> float:
    """Rotation angle between a and b in radians, [0, pi]."""
    return float(lib.qf_quat_angle(quat(a), quat(b)))


def quat_continuous(prev, q) -> np.ndarray:
    return lib.qf_quat_continuous(quat(prev), quat(q)).to_np()


def quat_rotate(q, v) -> np.ndarray:
    return lib.qf_quat_rotate(quat(q), vec3(v)).to_np()


def quat_to_matrix(q) -> np.ndarray:
    """Row-major 3x3 rotation matrix."""
    m = (C.c_float * 9)()
    lib.qf_quat_to_matrix(quat(q), m)
    return np.array(m, dtype=np.float64).reshape(3, 3)


def quat_from_matrix(m):
    """m: 3x3, 3x4 or 4x4 (rotation in the top-left block).
    Returns (status name, q with w >= 0)."""
    m = np.asarray(m, dtype=np.float32)
    if m.ndim != 2 or m.shape[0] < 3 or m.shape[1] not in (3, 4):
        raise ValueError("expected a 3x3, 3x4 or 4x4 matrix")
    m = np.ascontiguousarray(m)
    out = Quat()
    st = lib.qf_quat_from_matrix(m.ctypes.data_as(C.POINTER(C.c_float)), m.shape[1], C.byref(out))
    return status_str(st), out.to_np()


class QfError(ValueError):
    pass


# qf_config is smaller than qf_chain (which embeds it); the chain size is a
# safe upper bound for both, so one buffer size serves.
_CHAIN_SIZE = lib.qf_chain_sizeof()


def parse_config(settings: str):
    """A qf_config buffer from settings text ("spfir predict=2"), parsed by
    the library's qf_config_parse on top of the defaults."""
    cfg = (C.c_char * _CHAIN_SIZE)()
    err = C.c_size_t(0)
    st = lib.qf_config_defaults(cfg, 0)
    if st:
        raise QfError(status_str(st))
    st = lib.qf_config_parse(cfg, settings.encode(), C.byref(err))
    if st:
        raise QfError(f"bad settings at offset {err.value}: {settings!r} ({status_str(st)})")
    return cfg


def make_sample(t_ns: int, q, p=None, flags: int = 0) -> Sample:
    s = Sample(int(t_ns), quat(q), vec3(p if p is not None else (0, 0, 0)), flags)
    if p is not None:
        s.flags |= SAMPLE_POSITION
    return s


class Chain:
    """A filter chain built from settings text, e.g. "spfir predict=2"."""

    def __init__(self, settings: str = "none"):
        self._cfg = parse_config(settings)
        self._chain = (C.c_char * _CHAIN_SIZE)()
        st = lib.qf_chain_init(self._chain, self._cfg)
        if st:
            raise QfError(f"init failed: {status_str(st)}")
        self.settings = settings

    def reset(self) -> None:
        lib.qf_chain_reset(self._chain)

    def step(self, t_ns: int, q, p=None, flags: int = 0):
        s = make_sample(t_ns, q, p, flags)
        out = Pose()
        st = lib.qf_chain_step(self._chain, C.byref(s), C.byref(out))
        return st, out.q.to_np(), out.p.to_np()

    def peek(self, tau: float):
        out = Pose()
        st = lib.qf_chain_peek(self._chain, tau, C.byref(out))
        return st, out.q.to_np(), out.p.to_np()

    def run(self, t_ns, q, p=None):
        """Filter whole arrays: t_ns (N,), q (N,4), p (N,3) or None.
        Returns (status (N,), q_out (N,4), p_out (N,3))."""
        n = len(t_ns)
        qs = np.empty((n, 4))
        ps = np.empty((n, 3))
        st = np.empty(n, dtype=np.int32)
        for i in range(n):
            st[i], qs[i], ps[i] = self.step(t_ns[i], q[i], None if p is None else p[i])
        return st, qs, ps


# ---- fixed-point build (include/qfilter/fx*.h) -------------------------------
class FxQuat(C.Structure):
    """Q1.30 components."""
    _fields_ = [("w", C.c_int32), ("x", C.c_int32), ("y", C.c_int32), ("z", C.c_int32)]

    def to_np(self) -> np.ndarray:
        return np.array([self.w, self.x, self.y, self.z], dtype=np.float64) / 2.0**30


class FxVec3(C.Structure):
    """Q3.28 tangent vector."""
    _fields_ = [("x", C.c_int32), ("y", C.c_int32), ("z", C.c_int32)]

    def to_np(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z], dtype=np.float64) / 2.0**28


FX_ONE = 1 << 30
FX_VEC_ONE = 1 << 28
FX_TAU_ONE = 1 << 24

_sig("qf_fx_quat_mul", FxQuat, FxQuat, FxQuat)
_sig("qf_fx_quat_between", FxQuat, FxQuat, FxQuat)
_sig("qf_fx_quat_normalise", C.c_int, FxQuat, C.POINTER(FxQuat))
_sig("qf_fx_quat_log", FxVec3, FxQuat)
_sig("qf_fx_quat_exp", FxQuat, FxVec3)
_sig("qf_fx_quat_exp_scaled", FxQuat, FxVec3, C.c_int32)
_sig("qf_fx_quat_from_wire16", FxQuat, C.POINTER(C.c_int16))
_sig("qf_fx_family_supported", C.c_int, C.c_int)
_sig("qf_fx_chain_sizeof", C.c_size_t)
_sig("qf_fx_chain_init", C.c_int, C.c_void_p, C.c_void_p)
_sig("qf_fx_chain_reset", None, C.c_void_p)
_sig("qf_fx_chain_step_float", C.c_int, C.c_void_p, C.POINTER(Sample), C.POINTER(Pose))
_sig("qf_fx_chain_run_float", C.c_int, C.c_void_p, C.POINTER(Sample), C.c_size_t,
     C.POINTER(Pose), C.POINTER(C.c_int32))


# qf_sample as a numpy record (same layout as the ctypes Sample), so whole
# captures convert without a Python loop
_SAMPLE_DTYPE = np.dtype({"names": ["t_ns", "q", "p", "flags"],
                          "formats": [np.int64, (np.float32, 4), (np.float32, 3), np.uint32],
                          "offsets": [Sample.t_ns.offset, Sample.q.offset, Sample.p.offset,
                                      Sample.flags.offset],
                          "itemsize": C.sizeof(Sample)})


def fx_quat(a) -> FxQuat:
    return FxQuat(*[int(round(float(v) * FX_ONE)) for v in a])


def fx_vec3(a) -> FxVec3:
    return FxVec3(*[int(round(float(v) * FX_VEC_ONE)) for v in a])


class FxChain:
    """The fixed-point chain (qf_fx_chain) built from the same settings text
    as Chain: parsed by the float qf_config_parse, converted at init. Float
    samples in and out (qf_fx_chain_step_float)."""

    def __init__(self, settings: str = "none"):
        self._cfg = parse_config(settings)
        self._chain = (C.c_char * lib.qf_fx_chain_sizeof())()
        st = lib.qf_fx_chain_init(self._chain, self._cfg)
        if st:
            raise QfError(f"fixed-point init failed: {status_str(st)}")
        self.settings = settings

    def reset(self) -> None:
        lib.qf_fx_chain_reset(self._chain)

    def step(self, t_ns: int, q, p=None, flags: int = 0):
        s = make_sample(t_ns, q, p, flags)
        out = Pose()
        st = lib.qf_fx_chain_step_float(self._chain, C.byref(s), C.byref(out))
        return st, out.q.to_np(), out.p.to_np()

    def run(self, t_ns, q, p=None, flags=None):
        """Whole arrays in one C call: t_ns (N,), q (N,4), p (N,3) or None,
        flags (N,) or None. Returns (status (N,), q_out (N,4), p_out (N,3))."""
        n = len(t_ns)
        rec = np.zeros(n, dtype=_SAMPLE_DTYPE)
        rec["t_ns"] = np.asarray(t_ns, dtype=np.int64)
        rec["q"] = np.asarray(q, dtype=np.float64)
        fl = np.zeros(n, dtype=np.uint32) if flags is None else np.asarray(flags, dtype=np.uint32)
        if p is not None:
            rec["p"] = np.asarray(p, dtype=np.float64)
            if flags is None:
                fl = fl | SAMPLE_POSITION
        rec["flags"] = fl
        samples = rec.ctypes.data_as(C.POINTER(Sample))
        outs = (Pose * n)()
        status = (C.c_int32 * n)()
        st = lib.qf_fx_chain_run_float(self._chain, samples, n, outs, status)
        if st:
            raise QfError(status_str(st))
        raw = np.frombuffer(outs, dtype=np.float32).reshape(n, 7).astype(np.float64)
        return np.frombuffer(status, dtype=np.int32).copy(), raw[:, :4], raw[:, 4:7]
