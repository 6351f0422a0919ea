#!/usr/bin/env python3
"""Times scikit-learn's GaussianMixture fit and cocarry's EM fit (bench_learning) on the same data.

Usage: /usr/bin/python3 tools/bench_vs_sklearn.py /path/to/bench_learning [repetitions]

Data: 4000 x 4 points from 12 anisotropic Gaussian blobs (written to a temporary CSV that bench_learning
reads through COCARRY_BENCH_FIT_CSV). Both fit K=12, full covariances, k-means init, tol=1e-3; compared
like with like: sklearn n_init=1 vs our 1 restart, sklearn n_init=3 vs our 3 restarts. Times are medians.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from sklearn.datasets import make_blobs
from sklearn.mixture import GaussianMixture


def main():
    if len(sys.argv) < 2:
        sys.stderr.write(__doc__)
        return 2
    bench = sys.argv[1]
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 7
    rng = np.random.RandomState(3)
    x, _ = make_blobs(n_samples=4000, n_features=4, centers=12, cluster_std=2.5, random_state=3)
    x = x @ rng.randn(4, 4)
    with tempfile.TemporaryDirectory() as tmp:
        csv = os.path.join(tmp, "fit.csv")
        np.savetxt(csv, x, delimiter=",", header="a,b,c,d", comments="", fmt="%.17g")
        env = dict(os.environ, COCARRY_BENCH_FIT_CSV=csv)
        out = subprocess.run([bench, "--benchmark_filter=BM_FitGmm", "--benchmark_format=json",
                              f"--benchmark_repetitions={reps}", "--benchmark_report_aggregates_only=true"],
                             env=env, capture_output=True, text=True, check=True).stdout
    ours = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            restarts = int(b["run_name"].split("restarts:")[1].split("/")[0])
            scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b["time_unit"]]
            ours[restarts] = (b["real_time"] * scale, b.get("em_iters", float("nan")))
    print(f"{'variant':<28} {'sklearn [ms]':>12} {'ours [ms]':>10} {'speed-up':>9} {'sk iters':>8} {'our iters':>9}")
    for n_init in (1, 3):
        times = []
        for r in range(reps):
            t = time.perf_counter()
            gm = GaussianMixture(n_components=12, covariance_type="full", tol=1e-3, n_init=n_init,
                                 init_params="kmeans", random_state=r).fit(x)
            times.append(time.perf_counter() - t)
        sk = statistics.median(times)
        mine, iters = ours[n_init]
        print(f"{f'4000x4 K=12, {n_init} init(s)':<28} {sk * 1e3:>12.1f} {mine * 1e3:>10.2f} {sk / mine:>8.1f}x "
              f"{gm.n_iter_:>8} {iters:>9.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
