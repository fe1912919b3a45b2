#!/usr/bin/env python3
"""A hostile sender for a site receiver's RTP port (docs/reliability.md, "A hostile sender").

Sends one kind of bad traffic at a fixed rate to 127.0.0.1 (loopback only), for a fixed time:

  random          random bytes of random length (mostly not RTP at all)
  random-payload  valid RTP headers (payload type 96, one SSRC, in sequence), random payloads
  fragments       valid RTP and X-TI-SKEL headers with absurd offsets, sizes and flags
  endless         a unit's first fragment, then continuation fragments that never end
  corrupt-key     one-packet key frames whose bytes (and so their CRC) are wrong
  new-ssrc        well-formed packets, each under a new SSRC
  rtcp-flood      RTCP sender reports, each under a new SSRC, to PORT + 1 (the RTCP port)

Usage: hostile_sender.py MODE PORT [--rate PACKETS_PER_S] [--seconds S] [--seed N]
Prints the packets sent. Python's standard library only.
"""
import argparse
import random
import socket
import struct
import sys
import time

MODES = ("random", "random-payload", "fragments", "endless", "corrupt-key", "new-ssrc", "rtcp-flood")


def rtp(pt, seq, ts, ssrc, payload):
    return struct.pack("!BBHII", 0x80, pt, seq & 0xFFFF, ts & 0xFFFFFFFF, ssrc) + payload


def skel(key, config, start, end, frame, offset):
    b0 = (0x20 if key else 0) | (0x10 if config else 0) | (0x08 if start else 0) | (0x04 if end else 0)
    return struct.pack("!BBHI", b0, 0, frame & 0xFFFF, offset & 0xFFFFFFFF)


class Attack:
    def __init__(self, mode, rng):
        self.mode = mode
        self.rng = rng
        self.ssrc = rng.getrandbits(32)
        self.seq = rng.getrandbits(16)
        self.ts = rng.getrandbits(32)
        self.frame = rng.getrandbits(16)
        self.offset = 0

    def packet(self):
        r = self.rng
        self.seq += 1
        self.ts += 90
        m = self.mode
        if m == "random":
            return r.randbytes(r.randint(1, 1500))
        if m == "random-payload":
            return rtp(96, self.seq, self.ts, self.ssrc, r.randbytes(r.randint(1, 1400)))
        if m == "fragments":
            start = r.random() < 0.3
            offset = 0 if start else r.getrandbits(32)
            body = r.randbytes(r.randint(1, 1400))
            return rtp(96, self.seq, self.ts, self.ssrc,
                       skel(r.random() < 0.5, r.random() < 0.2, start, r.random() < 0.3,
                            r.getrandbits(16), offset) + body)
        if m == "endless":
            body = r.randbytes(1388)
            first = self.offset == 0
            p = rtp(96, self.seq, 1000, self.ssrc, skel(True, False, first, False, 7, self.offset) + body)
            self.offset += len(body)
            return p
        if m == "corrupt-key":
            self.frame += 1
            return rtp(96, self.seq, self.ts, self.ssrc,
                       skel(True, False, True, True, self.frame, 0) + b"TISK" + r.randbytes(200))
        if m == "new-ssrc":
            self.frame += 1
            return rtp(96, r.getrandbits(16), self.ts, r.getrandbits(32),
                       skel(False, False, True, True, self.frame, 0) + r.randbytes(100))
        if m == "rtcp-flood":
            return struct.pack("!BBHIIIIII", 0x80, 200, 6, r.getrandbits(32), r.getrandbits(32),
                               r.getrandbits(32), self.ts, 1, 100)
        raise ValueError(m)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=MODES)
    ap.add_argument("port", type=int)
    ap.add_argument("--rate", type=float, default=2000)
    ap.add_argument("--seconds", type=float, default=30)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    attack = Attack(a.mode, random.Random(a.seed))
    port = a.port + 1 if a.mode == "rtcp-flood" else a.port
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    start = time.monotonic()
    sent = 0
    while True:
        now = time.monotonic() - start
        if now >= a.seconds:
            break
        due = int(now * a.rate) + 1
        while sent < due:
            try:
                sock.sendto(attack.packet(), ("127.0.0.1", port))
            except OSError:
                pass  # nothing listening (ICMP port unreachable): go on
            sent += 1
        time.sleep(0.002)
    print(f"{a.mode}: {sent} packets to 127.0.0.1:{port} in {a.seconds:g} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
