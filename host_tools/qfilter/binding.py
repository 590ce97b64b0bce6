# SPDX-License-Identifier: MIT
"""Thin ctypes binding to libqfilter.so. Nothing here re-implements a filter:
every number comes from the C library.

The shared library is, in this order: ``libqfilter.so`` inside this package
(the wheel ships one, compiled from src/ with the Makefile's flags), the file
named by $QFILTER_LIB, or build/libqfilter.so of the source checkout this
package sits in.
"""
from __future__ import annotations

import ctypes as C
import os
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

_HERE = Path(__file__).resolve().parent
_ROOT = _HERE.parents[1]
LIB_NAME = "libqfilter.so"


def library_candidates() -> List[Path]:
    """Where the library is looked for, in order (see the module text)."""
    out = [_HERE / LIB_NAME]
    env = os.environ.get("QFILTER_LIB")
    if env:
        out.append(Path(env))
    out.append(_ROOT / "build" / LIB_NAME)
    return out


def _load() -> C.CDLL:
    tried = []
    for path in library_candidates():
        if not path.is_file():
            tried.append(f"{path} (not found)")
            continue
        try:
            return C.CDLL(str(path))
        except OSError as err:
            tried.append(f"{path} ({err})")
    raise ImportError(
        "qfilter: cannot load the C library libqfilter.so; set QFILTER_LIB to its path "
        "(e.g. QFILTER_LIB=build/libqfilter.so after `make lib`) or install the wheel, "
        "which ships it. Tried: " + "; ".join(tried))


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


def _sig(name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


_sig("qf_status_str", C.c_char_p, C.c_int)
_sig("qf_family_name", C.c_char_p, C.c_int)
# The names the C library gives: {code: qf_status_str(code)} for every qf_status
# (codes 0..255, those it does not call "unknown"), and the families in qf_family
# order (qf_family_name until NULL: include/qfilter/families.def).
STATUS = {code: name for code, name in ((c, lib.qf_status_str(c).decode()) for c in range(256))
          if name != "unknown"}


def _family_names() -> Tuple[str, ...]:
    names = []
    for i in range(256):
        name = lib.qf_family_name(i)
        if name is None:
            break
        names.append(name.decode())
    return tuple(names)


FAMILIES = _family_names()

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
_sig("qf_chain_run", C.c_int, C.c_void_p, C.c_void_p, C.c_size_t, C.c_void_p, C.c_void_p)
_sig("qf_chain_run_f64", C.c_int, C.c_void_p, C.c_size_t, C.c_void_p, C.c_void_p, C.c_void_p,
     C.c_void_p, C.c_void_p, C.c_void_p, C.c_void_p)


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


def parse_config(settings: str) -> C.Array:
    """A qf_config buffer from settings text ("spfir predict=2"), parsed by
    the library's qf_config_parse on top of the defaults."""
    cfg = (C.c_char * _CHAIN_SIZE)()
    err = C.c_size_t(0)
    st = lib.qf_config_defaults(cfg, 0)
    if st:
        raise QfError(status_str(st))
    st = lib.qf_config_parse(cfg, settings.encode(), C.byref(err))
    if st:
        from .options import explain_setting_error

        raise QfError(f"bad settings {' '.join(settings.split())!r}: "
                      f"{explain_setting_error(settings, err.value)}")
    return cfg


def make_sample(t_ns: int, q, p=None, flags: int = 0) -> Sample:
    s = Sample(int(t_ns), quat(q), vec3(p if p is not None else (0, 0, 0)), flags)
    if p is not None:
        s.flags |= SAMPLE_POSITION
    return s


class Chain:
    """A filter chain built from settings text, e.g. "spfir predict=2"."""

    def __init__(self, settings: str = "none") -> None:
        self._cfg = parse_config(settings)
        self._chain = (C.c_char * _CHAIN_SIZE)()
        st = lib.qf_chain_init(self._chain, self._cfg)
        if st:
            raise QfError(f"init failed: {status_str(st)}")
        self.settings = settings
        self._bufs: List[Optional[np.ndarray]] = [None]  # run_f32's qf_sample buffer

    def reset(self) -> None:
        lib.qf_chain_reset(self._chain)

    def step(self, t_ns: int, q: ArrayLike, p: Optional[ArrayLike] = None,
             flags: int = 0) -> Tuple[int, np.ndarray, np.ndarray]:
        s = make_sample(t_ns, q, p, flags)
        out = Pose()
        st = lib.qf_chain_step(self._chain, C.byref(s), C.byref(out))
        return st, out.q.to_np(), out.p.to_np()

    def peek(self, tau: float) -> Tuple[int, np.ndarray, np.ndarray]:
        out = Pose()
        st = lib.qf_chain_peek(self._chain, tau, C.byref(out))
        return st, out.q.to_np(), out.p.to_np()

    def run(self, t_ns: ArrayLike, q: ArrayLike, p: Optional[ArrayLike] = None,
            flags: Optional[ArrayLike] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Filter whole arrays in one C call (qf_chain_run_f64, which converts
        numpy's float64 rows itself): t_ns (N,), q (N,4), p (N,3) or None,
        flags (N,) or None (default: QF_SAMPLE_POSITION when p is given).
        Returns (status (N,) int32, q_out (N,4), p_out (N,3)), float64 holding
        the library's float32 outputs exactly."""
        t = np.ascontiguousarray(t_ns, dtype=np.int64).reshape(-1)
        n = len(t)
        qa = np.ascontiguousarray(q, dtype=np.float64)
        if qa.shape != (n, 4):
            raise ValueError(f"q must have shape ({n}, 4), not {qa.shape}")
        pa = None if p is None else np.ascontiguousarray(p, dtype=np.float64)
        if pa is not None and pa.shape != (n, 3):
            raise ValueError(f"p must have shape ({n}, 3), not {pa.shape}")
        fa = None if flags is None else np.ascontiguousarray(flags, dtype=np.uint32)
        if fa is not None and fa.shape != (n,):
            raise ValueError(f"flags must have shape ({n},), not {fa.shape}")
        q_out = np.empty((n, 4))
        p_out = np.empty((n, 3))
        status = np.empty(n, dtype=np.int32)
        st = lib.qf_chain_run_f64(self._chain, n, t.ctypes.data, qa.ctypes.data,
                                  None if pa is None else pa.ctypes.data,
                                  None if fa is None else fa.ctypes.data, q_out.ctypes.data,
                                  p_out.ctypes.data, status.ctypes.data)
        if st:
            raise QfError(f"qf_chain_run_f64: {status_str(st)}")
        return status, q_out, p_out

    def run_f32(self, t_ns: ArrayLike, q: ArrayLike, p: Optional[ArrayLike] = None,
                flags: Optional[ArrayLike] = None) -> Tuple[np.ndarray, np.ndarray]:
        """As run, the outputs as the library wrote them: (status (N,) int32,
        out (N,7) float32 = qw qx qy qz px py pz)."""
        return self._run(t_ns, q, p, flags)

    def _run(self, t_ns, q, p, flags):
        # the qf_sample buffer is kept between
        # calls: fresh multi-megabyte arrays cost a page fault per 4 KiB,
        # about as much as a cheap filter's step (make bench)
        rec = _samples(t_ns, q, p, flags, self._scratch(0, len(np.asarray(t_ns).reshape(-1))))
        n = len(rec)
        out = np.empty((n, 7), dtype=np.float32)
        status = np.empty(n, dtype=np.int32)
        st = lib.qf_chain_run(self._chain, rec.ctypes.data, n, out.ctypes.data,
                              status.ctypes.data)
        if st:
            raise QfError(f"qf_chain_run: {status_str(st)}")
        return status, out

    def _scratch(self, k: int, n: int, width: int = 10) -> np.ndarray:
        b = self._bufs[k]
        if b is None or len(b) < n:
            b = self._bufs[k] = np.empty((max(n, 1), width), dtype=np.float32)
        return b[:n]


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


# qf_sample as 10 float32 words (t_ns in words 0-1, q 2-5, p 6-8, flags 9)
# and qf_pose as 7, so whole captures convert without a Python loop
_SAMPLE_WORDS = 10
assert (Sample.t_ns.offset, Sample.q.offset, Sample.p.offset, Sample.flags.offset,
        C.sizeof(Sample), C.sizeof(Pose)) == (0, 8, 24, 36, 40, 28), "qf_sample layout"


def _samples(t_ns: ArrayLike, q: ArrayLike, p: Optional[ArrayLike] = None,
             flags: Optional[ArrayLike] = None, buf: Optional[np.ndarray] = None) -> np.ndarray:
    """qf_sample records of whole arrays, as an (N, 10) float32 buffer with
    qf_sample's layout (float64 inputs rounded to float32 as a C cast does),
    written into buf when given."""
    t = np.asarray(t_ns, dtype=np.int64).reshape(-1)
    n = len(t)
    q = np.asarray(q)
    if q.shape != (n, 4):
        raise ValueError(f"q must have shape ({n}, 4), not {q.shape}")
    if buf is None:
        buf = np.empty((n, _SAMPLE_WORDS), dtype=np.float32)
    assert buf.shape == (n, _SAMPLE_WORDS) and buf.flags.c_contiguous
    buf[:, 0:2].view(np.int64)[:, 0] = t
    buf[:, 2:6] = q
    fl = buf[:, 9].view(np.uint32)
    if flags is None:
        fl[:] = 0
    else:
        f = np.asarray(flags, dtype=np.uint32)
        if f.shape != (n,):
            raise ValueError(f"flags must have shape ({n},), not {f.shape}")
        fl[:] = f
    if p is None:
        buf[:, 6:9] = 0.0
    else:
        p = np.asarray(p)
        if p.shape != (n, 3):
            raise ValueError(f"p must have shape ({n}, 3), not {p.shape}")
        buf[:, 6:9] = p
        if flags is None:
            fl[:] = SAMPLE_POSITION
    return buf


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
        rec = _samples(t_ns, q, p, flags)
        n = len(rec)
        samples = rec.ctypes.data_as(C.POINTER(Sample))
        outs = (Pose * n)()
        status = (C.c_int32 * n)()
        st = lib.qf_fx_chain_run_float(self._chain, samples, n, outs, status)
        if st:
            raise QfError(status_str(st))
        raw = np.frombuffer(outs, dtype=np.float32).reshape(n, 7).astype(np.float64)
        return np.frombuffer(status, dtype=np.int32).copy(), raw[:, :4], raw[:, 4:7]
