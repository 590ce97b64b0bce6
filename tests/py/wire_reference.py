# SPDX-License-Identifier: MIT
"""An independent codec of the wire format (docs/wire-format.md), written here
from the definitions and not from port/wire: CRC-32C (Castagnoli, reflected
0x82F63B78, init/xorout 0xFFFFFFFF) and COBS (Cheshire & Baker 1999). The
tests of the bridge, the viewer's live relay and the device firmware check
the C codec and each other's output against it."""


def crc32c_bitwise(data) -> int:
    """CRC-32C bit by bit, the definition."""
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def _crc_table():
    table = []
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ (0x82F63B78 if c & 1 else 0)
        table.append(c)
    return table


_CRC_TABLE = _crc_table()


def crc32c(data) -> int:
    """CRC-32C by a byte table built from the bitwise definition above."""
    crc = 0xFFFFFFFF
    for b in data:
        crc = (crc >> 8) ^ _CRC_TABLE[(crc ^ b) & 0xFF]
    return crc ^ 0xFFFFFFFF


def cobs_encode(data: bytes) -> bytes:
    """COBS of data (no trailing 0x00)."""
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
    return bytes(out + bytes([len(block) + 1]) + block)


def cobs_decode(block: bytes):
    """The bytes a COBS block (without its 0x00) encodes; None if it is not one."""
    out, i = bytearray(), 0
    while i < len(block):
        code = block[i]
        if code == 0 or i + code > len(block):
            return None
        out += block[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(block):
            out.append(0)
    return bytes(out)
