#!/usr/bin/env python3
"""Writes tests/fuzz/corpus/fuzz_guard/stream: the input format of fuzz_guard.cpp (a 2-byte
little-endian length, a time-step byte, the packet) holding a sender's X-TI-SKEL packets, a gap and
its retransmission, two RTCP sender reports, and a second sender after a silence."""
import os
import random
import struct
import sys


def rtp(pt, seq, ts, ssrc, payload):
    return struct.pack("!BBHII", 0x80, pt, seq & 0xFFFF, ts & 0xFFFFFFFF, ssrc) + payload


def skel(key, config, start, end, frame, offset):
    b0 = (0x20 if key else 0) | (0x10 if config else 0) | (0x08 if start else 0) | (0x04 if end else 0)
    return struct.pack("!BBHI", b0, 0, frame, offset)


def record(packet, step):
    return struct.pack("<H", len(packet)) + bytes([step]) + packet


def main():
    r = random.Random(3)
    out = b""
    seq = 100
    for f in range(12):
        n = 3 if f % 4 == 0 else 1
        for k in range(n):
            out += record(rtp(96, seq, f * 6000, 0xABC,
                              skel(f % 4 == 0, False, k == 0, k == n - 1, f, k * 50) + r.randbytes(50)),
                          66 if k == 0 else 1)
            seq += 1
    seq += 2  # two packets lost, the second repaired
    out += record(rtp(96, seq, 80000, 0xABC, skel(False, False, True, True, 13, 0) + b"x" * 20), 66)
    out += record(rtp(97, 5, 80000, 0xDEF, struct.pack("!H", seq - 1) +
                      skel(False, False, True, True, 12, 0) + b"y" * 20), 5)
    report = struct.pack("!BBHIIIIII", 0x80, 200, 6, 0xABC, 1, 2, 3, 4, 5)
    out += record(report, 0x80 | 10) + record(report, 0x80 | 0x40 | 10)
    for k in range(4):  # another sender, after a silence
        out += record(rtp(96, 9000 + k, 5, 0x777, skel(True, False, True, True, k, 0) + b"z" * 10),
                      0x40 | 60 if k == 0 else 2)
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(__file__), "corpus", "fuzz_guard", "stream")
    with open(path, "wb") as f:
        f.write(out)


if __name__ == "__main__":
    main()
