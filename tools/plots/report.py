#!/usr/bin/python3
"""Report of a cocarry-run folder: metrics of each payload's reproduction beside the paper's numbers, as Markdown
and JSON, and the figures equivalent to the paper's Figs. 6-11. Reads only what the tools export (CSV of the logs,
the learner's models and segments). Exit status: 0 all targets met, 3 some missed, 1 error.

Usage: report.py RUN_DIR [--no-plots]"""
import csv
import json
import math
import os
import sys

import numpy as np

import csvload

PAPER = {
    "lift_height_m": {1: 0.16, 3: 0.16, 5: 0.156},
    "dx_m": {1: 0.9, 3: 0.9, 5: 0.848},
    "dy_m": {1: -1.26, 3: -1.31, 5: None},
    "force_mae_worst_N": 2.84, "force_mae_worst_pct": 8.35,
    "vel_mae_worst_cm_s": 0.57, "vel_mae_worst_pct": 12.1,
    "support_force_N": {1: 4.92, 3: 12.32, 5: 18.39},
}
TARGET = {"lift_tol_m": 0.01, "xy_tol_m": 0.05, "force_pct": 8.35, "vel_pct": 12.1}
N_PHASE = 200


load_csv = csvload.load_numeric  # the reports' one loader (csvload.py)


def read_segments(path):
    segs = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            segs[os.path.splitext(os.path.basename(r["source"]))[0]] = {
                "lift": (float(r["lift_start"]), float(r["lift_end"])),
                "carry": (float(r["carry_start"]), float(r["carry_end"])),
                "lower": (float(r["lower_start"]), float(r["lower_end"]))}
    return segs


def phase_resample(t, y, t0, t1, n=N_PHASE):
    """y on a normalised stage time grid [0, 1] (n points)."""
    tau = np.linspace(0, 1, n)
    return np.interp(t0 + tau * (t1 - t0), t, y)


def demo_data(csv_dir, i):
    st = load_csv(os.path.join(csv_dir, "demo_%d_STATE.csv" % i))
    ft = load_csv(os.path.join(csv_dir, "demo_%d_DEMO_HANDLE_FT.csv" % i))
    t = st["utime"] * 1e-6
    t0 = t[0]
    d = {"t": t - t0, "x": st["ee_pose_task_0"], "y": st["ee_pose_task_1"], "z": st["ee_pose_task_2"],
         "tf": ft["utime"] * 1e-6 - t0, "fz": ft["force_2"]}
    dt = np.gradient(d["t"])
    dt[dt <= 0] = 1e-3
    k = 25  # 25 ms moving average of the finite-difference velocity
    for a in "xyz":
        v = np.gradient(d[a]) / dt
        d["v" + a] = np.convolve(v, np.ones(k) / k, mode="same")
    return d


def repro_data(csv_dir):
    st = load_csv(os.path.join(csv_dir, "reproduction_STATE.csv"))
    ts = load_csv(os.path.join(csv_dir, "reproduction_TASK_STATUS.csv"))
    t0 = st["utime"][0] * 1e-6
    r = {"t": st["utime"] * 1e-6 - t0, "x": st["ee_pose_task_0"], "y": st["ee_pose_task_1"], "z": st["ee_pose_task_2"],
         "ts": ts["utime"] * 1e-6 - t0, "stage": ts["stage"], "f": ts["support_force"],
         "vx": ts["ee_velocity_0"], "vy": ts["ee_velocity_1"], "vz": ts["ee_velocity_2"], "faulted": ts["faulted"],
         "tau": np.stack([st["tau_measured_%d" % j] for j in range(7)], 1),
         "tau_limit": np.stack([st["tau_limit_%d" % j] for j in range(7)], 1)}
    stages = {}
    for s, name in ((1, "lift"), (2, "carry"), (3, "lower")):
        idx = np.nonzero(r["stage"] == s)[0]
        if len(idx):
            stages[name] = (r["ts"][idx[0]], r["ts"][idx[-1]])
    r["stages"] = stages
    return r


def at(t, y, when):
    return float(np.interp(when, t, y))


def scenario_targets(run):
    """Lift height, carry displacement and placing height (from the start height) of this run's scenario (the run
    folder keeps the effective scenario)."""
    import yaml  # Debian's python3-yaml (a dependency of python3-matplotlib's stack)
    full = yaml.safe_load(open(os.path.join(run, "scenario.yaml")))
    sc = full["script"]
    goals = (full.get("experiment") or {}).get("demonstration_goals") or []
    if goals:  # demonstrations to several goals: the single-frame model learns their mean displacement
        return (float(sc["lift_height"]), float(np.mean([g[0] for g in goals])), float(np.mean([g[1] for g in goals])),
                float(np.mean([g[2] for g in goals])))
    return float(sc["lift_height"]), float(sc["carry_dx"]), float(sc["carry_dy"]), float(sc.get("place_dz", 0.0))


def payload_report(run, tag, mass):
    csv_dir = os.path.join(run, "csv", tag)
    segs = read_segments(os.path.join(run, "models", tag, "segments.csv"))
    demos = []
    i = 1
    while csvload.exists(os.path.join(csv_dir, "demo_%d_STATE.csv" % i)):
        d = demo_data(csv_dir, i)
        d["seg"] = segs["demo_%d" % i]
        demos.append(d)
        i += 1
    if not csvload.exists(os.path.join(csv_dir, "reproduction_STATE.csv")):
        # cocarry-run --goals --no-single-frame: no normal reproduction, so no IV-C figures and no targets.
        return {"payload_kg": mass, "demonstrations": len(demos), "reproduction_skipped": True, "targets": {},
                "stages_reached": [], "safe_stop": False}
    rep = repro_data(csv_dir)
    res = {"payload_kg": mass, "demonstrations": len(demos), "stages_reached": sorted(rep["stages"].keys())}
    st = rep["stages"]
    # Displacements of the reproduction, measured on the flange.
    z0 = rep["z"][0]
    if "lift" in st:
        res["lift_height_m"] = at(rep["t"], rep["z"], st["lift"][1]) - z0
    if "carry" in st:
        c0, c1 = st["carry"]
        res["dx_m"] = at(rep["t"], rep["x"], c1) - at(rep["t"], rep["x"], c0)
        res["dy_m"] = at(rep["t"], rep["y"], c1) - at(rep["t"], rep["y"], c0)
    if "lower" in st:
        res["lower_height_m"] = at(rep["t"], rep["z"], st["lower"][0]) - at(rep["t"], rep["z"], st["lower"][1])
        res["place_height_m"] = float(at(rep["t"], rep["z"], st["lower"][1]) - z0)  # where it was put down
    # Demonstrations' own displacements (what was taught).
    res["demo_lift_height_m"] = float(np.mean([at(d["t"], d["z"], d["seg"]["lift"][1]) - d["z"][0] for d in demos]))
    res["demo_dx_m"] = float(np.mean([at(d["t"], d["x"], d["seg"]["carry"][1]) - at(d["t"], d["x"], d["seg"]["carry"][0]) for d in demos]))
    res["demo_dy_m"] = float(np.mean([at(d["t"], d["y"], d["seg"]["carry"][1]) - at(d["t"], d["y"], d["seg"]["carry"][0]) for d in demos]))
    # Force: reproduced learned demonstrator force vs the demonstrations' mean, on normalised stage time.
    for name in ("lift", "lower"):
        if name not in st:
            continue
        mean_demo = np.mean([phase_resample(d["tf"], d["fz"], *d["seg"][name]) for d in demos], 0)
        repro = phase_resample(rep["ts"], rep["f"], *st[name])
        mae = float(np.mean(np.abs(repro - mean_demo)))
        fmax = float(np.max(np.abs(mean_demo)))
        res[name + "_force_mae_N"] = mae
        res[name + "_force_mae_pct"] = 100 * mae / fmax
        res[name + "_force_max_N"] = fmax
        res["_" + name + "_force_profiles"] = (mean_demo, repro)
    if "lift" in st:
        l0, l1 = st["lift"]
        mask = (rep["ts"] >= l1 - 0.1 * (l1 - l0)) & (rep["ts"] <= l1)
        res["support_force_N"] = float(np.mean(rep["f"][mask])) if mask.any() else float("nan")
        res["demo_support_force_N"] = float(np.mean([np.mean(d["fz"][(d["tf"] >= d["seg"]["carry"][0]) & (d["tf"] <= d["seg"]["carry"][1])]) for d in demos]))
    if "carry" in st:
        def speed_profile(t, vx, vy, t0, t1):
            return np.stack([phase_resample(t, vx, t0, t1), phase_resample(t, vy, t0, t1)], 1)
        mean_demo = np.mean([speed_profile(d["t"], d["vx"], d["vy"], *d["seg"]["carry"]) for d in demos], 0)
        repro = speed_profile(rep["ts"], rep["vx"], rep["vy"], *st["carry"])
        err = np.linalg.norm(repro - mean_demo, axis=1)
        vmax = float(np.max(np.linalg.norm(mean_demo, axis=1)))
        res["vel_mae_m_s"] = float(np.mean(err))
        res["vel_mae_pct"] = 100 * float(np.mean(err)) / vmax
        res["vel_max_m_s"] = vmax
        res["_vel_profiles"] = (mean_demo, repro)
    margin = rep["tau_limit"] - np.abs(rep["tau"])
    j = int(np.argmin(np.min(margin, 0)))
    res["torque_margin_Nm"] = float(np.min(margin))
    res["torque_margin_joint"] = j + 1
    res["safe_stop"] = bool(np.any(rep["faulted"] > 0))
    # Targets.
    tg = {}
    h, dx, dy, dz = scenario_targets(run)
    res["target_lift_m"], res["target_dx_m"], res["target_dy_m"], res["target_place_m"] = h, dx, dy, dz
    if "place_height_m" in res:
        res["place_height_error_m"] = res["place_height_m"] - dz
    tg["lift_within_1cm"] = abs(res.get("lift_height_m", -1) - h) <= TARGET["lift_tol_m"]
    tg["x_within_5cm"] = abs(res.get("dx_m", 99) - dx) <= TARGET["xy_tol_m"]
    tg["y_within_5cm"] = abs(res.get("dy_m", 99) - dy) <= TARGET["xy_tol_m"]
    fp = [res.get(n + "_force_mae_pct", 1e9) for n in ("lift", "lower")]
    tg["force_mae_le_8.35pct"] = max(fp) <= TARGET["force_pct"]
    tg["vel_mae_le_12.1pct"] = res.get("vel_mae_pct", 1e9) <= TARGET["vel_pct"]
    # Not the paper's: the object put down at the scenario's placing height (the pick-up height + place_dz), within the
    # lift's 1 cm (until session 19 the 4 and 5 kg lowerings stood 5 cm above it until their time-out).
    tg["placed_within_1cm"] = bool(abs(res.get("place_height_error_m", 99)) <= TARGET["lift_tol_m"])
    res["targets"] = tg
    res["_demos"], res["_repro"] = demos, rep
    return res


def fmt(v, p=3):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else ("%.*f" % (p, v))


def plots(run, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse
    figdir = os.path.join(run, "figures")
    os.makedirs(figdir, exist_ok=True)
    for r in results:
        if r.get("reproduction_skipped"):
            continue
        tag = "%gkg" % r["payload_kg"]
        demos, rep = r["_demos"], r["_repro"]
        # Fig. 6: demonstrations.
        fig, ax = plt.subplots(1, 3, figsize=(16, 4.5))
        for k, d in enumerate(demos):
            ax[0].plot(d["x"], d["y"], label="demo %d" % (k + 1))
            ax[1].plot(d["t"], d["z"])
            ax[2].plot(d["tf"], d["fz"])
        ax[0].set_xlabel("x [m]"); ax[0].set_ylabel("y [m]"); ax[0].axis("equal"); ax[0].legend(); ax[0].set_title("flange path (top view)")
        ax[1].set_xlabel("t [s]"); ax[1].set_ylabel("z [m]"); ax[1].set_title("height")
        ax[2].set_xlabel("t [s]"); ax[2].set_ylabel("demonstrator force z [N]"); ax[2].set_title("demonstrator force")
        for a in ax: a.grid(alpha=.3)
        fig.suptitle("Demonstrations, %s (Fig. 6)" % tag); fig.tight_layout(); fig.savefig(os.path.join(figdir, "fig6_demonstrations_%s.png" % tag), dpi=100); plt.close(fig)
        # Fig. 7-8: learned GMMs.
        fig, ax = plt.subplots(1, 3, figsize=(16, 4.5))
        for a, stage, (i, j) in ((ax[0], "lift", (0, 2)), (ax[1], "carry", (0, 1)), (ax[2], "lower", (0, 2))):
            path = os.path.join(run, "models", tag, stage + ".json")
            if not os.path.exists(path):
                continue
            m = json.load(open(path))
            mu = np.array(m["means"]); cov = np.array(m["covariances"]); pri = np.array(m["priors"])
            for k in range(len(pri)):
                c = cov[k][np.ix_([i, j], [i, j])]
                w, v = np.linalg.eigh(c)
                ang = math.degrees(math.atan2(v[1, 1], v[0, 1]))
                a.add_patch(Ellipse((mu[k, i], mu[k, j]), 4 * math.sqrt(w[1]), 4 * math.sqrt(w[0]), angle=ang, alpha=0.25 + 0.6 * pri[k] / pri.max(), color="C1"))
                a.plot(mu[k, i], mu[k, j], "k.")
            for d in demos:
                s0, s1 = d["seg"][stage]
                if stage == "carry":
                    msk = (d["t"] >= s0) & (d["t"] <= s1); a.plot(d["x"][msk], d["y"][msk], lw=0.6)
                else:
                    msk = (d["tf"] >= s0) & (d["tf"] <= s1); zf = np.interp(d["tf"][msk], d["t"], d["z"]); a.plot(zf, d["fz"][msk], lw=0.6)
            names = m.get("dim_names", [])
            a.set_xlabel(names[i] if names else "dim %d" % i); a.set_ylabel(names[j] if names else "dim %d" % j)
            a.set_title("%s: %d components (2 sigma; shade = weight)" % (stage, len(pri))); a.grid(alpha=.3); a.autoscale()
        fig.suptitle("Learned GMMs, %s (Figs. 7-8)" % tag); fig.tight_layout(); fig.savefig(os.path.join(figdir, "fig7_gmms_%s.png" % tag), dpi=100); plt.close(fig)
        # Fig. 9: reproduced trajectory against the demonstrations.
        fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
        for d in demos:
            ax[0].plot(d["x"], d["y"], color="0.7"); ax[1].plot(d["t"], d["z"], color="0.7")
        ax[0].plot(rep["x"], rep["y"], "C3", lw=2, label="reproduction"); ax[1].plot(rep["t"], rep["z"], "C3", lw=2)
        ax[0].axis("equal"); ax[0].legend(); ax[0].set_xlabel("x [m]"); ax[0].set_ylabel("y [m]")
        ax[1].set_xlabel("t [s]"); ax[1].set_ylabel("z [m]")
        for a in ax: a.grid(alpha=.3)
        fig.suptitle("Reproduction vs demonstrations (grey), %s (Fig. 9)" % tag); fig.tight_layout(); fig.savefig(os.path.join(figdir, "fig9_reproduction_%s.png" % tag), dpi=100); plt.close(fig)
        # Fig. 10: reproduced force.
        fig, ax = plt.subplots(1, 2, figsize=(12, 4))
        for a, name in zip(ax, ("lift", "lower")):
            if "_" + name + "_force_profiles" in r:
                md, rp = r["_" + name + "_force_profiles"]
                tau = np.linspace(0, 1, len(md))
                a.plot(tau, md, "k", label="demonstrations' mean"); a.plot(tau, rp, "C3", label="reproduced f_s")
                a.set_title("%s: MAE %.2f N (%.1f %%)" % (name, r[name + "_force_mae_N"], r[name + "_force_mae_pct"]))
            a.set_xlabel("normalised stage time"); a.set_ylabel("demonstrator force z [N]"); a.legend(); a.grid(alpha=.3)
        fig.suptitle("Reproduced demonstrator force, %s (Fig. 10)" % tag); fig.tight_layout(); fig.savefig(os.path.join(figdir, "fig10_force_%s.png" % tag), dpi=100); plt.close(fig)
        # Fig. 11: position-velocity profiles.
        fig, ax = plt.subplots(1, 2, figsize=(12, 4))
        if "_vel_profiles" in r:
            md, rp = r["_vel_profiles"]
            tau = np.linspace(0, 1, len(md))
            ax[0].plot(tau, np.linalg.norm(md, axis=1), "k", label="demonstrations' mean"); ax[0].plot(tau, np.linalg.norm(rp, axis=1), "C3", label="reproduction")
            ax[0].set_title("carry speed: MAE %.2f cm/s (%.1f %%)" % (100 * r["vel_mae_m_s"], r["vel_mae_pct"]))
            ax[0].set_xlabel("normalised stage time"); ax[0].set_ylabel("horizontal speed [m/s]"); ax[0].legend()
        for d in demos:
            s0, s1 = d["seg"]["carry"]; msk = (d["t"] >= s0) & (d["t"] <= s1)
            p = np.hypot(d["x"][msk] - d["x"][msk][0], d["y"][msk] - d["y"][msk][0]); ax[1].plot(p, np.hypot(d["vx"][msk], d["vy"][msk]), color="0.7")
        if "carry" in rep["stages"]:
            c0, c1 = rep["stages"]["carry"]; msk = (rep["ts"] >= c0) & (rep["ts"] <= c1)
            xs = np.interp(rep["ts"][msk], rep["t"], rep["x"]); ys = np.interp(rep["ts"][msk], rep["t"], rep["y"])
            ax[1].plot(np.hypot(xs - xs[0], ys - ys[0]), np.hypot(rep["vx"][msk], rep["vy"][msk]), "C3", lw=2)
        ax[1].set_xlabel("distance along the carry [m]"); ax[1].set_ylabel("speed [m/s]"); ax[1].set_title("position-velocity")
        for a in ax: a.grid(alpha=.3)
        fig.suptitle("Position-velocity profiles, %s (Fig. 11)" % tag); fig.tight_layout(); fig.savefig(os.path.join(figdir, "fig11_velocity_%s.png" % tag), dpi=100); plt.close(fig)


def in_child(fn, *args):
    """Starts fn(*args) in a forked child process; returns a join() that waits for it and raises if it failed."""
    import multiprocessing
    child = multiprocessing.get_context("fork").Process(target=fn, args=args)
    child.start()

    def join():
        child.join()
        if child.exitcode != 0:
            raise RuntimeError("%s failed in its child process (exit code %s; its message is above)" %
                               (fn.__name__, child.exitcode))
    return join


def main():
    run = sys.argv[1]
    do_plots = "--no-plots" not in sys.argv
    tags = sorted(os.listdir(os.path.join(run, "csv")), key=lambda s: float(s[:-2]))
    results = [payload_report(run, tag, float(tag[:-2])) for tag in tags]
    # The payloads' figures are drawn in a child process, on the other core, while this one measures and draws the
    # partner and goal sections (the report is the end of the main job, when nothing else runs).
    join_plots = in_child(plots, run, results) if do_plots else (lambda: None)
    clean = [{k: v for k, v in r.items() if not k.startswith("_")} for r in results]
    all_met = all(all(r["targets"].values()) for r in clean)
    # The partner suite's section (cocarry-run --partner): measured, not (yet) a target of the exit status.
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, here)
    import partner_report
    partner_json, partner_lines = partner_report.section(run, do_plots, os.path.dirname(os.path.dirname(here)))
    out = {"payloads": clean, "paper": PAPER, "targets": TARGET, "all_targets_met": all_met}
    if partner_json:
        out["partner"] = partner_json
    # The goals section (cocarry-run --goals): its targets decide the exit status of a goal run.
    import goals_report
    goals_json, goals_lines = goals_report.section(run, do_plots)
    if goals_json:
        out.update(goals_json)
        # A goal run's demonstrations go to several goals: its normal reproduction is the single-frame comparison,
        # whose IV-C targets (the demonstrations' one carry) do not apply; the goals' targets decide instead.
        goal_payloads = {g["payload_kg"] for g in goals_json["goals"]}
        for r in clean:
            if r["payload_kg"] in goal_payloads:
                r["targets_apply"] = False
        all_met = all(all(r["targets"].values()) for r in clean if r.get("targets_apply", True)) and \
            goals_json["goals_all_met"]
        out["all_targets_met"] = all_met
    join_plots()
    json.dump(out, open(os.path.join(run, "report.json"), "w"), indent=2, default=float)
    lines = ["# cocarry reproduction report (paper experiment IV-C, simulated)", "",
             "| payload | lift [cm] (paper) | dx [m] (paper) | dy [m] (paper) | force MAE lift / lower [N] (%) | vel MAE [cm/s] (%) | support force [N] (paper) | min torque margin [N m] (joint) | targets |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in clean:
        if r.get("reproduction_skipped"):
            lines.append("| %s kg | no normal reproduction (--no-single-frame) | | | | | | | - |" % ("%g" % r["payload_kg"]))
            continue
        m = int(round(r["payload_kg"])) if abs(r["payload_kg"] - round(r["payload_kg"])) < 1e-9 else r["payload_kg"]
        p = lambda key: PAPER[key].get(m) if isinstance(PAPER[key], dict) else None
        lines.append("| %s kg | %s (%s) | %s (%s) | %s (%s) | %s / %s (%s / %s) | %s (%s) | %s (%s) | %s (J%d) | %s |" % (
            "%g" % r["payload_kg"], fmt(100 * r.get("lift_height_m", float("nan")), 1), fmt(100 * p("lift_height_m"), 1) if p("lift_height_m") else "n/a",
            fmt(r.get("dx_m")), fmt(p("dx_m")) if p("dx_m") else "n/a", fmt(r.get("dy_m")), fmt(p("dy_m")) if p("dy_m") else "n/a",
            fmt(r.get("lift_force_mae_N"), 2), fmt(r.get("lower_force_mae_N"), 2), fmt(r.get("lift_force_mae_pct"), 1), fmt(r.get("lower_force_mae_pct"), 1),
            fmt(100 * r.get("vel_mae_m_s", float("nan")), 2), fmt(r.get("vel_mae_pct"), 1),
            fmt(r.get("support_force_N"), 2), fmt(p("support_force_N"), 2) if p("support_force_N") else "n/a",
            fmt(r["torque_margin_Nm"], 1), r["torque_margin_joint"],
            ("all met" if all(r["targets"].values()) else "missed: " + ", ".join(k for k, v in r["targets"].items() if not v)) +
            ("" if r.get("targets_apply", True) else " (not judged: the goal run's single-frame comparison)")))
    lines += ["", "Paper worst cases: force MAE 2.84 N (8.35 %), velocity MAE 0.57 cm/s (12.1 %).",
              "Targets: lift within 1 cm of the scenario's height (paper: 16 cm); x and y within 5 cm of its carry displacement (paper: (0.9, -1.35) m); force MAE <= 8.35 %; velocity MAE <= 12.1 %; and (not the paper's) the object put down within 1 cm of the scenario's placing height.",
              "Force MAE: the learned demonstrator force applied in the reproduction against the demonstrations' mean, on normalised stage time, in % of the mean's maximum. "
              "Velocity MAE: horizontal velocity of the reproduction against the demonstrations' mean, normalised carry time, in % of the mean's maximum speed."]
    placed = ["%g kg %s mm" % (r["payload_kg"], fmt(1000 * r["place_height_error_m"], 1)) for r in clean if "place_height_error_m" in r]
    if placed:
        lines.append("Put down (the flange's height at the lowering's end against the scenario's placing height): " + ", ".join(placed) + ".")
    lines.append("")
    for r in clean:
        if r.get("reproduction_skipped"):
            continue
        lines.append("- %g kg: demonstrations lifted %.1f cm and moved (%.3f, %.3f) m; stages reached: %s%s." % (
            r["payload_kg"], 100 * r["demo_lift_height_m"], r["demo_dx_m"], r["demo_dy_m"], ", ".join(r["stages_reached"]),
            "; ended in a SAFE STOP" if r["safe_stop"] else ""))
    lines += partner_lines
    lines += goals_lines
    open(os.path.join(run, "report.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0 if all_met else 3


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as e:  # a clear one-line reason, non-zero status
        print("report.py: %s: %s" % (type(e).__name__, e), file=sys.stderr)
        sys.exit(1)
