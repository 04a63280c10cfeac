#!/usr/bin/env python3
"""Coverage of fit's 95 % intervals by Monte Carlo (docs/fit.md, "Do the intervals cover?").

Refits the bundled examples/fit problem (5 parameters, 3 power-step experiments of q1..q3) to
N synthetic data sets: the noise-free measurements of examples/fit (made from truth.toml) plus
independent Gaussian noise of SIGMA deg on every angle sample, one seed per data set. Counts,
per parameter, how often the fitted 95 % interval holds the true value, and the spread of
(fitted - true) / standard error (1 if the standard errors are right).

usage: PYTHONPATH=build/python python3 scripts/fit_coverage.py [N [SIGMA_DEG [EVERY [RHO]]]]
  EVERY: keep every EVERY-th sample (0.02 s x EVERY apart)
  RHO:   correlation of successive noise samples (AR(1), stationary sd SIGMA; default 0: white),
         as a low-pass filtered sensor or a slow drift gives
"""
import csv
import os
import shutil
import sys
import tempfile

import numpy as np
import tcpfinger

TRUTH = {
    "finger.stiffness[0]": 0.01,
    "finger.stiffness[1]": 0.006,
    "finger.stiffness[2]": 0.004,
    "muscle.heat_loss": 0.016,
    "muscle.thermal_coefficient": 0.02,
}


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    sigma = float(sys.argv[2]) if len(sys.argv) > 2 else 0.2
    every = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    rho = float(sys.argv[4]) if len(sys.argv) > 4 else 0.0
    src = os.path.join(os.environ.get("TCPFINGER_SOURCE_DIR", "."), "examples", "fit")
    tmp = tempfile.mkdtemp(prefix="fit-coverage.")
    try:
        shutil.copy(os.path.join(src, "fit_power.toml"), tmp)
        clean = {}
        for p in ("0.5", "1.0", "1.5"):
            with open(os.path.join(src, f"measured_{p}W.csv")) as f:
                rows = list(csv.reader(f))
            clean[p] = (rows[0], np.array(rows[1:], dtype=float)[::every])
        covered = {k: 0 for k in TRUTH}
        z = {k: [] for k in TRUTH}
        all_five = 0
        s = []
        for seed in range(n):
            rng = np.random.default_rng(seed)
            for p, (header, data) in clean.items():
                noisy = data.copy()
                e = rng.normal(0.0, sigma, size=(len(noisy), 3))
                for k in range(1, len(e)):  # AR(1) with stationary sd sigma
                    e[k] = rho * e[k - 1] + np.sqrt(1 - rho * rho) * e[k]
                noisy[:, 1:4] += e
                with open(os.path.join(tmp, f"measured_{p}W.csv"), "w", newline="") as f:
                    w = csv.writer(f)
                    w.writerow(header)
                    w.writerows(noisy.tolist())
            r = tcpfinger.fit(tcpfinger.load(os.path.join(tmp, "fit_power.toml")))
            inside = 0
            for name, value, se, lo, hi in zip(r.names, r.values, r.standard_errors, r.lower,
                                               r.upper):
                ok = lo <= TRUTH[name] <= hi
                covered[name] += ok
                inside += ok
                z[name].append((value - TRUTH[name]) / se)
            all_five += inside == len(TRUTH)
            s.append(np.degrees(np.sqrt(r.residual_variance)))
            if sys.stderr.isatty():
                print(f"\r{seed + 1}/{n}", end="", file=sys.stderr, flush=True)
        if sys.stderr.isatty():
            print(file=sys.stderr)
        print(f"{n} data sets, noise {sigma} deg on q1..q3, every {every}-th sample, "
              f"AR(1) rho {rho}; "
              f"noise estimate s = {np.mean(s):.4f} deg (mean)")
        print(f"{'parameter':28s} {'covered':>9s} {'rate':>7s} {'sd(z)':>7s}")
        for name in TRUTH:
            zs = np.array(z[name])
            print(f"{name:28s} {covered[name]:4d}/{n:<4d} {covered[name] / n:7.1%} "
                  f"{zs.std(ddof=1):7.3f}")
        print(f"all five inside at once: {all_five}/{n}")
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
