# SPDX-License-Identifier: MIT
"""`qf-tune`: recommend a filter and its settings from a rest and a motion capture
of the user's tracker, for a look-ahead target — without ground truth.

The command line of qfilter.tuning (which describes the method: the error to the
unknown truth estimated from the measurements alone, the candidates, the fitted
adaptive filter); writes PREFIX.settings, PREFIX.h (QF_TUNED_SETTINGS) and
PREFIX.json. ``python -m qfilter.tune --table`` makes the table of docs/tuning.md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Optional

from . import fir_design as qd
from . import streams as qst
from . import tuning as qt
from . import usable


def _qf_error():
    """The binding's QfError (the library is loaded only when a candidate fails)."""
    from . import binding

    return binding.QfError


def lookahead_problem(text: str) -> str:
    """'' if --lookahead TEXT is a count of samples >= 0 or milliseconds >= 0 (finite)."""
    try:
        v = float(text[:-2]) if text.endswith("ms") else int(text)
    except ValueError:
        return f"--lookahead: expected samples (2) or milliseconds (33ms), not {text!r}"
    if not (math.isfinite(v) and 0 <= v <= 1e6):
        return f"--lookahead must be 0..1e6, not {text!r}"
    return ""
def _load(spec: str, device: Optional[str], still: bool) -> qst.Stream:
    """A device of a capture: PATH:DEVICE, else --device N, else the rule of
    every tool (options.default_device) for the motion capture and the
    first device that does not move for the rest capture."""
    from . import capture as qc
    from . import options as qopt

    path, dev = qst.split_device(spec)
    if path == spec and device not in (None, "auto"):
        dev = qopt.parse_device(device)
    elif path == spec:
        q = qc.read(path).q
        dev = qopt.still_device(q) if still else qopt.default_device(q)
    return qst.load_stream(path, dev)


def main(argv=None) -> int:
    from . import options as qopt

    ap = argparse.ArgumentParser(
        prog="qf-tune", description=__doc__.splitlines()[0],
        epilog="Every option is also written NAME=VALUE or --NAME=VALUE ('-' and '_' alike), as "
               "in every tool: lookahead=1 is --lookahead 1.")
    ap.add_argument("--version", action="version", version=qopt.version_text("qf-tune"))
    ap.add_argument("--rest", required=True,
                    help="still capture (PATH or PATH:DEVICE; default device: the first that "
                         "does not move, else --device)")
    ap.add_argument("--motion", required=True,
                    help="motion capture (PATH or PATH:DEVICE; default device: --device)")
    ap.add_argument("--device", default="auto", metavar="N|auto",
                    help="device of a capture given without :DEVICE (default auto: for --motion "
                         f"the first device that moves more than {qopt.MOVE_DEG:g} deg within "
                         f"the first {qopt.MOVE_WINDOW} records, else 0, as in every tool)")
    ap.add_argument("--lookahead", default="0", help="samples, or milliseconds as e.g. 33ms")
    ap.add_argument("--families", nargs="*", default=None,
                    choices=["adaptive", "kalman", "oneeuro"],
                    help="restrict to some of: adaptive kalman oneeuro")
    ap.add_argument("--out", type=Path, default=Path("tuned"), help="output prefix")
    ap.add_argument("--top", type=int, default=5, help="candidates to print")
    try:
        argv = qopt.normalize(list(sys.argv[1:] if argv is None else argv),
                              ("--rest", "--motion", "--device", "--lookahead", "--families",
                               "--out", "--top"), ("--help", "--version"), settings_words=False)
    except qopt.OptionError as err:
        ap.error(str(err))
    args = ap.parse_args(argv)
    out_problem = usable.prefix_problem(args.out)
    for problem in (lookahead_problem(args.lookahead), out_problem and f"--out: {out_problem}"):
        if problem:
            ap.error(problem)
    if args.top < 0:
        ap.error("--top must be >= 0")
    try:
        rest = _load(args.rest, args.device, still=True)
        motion = _load(args.motion, args.device, still=False)
        qd.check_stream(rest, 2)
        qd.check_stream(motion, qd.MAX_TAPS + 1)
        h = qt.lookahead_samples(args.lookahead, motion)
        cov = qt.noise_autocovariance(rest)
        noise_deg = math.degrees(math.sqrt(cov[0]))
        usable.require_finite({"the tracker noise": noise_deg}, f"from {rest.name}")
        rho = qt.noise_correlation(cov)
        try:
            res = qt.tune(rest, motion, h, args.families, progress=qt.progress_bar())
        except _qf_error() as e:  # e.g. a look-ahead beyond a family's maximum
            raise usable.Unusable(f"--lookahead {h} samples: the library refuses a "
                                  f"candidate: {e}") from None
        if not res:
            raise usable.Unusable(f"cannot estimate any candidate's error at look-ahead {h} "
                                  f"from {motion.name} ({len(motion.q)} records)")
        paths = qt.write_outputs(res, args.out, h, noise_deg)
    except (ValueError, OSError) as e:
        print(f"qf-tune: {e}", file=sys.stderr)
        return 1
    print(f"noise {noise_deg:.3f} deg RMS, look-ahead {h} samples")
    print(f"noise correlation (lag 1, from the still capture) {rho:.3f}"
          + ("" if rho != 0.0 else " (white: below the threshold "
             f"{qt.NOISE_CORRELATION_MIN:g})"))
    for e in res[: args.top]:
        print(f"{e.rms_deg:8.4f} deg  {e.settings}")
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def table_main(argv=None) -> int:
    """python -m qfilter.tune --table: the table on the head-motion conditions."""
    from . import report as qr

    ap = argparse.ArgumentParser(prog="qf-tune-table")
    ap.add_argument("--out", type=Path, default=Path("report"))
    ap.add_argument("--shared", type=Path, default=next(
        (b / "shared" for b in (qr.ROOT.parent, qr.ROOT.parents[1])
         if (b / "shared" / "datasets").is_dir()), qr.ROOT.parent / "shared"))
    ap.add_argument("--conditions", nargs="*",
                    default=["head30_0.3", "head30_1", "head60_0.3", "head60_1"])
    ap.add_argument("--bench", type=Path, default=qr.ROOT / "build" / "bench" / "bench.json")
    args = ap.parse_args(argv)
    conds = qr.conditions(args.shared, args.conditions)
    rows = qt.table(conds, progress=lambda r: print(json.dumps(
        {k: v for k, v in r.items() if not k.endswith("settings")}), file=sys.stderr),
        say=lambda text: print(f"qf-tune --table: {text}", file=sys.stderr, flush=True))
    args.out.mkdir(parents=True, exist_ok=True)
    md = qt.table_markdown(rows, args.bench, qr.ROOT / "port" / "cortex-m" / "bounds.txt")
    (args.out / "beyond.md").write_text("# Speed-adaptive filter, auto-tuning and the oracle "
                                        "bounds\n\nRMS error (deg) to the truth on the second "
                                        "half of each capture.\n\n" + md)
    (args.out / "beyond.json").write_text(json.dumps(rows, indent=1) + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["--table"]:
        sys.exit(table_main(sys.argv[2:]))
    sys.exit(main())
