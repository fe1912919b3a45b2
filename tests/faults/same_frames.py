#!/usr/bin/env python3
"""Frames received equal frames sent (docs/reliability.md, "Site link").

Reads two recordings of coded frames (gdppay streams of application/x-ti-skel, as
TI_RECORD writes them in pipelines/site-sender.sh and site-receiver.sh) and checks that every
frame the receiver has is byte for byte the sender's frame of the same frame number (config
frames aside: rtptiskelpay makes them from the key frames, and they are counted; so are frames
numbered after the sender's last recorded one, sent after its recording was cut short)
(docs/bitstream.md: a key or config frame's number at bytes 8-11, a delta frame's low 16 bits at
bytes 1-2, little-endian). Prints the counts; exits 1 on any frame that differs or is unknown.

Usage: same_frames.py SENT.gdp RECEIVED.gdp
"""
import struct
import sys

GDP_HEADER = 62


def frames(path):
    """The buffers of a GDP stream (caps and events skipped)."""
    data = open(path, "rb").read()
    at = 0
    while at + GDP_HEADER <= len(data):
        kind, length = struct.unpack_from(">HI", data, at + 4)
        body = data[at + GDP_HEADER:at + GDP_HEADER + length]
        at += GDP_HEADER + length
        if kind == 1:
            yield body


def number(frame):
    if frame[:4] == b"TISK":
        return frame[5], struct.unpack_from("<I", frame, 8)[0] & 0xFFFF
    return None, struct.unpack_from("<H", frame, 1)[0]


def main():
    sent_path, received_path = sys.argv[1:3]
    sent = {}
    for f in frames(sent_path):
        sent[number(f)] = f
    same = differ = unknown = configs = later = 0
    last = max((n for _, n in sent), default=-1)
    for f in frames(received_path):
        n = number(f)
        if n[0] == 2:
            configs += 1
        elif n not in sent and n[1] > last:
            later += 1  # sent after the sender's recording ended (it is stopped by a signal)
        elif n not in sent:
            unknown += 1
        elif sent[n] == f:
            same += 1
        else:
            differ += 1
    print(f"{len(sent)} frames sent; received: {same} equal to the sender's, {differ} different, "
          f"{unknown} never sent (and {configs} config frames, {later} after the recording's end)")
    return 0 if differ == 0 and unknown == 0 and same > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
