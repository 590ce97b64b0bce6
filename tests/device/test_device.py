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
import random
import struct
import subprocess
from collections import Counter
from pathlib import Path

import pytest

from devicehub import (DeviceHub, STAT_NAMES, classify, cobs_decode, control_frame, crc32c,
                       csv_row, parse_pose, serial)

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
# s for a capture part: ~360 frames through QEMU take 1-3 s, but QEMU 7.2 sometimes stops
# reading the UART socket for seconds (devicehub.wait_caught_up)
ANSWER_TIMEOUT = 120.0

MACHINE = {"m4f": "mps2-an386"}


def elf(target, opt):
    return BUILD / "fw" / target / opt / "device.elf"


pytestmark = pytest.mark.skipif(
    not (SIM.exists() and REPLAY.exists() and DEVCTL.exists() and elf("m4f", "O2").exists()),
    reason="build/qf-tracker-sim, qf-replay, qf-devctl or the device firmware not built")


def replay(cap, settings, device, tmp):
    """qf-replay's CSV rows (header dropped) of one device for a settings text."""
    cfg = tmp / "replay-settings.txt"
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


def run_sim(hub, cap, *args, run_id=1):
    """One simulator run; the parts of one capture share a run id (one tracker run: the
    chains continue), a different one is a tracker restart (the chains restart)."""
    r = subprocess.run([str(SIM), str(cap), "--out", f"serial:{hub.tracker.link},921600",
                        "--rate", "max", "--run-id", str(run_id), *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr + hub.log()
    return r.stderr


def wait_answers(hub, count, sim_err):
    """Wait (bounded by ANSWER_TIMEOUT) for `count` answered pose frames; on a
    timeout the message holds the device's statistics, the simulator's
    stderr and the firmware's log."""
    if hub.wait_poses(count, ANSWER_TIMEOUT):
        return
    st = hub.devctl(DEVCTL, "--token", "99", "--stats", "0", timeout_ms=10000)
    raise AssertionError(f"{len(hub.poses())} of {count} answers after {ANSWER_TIMEOUT} s; "
                         f"bytes from the device {len(hub.output())}, hub to device "
                         f"{len(hub.forwarded())}\n{st.stdout}{st.stderr}\nsim: {sim_err}\n{hub.log()}")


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
    assert rows_of(poses, 0) == replay(CAPTURE, DEV0, 0, tmp_path)
    # device 1: kalman on the head, then a fresh oneeuro chain on the tail
    want1 = replay(head, DEV1, 1, tmp_path) + replay(tail, DEV1_LATER, 1, tmp_path)
    assert rows_of(poses, 1) == want1
    # negative control (after the positive above, same data): kalman all along differs
    assert rows_of(poses, 1) != replay(CAPTURE, DEV1, 1, tmp_path)
    # every answer carries its input's sequence number: head 0..k-1, tail 0..n-k-1
    assert [p["seq"] for p in poses if p["device"] == 0] == list(range(k)) + list(range(n - k))
    s = stats_of(st.stdout)
    assert s["frames_in"] == 2 * n and s["frames_out"] == 2 * n, s
    assert s["resyncs"] == 0 and s["out_drops"] == 0 and s["rx_overflow"] == 0, s
    assert s["control"] == 3, s  # bad configure, good configure, this stats request
    assert set(s) == set(STAT_NAMES)


# ---- faults on the line ----------------------------------------------------------------------
DEV2 = "des alpha=0.3 tau=1"  # device 2's start-up chain (device.h)


def pose_frame(device, seq, t_ns, q, p):
    body = struct.pack("<BBBBIq3f4f", 1, device, 0x03, 0, seq, t_ns, *p, *q)
    return body + struct.pack("<I", crc32c(body))


def accepted(data):
    """The forwarded stream as the firmware's decoder sees it: counts per
    class and the poses it accepts, in order."""
    counts = Counter()
    poses = []
    for block in bytes(data).split(b"\0")[:-1]:  # the part after the last 0x00 is unfinished
        kind = classify(block)
        counts[kind] += 1
        if kind == "pose":
            poses.append(parse_pose(cobs_decode(block)))
    return counts, poses


def replay_inputs(poses, settings, tmp):
    """qf-replay's rows for exactly these input frames (a CSV capture of them)."""
    cap = tmp / "accepted.csv"
    rows = ["t,qw,qx,qy,qz,px,py,pz"]
    for p in poses:
        t = p["t_ns"]
        rows.append(f"{t // 10**9}.{t % 10**9:09d}," + ",".join("%.9g" % v for v in p["q"] + p["p"]))
    cap.write_text("\n".join(rows) + "\n")
    return replay(cap, settings, 0, tmp)


def test_faults_counted_and_every_answer_correct(hub, tmp_path):
    log = tmp_path / "faults.log"
    sim_err = run_sim(hub, CAPTURE, "--bit-errors", "0.0004", "--drop-bytes", "0.0004",
                      "--duplicate", "0.02", "--seed", "5", "--fault-log", str(log))
    faults = Counter(line.split()[0] for line in log.read_text().splitlines())
    assert faults["damaged"] > 5 and faults["duplicated"] > 5, (faults, sim_err)  # injected
    assert hub.wait_caught_up(ANSWER_TIMEOUT), (hub.expected, hub.answered, hub.log())
    # garbage: a long run without a delimiter (oversize), a short one, a lone code byte
    rng = random.Random(17)
    hub.send(bytes(rng.randrange(1, 256) for _ in range(150)) + b"\0")
    hub.send(bytes(rng.randrange(1, 256) for _ in range(20)) + b"\0")
    hub.send(b"\x05\0")
    # a control frame with bad settings
    bad = hub.devctl(DEVCTL, "--token", "21", "--configure-device", "1", "kalman model=xx")
    assert bad.returncode == 1 and "err_param" in bad.stdout, (
        bad.stdout + bad.stderr + f"hub: {hub.expected} answers expected, {hub.answered} came\n"
        + hub.log())
    # a burst larger than the receive ring (256 bytes): 12 frames of device 2 at once
    burst = [pose_frame(2, i, 5 * 10**9 + i * 10**7, (1.0, 0.01 * i, 0.0, 0.0), (0.0, 0.1, 0.2))
             for i in range(12)]
    with hub.lock:
        hub.window = None
    hub.send(b"".join(serial(f) for f in burst))
    with hub.lock:
        hub.window = 8
    counts, _ = accepted(hub.forwarded())
    wait_answers(hub, counts["pose"], sim_err)
    st = hub.devctl(DEVCTL, "--token", "22", "--stats", "0")
    assert st.returncode == 0, st.stdout + st.stderr + hub.log()
    s = stats_of(st.stdout)
    counts, inputs = accepted(hub.forwarded())  # now with both control frames and the stats
    print("injected", dict(faults), "decoded on the host", dict(counts), "device", s)
    # the counters are what was injected
    assert s["frames_in"] == counts["pose"] == len(inputs), (s, counts)
    for key in ("crc", "cobs", "length", "format", "oversize"):
        assert s[f"{key}_errors" if key not in ("oversize",) else key] == counts[key], (key, s, counts)
    assert s["resyncs"] == sum(counts[k] for k in ("crc", "cobs", "length", "format", "oversize"))
    assert s["control"] == counts["control"] == 2
    assert counts["oversize"] >= 1 and counts["crc"] + counts["length"] + counts["cobs"] >= 5
    assert s["rx_overflow"] == 0  # QEMU's UART holds one byte and waits for the guest
    assert s["out_drops"] == 0 and s["frames_out"] == s["frames_in"], s
    # every answer is right: the chain of each device on exactly the frames it accepted
    answers = hub.poses()
    assert len(answers) == len(inputs)
    for dev, settings in ((0, DEV0), (1, DEV1), (2, DEV2)):
        mine = [p for p in inputs if p["device"] == dev]
        assert rows_of(answers, dev) == replay_inputs(mine, settings, tmp_path), dev
    assert s["rejected"] == sum(p["status"] >= 4 for p in answers)
    # the duplicates reached the chain as repeated timestamps and were rejected as such
    assert sum(p["status"] == 7 for p in answers) >= faults["duplicated"] - faults["damaged"]


# ---- the M0+ (micro:bit, fixed-point chain) --------------------------------------------------
FX_SEGMENTS = ["spfir kernel=1,4,6,4,1 predict=2 trace=5",  # start-up (firmware.mk, m0plus)
               "kalman model=cv process=0.001 measure=0.1",
               "oneeuro min_cutoff=1 beta=0.5 d_cutoff=1"]


def fx_reference(inputs, settings):
    """The binding's fixed-point chain (qf_fx_chain_step_float, the host
    build) on exactly these frames, as qf-replay-style rows."""
    from qfilter import binding  # make test-device: the venv and QFILTER_LIB
    ch = binding.FxChain(settings)
    rows = []
    for p in inputs:
        st, q, pos = ch.step(p["t_ns"], p["q"], p["p"])
        rows.append(csv_row({"t_ns": p["t_ns"], "q": tuple(q), "p": tuple(pos), "status": st}))
    return rows


@pytest.mark.parametrize("opt", ["O2", "Os"])
def test_m0plus_fixed_point_bit_identical(tmp_path, opt):
    if not elf("m0plus", opt).exists():
        pytest.skip("m0plus device firmware not built")
    lines = CAPTURE.read_text().splitlines(keepends=True)
    cuts = [0, 120, 240, len(lines)]
    parts = []
    for i in range(3):
        part = tmp_path / f"part{i}.pss"
        part.write_text("".join(lines[cuts[i]:cuts[i + 1]]))
        parts.append(part)
    # one chain on the micro:bit (16 KiB of RAM): device 0 answered, device 1's frames
    # interleaved on the same line and counted but not answered. Window 2: with device 1's
    # unanswered frames in between, at most ~4 frames (200 bytes) are in flight, inside the
    # 256-byte RX ring (QEMU's nRF51 UART takes 6 bytes at a time while a fixed-point step runs)
    hub = DeviceHub(tmp_path, "microbit", elf("m0plus", opt), devices=1, window=2)
    try:
        answered, marks = 0, []
        for i, part in enumerate(parts):
            if i:
                r = hub.devctl(DEVCTL, "--token", str(40 + i), "--configure-device", "0",
                               FX_SEGMENTS[i])
                assert r.returncode == 0, r.stdout + r.stderr + hub.log()
            marks.append(len(accepted(hub.forwarded())[1]))
            answered += cuts[i + 1] - cuts[i]
            wait_answers(hub, answered, run_sim(hub, part))
        st = hub.devctl(DEVCTL, "--token", "49", "--stats", "0")
        assert st.returncode == 0, st.stdout + st.stderr + hub.log()
        answers = hub.poses()
        _, inputs = accepted(hub.forwarded())
    finally:
        hub.close()
    marks.append(len(inputs))
    want = []
    for i in range(3):
        seg = [p for p in inputs[marks[i]:marks[i + 1]] if p["device"] == 0]
        want += fx_reference(seg, FX_SEGMENTS[i])
    assert rows_of(answers, 0) == want
    assert not rows_of(answers, 1)
    s = stats_of(st.stdout)
    assert s["frames_in"] == 2 * (len(lines)) and s["frames_out"] == len(lines), s
    assert s["out_drops"] == 0 and s["resyncs"] == 0 and s["control"] == 3, s


def test_reset_and_refused_requests(tmp_path):
    """RESET restarts a device's chain (its output from there equals a fresh
    chain on the rest of the capture); requests the device cannot serve are
    acknowledged with their reason and change nothing."""
    k = 150
    head, tail, n = split_capture(tmp_path, k)
    hub = DeviceHub(tmp_path, MACHINE["m4f"], elf("m4f", "O2"))
    try:
        wait_answers(hub, 2 * k, run_sim(hub, head))
        r = hub.devctl(DEVCTL, "--token", "31", "--reset-device", "0")
        assert r.returncode == 0 and "op reset status ok" in r.stdout, r.stdout + r.stderr
        r = hub.devctl(DEVCTL, "--token", "32", "--stats", "9", timeout_ms=10000)
        assert r.returncode == 1 and "status device" in r.stdout, r.stdout + r.stderr
        # raw requests qf-devctl does not make: an unknown op, RESET with a payload,
        # a CONFIGURE chunk at an offset nothing was stored for
        for frame in (control_frame(0, 9, token=33), control_frame(0, 2, token=34, payload=b"x"),
                      control_frame(1, 1, flags=1, token=35, offset=10, payload=b"none")):
            hub.send(serial(frame))  # each is acknowledged: the hub's window counts it
        assert hub.wait_caught_up(ANSWER_TIMEOUT), (hub.expected, hub.answered, hub.log())
        wait_answers(hub, 2 * n, run_sim(hub, tail))
        acks = {a["token"]: a for a in hub.acks()}
    finally:
        hub.close()
    assert acks[33]["status"] == 0x82 and acks[33]["op"] == 0x89  # OP
    assert acks[34]["status"] == 0x82  # RESET takes no payload
    assert acks[35]["status"] == 0x83  # SEQUENCE
    poses = hub.poses()
    assert rows_of(poses, 0) == replay(head, DEV0, 0, tmp_path) + replay(tail, DEV0, 0, tmp_path)
    # device 1 was not reset, and the refused CONFIGURE left it running: one chain throughout
    assert rows_of(poses, 1) == replay(CAPTURE, DEV1, 1, tmp_path)


def test_tracker_restart_restarts_the_chains(tmp_path):
    """A new run id (the tracker restarted, docs/wire-format.md) restarts each
    device's chain, as the bridge does; the same run id continues it (the
    tests above)."""
    k = 150
    head, tail, n = split_capture(tmp_path, k)
    hub = DeviceHub(tmp_path, MACHINE["m4f"], elf("m4f", "O2"))
    try:
        wait_answers(hub, 2 * k, run_sim(hub, head, run_id=5))
        wait_answers(hub, 2 * n, run_sim(hub, tail, run_id=6))
        poses = hub.poses()
    finally:
        hub.close()
    for dev, settings in ((0, DEV0), (1, DEV1)):
        want = replay(head, settings, dev, tmp_path) + replay(tail, settings, dev, tmp_path)
        assert rows_of(poses, dev) == want, dev
        # negative control (after the positive): one chain throughout differs
        assert rows_of(poses, dev) != replay(CAPTURE, settings, dev, tmp_path), dev
