#!/usr/bin/env python3
"""What an attacker on the path can send to a site receiver protected with SRTP (docs/security.md),
on 127.0.0.1 only. From a capture of the real stream so far (tcpdump -w, read with pcap_udp.py):

  clear N      N well-formed X-TI-SKEL key frames (magic TISK, a valid-looking payload header) in
               the clear, under an SSRC of their own, to PORT: the receiver must count them as
               unknown-sender
  forge N      N such packets under the real sender's SSRC (its next sequence numbers) to
               RELAY_PORT, where a sender with the wrong key (tisrtpenc with another key file)
               protects them and sends them on to PORT: the receiver must count them as forged
  replay N     the first N packets the real sender sent (from the capture), sent again to PORT:
               the receiver must count them as replayed

Usage: forging_sender.py CAPTURE PORT RELAY_PORT [--clear N] [--forge N] [--replay N]
       [--rate PACKETS_PER_S]
Prints what it sent ("clear 40 ssrc 99", "forge 40 ssrc 1234", "replay 40"). Python's standard library
only.
"""
import argparse
import os
import random
import socket
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pcap_udp  # noqa: E402


def rtp(seq, ts, ssrc, payload):
    return struct.pack("!BBHII", 0x80, 96, seq & 0xFFFF, ts & 0xFFFFFFFF, ssrc) + payload


def key_frame(rng, frame):
    # The X-TI-SKEL payload header of a whole key frame unit (docs/rtp-payload.md), then a body
    # that starts as a key frame does.
    return struct.pack("!BBHI", 0x20 | 0x08 | 0x04, 0, frame & 0xFFFF, 0) + b"TISK" + rng.randbytes(400)


def main():
    a = argparse.ArgumentParser()
    a.add_argument("capture")
    a.add_argument("port", type=int)
    a.add_argument("relay_port", type=int)
    a.add_argument("--clear", type=int, default=0)
    a.add_argument("--forge", type=int, default=0)
    a.add_argument("--replay", type=int, default=0)
    a.add_argument("--rate", type=float, default=200)
    o = a.parse_args()
    rng = random.Random(7)
    # The real sender's stream (payload type 96; its retransmissions are 97).
    real = [p for _, dst, p in pcap_udp.datagrams(o.capture)
            if dst == o.port and len(p) >= 12 and p[1] & 0x7F == 96]
    if not real:
        sys.exit("forging_sender: no packet to port %d in %s yet" % (o.port, o.capture))
    ssrc = struct.unpack("!I", real[-1][8:12])[0]
    last_seq = struct.unpack("!H", real[-1][2:4])[0]
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gap = 1.0 / o.rate

    def send(packet, port):
        s.sendto(packet, ("127.0.0.1", port))
        time.sleep(gap)

    stranger = rng.getrandbits(32)
    for i in range(o.clear):
        send(rtp(i, 90 * i, stranger, key_frame(rng, i)), o.port)
    print("clear", o.clear, "ssrc", stranger)
    for i in range(o.forge):
        send(rtp(last_seq + 100 + i, 90 * i, ssrc, key_frame(rng, i)), o.relay_port)
    print("forge", o.forge, "ssrc", ssrc)
    first = [p for p in real if struct.unpack("!I", p[8:12])[0] == ssrc][:o.replay]
    for p in first:
        send(p, o.port)
    print("replay", len(first))


if __name__ == "__main__":
    main()
