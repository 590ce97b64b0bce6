#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""make sizes, second table: stack use of every step function.

frame: the function's own frame from the .su file that -fstack-usage writes
next to each library object (build/obj/*.su).
deepest: its frame plus the deepest chain of library callees, with call
edges from gcc's -fcallgraph-info files (CI_DIR/*.ci; absent with clang, then
only frames are shown). Calls that leave the library (libm, libc) are listed
as "+ext": their stack is not in any .su file of ours.

usage: stack_depth.py SU_DIR [CI_DIR]
"""
import glob
import os
import re
import sys


def read_su(su_dir):
    frames = {}
    for path in glob.glob(os.path.join(su_dir, "*.su")):
        with open(path) as fh:
            for line in fh:
                parts = line.rstrip("\n").split("\t")
                if len(parts) < 3:
                    continue
                name = parts[0].rsplit(":", 1)[-1]
                frames[name] = (int(parts[1]), parts[2])
    return frames


def read_edges(ci_dir):
    edges = {}
    if not ci_dir:
        return edges
    pat = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    for path in glob.glob(os.path.join(ci_dir, "*.ci")):
        with open(path) as fh:
            for m in pat.finditer(fh.read()):
                # static functions appear as "src/file.c:name"; .su files
                # name them without the file
                src, dst = (g.rsplit(":", 1)[-1] for g in m.groups())
                edges.setdefault(src, set()).add(dst)
    return edges


def deepest(fn, frames, edges, seen=()):
    """(bytes, chain, external callees) of the deepest path from fn; the
    library has no recursion, a cycle would be reported as such."""
    if fn in seen:
        return 0, [fn + " (cycle!)"], set()
    own = frames.get(fn, (0, ""))[0]
    best, best_chain, ext = 0, [], set()
    callees = set(edges.get(fn, ()))
    if "__indirect_call" in callees:
        # the chain calls a family through the registry's adapters
        # (src/chain.c, NAME_step_): any of them may be the target
        callees.discard("__indirect_call")
        callees |= {f for f in frames if f.endswith("_step_")}
    for callee in sorted(callees):
        if callee not in frames:
            ext.add(callee)
            continue
        b, chain, e = deepest(callee, frames, edges, seen + (fn,))
        ext |= e
        if b > best:
            best, best_chain = b, chain
    return own + best, [fn] + best_chain, ext


def main():
    su_dir = sys.argv[1]
    ci_dir = sys.argv[2] if len(sys.argv) > 2 else None
    frames = read_su(su_dir)
    edges = read_edges(ci_dir)
    steps = sorted(f for f in frames if f.startswith("qf_") and f.endswith("_step"))
    if not steps:
        print(f"no step functions in {su_dir}/*.su (build the library first)")
        return 1
    print()
    print(f"{'step function':<24} {'frame':>6} {'deepest':>8}  chain")
    worst = (0, "")
    for fn in steps:
        frame, kind = frames[fn]
        if edges:
            total, chain, ext = deepest(fn, frames, edges)
            extra = " +ext(" + ",".join(sorted(ext)) + ")" if ext else ""
            print(f"{fn:<24} {frame:>6} {total:>8}  {' > '.join(chain)}{extra}")
        else:
            total = frame
            print(f"{fn:<24} {frame:>6} {'-':>8}  ({kind})")
        worst = max(worst, (total, fn))
    print(f"deepest step: {worst[1]}, {worst[0]} bytes of library stack")
    return 0


if __name__ == "__main__":
    sys.exit(main())
