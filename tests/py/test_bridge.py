"""qf-bridge and qf-tracker-sim end to end, over pseudo-terminals.

A synthetic capture (smooth rotation and translation at 1 kHz, a few NaN
dropouts) goes through qf-tracker-sim -> pty -> qf-bridge -> CSV and is
compared with qf-replay's CSV of the same capture and settings: bit for bit
when lossless; with faults injected, exactly the frames the simulator
damaged (its --fault-log) are missing, every delivered row is still
replay's row, and the bridge's counters account for the damage. The port
vanishing (pty master closed) and returning at the same symlinked path must
cost nothing when no bytes were in flight.
"""

import math
import os
import re
import select
import signal
import socket
import struct
import subprocess
import threading
import time
import tty
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
# QF_BRIDGE_BUILD: where qf-bridge and qf-tracker-sim come from (make test-port-asan points
# it at the sanitizer build); qf-replay, the reference, always comes from QF_BUILD.
TOOLS = Path(os.environ.get("QF_BRIDGE_BUILD", BUILD))
BRIDGE = TOOLS / "qf-bridge"
SIM = TOOLS / "qf-tracker-sim"
REPLAY = BUILD / "qf-replay"
FRAME_BYTES = 50  # COBS(48-byte frame) + 0x00: always 50 (no block boundary inside)

pytestmark = pytest.mark.skipif(
    not (BRIDGE.exists() and SIM.exists() and REPLAY.exists()),
    reason="build/qf-bridge, qf-tracker-sim, qf-replay not built (make tools)",
)

# a stateful chain: the identity smoother plus the velocity-extrapolation predictor
STATEFUL = ["predict=2", "trace=3"]
# one chain per registered family (those not built yet are skipped)
CHAINS = {
    "none": ["predict=2", "trace=3"],
    "spfir": ["kernel=1,4,6,4,1", "predict=1", "trace=3"],
    "epfir": ["kernel=1,2,1"],
    "des": ["alpha=0.3", "tau=1"],
    "kalman": ["model=cv", "process=0.001", "measure=0.1"],
    "oneeuro": ["min_cutoff=1", "beta=0.5"],
}


def families():
    if not REPLAY.exists():
        return set()
    out = subprocess.run([str(REPLAY), "--list-filters"], capture_output=True, text=True)
    return set(out.stdout.split())


def write_capture(path, n=3000, dropouts=(700, 701, 1500)):
    rows = ["t,qw,qx,qy,qz,px,py,pz"]
    for i in range(n):
        t = i / 1000.0
        a = 0.8 * math.sin(2 * math.pi * 0.5 * t)
        ax = (0.3, 0.8, math.sqrt(1 - 0.3**2 - 0.8**2))
        s = math.sin(a / 2)
        q = (math.cos(a / 2), ax[0] * s, ax[1] * s, ax[2] * s)
        p = (0.1 * math.cos(t), 1.6 + 0.02 * math.sin(3 * t), -0.05 * t)
        if i in dropouts:
            rows.append(f"{t:.6f},nan,nan,nan,nan,{p[0]:.6f},{p[1]:.6f},{p[2]:.6f}")
        else:
            rows.append(f"{t:.6f}," + ",".join(f"{v:.9f}" for v in q + p))
    path.write_text("\n".join(rows) + "\n")
    return n


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    p = tmp_path_factory.mktemp("cap") / "synthetic.csv"
    n = write_capture(p)
    return p, n


def replay(cap, settings=(), family="none"):
    args = [a for s in settings for a in ("--set", s)]
    out = subprocess.run([str(REPLAY), "--filter", family, *args, str(cap)], check=True,
                         capture_output=True)
    return out.stdout


class Pty:
    """A pseudo-terminal whose slave is reachable through a fixed symlink."""

    def __init__(self, link):
        self.link = Path(link)
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # before any byte: no echo, no CR/LF or ^C mapping
        tmp = self.link.with_suffix(".new")
        if tmp.exists() or tmp.is_symlink():
            tmp.unlink()
        os.symlink(os.ttyname(self.slave), tmp)
        os.replace(tmp, self.link)  # atomic re-point

    def write_paced(self, data, chunk=25 * FRAME_BYTES, pause=0.001):
        """Like a tracker: bursts with pauses, so a live consumer can keep up."""
        for i in range(0, len(data), chunk):
            self.write(data[i:i + chunk])
            time.sleep(pause)

    def write(self, data):
        view = memoryview(data)
        while view:
            n = os.write(self.master, view)
            view = view[n:]

    def close(self):
        os.close(self.master)
        os.close(self.slave)


class Bridge:
    """qf-bridge with its stdout and stderr collected by threads."""

    def __init__(self, args):
        self.proc = subprocess.Popen([str(BRIDGE), *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE)
        self.out = bytearray()
        self.err = []
        self.lock = threading.Lock()
        self.threads = [threading.Thread(target=self._pump_out, daemon=True),
                        threading.Thread(target=self._pump_err, daemon=True)]
        for t in self.threads:
            t.start()

    def _pump_out(self):
        for chunk in iter(lambda: self.proc.stdout.read1(65536), b""):
            with self.lock:
                self.out += chunk

    def _pump_err(self):
        for line in iter(self.proc.stderr.readline, b""):
            with self.lock:
                self.err.append(line.decode())

    def wait_for(self, pred, timeout=20.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                if pred(self):
                    return True
            time.sleep(0.01)
        return False

    def rows(self):
        return self.out.count(b"\n")

    def saw(self, text, count=1):
        return sum(text in line for line in self.err) >= count

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        rc = self.proc.wait(timeout=10)
        for t in self.threads:
            t.join(timeout=5)
        assert rc == 0, "".join(self.err)
        return bytes(self.out), stats(self.err)


def stats(lines):
    last = [l for l in lines if "qf-bridge: stats" in l][-1]
    return {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", last)}


def start_bridge(tmp_path, settings=(), family="none"):
    link = tmp_path / "ttyTRACKER"
    pty = Pty(link)
    br = Bridge(["--in", f"serial:{link},921600", "--out", "stdout", "--filter", family,
                 "--retry-max-ms", "100", *settings])
    assert br.wait_for(lambda b: b.saw("input up")), "".join(br.err)
    return pty, br


def sim_bytes(cap, *args):
    r = subprocess.run([str(SIM), str(cap), "--out", "stdout", *args], check=True,
                       capture_output=True)
    return r.stdout, r.stderr.decode()


def read_fault_log(path):
    faults = {"damaged": set(), "duplicated": set(), "reordered": set()}
    for line in Path(path).read_text().splitlines():
        kind, dev, seq = line.split()
        assert dev == "0"
        faults[kind].add(int(seq))
    return faults


@pytest.mark.parametrize("family", sorted(CHAINS))
def test_file_input_equals_replay(capture, family):
    cap, n = capture
    if family not in families():
        pytest.skip(f"{family} not registered in this build")
    for settings in ((), CHAINS[family]):
        want = replay(cap, settings, family)
        got = subprocess.run([str(BRIDGE), "--in", f"file:{cap}", "--out", "stdout",
                              "--filter", family, *settings], check=True, capture_output=True)
        assert got.stdout == want
        st = stats(got.stderr.decode().splitlines())
        assert st["frames_in"] == n and st["frames_out"] == n
        assert st["rejected"] == 3  # the three NaN dropouts, held output, not NaN
    assert b"nan" not in want.lower()


@pytest.mark.parametrize("family", sorted(CHAINS))
def test_sim_over_pty_is_bit_identical(capture, tmp_path, family):
    cap, n = capture
    if family not in families():
        pytest.skip(f"{family} not registered in this build")
    pty, br = start_bridge(tmp_path, CHAINS[family], family)
    try:
        sim = subprocess.run([str(SIM), str(cap), "--out", "stdout", "--rate", "max"],
                             stdout=pty.master, stderr=subprocess.PIPE, check=True)
        assert f"frames={n} damaged=0" in sim.stderr.decode()
        assert br.wait_for(lambda b: b.rows() == n + 1), (br.rows(), "".join(br.err))
    finally:
        out, st = br.stop()
        pty.close()
    assert out == replay(cap, CHAINS[family], family)
    assert st["frames_in"] == n and st["lost"] == 0 and st["resyncs"] == 0
    assert st["in_reconnects"] == 0
    assert st["proc_ns_max"] >= st["proc_ns_p99"] >= st["proc_ns_p50"] > 0


def delivered_rows(out, ref):
    """Map each output row to its index in replay's rows (t is unique)."""
    ref_rows = ref.decode().splitlines()
    index = {r.split(",", 1)[0]: i for i, r in enumerate(ref_rows[1:])}
    rows = out.decode().splitlines()
    assert rows[0] == ref_rows[0]
    got = []
    for r in rows[1:]:
        i = index[r.split(",", 1)[0]]
        assert r == ref_rows[1 + i], "a delivered frame differs from replay"
        got.append(i)
    assert got == sorted(got)
    return got


def test_byte_faults_lose_only_damaged_frames(capture, tmp_path):
    cap, n = capture
    log = tmp_path / "faults.txt"
    wire, summary = sim_bytes(cap, "--bit-errors", "0.0004", "--drop-bytes", "0.0002",
                              "--seed", "7", "--fault-log", str(log))
    damaged = read_fault_log(log)["damaged"]
    assert 10 < len(damaged) < n // 10, summary
    pty, br = start_bridge(tmp_path)  # identity filter: each row depends on its own frame only
    try:
        pty.write(wire)
        want_rows = n - len(damaged) + 1
        assert br.wait_for(lambda b: b.rows() == want_rows), (br.rows(), want_rows)
    finally:
        out, st = br.stop()
        pty.close()
    got = delivered_rows(out, replay(cap))
    assert set(range(n)) - set(got) == damaged
    assert st["frames_in"] == n - len(damaged)
    assert st["lost"] == len([s for s in damaged if s < max(got)])  # gaps seen by sequence
    assert st["resyncs"] >= 1
    assert st["resyncs"] == (st["crc_errors"] + st["length_errors"] + st["cobs_errors"]
                             + st["format_errors"] + st["oversize"])
    assert st["duplicates"] == 0 and st["stale"] == 0 and st["in_reconnects"] == 0


def test_duplicates_and_reordering_are_dropped_and_counted(capture, tmp_path):
    cap, n = capture
    log = tmp_path / "faults.txt"
    wire, _ = sim_bytes(cap, "--duplicate", "0.02", "--reorder", "0.02", "--seed", "3",
                        "--fault-log", str(log))
    f = read_fault_log(log)
    dup, late = f["duplicated"], f["reordered"] - {n - 1}
    assert f["damaged"] == set() and len(dup) > 10 and len(late) > 10
    pty, br = start_bridge(tmp_path)
    try:
        pty.write(wire)
        assert br.wait_for(lambda b: b.rows() == n - len(late) + 1), br.rows()
    finally:
        out, st = br.stop()
        pty.close()
    got = delivered_rows(out, replay(cap))
    assert set(range(n)) - set(got) == late  # a late frame is useless to a live consumer
    assert st["stale"] == len(late) + len(dup & late)
    assert st["duplicates"] == len(dup - late)
    assert st["lost"] == len(late)
    assert st["resyncs"] == 0 and st["in_reconnects"] == 0


def test_port_vanishes_and_returns(capture, tmp_path):
    cap, n = capture
    wire, _ = sim_bytes(cap)
    assert len(wire) == 1 + n * FRAME_BYTES
    cut = 1 + (n // 2) * FRAME_BYTES
    pty, br = start_bridge(tmp_path, STATEFUL)
    try:
        pty.write(wire[:cut])
        assert br.wait_for(lambda b: b.rows() == n // 2 + 1)
        br.proc.send_signal(signal.SIGUSR1)  # statistics on demand, the bridge runs on
        assert br.wait_for(lambda b: b.saw(f"stats frames_in={n // 2} "))
        pty.close()  # the device is unplugged: the bridge sees EIO / hang-up
        assert br.wait_for(lambda b: b.saw("input down"))
        time.sleep(0.3)  # a few failed reopen attempts against the dead path
        pty = Pty(tmp_path / "ttyTRACKER")  # a new device node behind the same name
        assert br.wait_for(lambda b: b.saw("reconnected")), "".join(br.err)
        pty.write(wire[cut:])
        assert br.wait_for(lambda b: b.rows() == n + 1), br.rows()
        assert br.proc.poll() is None  # never restarted
    finally:
        out, st = br.stop()
        pty.close()
    assert out == replay(cap, STATEFUL)
    assert st["in_reconnects"] == 1 and st["lost"] == 0


def test_tracker_restart_restarts_the_chain(capture, tmp_path):
    """The same capture twice: the second run's sequence numbers and times start
    over, as after a tracker power cycle. The bridge must restart that device's
    chain, so both halves equal replay; nothing is dropped as stale."""
    cap, n = capture
    wire, _ = sim_bytes(cap)
    pty, br = start_bridge(tmp_path, STATEFUL)
    try:
        pty.write(wire + wire)
        assert br.wait_for(lambda b: b.rows() == 2 * n + 1), br.rows()
    finally:
        out, st = br.stop()
        pty.close()
    want = replay(cap, STATEFUL)
    header, body = want.split(b"\n", 1)
    assert out == header + b"\n" + body + body
    assert st["seq_restarts"] == 1 and st["stale"] == 0 and st["lost"] == 0


def test_config_file_equals_options(capture, tmp_path):
    cap, _ = capture
    conf = tmp_path / "chain.conf"
    conf.write_text("# the stateful chain as a file\nnone\npredict=2\ntrace=3\n")
    got = subprocess.run([str(BRIDGE), "--in", f"file:{cap}", "--out", "stdout", "--config",
                          str(conf)], check=True, capture_output=True)
    assert got.stdout == replay(cap, STATEFUL)


def test_udp_loopback_equals_replay(capture):
    cap, n = capture
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    br = Bridge(["--in", f"udp:127.0.0.1:{port}", "--out", "stdout", "--filter", "none",
                 *STATEFUL])
    try:
        assert br.wait_for(lambda b: b.saw("input up")), "".join(br.err)
        # the capture's own pace (1 kHz): no burst can overflow the socket buffer
        subprocess.run([str(SIM), str(cap), "--out", f"udp:127.0.0.1:{port}", "--rate",
                        "realtime"], check=True, capture_output=True)
        assert br.wait_for(lambda b: b.rows() == n + 1), br.rows()
    finally:
        out, st = br.stop()
    assert out == replay(cap, STATEFUL)
    assert st["frames_in"] == n and st["resyncs"] == 0


# ---- an independent decoder of the wire format (docs/wire-format.md) ----------------------
def crc32c(data):
    """Bitwise CRC-32C (reflected 0x82F63B78, init/xorout 0xFFFFFFFF)."""
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def cobs_decode(block):
    out, i = bytearray(), 0
    while i < len(block):
        code = block[i]
        out += block[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(block):
            out.append(0)
    return bytes(out)


STATUS_NAMES = ["ok", "warmup", "reset_jump", "reset_gap", "reject_nonfinite", "reject_zero",
                "reject_nonunit", "reject_time", "reject_lost"]


def test_crc32c_oracle_check_value():
    assert crc32c(b"123456789") == 0xE3069283


def test_serial_output_frames_carry_replay_values(capture, tmp_path):
    """--out serial: every output frame decodes (CRC-32C, COBS) to replay's row:
    same float32 bits, the status byte naming replay's status, FILTERED|VALID|POSITION,
    the input's sequence number."""
    cap, n = capture
    out_pty = Pty(tmp_path / "ttyCONSUMER")
    try:
        proc = subprocess.Popen([str(BRIDGE), "--in", f"file:{cap}", "--out",
                                 f"serial:{tmp_path / 'ttyCONSUMER'},921600", "--filter",
                                 "none", *STATEFUL], stderr=subprocess.PIPE)
        data = bytearray()
        while len(data) < n * FRAME_BYTES:  # a slow consumer: the bridge must wait for it
            ready, _, _ = select.select([out_pty.master], [], [], 10)
            assert ready, "bridge output stalled"
            data += os.read(out_pty.master, 997)
            time.sleep(0.0005)
        _, err = proc.communicate(timeout=10)
        assert proc.returncode == 0, err
        assert b"out_dropped=0" in err
    finally:
        out_pty.close()
    frames = [cobs_decode(f) for f in bytes(data).split(b"\0") if f]
    rows = replay(cap, STATEFUL).decode().splitlines()[1:]
    assert len(frames) == n == len(rows)
    for i, (f, row) in enumerate(zip(frames, rows)):
        assert len(f) == 48 and struct.unpack_from("<I", f, 44)[0] == crc32c(f[:44])
        ver, dev, flags, status, seq, t_ns = struct.unpack_from("<BBBBIq", f, 0)
        p = struct.unpack_from("<3f", f, 16)
        q = struct.unpack_from("<4f", f, 28)
        cols = row.split(",")
        assert (ver, dev, flags, seq) == (1, 0, 0x07, i)
        assert STATUS_NAMES[status] == cols[5]
        assert f"{t_ns // 10**9}.{t_ns % 10**9:09d}" == cols[0]
        want_q = struct.unpack("<4f", struct.pack("<4f", *map(float, cols[1:5])))
        want_p = struct.unpack("<3f", struct.pack("<3f", *map(float, cols[6:9])))
        assert q == want_q and p == want_p


def read_frames(fd, count, timeout=20.0):
    """Read `count` COBS frames from fd; returns their decoded bytes."""
    data, end = bytearray(), time.monotonic() + timeout
    while data.count(0) < count and time.monotonic() < end:
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            data += os.read(fd, 65536)
    return [cobs_decode(f) for f in bytes(data).split(b"\0") if f]


def test_output_port_vanishes_and_returns(capture, tmp_path):
    """The consumer's serial port goes away: the bridge notices on the next write,
    keeps reading its input, reopens the same path when it is back, and carries on
    with the following frames (the ones produced while it was down are lost)."""
    cap, n = capture
    wire, _ = sim_bytes(cap)
    half = n // 2
    frame = lambda k: wire[1 + k * FRAME_BYTES:1 + (k + 1) * FRAME_BYTES]
    pin, pout = Pty(tmp_path / "ttyIN"), Pty(tmp_path / "ttyOUT")
    br = Bridge(["--in", f"serial:{tmp_path / 'ttyIN'}", "--out",
                 f"serial:{tmp_path / 'ttyOUT'}", "--filter", "none", "--retry-max-ms", "100"])
    try:
        assert br.wait_for(lambda b: b.saw("input up")), "".join(br.err)
        writer = threading.Thread(target=pin.write_paced, args=(wire[:1 + half * FRAME_BYTES],))
        writer.start()  # live input: the consumer must read while the tracker sends
        first = read_frames(pout.master, half)
        writer.join()
        assert [struct.unpack_from("<I", f, 4)[0] for f in first] == list(range(half))
        pout.close()
        pin.write(frame(half))  # this output hits the vanished port
        assert br.wait_for(lambda b: b.saw("output down")), "".join(br.err)
        pout = Pty(tmp_path / "ttyOUT")
        assert br.wait_for(lambda b: b.saw("output up")), "".join(br.err)
        writer = threading.Thread(target=pin.write_paced, args=(wire[1 + (half + 1) * FRAME_BYTES:],))
        writer.start()
        rest = read_frames(pout.master, n - half - 1)
        writer.join()
        assert [struct.unpack_from("<I", f, 4)[0] for f in rest] == list(range(half + 1, n))
        assert all(struct.unpack_from("<I", f, 44)[0] == crc32c(f[:44]) for f in rest)
    finally:
        _, st = br.stop()
        pin.close()
        pout.close()
    assert st["out_reconnects"] == 1 and st["in_reconnects"] == 0
    assert st["frames_in"] == n and st["frames_out"] == n - 1


def test_bad_usage_and_help():
    assert subprocess.run([str(BRIDGE), "--help"], capture_output=True).returncode == 0
    assert subprocess.run([str(SIM), "--help"], capture_output=True).returncode == 0
    r = subprocess.run([str(BRIDGE), "--in", "file:x", "--out", "stdout", "--filter", "nope"],
                       capture_output=True)
    assert r.returncode == 2
    r = subprocess.run([str(BRIDGE), "--in", "bogus:x", "--out", "stdout"], capture_output=True)
    assert r.returncode == 2
