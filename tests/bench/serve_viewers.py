#!/usr/bin/env python3
"""ti-serve with many RTSP viewers: how soon each decodes, and what they cost the server.

Starts build/pipelines/ti-serve (the live studio site, or --replay FILE), then in this process
RTSP clients (rtspsrc ! rtptiskeldepay ! tiskeldec ! fakesink, as any client would use it):

- join: CLIENTS clients joining STAGGER seconds apart; for each, the wall time from its
  pipeline's start (set to PLAYING) to its first decoded cloud;
- cost: the server's CPU time (user + system, /proc/PID/stat) over WINDOW seconds with 1 client
  and with CLIENTS clients, alternating, RUNS times each; it prints each run and the medians.

Usage: GST_PLUGIN_PATH=build/plugins /usr/bin/python3 tests/bench/serve_viewers.py
           [--serve build/pipelines/ti-serve] [--clients 4] [--stagger 1.5] [--window 6]
           [--runs 3] [--replay FILE] [--port 28754]
Needs Debian's python3 with python3-gi and python3-gst-1.0.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

import gi

gi.require_version("Gst", "1.0")
from gi.repository import GLib, Gst  # noqa: E402

TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS  # utime, stime


class Client:
    def __init__(self, url):
        self.pipeline = Gst.parse_launch(
            f'rtspsrc location="{url}" latency=100 ! rtptiskeldepay ! '
            "tiskeldec max-errors=-1 ! fakesink name=sink signal-handoffs=true sync=false")
        self.first = None
        self.frames = 0
        self.pipeline.get_by_name("sink").connect("handoff", self.on_handoff)
        self.started = time.monotonic()
        self.pipeline.set_state(Gst.State.PLAYING)

    def on_handoff(self, *args):
        self.frames += 1
        if self.first is None:
            self.first = time.monotonic() - self.started

    def stop(self):
        self.pipeline.set_state(Gst.State.NULL)


def pump(seconds):
    """Runs the default main context (the clients' buses) for a while."""
    ctx = GLib.MainContext.default()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ctx.iteration(False)
        time.sleep(0.01)


def wait_serving(proc):
    for line in proc.stdout:
        if line.startswith("ti-serve: serving"):
            return
    sys.exit("serve_viewers: ti-serve ended before it served")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--serve", default="build/pipelines/ti-serve")
    p.add_argument("--clients", type=int, default=4)
    p.add_argument("--stagger", type=float, default=1.5)
    p.add_argument("--window", type=float, default=6)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--replay")
    p.add_argument("--port", type=int, default=28754)
    a = p.parse_args()
    Gst.init(None)
    cmd = [a.serve, "--rtsp-port", str(a.port), "--http-port", "0", "--quiet"]
    if a.replay:
        cmd += ["--replay", a.replay]
    server = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    url = f"rtsp://127.0.0.1:{a.port}/site"
    try:
        wait_serving(server)
        warm = Client(url)  # the stream is running (a recording starts for its first viewer)
        pump(3)
        warm.stop()

        print(f"join: {a.clients} clients, {a.stagger} s apart")
        joins = []
        clients = []
        for i in range(a.clients):
            clients.append(Client(url))
            pump(a.stagger)
        pump(2)
        for i, c in enumerate(clients):
            print(f"  client {i}: first cloud {c.first if c.first is not None else float('nan'):.3f} s "
                  f"after it started, {c.frames} clouds")
            if c.first is not None:
                joins.append(c.first)
            c.stop()
        if joins:
            print(f"join: median {statistics.median(joins):.3f} s, worst {max(joins):.3f} s, "
                  f"{len(joins)} of {a.clients} decoded")

        print(f"cost: server CPU over {a.window} s windows")
        costs = {1: [], a.clients: []}
        for run in range(a.runs):
            for n in (1, a.clients):
                cs = [Client(url) for _ in range(n)]
                pump(1.5)  # joined
                c0, t0 = cpu_seconds(server.pid), time.monotonic()
                pump(a.window)
                c1, t1 = cpu_seconds(server.pid), time.monotonic()
                frames = sum(c.frames for c in cs)
                for c in cs:
                    c.stop()
                share = (c1 - c0) / (t1 - t0)
                costs[n].append(share)
                print(f"  run {run}: {n} client(s): {100 * share:.1f} % of a core "
                      f"({frames} clouds decoded in all)")
        m1, mn = statistics.median(costs[1]), statistics.median(costs[a.clients])
        print(f"cost: median {100 * m1:.1f} % of a core with 1 client, {100 * mn:.1f} % with "
              f"{a.clients}: {100 * (mn / m1 - 1):+.1f} %")
    finally:
        server.terminate()
        server.wait(10)


if __name__ == "__main__":
    main()
