#!/usr/bin/python3
"""Checks the partner section of a cocarry-run --partner report (tools/plots/partner_report.py): every case of the
suite at every payload it names is there, the behaviour started (GROUND_TRUTH partner_behaviour), and each figure is
a finite number: detection latency (or 'not detected' when no event came), peak >= RMS horizontal force >= 0, drops
>= 0, peak speeds >= 0, the completion flag; the false alarms of the normal reproduction are counted. What the
numbers must be is the controller side's tests' business (issue 12, sections 3-4).
Usage: check_partner.py RUN_DIR SUITE"""
import json
import math
import os
import sys

import yaml

run, suite_path = sys.argv[1], sys.argv[2]
rep = json.load(open(os.path.join(run, "report.json")))
suite = yaml.safe_load(open(suite_path))
ok = True


def check(name, good):
    global ok
    print("  %s %s" % ("PASS" if good else "FAIL", name))
    ok = ok and bool(good)


def finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


part = rep.get("partner")
check("report.json has a partner section", isinstance(part, dict))
if not isinstance(part, dict):
    sys.exit(1)
cases = {(c["case"], c["payload_kg"]): c for c in part["cases"]}
for m in suite.get("payloads_kg", []):
    for sc in suite["cases"]:
        c = cases.get((sc["name"], float(m)))
        print("%s at %g kg:" % (sc["name"], m))
        check("listed", c is not None)
        if c is None:
            continue
        print("    " + json.dumps({k: v for k, v in c.items() if k not in ("behaviours", "events")}))
        check("no error (%s)" % c.get("error", ""), "error" not in c)
        if "error" in c:
            continue
        check("started at a finite plant time", finite(c["start_s"]) and c["end_s"] >= c["start_s"])
        if c["detected"]:
            check("detection latency finite and >= 0", finite(c["detection_latency_s"]) and c["detection_latency_s"] >= 0)
        else:
            check("not detected: no latency", c["detection_latency_s"] is None)
        check("peak >= RMS >= 0 horizontal force",
              finite(c["peak_horizontal_force_N"]) and c["peak_horizontal_force_N"] >= c["rms_horizontal_force_N"] >= 0)
        for k in ("drop_grasp_m", "drop_far_end_m", "peak_speed_grasp_m_s", "peak_speed_far_end_m_s"):
            check("%s finite and >= 0" % k, finite(c[k]) and c[k] >= 0)
        check("completion flag", isinstance(c["task_completed"], bool))
fa = part.get("false_alarms", [])
check("false alarms counted for the normal reproduction", bool(fa) and all(isinstance(x["count"], int) for x in fa))
md = open(os.path.join(run, "report.md")).read()
check("report.md has the Partner behaviours table", "## Partner behaviours" in md)
sys.exit(0 if ok else 1)
