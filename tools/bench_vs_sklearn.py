#!/usr/bin/env python3
"""Times scikit-learn's GaussianMixture fit and cocarry's EM fit (bench_learning) on the same data, in the same run.

Usage: /usr/bin/python3 tools/bench_vs_sklearn.py /path/to/bench_learning [repetitions]

Data: 4000 x 4 points from 12 anisotropic Gaussian blobs (written to a temporary CSV that bench_learning
reads through COCARRY_BENCH_FIT_CSV). Both fit K=12, full covariances, k-means init, tol=1e-3; compared
like with like: sklearn n_init=1 vs our 1 restart, sklearn n_init=3 vs our 3 restarts. Times are medians of
`repetitions` fits, wall and CPU (CPU: the process's, all threads; ours runs the E-step on one thread at this N).

scikit-learn runs in child processes with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE removed from the environment
(this machine's env notes set them for other tools; they slow numpy down), twice: with numpy's default BLAS
threads, and pinned to one thread (OPENBLAS_NUM_THREADS=OMP_NUM_THREADS=1), which is the like-for-like figure
against our single-threaded fit and the one robust to other load on the machine. The order is ours, sklearn,
ours again, and our figure is the median of the two runs, so that a load change during the run shows in both
columns. Mean log-likelihoods are printed for both (nats/sample on these data): the target is a speed-up at no
worse likelihood.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np


def data():
    from sklearn.datasets import make_blobs
    rng = np.random.RandomState(3)
    x, _ = make_blobs(n_samples=4000, n_features=4, centers=12, cluster_std=2.5, random_state=3)
    return x @ rng.randn(4, 4)


def sklearn_worker(csv, reps, n_init):
    """Child process: times sklearn on the CSV, prints one JSON line."""
    from sklearn.mixture import GaussianMixture
    x = np.loadtxt(csv, delimiter=",", skiprows=1)
    wall, cpu = [], []
    gm = None
    for r in range(reps):
        t, c = time.perf_counter(), time.process_time()
        gm = GaussianMixture(n_components=12, covariance_type="full", tol=1e-3, n_init=n_init,
                             init_params="kmeans", random_state=r).fit(x)
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    print(json.dumps({"wall": statistics.median(wall), "cpu": statistics.median(cpu), "iters": int(gm.n_iter_),
                      "ll": float(gm.score(x))}))
    return 0


def run_ours(bench, csv, reps):
    env = dict(os.environ, COCARRY_BENCH_FIT_CSV=csv)
    out = subprocess.run([bench, "--benchmark_filter=BM_FitGmm", "--benchmark_format=json",
                          f"--benchmark_repetitions={reps}", "--benchmark_report_aggregates_only=true"],
                         env=env, capture_output=True, text=True, check=True).stdout
    ours = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            restarts = int(b["run_name"].split("restarts:")[1].split("/")[0])
            scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b["time_unit"]]
            ours[restarts] = {"wall": b["real_time"] * scale, "cpu": b["cpu_time"] * scale,
                              "iters": b.get("em_iters", float("nan")), "ll": b.get("mean_ll", float("nan"))}
    return ours


def run_sklearn(csv, reps, n_init, one_thread):
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    if one_thread:
        env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--sklearn-worker", csv, str(reps), str(n_init)],
                         env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    if len(sys.argv) >= 2 and sys.argv[1] == "--sklearn-worker":
        return sklearn_worker(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
    if len(sys.argv) < 2:
        sys.stderr.write(__doc__)
        return 2
    bench = sys.argv[1]
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    print(f"load average at start: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        csv = os.path.join(tmp, "fit.csv")
        np.savetxt(csv, data(), delimiter=",", header="a,b,c,d", comments="", fmt="%.17g")
        first = run_ours(bench, csv, reps)
        sk = {(n, t): run_sklearn(csv, reps, n, t) for n in (1, 3) for t in (False, True)}
        second = run_ours(bench, csv, reps)
    print(f"load average at end:   {os.getloadavg()[0]:.2f}")
    print("iterations: 'sk it' is sklearn's n_iter_ (E-steps, the last one the converged check); 'our it' counts "
          "M-steps (our E-steps = it + 1); both stop at |change of mean log-likelihood| < tol = 1e-3 (sklearn's default)")
    print(f"{'variant':<34} {'sklearn wall':>12} {'sk CPU':>8} {'ours wall':>10} {'our CPU':>8} {'wall ratio':>10} "
          f"{'CPU ratio':>9} {'sk it':>5} {'our it':>6} {'sk ll':>8} {'our ll':>8}")
    for n_init in (1, 3):
        mine = {k: statistics.median([first[n_init][k], second[n_init][k]]) for k in ("wall", "cpu")}
        for one_thread in (False, True):
            s = sk[(n_init, one_thread)]
            name = f"4000x4 K=12, {n_init} init, sk {'1 thread' if one_thread else 'BLAS default'}"
            print(f"{name:<34} {s['wall'] * 1e3:>10.1f}ms {s['cpu'] * 1e3:>6.1f}ms {mine['wall'] * 1e3:>8.2f}ms "
                  f"{mine['cpu'] * 1e3:>6.2f}ms {s['wall'] / mine['wall']:>9.1f}x {s['cpu'] / mine['cpu']:>8.1f}x "
                  f"{s['iters']:>5} {first[n_init]['iters']:>6.0f} {s['ll']:>8.4f} {first[n_init]['ll']:>8.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
