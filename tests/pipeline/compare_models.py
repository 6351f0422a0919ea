#!/usr/bin/python3
"""Compares two cocarry-learner model folders (lift.json, carry.json, lower.json): the GMM parameters, stiffnesses,
start/target and duration, everything but the version stamp. Exit 0 when every number agrees within --rtol
(relative to the largest magnitude of that array; 0: bit for bit), 1 otherwise, printing the largest difference.
Usage: compare_models.py DIR_A DIR_B [--rtol R]"""
import json
import os
import sys

import numpy as np

a_dir, b_dir = sys.argv[1], sys.argv[2]
rtol = float(sys.argv[sys.argv.index("--rtol") + 1]) if "--rtol" in sys.argv else 0.0
ok = True
for stage in ("lift", "carry", "lower"):
    a = json.load(open(os.path.join(a_dir, stage + ".json")))
    b = json.load(open(os.path.join(b_dir, stage + ".json")))
    worst = (0.0, "")
    for key in sorted(set(a) | set(b)):
        if key == "version":
            continue
        if key not in a or key not in b:
            print("%s: %s only in one folder" % (stage, key))
            ok = False
            continue
        va, vb = a[key], b[key]
        if isinstance(va, (str, bool)) or va is None or (isinstance(va, list) and va and isinstance(va[0], str)):
            if va != vb:
                print("%s: %s differs: %r vs %r" % (stage, key, va, vb))
                ok = False
            continue
        xa, xb = np.asarray(va, dtype=float), np.asarray(vb, dtype=float)
        if xa.shape != xb.shape:
            print("%s: %s shape %s vs %s" % (stage, key, xa.shape, xb.shape))
            ok = False
            continue
        scale = max(float(np.max(np.abs(xa))) if xa.size else 0.0, 1e-300)
        rel = float(np.max(np.abs(xa - xb))) / scale if xa.size else 0.0
        if rel > worst[0]:
            worst = (rel, key)
        if rel > rtol:
            print("%s: %s differs by %.3g (relative), tolerance %.3g" % (stage, key, rel, rtol))
            ok = False
    print("%s: largest relative difference %.3g%s" % (stage, worst[0], " (" + worst[1] + ")" if worst[1] else ""))
sys.exit(0 if ok else 1)
