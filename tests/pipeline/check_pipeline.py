#!/usr/bin/python3
"""Checks a reduced cocarry-run (tests/pipeline/scenario_short.yaml): every stage ran, the reproduction reached its
targets (lift within 1 cm, carry x and y each within 5 cm), and the learned demonstrator force has the right sign and magnitude
(the robot side's share of the weight, m g (1 - user share) = m g / 2, as the stable support force, within 30 %:
the demonstrator's lead and the observer's lag make it differ, the sign and order of magnitude must not).
Usage: check_pipeline.py RUN_DIR"""
import json
import math
import os
import sys

run = sys.argv[1]
rep = json.load(open(os.path.join(run, "report.json")))
ok = True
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
    }
    print("%g kg: lift %.1f cm, dx %.3f m, dy %.3f m, support force %.2f N, force MAE lift %.1f %%, velocity MAE %.1f %%" % (
        m, 100 * p.get("lift_height_m", float("nan")), p.get("dx_m", float("nan")), p.get("dy_m", float("nan")), support,
        p.get("lift_force_mae_pct", float("nan")), p.get("vel_mae_pct", float("nan"))))
    for name, good in checks.items():
        print("  %s %s" % ("PASS" if good else "FAIL", name))
        ok = ok and good
sys.exit(0 if ok else 1)
