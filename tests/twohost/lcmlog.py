#!/usr/bin/python3
"""Reads LCM log files (the format lcm-logger writes) for the two-host tests: channels and counts, STATE's sequence
numbers, TASK_STATUS's faulted flag and model versions, all by their fixed wire offsets (big-endian, after the
8-byte type hash; lcmtypes/robot_state_t.lcm, task_status_t.lcm).

  lcmlog.py FILE...        prints each file's channels with their counts
"""
import struct
import sys

SYNC = 0xEDA1DA01


def events(path):
    """(receive time [us], channel, payload) of every event."""
    with open(path, "rb") as f:
        data = f.read()
    i, n = 0, len(data)
    while i + 28 <= n:
        sync, _num, ts, clen, dlen = struct.unpack_from(">IqqII", data, i)
        if sync != SYNC:
            raise ValueError(f"{path}: bad sync word at byte {i}")
        i += 28
        if i + clen + dlen > n:
            break  # a last event cut short (the writer was stopped): not counted
        ch = data[i:i + clen].decode()
        yield ts, ch, data[i + clen:i + clen + dlen]
        i += clen + dlen


def channel_counts(path):
    c = {}
    for _, ch, _ in events(path):
        c[ch] = c.get(ch, 0) + 1
    return c


def states(path):
    """[(receive time [us], seq)] of STATE, in log order."""
    return [(ts, struct.unpack_from(">q", d, 16)[0]) for ts, ch, d in events(path) if ch == "STATE"]


def task_status(path):
    """[(receive time [us], stage, model_versions (3), faulted)] of TASK_STATUS."""
    out = []
    for ts, ch, d in events(path):
        if ch == "TASK_STATUS":
            stage = struct.unpack_from(">b", d, 17)[0]
            versions = struct.unpack_from(">qqq", d, 138)
            faulted = struct.unpack_from(">b", d, 162)[0] != 0
            out.append((ts, stage, versions, faulted))
    return out


def health(path):
    """[(receive time [us], process, publication time [us])] of HEALTH (health_t: utime, then the process name)."""
    out = []
    for ts, ch, d in events(path):
        if ch == "HEALTH":
            utime = struct.unpack_from(">q", d, 8)[0]
            n = struct.unpack_from(">i", d, 16)[0]
            out.append((ts, d[20:20 + n - 1].decode(errors="replace"), utime))
    return out


def _string(d, i):
    n = struct.unpack_from(">i", d, i)[0]
    return d[i + 4:i + 4 + n - 1].decode(errors="replace"), i + 4 + n


def faults(path):
    """[(receive time [us], source, reason, detail, active)] of FAULT (fault_t)."""
    out = []
    for ts, ch, d in events(path):
        if ch == "FAULT":
            src, i = _string(d, 16)
            i += 4  # code
            reason, i = _string(d, i)
            detail, i = _string(d, i)
            out.append((ts, src, reason, detail, d[i] != 0))
    return out


def seq_stats(st):
    """Loss and gaps of a STATE sequence: (span, received, missing, largest gap [seqs], gap list [(after seq, n)])."""
    seqs = sorted(set(s for _, s in st))
    if not seqs:
        return 0, 0, 0, 0, []
    gaps = [(a, b - a - 1) for a, b in zip(seqs, seqs[1:]) if b - a > 1]
    span = seqs[-1] - seqs[0] + 1
    return span, len(seqs), span - len(seqs), max((g for _, g in gaps), default=0), gaps


if __name__ == "__main__":
    for p in sys.argv[1:]:
        print(p)
        for ch, k in sorted(channel_counts(p).items()):
            print(f"  {ch:20s} {k}")
