# SPDX-License-Identifier: MIT
"""Cost per frame of the device firmware under QEMU -icount (issue 17).

For each filter row, device 0 gets the row's settings (a CONFIGURE), then
FRAMES frames of a 1 kHz capture go to it one at a time (the hub waits for
each answer: no overlap, so the firmware's window from the receive
interrupt of a frame's first byte to the last byte of its answer holds that
frame alone), and a PROFILE request returns min/mean/max instructions per
frame, the chain step's share and the rest: the I/O (RX interrupts, ring,
COBS decode, two CRC-32C, encode, TX). Rows `device_<filter>` go into
build/profile/profile.json (next to profile.py's rows; -O2) and
build/profile/device.json; the worst case must stay within the committed
bound (port/cortex-m/bounds.txt, measured + 10 %, like the other rows).
"""

import json
import os
import re
import subprocess
import time
from pathlib import Path

import pytest

from devicehub import DeviceHub, write_capture

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
SIM = BUILD / "qf-tracker-sim"
DEVCTL = BUILD / "qf-devctl"
BOUNDS = ROOT / "port" / "cortex-m" / "bounds.txt"
FRAMES = 120
FRAME_BYTES = 50  # a pose on the line, either way (COBS(48) + delimiter)
# the profiling firmware's rows (port/cortex-m/filters.c), same settings text
ROWS = {
    "none": "none",
    "spfir5_pred": "spfir kernel=1,4,6,4,1 predict=2 trace=5",
    "epfir5": "epfir kernel=1,4,6,4,1",
    "des": "des alpha=0.3 tau=1",
    "kalman_cv": "kalman model=cv process=0.001 measure=0.1",
    "oneeuro": "oneeuro min_cutoff=1 beta=0.5 d_cutoff=1",
}
TARGETS = {"m4f": ("mps2-an386", ""), "m0plus": ("microbit", "_fx")}

pytestmark = pytest.mark.skipif(not (SIM.exists() and DEVCTL.exists()),
                                reason="build/qf-tracker-sim or qf-devctl not built")


def read_bounds():
    out = {}
    for line in BOUNDS.read_text().splitlines():
        w = line.split()
        if len(w) == 4 and not line.startswith("#"):
            out[(w[0], w[1], w[2])] = int(w[3])
    return out


def kv(text, tag):
    line = [l for l in text.splitlines() if l.startswith(f"qf-devctl: {tag}")][-1]
    return {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", line)}


def merge_json(path, target, rows):
    data = json.loads(path.read_text()) if path.exists() else {}
    data.setdefault(target, {}).update(rows)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


@pytest.mark.parametrize("target", sorted(TARGETS))
def test_cost_per_frame(tmp_path, target):
    machine, suffix = TARGETS[target]
    elf = BUILD / "fw" / target / "O2" / "device.elf"
    if not elf.exists():
        pytest.skip(f"{elf} not built")
    cap = tmp_path / "rate1k.csv"
    write_capture(cap, FRAMES)
    bounds = read_bounds()
    hub = DeviceHub(tmp_path, machine, elf, window=1, devices=1)
    rows, over = {}, []
    try:
        for name, settings in ROWS.items():
            r = hub.devctl(DEVCTL, "--token", "1", "--configure-device", "0", settings)
            assert r.returncode == 0, r.stdout + r.stderr + hub.log()
            hub.devctl(DEVCTL, "--token", "2", "--profile", "0")  # restart the figures
            before = len(hub.poses())
            sim = subprocess.run([str(SIM), str(cap), "--out", f"serial:{hub.tracker.link},921600",
                                  "--rate", "max", "--run-id", "1"],
                                 capture_output=True, text=True, timeout=60)
            assert sim.returncode == 0, sim.stderr
            assert hub.wait_poses(before + FRAMES, 120), (len(hub.poses()), hub.log())
            r = hub.devctl(DEVCTL, "--token", "3", "--profile", "0")
            assert r.returncode == 0, r.stdout + r.stderr + hub.log()
            p = kv(r.stdout, "profile")
            assert p["frames"] == FRAMES, p  # each frame measured on its own
            row = f"device_{name}{suffix}"
            bound = bounds.get((target, "O2", row))
            rows[row] = {
                "min": p["min"], "mean": p["mean_x10"] / 10, "max": p["max"],
                "io_min": p["io_min"], "io_mean": p["io_mean_x10"] / 10, "io_max": p["io_max"],
                "step_min": p["step_min"], "step_mean": p["step_mean_x10"] / 10,
                "step_max": p["step_max"], "frames": p["frames"],
                "bytes_per_frame": 2 * FRAME_BYTES,
                "io_per_byte": round(p["io_mean_x10"] / 10 / (2 * FRAME_BYTES), 2),
                "settings": settings, "bound": bound,
                "verdict": "no_bound" if bound is None else
                           ("ok" if p["max"] <= bound else "over_bound")}
            if bound is not None and p["max"] > bound:
                over.append((row, p["max"], bound))
        # the deepest stack since start (set-up, six CONFIGUREs, all the frames; the
        # firmware paints its free stack at start), from the log line of a STATS request
        r = hub.devctl(DEVCTL, "--token", "4", "--stats", "0")
        assert r.returncode == 0, r.stdout + r.stderr + hub.log()
        # the whole line, its newline included: semihosting writes it in pieces, and a
        # match on a part read "stack_size 35" of 3584 once
        line = re.compile(r"stack_peak (\d+) stack_size (\d+)\n")
        end = time.monotonic() + 10
        while not line.search(hub.log()) and time.monotonic() < end:
            time.sleep(0.01)
        m = line.findall(hub.log())
        assert m, ("no whole stack_peak line within 10 s", hub.log())
        stack = {"stack_peak": int(m[-1][0]), "stack_size": int(m[-1][1])}
    finally:
        hub.close()
    assert 0 < stack["stack_peak"] < stack["stack_size"], stack
    for r in rows.values():
        r.update(stack)
    merge_json(BUILD / "profile" / "device.json", target, rows)
    merge_json(BUILD / "profile" / "profile.json", target, rows)
    for row, r in rows.items():
        print(f"{target} {row}: frame {r['min']}/{r['mean']}/{r['max']} "
              f"io {r['io_min']}/{r['io_mean']}/{r['io_max']} ({r['io_per_byte']}/byte) "
              f"step {r['step_min']}/{r['step_mean']}/{r['step_max']} bound {r['bound']} "
              f"stack {r['stack_peak']} of {r['stack_size']}")
    assert not over, over
