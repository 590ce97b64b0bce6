# SPDX-License-Identifier: MIT
"""Live mode: a UDP -> Server-Sent-Events relay.

``qf-view --live udp:PORT`` (or ``udp:HOST:PORT``; HOST defaults to
127.0.0.1) binds a UDP socket and relays every pose it receives to the
pages connected to ``/api/live`` (an EventSource stream, one JSON object a
pose). A datagram is one of two things:

* **qfilter wire frames**, if it contains a ``0x00`` byte: what
  ``qf-bridge --out udp:HOST:PORT`` sends (version 1 of docs/wire-format.md:
  48-byte little-endian pose frames with CRC-32C, each COBS-encoded and
  ended by ``0x00``; one or more whole frames a datagram). A frame with the
  ``FILTERED`` flag goes to the ``filtered`` cube, a tracker frame to
  ``raw``; frames of other devices than the followed one (``--device N``,
  default: the first device seen) are counted and skipped; frames failing
  a check (COBS, length, CRC, version, reserved flags) are counted as
  malformed.
* **text, one pose a line**, in qf-replay's row format (docs/captures.md),
  optionally prefixed by the stream it belongs to (for scripts)::

      [STREAM,]t,qw,qx,qy,qz[,status[,px,py,pz]]

  ``STREAM`` is ``raw``, ``filtered`` or ``predicted`` (default
  ``filtered``); ``t`` in seconds; ``status`` a ``qf_status_str`` name
  (default ``ok``); lines starting with ``#`` or ``t,`` (a CSV header) and
  blank lines are skipped; a malformed line is counted and dropped.

Each client has a bounded queue (LIVE_QUEUE poses); a slow page loses the
oldest poses, never blocks the relay. ``/api/live/latest`` returns the last
pose of each stream and the counters as JSON (for scripts and tests).
"""

from __future__ import annotations

import json
import math
import queue
import socket
import struct
import threading
from typing import Dict, List, Optional, Tuple

LIVE_QUEUE = 2048
RCVBUF_BYTES = 4 << 20
LIVE_STREAMS = ("raw", "filtered", "predicted")


def status_name(status: int) -> str:
    """The C library's name of a qf_status code on the wire (qf_status_str, through
    the binding, loaded at the first frame), status_N for a code it does not know."""
    from .. import binding

    return binding.STATUS.get(status, f"status_{status}")


WIRE_VERSION = 1
WIRE_FRAME = struct.Struct("<BBBBIq3f4fI")  # version device flags status seq t_ns p q crc
FLAG_VALID, FLAG_POSITION, FLAG_FILTERED = 1, 2, 4


def _crc32c_table():
    table = []
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        table.append(c)
    return table


_CRC32C = _crc32c_table()


def crc32c(data: bytes) -> int:
    """CRC-32C (Castagnoli; reflected 0x82F63B78, init and xorout 0xFFFFFFFF)."""
    c = 0xFFFFFFFF
    for b in data:
        c = _CRC32C[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def cobs_decode(block: bytes) -> bytes:
    """One COBS block (without its 0x00 delimiter) -> the frame; ValueError if malformed."""
    out = bytearray()
    i = 0
    while i < len(block):
        code = block[i]
        if code == 0:
            raise ValueError("0x00 inside a COBS block")
        end = i + code
        if end > len(block):
            raise ValueError("COBS block shorter than its code promises")
        out += block[i + 1:end]
        i = end
        if code < 0xFF and i < len(block):  # a code below 0xFF stands for a zero byte
            out.append(0)
    return bytes(out)


def decode_wire_frame(frame: bytes) -> dict:
    """One 48-byte pose frame -> pose dict; ValueError with the failed check."""
    if len(frame) != WIRE_FRAME.size:
        raise ValueError(f"frame of {len(frame)} bytes, not {WIRE_FRAME.size}")
    version, device, flags, status, seq, t_ns, px, py, pz, qw, qx, qy, qz, crc = \
        WIRE_FRAME.unpack(frame)
    if crc != crc32c(frame[:44]):
        raise ValueError("CRC-32C mismatch")
    if version != WIRE_VERSION:
        raise ValueError(f"wire version {version}")
    if flags & ~(FLAG_VALID | FLAG_POSITION | FLAG_FILTERED):
        raise ValueError("reserved flags set")
    q = [qw, qx, qy, qz]
    filtered = bool(flags & FLAG_FILTERED)
    if not filtered and not flags & FLAG_VALID:
        name = "reject_lost"
    else:
        name = status_name(status) if filtered else "ok"
    pose = {"stream": "filtered" if filtered else "raw", "t": t_ns * 1e-9, "q": q,
            "status": name, "device": device, "seq": seq}
    if flags & FLAG_POSITION:
        pose["p"] = [px, py, pz]
    return pose


def parse_endpoint(spec: str) -> Tuple[str, int]:
    """'udp:PORT' or 'udp:HOST:PORT' -> (host, port); ValueError otherwise."""
    parts = spec.split(":")
    if parts[0] != "udp" or len(parts) not in (2, 3):
        raise ValueError(f"--live wants udp:PORT or udp:HOST:PORT, not {spec!r}")
    host = parts[1] if len(parts) == 3 else "127.0.0.1"
    try:
        port = int(parts[-1])
    except ValueError:
        raise ValueError(f"--live: bad port {parts[-1]!r}") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"--live: bad port {port}")
    return host, port


def parse_line(line: str) -> Optional[dict]:
    """One pose line -> {stream, t, q, status[, p]}; None for a skipped line.
    Raises ValueError for a malformed one."""
    line = line.strip()
    if not line or line.startswith("#") or line.startswith("t,"):
        return None
    fields = [f.strip() for f in line.split(",")]
    stream = "filtered"
    if fields[0] in LIVE_STREAMS:
        stream = fields.pop(0)
    if len(fields) not in (5, 6, 9):
        raise ValueError(f"expected t,qw,qx,qy,qz[,status[,px,py,pz]], got {len(fields)} fields")
    t = float(fields[0])
    q = [float(v) for v in fields[1:5]]
    if not all(math.isfinite(v) for v in [t, *q]):
        raise ValueError("non-finite time or quaternion")
    pose = {"stream": stream, "t": t, "q": q, "status": fields[5] if len(fields) > 5 else "ok"}
    if len(fields) == 9:
        pose["p"] = [float(v) for v in fields[6:9]]
    return pose


class LiveRelay:
    """Receives UDP datagrams on a thread and fans poses out to subscribers."""

    def __init__(self, host: str, port: int, device: Optional[int] = None):
        self.device = device  # wire frames: the device followed (None: the first seen)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        # room for bursts (a bridge replaying a file sends as fast as it can); the kernel
        # caps the request at net.core.rmem_max
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF_BYTES)
        self.sock.bind((host, port))
        self.sock.settimeout(0.2)
        self.address = self.sock.getsockname()
        self._lock = threading.Lock()
        self._clients: List[queue.Queue] = []
        self.latest: Dict[str, dict] = {}
        self.stats = {"datagrams": 0, "poses": 0, "malformed": 0, "other_devices": 0,
                      "last_error": ""}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="qf-view-udp", daemon=True)

    def start(self) -> "LiveRelay":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.sock.close()

    def subscribe(self) -> queue.Queue:
        q: queue.Queue = queue.Queue(maxsize=LIVE_QUEUE)
        with self._lock:
            self._clients.append(q)
        return q

    def unsubscribe(self, q: queue.Queue) -> None:
        with self._lock:
            if q in self._clients:
                self._clients.remove(q)

    def publish(self, pose: dict) -> None:
        if "p" in pose and not all(math.isfinite(v) for v in pose["p"]):
            # position unknown: none, rather than a NaN the page's JSON.parse refuses
            pose = {k: v for k, v in pose.items() if k != "p"}
        with self._lock:
            self.latest[pose["stream"]] = pose
            self.stats["poses"] += 1
            clients = list(self._clients)
        for q in clients:
            while True:
                try:
                    q.put_nowait(pose)
                    break
                except queue.Full:  # drop the oldest pose for this slow client
                    try:
                        q.get_nowait()
                    except queue.Empty:
                        pass

    def _malformed(self, what: str) -> None:
        with self._lock:
            self.stats["malformed"] += 1
            self.stats["last_error"] = what

    def feed(self, data: bytes) -> None:
        """Parses one datagram (wire frames if it holds a 0x00, else text) and
        publishes its poses."""
        with self._lock:
            self.stats["datagrams"] += 1
        if b"\x00" in data:
            return self._feed_wire(data)
        for line in data.decode("utf-8", "replace").splitlines():
            try:
                pose = parse_line(line)
            except ValueError as err:
                self._malformed(f"{line[:80]!r}: {err}")
                continue
            if pose is not None:
                self.publish(pose)

    def _feed_wire(self, data: bytes) -> None:
        # a datagram holds whole frames, each ended by 0x00; empty blocks are idle fill
        for block in data.split(b"\x00"):
            if not block:
                continue
            try:
                pose = decode_wire_frame(cobs_decode(block))
            except ValueError as err:
                self._malformed(f"wire frame: {err}")
                continue
            if not all(math.isfinite(v) for v in pose["q"]) or not any(pose["q"]):
                self._malformed("wire frame: no finite orientation")
                continue
            if self.device is None:
                self.device = pose["device"]
            if pose["device"] != self.device:
                with self._lock:
                    self.stats["other_devices"] += 1
                continue
            self.publish(pose)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data, _ = self.sock.recvfrom(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            self.feed(data)

    def snapshot(self) -> str:
        with self._lock:
            return json.dumps({"latest": self.latest, "stats": dict(self.stats)})
