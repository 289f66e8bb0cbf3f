#!/usr/bin/env python3
"""Speed of `erhu modes` against SciPy's eigsh (ARPACK, shift-invert) on the same matrices.

Both solve K x = lambda M x for every mode below --max-freq on the exported paper mesh, in
one run on one machine. The residual measure is the same for both:
    ||K x - lambda M x|| / (||K x|| + |lambda| ||M x||).

`--tol` is passed to `erhu modes` (the relative residual each of its modes must reach); the
comparison counts only when erhu's residuals are no worse than SciPy's, max and median, which
the last line reports. SciPy's eigsh runs at its default (tol=0: machine precision on the
shift-inverted Ritz residual).

Usage: scripts/bench_eigsh.py [--max-freq 20000] [--mesh paper] [--tol 1e-7]
Needs numpy and scipy (python3 -m venv .venv && .venv/bin/pip install numpy scipy).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.io
import scipy.sparse.linalg as sla

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ERHU = os.path.join(ROOT, "target", "release", "erhu")


def residuals(K, M, lam, X):
    KX = K @ X
    MX = M @ X
    num = np.linalg.norm(KX - MX * lam, axis=0)
    den = np.linalg.norm(KX, axis=0) + np.abs(lam) * np.linalg.norm(MX, axis=0)
    return num / den


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--max-freq", type=float, default=20000.0)
    ap.add_argument("--mesh", default="paper")
    ap.add_argument("--tol", type=float, default=None, help="erhu modes --tol (default: erhu's)")
    args = ap.parse_args()

    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([ERHU, "export", "--mesh", args.mesh, "--out", tmp], check=True)
        # mmread expands the stored lower triangle to the full symmetric matrix.
        K = scipy.io.mmread(os.path.join(tmp, "K.mtx")).tocsc()
        M = scipy.io.mmread(os.path.join(tmp, "M.mtx")).tocsc()

    t0 = time.perf_counter()
    cmd = [ERHU, "modes", "--mesh", args.mesh, "--max-freq", str(args.max_freq), "--json", "--stats"]
    if args.tol is not None:
        cmd += ["--tol", str(args.tol)]
    run = subprocess.run(cmd, check=True, capture_output=True, text=True)
    erhu_wall = time.perf_counter() - t0
    stats = json.loads(run.stderr.strip().splitlines()[-1])
    freqs = [m["freq_hz"] for m in json.loads(run.stdout)]
    k = stats["modes"]
    print(f"DOFs {stats['dofs']}, modes below {args.max_freq:.0f} Hz: {k}")
    print(f"erhu : solve {stats['seconds']:.2f} s (process {erhu_wall:.2f} s), "
          f"residual max {stats['max_residual']:.1e} median {stats['median_residual']:.1e} "
          f"(--tol {stats['tolerance']:.0e})")

    # SciPy: the k eigenvalues nearest a shift just below zero are exactly the modes wanted.
    sigma = -1.0
    t0 = time.perf_counter()
    lam, X = sla.eigsh(K, k=k, M=M, sigma=sigma, which="LM")
    scipy_s = time.perf_counter() - t0
    order = np.argsort(lam)
    lam, X = lam[order], X[:, order]
    r = residuals(K, M, lam, X)
    f_scipy = np.sqrt(np.maximum(lam, 0)) / (2 * np.pi)
    agree = np.max(np.abs(f_scipy - np.array(freqs)) / np.array(freqs))
    print(f"scipy: solve {scipy_s:.2f} s, residual max {r.max():.1e} median {np.median(r):.1e}")
    print(f"frequencies agree to {agree:.1e} (relative, worst mode)")
    print(f"speed-up of erhu over scipy eigsh: {scipy_s / stats['seconds']:.2f}x")
    equal = stats["max_residual"] <= r.max() and stats["median_residual"] <= np.median(r)
    print(f"erhu residuals no worse than scipy's (max and median): {'yes' if equal else 'NO'}")


if __name__ == "__main__":
    sys.exit(main())
