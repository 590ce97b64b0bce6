# SPDX-License-Identifier: MIT
"""`qf-eval`: the thesis's filter evaluation (§5.1) of one filter on one capture.

The filter is the C library's (through the binding, with the settings text of
``qf-replay``); this module only measures:

* **noise reduction %** (§5.1.1, its ten steps): the observed gain
  G_f = P_f/P_m of the angular-velocity spectra of filtered and unfiltered data
  (Welch, as in the design; displacements per sample over the mean interval), clipped at 1 (G_fsupp); squared differences to the
  constraint bands (gain 1 on [0, ω_slope], 0 on [ω_zero, π]); between the bands
  only the excess over the line joining them counts; the RMS over all
  frequencies is ε_f, and p_f = 100·(1 − ε_f/ε_id) with ε_id the same error of
  the identity filter (G = 1): 0 % for the identity, 100 % for a filter whose
  gain is the target.
* **lag** (§5.1.2): the integer shift s minimising the mean squared rotation angle
  between filtered[i] and unfiltered[i − s], refined by the vertex of the
  parabola through the minimum and its neighbours; in samples, negative for
  filters that run ahead (prediction).
* **overshoot** (§5.1.3): the RMS rotation angle (degrees) between the filtered
  signal and the "ideal" signal: the unfiltered capture filtered off-line by a
  non-causal high-order filter designed from the derived gain (a least-squares
  fit of order 32 to the piecewise-linear target of the constraints, run through
  the library's spfir and shifted back by its 16-sample delay).
* **truth_rms_deg**: the RMS rotation angle to the ground truth, when given.

All statistics use the samples whose status is ``ok`` (warm-up, resets and
rejected samples excluded).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
from . import capture as qc
from . import fir_design as qd
from . import streams as qst
from . import quat as Q
from . import usable

IDEAL_ORDER = 32  # QF_MAX_TAPS - 1: the highest order the library's spfir runs
STATUS_OK = 0
REJECT_MIN = 4  # statuses 4..8 are reject_*
LAG_SHIFTS = range(-20, 41)

# qf-replay's named options -> chain keys (host_tools/c/qf_replay.c); every
# other settings key is an option too (options.py: one syntax in every tool)
REPLAY_OPTIONS = {
    "--kernel": "kernel", "--future": "future", "--predict": "predict", "--trace": "trace",
    "--trace-weights": "trace_weights", "--alpha": "alpha", "--tau": "tau",
    "--interp": "interp", "--model": "model", "--process": "process", "--measure": "measure",
    "--min-cutoff": "min_cutoff", "--beta": "beta", "--d-cutoff": "d_cutoff",
}
# qf-eval's own options (besides the settings keys), for options.normalize
VALUE_OPTIONS = ("--device", "--format", "--filter", "--config", "--set", "--truth", "--design",
                 "--noise", "--segment", "--lookahead", "--oracle-taps", "--oracle-bands")
FLAG_OPTIONS = ("--json", "--oracle", "--help", "--version")


def _binding():
    from . import binding

    return binding


def run_chain(settings: str, t_ns: np.ndarray, q: np.ndarray):
    """The C chain over one stream: (status (N,), q_out (N,4))."""
    qb = _binding()
    st, qo, _ = qb.Chain(settings).run(t_ns, q)
    return st, qo


# ---- metric primitives (pure numpy, tested on known answers) ---------------------
def gain_error(omega: np.ndarray, g_f: np.ndarray, cons: qd.Constraints) -> float:
    """Steps 5–9 of §5.1.1: ε_f, the RMS error of the clipped gain against the
    constraints (in-band: squared difference; between bands: squared excess over
    the line joining the band edges)."""
    g = np.minimum(g_f, 1.0)  # step 5
    band1 = omega <= cons.omega_slope
    band2 = omega >= cons.omega_zero
    between = ~band1 & ~band2
    line = cons.target(omega)
    d = np.zeros_like(g)
    d[band1] = (g[band1] - 1.0) ** 2  # step 6
    d[band2] = g[band2] ** 2
    d[between] = np.maximum(g[between] - line[between], 0.0) ** 2  # step 7
    return float(np.sqrt(np.mean(d)))  # steps 8, 9


def noise_reduction_from_gain(omega, g_f, cons: qd.Constraints) -> float:
    """Step 10: 100·(1 − ε_f/ε_id)."""
    e_id = gain_error(omega, np.ones_like(omega), cons)
    if e_id <= 0:
        return 0.0
    return 100.0 * (1.0 - gain_error(omega, g_f, cons) / e_id)


def lag_samples(out_q: np.ndarray, ref_q: np.ndarray, mask: np.ndarray,
                shifts: Sequence[int] = LAG_SHIFTS, ref_valid: Optional[np.ndarray] = None
                ) -> float:
    """§5.1.2: argmin over s of mean angle²(out[i], ref[i − s]) over the i of `mask`
    whose ref[i − s] is a recorded sample (`ref_valid`; a held dropout would bias
    one side), refined by the vertex of the parabola through the minimum and its
    two neighbours."""
    shifts = list(shifts)
    n = len(out_q)
    if ref_valid is None:
        ref_valid = np.ones(n, dtype=bool)
    idx = np.arange(max(max(shifts), 0), n + min(min(shifts), 0))
    idx = idx[mask[idx]]
    if len(idx) == 0:
        return float("nan")
    ms = []
    for s in shifts:
        sel = idx[ref_valid[idx - s]]
        ms.append(np.mean(Q.angle(out_q[sel], ref_q[sel - s]) ** 2))
    ms = np.array(ms)
    if not np.all(np.isfinite(ms)):  # a shift with no sample to compare: no estimate
        return float("nan")
    k = int(np.argmin(ms))
    lag = float(shifts[k])
    if 0 < k < len(ms) - 1:
        denom = ms[k - 1] - 2 * ms[k] + ms[k + 1]
        if denom > 0:
            lag += 0.5 * (ms[k - 1] - ms[k + 1]) / denom
    return lag


def rms_deg(a, b, mask) -> float:
    if not np.any(mask):
        return float("nan")
    return float(np.degrees(np.sqrt(np.mean(Q.angle(a[mask], b[mask]) ** 2))))


# ---- the evaluation context of one capture ----------------------------------------
@dataclass
class Evaluator:
    """Everything one capture needs, computed once; `evaluate(settings)` per filter."""

    t_ns: np.ndarray
    q: np.ndarray  # as recorded (NaN at dropouts): what the chain is fed
    constraints: qd.Constraints
    segment: int = qd.DEFAULT_SEGMENT
    truth: Optional[np.ndarray] = None  # (N,4) aligned with t_ns, or None
    with_oracle: bool = False  # add the held-out error ÷ the look-ahead-0 oracles (needs truth)

    def __post_init__(self):
        self.valid = np.all(np.isfinite(self.q), axis=1)
        self.q_held = qst.hold_valid(self.q)  # the unfiltered reference, sign-continuous
        self.omega, self.p_m = self._spectrum(self.q_held)
        self.ideal_kernel = qd.target_fit(IDEAL_ORDER, self.constraints)
        # non-causal: the output for sample c appears delay samples later. The shift
        # counts accepted samples, so the ideal runs over the recorded rows only
        # (a dropout row in between would shift rows against samples).
        rows = np.nonzero(self.valid)[0]
        st, qi = run_chain(self.kernel_settings(self.ideal_kernel), self.t_ns[rows],
                           self.q[rows])
        delay = IDEAL_ORDER // 2
        self.ideal = np.full((len(self.q), 4), np.nan)
        self.ideal_ok = np.zeros(len(self.q), dtype=bool)
        if len(rows) > delay:
            self.ideal[rows[:-delay]] = qi[delay:]
            self.ideal_ok[rows[:-delay]] = st[delay:] == STATUS_OK
        self.oracle = None
        if self.truth is not None:
            self.truth = qst.sign_continuous(self.truth / np.linalg.norm(self.truth, axis=1,
                                                                      keepdims=True))
            from . import oracle as qo

            if self.with_oracle:
                try:  # the look-ahead-0 bounds (oracle.py), fitted once per capture
                    self.oracle = qo.fit(self.q, self.truth, 0)
                except ValueError:  # too short for the fit: no oracle columns
                    self.oracle = None

    @staticmethod
    def kernel_settings(kernel) -> str:
        return "spfir kernel=" + ",".join(f"{v:.9g}" for v in kernel)

    def _spectrum(self, q: np.ndarray):
        """Angular-velocity spectrum over the rows where the input was valid, the
        displacements divided by the mean interval: the filters act per sample, and a
        division by each jittering Δt_j would modulate the filtered signal with the
        clock's jitter (broadband power no per-sample filter removes: with the
        synthetic 25–40 Hz clock the ideal filter's observed gain would exceed 1 at
        high frequencies and score 26 % instead of 99.8 %)."""
        return qd.velocity_spectrum(self.t_ns[self.valid], q[self.valid], self.segment,
                                    mean_interval=True)

    def metrics(self, status: np.ndarray, out_q: np.ndarray) -> dict:
        ok = (status == STATUS_OK) & self.valid
        _, p_f = self._spectrum(out_q)
        g_f = p_f / np.maximum(self.p_m, 1e-300)
        res = {
            "noise_reduction_pct": noise_reduction_from_gain(self.omega, g_f, self.constraints),
            "lag_samples": lag_samples(out_q, self.q_held, ok, ref_valid=self.valid),
            "overshoot_deg": rms_deg(out_q, np.nan_to_num(self.ideal), ok & self.ideal_ok),
        }
        if self.truth is not None:
            res["truth_rms_deg"] = rms_deg(out_q, self.truth, ok)
        if self.oracle is not None:
            from . import oracle as qo

            held = qo.score(out_q, self.truth, 0, self.oracle.test_index, ok)
            res["heldout_truth_rms_deg"] = held
            res.update(qo.relative(held, self.oracle))
        return res

    def evaluate(self, settings: str) -> dict:
        status, out_q = run_chain(settings, self.t_ns, self.q)
        return self.metrics(status, out_q)


def align_truth(t_ns: np.ndarray, truth: qc.Capture, tol_ns: int = 500_000,
                name: str = "the truth file") -> np.ndarray:
    """Truth rows at the capture's times (nearest within tol_ns; error otherwise)."""
    tt = truth.t_ns
    if len(tt) == 0:
        raise usable.Unusable(f"{name}: no records")
    usable.check_times(tt, name)
    if len(tt) == 1:
        j = np.zeros(len(t_ns), dtype=np.int64)
    else:
        j = np.clip(np.searchsorted(tt, t_ns), 1, len(tt) - 1)
        # |a - b| of int64 times as float64: no overflow for far-apart times
        d0 = np.abs(tt[j - 1].astype(np.float64) - t_ns)
        d1 = np.abs(tt[j].astype(np.float64) - t_ns)
        j = np.where(d0 <= d1, j - 1, j)
    if np.any(np.abs(tt[j].astype(np.float64) - t_ns) > tol_ns):
        raise usable.Unusable(f"{name}: no sample at some capture times")
    q = truth.q[j, 0]
    if not np.all(qst.usable_rows(q)):
        raise usable.Unusable(f"{name}: non-finite or zero quaternions at some capture "
                              "times")
    return q


def residual_noise(t_ns: np.ndarray, q: np.ndarray, truth: np.ndarray) -> qst.Stream:
    """truth⁻¹·measured: a noise-only stream at the capture's times (when the truth
    is known, the spectrum of the noise is that of this residual)."""
    qh = qst.hold_valid(q)
    tr = truth / np.linalg.norm(truth, axis=1, keepdims=True)
    return qst.Stream(t_ns, Q.between(tr, qh), "residual")


# ---- CLI ---------------------------------------------------------------------------
def settings_from_options(family: Optional[str], config_text: Optional[str],
                          options: Sequence[tuple]) -> str:
    """qf-replay's order: the family's defaults, the --config text, the options."""
    parts = []
    body = "\n".join(ln for ln in (config_text or "").splitlines()
                     if not ln.lstrip().startswith("#"))
    first = body.split()
    names = _binding().FAMILIES
    if config_text is not None and first and first[0] in names:
        if family and family != first[0]:
            raise ValueError(f"--filter {family} conflicts with the family named in --config")
        parts.append(config_text)
    else:
        parts.append(family or "none")
        if config_text:
            parts.append(config_text)
    parts += [f"{k}={v}" for k, v in options]
    return "\n".join(parts)


def build_parser() -> argparse.ArgumentParser:
    from . import options as qopt

    ap = argparse.ArgumentParser(
        prog="qf-eval", description="Evaluate one filter on one capture (thesis §5.1): noise "
        "reduction %%, lag (samples), overshoot (deg), RMS error to ground truth (deg).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Settings: every option is also written NAME=VALUE or --NAME=VALUE ('-' and '_' "
        "alike), and every settings key is an option, applied after --config in command-line "
        "order as qf-replay does: --predict 2 = predict=2 = --set predict=2.\n"
        "  chain keys: " + ", ".join(qopt.CHAIN_KEYS) + "\n" +
        "\n".join(f"  keys of {f}: {', '.join(k)}" for f, k in qopt.FAMILY_KEYS.items() if k) +
        "\n(docs/filters.md has their meaning and defaults.)")
    ap.add_argument("capture", type=Path, help="capture file (PSS, CSV or candump -L)")
    ap.add_argument("--version", action="version", version=qopt.version_text("qf-eval"))
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--device", default="auto", metavar="N|auto",
                    help="device of a multi-device capture (default auto: the first device that "
                         f"moves more than {qopt.MOVE_DEG:g} deg within the first "
                         f"{qopt.MOVE_WINDOW} records, else 0; as in every tool)")
    ap.add_argument("--format", default="auto", choices=["auto", "pss", "csv"],
                    help="capture format (default auto)")
    ap.add_argument("--filter", default=None, help="filter family (default none)")
    ap.add_argument("--config", type=Path, default=None, help="settings file (qf_config_parse)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="any settings key (repeatable; the same as KEY=VALUE or --KEY VALUE)")
    ap.add_argument("--truth", type=Path, default=None, help="ground-truth CSV capture")
    g = ap.add_argument_group("gain model (one of; default: the truth residual)")
    g.add_argument("--design", type=Path, default=None, help="PREFIX.json written by qf-design")
    g.add_argument("--noise", action="append", default=[], metavar="CAPTURE",
                   help="noise-only capture (PATH or PATH:DEVICE); repeatable")
    ap.add_argument("--segment", type=int, default=qd.DEFAULT_SEGMENT,
                    help=f"Welch segment length in samples (default {qd.DEFAULT_SEGMENT})")
    o = ap.add_argument_group("oracle bound (needs --truth; host_tools/qfilter/oracle.py)")
    o.add_argument("--oracle", action="store_true",
                   help="fit the linear and speed-adaptive oracles on the first half and report "
                        "the filter's held-out error relative to both")
    o.add_argument("--lookahead", type=int, default=0, metavar="H",
                   help="score against the truth H samples ahead (default 0)")
    o.add_argument("--oracle-taps", type=int, default=16, metavar="N",
                   help="taps of the oracles' filters (default 16)")
    o.add_argument("--oracle-bands", type=int, default=4, metavar="B",
                   help="speed bands of the adaptive oracle (default 4)")
    return ap


def design_constraints(path: Path) -> qd.Constraints:
    """The constraints of a qf-design PREFIX.json (ValueError if it is not one)."""
    try:
        d = json.loads(path.read_text())["constraints"]
        cons = qd.Constraints.from_dict(d)
        vals = [float(cons.omega_cut), float(cons.omega_slope), float(cons.omega_zero)]
    except (ValueError, KeyError, TypeError, IndexError) as e:
        raise usable.Unusable(f"--design {path}: not a qf-design JSON ({type(e).__name__}: "
                              f"{e})") from None
    if usable.non_finite(vals) or not 0 <= cons.omega_slope < cons.omega_zero <= np.pi:
        raise usable.Unusable(f"--design {path}: constraints out of range (need "
                              "0 <= omega_slope < omega_zero <= pi)")
    return cons
def parse_argv(argv):
    """(argparse namespace, ordered (key, value) settings) of a qf-eval command
    line in the syntax of every tool (options.py)."""
    from . import options as qopt

    ap = build_parser()
    try:
        norm = qopt.normalize(argv, VALUE_OPTIONS, FLAG_OPTIONS)
    except qopt.OptionError as err:
        ap.error(str(err))
    args = ap.parse_args(norm)
    try:
        ordered = qopt.settings_pairs([("--set", v) for v in args.set])
    except qopt.OptionError as err:
        ap.error(str(err))
    return args, ordered


def oracle_metrics(status: np.ndarray, out_q: np.ndarray, q: np.ndarray, truth: np.ndarray,
                   h: int, taps: int, bands: int) -> dict:
    """The filter's held-out error at look-ahead h beside both oracles' (oracle.py)."""
    from . import oracle as qo

    orc = qo.fit(q, truth, h, taps, bands)
    err = qo.score(out_q, truth, h, orc.test_index, status == STATUS_OK)
    res = {"lookahead": h, "heldout_truth_rms_deg": err, "oracle_linear_deg": orc.linear_deg,
           "oracle_adaptive_deg": orc.adaptive_deg}
    res.update(qo.relative(err, orc))
    return res


def main(argv=None) -> int:
    from . import options as qopt

    argv = list(sys.argv[1:] if argv is None else argv)
    args, ordered = parse_argv(argv)
    usage_error = build_parser().error
    if args.device != "auto":
        try:
            qopt.parse_device(args.device)
        except qopt.OptionError as err:
            usage_error(str(err))
    if args.segment < qd.MIN_SEGMENT:
        usage_error(f"--segment must be at least {qd.MIN_SEGMENT} samples")
    if args.lookahead < 0 or args.oracle_taps < 2 or args.oracle_bands < 1:
        usage_error("--lookahead must be >= 0, --oracle-taps >= 2, --oracle-bands >= 1")
    try:
        config_text = args.config.read_text() if args.config else None
        settings = settings_from_options(args.filter, config_text, ordered)
        cap = qc.read(args.capture, args.format)
        device = (qopt.default_device(cap.q) if args.device == "auto"
                  else qopt.parse_device(args.device, cap.ndev))
        t_ns, q = cap.t_ns, cap.q[:, device]
        qd.check_stream(qst.Stream(t_ns, q, str(args.capture)))
        truth = (align_truth(t_ns, qc.read(args.truth, "csv"), name=f"--truth {args.truth}")
                 if args.truth else None)
        if args.design:
            cons = design_constraints(args.design)
        else:
            if args.noise:
                noises = [qst.load_stream(s) for s in args.noise]
            elif truth is not None:
                noises = [residual_noise(t_ns, q, truth)]
            else:
                raise ValueError("need --design, --noise or --truth for the gain model")
            cons = qd.design([qst.Stream(t_ns, q, "capture")], noises, 4, args.segment
                             ).constraints
        ev = Evaluator(t_ns, q, cons, args.segment, truth)
        status, out_q = run_chain(settings, t_ns, q)
        res = ev.metrics(status, out_q)
        if args.oracle:
            if truth is None:
                raise ValueError("--oracle needs --truth")
            res.update(oracle_metrics(status, out_q, q, ev.truth, args.lookahead,
                                      args.oracle_taps, args.oracle_bands))
        n_ok = int(np.sum((status == STATUS_OK) & ev.valid))
        lag_hint = (f"; the lag needs more than {max(LAG_SHIFTS) - min(LAG_SHIFTS)}"
                    if "lag_samples" in usable.non_finite(res) else "")
        usable.require_finite(res, f"from {args.capture} ({n_ok} of {len(status)} samples with "
                                   f"status ok{lag_hint})")
    except (ValueError, OSError, qc.CaptureError) as e:
        print(f"qf-eval: {e}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(res, allow_nan=False))
    else:
        print(f"settings: {' '.join(settings.split())}")
        for k, v in res.items():
            print(f"{k:>20}: {v:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
