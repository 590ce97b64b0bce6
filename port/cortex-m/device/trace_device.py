#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Count the instructions of the device loop's frames from an execution trace.

    port/cortex-m/device/trace_device.py [--target m4f|m0plus] [--opt O2]
        [--settings TEXT] [--frames N]

An independent check of the firmware's own cost figures (PROFILE, which
reads SysTick under -icount and subtracts the idle periods): the same
firmware (build/fw/<target>/<opt>/device.elf, `make firmware-device`) runs
in QEMU with a one-instruction-per-block execution trace (-singlestep -d
exec,nochain: every executed instruction is a log line), device 0 gets the
settings, N frames go to it one at a time (tests/device/devicehub.py, as in
test_device_cost.py), then a PROFILE request returns the firmware's figures.
The trace is cut into windows, each from the entry of the receive
interrupt handler of a frame's first byte (the first after the previous
window closed) to the entry of frame_done (the last byte of the answer handed
to the UART); a window that a control frame's handling enters is dropped
(acknowledgements are not frame costs, as in the firmware); the chain step
is the part from the entry of the step function to its return. Per window: all instructions,
the step, the rest (io); min/mean/max of each next to the firmware's, and
where the io goes by function. An instruction that touches a device
register is logged twice under -icount (the block is translated again with
I/O allowed): consecutive repeats of one address are counted once (their
number is printed). Needs build/qf-tracker-sim, build/qf-devctl and a few
hundred MB in /tmp (deleted afterwards).
"""
import argparse
import bisect
import collections
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tests" / "device"))
from devicehub import DeviceHub, write_capture  # noqa: E402

BUILD = ROOT / "build"
MACHINE = {"m4f": "mps2-an386", "m0plus": "microbit"}
STEP = ("qf_chain_step", "qf_fx_chain_step_float")
RX_HANDLER = {"m4f": "qfd_irq0_handler", "m0plus": "qfd_irq2_handler"}
LINE = re.compile(rb"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")


def functions(elf):
    out = subprocess.run(["arm-none-eabi-nm", "-S", "--defined-only", str(elf)], check=True,
                         capture_output=True, text=True).stdout
    syms = {}
    for line in out.splitlines():
        w = line.split()
        if len(w) == 4 and w[2] in "tTwW":
            syms[int(w[0], 16) & ~1] = (w[3], int(w[1], 16))
    starts = sorted(syms)
    return starts, syms


def run(target, opt, settings, frames, tmp, byte_gap=0.0, trace=True):
    elf = BUILD / "fw" / target / opt / "device.elf"
    log = tmp / "exec.log"
    args = ("-singlestep", "-d", "exec,nochain", "-D", str(log)) if trace else ()
    hub = DeviceHub(tmp, MACHINE[target], elf, window=1, devices=1, qemu_args=args,
                    byte_gap=byte_gap)
    try:
        r = hub.devctl(BUILD / "qf-devctl", "--token", "1", "--configure-device", "0", settings,
                     timeout_ms=120000)
        assert r.returncode == 0, r.stdout + r.stderr
        hub.devctl(BUILD / "qf-devctl", "--token", "2", "--profile", "0", timeout_ms=120000)
        cap = tmp / "cap.csv"
        write_capture(cap, frames)
        before = len(hub.poses())
        subprocess.run([str(BUILD / "qf-tracker-sim"), str(cap), "--out",
                        f"serial:{hub.tracker.link},921600", "--rate", "max", "--run-id", "1"],
                       check=True, capture_output=True, timeout=120)
        assert hub.wait_poses(before + frames, 300), "the answers did not come"
        r = hub.devctl(BUILD / "qf-devctl", "--token", "3", "--profile", "0", timeout_ms=120000)
        prof = {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", r.stdout.splitlines()[-1])}
    finally:
        hub.close()
    return elf, log, prof


def windows(elf, log, target):
    starts, syms = functions(elf)
    addr = {name: a for a, (name, _) in syms.items()}
    a_start, a_end = addr[RX_HANDLER[target]], addr["frame_done"]
    a_ctl = addr["handle_control"]
    a_idle = addr.get("qfd_board_idle")  # a polling board's idle wait (the firmware takes it out)
    a_step = {addr[n] for n in STEP if n in addr}
    res, where = [], collections.Counter()
    cur, step_ret, idle_ret, prev, dups = None, None, None, None, 0
    prev_pc = None
    with open(log, "rb") as f:
        for line in f:
            m = LINE.match(line)
            if not m:
                continue
            pc = int(m.group(1), 16)
            if pc == prev:
                dups += 1
                continue
            prev = pc
            if pc == a_start and cur is None:
                cur = {"all": 0, "step": 0, "idle": 0, "fn": collections.Counter()}
            if pc == a_ctl:
                cur = None
            if cur is not None:
                if pc == a_end:  # also inside a polling board's idle (its transmitter)
                    res.append(cur)
                    for k, v in cur["fn"].items():
                        where[k] += v
                    cur, idle_ret = None, None
                elif idle_ret is not None or pc == a_idle:
                    if idle_ret is None:
                        idle_ret = prev_pc + 4  # the bl's return address
                    if pc == idle_ret:
                        idle_ret = None
                        cur["all"] += 1
                        cur["fn"][syms[starts[bisect.bisect_right(starts, pc) - 1]][0]] += 1
                    else:
                        cur["idle"] += 1
                else:
                    cur["all"] += 1
                    if step_ret is None and pc in a_step:
                        step_ret = prev_pc + 4  # the bl's return address
                    if step_ret is not None:
                        if pc == step_ret:
                            step_ret = None
                        else:
                            cur["step"] += 1
                    if step_ret is None:
                        i = bisect.bisect_right(starts, pc) - 1
                        cur["fn"][syms[starts[i]][0] if i >= 0 else "?"] += 1
            prev_pc = pc
    return res, where, dups


def stats(v):
    return f"{min(v)} / {sum(v) / len(v):.1f} / {max(v)}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", choices=sorted(MACHINE), default="m4f")
    ap.add_argument("--opt", default="O2")
    ap.add_argument("--settings", default="spfir kernel=1,4,6,4,1 predict=2 trace=5")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--byte-gap", type=float, default=0.002,
                    help="seconds between the bytes sent (default 0.002: each byte its own "
                         "receive interrupt, as without the trace; 0: whole frames at once)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="qf-trace-") as d:
        elf, log, prof = run(a.target, a.opt, a.settings, a.frames, Path(d), a.byte_gap)
        res, where, dups = windows(elf, log, a.target)
    print(f"{a.target} {a.opt} '{a.settings}': {len(res)} frame windows traced, "
          f"{dups} repeated device-register lines not counted")
    print(f"  firmware (PROFILE): frame {prof['min']} / {prof['mean_x10'] / 10} / {prof['max']}"
          f"  io {prof['io_min']} / {prof['io_mean_x10'] / 10} / {prof['io_max']}"
          f"  step {prof['step_min']} / {prof['step_mean_x10'] / 10} / {prof['step_max']}")
    print(f"  trace:              frame {stats([w['all'] for w in res])}"
          f"  io {stats([w['all'] - w['step'] for w in res])}"
          f"  step {stats([w['step'] for w in res])}")
    if any(w["idle"] for w in res):
        print(f"  idle wait (qfd_board_idle, not counted): {stats([w['idle'] for w in res])}")
    print("  io by function (per frame):")
    for k, v in where.most_common():
        print(f"    {v / len(res):8.1f}  {k}")


if __name__ == "__main__":
    main()
