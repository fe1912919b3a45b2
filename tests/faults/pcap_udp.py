#!/usr/bin/env python3
"""The UDP datagrams of a pcap file (as tcpdump -w writes it), for the tests of the site link.

  pcap_udp.py FILE PORT [MARKER...] [--not-ssrc S]
      the number of datagrams to PORT (RTP: those of SSRC S left out), then, for each MARKER
      (text), how many of them hold it

As a module: datagrams(path) gives (source port, destination port, payload) in capture order.
Reads Ethernet (tcpdump -i lo), Linux cooked (-i any) and raw IP captures; IPv4 only.
Python's standard library only.
"""
import struct
import sys


def datagrams(path):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 24:
        return
    magic = struct.unpack("<I", data[:4])[0]
    if magic in (0xA1B2C3D4, 0xA1B23C4D):
        order = "<"
    elif magic in (0xD4C3B2A1, 0x4D3CB2A1):
        order = ">"
    else:
        raise ValueError(path + ": not a pcap file")
    linktype = struct.unpack(order + "I", data[20:24])[0]
    link_header = {1: 14, 113: 16, 276: 20, 101: 0, 228: 0}.get(linktype)
    if link_header is None:
        raise ValueError(path + ": link type %d is not read here" % linktype)
    at = 24
    while at + 16 <= len(data):
        caplen = struct.unpack(order + "I", data[at + 8:at + 12])[0]
        frame = data[at + 16:at + 16 + caplen]
        at += 16 + caplen
        ip = frame[link_header:]
        if len(ip) < 20 or ip[0] >> 4 != 4 or ip[9] != 17:
            continue
        ihl = (ip[0] & 15) * 4
        udp = ip[ihl:]
        if len(udp) < 8:
            continue
        src, dst, length = struct.unpack("!HHH", udp[:6])
        yield src, dst, udp[8:length]


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    port = int(argv[2])
    args = argv[3:]
    skip = None
    if "--not-ssrc" in args:
        i = args.index("--not-ssrc")
        skip = int(args[i + 1])
        del args[i:i + 2]
    payloads = [p for _, dst, p in datagrams(argv[1])
                if dst == port and not (skip is not None and len(p) >= 12 and
                                        struct.unpack("!I", p[8:12])[0] == skip)]
    print(len(payloads))
    for marker in args:
        m = marker.encode()
        print(sum(1 for p in payloads if m in p))


if __name__ == "__main__":
    main(sys.argv)
