"""The report's `goals` section (cocarry-run --goals FILE; docs/goals.md): for each test goal in run_status.json, the
reproduction with the TP carry and cocarry-perception in the loop against the goal (the jump's new goal when the
marker moved), side by side with the single-frame GMR (the run's normal reproduction: its carry cannot use the goal,
so it goes where it goes for every goal) and the plain demonstration mean (the mean of the demonstrations' carry end
points); the velocity MAE against a reference demonstration recorded to that goal by the simulated demonstrator
(evaluation only, never trained on); the task time; whether the robot refused the goal and why (TASK_STATUS
goal_state / goal_reason). A top-view figure: demonstrations in grey, test goals, each reproduction. Used by
report.py."""
import csv
import json
import os

import numpy as np

import csvload

N_PHASE = 200
PLACE_TOL_M = 0.05      # issue 13: placing error at most 5 cm
VEL_MAE_PCT = 12.1      # issue 13: the paper's worst velocity MAE
GOAL_FRESH, GOAL_STALE, GOAL_LOST, GOAL_REFUSED = 1, 2, 3, 4  # task_status_t GOAL_*
HOLD_RAMP_S = 0.5       # the controller's --goal-hold-ramp-s: the carry is at rest this long after the goal is lost
REASONS = {0: "none", 1: "not finite", 2: "beyond the base's travel", 3: "placing height beyond the arm's range",
           4: "payload beyond the arm's capability", 5: "behind an obstacle"}  # task_status_t GOAL_REASON_*
STAGE_CARRY = 2
MOVE_TOL_M = 0.005      # nothing moved (a refused or unseen goal): 5 mm (tests/pipeline/check_goals.py says why)
REGION_TOL_M = 0.01     # inside the demonstrated region: within 1 cm of the hull of the demonstrations' end points


load_csv = csvload.load_numeric  # the reports' one loader (csvload.py)


def phase(t, y, t0, t1, n=N_PHASE):
    return np.interp(t0 + np.linspace(0, 1, n) * (t1 - t0), t, y)


def smoothed_velocity(t, p):
    dt = np.gradient(t)
    dt[dt <= 0] = 1e-3
    k = 25  # 25 ms moving average of the finite-difference velocity (as report.py's demonstrations)
    return np.convolve(np.gradient(p) / dt, np.ones(k) / k, mode="same")


def stage_interval(t, stage, code):
    idx = np.nonzero(stage == code)[0]
    return (float(t[idx[0]]), float(t[idx[-1]])) if len(idx) > 1 else None


def reproduction(csv_dir, stem):
    st = load_csv(os.path.join(csv_dir, stem + "_STATE.csv"))
    ts = load_csv(os.path.join(csv_dir, stem + "_TASK_STATUS.csv"))
    if not st or not ts:
        return None
    t0 = st["utime"][0] * 1e-6
    r = {"t": st["utime"] * 1e-6 - t0, "x": st["ee_pose_task_0"], "y": st["ee_pose_task_1"], "z": st["ee_pose_task_2"],
         "bx": st.get("platform_pose_0"), "by": st.get("platform_pose_1"), "byaw": st.get("platform_pose_2"),
         "ts": ts["utime"] * 1e-6 - t0, "stage": ts["stage"], "vx": ts["ee_velocity_0"], "vy": ts["ee_velocity_1"],
         "stage_time": ts["stage_time_s"], "goal_state": ts.get("goal_state"), "goal_reason": ts.get("goal_reason"),
         "gx": ts.get("goal_position_0"), "gy": ts.get("goal_position_1")}
    gl = load_csv(os.path.join(csv_dir, stem + "_GOAL.csv"))
    r["goal_t"] = gl["utime"] * 1e-6 - t0 if gl else None
    r["goal_valid"] = gl["valid"] if gl else None
    r["carry"] = stage_interval(r["ts"], r["stage"], STAGE_CARRY)
    done = np.nonzero(r["stage"] >= 4)[0]
    r["done_t"] = float(r["ts"][done[0]]) if len(done) else None
    return r


def reference(csv_dir, stem):
    st = load_csv(os.path.join(csv_dir, stem + "_STATE.csv"))
    gt = load_csv(os.path.join(csv_dir, stem + "_GROUND_TRUTH.csv"))
    if not st or not gt:
        return None
    t0 = st["utime"][0] * 1e-6
    d = {"t": st["utime"] * 1e-6 - t0, "x": st["ee_pose_task_0"], "y": st["ee_pose_task_1"]}
    d["vx"], d["vy"] = smoothed_velocity(d["t"], d["x"]), smoothed_velocity(d["t"], d["y"])
    d["carry"] = stage_interval(gt["utime"] * 1e-6 - t0, gt["script_stage"], STAGE_CARRY)
    return d


def speed_profile(d, t_key, interval):
    return np.stack([phase(d[t_key], d["vx"], *interval), phase(d[t_key], d["vy"], *interval)], 1)


def vel_mae_pct(rep, ref):
    """Horizontal velocity of the reproduction against the reference on normalised carry time, % of its peak."""
    if rep is None or ref is None or rep["carry"] is None or ref["carry"] is None:
        return None
    a = speed_profile(rep, "ts", rep["carry"])
    b = speed_profile(ref, "t", ref["carry"])
    return 100 * float(np.mean(np.linalg.norm(a - b, axis=1))) / float(np.max(np.linalg.norm(b, axis=1)))


def moved_since(rep, k, key):
    """What moved from TASK_STATUS row k on: the flange [m], the platform (position [m], yaw [rad]), the furthest
    stage reached (0: the task never began), and the time observed [s]; keys <what>_<key>."""
    t_ref = float(rep["ts"][k])
    i = np.searchsorted(rep["t"], t_ref)
    p = np.stack([rep["x"], rep["y"], rep["z"]], 1)[i:]
    out = {"observed_%s_s" % key: float(rep["t"][-1] - t_ref),
           "moved_%s_m" % key: float(np.max(np.linalg.norm(p - p[0], axis=1))),
           "stage_%s" % key: int(np.max(rep["stage"][k:]))}
    if rep["bx"] is not None:
        b = np.stack([rep["bx"], rep["by"]], 1)[i:]
        out["base_moved_%s_m" % key] = float(np.max(np.linalg.norm(b - b[0], axis=1)))
        out["base_turned_%s_rad" % key] = float(np.max(np.abs(rep["byaw"][i:] - rep["byaw"][i])))
    return out


def after_refusal(rep):
    """What moved after the first TASK_STATUS that said REFUSED (moved_since), and when that was."""
    k = int(np.nonzero(rep["goal_state"] == GOAL_REFUSED)[0][0])
    return dict(moved_since(rep, k, "after_refusal"), refused_at_s=float(rep["ts"][k]))


def while_unseen(rep):
    """A goal never seen: what moved from the first TASK_STATUS on (the robot waits at the start gate)."""
    return moved_since(rep, 0, "while_unseen")


def goal_lost(rep, hide):
    """The goal-lost rules with the marker hidden (GOAL valid = false from the hide on): when TASK_STATUS went STALE
    and LOST after the first hidden frame [s], how far the goal in use drifted while silent [m], the flange's top
    horizontal speed while lost after the hold ramp [m/s], how far the carry's stage clock ran then [s], and when the
    goal was FRESH again."""
    out = {}
    if rep["goal_t"] is None or rep["carry"] is None:
        return out
    c0 = rep["carry"][0]
    hid = np.nonzero((rep["goal_valid"] == 0) & (rep["goal_t"] >= c0 + hide["at_s"] - 0.5))[0]
    if not len(hid):
        return out
    t_hide = float(rep["goal_t"][hid[0]])
    out["hidden_at_s"] = t_hide
    ts, gs = rep["ts"], rep["goal_state"]
    after = ts >= t_hide
    stale = np.nonzero(after & (gs == GOAL_STALE))[0]
    lost = np.nonzero(after & (gs == GOAL_LOST))[0]
    if len(stale):
        out["stale_after_s"] = float(ts[stale[0]] - t_hide)
    if len(lost):
        t_lost = float(ts[lost[0]])
        out["lost_after_s"] = t_lost - t_hide
        fresh = np.nonzero((ts > t_lost) & (gs == GOAL_FRESH))[0]
        t_back = float(ts[fresh[0]]) if len(fresh) else float(ts[-1])
        out["fresh_again_after_s"] = t_back - t_hide if len(fresh) else None
        held = (ts >= t_lost + HOLD_RAMP_S) & (ts < t_back)
        if np.any(held):
            out["held_s"] = float(np.sum(np.diff(ts)[held[:-1]])) if len(ts) > 1 else 0.0
            out["max_speed_held_mps"] = float(np.max(np.hypot(rep["vx"][held], rep["vy"][held])))
            st = rep["stage_time"][held]
            out["stage_clock_ran_held_s"] = float(st.max() - st.min())
        silent = after & (ts < t_back) & (gs != GOAL_FRESH) & (gs != 0)
        if np.any(silent) and rep["gx"] is not None:
            g = np.stack([rep["gx"][silent], rep["gy"][silent]], 1)
            out["goal_drift_silent_m"] = float(np.max(np.linalg.norm(g - g[0], axis=1)))
    return out


def demos_of(csv_dir):
    out, i = [], 1
    while csvload.exists(os.path.join(csv_dir, "demo_%d_STATE.csv" % i)):
        st = load_csv(os.path.join(csv_dir, "demo_%d_STATE.csv" % i))
        out.append({"x": st["ee_pose_task_0"], "y": st["ee_pose_task_1"], "z": st["ee_pose_task_2"]})
        i += 1
    return out


def convex_hull(points):
    """Counter-clockwise hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, points)))
    if len(pts) <= 2:
        return pts
    cross = lambda o, a, b: (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def inside_region(hull, p, tol=REGION_TOL_M):
    """Whether p lies in the hull of the demonstrations' carry end points, grown by tol [m]."""
    if len(hull) < 3:
        return False
    for a, b in zip(hull, hull[1:] + hull[:1]):
        edge = np.array(b) - np.array(a)
        n = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)  # outward normal of a counter-clockwise hull
        if np.dot(np.array(p) - np.array(a), n) > tol:
            return False
    return True


def judge(r):
    """The issue's target for one test goal: (met, why). A goal expected not to be seen: not seen and nothing moved;
    expected to be refused: refused for that reason before the task began, nothing moved; inside the demonstrated
    region: completed, placed within 5 cm in 3-D, velocity MAE within 12.1 % of its reference (if recorded); beyond
    the region: measured only (None)."""
    moved = lambda key: max(r.get("moved_%s_m" % key, np.inf), r.get("base_moved_%s_m" % key, 0.0)) <= MOVE_TOL_M
    if r.get("expected_not_seen"):
        ok = not r.get("goal_seen", True) and r.get("stage_while_unseen", 1) == 0 and moved("while_unseen")
        return ok, "never seen, nothing moved" if ok else "expected never seen and still"
    if r.get("expected_refusal"):
        ok = (r.get("refused") and r.get("refusal_reason") == REASONS.get(r["expected_refusal"]["code"]) and
              r.get("refused_before_start") and r.get("stage_after_refusal", 1) == 0 and moved("after_refusal"))
        return ok, "refused as expected, nothing moved" if ok else "expected refused (%s) before the task, nothing moving" % (
            r["expected_refusal"]["reason"])
    if not r.get("inside_region"):
        return None, "beyond the demonstrated region"
    why = []
    if r.get("refused") or not r.get("goal_seen", True):
        why.append("refused or not seen")
    if not r.get("completed") or r.get("safe_stop"):
        why.append("not completed")
    if not (r.get("placing_error_3d_m") is not None and r["placing_error_3d_m"] <= PLACE_TOL_M):
        why.append("placed > 5 cm")
    if r.get("vel_mae_pct") is not None and not r["vel_mae_pct"] <= VEL_MAE_PCT:
        why.append("velocity MAE > 12.1 %")
    return not why, "; ".join(why) if why else "placed within 5 cm" + (
        ", velocity MAE within 12.1 %" if r.get("vel_mae_pct") is not None else "")


def fmt(v, p=3, scale=1.0):
    return "n/a" if v is None else ("%." + str(p) + "f") % (scale * v)


def target_cell(r):
    met = r.get("target_met")
    return ("met" if met else "MISSED" if met is not None else "measured") + ": " + r["target"]


def section(run, do_plots):
    """Returns (json, markdown lines); ({}, []) when the run has no goal set."""
    path = os.path.join(run, "run_status.json")
    status = json.load(open(path)) if os.path.exists(path) else []
    payloads = [p for p in status if p.get("goals")]
    if not payloads:
        return {}, []
    results, series = [], []
    for p in payloads:
        tag = "%gkg" % p["payload_kg"]
        csv_dir = os.path.join(run, "csv", tag)
        demos = demos_of(csv_dir)
        single = reproduction(csv_dir, "reproduction")
        start = np.array(p["goals"][0]["flange_start"])
        # The demonstration mean: the mean carry end point of the demonstrations (relative to their start).
        demo_ends = np.array([[d["x"][-1] - d["x"][0], d["y"][-1] - d["y"][0]] for d in demos]) if demos else None
        hull = convex_hull(demo_ends) if demo_ends is not None else []
        for e in p["goals"]:
            goal = np.array(e["jump"]["goal"] if "jump" in e else e["goal"])
            rep = reproduction(csv_dir, e["csv_stem"])
            ref = reference(csv_dir, e["reference_stem"]) if "reference_stem" in e else None
            res = {"payload_kg": p["payload_kg"], "index": e["index"], "goal": goal.tolist(),
                   "goal_offset": e["jump"]["goal_offset"] if "jump" in e else e["goal_offset"],
                   "initial_goal": e["goal"], "jump": e.get("jump"), "completed": bool(e.get("completed")), "safe_stop": bool(e.get("safe_stop"))}
            if rep is not None:
                end = np.array([rep["x"][-1], rep["y"][-1], rep["z"][-1]])
                res["placing_error_m"] = float(np.linalg.norm(end[:2] - goal[:2]))
                res["placing_height_error_m"] = float(end[2] - goal[2])
                res["task_time_s"] = rep["done_t"]
                res["carry_time_s"] = None if rep["carry"] is None else rep["carry"][1] - rep["carry"][0]
                refused = rep["goal_state"] is not None and bool(np.any(rep["goal_state"] == GOAL_REFUSED))
                res["refused"] = refused
                if refused:
                    k = int(rep["goal_reason"][np.nonzero(rep["goal_state"] == GOAL_REFUSED)[0][-1]])
                    res["refusal_reason"] = REASONS.get(k, str(k))
                res["vel_mae_pct"] = vel_mae_pct(rep, ref)
                res["placing_error_3d_m"] = float(np.linalg.norm(end - goal))
                res["refused_before_start"] = bool(e.get("refused_before_start"))
                res["goal_seen"] = bool(e.get("goal_seen", True))
                if refused:
                    res.update(after_refusal(rep))
                if not res["goal_seen"]:
                    res.update(while_unseen(rep))
                if "hide" in e:
                    res["hide"] = dict(e["hide"], **goal_lost(rep, e["hide"]))
            if "expected_refusal" in e:
                res["expected_refusal"] = e["expected_refusal"]
            if "expected_not_seen" in e:
                res["expected_not_seen"] = e["expected_not_seen"]
            if single is not None:
                send = np.array([single["x"][-1] - single["x"][0] + start[0], single["y"][-1] - single["y"][0] + start[1]])
                res["single_frame_placing_error_m"] = float(np.linalg.norm(send - goal[:2]))
                res["single_frame_vel_mae_pct"] = vel_mae_pct(single, ref)
            if demo_ends is not None:
                res["demo_mean_placing_error_m"] = float(np.linalg.norm(demo_ends.mean(0) + start[:2] - goal[:2]))
            if ref is None and "reference_skipped" in e:
                res["reference"] = "none: " + e["reference_skipped"]
            res["inside_region"] = bool(inside_region(hull, goal[:2] - start[:2]))
            res["target_met"], res["target"] = judge(res)
            results.append(res)
            series.append((tag, demos, rep, ref, single, goal, res))
    if do_plots:
        plot(run, series)
    lines = ["", "## Goals seen at run time (TP-GMM carry, perception in the loop)", "",
             "| goal | [dx, dy, dz] from the start [m] | refused (reason) | placing error TP-GMM [cm] | height / 3-D error [cm] | "
             "velocity MAE vs reference [%] | task / carry time [s] | single-frame GMR placing [cm] (MAE %) | "
             "demonstration mean placing [cm] | within 5 cm | target |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        name = "%d%s" % (r["index"], " (jump at %.0f s)" % r["jump"]["at_s"] if r.get("jump") else "")
        off = "[%.2f, %.2f, %.2f]" % tuple(r["goal_offset"])
        ref = "yes (%s)" % r["refusal_reason"] if r.get("refused") else "never seen" if not r.get("goal_seen", True) else "no"
        ok = r.get("placing_error_m") is not None and r["placing_error_m"] <= PLACE_TOL_M and not r.get("refused")
        if r.get("refused") or not r.get("goal_seen", True):  # the robot never carried there: nothing was placed
            lines.append("| %s | %s | %s | - | - | - | - | - | - | %s | %s |" % (
                name, off, ref, "refused" if r.get("refused") else "not seen", target_cell(r)))
            continue
        lines.append("| %s | %s | %s | %s | %s | %s | %s / %s | %s (%s) | %s | %s | %s |" % (
            name, off, ref, fmt(r.get("placing_error_m"), 1, 100),
            fmt(r.get("placing_height_error_m"), 1, 100) + " / " + fmt(r.get("placing_error_3d_m"), 1, 100),
            fmt(r.get("vel_mae_pct"), 1), fmt(r.get("task_time_s"), 1), fmt(r.get("carry_time_s"), 1),
            fmt(r.get("single_frame_placing_error_m"), 1, 100), fmt(r.get("single_frame_vel_mae_pct"), 1),
            fmt(r.get("demo_mean_placing_error_m"), 1, 100),
            "refused" if r.get("refused") else "not seen" if not r.get("goal_seen", True) else "yes" if ok else "no",
            target_cell(r)))
    for r in results:
        if r.get("refused") and "moved_after_refusal_m" in r:
            exp = r.get("expected_refusal")
            lines.append("- Goal %d refused (%s%s) at %.2f s, %s the task began; in the %.1f s observed after it the "
                         "flange moved %.1f mm, the base %s mm and %s rad, furthest stage %d." % (
                             r["index"], r["refusal_reason"],
                             "; expected: " + exp["reason"] if exp else "; not expected", r["refused_at_s"],
                             "before" if r.get("refused_before_start") else "after",
                             r["observed_after_refusal_s"], 1000 * r["moved_after_refusal_m"],
                             fmt(r.get("base_moved_after_refusal_m"), 1, 1000),
                             fmt(r.get("base_turned_after_refusal_rad"), 4), r["stage_after_refusal"]))
        elif r.get("expected_refusal") and r.get("goal_seen", True):
            lines.append("- Goal %d: expected to be refused (%s), and it was not." % (r["index"], r["expected_refusal"]["reason"]))
        if not r.get("goal_seen", True):
            exp = r.get("expected_not_seen")
            lines.append("- Goal %d never seen (%s); the robot waited %.1f s at the start gate: the flange moved %.1f mm, "
                         "the base %s mm and %s rad, furthest stage %d." % (
                             r["index"], "expected: " + exp["reason"] if exp else "NOT expected: the marker was in view",
                             r["observed_while_unseen_s"], 1000 * r["moved_while_unseen_m"],
                             fmt(r.get("base_moved_while_unseen_m"), 1, 1000),
                             fmt(r.get("base_turned_while_unseen_rad"), 4), r["stage_while_unseen"]))
        elif r.get("expected_not_seen"):
            lines.append("- Goal %d: expected not to be seen (%s), and it was seen." % (r["index"], r["expected_not_seen"]["reason"]))
        h = r.get("hide")
        if h:
            lines.append("- Goal %d: marker hidden for %g s at carry time %g s: STALE after %s s, LOST after %s s, "
                         "held %s s at <= %s m/s (stage clock ran %s s), goal in use drifted %s cm while silent, FRESH "
                         "again after %s s; placed %s cm (3-D) from the goal." % (
                             r["index"], h["for_s"], h["at_s"], fmt(h.get("stale_after_s"), 2),
                             fmt(h.get("lost_after_s"), 2), fmt(h.get("held_s"), 1), fmt(h.get("max_speed_held_mps"), 4),
                             fmt(h.get("stage_clock_ran_held_s"), 3), fmt(h.get("goal_drift_silent_m"), 1, 100),
                             fmt(h.get("fresh_again_after_s"), 2), fmt(r.get("placing_error_3d_m"), 1, 100)))
    lines += ["", "Placing error: the flange's final horizontal position against the goal (the jump's new goal when "
              "the marker moved); height error: its final height against the goal's. Velocity MAE: horizontal "
              "velocity on normalised carry time against a reference demonstration to the same goal (simulated "
              "demonstrator, evaluation only), % of its peak speed (paper: 12.1 %). Single-frame GMR: the run's "
              "normal reproduction (it cannot use the goal). Demonstration mean: the mean of the demonstrations' "
              "carry end points.", ""]
    judged = [r for r in results if r.get("target_met") is not None]
    lines.insert(3, "Targets (issue 13): %d of %d judged test goals met; %d beyond the demonstrated region measured "
                 "only." % (sum(bool(r["target_met"]) for r in judged), len(judged), len(results) - len(judged)))
    lines.insert(4, "")
    return {"goals": results, "goals_all_met": all(r["target_met"] for r in judged)}, lines


def plot(run, series):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figdir = os.path.join(run, "figures")
    os.makedirs(figdir, exist_ok=True)
    for tag in sorted({s[0] for s in series}):
        fig, ax = plt.subplots(figsize=(8, 7))
        items = [s for s in series if s[0] == tag]
        for k, d in enumerate(items[0][1]):
            ax.plot(d["x"], d["y"], color="0.7", lw=1.5, label="demonstrations" if k == 0 else None)
        single = items[0][4]
        if single is not None:
            ax.plot(single["x"], single["y"], color="0.35", ls=":", lw=1.5, label="single-frame GMR (normal reproduction)")
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for i, (_, _, rep, ref, _, goal, res) in enumerate(items):
            c = colors[i % len(colors)]
            lab = "goal %d" % res["index"]
            if res.get("jump"):  # the goal before the jump: a hollow star
                ax.plot(res["initial_goal"][0], res["initial_goal"][1], marker="*", ms=14, mfc="none", color=c, ls="none")
            carried = not res.get("refused") and res.get("goal_seen", True)
            ax.plot(goal[0], goal[1], marker="*", ms=14, color=c, ls="none",
                    label=lab + (" (refused)" if res.get("refused") else "") +
                    ("" if res.get("goal_seen", True) else " (never seen)") +
                    (" (jumped at %g s from the hollow star)" % res["jump"]["at_s"] if res.get("jump") else ""))
            ax.add_patch(plt.Circle((goal[0], goal[1]), PLACE_TOL_M, color=c, fill=False, ls="--", lw=0.8))
            if rep is not None and carried:
                ax.plot(rep["x"], rep["y"], color=c, lw=2,
                        label="%s TP-GMM: %s cm" % (lab, fmt(res.get("placing_error_m"), 1, 100)))
            if ref is not None:
                ax.plot(ref["x"], ref["y"], color=c, lw=1, ls="--", label="%s reference demonstration" % lab)
        ax.set_xlabel("x [m]"); ax.set_ylabel("y [m]"); ax.axis("equal"); ax.grid(alpha=.3)
        ax.set_title("Carrying to goals seen at run time, %s (dashed circles: 5 cm)" % tag)
        ax.legend(fontsize=7, loc="best")
        fig.tight_layout()
        fig.savefig(os.path.join(figdir, "goals_%s.png" % tag), dpi=100)
        plt.close(fig)
