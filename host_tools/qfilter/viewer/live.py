"""Live mode: a UDP -> Server-Sent-Events relay.

``qf-view --live udp:PORT`` (or ``udp:HOST:PORT``; HOST defaults to
127.0.0.1) binds a UDP socket and relays every pose it receives to the
pages connected to ``/api/live`` (an EventSource stream, one JSON object a
pose). The bridge's own wire format is not on main yet; until the lead
connects it, a datagram carries **text, one pose a line**, in qf-replay's
row format (docs/captures.md), optionally prefixed by the stream it
belongs to:

    [STREAM,]t,qw,qx,qy,qz[,status[,px,py,pz]]

* ``STREAM`` is ``raw``, ``filtered`` or ``predicted`` (default
  ``filtered``: what the bridge sends);
* ``t`` in seconds; ``status`` a ``qf_status_str`` name (default ``ok``);
* lines starting with ``#`` or ``t,`` (a CSV header) and blank lines are
  skipped; a malformed line is counted in ``/api/live/stats`` and dropped.

Each client has a bounded queue (LIVE_QUEUE poses); a slow page loses the
oldest poses, never blocks the relay. ``/api/live/latest`` returns the last
pose of each stream as JSON (for scripts and tests).
"""

from __future__ import annotations

import json
import math
import queue
import socket
import threading
from typing import Dict, List, Optional, Tuple

LIVE_QUEUE = 2048
LIVE_STREAMS = ("raw", "filtered", "predicted")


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

    def __init__(self, host: str, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.sock.settimeout(0.2)
        self.address = self.sock.getsockname()
        self._lock = threading.Lock()
        self._clients: List[queue.Queue] = []
        self.latest: Dict[str, dict] = {}
        self.stats = {"datagrams": 0, "poses": 0, "malformed": 0, "last_error": ""}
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

    def feed(self, data: bytes) -> None:
        """Parses one datagram and publishes its poses."""
        with self._lock:
            self.stats["datagrams"] += 1
        for line in data.decode("utf-8", "replace").splitlines():
            try:
                pose = parse_line(line)
            except ValueError as err:
                with self._lock:
                    self.stats["malformed"] += 1
                    self.stats["last_error"] = f"{line[:80]!r}: {err}"
                continue
            if pose is not None:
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
