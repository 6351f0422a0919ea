"""The reports' one CSV loader (cocarry-logger export files: a header, then numbers and true/false, or, in a few
files, strings such as an event's name). Where cocarry-run's export wrote the same table as NumPy's .npy beside the
CSV (<stem>.npy, float64, the CSV's columns; logger::ExportOptions::npy_path), that is loaded: the exact values of
the CSV's fields (printed with %.17g, read back exactly), several times faster. Otherwise numpy's C parser (strtod,
correctly rounded like float()) on the file's bytes: the same values as a csv.reader + float() per field; a file
that is not a full numeric table falls back to that reader."""
import csv
import os

import numpy as np


def _npy(path, head):
    """The .npy beside the CSV if it is at least as new and has the CSV's columns, else None."""
    npy = os.path.splitext(path)[0] + ".npy"
    try:
        if os.path.getmtime(npy) < os.path.getmtime(path):
            return None
        data = np.load(npy)
    except (OSError, ValueError):
        return None
    if data.ndim != 2 or data.shape[1] != len(head):
        return None
    return data


def _fast(path):
    """(header, 2-D array) for an all-numeric file, (header, None) otherwise; ([], None) for an empty file."""
    with open(path, "rb") as f:
        head = next(csv.reader([f.readline().decode()]), [])
        data = _npy(path, head) if head else None
        if data is not None:
            return (head, data) if len(data) else ([], None)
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
