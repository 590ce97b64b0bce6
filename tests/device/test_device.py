# SPDX-License-Identifier: MIT
"""The device firmware (port/cortex-m/device) end to end in QEMU.

qf-tracker-sim --out serial:PTY -> hub -> QEMU's UART (socket chardev) ->
firmware: COBS/CRC decode, one chain per device id, encode -> back to the
host -> decoded here (an independent decoder, devicehub.py) into qf-replay's
CSV rows, which must equal qf-replay's output on the same capture and
settings byte for byte. Two devices interleaved (the two bodies of
captures/synth_short.pss), three filter families (spfir, kalman, and
oneeuro set at run time by a control frame through qf-devctl).

Every wait is bounded (QEMU boot, answers, tool runs); on failure the
firmware's log (semihosting) and the tools' stderr are in the message.
"""

import os
import subprocess
from pathlib import Path

import pytest

from devicehub import DeviceHub, STAT_NAMES, csv_row

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
SIM = BUILD / "qf-tracker-sim"
REPLAY = BUILD / "qf-replay"
DEVCTL = BUILD / "qf-devctl"
CAPTURE = ROOT / "captures" / "synth_short.pss"

# the firmware's start-up chains (device.h QFD_DEFAULT_SETTINGS)
DEV0 = "spfir kernel=1,4,6,4,1 predict=2 trace=5"
DEV1 = "kalman model=cv process=0.001 measure=0.1"
# what device 1 is switched to mid-stream
DEV1_LATER = "oneeuro min_cutoff=1 beta=0.5 d_cutoff=1"
ANSWER_TIMEOUT = 60.0  # s for a whole capture half: ~360 frames through QEMU take ~1-3 s

MACHINE = {"m4f": "mps2-an386"}


def elf(target, opt):
    return BUILD / "fw" / target / opt / "device.elf"


pytestmark = pytest.mark.skipif(
    not (SIM.exists() and REPLAY.exists() and DEVCTL.exists() and elf("m4f", "O2").exists()),
    reason="build/qf-tracker-sim, qf-replay, qf-devctl or the device firmware not built")


def replay(cap, settings, device):
    """qf-replay's CSV rows (header dropped) of one device for a settings text."""
    cfg = cap.parent / f"settings-{abs(hash(settings))}.txt"
    cfg.write_text(settings + "\n")
    out = subprocess.run([str(REPLAY), "--device", str(device), "--config", str(cfg), str(cap)],
                         check=True, capture_output=True, text=True)
    return out.stdout.splitlines()[1:]


def split_capture(tmp, k):
    lines = CAPTURE.read_text().splitlines(keepends=True)
    head, tail = tmp / "head.pss", tmp / "tail.pss"
    head.write_text("".join(lines[:k]))
    tail.write_text("".join(lines[k:]))
    return head, tail, len(lines)


def run_sim(hub, cap, *args):
    r = subprocess.run([str(SIM), str(cap), "--out", f"serial:{hub.tracker.link},921600",
                        "--rate", "max", *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr + hub.log()
    return r.stderr


def wait_answers(hub, count, sim_err):
    """Wait (bounded by ANSWER_TIMEOUT) for `count` answered pose frames; on a
    timeout the message holds the device's statistics, the simulator's
    stderr and the firmware's log."""
    if hub.wait_poses(count, ANSWER_TIMEOUT):
        return
    st = hub.devctl(DEVCTL, "--token", "99", "--stats", "0", timeout_ms=3000)
    raise AssertionError(f"{len(hub.poses())} of {count} answers after {ANSWER_TIMEOUT} s; "
                         f"bytes from the device {len(hub.output())}, hub to device "
                         f"{hub.sent}\n{st.stdout}{st.stderr}\nsim: {sim_err}\n{hub.log()}")


def rows_of(poses, device):
    return [csv_row(p) for p in poses if p["device"] == device]


def stats_of(text):
    line = [l for l in text.splitlines() if l.startswith("qf-devctl: stats")][-1]
    return {k: int(v) for k, v in (kv.split("=") for kv in line.split()[2:])}


@pytest.fixture(params=["O2", "Os"])
def hub(request, tmp_path):
    h = DeviceHub(tmp_path, MACHINE["m4f"], elf("m4f", request.param))
    yield h
    h.close()


def test_two_devices_three_families_bit_identical(hub, tmp_path):
    k = 180
    head, tail, n = split_capture(tmp_path, k)
    wait_answers(hub, 2 * k, run_sim(hub, head))
    # bad settings: refused with QF_ERR_PARAM, device 0's chain runs on untouched
    bad = hub.devctl(DEVCTL, "--token", "7", "--configure-device", "0", "spfir kernel=1,x")
    assert bad.returncode == 1 and "status err_param" in bad.stdout, bad.stdout + bad.stderr + hub.log()
    # device 1 becomes a 1-euro filter from record k on
    good = hub.devctl(DEVCTL, "--token", "8", "--configure-device", "1", DEV1_LATER)
    assert good.returncode == 0 and "status ok" in good.stdout, good.stdout + good.stderr + hub.log()
    wait_answers(hub, 2 * n, run_sim(hub, tail))
    st = hub.devctl(DEVCTL, "--token", "9", "--stats", "0")
    assert st.returncode == 0, st.stdout + st.stderr + hub.log()
    poses = hub.poses()
    assert len(poses) == 2 * n
    # device 0: one chain over the whole capture
    assert rows_of(poses, 0) == replay(CAPTURE, DEV0, 0)
    # device 1: kalman on the head, then a fresh oneeuro chain on the tail
    assert rows_of(poses, 1) == replay(head, DEV1, 1) + replay(tail, DEV1_LATER, 1)
    # every answer carries its input's sequence number: head 0..k-1, tail 0..n-k-1
    assert [p["seq"] for p in poses if p["device"] == 0] == list(range(k)) + list(range(n - k))
    s = stats_of(st.stdout)
    assert s["frames_in"] == 2 * n and s["frames_out"] == 2 * n, s
    assert s["resyncs"] == 0 and s["out_drops"] == 0 and s["rx_overflow"] == 0, s
    assert s["control"] == 3, s  # bad configure, good configure, this stats request
    assert set(s) == set(STAT_NAMES)
