#!/usr/bin/python3
"""Figures of the force-capability experiment (paper Fig. 4 and the configurations), from the CSVs that
cocarry-experiment writes. Usage: force_capability.py RUN_DIR"""
import csv
import glob
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]} if rows else {}


def main(run):
    report = json.load(open(os.path.join(run, "report.json")))
    limits = [40, 40, 40, 40, 16, 16, 16]
    payloads = sorted({r["payload_kg"] for r in report["payload_runs"] if r["payload_kg"] > 0})
    fig, axes = plt.subplots(len(payloads), 2, figsize=(12, 4 * len(payloads)), sharex=True, squeeze=False)
    for row, m in enumerate(payloads):
        for col, config in enumerate(["initial", "final"]):
            path = os.path.join(run, "torques_%s_%gkg.csv" % (config, m))
            if not os.path.exists(path):
                path = (glob.glob(os.path.join(run, "torques_%s_%s*kg.csv" % (config, ("%f" % m)[:3]))) or [None])[0]
            if not path:
                continue
            d = read(path)
            ax = axes[row][col]
            for j in range(7):
                ax.plot(d["t"], d["tau%d" % (j + 1)], label="joint %d" % (j + 1))
            for lim in (40, -40):
                ax.axhline(lim, color="k", ls="--", lw=0.8)
            ax.set_title("%s configuration, %g kg" % (config, m))
            ax.set_ylabel("joint torque [N m]")
            ax.grid(alpha=0.3)
            sat = [j + 1 for j in range(7) if any(d["sat%d" % (j + 1)])]
            if sat:
                ax.text(0.02, 0.05, "saturated: " + ", ".join("J%d" % j for j in sat), transform=ax.transAxes, color="r")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0][0].legend(ncol=4, fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "fig4_joint_torques.png"), dpi=110)

    pts = {}
    with open(os.path.join(run, "configurations.csv")) as f:
        for r in csv.DictReader(f):
            pts.setdefault(r["config"], []).append((float(r["x"]), float(r["y"]), float(r["z"])))
    fig, ax = plt.subplots(1, 2, figsize=(12, 5))
    for name, style in (("initial", "o-"), ("final", "s-")):
        p = pts.get(name, [])
        ax[0].plot([q[0] for q in p], [q[2] for q in p], style, label=name)
        ax[1].plot([q[0] for q in p], [q[1] for q in p], style, label=name)
    ax[0].set_xlabel("x [m]"); ax[0].set_ylabel("z [m]"); ax[0].set_title("side view (arm chain, task frame)")
    ax[1].set_xlabel("x [m]"); ax[1].set_ylabel("y [m]"); ax[1].set_title("top view")
    for a in ax:
        a.axis("equal"); a.grid(alpha=0.3); a.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(run, "configurations.png"), dpi=110)

    d = read(os.path.join(run, "reconfiguration.csv"))
    fig, ax = plt.subplots(1, 2, figsize=(12, 4))
    ax[0].plot(d["t"], d["sigma"], label="sigma"); ax[0].plot(d["t"], d["sigma1"], label="sigma1")
    ax[0].plot(d["t"], d["sigma2"], label="sigma2"); ax[0].legend(); ax[0].set_xlabel("time [s]")
    ax[1].plot(d["t"], d["drift_mm"]); ax[1].set_ylabel("max flange drift [mm]"); ax[1].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "reconfiguration.png"), dpi=110)


if __name__ == "__main__":
    main(sys.argv[1])
