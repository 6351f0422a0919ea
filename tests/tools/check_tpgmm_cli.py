#!/usr/bin/env python3
"""cocarry-gmm tp-fit / tp-regress on CSV: five synthetic minimum-jerk carries from (0, 0) to goals +-20 cm around
(0.9, -1.35) m (as tests/learning/test_tpgmm.cpp), then the velocity field under the frames of an undemonstrated
goal, against that goal's own minimum-jerk profile along its path. The library's test measures 2.7-4.1 % MAE
(relative to the peak speed) for such goals; the bound is the paper's 12.1 %. Also: a missing frames file exits 2."""
import csv, math, os, subprocess, sys, tempfile

gmm = sys.argv[1]
goals = [(0.9, -1.35), (0.7, -1.15), (1.1, -1.15), (0.7, -1.55), (1.1, -1.55)]
T, N = 4.0, 201


def profile(gx, gy):
    for i in range(N):
        t = i / (N - 1)
        phi = 10 * t**3 - 15 * t**4 + 6 * t**5
        dphi = (30 * t * t - 60 * t**3 + 30 * t**4) / T
        yield phi * gx, phi * gy, dphi * gx, dphi * gy


with tempfile.TemporaryDirectory() as d:
    demos, frames, model = (os.path.join(d, n) for n in ("demos.csv", "frames.csv", "tp.json"))
    with open(demos, "w") as f, open(frames, "w") as g:
        f.write("demo,x,y,dx,dy\n")
        g.write("demo,frame,x,y,heading\n")
        for k, (gx, gy) in enumerate(goals):
            for row in profile(gx, gy):
                f.write("%d,%.17g,%.17g,%.17g,%.17g\n" % ((k,) + row))
            g.write("%d,0,0,0,0\n%d,1,%.17g,%.17g,%.17g\n" % (k, k, gx, gy, math.atan2(gy, gx)))
    subprocess.run([gmm, "tp-fit", "--in", demos, "--frames", frames, "--k", "6", "--seed", "11", "--out", model],
                   check=True)
    worst = 0.0
    for gx, gy in [(1.0, -1.25), (0.8, -1.45)]:
        ref = list(profile(gx, gy))
        query = os.path.join(d, "q.csv")
        with open(query, "w") as f:
            f.write("x,y\n")
            for r in ref:
                f.write("%.17g,%.17g\n" % r[:2])
        out = subprocess.run([gmm, "tp-regress", "--model", model, "--frames",
                              "0,0,0;%.17g,%.17g,%.17g" % (gx, gy, math.atan2(gy, gx)), "--in", query,
                              "--inputs", "x,y", "--outputs", "dx,dy"], check=True, capture_output=True, text=True)
        rows = list(csv.DictReader(out.stdout.splitlines()))
        peak = max(math.hypot(r[2], r[3]) for r in ref)
        mae = sum(math.hypot(float(o["dx"]) - r[2], float(o["dy"]) - r[3]) for o, r in zip(rows, ref)) / N / peak
        print("goal (%.2f, %.2f): velocity field MAE %.2f %%" % (gx, gy, 100 * mae))
        worst = max(worst, mae)
    bad = subprocess.run([gmm, "tp-fit", "--in", demos, "--frames", os.path.join(d, "missing.csv"), "--k", "6",
                          "--out", model], capture_output=True, text=True)
    print("missing frames file: exit %d: %s" % (bad.returncode, bad.stderr.strip()))
    sys.exit(0 if worst < 0.121 and bad.returncode == 2 else 1)
