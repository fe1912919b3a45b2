#!/usr/bin/env python3
"""Receives a site's performer in Python: each cloud as numpy arrays, with its skeleton.

A starting point for your own programs (docs/embedding.md, "Python"). It receives the skeleton
stream, from ti-serve over RTSP (--url) or from a sending site over RTP (--port, as
pipelines/site-sender.sh sends it), decodes it with the project's elements (tiskeldec) in a
GStreamer pipeline, and for each decoded cloud:
  - reads the appsink buffer by the layout of docs/media-types.md into numpy arrays:
    xyz, float32, shape (N, 3), metres, y up; rgb, uint8, shape (N, 3);
  - takes the skeleton's joints from tiskeldec's "ti-skeldec" element message of the same frame
    (its fields links and joints);
  - prints one line per cloud (frame number, points, the arrays' CRC-32s and the centre) and one
    line of joints.

Usage:
  receive.py --url rtsp://127.0.0.1:8554/site [--frames N] [--timeout S]
  receive.py --port 5000 (--key-file FILE | --insecure) [--frames N] [--timeout S]

It needs PyGObject with GStreamer's bindings and numpy (Debian: python3-gi, python3-gst-1.0,
python3-numpy) and GST_PLUGIN_PATH pointing at the project's plugin (build/plugins). It exits 0
when it got --frames clouds (or, without --frames, when the stream ended after at least one), 1
on an error or after --timeout seconds without a cloud, 2 on bad arguments.
"""
import argparse
import os
import queue
import struct
import sys
import zlib

DEBIAN_PYTHON = "/usr/bin/python3"
try:
    import numpy as np

    import gi

    gi.require_version("Gst", "1.0")
    from gi.repository import GLib, Gst  # noqa: E402
except (ImportError, ValueError) as missing:
    # Another python3 first on the PATH (a virtual environment, pyenv) may lack Debian's
    # bindings: run again with Debian's own, once.
    if (os.path.exists(DEBIAN_PYTHON) and not os.environ.get("TI_RECEIVE_REEXEC")
            and os.path.realpath(sys.executable) != os.path.realpath(DEBIAN_PYTHON)):
        os.environ["TI_RECEIVE_REEXEC"] = "1"
        os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON, os.path.abspath(__file__)] + sys.argv[1:])
    sys.exit(f"receive.py: {missing}: it needs PyGObject with GStreamer's bindings and numpy "
             "(Debian: python3-gi python3-gst-1.0 python3-numpy, which scripts/install-deps.sh "
             "installs)")

CLOUD_HEADER = struct.Struct("<4sHHII16x")  # magic, version, header size, flags, point count
FLAG_CLUSTER = 1
RTP_CAPS = "media=application,clock-rate=90000,encoding-name=X-TI-SKEL,payload=96"


def cloud_arrays(data):
    """application/x-ti-cloud bytes -> (xyz float32 (N, 3), rgb uint8 (N, 3))."""
    if len(data) < CLOUD_HEADER.size:
        raise ValueError(f"{len(data)} bytes is shorter than a cloud header")
    magic, version, header_size, flags, n = CLOUD_HEADER.unpack_from(data)
    if magic != b"TICL" or version != 1 or header_size < CLOUD_HEADER.size or flags & ~FLAG_CLUSTER:
        raise ValueError("not a version 1 application/x-ti-cloud buffer")
    expected = header_size + n * (16 if flags & FLAG_CLUSTER else 15)
    if len(data) != expected:
        raise ValueError(f"{len(data)} bytes, but {n} points need {expected}")
    # Copies: the buffer is unmapped after this, and its floats need not be 4-byte aligned.
    xyz = np.frombuffer(data, dtype="<f4", count=3 * n, offset=header_size).reshape(n, 3).copy()
    rgb = np.frombuffer(data, dtype=np.uint8, count=3 * n, offset=header_size + 12 * n)
    return xyz, rgb.reshape(n, 3).copy()


def pipeline_description(args):
    decode = ("rtptiskeldepay ! tiskeldec post-messages=true max-errors=-1 ! "
              "appsink name=clouds sync=false max-buffers=0")
    if args.url:
        return f'rtspsrc location="{args.url}" latency=200 ! {decode}'
    if args.key_file:
        return (f'udpsrc port={args.port} caps="application/x-srtp,{RTP_CAPS}" ! '
                f'tisrtpdec key-file="{args.key_file}" ! rtpjitterbuffer latency=200 ! {decode}')
    return (f'udpsrc port={args.port} caps="application/x-rtp,{RTP_CAPS}" ! '
            f"rtpjitterbuffer latency=200 ! {decode}")


class Receiver:
    def __init__(self, args):
        self.args = args
        self.loop = GLib.MainLoop()
        self.samples = queue.Queue()  # (frame number, bytes) from the streaming thread
        self.joints = {}  # frame number -> [(link name, (x, y, z))], from the messages
        self.clouds = 0
        self.status = 0
        self.idle_ms = 0
        self.pipeline = Gst.parse_launch(pipeline_description(args))
        sink = self.pipeline.get_by_name("clouds")
        sink.set_property("emit-signals", True)
        sink.connect("new-sample", self.on_sample)
        self.bus = self.pipeline.get_bus()

    def on_sample(self, sink):  # the streaming thread
        sample = sink.emit("pull-sample")
        if sample is None:  # the end of the stream, or a flush
            return Gst.FlowReturn.EOS
        buf = sample.get_buffer()
        ok, info = buf.map(Gst.MapFlags.READ)
        if ok:
            self.samples.put((buf.offset, bytes(info.data)))
            buf.unmap(info)
        return Gst.FlowReturn.OK

    def on_message(self, msg):
        t = msg.type
        if t == Gst.MessageType.ELEMENT and msg.get_structure().get_name() == "ti-skeldec":
            s = msg.get_structure()
            frame = s.get_value("frame-number")
            names = s.get_value("links") if s.has_field("links") else []
            values = s.get_value("joints") if s.has_field("joints") else []
            self.joints[frame] = [(names[i], tuple(values[3 * i:3 * i + 3]))
                                  for i in range(len(names))]
        elif t == Gst.MessageType.ERROR:
            err, _ = msg.parse_error()
            print(f"receive.py: error from {msg.src.get_name()}: {err.message}", file=sys.stderr)
            self.status = 1
            self.loop.quit()
        elif t == Gst.MessageType.EOS:
            self.drain()
            if self.args.frames and self.clouds < self.args.frames:
                print(f"receive.py: the stream ended after {self.clouds} of {self.args.frames} "
                      "clouds", file=sys.stderr)
                self.status = 1
            elif self.clouds == 0:
                print("receive.py: the stream ended without a cloud", file=sys.stderr)
                self.status = 1
            self.loop.quit()

    def report(self, frame, data):
        try:
            xyz, rgb = cloud_arrays(data)
        except ValueError as e:
            print(f"receive.py: frame {frame}: {e}", file=sys.stderr)
            self.status = 1
            self.loop.quit()
            return False
        centre = xyz.mean(axis=0) if len(xyz) else np.zeros(3)
        print(f"cloud frame={frame} points={len(xyz)} xyz={xyz.dtype}{xyz.shape} "
              f"rgb={rgb.dtype}{rgb.shape} xyz-crc={zlib.crc32(xyz.tobytes()):08x} "
              f"rgb-crc={zlib.crc32(rgb.tobytes()):08x} "
              f"centre=({centre[0]:.3f}, {centre[1]:.3f}, {centre[2]:.3f})")
        joints = self.joints.pop(frame, [])
        print(f"joints frame={frame} " +
              " ".join(f"{name}=({x:.3f},{y:.3f},{z:.3f})" for name, (x, y, z) in joints))
        self.clouds += 1
        if self.args.frames and self.clouds >= self.args.frames:
            self.loop.quit()
            return False
        return True

    def drain(self, count=None):
        """Prints the clouds that have come (at most `count` of them)."""
        got = False
        while self.loop.is_running() and (count is None or count > 0):
            try:
                frame, data = self.samples.get_nowait()
            except queue.Empty:
                break
            if count is not None:
                count -= 1
            got = True
            if not self.report(frame, data):
                break
        return got

    def tick(self):
        # The clouds queued by now, then the bus: tiskeldec posts a frame's message before it
        # pushes the frame's cloud, so each of those clouds has its message among these.
        ready = self.samples.qsize()
        while self.loop.is_running():
            msg = self.bus.pop()
            if msg is None:
                break
            self.on_message(msg)
        if not self.loop.is_running():
            return False
        if self.drain(ready):
            self.idle_ms = 0
        else:
            self.idle_ms += 20
            if self.idle_ms >= 1000 * self.args.timeout:
                print(f"receive.py: no cloud for {self.args.timeout} s "
                      f"({self.clouds} received)", file=sys.stderr)
                self.status = 1
                self.loop.quit()
                return False
        return self.loop.is_running()

    def run(self):
        if self.pipeline.set_state(Gst.State.PLAYING) == Gst.StateChangeReturn.FAILURE:
            print("receive.py: the pipeline does not start", file=sys.stderr)
            return 1
        GLib.timeout_add(20, self.tick)
        self.loop.run()
        self.pipeline.set_state(Gst.State.NULL)
        return self.status


def main():
    p = argparse.ArgumentParser(description="Receives a site's performer as numpy arrays.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--url", help="an RTSP stream, e.g. rtsp://127.0.0.1:8554/site (ti-serve)")
    src.add_argument("--port", type=int, help="RTP on this UDP port (a sending site)")
    link = p.add_mutually_exclusive_group()
    link.add_argument("--key-file", help="with --port: the site link's SRTP key file")
    link.add_argument("--insecure", action="store_true",
                      help="with --port: receive in the clear (the sender has TI_INSECURE=1)")
    p.add_argument("--frames", type=int, default=0, help="stop after N clouds (0: at the end)")
    p.add_argument("--timeout", type=float, default=10, help="give up after S s without a cloud")
    args = p.parse_args()
    if args.port is not None and not (args.key_file or args.insecure):
        p.error("--port needs --key-file FILE (SRTP, the default of a sending site) or --insecure")
    if args.url and (args.key_file or args.insecure):
        p.error("--key-file and --insecure go with --port")
    Gst.init(None)
    try:
        return Receiver(args).run()
    except GLib.Error as e:
        print(f"receive.py: {e.message}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
