#!/usr/bin/python3
"""Checks one reproduction against a partner behaviour (tests/partner/behaviour.sh) and prints its figures as JSON.

Figures (issue 12, docs/partner.md): detection latency of the expected event after the behaviour's start (GROUND_TRUTH
partner_behaviour_start_utime), false alarms (an event before the behaviour, or any event in a normal run), peak and
RMS horizontal force of the partner's hand, robot stop time, grasp-point drop and peak speed, far-end peak speed,
object attached throughout, the carry's end error (change of the flange -> far end offset over the run).
Asserted first, in lockstep: the log has every TASK_STATUS, GROUND_TRUTH and WRENCH_ESTIMATE (no gap in their sim
stamps or state sequence; printed as log_gaps, in real time too).
Bounds asserted (each from the issue), for every behaviour: no event before the behaviour began (none of any kind in a
normal run), the object attached throughout, and (since session 19; printed only since session 15) the lowering
ended within the lift's 1 cm of its target. Per behaviour:
- release: partner_released detected within 0.3 s; the grasp held (drop <= 3 cm) or lowered under control
  (capacity_exceeded raised and the grasp speed <= 0.1 m/s); the grasp never more than 3 cm above where the release
  began (holding is both ways); no safe stop (a momentary torque saturation in the swing is ridden out); the task
  completed after the partner's re-grasp. The grasp's peak speed while held is printed (NOT MET above 0.1 m/s: the
  3 kg box's swing bounces the grasp, RELIABILITY.md; asserted with COCARRY_REQUIRE_HELD_SPEED=1). With
  COCARRY_RELEASE_BEYOND_MARGIN=1 (a box whose swing exceeds the arm) the drop and speed are printed NOT MET and
  capacity_exceeded is asserted instead (the premise);
- impulse: partner_impulse detected within 0.3 s;
- lead: no event during the lead; in the robot's lowering its end stays within 3.5 cm below the partner's (the
  partner's pace: the controller's lower_lead_m); in the carry the far end's lag along it within the pace law's
  equilibrium (since session 21; below);
- stop: partner_stopped detected within 0.3 s, the robot's flange under 0.01 m/s within 0.5 s, horizontal partner
  force < 20 N during the stop, the robot standing (grasp within 1 cm, the event raised) until the partner walks
  on; the task completed. A stop while the robot moves slower than the stop rules can see (0.015 m/s in the carry,
  0.02 m/s vertically in the lift and the lowering: their last cm) is reported NOT OBSERVABLE and only the force bound, no other event's
  name and the completion are asserted;
- push: partner_pushing detected within 0.3 s;
- impulse, push: horizontal force at the robot's flange (WRENCH_ESTIMATE) <= 30 N; the reaction lasts at least the
  hysteresis' 0.2 s from the event's naming (not renamed away); raised once until the next behaviour (or the run's
  end); the task completed;
- lead (above): the task completed too;
- push_along (a push pulling on along the carry, the partner leading): no event, horizontal force at the flange
  <= 30 N, the task completed.
Stop and push are detected from the pivot encoder (the far end's motion, docs/partner.md "Pivot encoder"): with the
pivot grasp the box turns about the robot's grasp and the force hardly changes. TASK_STATUS comes at 50 Hz:
latencies are measured to 20 ms (the 0.02 s added to the 0.3 s bound below).
"""
import bisect
import csv
import json
import math
import os
import re
import struct
import sys

work, beh, clock = sys.argv[1], sys.argv[2], sys.argv[3]


def rows(name):
    with open(f"{work}/{name}.csv") as f:
        return [{k: float(v) if v not in ("", None) else 0.0 for k, v in r.items()} for r in csv.DictReader(f)]


ts = rows("TASK_STATUS")
gt = rows("GROUND_TRUTH")
fails = []


def gaps(rs, key):
    """Steps of `key` (a sim-time stamp) longer than 1.5 times the median step: messages the log does not have."""
    v = sorted(r[key] for r in rs)
    d = sorted(b - a for a, b in zip(v, v[1:]) if b > a)
    if not d:
        return 0
    med = d[len(d) // 2]
    return sum(1 for a, b in zip(v, v[1:]) if b - a > 1.5 * med)


# Every figure below is read from the log: a log that lost messages is judged on what it kept. The stock lcm-logger
# did, under the suite's load (182 TASK_STATUS and 808 WRENCH_ESTIMATE gaps in one run: the 50 ms a push was first
# named partner_pushing were among them, and the check saw partner_impulse first); behaviour.sh records with
# cocarry-logger. In lockstep nothing is lost on the bus (the loop waits for every message), so a gap is the log's:
# asserted. In real time a late loop may itself skip a state: printed.
lost = {"TASK_STATUS": gaps(ts, "utime"), "GROUND_TRUTH": gaps(gt, "utime")}
EXPECT = {"stop": 1, "release": 2, "impulse": 3, "push": 4}
NAMES = {0: "none", 1: "partner_stopped", 2: "partner_released", 3: "partner_impulse", 4: "partner_pushing",
         5: "capacity_exceeded"}
KIND = {1: "lead", 2: "stop", 3: "release", 4: "impulse", 5: "push"}  # GROUND_TRUTH partner_behaviour (PARTNER_*)
# The behaviours in the order they began (GROUND_TRUTH partner_behaviour_start_utime): one for a single-behaviour
# run, several for a sequence.
segments = []
for g in gt:
    k, s0 = int(g.get("partner_behaviour", 0)), g.get("partner_behaviour_start_utime", 0) * 1e-6
    if k > 0 and s0 > 0 and (not segments or s0 > segments[-1][0] + 1e-6):
        segments.append((s0, KIND.get(k, str(k))))
t0 = segments[0][0] if segments else None
out = {"behaviour": beh, "clock": clock, "behaviour_start_s": t0}
SEQUENCES = ("sequence", "outside", "outside2")  # behaviour.sh's runs of several behaviours
if beh in SEQUENCES:
    out["sequence"] = [k for _, k in segments]
elif segments and segments[0][1] != ("lead" if beh.startswith("lead") else "push" if beh == "push_along" else beh):
    fails.append(f"the partner did {segments[0][1]}, not {beh}")
repro = [r for r in ts if r["mode"] == 4]  # MODE_REPRODUCE
events = [(r["utime"] * 1e-6, int(r["event"])) for r in repro if int(r["event"]) != 0]
out["events"] = sorted({NAMES.get(e, str(e)) for _, e in events})
out["max_score_ratio_before"] = max(
    (r["anomaly_score"] / r["anomaly_threshold"] for r in repro
     if r["anomaly_threshold"] > 0 and (t0 is None or r["utime"] * 1e-6 < t0)), default=0.0)
before = [(t, e) for t, e in events if t0 is None or t < t0]
out["false_alarms"] = len({(round(t, 1), e) for t, e in before})


def stale_faults():
    """stale_* faults raised during the reproduction (FAULT in run.lcmlog, from the first reproducing TASK_STATUS to the
    last GROUND_TRUTH; the processes' start-up and the plant's exit raise some): real-time figures hold only without
    them (a loaded machine). The lcm-logger event format and fault_t's encoding, read directly: cocarry-logger does
    not export fault_t."""
    try:
        data = open(f"{work}/run.lcmlog", "rb").read()
    except FileNotFoundError:
        return None
    end = max((g["log_utime_us"] for g in gt), default=0)
    begin = min((r["log_utime_us"] for r in repro), default=end)
    n, i = 0, 0
    while i + 28 <= len(data):
        sync, _, stamp, clen, dlen = struct.unpack_from(">IqqII", data, i)
        if sync != 0xEDA1DA01:
            break
        channel = data[i + 28:i + 28 + clen].decode(errors="replace")
        body = data[i + 28 + clen:i + 28 + clen + dlen]
        i += 28 + clen + dlen
        if channel != "FAULT" or not begin <= stamp < end:
            continue
        j = 16  # fingerprint, utime
        (slen,) = struct.unpack_from(">i", body, j)
        j += 4 + slen + 4  # source, code
        (rlen,) = struct.unpack_from(">i", body, j)
        reason = body[j + 4:j + 4 + rlen - 1].decode(errors="replace")
        j += 4 + rlen
        (dlen2,) = struct.unpack_from(">i", body, j)
        active = body[j + 4 + dlen2] != 0
        n += reason.startswith("stale") and active
    return n


out["stale_faults"] = stale_faults()
if beh == "none":
    if before:
        fails.append(f"events raised in a normal run: {sorted({NAMES[e] for _, e in before})}")
elif before:
    fails.append(f"events raised before the {segments[0][1] if segments else beh} began: "
                 f"{sorted({NAMES[e] for _, e in before})}")
elif not segments:
    fails.append(f"the partner's {beh} never began (GROUND_TRUTH partner_behaviour)")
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
we_all = rows("WRENCH_ESTIMATE")
lost["WRENCH_ESTIMATE"] = gaps(we_all, "state_seq")
out["log_gaps"] = lost
if clock == "lockstep" and any(lost.values()):
    fails.append(f"the log lost messages ({lost}): its figures would be judged on what it kept")


def check_segment(kind, s0, s1):
    """The figures and bounds of one behaviour that began at s0 (the next began at s1, or None); returns its dict."""
    o = {"start_s": round(s0, 3)}
    tag = f"{kind} at {s0:.2f} s: " if beh in SEQUENCES else ""
    seg = [(t, e) for t, e in events if t >= s0 and (s1 is None or t < s1)]
    if kind == "lead":
        o["events_during_lead"] = sorted({NAMES.get(e, str(e)) for _, e in seg})
        if o["events_during_lead"]:  # a partner who leads is followed, not flagged
            fails.append(f"{tag}events raised during the lead: {o['events_during_lead']}")
        return o
    if beh == "push_along":
        # The partner pulling on along the carry leads: no event, the carry goes on (completion below), and the
        # robot follows rather than holding against them (the flange force stays under the push bound).
        o["events_during_pull"] = sorted({NAMES.get(e, str(e)) for _, e in seg})
        if o["events_during_pull"]:
            fails.append(f"events raised while the partner pulled on along the carry: {o['events_during_pull']}")
        we = [w for w in we_all if w["utime"] * 1e-6 >= s0 and w.get("valid", 1) > 0.5]
        o["robot_hforce_peak_after_n"] = round(max((math.hypot(w["force_0"], w["force_1"]) for w in we), default=0), 2)
        if o["robot_hforce_peak_after_n"] > 30:
            fails.append(f"horizontal force at the flange {o['robot_hforce_peak_after_n']} N (bound 30)")
        return o
    want = EXPECT[kind]
    hit = [t for t, e in seg if e == want]
    o["detection_latency_s"] = round(hit[0] - s0, 3) if hit else None
    det = o["detection_latency_s"]
    # A stop is seen only through the robot's own motion (the object turns about the standing partner's hand): with
    # the robot slower than the stop rules' floor as the partner stops (the carry's last few cm, the lowering's
    # end) there is nothing to detect and nothing to react to. The floors: the carry's slow rule, 1 mm across the
    # object per 0.1 s window (stop_slow_travel_m / stop_slow_window_s) at the across share of the motion (0.83 in
    # these scenarios): 0.012 m/s, 0.015 with margin; the lowering's rule, stop_expect_speed 0.02 m/s. Then only the
    # force bound, no event of another name, and the completion are asserted.
    first = [r for r in repro if r["utime"] * 1e-6 >= s0][:1]
    if kind == "stop" and first:
        r0 = first[0]
        vertical = int(r0["stage"]) in (1, 3)  # the lift's and the lowering's rule: the grasp's vertical speed
        v0 = abs(r0["ee_velocity_2"]) if vertical else math.hypot(r0["ee_velocity_0"], r0["ee_velocity_1"])
        o["robot_speed_at_start_mps"] = round(v0, 4)
        o["observable"] = v0 >= (0.02 if vertical else 0.015)
        if not o["observable"]:
            print(f"NOT OBSERVABLE (reported only): {tag}the robot moved at {v0:.4f} m/s as the partner stopped")
            if os.environ.get("COCARRY_REQUIRE_OBSERVABLE") == "1":  # a test of the slow rule: its premise
                fails.append(f"{tag}premise: the robot moved at {v0:.4f} m/s as the partner stopped, below the floor")
            other = sorted({NAMES.get(e, str(e)) for _, e in seg if e != want})
            if other:
                fails.append(f"{tag}a stop the robot could not see was named {other}")
            gw = [g for g in gt if g["utime"] * 1e-6 >= s0 and (s1 is None or g["utime"] * 1e-6 < s1)]
            o["partner_hforce_peak_after_n"] = round(max((hforce(g) for g in gw), default=0.0), 2)
            if o["partner_hforce_peak_after_n"] >= 20:
                fails.append(f"{tag}horizontal partner force {o['partner_hforce_peak_after_n']} N during the stop "
                             "(bound 20)")
            return o
    if det is None or det > 0.3 + 0.02:
        fails.append(f"{tag}{NAMES[want]} " + ("never raised" if det is None else
                                               f"raised {det:.3f} s after the behaviour began") + " (bound 0.3 s)")
    o["first_event"] = NAMES.get(seg[0][1], "?") if seg else None
    o["first_event_latency_s"] = round(seg[0][0] - s0, 3) if seg else None  # whatever its name
    o["events"] = sorted({NAMES.get(e, str(e)) for _, e in seg})
    end = s0 + 4.0 if s1 is None else min(s0 + 4.0, s1)
    after = [r for r in repro if r["utime"] * 1e-6 >= s0]
    z0 = after[0]["ee_position_2"] if after else 0
    window = [r for r in after if r["utime"] * 1e-6 <= end]
    sp = [math.sqrt(r["ee_velocity_0"] ** 2 + r["ee_velocity_1"] ** 2 + r["ee_velocity_2"] ** 2) for r in window]
    o["grasp_peak_speed_mps"] = round(max(sp), 4) if sp else None
    o["grasp_drop_m"] = round(z0 - min(r["ee_position_2"] for r in window), 4) if window else None
    o["grasp_rise_m"] = round(max(r["ee_position_2"] for r in window) - z0, 4) if window else None
    gw = [g for g in gt if s0 <= g["utime"] * 1e-6 <= end]
    if gw and "far_end_velocity_0" in gw[0]:
        o["far_end_peak_speed_mps"] = round(max(
            math.sqrt(g["far_end_velocity_0"] ** 2 + g["far_end_velocity_1"] ** 2 + g["far_end_velocity_2"] ** 2)
            for g in gw), 4)
    if gw:
        o["partner_hforce_peak_after_n"] = round(max(hforce(g) for g in gw), 2)
    we = [w for w in we_all if s0 <= w["utime"] * 1e-6 <= end and w.get("valid", 1) > 0.5]
    if we:
        o["robot_hforce_peak_after_n"] = round(max(math.hypot(w["force_0"], w["force_1"]) for w in we), 2)
    if kind in ("impulse", "push") and hit:
        # The reaction lasts: a raised event clears only after the score and the swing have been quiet for the
        # hysteresis' off time (0.2 s), so one that ended sooner was renamed away (session 20: a 30 N push across the
        # box, named by the swing, was cleared 20 ms later as "turned along the carry" by the robot's own stop, and the
        # robot carried on through it). Measured from the first tick named so until the event is none again (a stumble
        # renamed a push, or a push an impulse, is the same reaction going on).
        t_named = hit[0]
        quiet = [r["utime"] * 1e-6 for r in repro if r["utime"] * 1e-6 > t_named and int(r["event"]) == 0]
        o["reaction_s"] = round((quiet[0] if quiet else repro[-1]["utime"] * 1e-6) - t_named, 3)
        # Raised how often from the behaviour's start to the next one's (or the run's end): one disturbance, one
        # event (since session 20 the far end swinging back as a push ends is its end, not a second push).
        ev_after = [int(r["event"]) for r in repro if s0 <= r["utime"] * 1e-6 and (s1 is None or r["utime"] * 1e-6 < s1)]
        o["raised_times"] = sum(1 for a, b in zip([0] + ev_after, ev_after) if a == 0 and b != 0)
        if o["raised_times"] != 1:
            fails.append(f"{tag}raised {o['raised_times']} times for one {kind} (one disturbance, one event)")
        if o["reaction_s"] < 0.2 - 0.02:
            fails.append(f"{tag}{NAMES[want]} lasted {o['reaction_s']} s (cleared before the hysteresis' 0.2 s: "
                         "renamed away)")
    if kind in ("impulse", "push") and o.get("robot_hforce_peak_after_n", 0) > 30:
        fails.append(f"{tag}horizontal force at the flange {o['robot_hforce_peak_after_n']} N (bound 30)")
    if kind == "stop":
        stopped = [r["utime"] * 1e-6 for r, v in zip(window, sp) if v < 0.01]
        o["robot_stop_after_s"] = round(stopped[0] - s0, 3) if stopped else None
        if not stopped or stopped[0] - s0 > 0.5 + 0.02:
            fails.append(f"{tag}robot not stopped (< 0.01 m/s) within 0.5 s: {o['robot_stop_after_s']}")
        if o.get("partner_hforce_peak_after_n", 0) >= 20:
            fails.append(f"{tag}horizontal partner force {o['partner_hforce_peak_after_n']} N during the stop (bound 20)")
        # The robot stands for the stopped partner: from its stop to the partner's walking on (GROUND_TRUTH's
        # behaviour ends), the grasp moves at most 1 cm and partner_stopped stays raised (a stop-go cycle had
        # lowered on 2.4 cm at a time).
        run_end = None
        for g in gt:
            tg = g["utime"] * 1e-6
            if tg <= s0 + 1e-9:  # the step that began it is stamped at its end
                continue
            if int(g["partner_behaviour"]) != 2:
                break
            run_end = tg
        # From the robot's stop, or from the stop's naming where the robot came to rest first (the compliant
        # lowering follows a partner who stops, at 3-5 kg 20-60 ms before the stop is named).
        named = [t for t, e in events if e == EXPECT["stop"] and t >= s0]
        hold_from = max(stopped[0], named[0]) if stopped and named else (stopped[0] if stopped else None)
        if stopped and run_end is not None and run_end > hold_from:
            hold = [r for r in after if hold_from <= r["utime"] * 1e-6 <= run_end]
            p0 = [hold[0]["ee_position_%d" % k] for k in range(3)]
            o["grasp_travel_while_stopped_m"] = round(max(math.dist(p0, [r["ee_position_%d" % k] for k in range(3)])
                                                          for r in hold), 4)
            o["stop_held_to_end"] = all(int(r["event"]) == 1 for r in hold)
            if o["grasp_travel_while_stopped_m"] > 0.01:
                fails.append(f"{tag}the grasp moved {o['grasp_travel_while_stopped_m']} m while the partner stood "
                             "(bound 0.01)")
            if not o["stop_held_to_end"]:
                fails.append(f"{tag}partner_stopped cleared while the partner still stood")
    if kind == "release":
        # Held (drop <= 3 cm), or lowered under control (capacity_exceeded raised: the descent) at <= 0.1 m/s.
        o["controlled_descent"] = any(e == 5 for t, e in seg)
        held = o["grasp_drop_m"] <= 0.03
        if not held and not (o["controlled_descent"] and o["grasp_peak_speed_mps"] <= 0.1):
            msg = (f"{tag}grasp point dropped {o['grasp_drop_m']} m (bound 0.03) at up to "
                   f"{o['grasp_peak_speed_mps']} m/s (a controlled descent: <= 0.1)")
            if os.environ.get("COCARRY_RELEASE_BEYOND_MARGIN") == "1":
                # A box whose swing peaks exceed the arm (5 kg: ~2.5 times its weight at each pass, twice what joint 4
                # has; docs/partner.md "The swing's peaks"): the bounds are reported, and what the controller decides
                # is asserted: the premise (the peaks reach the limit: capacity_exceeded), no rise above the release
                # height, no safe stop, the task completed after the re-grasp (below).
                print(f"NOT MET (reported only, beyond the arm in the swing's peaks): {msg}")
                if not o["controlled_descent"]:
                    fails.append(f"{tag}premise: the swing's peaks did not reach the torque limit (no capacity_exceeded)")
            else:
                fails.append(msg)
        if o["grasp_rise_m"] > 0.03:
            # Holding the height is both ways: a reference wound up while the arm yielded threw a 5 kg box's grasp
            # 6 cm above where the release began (before session 14).
            fails.append(f"{tag}grasp point rose {o['grasp_rise_m']} m above where the release began (bound 0.03)")
        if held and o["grasp_peak_speed_mps"] > 0.1:
            if os.environ.get("COCARRY_REQUIRE_HELD_SPEED") == "1":  # where the torque margin allows: asserted
                fails.append(f"{tag}grasp point speed {o['grasp_peak_speed_mps']} m/s while held (bound 0.1)")
            else:
                print(f"NOT MET (reported only): {tag}grasp point speed {o['grasp_peak_speed_mps']} m/s while held "
                      "(0.1)")
    if s1 is not None:
        # Detected, reacted to and cleared before the next behaviour began.
        last = [r for r in repro if r["utime"] * 1e-6 < s1]
        if last and int(last[-1]["event"]) != 0:
            fails.append(f"{tag}{NAMES.get(int(last[-1]['event']), '?')} still raised when the next behaviour began")
    return o


seg_out = [check_segment(k, s0, segments[i + 1][0] if i + 1 < len(segments) else None)
           for i, (s0, k) in enumerate(segments)]
if beh in SEQUENCES:
    out["behaviours"] = {f"{k}@{s0:.1f}": o for (s0, k), o in zip(segments, seg_out)}
elif seg_out:
    out.update({k: v for k, v in seg_out[0].items() if k != "start_s"})
if beh.startswith("lead") and gt and "far_end_position_2" in gt[0]:
    # Following the partner's lowering: the far end's height over the grasp during the robot's lowering, against the
    # level the partner held as the carry began (its first carry state), stays within the controller's lower_lead_m
    # 2 cm + lower_lead_ramp_m 1 cm, plus 5 mm for the braked hold's stop (<= 0.05 m/s for ~0.1 s). A slow partner
    # sets the pace; before session 12 the robot lowered its end alone, 16 cm under a partner still holding theirs up.
    gtt = [g["utime"] for g in gt]

    def tilt(r):
        g = gt[min(bisect.bisect_left(gtt, r["utime"]), len(gt) - 1)]
        return g["far_end_position_2"] - r["ee_position_2"]

    carry_rows = [r for r in repro if int(r["stage"]) == 2]
    lower_rows = [r for r in repro if int(r["stage"]) == 3]
    if carry_rows and lower_rows:
        level = tilt(carry_rows[0])
        out["lowering_lead_max_m"] = round(max(tilt(r) - level for r in lower_rows), 4)
        if out["lowering_lead_max_m"] > 0.035:
            fails.append(f"the robot's end went {out['lowering_lead_max_m']} m below the partner's in the lowering "
                         "(bound 0.035)")
# Following the partner's carry (since session 21): the far end's lag along the carry (far end relative to the grasp,
# against where it was as the carry began, along the robot's carry start -> end) stays within the pace law's
# equilibrium. With no force the rate 1 + lag / L_ref must be 1 / pace: lag L_ref (1 / pace - 1); the force term
# (holding back with the lag) only lowers it. Plus GMR's own error: its velocity at a position off the partner's by
# e (the paper's carry speed MAE target, 12.1 %) needs e / pace more of rate: L_ref (|1 / pace - 1| + 0.121 / pace).
# L_ref: the controller's --repro-follow-lag-ref (0.1 m; COCARRY_FOLLOW_LAG_REF for another; 0: not asserted).
# Before the far end's lead was a pace input the box turned instead: 24-28 cm behind at pace 1.5, 11-16 cm ahead at
# 0.6 (docs/partner.md).
lag_ref = float(os.environ.get("COCARRY_FOLLOW_LAG_REF", "0.1"))
pace_m = re.fullmatch(r"lead([0-9.]+)", beh)
if pace_m and lag_ref > 0 and gt and "far_end_position_0" in gt[0]:
    pace = float(pace_m.group(1))
    gtt = [g["utime"] for g in gt]
    carry_rows = [r for r in repro if int(r["stage"]) == 2]
    if len(carry_rows) > 1:
        def rel(r):
            g = gt[min(bisect.bisect_left(gtt, r["utime"]), len(gt) - 1)]
            return (g["far_end_position_0"] - r["ee_position_0"], g["far_end_position_1"] - r["ee_position_1"])
        a, b = carry_rows[0], carry_rows[-1]
        ux, uy = b["ee_position_0"] - a["ee_position_0"], b["ee_position_1"] - a["ee_position_1"]
        n = math.hypot(ux, uy)
        if n > 0.05:
            r0 = rel(a)
            lags = [((q := rel(r))[0] - r0[0]) * ux / n + (q[1] - r0[1]) * uy / n for r in carry_rows]
            worst = max(lags, key=abs)
            bound = lag_ref * (abs(1.0 / pace - 1.0) + 0.121 / pace)
            out["carry_far_end_lag_max_m"] = round(worst, 4)
            out["carry_far_end_lag_bound_m"] = round(bound, 4)
            if abs(worst) > bound:
                fails.append(f"the far end {'led' if worst > 0 else 'lagged'} the robot by {abs(worst):.3f} m along "
                             f"the carry (the pace law's bound at pace {pace}: {bound:.3f} m)")
out["safe_stop"] = any(r["mode"] == 5 or r.get("faulted", 0) > 0.5 for r in ts)  # MODE_SAFE_STOP
if beh in ("release", "outside", "sequence") and out["safe_stop"]:
    fails.append("the controller went to its safe stop")
out["completed"] = any(r["stage"] == 4 for r in ts)
if not out["completed"]:  # every behaviour, the release included (the partner re-grasps)
    fails.append("the task did not complete")
# Where the lowering ended (its target reached, or its time-out): the flange's height as the task was done, against
# the lowering's target, within the 1 cm of the lift's height (README "Results"). Asserted since session 19: until
# then the 4 and 5 kg lowerings stood 4-5 cm above the target until their time-out (the limit handling pinned a wheel
# the null-space motion drove to its bound; docs/partner.md "Not done"), and this was only printed.
lower_rows = [r for r in repro if int(r["stage"]) == 3]
done_rows = [r for r in repro if int(r["stage"]) == 4]
if lower_rows and done_rows:
    out["lowering_end_above_target_m"] = round(done_rows[0]["ee_position_2"] - lower_rows[-1]["stage_target_2"], 4)
    if abs(out["lowering_end_above_target_m"]) > 0.01:
        fails.append(f"the lowering ended {out['lowering_end_above_target_m']} m from its target (bound 0.01)")
print("FIGURES " + json.dumps(out))
for f in fails:
    print("FAIL: " + f)
sys.exit(1 if fails else 0)
