#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Where a fixed-point step's instructions go on a Cortex-M (stdlib only).

    port/cortex-m/trace_step.py [--target m0plus] [--opt O2] [--spec TEXT] [--step worst|all|N]
                                [--float]

--float traces the float chain (qf_chain_step) instead, e.g. on the M4F:
    port/cortex-m/trace_step.py --target m4f --float --spec "adaptive ... form=incremental"

Builds the library (with -g: same code, plus line tables) and
port/cortex-m/trace_main.c for the target into build/fw-trace/, runs it in
QEMU with a one-instruction-per-block execution trace (-singlestep -d
exec,nochain: every executed instruction is one log line) and attributes
the instructions of one qf_fx_chain_step (the worst by default) to
functions (a call stack rebuilt from entry addresses and returns), to
source lines with their inlined kernels (addr2line -i) and to instruction
classes (objdump). The count of a step equals `make profile`'s within the
marker calls (a few instructions). Needs build/fw/gen/input.c (make
firmware) and about 300 MB in /tmp for the trace, deleted afterwards.
"""
import argparse
import bisect
import collections
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CPU = {"m0plus": ["-mcpu=cortex-m0plus", "-mfloat-abi=soft"],
       "m3": ["-mcpu=cortex-m3", "-mfloat-abi=soft"],
       "m4f": ["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]}
MACHINE = {"m0plus": ("microbit", "microbit.ld"), "m3": ("mps2-an385", "mps2-an385.ld"),
           "m4f": ("mps2-an386", "mps2-an386.ld")}
SKIP = ("main", "qf_fx_chain_step", "qf_fx_chain_step.part.0", "qf_chain_step")


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT, **kw).stdout


def build(target, opt, spec, use_float=False):
    out = os.path.join(ROOT, "build", "fw-trace", target, opt)
    os.makedirs(out, exist_ok=True)
    cflags = ["-mthumb"] + CPU[target] + ["-" + opt, "-g", "-std=c99", "-fno-math-errno",
              "-ffp-contract=off", "-ffunction-sections", "-fdata-sections", "-Iinclude", "-Isrc",
              "-Iport/cortex-m", "-Ibuild/fw/gen"]
    objs = []
    srcs = sorted(f for f in os.listdir(os.path.join(ROOT, "src")) if f.endswith(".c"))
    srcs = ["src/" + f for f in srcs] + ["port/cortex-m/trace_main.c", "port/cortex-m/startup.c",
                                         "build/fw/gen/input.c"]
    for src in srcs:
        obj = os.path.join(out, os.path.basename(src)[:-2] + ".o")
        extra = ['-DQFT_SPEC="%s"' % spec] if src.endswith("trace_main.c") else []
        if use_float and src.endswith("trace_main.c"):
            extra.append("-DQFT_FLOAT")
        run(["arm-none-eabi-gcc"] + cflags + extra + ["-c", src, "-o", obj])
        objs.append(obj)
    elf = os.path.join(out, "trace.elf")
    run(["arm-none-eabi-gcc", "-mthumb"] + CPU[target] + ["-nostartfiles", "--specs=nano.specs",
         "--specs=rdimon.specs", "-Lport/cortex-m", "-T" + MACHINE[target][1], "-Wl,--gc-sections",
         "-o", elf] + objs + ["-lm"])
    return elf


def functions(elf):
    funcs = []
    for line in run(["arm-none-eabi-nm", "-S", "--defined-only", elf]).splitlines():
        w = line.split()
        if len(w) == 4 and w[2] in "tTW":
            funcs.append((int(w[0], 16) & ~1, int(w[1], 16), w[3]))
    return sorted(funcs)


def trace(elf, target, log):
    subprocess.run(["qemu-system-arm", "-M", MACHINE[target][0], "-nographic", "-semihosting",
                    "-icount", "shift=6", "-singlestep", "-d", "exec,nochain", "-D", log,
                    "-kernel", elf], check=True, capture_output=True, timeout=300)


def steps_of(log, funcs):
    starts = [f[0] for f in funcs]
    entry = {f[0]: f[2] for f in funcs}
    begin = [a for a, n in entry.items() if n == "qft_begin"][0]
    end = [a for a, n in entry.items() if n == "qft_end"][0]
    name_of = {}

    def fn(pc):
        if pc not in name_of:
            i = bisect.bisect_right(starts, pc) - 1
            ok = i >= 0 and pc < funcs[i][0] + max(funcs[i][1], 2)
            name_of[pc] = funcs[i][2] if ok else "?"
        return name_of[pc]

    steps, cur, stack = [], None, []
    with open(log) as fh:
        for line in fh:
            if not line.startswith("Trace"):
                continue
            pc = int(line.split("[", 1)[1].split("/", 2)[1], 16)
            if pc == begin:
                cur, stack = (collections.Counter(), collections.Counter()), []
                steps.append(cur)
                continue
            if pc == end:
                cur = None
                continue
            if cur is None:
                continue
            f = fn(pc)
            if not stack or (pc in entry and f != stack[-1]):
                stack.append(f)  # a call (or the first instruction)
            elif f != stack[-1]:
                if f in stack:
                    del stack[len(stack) - stack[::-1].index(f):]  # a return
                else:
                    stack.append(f)  # a tail call
            cur[0][tuple(stack)] += 1
            cur[1][pc] += 1
    return steps


def report(elf, steps, which, depth, top):
    totals = [sum(s[1].values()) for s in steps]
    print(f"steps {len(steps)}  min {min(totals)}  mean {sum(totals) / len(totals):.0f}  "
          f"max {max(totals)}")
    if which == "worst":
        sel = [max(range(len(steps)), key=lambda i: totals[i])]
    elif which == "all":
        sel = list(range(len(steps)))
    else:
        sel = [int(which)]
    n = len(sel)
    paths, pcs = collections.Counter(), collections.Counter()
    for i in sel:
        paths.update(steps[i][0])
        pcs.update(steps[i][1])
    print(f"step(s) {sel[:4]}{' ...' if n > 4 else ''}: {sum(pcs.values()) / n:.0f} instructions")
    incl, excl = collections.Counter(), collections.Counter()
    for st, c in paths.items():
        excl[st[-1]] += c
        st = tuple(x for x in st if x not in SKIP)
        for k in range(1, min(len(st), depth) + 1):
            incl[" > ".join(st[:k])] += c
    print(f"\n== inclusive, by call path (depth {depth})")
    for p in sorted(incl):
        print(f"{incl[p] / n:8.0f}  {p}")
    print("\n== exclusive, by function")
    for f, c in excl.most_common(top):
        print(f"{c / n:8.0f}  {f}")
    addrs = sorted(pcs)
    out = run(["arm-none-eabi-addr2line", "-a", "-f", "-i", "-e", elf] + [hex(a) for a in addrs])
    lines, outer = collections.Counter(), collections.Counter()
    out = out.splitlines()
    k = 0
    while k < len(out):
        addr = int(out[k], 16)
        k += 1
        chain = []
        while k < len(out) and not out[k].startswith("0x"):
            chain.append((out[k], out[k + 1].split("/")[-1].split(" ")[0]))
            k += 2
        chain = chain or [("?", "?")]
        lines[f"{chain[0][1]:22s} {chain[0][0]} < {chain[-1][0]}"] += pcs[addr]
        outer[f"{chain[-1][1]:22s} {chain[-1][0]}"] += pcs[addr]
    print("\n== by source line of the caller (inlined kernels folded in)")
    for key, c in outer.most_common(top):
        print(f"{c / n:8.0f}  {key}")
    print("\n== by innermost source line (inlined kernel < function)")
    for key, c in lines.most_common(top):
        print(f"{c / n:8.0f}  {key}")
    ops = {}
    for line in run(["arm-none-eabi-objdump", "-d", elf]).splitlines():
        m = re.match(r"^\s+([0-9a-f]+):\s+[0-9a-f]{4}(?: [0-9a-f]{4})?\s+(\S+)", line)
        if m:
            ops[int(m.group(1), 16)] = m.group(2)
    classes = collections.Counter()
    for pc, c in pcs.items():
        o = ops.get(pc, "?")
        if o.startswith("mul"):
            k = "mul"
        elif re.match(r"(ldr|str|ldm|stm|push|pop)", o):
            k = "load/store"
        elif o.startswith("mov"):
            k = "mov"
        elif re.match(r"(add|sub|adc|sbc|rsb|neg)", o):
            k = "add/sub"
        elif re.match(r"(lsl|lsr|asr|ror)", o):
            k = "shift"
        elif re.match(r"(and|orr|eor|bic|mvn|sxt|uxt|tst)", o):
            k = "logic/extend"
        elif o.startswith("cmp") or o.startswith("cmn"):
            k = "compare"
        elif o.startswith("b"):
            k = "branch"
        else:
            k = o
        classes[k] += c
    print("\n== by instruction class")
    for k, c in classes.most_common():
        print(f"{c / n:8.0f}  {k}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--target", default="m0plus", choices=sorted(CPU))
    ap.add_argument("--opt", default="O2", choices=["O2", "Os"])
    ap.add_argument("--spec", default="spfir kernel=1,4,6,4,1 predict=2 trace=5")
    ap.add_argument("--step", default="worst", help="worst, all (mean) or a step index")
    ap.add_argument("--float", action="store_true", help="the float chain (qf_chain_step)")
    ap.add_argument("--depth", type=int, default=2)
    ap.add_argument("--top", type=int, default=30)
    a = ap.parse_args()
    if not os.path.exists(os.path.join(ROOT, "build", "fw", "gen", "input.c")):
        sys.exit("build/fw/gen/input.c missing: run make firmware first")
    elf = build(a.target, a.opt, a.spec, a.float)
    fd, log = tempfile.mkstemp(prefix="qf_trace_", suffix=".log")
    os.close(fd)
    try:
        trace(elf, a.target, log)
        steps = steps_of(log, functions(elf))
    finally:
        os.unlink(log)
    report(elf, steps, a.step, a.depth, a.top)


if __name__ == "__main__":
    main()
