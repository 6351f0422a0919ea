#!/usr/bin/python3
"""Checks one reproduction against a partner behaviour (tests/partner/behaviour.sh) and prints its figures as JSON.

Figures (issue 12, docs/partner.md): detection latency of the expected event after the behaviour's start (GROUND_TRUTH
partner_behaviour_start_utime), false alarms (an event before the behaviour, or any event in a normal run), peak and
RMS horizontal force of the partner's hand, robot stop time, grasp-point drop and peak speed, far-end peak speed,
object attached throughout, the carry's end error (change of the flange -> far end offset over the run).
Bounds asserted (each from the issue), for every behaviour: no event before the behaviour began (none of any kind in a
normal run), the object attached throughout. Per behaviour:
- release: partner_released detected within 0.3 s; the grasp held (drop <= 3 cm) or lowered under control
  (capacity_exceeded raised and the grasp speed <= 0.1 m/s); no safe stop (a momentary torque saturation in the swing
  is ridden out); the task completed after the partner's re-grasp. The grasp's peak speed while held is printed
  (NOT MET above 0.1 m/s: the 3 kg box's swing bounces the grasp, RELIABILITY.md);
- impulse: partner_impulse detected within 0.3 s;
- stop: partner_stopped detected within 0.3 s, the robot's flange under 0.01 m/s within 0.5 s, horizontal partner
  force < 20 N during the stop; the task completed;
- push: partner_pushing detected within 0.3 s;
- impulse, push: horizontal force at the robot's flange (WRENCH_ESTIMATE) <= 30 N; the task completed;
- lead: no event during the lead either, the task completed.
Stop and push are detected from the pivot encoder (the far end's motion, docs/partner.md "Pivot encoder"): with the
pivot grasp the box turns about the robot's grasp and the force hardly changes. TASK_STATUS comes at 50 Hz:
latencies are measured to 20 ms (the 0.02 s added to the 0.3 s bound below).
"""
import csv
import json
import math
import sys

work, beh, clock = sys.argv[1], sys.argv[2], sys.argv[3]


def rows(name):
    with open(f"{work}/{name}.csv") as f:
        return [{k: float(v) if v not in ("", None) else 0.0 for k, v in r.items()} for r in csv.DictReader(f)]


ts = rows("TASK_STATUS")
gt = rows("GROUND_TRUTH")
fails = []
EXPECT = {"stop": 1, "release": 2, "impulse": 3, "push": 4}
NAMES = {0: "none", 1: "partner_stopped", 2: "partner_released", 3: "partner_impulse", 4: "partner_pushing",
         5: "capacity_exceeded"}
t0 = None
for g in gt:
    if g.get("partner_behaviour", 0) > 0 and g.get("partner_behaviour_start_utime", 0) > 0:
        t0 = g["partner_behaviour_start_utime"] * 1e-6
        break
out = {"behaviour": beh, "clock": clock, "behaviour_start_s": t0}
repro = [r for r in ts if r["mode"] == 4]  # MODE_REPRODUCE
events = [(r["utime"] * 1e-6, int(r["event"])) for r in repro if int(r["event"]) != 0]
out["events"] = sorted({NAMES.get(e, str(e)) for _, e in events})
out["max_score_ratio_before"] = max(
    (r["anomaly_score"] / r["anomaly_threshold"] for r in repro
     if r["anomaly_threshold"] > 0 and (t0 is None or r["utime"] * 1e-6 < t0)), default=0.0)
before = [(t, e) for t, e in events if t0 is None or t < t0]
out["false_alarms"] = len({(round(t, 1), e) for t, e in before})
ASSERT_DETECTION = {"release", "impulse", "stop", "push"}
if beh == "none":
    if before:
        fails.append(f"events raised in a normal run: {sorted({NAMES[e] for _, e in before})}")
elif beh.startswith("lead"):
    if before:
        fails.append(f"events raised before the lead began: {sorted({NAMES[e] for _, e in before})}")
    out["events_during_lead"] = sorted({NAMES.get(e, str(e)) for t, e in events if t0 is not None and t >= t0})
    if out["events_during_lead"]:  # a partner who leads is followed, not flagged
        fails.append(f"events raised during the lead: {out['events_during_lead']}")
else:
    if before:
        fails.append(f"false alarm before the behaviour: {sorted({NAMES[e] for _, e in before})}")
    want = EXPECT[beh]
    hit = [t for t, e in events if e == want and t >= t0]
    if not hit:
        out["detection_latency_s"] = None
    else:
        out["detection_latency_s"] = round(hit[0] - t0, 3)
    det = out["detection_latency_s"]
    if det is None or det > 0.3 + 0.02:
        msg = f"{NAMES[want]} " + ("never raised" if det is None else f"raised {det:.3f} s after the behaviour began") + " (bound 0.3 s)"
        if beh in ASSERT_DETECTION:
            fails.append(msg)
        else:
            print("NOT MET (reported only): " + msg)
    first = [(t, e) for t, e in events if t >= t0]
    out["first_event"] = NAMES.get(first[0][1], "?") if first else None
    out["first_event_latency_s"] = round(first[0][0] - t0, 3) if first else None  # whatever its name
attached = all(g["object_attached"] > 0.5 for g in gt)
out["object_attached"] = attached
if not attached:
    fails.append("GROUND_TRUTH.object_attached went false")


def hforce(g):
    return math.hypot(g["partner_force_0"], g["partner_force_1"])


carry = [g for g in gt if g["script_stage"] == 2]
if carry:
    f = [hforce(g) for g in carry]
    out["partner_hforce_peak_n"] = round(max(f), 2)
    out["partner_hforce_rms_n"] = round(math.sqrt(sum(x * x for x in f) / len(f)), 2)


def offset(r):
    # Flange (TASK_STATUS) -> far end (GROUND_TRUTH at the nearest time), horizontal.
    g = min(gt, key=lambda x: abs(x["utime"] - r["utime"]))
    return (g["far_end_position_0"] - r["ee_position_0"], g["far_end_position_1"] - r["ee_position_1"])


if repro and gt and "far_end_position_0" in gt[0]:
    a, b = offset(repro[0]), offset(repro[-1])
    out["end_offset_change_m"] = round(math.hypot(b[0] - a[0], b[1] - a[1]), 4)
if t0 is not None and beh in ("stop", "release", "impulse", "push"):
    after = [r for r in repro if r["utime"] * 1e-6 >= t0]
    z0 = after[0]["ee_position_2"] if after else 0
    window = [r for r in after if r["utime"] * 1e-6 <= t0 + 4.0]
    sp = [math.sqrt(r["ee_velocity_0"] ** 2 + r["ee_velocity_1"] ** 2 + r["ee_velocity_2"] ** 2) for r in window]
    out["grasp_peak_speed_mps"] = round(max(sp), 4) if sp else None
    out["grasp_drop_m"] = round(z0 - min(r["ee_position_2"] for r in window), 4) if window else None
    gw = [g for g in gt if t0 <= g["utime"] * 1e-6 <= t0 + 4.0]
    if gw and "far_end_velocity_0" in gw[0]:
        out["far_end_peak_speed_mps"] = round(max(
            math.sqrt(g["far_end_velocity_0"] ** 2 + g["far_end_velocity_1"] ** 2 + g["far_end_velocity_2"] ** 2)
            for g in gw), 4)
    if gw:
        out["partner_hforce_peak_after_n"] = round(max(hforce(g) for g in gw), 2)
    we = [w for w in rows("WRENCH_ESTIMATE") if t0 <= w["utime"] * 1e-6 <= t0 + 4.0 and w.get("valid", 1) > 0.5]
    if we:
        out["robot_hforce_peak_after_n"] = round(max(math.hypot(w["force_0"], w["force_1"]) for w in we), 2)
    if beh in ("impulse", "push") and out.get("robot_hforce_peak_after_n", 0) > 30:
        fails.append(f"horizontal force at the flange {out['robot_hforce_peak_after_n']} N (bound 30)")
    if beh == "stop":
        stopped = [r["utime"] * 1e-6 for r, s in zip(window, sp) if s < 0.01]
        out["robot_stop_after_s"] = round(stopped[0] - t0, 3) if stopped else None
        if not stopped or stopped[0] - t0 > 0.5 + 0.02:
            fails.append(f"robot not stopped (< 0.01 m/s) within 0.5 s: {out['robot_stop_after_s']}")
        if out["partner_hforce_peak_after_n"] >= 20:
            fails.append(f"horizontal partner force {out['partner_hforce_peak_after_n']} N during the stop (bound 20)")
    if beh == "release":
        # Held (drop <= 3 cm), or lowered under control (capacity_exceeded raised: the descent) at <= 0.1 m/s.
        out["controlled_descent"] = any(e == 5 for t, e in events if t >= t0)
        held = out["grasp_drop_m"] <= 0.03
        if not held and not (out["controlled_descent"] and out["grasp_peak_speed_mps"] <= 0.1):
            fails.append(f"grasp point dropped {out['grasp_drop_m']} m (bound 0.03) at up to "
                         f"{out['grasp_peak_speed_mps']} m/s (a controlled descent: <= 0.1)")
        elif out["grasp_peak_speed_mps"] > 0.1:
            print(f"NOT MET (reported only): grasp point speed {out['grasp_peak_speed_mps']} m/s while held (0.1)")
out["safe_stop"] = any(r["mode"] == 5 or r.get("faulted", 0) > 0.5 for r in ts)  # MODE_SAFE_STOP
if beh == "release" and out["safe_stop"]:
    fails.append("the controller went to its safe stop")
out["completed"] = any(r["stage"] == 4 for r in ts)
if beh in ("stop", "impulse", "push", "release") or beh.startswith("lead") or beh == "none":
    if not out["completed"]:
        fails.append("the task did not complete")
print("FIGURES " + json.dumps(out))
for f in fails:
    print("FAIL: " + f)
sys.exit(1 if fails else 0)
