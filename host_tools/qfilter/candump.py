# SPDX-License-Identifier: MIT
"""qfilter CAN traffic and can-utils ``candump -L`` logs, in Python: an
implementation of docs/wire-format.md ("The pose frame", "CAN") written from
the document, independent of port/wire/can.c, used to write logs for tests
and to read them (``capture.read(path, "candump")``).

Log lines: ``(SEC.USEC) IFACE ID#DATA`` (classic), ``(SEC.USEC) IFACE
ID##FDATA`` (CAN FD, F the flags nibble); ID 3 or 8 hex digits. Reading:
frames are reassembled (one slot per device, a newer sequence abandons the
partial pose, repeated fragments overwrite, a pose only whole and with its
CRC-32C, version, flags, device and sequence checked); the poses of one
sequence number form a record, device d at index d, t the pose's own
timestamp; the first record fixes the device count; a missing pose is a NaN
dropout; a repeated pose is read once (docs/captures.md).
"""

from __future__ import annotations

import re
import struct
from typing import Iterable, Iterator, List, Optional, Tuple

import numpy as np

VERSION = 1
FRAME_SIZE = 48
F_VALID, F_POSITION, F_FILTERED = 1, 2, 4
DEFAULT_BASE = 0x0F5
FRAGMENTS = 6
FD_WHOLE = 7
MAX_DEVICES = 8
SLOTS = 16
_LAYOUT = "<BBBBIq3f4f"  # version, device, flags, status, seq, t_ns, p, q


def crc32c(data: bytes) -> int:
    """CRC-32C (Castagnoli), reflected 0x82F63B78, init and xorout 0xFFFFFFFF."""
    crc = 0xFFFFFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF


def encode_frame(device: int, seq: int, t_ns: int, q, p=None, flags: Optional[int] = None) -> bytes:
    """The 48-byte pose frame (floats as float32, little-endian)."""
    if flags is None:
        flags = F_VALID | (F_POSITION if p is not None else 0)
    p = (0.0, 0.0, 0.0) if p is None else p
    body = struct.pack(_LAYOUT, VERSION, device, flags, 0, seq & 0xFFFFFFFF, t_ns,
                       *(float(v) for v in p), *(float(v) for v in q))
    return body + struct.pack("<I", crc32c(body))


def decode_frame(frame: bytes) -> Optional[tuple]:
    """(device, flags, seq, t_ns, q (4,), p (3,)) or None if any check fails."""
    if len(frame) != FRAME_SIZE or struct.unpack("<I", frame[44:])[0] != crc32c(frame[:44]):
        return None
    version, device, flags, _status, seq, t_ns, *vals = struct.unpack(_LAYOUT, frame[:44])
    if version != VERSION or flags & ~(F_VALID | F_POSITION | F_FILTERED):
        return None
    return device, flags, seq, t_ns, np.array(vals[3:7]), np.array(vals[0:3])


def can_id(base: int, device: int, seq: int, fragment: int) -> int:
    return (base & 0x3FF) << 19 | (device & 0xFF) << 11 | (seq & 0xFF) << 3 | (fragment & 7)


def frames_of(frame: bytes, device: int, seq: int, fd: bool = False,
              base: int = DEFAULT_BASE) -> List[Tuple[int, bool, bytes]]:
    """(id, fd, data) CAN frames carrying one pose frame."""
    if fd:
        return [(can_id(base, device, seq, FD_WHOLE), True, frame)]
    return [(can_id(base, device, seq, k), False, frame[8 * k:8 * k + 8]) for k in range(FRAGMENTS)]


def format_line(t: float, iface: str, ident: int, fd: bool, data: bytes, extended: bool = True,
                fd_flags: int = 1) -> str:
    """One candump -L line (no newline)."""
    ident_text = f"{ident:08X}" if extended else f"{ident:03X}"
    sep = f"##{fd_flags:X}" if fd else "#"
    return f"({t:.6f}) {iface} {ident_text}{sep}{data.hex().upper()}"


_LINE_RE = re.compile(r"\((\d+(?:\.\d*)?)\)[ \t]+(\S+)[ \t]+([0-9A-Fa-f]+)#(#[0-9A-Fa-f]|[Rr])?"
                      r"([0-9A-Fa-f.]*)[ \t]*\Z")


def parse_line(line: str) -> Optional[Tuple[int, bool, bytes]]:
    """(id, fd, data) of a data frame, None for a remote frame; ValueError if malformed.
    A standard (3-digit) id is returned as -1: never qfilter traffic."""
    m = _LINE_RE.match(line)
    if not m:
        raise ValueError("not a candump -L line '(sec) iface id#data'")
    ident_text, kind, hexdata = m.group(3), m.group(4), m.group(5).replace(".", "")
    if len(ident_text) not in (3, 8):
        raise ValueError("identifier must have 3 or 8 hex digits")
    if kind and kind in "Rr":
        return None
    fd = bool(kind)
    if len(hexdata) % 2 or len(hexdata) // 2 > (64 if fd else 8):
        raise ValueError("bad data bytes")
    ident = int(ident_text, 16) if len(ident_text) == 8 else -1
    return ident, fd, bytes.fromhex(hexdata)


class Reassembler:
    """Classic fragments and FD frames back into poses (docs/wire-format.md)."""

    def __init__(self, base: int = DEFAULT_BASE):
        self.base = base
        self.slots = {}  # device -> [seq8, {fragment: bytes}], in least-recently-used order
        self.counts = dict(foreign=0, malformed=0, duplicates=0, abandoned=0, bad=0, poses=0)

    def _finish(self, frame: bytes, device: int, seq8: int):
        pose = decode_frame(frame)
        if pose is None or pose[0] != device or pose[2] & 0xFF != seq8:
            self.counts["bad"] += 1
            return None
        self.counts["poses"] += 1
        return pose

    def push(self, ident: int, fd: bool, data: bytes):
        if ident < 0 or ident > 0x1FFFFFFF or ident >> 19 != self.base:
            self.counts["foreign"] += 1
            return None
        device, seq8, k = ident >> 11 & 0xFF, ident >> 3 & 0xFF, ident & 7
        if k == FD_WHOLE:
            if not fd or len(data) != FRAME_SIZE:
                self.counts["malformed"] += 1
                return None
            return self._finish(data, device, seq8)
        if k >= FRAGMENTS or len(data) != 8:
            self.counts["malformed"] += 1
            return None
        slot = self.slots.pop(device, None)
        if slot is None and len(self.slots) == SLOTS:
            self.slots.pop(next(iter(self.slots)))  # evict the least recently touched
            self.counts["abandoned"] += 1
        if slot is not None and slot[0] != seq8:
            self.counts["abandoned"] += 1
            slot = None
        if slot is None:
            slot = [seq8, {}]
        if k in slot[1]:
            self.counts["duplicates"] += 1
        slot[1][k] = data
        if len(slot[1]) < FRAGMENTS:
            self.slots[device] = slot  # most recently touched last
            return None
        return self._finish(b"".join(slot[1][i] for i in range(FRAGMENTS)), device, seq8)


def iter_records(lines: Iterable[Tuple[int, str]], name: str,
                 base: int = DEFAULT_BASE) -> Iterator[tuple]:
    """(t_ns, q (ndev,4), p (ndev,3) or None) records from numbered lines."""
    reasm = Reassembler(base)
    ndev, has_p = 0, False
    pending = None  # [seq, t_ns, {device: (q, p, has_p)}]
    lineno = 0

    def emit(rec):
        nonlocal ndev, has_p
        seq, t_ns, poses = rec
        if ndev == 0:
            top = max(poses)
            ndev, has_p = top + 1, poses[top][2]
        if max(poses) >= ndev:
            raise ValueError(f"{name}:{lineno}: candump: device id beyond the {ndev} "
                             "of the first record")
        q = np.full((ndev, 4), np.nan)
        p = np.zeros((ndev, 3))
        for d, (qd, pd, _) in poses.items():
            q[d], p[d] = qd, pd
        return t_ns, q, (p if has_p else None)

    for lineno, line in lines:
        try:
            frame = parse_line(line)
        except ValueError as e:
            raise ValueError(f"{name}:{lineno}: candump: {e}") from None
        if frame is None:
            continue
        pose = reasm.push(*frame)
        if pose is None:
            continue
        device, flags, seq, t_ns, q, p = pose
        if device >= MAX_DEVICES:
            raise ValueError(f"{name}:{lineno}: candump: device id {device} above {MAX_DEVICES - 1}")
        if pending is not None and seq == pending[0] and device in pending[2]:
            continue  # the same pose again
        if pending is not None and seq != pending[0]:
            yield emit(pending)
            pending = None
        if pending is None:
            pending = [seq, t_ns, {}]
        pending[2][device] = (q, p, bool(flags & F_POSITION))
    if pending is not None:
        yield emit(pending)
