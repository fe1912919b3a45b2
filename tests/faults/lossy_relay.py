#!/usr/bin/env python3
"""A lossy link between two sites on 127.0.0.1 (docs/reliability.md, "Site link").

Relays a site link: RTP from IN to OUT, RTCP from IN+1 to OUT+1, and the receiver's RTCP reports
from OUT+5 back to IN+5, as pipelines/site-sender.sh and site-receiver.sh use their ports. On the
RTP path it can drop, reorder and duplicate packets:

  --burst START,SECONDS,FRACTION  drop FRACTION of the packets from START s for SECONDS
                                  (0 before and after), e.g. 5,1,0.2; START -1: from when the
                                  relay gets SIGUSR1
  --reorder FRACTION              hold that fraction of packets back behind the next 1-3 packets
  --duplicate FRACTION            send that fraction of packets twice

Runs for --seconds (default 60), or until SIGTERM, and prints what it did: packets relayed, dropped, reordered and
duplicated, and on CLOCK_MONOTONIC (seconds) when it relayed its first RTP packet and when the
burst began and ended.
Python's standard library only.
"""
import argparse
import random
import select
import signal
import socket
import sys
import time


def bound(port):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    s.bind(("127.0.0.1", port))
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inport", type=int)
    ap.add_argument("outport", type=int)
    ap.add_argument("--burst", default="")
    ap.add_argument("--reorder", type=float, default=0)
    ap.add_argument("--duplicate", type=float, default=0)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    burst = [float(x) for x in a.burst.split(",")] if a.burst else None
    rtp, rtcp, back = bound(a.inport), bound(a.inport + 1), bound(a.outport + 5)
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    routes = {rtp: a.outport, rtcp: a.outport + 1, back: a.inport + 5}
    counts = {"relayed": 0, "dropped": 0, "reordered": 0, "duplicated": 0}
    held = []  # [packets still to pass, bytes]
    start = time.monotonic()
    first = None
    stop = []

    def begin_burst(*_):
        burst[0] = time.monotonic() - start

    signal.signal(signal.SIGUSR1, begin_burst)
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    while time.monotonic() - start < a.seconds and not stop:
        try:
            ready, _, _ = select.select(list(routes), [], [], 0.05)
        except InterruptedError:
            continue
        for s in ready:
            data = s.recv(65536)
            port = routes[s]
            if s is not rtp:
                try:
                    out.sendto(data, ("127.0.0.1", port))
                except OSError:
                    pass
                continue
            if first is None:
                first = time.monotonic()
            t = time.monotonic() - start
            if burst and 0 <= burst[0] <= t < burst[0] + burst[1] and rng.random() < burst[2]:
                counts["dropped"] += 1
                continue
            sends = [data]
            if rng.random() < a.duplicate:
                sends.append(data)
                counts["duplicated"] += 1
            if rng.random() < a.reorder:
                held.append([rng.randint(1, 3), data])
                counts["reordered"] += 1
                sends = sends[1:]
            for d in sends:
                out.sendto(d, ("127.0.0.1", port))
                counts["relayed"] += 1
                for h in held:
                    h[0] -= 1
                for h in [h for h in held if h[0] <= 0]:
                    out.sendto(h[1], ("127.0.0.1", port))
                    counts["relayed"] += 1
                    held.remove(h)
    times = {"first": first}
    if burst and burst[0] >= 0:
        times.update({"burst-start": start + burst[0], "burst-end": start + burst[0] + burst[1]})
    print(" ".join(f"{k}={v}" for k, v in counts.items()),
          " ".join(f"{k}={v:.3f}" for k, v in times.items() if v is not None))
    return 0


if __name__ == "__main__":
    sys.exit(main())
