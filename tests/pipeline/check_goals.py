#!/usr/bin/python3
"""Checks the report's goals section (pipeline.goals_*): every test goal of the run is reported, was reached (the
task completed, no safe stop), was not refused, and was placed within 5 cm horizontally (issue 13's target; for a
marker that jumps during the carry: the marker moved, and the placing is against the new goal; its velocity steps
are the fault probe's, goals.sh). The 5 cm are the issue's: the perception noise (1 cm per axis, low-passed by
the goal filter) and the reproduction's placing error (~1-2 cm on synthetic demonstrations, learning/test_tpgmm.cpp)
leave that margin. Usage: check_goals.py RUN_DIR"""
import json
import os
import sys

PLACE_TOL_M = 0.05


def main():
    run = sys.argv[1]
    report = json.load(open(os.path.join(run, "report.json")))
    status = json.load(open(os.path.join(run, "run_status.json")))
    expected = sum(len(p.get("goals", [])) for p in status)
    goals = report.get("goals", [])
    bad = []
    if expected == 0 or len(goals) != expected:
        bad.append("the report lists %d test goals, run_status.json %d" % (len(goals), expected))
    for g in goals:
        name = "test goal %d%s" % (g["index"], " (jump)" if g.get("jump") else "")
        err = g.get("placing_error_m")
        print("%s: placing error %s m, height error %s m, velocity MAE %s %%, refused %s, completed %s" % (
            name, err, g.get("placing_height_error_m"), g.get("vel_mae_pct"), g.get("refused"), g.get("completed")))
        if g.get("refused"):
            bad.append("%s refused (%s)" % (name, g.get("refusal_reason")))
        if not g.get("completed") or g.get("safe_stop"):
            bad.append("%s: the task did not complete (completed %s, safe stop %s)" % (name, g.get("completed"), g.get("safe_stop")))
        if err is None or not err <= PLACE_TOL_M:
            bad.append("%s: placed %s m from the goal (> %.2f m)" % (name, err, PLACE_TOL_M))
        if g.get("jump") and not g["jump"].get("done", True):
            bad.append("%s: the marker never moved" % name)
    for b in bad:
        print("FAIL: " + b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
