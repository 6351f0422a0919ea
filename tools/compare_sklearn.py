#!/usr/bin/env python3
"""Compares cocarry-gmm's EM fit against scikit-learn's GaussianMixture on several data sets.

Usage: /usr/bin/python3 tools/compare_sklearn.py /path/to/cocarry-gmm

For every data set both fit the same K (full covariances, k-means init, tol=1e-3). scikit-learn uses
n_init=1, reg_covar=1e-6 (its defaults apart from tol); cocarry-gmm its defaults (3 restarts, reg_rel=1e-6
relative to each dimension's variance). The mean log-likelihood per sample [nats] of both models is
evaluated on the data in original units. Our model is scored twice: by our own `cocarry-gmm score` and, independently,
by scikit-learn's GaussianMixture.score_samples with the parameters read from our model file (weights_, means_,
covariances_, precisions_cholesky_ set; the model file is in original units). The two must agree within
SELF_TOLERANCE (our scorer is not allowed to flatter our fit), and the pass condition uses sklearn's evaluation:
ours (scored by sklearn) >= sklearn's own fit - 0.01 nats/sample on every data set. Prints a table; exit status 1 on
failure.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from sklearn.datasets import make_blobs
from sklearn.mixture import GaussianMixture

TOLERANCE = 0.01  # nats/sample
# Two evaluations of the same mixture on the same data differ only by rounding (log-sum-exp over K components of
# ~4000 samples in double precision: ~1e-13 per sample); 1e-9 nats/sample leaves room and no room for a wrong density.
SELF_TOLERANCE = 1e-9


def sklearn_from_model(path):
    """A fitted sklearn GaussianMixture holding exactly the parameters of a cocarry model file."""
    m = json.load(open(path))
    w = np.asarray(m["priors"], dtype=float)
    mu = np.asarray(m["means"], dtype=float)
    cov = np.asarray(m["covariances"], dtype=float)  # covariances[k][row][col], original units
    k, d = mu.shape
    assert w.shape == (k,) and cov.shape == (k, d, d), "model file shapes"
    gm = GaussianMixture(n_components=k, covariance_type="full")
    gm.weights_, gm.means_, gm.covariances_ = w, mu, cov
    # sklearn's convention: precision = P P^T with P = inv(L)^T, L = cholesky(covariance) (lower).
    prec = np.empty_like(cov)
    for c in range(k):
        lower = np.linalg.cholesky(cov[c])
        prec[c] = np.linalg.solve(lower, np.eye(d)).T
    gm.precisions_cholesky_ = prec
    gm.precisions_ = np.einsum("kij,klj->kil", prec, prec)
    return gm


def datasets():
    rng = np.random.RandomState(12345)
    out = []
    x, _ = make_blobs(n_samples=3000, n_features=2, centers=5, cluster_std=1.0, random_state=1)
    out.append(("blobs 3000x2", x, ["x", "y"], 5))
    x, _ = make_blobs(n_samples=4000, n_features=3, centers=6, cluster_std=1.5, random_state=2)
    x = x @ np.array([[0.6, -0.6, 0.1], [-0.4, 0.8, 0.3], [0.2, 0.1, 1.5]])
    out.append(("anisotropic 4000x3", x, ["a", "b", "c"], 6))
    # Lifting-like mixed units: z ~ 0.1 m, dz ~ 0.1 m/s, f_z ~ 10 N.
    n, demos = 300, 10
    s = np.tile(np.linspace(0, 1, n), demos)
    h = np.repeat(0.3 + 0.02 * rng.randn(demos), n)
    z = h * (10 * s**3 - 15 * s**4 + 6 * s**5) + 0.002 * rng.randn(n * demos)
    dz = h * (30 * s**2 - 60 * s**3 + 30 * s**4) / 3.0 + 0.005 * rng.randn(n * demos)
    f = 40.0 * (h - z) / 0.3 * (1 - s) + 0.5 * rng.randn(n * demos) + 10.0
    out.append(("mixed m/N 3000x3", np.column_stack([z, dz, f]), ["z", "dz", "f_z"], 10))
    x, _ = make_blobs(n_samples=4000, n_features=4, centers=12, cluster_std=2.5, random_state=3)
    x = x @ rng.randn(4, 4)
    out.append(("4000x4 K=12", x, ["a", "b", "c", "d"], 12))
    # Carrying-like: planar position (m) and velocity (m/s) along noisy demonstrations.
    n, demos = 500, 8
    s = np.tile(np.linspace(0, 1, n), demos)
    ex = np.repeat(2.0 + 0.1 * rng.randn(demos), n)
    ey = np.repeat(1.0 + 0.1 * rng.randn(demos), n)
    px = ex * s + 0.05 * np.sin(6.28 * s) + 0.003 * rng.randn(n * demos)
    py = ey * s * s + 0.003 * rng.randn(n * demos)
    vx = ex / 20.0 + 0.01 * rng.randn(n * demos)
    vy = 2 * ey * s / 20.0 + 0.01 * rng.randn(n * demos)
    out.append(("carry 4000x4 K=12", np.column_stack([px, py, vx, vy]), ["x", "y", "dx", "dy"], 12))
    return out


def run(cmd):
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.stderr.write(f"command failed ({res.returncode}): {' '.join(cmd)}\n{res.stderr}")
        sys.exit(1)
    return res.stdout


def main():
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    binary = sys.argv[1]
    failures = 0
    rows = []
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for name, x, cols, k in datasets():
            csv = os.path.join(tmp, "data.csv")
            np.savetxt(csv, x, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
            ours = {}
            for restarts in (3, 1):
                model = os.path.join(tmp, f"model{restarts}.json")
                t = time.perf_counter()
                run([binary, "fit", "--in", csv, "--k", str(k), "--seed", "0", "--restarts", str(restarts),
                     "--out", model])
                self_score = float(run([binary, "score", "--model", model, "--in", csv]))
                elapsed = time.perf_counter() - t
                by_sklearn = float(np.mean(sklearn_from_model(model).score_samples(x)))
                if not abs(self_score - by_sklearn) <= SELF_TOLERANCE:
                    failures += 1
                    print(f"FAIL {name} ({restarts} restarts): cocarry-gmm score says {self_score:.9f}, sklearn's "
                          f"score_samples on the same model file {by_sklearn:.9f} nats/sample "
                          f"(limit {SELF_TOLERANCE:g})")
                ours[restarts] = (by_sklearn, elapsed, self_score)
            t = time.perf_counter()
            gm = GaussianMixture(n_components=k, covariance_type="full", tol=1e-3, reg_covar=1e-6, n_init=1,
                                 init_params="kmeans", random_state=0).fit(x)
            sk_time = time.perf_counter() - t
            sk = gm.score(x)
            ok = ours[3][0] >= sk - TOLERANCE and abs(ours[3][0] - ours[3][2]) <= SELF_TOLERANCE
            failures += 0 if ok else 1
            rows.append((name, k, ours[3][0], ours[1][0], sk, ours[3][0] - sk, ours[3][1], sk_time,
                         "ok" if ok else "FAIL"))
    hdr = ("data set", "K", "ours (3 restarts)", "ours (1 restart)", "sklearn (n_init=1)", "diff",
           "ours s", "sklearn s", "")
    print("ours: our model files scored by sklearn's score_samples (equal to cocarry-gmm score within "
          f"{SELF_TOLERANCE:g}, checked)")
    print("{:<20} {:>3} {:>18} {:>17} {:>19} {:>8} {:>7} {:>9} {}".format(*hdr))
    for r in rows:
        print("{:<20} {:>3} {:>18.5f} {:>17.5f} {:>19.5f} {:>+8.4f} {:>7.3f} {:>9.3f} {}".format(*r))
    print(f"mean log-likelihood per sample [nats]; pass: ours >= sklearn - {TOLERANCE}; "
          f"total {time.perf_counter() - t_start:.1f} s")
    if failures:
        print(f"FAILED on {failures} data set(s)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
