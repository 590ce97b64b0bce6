# SPDX-License-Identifier: MIT
"""`qf-eval`: the thesis's filter evaluation (§5.1) of one filter on one capture.

The command line of qfilter.metrics (which describes the measures: noise
reduction %, lag, overshoot, RMS error to the truth); the filter is the C
library's, through the binding, with the settings text of ``qf-replay``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from . import capture as qc
from . import fir_design as qd
from . import metrics as qm
from . import streams as qst
from . import usable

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


# ---- CLI ---------------------------------------------------------------------------
def settings_from_options(family: Optional[str], config_text: Optional[str],
                          options: Sequence[tuple]) -> str:
    """qf-replay's order: the family's defaults, the --config text, the options."""
    parts = []
    body = "\n".join(ln for ln in (config_text or "").splitlines()
                     if not ln.lstrip().startswith("#"))
    first = body.split()
    names = qm._binding().FAMILIES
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
    err = qo.score(out_q, truth, h, orc.test_index, status == qm.STATUS_OK)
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
        truth = (qm.align_truth(t_ns, qc.read(args.truth, "csv"), name=f"--truth {args.truth}")
                 if args.truth else None)
        if args.design:
            cons = design_constraints(args.design)
        else:
            if args.noise:
                noises = [qst.load_stream(s) for s in args.noise]
            elif truth is not None:
                noises = [qm.residual_noise(t_ns, q, truth)]
            else:
                raise ValueError("need --design, --noise or --truth for the gain model")
            cons = qd.design([qst.Stream(t_ns, q, "capture")], noises, 4, args.segment
                             ).constraints
        ev = qm.Evaluator(t_ns, q, cons, args.segment, truth)
        status, out_q = qm.run_chain(settings, t_ns, q)
        res = ev.metrics(status, out_q)
        if args.oracle:
            if truth is None:
                raise ValueError("--oracle needs --truth")
            res.update(oracle_metrics(status, out_q, q, ev.truth, args.lookahead,
                                      args.oracle_taps, args.oracle_bands))
        n_ok = int(np.sum((status == qm.STATUS_OK) & ev.valid))
        lag_hint = (f"; the lag needs more than {max(qm.LAG_SHIFTS) - min(qm.LAG_SHIFTS)}"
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
