"""The report's `partner` section (cocarry-run --partner SUITE): for each behaviour case and payload in
run_status.json, what the partner did (GROUND_TRUTH partner_*), when the robot side noticed it (the first anomaly
event at or after the behaviour's start, from TASK_STATUS's event field or from FAULT, whose reasons are the event
names), the interaction force on the partner, the object's drop and speed at the grasp point and at the far end, and
whether the task completed; false alarms over the normal reproductions; a figure per case. Used by report.py."""
import csv
import json
import math
import os
import re

import numpy as np

import csvload

# The events the controller side names (issue 12); the behaviour each one classifies.
EVENT_NAMES = ("partner_stopped", "partner_released", "partner_impulse", "partner_pushing", "capacity_exceeded")
EXPECTED_EVENT = {"stop": ("partner_stopped",), "release": ("partner_released", "capacity_exceeded"),
                  "impulse": ("partner_impulse",), "push": ("partner_pushing",), "lead": ()}
KIND_CODE = {"lead": 1, "stop": 2, "release": 3, "impulse": 4, "push": 5}  # sim_control_t PARTNER_*
WINDOW_AFTER_S = 5.0  # forces, drops and speeds: from the behaviour's start to its end plus this [s]
SPEED_SMOOTH_S = 0.025  # moving average of the grasp point's finite-difference speed [s] (as report.py's velocities)


load_raw = csvload.load_raw  # the reports' one loader (csvload.py)


def event_codes(src_dir):
    """task_status_t EVENT_* constants (if the message defines them): code -> event name."""
    path = os.path.join(src_dir, "lcmtypes", "task_status_t.lcm")
    codes = {}
    if os.path.exists(path):
        for name, val in re.findall(r"EVENT_([A-Z0-9_]+)\s*=\s*(-?\d+)", open(path).read()):
            codes[int(val)] = name.lower()
    return codes


def status_events(ts, codes):
    """Transitions into a named event on TASK_STATUS: [(plant time [s], name)]. Absent field: []."""
    if "event" not in ts:
        return []
    t = ts["utime"] * 1e-6
    col = ts["event"]
    names = []
    for v in col:
        if isinstance(v, str):
            names.append(v.strip())
        elif v == 0 or (isinstance(v, float) and math.isnan(v)):
            names.append("")
        else:
            names.append(codes.get(int(v), "event_%d" % int(v)))
    out, prev = [], ""
    for ti, n in zip(t, names):
        if n and n != prev and n != "none":
            out.append((float(ti), n))
        prev = n
    return out


def fault_events(path):
    """Anomaly events raised on FAULT: [(plant time [s], reason)] (the pipeline stamps each with plant time)."""
    if not os.path.exists(path):
        return []
    return [(float(e["sim_t_s"]), e["reason"]) for e in json.load(open(path))
            if e.get("active") and e.get("reason") in EVENT_NAMES]


def run_events(csv_dir, stem, codes):
    ts = load_raw(os.path.join(csv_dir, stem + "_TASK_STATUS.csv"))
    ev = status_events(ts, codes) + fault_events(os.path.join(csv_dir, stem + "_events.json"))
    return sorted(set(ev)), ts


def grasp_point(gt, length):
    """The object's near end (the robot's grasp point) from its pose: COM - R (L/2, 0, 0)."""
    q = np.stack([gt["object_pose_%d" % i] for i in range(3, 7)], 1)
    p = np.stack([gt["object_pose_%d" % i] for i in range(3)], 1)
    w, x, y, z = q.T
    # The first column of the rotation matrix of the unit quaternion (w, x, y, z), for every sample at once.
    ax = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)], 1)
    return p - 0.5 * length * ax


def smooth_speed(t, p):
    dt = np.gradient(t)
    dt[dt <= 0] = 1e-3
    v = np.stack([np.gradient(p[:, i]) / dt for i in range(3)], 1)
    k = max(1, int(round(SPEED_SMOOTH_S / max(1e-4, float(np.median(dt))))))
    v = np.stack([np.convolve(v[:, i], np.ones(k) / k, mode="same") for i in range(3)], 1)
    return np.linalg.norm(v, axis=1)


def behaviour_force(t, b, start):
    """The behaviour's own force on the far end (impulse / push), as sim/src/people.cpp applies it [N]."""
    f = np.zeros((len(t), 3))
    if b["kind"] not in ("impulse", "push"):
        return f
    d = np.array(b["direction"], float)
    d = d / np.linalg.norm(d) * b["force_n"]
    ramp = 0.2 if b["kind"] == "push" else 0.0
    u = t - start
    a = np.where((u >= 0) & (u < b["duration_s"]), 1.0, 0.0)
    if ramp > 0:
        a = a * np.clip(np.minimum(u / ramp, (b["duration_s"] - u) / ramp), 0, 1)
    return a[:, None] * d[None, :]


def case_metrics(run, entry, tag, codes):
    csv_dir = os.path.join(run, "csv", tag)
    stem = entry["csv_stem"]
    gt = load_raw(os.path.join(csv_dir, stem + "_GROUND_TRUTH.csv"))
    res = {"case": entry["name"], "payload_kg": entry["payload_kg"], "behaviours": entry["behaviours"],
           "completed": bool(entry.get("completed")), "safe_stop": bool(entry.get("safe_stop"))}
    if not gt or "partner_behaviour" not in gt:
        res["error"] = "no GROUND_TRUTH with partner fields in %s" % csv_dir
        return res, None
    b = entry["behaviours"][0]
    kind = b["kind"]
    t = gt["utime"] * 1e-6
    active = gt["partner_behaviour"] == KIND_CODE[kind]
    if not active.any():
        res["error"] = "the %s never started (the run ended before its time?)" % kind
        return res, None
    i0 = int(np.argmax(active))
    start = float(gt["partner_behaviour_start_utime"][i0] * 1e-6)
    end = float(t[np.nonzero(active)[0][-1]])
    res["start_s"], res["end_s"] = start, end
    events, ts = run_events(csv_dir, stem, codes)
    after = [(te, n) for te, n in events if te >= start - 1e-6]
    before = [(te, n) for te, n in events if te < start - 1e-6]
    want = EXPECTED_EVENT[kind]
    hit = next(((te, n) for te, n in after if n in want), None)
    res["events"] = [{"t_s": te, "name": n} for te, n in events]
    res["events_before_start"] = len(before)
    if want:
        res["detected"] = hit is not None
        res["detection_event"] = hit[1] if hit else None
        res["detection_latency_s"] = (hit[0] - start) if hit else None
        res["first_event_after_start"] = after[0][1] if after else None
    else:
        res["detected"] = None  # a lead is to be followed, not flagged: any event is a false alarm
        res["false_alarms_during_lead"] = len(after)
    # Window: the behaviour and what follows.
    w = (t >= start) & (t <= end + WINDOW_AFTER_S)
    f = np.stack([gt["partner_force_%d" % i] for i in range(3)], 1)
    hand = f - behaviour_force(t, b, start)  # what the partner's arm takes through the object
    fh = np.linalg.norm(hand[:, :2], axis=1)
    ft = np.linalg.norm(f[:, :2], axis=1)
    res["peak_horizontal_force_N"] = float(np.max(fh[w]))
    res["rms_horizontal_force_N"] = float(np.sqrt(np.mean(fh[w] ** 2)))
    res["peak_horizontal_force_total_N"] = float(np.max(ft[w]))
    import yaml
    sc = yaml.safe_load(open(entry["scenario"])) if os.path.exists(entry.get("scenario", "")) else {}
    length = float(sc.get("object", {}).get("length", 0.6))
    g = grasp_point(gt, length)
    far = np.stack([gt["far_end_position_%d" % i] for i in range(3)], 1)
    far_v = np.linalg.norm(np.stack([gt["far_end_velocity_%d" % i] for i in range(3)], 1), axis=1)
    z0g, z0f = float(np.interp(start, t, g[:, 2])), float(np.interp(start, t, far[:, 2]))
    res["drop_grasp_m"] = float(max(0.0, z0g - np.min(g[w, 2])))
    res["drop_far_end_m"] = float(max(0.0, z0f - np.min(far[w, 2])))
    vg = smooth_speed(t, g)
    res["peak_speed_grasp_m_s"] = float(np.max(vg[w]))
    res["peak_speed_far_end_m_s"] = float(np.max(far_v[w]))
    if kind == "stop":
        # The robot's reaction: when its grasp came under 0.01 m/s, and how far it moved from there while the partner
        # stood (to the behaviour's end, when they walk on).
        stood = (t >= start) & (t <= end)
        slow = np.nonzero(stood & (vg < 0.01))[0]
        if len(slow):
            res["robot_stopped_after_s"] = float(t[slow[0]] - start)
            hold = (t >= t[slow[0]]) & (t <= end)
            res["grasp_travel_while_stopped_m"] = float(np.max(np.linalg.norm(g[hold] - g[slow[0]], axis=1)))
        else:
            res["robot_stopped_after_s"] = None
    res["object_attached_at_end"] = bool(gt["object_attached"][-1] > 0)
    res["task_completed"] = res["completed"] and not res["safe_stop"] and res["object_attached_at_end"]
    series = {"t": t, "fh": fh, "ft": ft, "zg": g[:, 2], "zf": far[:, 2], "ts": ts, "events": events,
              "start": start, "end": end}
    return res, series


def false_alarms(run, tag, codes):
    csv_dir = os.path.join(run, "csv", tag)
    if not csvload.exists(os.path.join(csv_dir, "reproduction_TASK_STATUS.csv")):
        return None
    events, ts = run_events(csv_dir, "reproduction", codes)
    return {"payload_kg": float(tag[:-2]), "count": len(events), "events": [n for _, n in events],
            "score_field": "anomaly_score" in ts}


def plot_case(run, res, series):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figdir = os.path.join(run, "figures")
    os.makedirs(figdir, exist_ok=True)
    t0 = series["t"][0]
    t = series["t"] - t0
    fig, ax = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    ax[0].plot(t, series["fh"], "C0", label="partner's hand (interaction)")
    ax[0].plot(t, series["ft"], "C0", alpha=0.35, label="total on the far end")
    ax[0].set_ylabel("horizontal force [N]")
    ts = series["ts"]
    if ts and "anomaly_score" in ts:
        tt = ts["utime"] * 1e-6 - t0
        ax[1].plot(tt, ts["anomaly_score"], "C2", label="anomaly score")
        if "anomaly_threshold" in ts:
            ax[1].plot(tt, ts["anomaly_threshold"], "k--", label="threshold")
        ax[1].set_ylabel("score [-]")
    else:
        ax[1].text(0.5, 0.5, "no anomaly score on TASK_STATUS", ha="center", va="center", transform=ax[1].transAxes)
    ax[2].plot(t, series["zg"], "C3", label="grasp point")
    ax[2].plot(t, series["zf"], "C1", label="far end")
    ax[2].set_ylabel("height [m]")
    ax[2].set_xlabel("plant time [s]")
    for a in ax:
        a.axvspan(series["start"] - t0, series["end"] - t0, color="0.85", zorder=0)
        a.axvline(series["start"] - t0, color="k", ls=":", lw=1)
        for te, n in series["events"]:
            a.axvline(te - t0, color="C3", lw=1)
        a.grid(alpha=.3)
    for te, n in series["events"]:
        ax[0].annotate(n, (te - t0, ax[0].get_ylim()[1]), rotation=90, va="top", fontsize=7, color="C3")
    for a in ax:
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8, loc="upper right")
    det = res.get("detection_latency_s")
    fig.suptitle("Partner %s, %g kg: %s (grey: behaviour active; red: events)" % (
        res["case"], res["payload_kg"], "detected %s after %.0f ms" % (res["detection_event"], 1e3 * det)
        if det is not None else ("not detected" if res.get("detected") is False else "no event expected")))
    fig.tight_layout()
    fig.savefig(os.path.join(figdir, "partner_%s_%gkg.png" % (res["case"], res["payload_kg"])), dpi=100)
    plt.close(fig)


def fmt(v, p=3, scale=1.0):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else "%.*f" % (p, scale * v)


def section(run, do_plots, src_dir):
    """Returns (json, markdown lines); ({}, []) when the run has no partner suite."""
    path = os.path.join(run, "run_status.json")
    status = json.load(open(path)) if os.path.exists(path) else []
    entries = [(p, e) for p in status for e in p.get("partner", [])]
    if not entries:
        return {}, []
    codes = event_codes(src_dir)
    cases = []
    for p, e in entries:
        tag = "%gkg" % p["payload_kg"]
        e = dict(e)
        e.setdefault("payload_kg", p["payload_kg"])
        res, series = case_metrics(run, e, tag, codes)
        if do_plots and series is not None:
            plot_case(run, res, series)
        cases.append(res)
    fa = [x for x in (false_alarms(run, "%gkg" % p["payload_kg"], codes) for p in status) if x is not None]
    lines = ["", "## Partner behaviours", "",
             "| case | payload | behaviour | start [s] | detection (latency) | peak / RMS horizontal force on the partner [N] | drop grasp / far end [mm] | peak speed grasp / far end [m/s] | robot stopped after [s] (grasp travel while the partner stood [mm]) | task completed |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in cases:
        b = r["behaviours"][0]
        what = b["kind"] + " (" + b["stage"] + ")"
        if "error" in r:
            lines.append("| %s | %g kg | %s | n/a | %s | | | | | %s |" % (r["case"], r["payload_kg"], what, r["error"],
                                                                      "yes" if r["completed"] else "no"))
            continue
        if r["detected"] is None:
            det = "none expected (%d event(s))" % r["false_alarms_during_lead"]
        elif r["detected"]:
            det = "%s (%.0f ms)" % (r["detection_event"], 1e3 * r["detection_latency_s"])
        else:
            det = "not detected"
        if b["kind"] != "stop":
            stop = "-"
        elif r.get("robot_stopped_after_s") is None:
            stop = "not stopped"
        else:
            stop = "%s (%s)" % (fmt(r["robot_stopped_after_s"], 2), fmt(r["grasp_travel_while_stopped_m"], 0, 1e3))
        lines.append("| %s | %g kg | %s | %s | %s | %s / %s | %s / %s | %s / %s | %s | %s |" % (
            r["case"], r["payload_kg"], what, fmt(r["start_s"], 2), det,
            fmt(r["peak_horizontal_force_N"], 1), fmt(r["rms_horizontal_force_N"], 1),
            fmt(r["drop_grasp_m"], 0, 1e3), fmt(r["drop_far_end_m"], 0, 1e3),
            fmt(r["peak_speed_grasp_m_s"], 3), fmt(r["peak_speed_far_end_m_s"], 3), stop,
            "yes" if r["task_completed"] else "no" + (" (safe stop)" if r["safe_stop"] else "")))
    lines += ["", "False alarms over the normal reproductions: " + ", ".join(
        "%g kg: %d%s" % (x["payload_kg"], x["count"], (" (" + ", ".join(x["events"]) + ")") if x["events"] else "")
        for x in fa) + ".",
              "Detection: the first event at or after the behaviour's start (GROUND_TRUTH partner_behaviour_start_utime) "
              "that names it (TASK_STATUS event or FAULT reason: partner_stopped, partner_released or "
              "capacity_exceeded, partner_impulse, partner_pushing); 'not detected' when none came. Forces: the "
              "partner's hand force on the far end without the behaviour's own impulse or push, horizontal, from the "
              "start to %g s after the behaviour; drops and peak speeds over the same window (a stop in the lowering: the "
              "robot's lowering after the partner walked on is in it). A stop's reaction: the grasp under 0.01 m/s, "
              "then its largest distance from there until the partner walked on." % WINDOW_AFTER_S]
    return {"cases": cases, "false_alarms": fa}, lines
