#!/usr/bin/env python3
"""Reads application/x-ti-cloud buffers without GStreamer or the project's code.

An example for appsink users in other languages: everything it needs is in
docs/media-types.md. Give it files that each hold one buffer, for example from
    gst-launch-1.0 ... ! tiplydec ! multifilesink location=cloud%05d.bin
It prints one summary line per file and exits 1 on a malformed buffer.
"""
import struct
import sys
from array import array

HEADER = struct.Struct("<4sHHII16x")  # magic, version, header size, flags, point count
FLAG_CLUSTER = 1


def parse_cloud(data: bytes):
    """Returns (xyz, rgb, cluster): flat arrays of 3N floats, 3N bytes, N bytes or None."""
    if len(data) < HEADER.size:
        raise ValueError(f"{len(data)} bytes is shorter than the {HEADER.size}-byte header")
    magic, version, header_size, flags, n = HEADER.unpack_from(data)
    if magic != b"TICL":
        raise ValueError("bad magic")
    if version != 1:
        raise ValueError(f"unsupported version {version}")
    if header_size < HEADER.size or flags & ~FLAG_CLUSTER:
        raise ValueError("bad header size or unknown flags")
    has_cluster = bool(flags & FLAG_CLUSTER)
    expected = header_size + n * (16 if has_cluster else 15)
    if len(data) != expected:
        raise ValueError(f"{len(data)} bytes disagree with the header ({n} points need {expected})")
    xyz = array("f")
    xyz.frombytes(data[header_size:header_size + 12 * n])  # little-endian float32 x, y, z
    if sys.byteorder != "little":
        xyz.byteswap()
    rgb = data[header_size + 12 * n:header_size + 15 * n]
    cluster = data[header_size + 15 * n:] if has_cluster else None
    return xyz, rgb, cluster


def main(paths):
    status = 0
    for path in paths:
        with open(path, "rb") as f:
            data = f.read()
        try:
            xyz, rgb, cluster = parse_cloud(data)
        except ValueError as e:
            print(f"{path}: error: {e}")
            status = 1
            continue
        n = len(rgb) // 3
        if n == 0:
            print(f"{path}: 0 points")
            continue
        lo = [min(xyz[k::3]) for k in range(3)]
        hi = [max(xyz[k::3]) for k in range(3)]
        mean_rgb = [sum(rgb[k::3]) / n for k in range(3)]
        clusters = "none" if cluster is None else str(len(set(cluster)))
        print(f"{path}: {n} points, first ({xyz[0]:.6g}, {xyz[1]:.6g}, {xyz[2]:.6g}) "
              f"rgb ({rgb[0]}, {rgb[1]}, {rgb[2]}), "
              f"x [{lo[0]:.3f}, {hi[0]:.3f}] y [{lo[1]:.3f}, {hi[1]:.3f}] z [{lo[2]:.3f}, {hi[2]:.3f}], "
              f"mean rgb ({mean_rgb[0]:.1f}, {mean_rgb[1]:.1f}, {mean_rgb[2]:.1f}), clusters {clusters}")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
