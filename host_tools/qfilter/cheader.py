# SPDX-License-Identifier: MIT
"""Typed settings initialisers for the C headers of qf-design and qf-tune.

`initialisers(settings, prefix)` parses a settings text with the library's
own qf_config_parse (through the binding), reads the parsed qf_config back
through ctypes mirrors of the settings structs, and writes them as C
constants: `static const qf_<family>_settings <prefix>_<family>_settings`
(the guard settings folded in, as qf_chain_init does) and, with predict=,
`static const qf_predict_settings <prefix>_predict_settings`. Firmware then
calls qf_<family>_init(&f, &<prefix>_<family>_settings) and needs no parser
(docs/firmware.md). The mirrors are checked against the library's
sizeof(qf_config) at import, and tests/py/test_cheader.py compiles the
constants and checks them against qf_config_parse bit for bit.
"""
from __future__ import annotations

import ctypes as C

from . import binding as qb

FAMILIES = list(qb.FAMILIES)  # qf_family order: the qf_config union's members
qb._sig("qf_max_taps", C.c_int)
qb._sig("qf_config_sizeof", C.c_size_t)
TAPS = qb.lib.qf_max_taps()
AD_TAPS = TAPS - 1  # QF_ADAPTIVE_MAX_TAPS
AD_KNOTS = 4  # QF_ADAPTIVE_MAX_KNOTS
AD_KNOT_TAPS = 2 * AD_TAPS // AD_KNOTS  # QF_ADAPTIVE_MAX_KNOT_TAPS


class Guard(C.Structure):
    _fields_ = [("unit_tolerance", C.c_float), ("max_jump_rad", C.c_float),
                ("max_gap_ns", C.c_int64)]


class NoneS(C.Structure):
    _fields_ = [("guard", Guard)]


class FirS(C.Structure):  # spfir and epfir
    _fields_ = [("length", C.c_int), ("future", C.c_int), ("kernel", C.c_float * TAPS),
                ("guard", Guard)]


class DesS(C.Structure):
    _fields_ = [("alpha", C.c_float), ("tau", C.c_float), ("interp", C.c_int), ("guard", Guard)]


class KalmanS(C.Structure):
    _fields_ = [("model", C.c_int), ("process", C.c_float), ("measure", C.c_float),
                ("tau", C.c_float), ("guard", Guard)]


class OneEuroS(C.Structure):
    _fields_ = [("min_cutoff_hz", C.c_float), ("beta", C.c_float), ("d_cutoff_hz", C.c_float),
                ("beta_position", C.c_float), ("guard", Guard)]


class _Kernels(C.Structure):
    _fields_ = [("slow", C.c_float * AD_TAPS), ("fast", C.c_float * AD_TAPS)]


class _Coef(C.Union):
    _fields_ = [("kernel", _Kernels), ("weights", (C.c_float * AD_KNOT_TAPS) * AD_KNOTS)]


class AdaptiveS(C.Structure):
    _fields_ = [("slow_length", C.c_int), ("fast_length", C.c_int), ("coef", _Coef),
                ("slow_ahead", C.c_float), ("fast_ahead", C.c_float),
                ("speed_lo_deg", C.c_float), ("speed_hi_deg", C.c_float),
                ("speed_window", C.c_int), ("speed_lag", C.c_int), ("knot_count", C.c_int),
                ("knots_deg", C.c_float * AD_KNOTS), ("weight_length", C.c_int * AD_KNOTS),
                ("guard", Guard)]


class PredictS(C.Structure):
    _fields_ = [("tau", C.c_float), ("trace", C.c_int), ("weights", C.c_int)]


STRUCTS = {"none": NoneS, "spfir": FirS, "epfir": FirS, "des": DesS, "kalman": KalmanS,
           "oneeuro": OneEuroS, "adaptive": AdaptiveS}


class _Settings(C.Union):
    _fields_ = [(f, STRUCTS[f]) for f in FAMILIES]


class Config(C.Structure):
    _fields_ = [("family", C.c_int), ("s", _Settings), ("guard", Guard), ("predict", C.c_int),
                ("predictor", PredictS)]


if C.sizeof(Config) != qb.lib.qf_config_sizeof():
    raise ImportError(f"qfilter.cheader: the ctypes qf_config is {C.sizeof(Config)} bytes, the "
                      f"library's {qb.lib.qf_config_sizeof()}: update the mirrors to the headers")

ENUMS = {("des", "interp"): ["QF_INTERP_SLERP", "QF_INTERP_LERP"],
         ("kalman", "model"): ["QF_KALMAN_CV", "QF_KALMAN_CA"],
         ("predict", "weights"): ["QF_TRACE_BINOMIAL", "QF_TRACE_UNIFORM"]}


def _float(v: float) -> str:
    s = "%.9g" % v  # 9 significant digits give the float32 back exactly
    if not any(ch in s for ch in ".en"):
        s += ".0"
    return s + "f"


def _floats(values) -> str:
    return "{" + ", ".join(_float(v) for v in values) + "}"


def _guard(g: Guard) -> str:
    return (f"{{{_float(g.unit_tolerance)}, {_float(g.max_jump_rad)}, "
            f"(int64_t){g.max_gap_ns}}}")


def parse(settings: str) -> Config:
    """The qf_config the library parses from settings text."""
    buf = qb.parse_config(settings)
    return Config.from_buffer_copy(bytes(buf)[:C.sizeof(Config)])


def _family_fields(fam: str, s, guard: Guard) -> list:
    if fam == "none":
        return [".guard = " + _guard(guard)]
    if fam in ("spfir", "epfir"):
        return [f".length = {s.length}", f".future = {s.future}",
                ".kernel = " + _floats(s.kernel[:s.length]), ".guard = " + _guard(guard)]
    if fam == "des":
        return [f".alpha = {_float(s.alpha)}", f".tau = {_float(s.tau)}",
                f".interp = {ENUMS[('des', 'interp')][s.interp]}", ".guard = " + _guard(guard)]
    if fam == "kalman":
        return [f".model = {ENUMS[('kalman', 'model')][s.model]}",
                f".process = {_float(s.process)}", f".measure = {_float(s.measure)}",
                f".tau = {_float(s.tau)}", ".guard = " + _guard(guard)]
    if fam == "oneeuro":
        return [f".min_cutoff_hz = {_float(s.min_cutoff_hz)}", f".beta = {_float(s.beta)}",
                f".d_cutoff_hz = {_float(s.d_cutoff_hz)}",
                f".beta_position = {_float(s.beta_position)}", ".guard = " + _guard(guard)]
    # adaptive: the generator's kernels or the explicit knots' weights
    if s.knot_count == 0:
        coef = (f".coef = {{.kernel = {{.slow = {_floats(s.coef.kernel.slow[:s.slow_length])}, "
                f".fast = {_floats(s.coef.kernel.fast[:s.fast_length])}}}}}")
    else:
        sets = ", ".join(_floats(s.coef.weights[j][:s.weight_length[j]])
                         for j in range(s.knot_count))
        coef = f".coef = {{.weights = {{{sets}}}}}"
    return [f".slow_length = {s.slow_length}", f".fast_length = {s.fast_length}", coef,
            f".slow_ahead = {_float(s.slow_ahead)}", f".fast_ahead = {_float(s.fast_ahead)}",
            f".speed_lo_deg = {_float(s.speed_lo_deg)}",
            f".speed_hi_deg = {_float(s.speed_hi_deg)}", f".speed_window = {s.speed_window}",
            f".speed_lag = {s.speed_lag}", f".knot_count = {s.knot_count}",
            ".knots_deg = " + _floats(s.knots_deg[:max(s.knot_count, 1)]),
            ".weight_length = {" + ", ".join(str(v) for v in s.weight_length) + "}",
            ".guard = " + _guard(guard)]


def _taps_needed(fam: str, s) -> int:
    """The smallest QF_MAX_TAPS the constant fits."""
    if fam in ("spfir", "epfir"):
        return max(5, s.length)
    if fam == "adaptive":
        if s.knot_count == 0:
            return max(5, s.slow_length + 1, s.fast_length + 1)
        return max(5, (max(s.weight_length) * AD_KNOTS + 1) // 2 + 1)
    return 5


def initialisers(settings: str, prefix: str) -> str:
    """C declarations of the typed settings of `settings` (see the module text)."""
    cfg = parse(settings)
    fam = FAMILIES[cfg.family]
    s = getattr(cfg.s, fam)
    fields = ",\n    ".join(_family_fields(fam, s, cfg.guard))
    out = [f"/* The same settings for the typed API, no parser needed (docs/firmware.md):",
           f" *   qf_{fam} f; qf_{fam}_init(&f, &{prefix}_{fam}_settings); qf_{fam}_step(&f, &in, &out);",
           f" * (and with {prefix.upper()}_PREDICT: qf_predict_init(&p, &{prefix}_predict_settings);",
           f" *  after each step qf_predict_step(&p, status, &out, &out)). */",
           f'#include "qfilter/{fam}.h"', '#include "qfilter/predict.h"', "",
           f"QF_STATIC_ASSERT(QF_MAX_TAPS >= {_taps_needed(fam, s)}, {prefix}_settings_fit);",
           f"#define {prefix.upper()}_FAMILY QF_FILTER_{fam.upper()}",
           f"static const qf_{fam}_settings {prefix}_{fam}_settings = {{\n    {fields}}};",
           "/* family-agnostic names of the same, for code that takes whatever was chosen */",
           f"typedef qf_{fam} {prefix}_filter;",
           f"#define {prefix.upper()}_INIT(f) qf_{fam}_init((f), &{prefix}_{fam}_settings)",
           f"#define {prefix.upper()}_STEP qf_{fam}_step"]
    if cfg.predict:
        p = cfg.predictor
        if p.trace > 5:
            out.append(f"QF_STATIC_ASSERT(QF_MAX_TRACE >= {p.trace}, {prefix}_trace_fits);")
        out += [f"#define {prefix.upper()}_PREDICT 1",
                f"static const qf_predict_settings {prefix}_predict_settings = {{"
                f"{_float(p.tau)}, {p.trace}, {ENUMS[('predict', 'weights')][p.weights]}}};"]
    else:
        out.append(f"#define {prefix.upper()}_PREDICT 0")
    return "\n".join(out) + "\n"
