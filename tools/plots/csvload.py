"""The reports' one table loader. A table is named by its CSV path (<stem>.csv, a cocarry-logger export: a header,
then numbers and true/false, or, in a few files, strings such as an event's name). cocarry-run writes each table as
NumPy's .npy (<stem>.npy: a structured array, one float64 field per CSV column under its name;
logger::ExportOptions::npy_path), and the CSV beside it only with --csv. The .npy is loaded where it exists and is
not older than a CSV beside it: the exact values of the CSV's fields, several times faster. Otherwise the CSV with
numpy's C parser (strtod, correctly rounded like float()) on the file's bytes: the same values as a csv.reader +
float() per field; a file that is not a full numeric table falls back to that reader. Runs of before session 12
have a plain float64 (rows, columns) .npy beside every CSV: that is taken with the CSV's header."""
import csv
import os

import numpy as np


def _npy_path(path):
    return os.path.splitext(path)[0] + ".npy"


def exists(path):
    """Whether the table named by this CSV path was written (as CSV or as .npy)."""
    return os.path.exists(path) or os.path.exists(_npy_path(path))


def _structured(data):
    """(names, 2-D float array) of an export's structured .npy; None for another layout."""
    names = data.dtype.names
    if not names or data.ndim != 1 or any(data.dtype[n] != np.float64 for n in names):
        return None
    return list(names), data.view(np.float64).reshape(len(data), len(names))


def _npy(path, head):
    """The .npy beside the CSV if it is at least as new and has the CSV's columns, else None."""
    npy = _npy_path(path)
    try:
        if os.path.getmtime(npy) < os.path.getmtime(path):
            return None
        data = np.load(npy)
    except (OSError, ValueError):
        return None
    named = _structured(data)
    if named is not None:
        return named[1] if named[0] == head else None
    if data.ndim != 2 or data.shape[1] != len(head):
        return None
    return data


def _fast(path):
    """(header, 2-D array) for an all-numeric file, (header, None) otherwise; ([], None) for an empty file."""
    if not os.path.exists(path):
        # The .npy alone (cocarry-run without --csv): it names its columns.
        named = _structured(np.load(_npy_path(path)))
        if named is None:
            raise ValueError("%s: not a table of named float64 columns (and no CSV beside it)" % _npy_path(path))
        return (named[0], named[1]) if len(named[1]) else ([], None)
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
    """A numeric table as {column: float array}; {} for a missing or empty file."""
    if not exists(path):
        return {}
    head, data = _fast(path)
    if not head:
        return {}
    if data is None:
        conv = lambda x: 1.0 if x == "true" else 0.0 if x == "false" else float(x)
        data = np.array([[conv(x) for x in r] for r in _rows(path)[1:]])
    return {k: data[:, i] for i, k in enumerate(head)}


def load_raw(path):
    """A table as columns: numeric columns as float arrays, any other (e.g. an event name) as lists of strings."""
    if not exists(path):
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
