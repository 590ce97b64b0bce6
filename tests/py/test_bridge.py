# SPDX-License-Identifier: MIT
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
from wire_reference import cobs_decode, crc32c, crc32c_bitwise

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
# QF_BRIDGE_BUILD: where qf-bridge and qf-tracker-sim come from (make test-port-asan points
# it at the sanitizer build); qf-replay, the reference, always comes from QF_BUILD.
TOOLS = Path(os.environ.get("QF_BRIDGE_BUILD", BUILD))
BRIDGE = TOOLS / "qf-bridge"
SIM = TOOLS / "qf-tracker-sim"
REPLAY = BUILD / "qf-replay"
FRAME_BYTES = 50  # COBS(48-byte frame) + 0x00: always 50 (no block boundary inside)
WAIT_S = 20.0  # the longest any one step may take (rows arriving, a process ending)
REORDER_WINDOW = 64  # QFB_REORDER_WINDOW of port/posix/qf_bridge.c

_MISSING = [str(p) for p in (BRIDGE, SIM, REPLAY) if not p.exists()]
# A make target (QF_BUILD set) built them first: missing is a failure there, never a skip.
pytestmark = pytest.mark.skipif(
    bool(_MISSING) and "QF_BUILD" not in os.environ,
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

# ---- every process a test starts: bounded, and its stderr shown when the test fails ----
_LOGS = []  # (name, callable returning its stderr so far) of the current test


@pytest.fixture(autouse=True)
def show_stderr():
    """Prints the stderr of every simulator and bridge the test ran (pytest shows it for a
    failed test only), and fails at once if the binaries under test are missing."""
    assert not _MISSING, f"not built: {_MISSING}"
    _LOGS.clear()
    yield
    for name, text in _LOGS:
        print(f"---- {name} stderr ----\n{text()}")
    _LOGS.clear()


def all_stderr():
    return "".join(f"\n---- {name} stderr ----\n{text()}" for name, text in _LOGS)


def run(args, what, timeout=WAIT_S, ok=(0,), **kw):
    """subprocess.run, bounded: a tool that does not finish in `timeout` s is killed and
    the test fails saying what it was doing; its stderr joins the failure report."""
    name = Path(str(args[0])).name
    try:
        r = subprocess.run([str(a) for a in args], timeout=timeout, stderr=subprocess.PIPE,
                           **({"stdout": subprocess.PIPE} | kw))
    except subprocess.TimeoutExpired as e:
        err = (e.stderr or b"").decode(errors="replace")
        _LOGS.append((f"{name} ({what}, killed)", lambda: err))
        raise AssertionError(f"{name} did not finish within {timeout} s: {what}"
                             + all_stderr()) from None
    err = r.stderr.decode(errors="replace")
    _LOGS.append((f"{name} ({what})", lambda: err))
    if ok is not None:
        assert r.returncode in ok, f"{name} exited {r.returncode}: {what}" + all_stderr()
    return r


def families():
    r = run([REPLAY, "--list-filters"], "listing the filter families")
    names = set(r.stdout.decode().split())
    assert "none" in names, f"qf-replay --list-filters gave {names}: every family would skip"
    return names


def write_capture(path, n=3000, dropouts=(700, 701, 1500), freq=0.5, t0=0.0, phase=0.0):
    rows = ["t,qw,qx,qy,qz,px,py,pz"]
    for i in range(n):
        t = t0 + i / 1000.0
        a = 0.8 * math.sin(2 * math.pi * freq * (t - t0) + phase)
        ax = (0.3, 0.8, math.sqrt(1 - 0.3**2 - 0.8**2))
        s = math.sin(a / 2)
        q = (math.cos(a / 2), ax[0] * s, ax[1] * s, ax[2] * s)
        p = (0.1 * math.cos(t + phase), 1.6 + 0.02 * math.sin(3 * t), -0.05 * t)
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
    out = run([REPLAY, "--filter", family, *args, cap], f"qf-replay of {Path(cap).name}").stdout
    assert out.count(b"\n") >= 2, f"qf-replay of {cap} gave no rows"  # a reference with rows
    return out


def body(csv):
    """The rows of a CSV without its header."""
    return csv.split(b"\n", 1)[1]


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
        self.closed = False

    def write_paced(self, data, chunk=25 * FRAME_BYTES, pause=0.001):
        """Like a tracker: bursts with pauses, so a live consumer can keep up."""
        for i in range(0, len(data), chunk):
            self.write(data[i:i + chunk])
            time.sleep(pause)

    def write(self, data, timeout=WAIT_S):
        """All of data into the master, bounded: if the bridge stops reading, the tty
        buffer stays full and this fails instead of blocking for ever."""
        view, end = memoryview(data), time.monotonic() + timeout
        while view:
            left = end - time.monotonic()
            _, ready, _ = select.select([], [self.master], [], max(left, 0))
            assert ready, (f"pty write stalled {timeout} s with {len(view)} of {len(data)} "
                           "bytes left: the bridge stopped reading" + all_stderr())
            n = os.write(self.master, view[:4096])
            view = view[n:]

    def close(self):
        if not self.closed:
            self.closed = True
            os.close(self.master)
            os.close(self.slave)


class Bridge:
    """qf-bridge with its stdout and stderr collected by threads."""

    def __init__(self, args):
        self.proc = subprocess.Popen([str(BRIDGE), *map(str, args)], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE)
        self.out = bytearray()
        self.err = []
        self.lock = threading.Lock()
        self.threads = [threading.Thread(target=self._pump_out, daemon=True),
                        threading.Thread(target=self._pump_err, daemon=True)]
        for t in self.threads:
            t.start()
        _LOGS.append(("qf-bridge " + " ".join(map(str, args)), self.stderr))

    def _pump_out(self):
        for chunk in iter(lambda: self.proc.stdout.read1(65536), b""):
            with self.lock:
                self.out += chunk

    def _pump_err(self):
        for line in iter(self.proc.stderr.readline, b""):
            with self.lock:
                self.err.append(line.decode(errors="replace"))

    def stderr(self):
        with self.lock:
            return "".join(self.err)

    def wait_for(self, pred, what, timeout=WAIT_S):
        """Bounded: fails after `timeout` s naming what it waited for, with the rows seen
        and every process's stderr."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                if pred(self):
                    return True
            if self.proc.poll() is not None:
                break  # it exited: nothing more will come
            time.sleep(0.01)
        with self.lock:
            if pred(self):
                return True
        raise AssertionError(f"waited {timeout} s for {what}: not seen (rows={self.rows()}, "
                             f"bridge rc={self.proc.poll()})" + all_stderr())

    def wait_rows(self, n, what="", timeout=WAIT_S):
        return self.wait_for(lambda b: b.rows() == n, f"{n} CSV lines {what}".strip(), timeout)

    def rows(self):
        return self.out.count(b"\n")

    def saw(self, text, count=1):
        return sum(text in line for line in self.err) >= count

    def stop(self):
        """SIGTERM, then a bounded wait (killed after WAIT_S): (stdout, the last stats)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            rc = self.proc.wait(timeout=WAIT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=WAIT_S)
            raise AssertionError(f"qf-bridge ignored SIGTERM for {WAIT_S} s" + all_stderr())
        for t in self.threads:
            t.join(timeout=5)
        assert rc == 0, f"qf-bridge exited {rc}" + all_stderr()
        return bytes(self.out), stats(self.err)


def stats(lines):
    found = [l for l in lines if "qf-bridge: stats" in l]
    assert found, "qf-bridge printed no statistics line"
    return {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", found[-1])}


def start_bridge(tmp_path, settings=(), family="none"):
    link = tmp_path / "ttyTRACKER"
    pty = Pty(link)
    br = Bridge(["--in", f"serial:{link},921600", "--out", "stdout", "--filter", family,
                 "--retry-max-ms", "100", *settings])
    br.wait_for(lambda b: b.saw("input up"), "the bridge's 'input up' line")
    return pty, br


def sim_bytes(cap, *args):
    r = run([SIM, cap, "--out", "stdout", *args], "qf-tracker-sim writing the wire bytes")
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
        assert want.count(b"\n") == n + 1  # precondition: a reference with every row
        got = run([BRIDGE, "--in", f"file:{cap}", "--out", "stdout", "--filter", family,
                   *settings], f"qf-bridge --in file: ({family})")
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
    want = replay(cap, CHAINS[family], family)
    pty, br = start_bridge(tmp_path, CHAINS[family], family)
    try:
        sim = run([SIM, cap, "--out", "stdout", "--rate", "max"], "qf-tracker-sim into the pty",
                  stdout=pty.master)
        assert f"frames={n} damaged=0" in sim.stderr.decode()
        br.wait_rows(n + 1, "(every frame filtered)")
    finally:
        out, st = br.stop()
        pty.close()
    assert out == want
    assert st["frames_in"] == n and st["lost"] == 0 and st["resyncs"] == 0
    assert st["in_reconnects"] == 0
    assert st["proc_ns_max"] >= st["proc_ns_p99"] >= st["proc_ns_p50"] > 0


def delivered_rows(out, ref):
    """Map each output row to its index in replay's rows (t is unique)."""
    ref_rows = ref.decode().splitlines()
    index = {r.split(",", 1)[0]: i for i, r in enumerate(ref_rows[1:])}
    rows = out.decode().splitlines()
    assert rows[0] == ref_rows[0]
    assert len(rows) > 1, "no row delivered: nothing to compare"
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
        br.wait_rows(n - len(damaged) + 1, "(every undamaged frame)")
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
    assert st["seq_restarts"] == 0  # damage is never taken for a restart


def test_duplicates_and_reordering_are_dropped_and_counted(capture, tmp_path):
    cap, n = capture
    log = tmp_path / "faults.txt"
    wire, _ = sim_bytes(cap, "--duplicate", "0.02", "--reorder", "0.02", "--seed", "3",
                        "--fault-log", str(log))
    f = read_fault_log(log)
    dup, late = f["duplicated"], f["reordered"] - {n - 1}
    assert len(dup) > 10 and len(late) > 10  # precondition: the log is not empty
    assert f["damaged"] == set()
    pty, br = start_bridge(tmp_path)
    try:
        pty.write(wire)
        br.wait_rows(n - len(late) + 1, "(every frame but the late ones)")
    finally:
        out, st = br.stop()
        pty.close()
    got = delivered_rows(out, replay(cap))
    assert set(range(n)) - set(got) == late  # a late frame is useless to a live consumer
    assert st["stale"] == len(late) + len(dup & late)
    assert st["duplicates"] == len(dup - late)
    assert st["lost"] == len(late)
    assert st["resyncs"] == 0 and st["in_reconnects"] == 0
    assert st["seq_restarts"] == 0  # short reordering and duplicates are not restarts


def test_port_vanishes_and_returns(capture, tmp_path):
    cap, n = capture
    wire, _ = sim_bytes(cap)
    assert len(wire) == 1 + n * FRAME_BYTES
    cut = 1 + (n // 2) * FRAME_BYTES
    want = replay(cap, STATEFUL)
    pty, br = start_bridge(tmp_path, STATEFUL)
    try:
        pty.write(wire[:cut])
        br.wait_rows(n // 2 + 1, "(the first half)")
        br.proc.send_signal(signal.SIGUSR1)  # statistics on demand, the bridge runs on
        br.wait_for(lambda b: b.saw(f"stats frames_in={n // 2} "), "the SIGUSR1 statistics")
        pty.close()  # the device is unplugged: the bridge sees EIO / hang-up
        br.wait_for(lambda b: b.saw("input down"), "'input down' after the pty closed")
        time.sleep(0.3)  # a few failed reopen attempts against the dead path
        pty = Pty(tmp_path / "ttyTRACKER")  # a new device node behind the same name
        br.wait_for(lambda b: b.saw("reconnected"), "'reconnected' with the new pty")
        pty.write(wire[cut:])
        br.wait_rows(n + 1, "(the second half after the reconnect)")
        assert br.proc.poll() is None  # never restarted
    finally:
        out, st = br.stop()
        pty.close()
    assert out == want
    assert st["in_reconnects"] == 1 and st["lost"] == 0
    assert st["seq_restarts"] == 0  # the same tracker's stream carried on: no chain reset


def test_tracker_restart_restarts_the_chain(capture, tmp_path):
    """The same capture twice: the second run's sequence numbers and times start
    over, as after a tracker power cycle. The bridge must restart that device's
    chain, so both halves equal replay; nothing is dropped as stale."""
    cap, n = capture
    wire, _ = sim_bytes(cap)
    want = replay(cap, STATEFUL)
    pty, br = start_bridge(tmp_path, STATEFUL)
    try:
        pty.write(wire + wire)
        br.wait_rows(2 * n + 1, "(both runs)")
    finally:
        out, st = br.stop()
        pty.close()
    assert out == want + body(want)
    assert st["seq_restarts"] == 1 and st["stale"] == 0 and st["lost"] == 0
    # the very same bytes twice, run id included: the sequence far behind shows it
    assert st["restarts_by_seq"] == 1


def test_config_file_equals_options(capture, tmp_path):
    cap, _ = capture
    conf = tmp_path / "chain.conf"
    conf.write_text("# the stateful chain as a file\nnone\npredict=2\ntrace=3\n")
    want = replay(cap, STATEFUL)
    assert want != replay(cap)  # precondition: the settings change the output
    got = run([BRIDGE, "--in", f"file:{cap}", "--out", "stdout", "--config", conf],
              "qf-bridge --config")
    assert got.stdout == want


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_udp_bridge(settings=STATEFUL, family="none"):
    port = free_udp_port()
    br = Bridge(["--in", f"udp:127.0.0.1:{port}", "--out", "stdout", "--filter", family,
                 *settings])
    br.wait_for(lambda b: b.saw("input up"), "the bridge's 'input up' line")
    return port, br


def test_udp_loopback_equals_replay(capture):
    cap, n = capture
    want = replay(cap, STATEFUL)
    port, br = start_udp_bridge()
    try:
        # the capture's own pace (1 kHz): no burst can overflow the socket buffer
        run([SIM, cap, "--out", f"udp:127.0.0.1:{port}", "--rate", "realtime"],
            "qf-tracker-sim over UDP")
        br.wait_rows(n + 1, "(every datagram)")
    finally:
        out, st = br.stop()
    assert out == want
    assert st["frames_in"] == n and st["resyncs"] == 0


# ---- an independent decoder of the wire format (docs/wire-format.md) ----------------------
STATUS_NAMES = ["ok", "warmup", "reset_jump", "reset_gap", "reject_nonfinite", "reject_zero",
                "reject_nonunit", "reject_time", "reject_lost"]


def test_crc32c_oracle_check_value():
    assert crc32c(b"123456789") == 0xE3069283
    # the byte table agrees with the bit-by-bit definition it is built from
    for data in (b"", b"\x00", bytes(range(256)), b"\xff" * 47):
        assert crc32c(data) == crc32c_bitwise(data)


def test_serial_output_frames_carry_replay_values(capture, tmp_path):
    """--out serial: every output frame decodes (CRC-32C, COBS) to replay's row:
    same float32 bits, the status byte naming replay's status, FILTERED|VALID|POSITION,
    the input's sequence number."""
    cap, n = capture
    rows = replay(cap, STATEFUL).decode().splitlines()[1:]
    out_pty = Pty(tmp_path / "ttyCONSUMER")
    proc = subprocess.Popen([str(BRIDGE), "--in", f"file:{cap}", "--out",
                             f"serial:{tmp_path / 'ttyCONSUMER'},921600", "--filter",
                             "none", *STATEFUL], stderr=subprocess.PIPE)
    err = b""
    _LOGS.append(("qf-bridge --out serial:", lambda: err.decode(errors="replace")))
    try:
        data, end = bytearray(), time.monotonic() + WAIT_S
        while len(data) < n * FRAME_BYTES:  # a slow consumer: the bridge must wait for it
            left = end - time.monotonic()
            assert left > 0, f"{len(data)} of {n * FRAME_BYTES} bytes in {WAIT_S} s"
            ready, _, _ = select.select([out_pty.master], [], [], left)
            assert ready, f"bridge output stalled at {len(data)} of {n * FRAME_BYTES} bytes"
            data += os.read(out_pty.master, 997)
            time.sleep(0.0005)
        _, err = proc.communicate(timeout=WAIT_S)
        assert proc.returncode == 0, err
        assert b"out_dropped=0" in err
    finally:
        if proc.poll() is None:
            proc.kill()
            _, err = proc.communicate(timeout=WAIT_S)
        out_pty.close()
    frames = [cobs_decode(f) for f in bytes(data).split(b"\0") if f]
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


def read_frames(fd, count, what, timeout=WAIT_S):
    """Read `count` COBS frames from fd (bounded); returns their decoded bytes."""
    data, end = bytearray(), time.monotonic() + timeout
    while data.count(0) < count and time.monotonic() < end:
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            data += os.read(fd, 65536)
    assert data.count(0) >= count, (f"waited {timeout} s for {count} frames ({what}): "
                                    f"{data.count(0)} came" + all_stderr())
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
        br.wait_for(lambda b: b.saw("input up"), "the bridge's 'input up' line")
        writer = threading.Thread(target=pin.write_paced, args=(wire[:1 + half * FRAME_BYTES],))
        writer.start()  # live input: the consumer must read while the tracker sends
        first = read_frames(pout.master, half, "the first half")
        writer.join(timeout=WAIT_S)
        assert not writer.is_alive(), f"the paced pty writer did not finish in {WAIT_S} s"
        assert [struct.unpack_from("<I", f, 4)[0] for f in first] == list(range(half))
        pout.close()
        pin.write(frame(half))  # this output hits the vanished port
        br.wait_for(lambda b: b.saw("output down"), "'output down' after the consumer left")
        pout = Pty(tmp_path / "ttyOUT")
        br.wait_for(lambda b: b.saw("output up"), "'output up' with the new consumer pty")
        writer = threading.Thread(target=pin.write_paced, args=(wire[1 + (half + 1) * FRAME_BYTES:],))
        writer.start()
        rest = read_frames(pout.master, n - half - 1, "the second half")
        writer.join(timeout=WAIT_S)
        assert not writer.is_alive(), f"the paced pty writer did not finish in {WAIT_S} s"
        assert [struct.unpack_from("<I", f, 4)[0] for f in rest] == list(range(half + 1, n))
        assert rest and all(struct.unpack_from("<I", f, 44)[0] == crc32c(f[:44]) for f in rest)
    finally:
        _, st = br.stop()
        pin.close()
        pout.close()
    assert st["out_reconnects"] == 1 and st["in_reconnects"] == 0
    assert st["frames_in"] == n and st["frames_out"] == n - 1


def test_bad_usage_and_help(tmp_path):
    assert run([BRIDGE, "--help"], "qf-bridge --help").returncode == 0
    assert run([SIM, "--help"], "qf-tracker-sim --help").returncode == 0
    # precondition: with a known filter the same command gets past the usage checks
    # (the capture does not exist: a runtime error, 1), so the 2 below is the filter's
    r = run([BRIDGE, "--in", f"file:{tmp_path / 'x'}", "--out", "stdout", "--filter", "none"],
            "qf-bridge with a missing capture", ok=(1,))
    r = run([BRIDGE, "--in", f"file:{tmp_path / 'x'}", "--out", "stdout", "--filter", "nope"],
            "qf-bridge --filter nope", ok=(2,))
    assert b"unknown filter" in r.stderr
    r = run([BRIDGE, "--in", "bogus:x", "--out", "stdout"], "qf-bridge --in bogus:x", ok=(2,))
    assert b"unknown link" in r.stderr
    for dev in ("", "256", "-1", "1x"):
        r = run([BRIDGE, "--in", f"file:{tmp_path / 'x'}", "--out", "stdout", "--device", dev],
                f"qf-bridge --device '{dev}'", ok=(2,))
        assert b"--device" in r.stderr


# ---- link specs: a bad one is a usage error (2, one line) before anything opens ----------
BAD_SPECS = [
    ("in", "udp:127.0.0.1:99999"), ("in", "udp:127.0.0.1:abc"), ("in", "udp:127.0.0.1:-1"),
    ("in", "udp:127.0.0.1:0"), ("in", "udp:127.0.0.1:"), ("in", "udp:127.0.0.1: 9000"),
    ("in", "udp:300.1.1.1:9000"), ("in", "udp:1.2.3:9000"), ("in", "udp::9000"),
    ("in", "udp:[::1:9000"), ("in", "udp:[::g]:9000"), ("in", "udp:a..b:9000"), ("in", "udp:bad name:9000"),
    ("in", "udp:-lead.example:9000"), ("in", "udp:99999"), ("in", "udp:"),
    ("out", "udp:127.0.0.1:99999"), ("out", "udp:300.1.1.1:9000"), ("out", "udp:9000"),
    ("out", "udp:localhost:abc"),
    ("in", "serial:/dev/ttyS0,abc"), ("in", "serial:/dev/ttyS0,-1"),
    ("in", "serial:/dev/ttyS0,12345"), ("in", "serial:/dev/ttyS0,"), ("in", "serial:,115200"),
    ("in", "serial:"), ("out", "serial:/dev/ttyS0,99999999"),
    ("in", "can:"), ("in", "can:a/b"), ("in", "can:x:y"), ("in", "can:sixteen_chars_xx"),
    ("in", "can:vcan0,base=0x400"), ("in", "can:vcan0,base=-1"), ("in", "can:vcan0,base="),
    ("in", "can:vcan0,base=12x"), ("in", "can:vcan0,fast"), ("out", "can:vcan0,base=1024"),
    ("in", "usb:"), ("in", "usb:1d6b"), ("in", "usb:1d6b:"), ("in", "usb:-1:2"),
    ("in", "usb:12345:1"), ("in", "usb:1d6b:0104x"), ("in", "usb:0x1d6b:0104"),
    ("in", "usb: 1d6b:0104"), ("out", "usb:1d6b:0104"),
    ("in", "file:"), ("out", "file:x"), ("in", "stdout"), ("in", "tcp:127.0.0.1:9000"),
]


@pytest.mark.parametrize("role,spec", BAD_SPECS)
def test_bad_link_spec_is_a_usage_error(capture, role, spec):
    cap, _ = capture
    args = ["--in", spec, "--out", "stdout"] if role == "in" else \
        ["--in", f"file:{cap}", "--out", spec]
    t0 = time.monotonic()
    r = run([BRIDGE, *args, "--retry-max-ms", "100"], f"qf-bridge --{role} {spec}", ok=(2,),
            timeout=10)
    lines = r.stderr.decode().splitlines()
    assert len(lines) == 1 and lines[0].startswith("qf-bridge: "), lines
    assert r.stdout == b""  # nothing opened, nothing written
    assert time.monotonic() - t0 < 5  # no retry loop before giving up


@pytest.mark.parametrize("spec", ["udp:127.0.0.1:99999", "udp:300.1.1.1:9000",
                                  "serial:/dev/null,12345", "can:a/b,fd"])
def test_sim_bad_out_spec_is_a_usage_error(capture, spec):
    cap, _ = capture
    r = run([SIM, cap, "--out", spec], f"qf-tracker-sim --out {spec}", ok=(2,), timeout=10)
    assert len(r.stderr.decode().splitlines()) == 1 and r.stdout == b""


def test_good_link_specs_are_not_usage_errors(tmp_path):
    """The positive control of the bad specs: the same kinds, well formed, pass the
    checks; where nothing is there to open, the bridge waits for it (retries)."""
    port = free_udp_port()
    good = [f"udp:127.0.0.1:{port}", f"udp:{port}", f"udp:localhost:{port}",
            f"udp:[::1]:{port}", f"serial:{tmp_path / 'absent'},921600", "can:qfabsent0",
            "can:qfabsent0,fd,base=0x3FF", "can:qfabsent0,base=1023", "usb:1D6B:104"]
    for spec in good:
        if spec.startswith("usb:") and not usb_supported():
            continue  # a build without libusb: usb: itself is a usage error there
        br = Bridge(["--in", spec, "--out", "stdout", "--retry-max-ms", "100"])
        try:
            br.wait_for(lambda b: b.saw("input up") or b.saw("input not ready"),
                        f"'input up' or 'input not ready' for {spec}")
        finally:
            br.stop()  # rc 0: ran until told to stop


def usb_supported():
    r = run([BRIDGE, "--in", "usb:1d6b:zz", "--out", "stdout"], "probing usb: support", ok=(2,))
    return b"no USB support" not in r.stderr


# ---- UDP: every datagram a fresh decode ---------------------------------------------------
def test_udp_cut_datagram_costs_itself_only(capture):
    """A datagram cut short (no trailing 0x00, or less) loses its own frame, never the next
    datagram's; a datagram with only its 0x00 missing still holds a whole frame."""
    cap, _ = capture
    wire, _ = sim_bytes(cap, "--run-id", "5")
    frame = lambda k: wire[1 + k * FRAME_BYTES:1 + (k + 1) * FRAME_BYTES]
    cut_lengths = [1, 2, 10, 25, 40, 48, 49]  # 49: everything but the 0x00
    datagrams, lost = [], set()
    for k in range(60):
        if k % 3 == 0:
            n = cut_lengths[(k // 3) % len(cut_lengths)]
            datagrams.append(frame(k)[:n])
            if n < FRAME_BYTES - 1:
                lost.add(k)
        else:
            datagrams.append(frame(k))
    datagrams.append(frame(60) + frame(61))  # two frames in one datagram
    datagrams.append(frame(62) + frame(63)[:20])  # a whole frame, then a cut one
    lost.add(63)
    datagrams.append(frame(64))
    want = sorted(set(range(65)) - lost)
    assert len(lost) >= 15 and len(want) >= 45  # precondition: both kinds plenty
    port, br = start_udp_bridge(settings=())
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for d in datagrams:
                tx.sendto(d, ("127.0.0.1", port))
                time.sleep(0.0005)
        br.wait_rows(len(want) + 1, "(every whole frame)")
    finally:
        out, st = br.stop()
    assert delivered_rows(out, replay(cap)) == want
    assert st["frames_in"] == len(want) and st["resyncs"] == len(lost)
    assert st["resyncs"] == (st["crc_errors"] + st["length_errors"] + st["cobs_errors"]
                             + st["format_errors"] + st["oversize"])
    assert st["lost"] == len([k for k in lost if k > want[0]])  # gaps seen by sequence
    assert st["seq_restarts"] == 0


# ---- a tracker that restarts: nothing it sends after the restart is lost ------------------
def restart_captures(tmp_path, first, t0_second=0.0):
    """The first run's capture (`first` frames) and the second run's (1000 frames, another
    motion, its clock restarted at t0_second)."""
    a, b = tmp_path / f"first{first}.csv", tmp_path / "second.csv"
    write_capture(a, n=first, dropouts=(first // 2,))
    write_capture(b, n=1000, dropouts=(300,), freq=0.7, t0=t0_second, phase=1.0)
    return a, b


class Tracker:
    """The link a simulated tracker uses into a bridge: a pty (as fast as it takes) or UDP
    (at the capture's own pace: no burst overflows the socket buffer)."""

    def __init__(self, transport, tmp_path, settings=STATEFUL):
        self.transport = transport
        if transport == "pty":
            self.pty, self.br = start_bridge(tmp_path, settings)
            self.out, self.rate, self.stdout = "stdout", "max", self.pty.master
        else:
            self.pty = None
            port, self.br = start_udp_bridge(settings)
            self.out, self.rate, self.stdout = f"udp:127.0.0.1:{port}", "realtime", None

    def args(self, cap, run_id=None, rate=None):
        extra = [] if run_id is None else ["--run-id", str(run_id)]
        return [SIM, cap, "--out", self.out, "--rate", rate or self.rate, *extra]

    def send(self, cap, run_id=None):
        kw = {"stdout": self.stdout} if self.stdout is not None else {}
        return run(self.args(cap, run_id), f"qf-tracker-sim {Path(cap).name} over "
                   f"{self.transport}", timeout=60, **kw)

    def start(self, cap, rate):
        """The simulator in the background (to be cut short)."""
        return subprocess.Popen(list(map(str, self.args(cap, None, rate))),
                                stderr=subprocess.PIPE, stdout=self.stdout
                                if self.stdout is not None else subprocess.DEVNULL)

    def stop(self):
        try:
            return self.br.stop()
        finally:
            if self.pty:
                self.pty.close()


RESTARTS = [  # transport, frames before the restart, run ids of the two runs, what shows it
    ("pty", 10, (1, 2), "run_id"), ("pty", 500, (1, 2), "run_id"),
    ("pty", 5000, (1, 2), "run_id"),
    ("udp", 10, (1, 2), "run_id"), ("udp", 500, (1, 2), "run_id"),
    ("udp", 5000, (1, 2), "run_id"),
    # senders without a run id (0), or whose new run drew the same one: the link or the
    # sequence numbers show it
    ("pty", 500, (0, 0), "seq"), ("pty", 5000, (0, 0), "seq"), ("pty", 500, (7, 7), "seq"),
    ("udp", 10, (0, 0), "source"), ("udp", 500, (9, 9), "source"),
]


@pytest.mark.parametrize("transport,first,run_ids,shown_by", RESTARTS)
def test_tracker_restart_loses_nothing(tmp_path, transport, first, run_ids, shown_by):
    """The simulator runs `first` frames, then starts over (sequence and time from 0, a new
    motion): every frame of the second run comes out, and from the restart on the output
    is qf-replay's of the second run's capture (the chain restarted on its first frame)."""
    a, b = restart_captures(tmp_path, first)
    want_a, want_b = replay(a, STATEFUL), replay(b, STATEFUL)
    tr = Tracker(transport, tmp_path)
    try:
        tr.send(a, run_ids[0])
        tr.br.wait_rows(first + 1, "(the first run)")
        tr.send(b, run_ids[1])
        tr.br.wait_rows(first + 1000 + 1, "(the first run and all of the second)")
    finally:
        out, st = tr.stop()
    assert out == want_a + body(want_b)
    assert st["frames_in"] == first + 1000
    assert st["seq_restarts"] == 1 and st[f"restarts_by_{shown_by}"] == 1
    assert st["stale"] == 0 and st["duplicates"] == 0 and st["lost"] == 0


def test_restart_shown_by_time_ahead(tmp_path):
    """No run id and a restart within the reorder window, but the tracker's clock went on:
    a count behind with the time ahead is a restart too."""
    a, b = restart_captures(tmp_path, 10, t0_second=100.0)
    want_a, want_b = replay(a, STATEFUL), replay(b, STATEFUL)
    tr = Tracker("pty", tmp_path)
    try:
        tr.send(a, 0)
        tr.br.wait_rows(11, "(the first run)")
        tr.send(b, 0)
        tr.br.wait_rows(1011, "(both runs)")
    finally:
        out, st = tr.stop()
    assert out == want_a + body(want_b)
    assert st["seq_restarts"] == 1 and st["restarts_by_time"] == 1 and st["stale"] == 0


def test_restart_within_window_needs_run_id(tmp_path):
    """Negative control of the run id, after its positive on the same data: a tracker
    without one that restarts 10 frames after its start, clock and count both from 0, over
    a pty, looks exactly like 10 late frames; they are dropped as stale and the chain is
    not restarted (docs/wire-format.md)."""
    a, b = restart_captures(tmp_path, 10)
    assert 10 <= REORDER_WINDOW  # the case this control is about
    want_a, want_b = replay(a, STATEFUL), replay(b, STATEFUL)
    results = []
    for run_ids in ((1, 2), (0, 0)):
        tr = Tracker("pty", tmp_path)
        try:
            tr.send(a, run_ids[0])
            tr.br.wait_rows(11, "(the first run)")
            tr.send(b, run_ids[1])
            want_rows = 1011 if run_ids[0] else 1011 - 10
            tr.br.wait_rows(want_rows, "(what the second run delivers)")
        finally:
            results.append(tr.stop())
    (out1, st1), (out0, st0) = results
    assert out1 == want_a + body(want_b) and st1["restarts_by_run_id"] == 1  # the positive
    # frames 0..8 of the second run are behind the first run's 9, frame 9 is "its duplicate"
    assert st0["seq_restarts"] == 0 and st0["stale"] == 9 and st0["duplicates"] == 1
    got_b = out0.split(b"\n")[11:-1]
    assert len(got_b) == 990
    assert got_b != body(want_b).split(b"\n")[10:-1]  # without the reset, not replay's rows


@pytest.mark.parametrize("transport", ["pty", "udp"])
def test_sim_killed_and_run_again(tmp_path, transport):
    """The tracker dies mid-stream (SIGKILL, possibly mid-frame) and starts again, with its
    default (random) run id: all of the second run comes out and equals replay."""
    a, b = restart_captures(tmp_path, 3000)
    want_a, want_b = replay(a, STATEFUL), replay(b, STATEFUL)
    tr = Tracker(transport, tmp_path)
    try:
        sim = tr.start(a, "realtime")  # at the capture's pace, so it can be cut short
        try:
            tr.br.wait_for(lambda br: br.rows() > REORDER_WINDOW + 40, "rows of the first run")
        finally:
            sim.kill()
            err = sim.communicate(timeout=WAIT_S)[1].decode(errors="replace")
            _LOGS.append(("qf-tracker-sim (first run, SIGKILLed)", lambda: err))
        time.sleep(0.2)  # whatever was in flight arrives
        k = tr.br.rows() - 1
        assert REORDER_WINDOW < k < 3000
        tr.send(b)
        tr.br.wait_rows(k + 1000 + 1, "(the second run, after the kill)")
    finally:
        out, st = tr.stop()
    head = b"\n".join(want_a.split(b"\n")[:k + 1]) + b"\n"
    assert out == head + body(want_b)
    assert st["seq_restarts"] == 1 and st["stale"] == 0 and st["lost"] == 0


def test_rerun_after_port_reconnect(capture, tmp_path):
    """The tracker's port goes away and returns (pty master closed, a new one behind the
    same name) and the tracker runs again from the start: nothing of the new run is lost."""
    cap, n = capture
    a, b = restart_captures(tmp_path, 724)
    want_a, want_b = replay(a, STATEFUL), replay(b, STATEFUL)
    tr = Tracker("pty", tmp_path)
    try:
        tr.send(a)
        tr.br.wait_rows(725, "(the first run)")
        tr.pty.close()
        tr.br.wait_for(lambda br: br.saw("input down"), "'input down' after the pty closed")
        tr.pty = Pty(tmp_path / "ttyTRACKER")
        tr.stdout = tr.pty.master
        tr.br.wait_for(lambda br: br.saw("reconnected"), "'reconnected' with the new pty")
        tr.send(b)
        tr.br.wait_rows(725 + 1000, "(the second run after the reconnect)")
    finally:
        out, st = tr.stop()
    assert out == want_a + body(want_b)
    assert st["in_reconnects"] == 1 and st["seq_restarts"] == 1 and st["stale"] == 0


def test_sim_sends_a_run_id(capture):
    """Every frame of one run carries the same run id, 1..255 unless told otherwise."""
    cap, n = capture
    for args, want in (((), None), (("--run-id", "42"), 42), (("--run-id", "0"), 0)):
        wire, summary = sim_bytes(cap, *args)
        frames = [cobs_decode(f) for f in wire.split(b"\0") if f]
        assert len(frames) == n
        ids = {f[3] for f in frames}
        assert len(ids) == 1, ids
        run_id = ids.pop()
        assert f"run_id={run_id} " in summary
        assert run_id == want if want is not None else 1 <= run_id <= 255


def interleaved(cap, settings, ndev=2):
    """qf-replay's rows of every device, record by record: the bridge's --device all."""
    per = [run([REPLAY, "--filter", "none", *[a for s in settings for a in ("--set", s)],
                "--device", str(d), cap], f"qf-replay --device {d}").stdout.split(b"\n")
           for d in range(ndev)]
    assert all(len(p) == len(per[0]) > 2 for p in per)  # one row per record and device
    rows = [r for rec in zip(*(p[1:-1] for p in per)) for r in rec]
    return per[0][0] + b"\n", b"".join(r + b"\n" for r in rows)


@pytest.mark.parametrize("transport,run_ids,shown_by", [("pty", (None, None), "run_id"),
                                                        ("udp", (0, 0), "source"),
                                                        ("pty", (0, 0), "seq")])
def test_two_device_tracker_restart(tmp_path, transport, run_ids, shown_by):
    """The bundled two-device captures (synth_short, 724 frames, then synth_default, 3616
    frames, both from t = 10 s): each device's chain restarts on its own first frame of the
    new run, nothing of it is lost, and both devices' rows equal qf-replay's."""
    a, b = ROOT / "captures" / "synth_short.pss", ROOT / "captures" / "synth_default.pss"
    head, rows_a = interleaved(a, STATEFUL)
    _, rows_b = interleaved(b, STATEFUL)
    n_a, n_b = rows_a.count(b"\n"), rows_b.count(b"\n")
    assert (n_a, n_b) == (724, 3616)
    tr = Tracker(transport, tmp_path, [*STATEFUL, "--device", "all"])
    tr.rate = "1000"  # records a second over UDP too: 2 datagrams a millisecond
    try:
        tr.send(a, run_ids[0])
        tr.br.wait_rows(n_a + 1, "(the first run, both devices)")
        tr.send(b, run_ids[1])
        tr.br.wait_rows(n_a + n_b + 1, "(both runs, both devices)")
    finally:
        out, st = tr.stop()
    assert out == head + rows_a + rows_b
    if run_ids[0] is None and st["restarts_by_run_id"] == 0:
        shown_by = "seq"  # the two random run ids were equal (1 in 255)
    assert st["seq_restarts"] == 2 and st[f"restarts_by_{shown_by}"] == 2
    assert st["stale"] == 0 and st["duplicates"] == 0 and st["lost"] == 0
    assert st["devices"] == 2


def test_late_frame_of_the_previous_run_is_stale(tmp_path):
    """Reordering across a restart: a frame of the old run that arrives after the new run's
    first frames is late (stale), not another restart; the new run's output stays replay's.
    Its positive first, on the same frames in order: nothing is stale."""
    a, b = restart_captures(tmp_path, 100)
    wire_a, _ = sim_bytes(a, "--run-id", "1")
    wire_b, _ = sim_bytes(b, "--run-id", "2")
    fa = lambda k: wire_a[1 + k * FRAME_BYTES:1 + (k + 1) * FRAME_BYTES]
    a_short = tmp_path / "first_without_98.csv"  # what the bridge sees of the first run
    lines = a.read_text().splitlines(keepends=True)
    a_short.write_text("".join(lines[:1 + 98] + lines[1 + 99:]))
    want_b = body(replay(b, STATEFUL))
    cut = 1 + 5 * FRAME_BYTES  # the new run's first 5 frames
    cases = [(wire_a + wire_b, 1101, replay(a, STATEFUL) + want_b, 0),
             (wire_a[:1 + 98 * FRAME_BYTES] + fa(99) + wire_b[:cut] + fa(98) + wire_b[cut:],
              1100, replay(a_short, STATEFUL) + want_b, 1)]
    for stream, rows, want, stale in cases:
        pty, br = start_bridge(tmp_path, STATEFUL)
        try:
            pty.write(stream)
            br.wait_rows(rows, "(both runs)")
        finally:
            out, st = br.stop()
            pty.close()
        assert out == want
        assert st["stale"] == stale and st["seq_restarts"] == 1
        assert st["restarts_by_run_id"] == 1
