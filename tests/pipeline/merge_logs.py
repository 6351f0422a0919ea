#!/usr/bin/python3
"""Writes one LCM log holding the events of several logs, in order, for a replay through LCM's file:// provider.
Keeps only the channels that match --channels (a regular expression, whole name); inside each input log the events
keep their time stamps' spacing; between two logs the time stamps jump by --gap-s (the file provider with speed=S
waits gap / S of wall time there: that silence is what ends a live demonstration in cocarry-learner --live).
Reads and writes the LCM log format (each event: sync word 0xEDA1DA01, event number int64, time stamp int64 [us],
channel length int32, data length int32, channel, data; big-endian), checking every sync word.
Usage: merge_logs.py OUT.lcmlog --gap-s G [--channels REGEX] LOG..."""
import argparse
import re
import struct
import sys

SYNC = 0xEDA1DA01
HEAD = struct.Struct(">IqqII")


def events(path):
    with open(path, "rb") as f:
        data = f.read()
    pos = 0
    while pos < len(data):
        if len(data) - pos < HEAD.size:
            raise ValueError("%s: truncated event header at byte %d" % (path, pos))
        sync, num, utime, clen, dlen = HEAD.unpack_from(data, pos)
        if sync != SYNC:
            raise ValueError("%s: bad sync word 0x%08x at byte %d" % (path, sync, pos))
        pos += HEAD.size
        if len(data) - pos < clen + dlen:
            raise ValueError("%s: truncated event %d at byte %d" % (path, num, pos))
        channel = data[pos:pos + clen].decode()
        payload = data[pos + clen:pos + clen + dlen]
        pos += clen + dlen
        yield utime, channel, payload


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("logs", nargs="+")
    ap.add_argument("--gap-s", type=float, required=True)
    ap.add_argument("--channels", default=".*")
    a = ap.parse_args()
    keep = re.compile(a.channels)
    n = 0
    t_out = 0  # time stamp of the last event written
    counts = {}
    with open(a.out, "wb") as out:
        for k, path in enumerate(a.logs):
            t_first = None
            offset = 0
            for utime, channel, payload in events(path):
                if not keep.fullmatch(channel):
                    continue
                if t_first is None:
                    t_first = utime
                    offset = (t_out + (int(a.gap_s * 1e6) if k > 0 else 0)) - utime
                t = utime + offset
                if t < t_out:  # a log's time stamps go back (should not): keep the output monotonic
                    t = t_out
                t_out = t
                ch = channel.encode()
                out.write(HEAD.pack(SYNC, n, t, len(ch), len(payload)))
                out.write(ch)
                out.write(payload)
                n += 1
                counts[channel] = counts.get(channel, 0) + 1
    print("merge_logs: %d events from %d logs -> %s (%s)" % (
        n, len(a.logs), a.out, ", ".join("%s %d" % kv for kv in sorted(counts.items()))))
    return 0 if n else 1


if __name__ == "__main__":
    sys.exit(main())
