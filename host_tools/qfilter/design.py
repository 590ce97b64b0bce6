# SPDX-License-Identifier: MIT
"""`qf-design`: an FIR kernel for the tangent-space filter from captures (thesis §4.2).

The command line of qfilter.fir_design (which describes the method): from
noise-only and signal+noise captures it writes PREFIX.json (spectra, gain,
constraints, kernels), PREFIX.settings (settings text for ``qf-replay
--config`` and ``qf_config_parse``), PREFIX.h (a C header with the same text and
the kernel as a float array) and, with --plots, the PNG plots.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from . import capture as qc
from . import fir_design as qd
from . import usable
from .streams import load_stream


# ---- CLI -----------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="qf-design", description="Design a tangent-space FIR kernel from captures "
        "(thesis §4.2.2). A capture is PATH or PATH:DEVICE (device of a multi-device PSS).")
    ap.add_argument("--signal", action="append", required=True, metavar="CAPTURE",
                    help="signal+noise capture (object moved); repeatable")
    ap.add_argument("--noise", action="append", required=True, metavar="CAPTURE",
                    help="noise-only capture (object held still); repeatable")
    ap.add_argument("--order", type=int, default=4, help="filter order (taps - 1), default 4")
    ap.add_argument("--segment", type=int, default=qd.DEFAULT_SEGMENT,
                    help="Welch segment length in samples (default 256; 128/256/512 differ)")
    ap.add_argument("--asymmetric", type=int, default=4, metavar="K",
                    help="also design the truncated asymmetric kernel of K+1 taps (default 4)")
    ap.add_argument("--kernel", default="constrained",
                    choices=["constrained", "direct", "binomial", "asymmetric",
                             "asymmetric_binomial"],
                    help="which kernel goes into the settings file (default constrained)")
    ap.add_argument("--out", type=Path, default=Path("design"),
                    help="output prefix: PREFIX.json, PREFIX.settings, PREFIX.h (default design)")
    ap.add_argument("--plots", type=Path, default=None, help="directory for the PNG plots")
    ap.add_argument("--mean-interval", action="store_true",
                    help="divide displacements by the mean interval, not each Δt_j (with a "
                         "jittering clock, Δt_j modulates the motion's velocity into broadband "
                         "power the filters cannot remove, fig 4.7)")
    ap.add_argument("--compare-segments", action="store_true",
                    help="design with segments 128, 256, 512 and plot/print the difference")
    args = ap.parse_args(argv)
    if not 1 <= args.order + 1 <= qd.MAX_TAPS:
        ap.error(f"--order must be 0..{qd.MAX_TAPS - 1}")
    if args.segment < qd.MIN_SEGMENT:
        ap.error(f"--segment must be at least {qd.MIN_SEGMENT} samples")
    max_k = 2 * (qd.MAX_TAPS - 1) // 3 // 2 * 2  # 1.5 K + 1 <= MAX_TAPS taps, K even
    if args.asymmetric != 0 and not (2 <= args.asymmetric <= max_k and args.asymmetric % 2 == 0):
        ap.error(f"--asymmetric must be an even number 2..{max_k} (0: none)")
    if args.asymmetric == 0 and args.kernel.startswith("asymmetric"):
        ap.error(f"--kernel {args.kernel} needs --asymmetric K")
    for opt, problem in (("--out", usable.prefix_problem(args.out)),
                         ("--plots", usable.output_dir_problem(args.plots) if args.plots else "")):
        if problem:
            ap.error(f"{opt}: {problem}")
    try:
        signals = [load_stream(s) for s in args.signal]
        noises = [load_stream(s) for s in args.noise]
        des = qd.design(signals, noises, args.order, args.segment, args.asymmetric, args.kernel,
                        args.mean_interval)
        designs = [qd.design(signals, noises, args.order, s, args.asymmetric,
                             mean_interval=args.mean_interval) for s in qd.SEGMENTS
                   ] if args.compare_segments else []
        paths = qd.write_outputs(des, args.out)
    except (ValueError, qc.CaptureError, OSError) as e:
        print(f"qf-design: {e}", file=sys.stderr)
        return 1
    c = des.constraints
    print(f"constraints (rad/sample): -3 dB at {c.omega_cut:.4f}, gain 1 on [0, {c.omega_slope:.4f}],"
          f" gain 0 on [{c.omega_zero:.4f}, {math.pi:.4f}]")
    for name, k in des.kernels.items():
        print(f"{name:>20}: " + " ".join(f"{v:.4f}" for v in k["taps"])
              + (f"  future={k['future']}" if k["future"] >= 0 else ""))
    print(f"settings: {des.settings_text()}")
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    if args.plots:
        usable.make_output_dir(args.plots)
        qd.plot_spectra(des, signals, noises, args.plots / "spectra.png")
        qd.plot_gains(des, args.plots / "gains.png")
        qd.plot_kernels(des, args.plots / "kernels.png")
    if args.compare_segments:
        for d in designs:
            print(f"segment {d.segment:>4}: constrained "
                  + " ".join(f"{v:.4f}" for v in d.kernels["constrained"]["taps"])
                  + f"  (omega_slope {d.constraints.omega_slope:.3f},"
                    f" omega_zero {d.constraints.omega_zero:.3f})")
        if args.plots:
            qd.plot_segments(designs, args.plots / "segments.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
