"""The reports' one CSV loader (cocarry-logger export files: a header, then numbers and true/false, or, in a few
files, strings such as an event's name). numpy's C parser (strtod, correctly rounded like float()) on the file's
bytes: the same values as a csv.reader + float() per field, ~10x faster on the 1 kHz exports; a file that is not a
full numeric table falls back to that reader."""
import csv
import os

import numpy as np


def _fast(path):
    """(header, 2-D array) for an all-numeric file, (header, None) otherwise; ([], None) for an empty file."""
    with open(path, "rb") as f:
        head = next(csv.reader([f.readline().decode()]), [])
        body = f.read()
    if not head or not body or body.isspace():
        return [], None
    if b'"' in body:
        return head, None
    if b"true" in body or b"false" in body:
        body = body.replace(b"true", b"1").replace(b"false", b"0")
    rows = body.count(b"\n") + (0 if body.endswith(b"\n") else 1)
    flat = np.fromstring(body.replace(b"\n", b","), sep=",")
    if flat.size != rows * len(head):
        return head, None
    return head, flat.reshape(rows, len(head))


def _rows(path):
    with open(path) as f:
        return list(csv.reader(f))


def load_numeric(path):
    """A numeric CSV as {column: float array}; {} for a missing or empty file."""
    if not os.path.exists(path):
        return {}
    head, data = _fast(path)
    if not head:
        return {}
    if data is None:
        conv = lambda x: 1.0 if x == "true" else 0.0 if x == "false" else float(x)
        data = np.array([[conv(x) for x in r] for r in _rows(path)[1:]])
    return {k: data[:, i] for i, k in enumerate(head)}


def load_raw(path):
    """A CSV as columns: numeric columns as float arrays, any other (e.g. an event name) as lists of strings."""
    if not os.path.exists(path):
        return {}
    head, data = _fast(path)
    if data is not None:
        return {k: data[:, i] for i, k in enumerate(head)}
    rows = _rows(path)
    if len(rows) < 2:
        return {}
    out = {}
    for i, k in enumerate(rows[0]):
        col = [r[i] if i < len(r) else "" for r in rows[1:]]
        try:
            out[k] = np.array([1.0 if x == "true" else 0.0 if x == "false" else float(x) for x in col])
        except ValueError:
            out[k] = col
    return out
