#!/usr/bin/python3
"""Checks the report's goals section (pipeline.goals_*). Every test goal of the run is reported.
- A goal the controller's limits refuse (cocarry-run's expected_refusal: beyond the base's travel, a placing height
  beyond +-10 cm): refused on TASK_STATUS with that reason, before the task began, and nothing moved in the
  observed time after the refusal (flange and base within MOVE_TOL_M, base yaw within TURN_TOL_RAD).
- A goal whose marker is out of the camera's view from where the robot waits (cocarry-run's expected_not_seen:
  beyond the camera's range): never seen, the task never began, nothing moved while the robot waited (same
  tolerances). A goal seen when it should not be, or not seen when it should, fails.
- Any other goal: the task completed (no safe stop), not refused, placed within 5 cm in 3-D (issue 13's target,
  horizontal and the placing surface's height; for a marker that jumps during the carry: of its new goal, and the
  marker moved; its velocity steps are the fault probe's, goals.sh) and, where a reference demonstration to the goal
  was recorded, its velocity MAE against it within the paper's 12.1 %; unless listed with --measured-only (a goal
  beyond the demonstrated region: measured and printed, the task must only complete).
- A goal whose marker is hidden during the carry: STALE about 1 s and LOST about 5 s after the first hidden frame
  (the controller's --goal-stale-s / --goal-lost-s; window below), the carry at rest while lost (after the 0.5 s
  hold ramp) with its stage clock standing still, the goal in use kept while silent, FRESH again when the marker
  shows, then placed within 5 cm.
The 5 cm are the issue's: the perception noise (1 cm per axis, low-passed by the goal filter) and the reproduction's
placing error (~1-2 cm on synthetic demonstrations, learning/test_tpgmm.cpp) leave that margin.
Usage: check_goals.py RUN_DIR [--measured-only INDEX ...]"""
import json
import os
import sys

PLACE_TOL_M = 0.05
VEL_MAE_PCT = 12.1  # issue 13: a goal inside the region within the paper's worst velocity MAE of its reference
# Nothing moves after a refusal: the task never began, the controller commands zero task velocity and holds the
# flange's reference (k_x on x_ref - x). What remains is the hold's tracking of the object's and the following
# user's forces at a stiff velocity loop: sub-millimetre. 5 mm is the smallest displacement that would be seen as a
# motion next to a person (and 10x the tracking error seen at rest); 0.01 rad of base yaw is 5 mm at the 0.5 m
# platform radius.
MOVE_TOL_M = 0.005
TURN_TOL_RAD = 0.01
# The silence rules, timed from the first hidden frame: the last valid GOAL was observed up to one frame (1/15 s,
# or two with a 5 % dropout) before it and is received 50-100 ms after its frame; TASK_STATUS comes every 10 ms.
# So STALE at 1 s + [-0.14, +0.11] s and LOST at 5 s + the same.
STALE_S, LOST_S, SILENCE_WIN = (1.0, 5.0, (-0.15, 0.12))
# At rest while lost: the hold ramps the feed-forward to zero in 0.5 s (excluded); what remains is the compliant
# axes' response to the partner's force (admittance) - 1 cm/s is 3 % of the carry's peak speed (~0.05 m/s).
HELD_SPEED_MPS = 0.01
HELD_CLOCK_S = 0.02       # the stage clock advances at the hold factor: 0 while held (0.02 s: TASK_STATUS rounding)
GOAL_DRIFT_M = 0.01       # the goal in use while silent: the filter settles on the last observation (tau 0.4 s)


def still(g, name, key, when):
    """Nothing moved over the observed span (goals_report.py's moved_since fields <what>_<key>), observed >= 2 s."""
    bad = []
    if not g.get("observed_%s_s" % key, 0) >= 2.0:
        bad.append("%s: observed only %s s %s" % (name, g.get("observed_%s_s" % key), when))
    for k, tol in (("moved_%s_m" % key, MOVE_TOL_M), ("base_moved_%s_m" % key, MOVE_TOL_M),
                   ("base_turned_%s_rad" % key, TURN_TOL_RAD)):
        if g.get(k) is None or not g[k] <= tol:
            bad.append("%s: %s = %s %s (> %g)" % (name, k, g.get(k), when, tol))
    return bad


def main():
    run = sys.argv[1]
    measured_only = set()
    args = sys.argv[2:]
    while args:
        a = args.pop(0)
        if a == "--measured-only" and args:
            measured_only.add(int(args.pop(0)))
        else:
            print("usage: check_goals.py RUN_DIR [--measured-only INDEX ...]")
            return 2
    report = json.load(open(os.path.join(run, "report.json")))
    status = json.load(open(os.path.join(run, "run_status.json")))
    expected = sum(len(p.get("goals", [])) for p in status)
    goals = report.get("goals", [])
    bad = []
    if expected == 0 or len(goals) != expected:
        bad.append("the report lists %d test goals, run_status.json %d" % (len(goals), expected))
    for g in goals:
        name = "test goal %d%s" % (g["index"], " (jump)" if g.get("jump") else " (hidden)" if g.get("hide") else "")
        err, err3 = g.get("placing_error_m"), g.get("placing_error_3d_m")
        print("%s %s: placing error %s m (3-D %s m), height error %s m, velocity MAE %s %%, refused %s (%s), "
              "completed %s" % (name, g.get("goal_offset"), err, err3, g.get("placing_height_error_m"),
                                g.get("vel_mae_pct"), g.get("refused"), g.get("refusal_reason"), g.get("completed")))
        unseen = g.get("expected_not_seen")
        if unseen:
            print("  expected not seen: %s; seen %s; while waiting (%s s): flange %s m, base %s m, %s rad, furthest "
                  "stage %s" % (unseen["reason"], g.get("goal_seen"), g.get("observed_while_unseen_s"),
                                g.get("moved_while_unseen_m"), g.get("base_moved_while_unseen_m"),
                                g.get("base_turned_while_unseen_rad"), g.get("stage_while_unseen")))
            if g.get("goal_seen", True):
                bad.append("%s: seen (expected not: %s)" % (name, unseen["reason"]))
                continue
            if g.get("stage_while_unseen", 1) != 0:
                bad.append("%s: the task began without a goal (stage %s)" % (name, g.get("stage_while_unseen")))
            bad += still(g, name, "while_unseen", "while waiting for the goal")
            continue
        if not g.get("goal_seen", True):
            bad.append("%s: the goal was never seen (not expected: the marker was in the camera's view)" % name)
            continue
        exp = g.get("expected_refusal")
        if exp:
            print("  expected refusal: %s; refused at %s s, before the task began %s; after it (%s s): flange %s m, "
                  "base %s m, %s rad, furthest stage %s" % (
                      exp["reason"], g.get("refused_at_s"), g.get("refused_before_start"),
                      g.get("observed_after_refusal_s"), g.get("moved_after_refusal_m"),
                      g.get("base_moved_after_refusal_m"), g.get("base_turned_after_refusal_rad"),
                      g.get("stage_after_refusal")))
            from_status = {2: "beyond the base's travel", 3: "placing height beyond the arm's range",
                           4: "payload beyond the arm's capability", 5: "behind an obstacle"}.get(exp["code"])
            if not g.get("refused"):
                bad.append("%s: not refused (expected: %s)" % (name, exp["reason"]))
                continue
            if g.get("refusal_reason") != from_status:
                bad.append("%s: refused for '%s', expected '%s'" % (name, g.get("refusal_reason"), from_status))
            if not g.get("refused_before_start") or g.get("stage_after_refusal", 1) != 0:
                bad.append("%s: the task began (stage %s)" % (name, g.get("stage_after_refusal")))
            bad += still(g, name, "after_refusal", "after the refusal")
            continue
        if g.get("refused"):
            bad.append("%s refused (%s)" % (name, g.get("refusal_reason")))
        if not g.get("completed") or g.get("safe_stop"):
            bad.append("%s: the task did not complete (completed %s, safe stop %s)" % (name, g.get("completed"), g.get("safe_stop")))
        if g["index"] in measured_only:
            print("  measured only (beyond the demonstrated region)")
        else:
            if err3 is None or not err3 <= PLACE_TOL_M:
                bad.append("%s: placed %s m (3-D) from the goal (> %.2f m)" % (name, err3, PLACE_TOL_M))
            mae = g.get("vel_mae_pct")
            if mae is not None and not mae <= VEL_MAE_PCT:
                bad.append("%s: velocity MAE %.1f %% against the reference demonstration (> %.1f %%)" % (name, mae, VEL_MAE_PCT))
        if g.get("jump") and not g["jump"].get("done", True):
            bad.append("%s: the marker never moved" % name)
        h = g.get("hide")
        if h:
            print("  hidden: %s" % json.dumps(h))
            if not h.get("done"):
                bad.append("%s: the marker was never hidden" % name)
            for k, want in (("stale_after_s", STALE_S), ("lost_after_s", LOST_S)):
                v = h.get(k)
                if v is None or not want + SILENCE_WIN[0] <= v <= want + SILENCE_WIN[1]:
                    bad.append("%s: %s = %s, expected %g s %+g/%+g" % (name, k, v, want, *SILENCE_WIN))
            if h.get("fresh_again_after_s") is None:
                bad.append("%s: the goal was never fresh again" % name)
            for k, tol in (("max_speed_held_mps", HELD_SPEED_MPS), ("stage_clock_ran_held_s", HELD_CLOCK_S),
                           ("goal_drift_silent_m", GOAL_DRIFT_M)):
                if h.get(k) is None or not h[k] <= tol:
                    bad.append("%s: %s = %s (> %g)" % (name, k, h.get(k), tol))
    for b in bad:
        print("FAIL: " + b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
