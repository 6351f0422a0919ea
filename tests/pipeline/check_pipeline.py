#!/usr/bin/python3
"""Checks a reduced cocarry-run (tests/pipeline/scenario_short.yaml): every stage ran, the reproduction reached its
targets (lift within 1 cm, carry x and y each within 5 cm, the force MAE of lifting and lowering and the carry's
velocity MAE within the paper's worst cases, 8.35 % and 12.1 %: read from the report's figures and compared here, and
every target the report itself lists must be met), and the learned demonstrator force has the right sign and magnitude
(the robot side's share of the weight, m g (1 - user share) = m g / 2, as the stable support force, within 30 %:
the demonstrator's lead and the observer's lag make it differ, the sign and order of magnitude must not).
With --csv (the run was made with cocarry-run --csv): every table the run exported as .npy has its CSV beside it, with
the .npy's column names as its header and the same values, bit for bit (the .npy is what the reports read).
Usage: check_pipeline.py RUN_DIR [--csv]"""
import glob
import json
import math
import os
import sys

run = sys.argv[1]
with_csv = "--csv" in sys.argv[2:]
rep = json.load(open(os.path.join(run, "report.json")))
FORCE_PCT, VEL_PCT = 8.35, 12.1  # the paper's worst cases (Xing et al. 2020, Sec. IV-C), as tools/plots/report.py
ok = bool(rep["payloads"])
if not ok:
    print("FAIL: the report lists no payload")
nan = float("nan")
for p in rep["payloads"]:
    m = p["payload_kg"]
    support = p.get("support_force_N", float("nan"))
    expect = 0.5 * m * 9.81
    checks = {
        "all stages reached": p["stages_reached"] == ["carry", "lift", "lower"],
        "no safe stop": not p["safe_stop"],
        "lift within 1 cm": p["targets"]["lift_within_1cm"],
        # The targets: x and y each within 5 cm of the scenario's carry displacement.
        "carry x within 5 cm": p["targets"]["x_within_5cm"],
        "carry y within 5 cm": p["targets"]["y_within_5cm"],
        "support force up, within 30 %% of m g / 2 = %.2f N" % expect: support > 0 and abs(support - expect) <= 0.3 * expect,
        "demonstrations lifted within 1 cm": abs(p["demo_lift_height_m"] - p["target_lift_m"]) <= 0.01,
        # The MAE figures themselves (a missing figure is a failure: NaN compares false).
        "lift force MAE <= %.2f %%" % FORCE_PCT: p.get("lift_force_mae_pct", nan) <= FORCE_PCT,
        "lower force MAE <= %.2f %%" % FORCE_PCT: p.get("lower_force_mae_pct", nan) <= FORCE_PCT,
        "carry velocity MAE <= %.1f %%" % VEL_PCT: p.get("vel_mae_pct", nan) <= VEL_PCT,
    }
    # Every target the report computes (whatever it adds later) must be met, and it must list the MAE targets.
    for name in ("force_mae_le_8.35pct", "vel_mae_le_12.1pct"):
        checks["report lists target %s" % name] = name in p["targets"]
    for name, met in sorted(p["targets"].items()):
        checks["report: target %s met" % name] = bool(met)
    print("%g kg: lift %.1f cm, dx %.3f m, dy %.3f m, support force %.2f N, force MAE lift %.1f %%, velocity MAE %.1f %%" % (
        m, 100 * p.get("lift_height_m", nan), p.get("dx_m", nan), p.get("dy_m", nan), support,
        p.get("lift_force_mae_pct", nan), p.get("vel_mae_pct", nan)))
    print("    force MAE lower %.1f %%" % p.get("lower_force_mae_pct", nan))
    for name, good in checks.items():
        print("  %s %s" % ("PASS" if good else "FAIL", name))
        ok = ok and good
if with_csv:
    import numpy as np
    tables = sorted(glob.glob(os.path.join(run, "csv", "*", "*.npy")))
    good = bool(tables)
    for npy in tables:
        data = np.load(npy)
        names = list(data.dtype.names or [])
        path = npy[:-4] + ".csv"
        if not os.path.exists(path):
            print("  FAIL %s has no CSV beside it" % npy)
            good = False
            continue
        with open(path) as f:
            head = f.readline().strip().split(",")
            body = f.read().replace("true", "1").replace("false", "0")
        text = np.array([[float(x) for x in line.split(",")] for line in body.splitlines()]).reshape(-1, len(head))
        same = head == names and text.shape == (len(data), len(names)) and np.array_equal(
            text.view(np.uint64), data.view(np.float64).reshape(len(data), -1).view(np.uint64))
        if not same:
            print("  FAIL %s: the CSV and the .npy differ (columns %d / %d, rows %d / %d)" % (
                path, len(head), len(names), len(text), len(data)))
        good = good and same
    print("  %s --csv: %d tables as .npy, each with its CSV, the same names and values" % ("PASS" if good else "FAIL", len(tables)))
    ok = ok and good
if not rep.get("all_targets_met", False):
    print("  FAIL the report says a target was missed (all_targets_met false)")
    ok = False
sys.exit(0 if ok else 1)
