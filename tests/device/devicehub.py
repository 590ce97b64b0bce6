# SPDX-License-Identifier: MIT
"""The host side of the device firmware tests (tests/device/test_device.py).

QEMU runs the device firmware with its UART on a Unix socket chardev. The hub
owns that socket and two pseudo-terminals, each reachable through a symlink:
`tracker` (qf-tracker-sim --out serial:... writes into it) and `control`
(qf-devctl talks through it). Bytes written to either pty go to the device;
bytes from the device are kept (`out`) and copied to the control pty while a
tool is attached. An independent decoder (COBS, CRC-32C, the frame layout of
docs/wire-format.md) turns the device's bytes back into frames and into
qf-replay's CSV rows.
"""

import math
import os
import select
import socket
import struct
import subprocess
import threading
import time
import tty
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "py"))
from wire_reference import cobs_decode, cobs_encode, crc32c  # noqa: E402,F401

STATUS_NAMES = ["ok", "warmup", "reset_jump", "reset_gap", "reject_nonfinite", "reject_zero",
                "reject_nonunit", "reject_time", "reject_lost"]
STAT_NAMES = ["frames_in", "frames_out", "crc_errors", "cobs_errors", "length_errors",
              "format_errors", "oversize", "resyncs", "out_drops", "rejected", "rx_overflow",
              "control", "worst_units"]
CTL_TYPE = 0xC1


def write_capture(path, n):
    """A 1 kHz CSV capture of n rows, orientation and position both moving
    (the device cost rows and port/cortex-m/device/trace_device.py)."""
    rows = ["t,qw,qx,qy,qz,px,py,pz"]
    for i in range(n):
        t = i / 1000.0
        a = 0.8 * math.sin(2 * math.pi * 0.5 * t)
        s = math.sin(a / 2)
        q = (math.cos(a / 2), 0.3 * s, 0.8 * s, math.sqrt(1 - 0.73) * s)
        p = (0.1 * math.cos(t), 1.6 + 0.02 * math.sin(3 * t), -0.05 * t)
        rows.append(f"{t:.6f}," + ",".join(f"{v:.9f}" for v in q + p))
    path.write_text("\n".join(rows) + "\n")


def control_frame(device, op, flags=0, token=1, offset=0, payload=b""):
    body = struct.pack("<BBBBHH", CTL_TYPE, device, op, flags, token, offset) + payload
    return body + struct.pack("<I", crc32c(body))


def serial(frame):
    return cobs_encode(frame) + b"\0"


def split_frames(data):
    """Decoded frames of a COBS byte stream (bad blocks as None)."""
    return [cobs_decode(f) for f in bytes(data).split(b"\0") if f]


def parse_pose(f):
    """A 48-byte pose frame as a dict, or None when it is not one."""
    if f is None or len(f) != 48 or struct.unpack_from("<I", f, 44)[0] != crc32c(f[:44]):
        return None
    ver, dev, flags, status, seq, t_ns = struct.unpack_from("<BBBBIq", f, 0)
    if ver != 1:
        return None
    return {"device": dev, "flags": flags, "status": status, "seq": seq, "t_ns": t_ns,
            "p": struct.unpack_from("<3f", f, 16), "q": struct.unpack_from("<4f", f, 28)}


def parse_ack(f):
    if f is None or len(f) < 12 or f[0] != CTL_TYPE:
        return None
    if struct.unpack_from("<I", f, len(f) - 4)[0] != crc32c(f[:-4]):
        return None
    _, dev, op, status, token, offset = struct.unpack_from("<BBBBHH", f, 0)
    return {"device": dev, "op": op, "status": status, "token": token, "offset": offset,
            "payload": f[8:-4]}


ANSWERED = ("pose", "control")


def classify(block):
    """What the firmware's stream decoder (docs/wire-format.md) makes of the
    bytes between two delimiters: "idle" (empty), "pose", "control", or the
    counter it lands in: "oversize" (more than 64 decoded bytes), "cobs" (a
    block promising more bytes than came), "length", "crc", "format"."""
    if not block:
        return "idle"
    length, left, zero_pending = 0, 0, False
    for b in block:  # the decoder's own walk (port/wire/cobs.c semantics, from the doc)
        if left == 0:  # a code byte
            if zero_pending:
                length += 1
            left, zero_pending = b - 1, b != 0xFF
        else:
            length += 1
            left -= 1
        if length > 64:
            return "oversize"
    if left:
        return "cobs"
    f = cobs_decode(block)
    if f[0] == CTL_TYPE:
        if len(f) < 12 or len(f) > 64:
            return "length"
        return "control" if struct.unpack_from("<I", f, len(f) - 4)[0] == crc32c(f[:-4]) \
            else "crc"
    if len(f) != 48:
        return "length"
    if struct.unpack_from("<I", f, 44)[0] != crc32c(f[:44]):
        return "crc"
    if f[0] != 1 or f[2] & ~0x07:
        return "format"
    return "pose"


def csv_row(p, has_p=True):
    """qf-replay's row (port/common/pose_csv.c) of a filtered frame."""
    t = p["t_ns"]
    sign, mag = ("-", -t) if t < 0 else ("", t)
    row = f"{sign}{mag // 10**9}.{mag % 10**9:09d}," + ",".join("%.9g" % v for v in p["q"])
    row += "," + STATUS_NAMES[p["status"]]
    if has_p:
        row += "," + ",".join("%.9g" % v for v in p["p"])
    return row


class Pty:
    def __init__(self, link):
        self.link = Path(link)
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # before any byte: no echo, no CR/LF mapping
        if self.link.is_symlink() or self.link.exists():
            self.link.unlink()
        os.symlink(os.ttyname(self.slave), self.link)

    def close(self):
        os.close(self.master)
        os.close(self.slave)


class DeviceHub:
    """QEMU + firmware + the byte pump between it and the host tools."""

    def __init__(self, tmp, machine, elf, boot_timeout=20.0, window=8, devices=4, qemu_args=(),
                 byte_gap=0.0):
        self.tmp = Path(tmp)
        self.sock_path = self.tmp / "uart.sock"
        self.tracker = Pty(self.tmp / "ttyTRACKER")
        self.control = Pty(self.tmp / "ttyCONTROL")
        self.out = bytearray()
        self.err = bytearray()
        self.lock = threading.Lock()
        self.forward_control = False
        self.stopping = False
        self._frames, self._parsed_to = [], 0
        self.sent = bytearray()  # bytes handed to QEMU's socket
        self.window = window
        self.devices = devices  # the firmware's QFD_MAX_DEVICES: ids it answers
        self.byte_gap = byte_gap  # s between the bytes handed to QEMU (0: whole chunks)
        self.expected = 0  # answerable frames forwarded
        self.answered = 0  # frames the device sent
        self.qemu = subprocess.Popen(
            ["qemu-system-arm", "-M", machine, "-display", "none", "-monitor", "none",
             "-semihosting", "-icount", "shift=6",
             "-chardev", f"socket,id=u0,path={self.sock_path},server=on,wait=on",
             "-serial", "chardev:u0", "-kernel", str(elf), *qemu_args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        threading.Thread(target=self._pump_log, daemon=True).start()
        # wait (bounded) for QEMU to create its listening socket; it waits for us
        end = time.monotonic() + boot_timeout
        self.sock = None
        while time.monotonic() < end and self.sock is None:
            try:
                s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                s.connect(str(self.sock_path))
                self.sock = s
            except OSError:
                s.close()
                if self.qemu.poll() is not None:
                    break
                time.sleep(0.02)
        assert self.sock is not None, "QEMU did not open its UART socket:\n" + self.log()
        self.pump = threading.Thread(target=self._pump, daemon=True)
        self.pump.start()
        self.drain = threading.Thread(target=self._drain, daemon=True)
        self.drain.start()
        assert self.wait_log("ready", boot_timeout), "firmware did not start:\n" + self.log()

    def _pump_log(self):
        for chunk in iter(lambda: self.qemu.stdout.read1(4096), b""):
            with self.lock:
                self.err += chunk

    def log(self):
        with self.lock:
            return self.err.decode(errors="replace")

    def wait_log(self, text, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.log():
                return True
            time.sleep(0.01)
        return False

    def _pump(self):
        """Host -> device: both ptys' bytes to QEMU's socket, frame by frame, at
        most `window` answerable frames (classify() says which the firmware
        answers) ahead of the device's answers; None: no limit, bytes as they
        come. A tracker at a fixed rate is never further ahead than its rate
        allows; the window does the same for a simulator at --rate max on a
        loaded machine, where QEMU's UART output (one socket write per byte)
        can fall behind its input and the firmware would rightly drop answers."""
        pending = bytearray()
        while not self.stopping:
            r, _, _ = select.select([self.tracker.master, self.control.master], [], [],
                                    0.005 if pending else 0.02)
            for fd in r:
                try:
                    pending += os.read(fd, 65536)
                except OSError:
                    pass
            while pending:
                if self.window is None:
                    n = len(pending)
                else:
                    end = pending.find(0)
                    if end < 0:
                        break  # wait for the frame's delimiter
                    with self.lock:
                        ahead = self.expected - self.answered
                    if ahead >= self.window:
                        break
                    n = end + 1
                    if self.answerable(bytes(pending[:end])):
                        with self.lock:
                            self.expected += 1
                chunk = bytes(pending[:n])
                del pending[:n]
                if self.byte_gap:  # one byte at a time, as a UART at a slow rate
                    for k in range(len(chunk)):
                        self.sock.sendall(chunk[k:k + 1])
                        time.sleep(self.byte_gap)
                else:
                    self.sock.sendall(chunk)
                with self.lock:
                    self.sent += chunk
                if self.window is None:
                    break

    def answerable(self, block):
        kind = classify(block)
        if kind == "pose":
            return cobs_decode(block)[1] < self.devices
        return kind == "control"

    def _drain(self):
        """Device -> host, on a thread of its own that does nothing else: QEMU
        writes the UART a byte at a time, and a socket holds only a few hundred
        unread one-byte writes before QEMU has to wait (and the firmware's
        transmit queue with it)."""
        while True:
            try:
                data = self.sock.recv(65536)
            except OSError:
                return
            if not data:
                return
            with self.lock:
                prev = self.out[-1] if self.out else 0
                for b in data:  # frames answered: delimiters after a non-empty frame
                    if b == 0 and prev != 0:
                        self.answered += 1
                    prev = b
                self.out += data
                fwd = self.forward_control
            if fwd:
                os.write(self.control.master, data)

    def send(self, data):
        """Raw bytes to the device as if from the tracker pty."""
        view = memoryview(bytes(data))
        while view:
            n = os.write(self.tracker.slave, view)
            view = view[n:]

    def forwarded(self):
        with self.lock:
            return bytes(self.sent)

    def output(self):
        with self.lock:
            return bytes(self.out)

    def frames(self):
        """Decoded frames so far (decoded once each: the stream only grows)."""
        data = self.output()
        end = data.rfind(b"\0") + 1
        if end > self._parsed_to:
            self._frames += split_frames(data[self._parsed_to:end])
            self._parsed_to = end
        return list(self._frames)

    def poses(self):
        return [p for p in map(parse_pose, self.frames()) if p]

    def acks(self):
        return [a for a in map(parse_ack, self.frames()) if a]

    def wait_poses(self, count, timeout):
        """Wait (bounded) until the device answered `count` pose frames."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                frames = self.out.count(0)  # cheap: decode only when enough arrived
            if frames >= count and len(self.poses()) >= count:
                return True
            if self.qemu.poll() is not None:
                return False
            time.sleep(0.2)
        return False

    def wait_caught_up(self, timeout):
        """Wait (bounded) until every answerable frame forwarded so far was
        answered (windowed mode). QEMU 7.2 sometimes stops reading the UART
        socket for seconds while the guest waits for a byte (seen with WFI and
        with a polling idle loop; it resumes on its own), so waits are long."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                if self.answered >= self.expected:
                    return True
            time.sleep(0.05)
        return False

    def devctl(self, tool, *args, timeout_ms=30000):
        with self.lock:
            self.forward_control = True
            window, self.window = self.window, 8  # a control frame is answered: paced as one
        try:
            r = subprocess.run([str(tool), "--link", f"serial:{self.control.link}",
                                "--timeout-ms", str(timeout_ms), *args],
                               capture_output=True, text=True, timeout=timeout_ms / 1000 + 10)
        finally:
            with self.lock:
                self.forward_control = False
                self.window = window
        return r

    def close(self):
        self.stopping = True
        self.pump.join(timeout=5)
        self.qemu.terminate()
        self.drain.join(timeout=5)
        try:
            self.qemu.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.qemu.kill()
            self.qemu.wait(timeout=10)
        self.sock.close()
        self.tracker.close()
        self.control.close()
