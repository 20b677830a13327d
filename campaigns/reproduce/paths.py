#!/usr/bin/env python3
"""campaigns/reproduce/paths.py [DIR]: the Fig. 3c numbers that
docs/reproduction.md quotes (rows 10 and 11), from an exported campaign's
per-job CSV (DIR/jobs.csv, default docs/reproduction/data/fig3-paths-repro;
export.sh writes it).

Method IV (the target lowered in steps from P_a,0 to P_a,f): phi after each
step, mean ± SE over seeds, and whether phi ever rises as the pressure falls
(a minimum). Method V (volume steps of dphi until the pressure falls below
p_unjam): per seed the last packing that held a pressure (its phi and
measured P) and the number of steps, and whether phi(P) is monotonic.
Standard library only.
"""
import csv
import math
import os
import sys
from collections import defaultdict


def mean_se(v):
    m = sum(v) / len(v)
    if len(v) < 2:
        return m, float("nan")
    return m, math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1) / len(v))


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else "docs/reproduction/data/fig3-paths-repro"
    jobs = defaultdict(list)  # (method, pressure or dphi, seed) -> [(index, P measured, phi, Z)]
    with open(os.path.join(d, "jobs.csv"), newline="") as f:
        for r in csv.DictReader(f):
            param = r["pressure"] if r["method"] == "IV" else r["dphi"]
            jobs[(r["method"], float(param), int(r["seed"]))].append(
                (int(r["state_index"]), float(r["pressure_measured"]), float(r["phi"]), float(r["z"])))
    for key in jobs:
        jobs[key].sort()
    print("Method IV: phi (and Z) after each step, mean ± SE over seeds")
    for pf in sorted({k[1] for k in jobs if k[0] == "IV"}, reverse=True):
        runs = [v for k, v in jobs.items() if k[0] == "IV" and k[1] == pf]
        steps = min(len(v) for v in runs)
        means = []
        for i in range(steps):
            p = mean_se([v[i][1] for v in runs])[0]
            phi, se = mean_se([v[i][2] for v in runs])
            z, zse = mean_se([v[i][3] for v in runs])
            means.append((p, phi, se))
            print("  to %g, step %d: P %.3g, phi %.4f ± %.4f, Z %.3f ± %.3f (%d seeds)"
                  % (pf, i, p, phi, se, z, zse, len(runs)))
        rises = [i for i in range(1, steps) if means[i][1] > means[i - 1][1] + 2 * means[i][2]]
        print("  to %g: %s" % (pf, "phi rises at step %s" % rises if rises else "phi falls at every step"))
    print("Method V: the last packing that held a pressure")
    for dphi in sorted({k[1] for k in jobs if k[0] == "V"}, reverse=True):
        lasts = []
        for k, v in sorted(jobs.items()):
            if k[0] != "V" or k[1] != dphi:
                continue
            idx, p, phi, z = v[-1]
            monotonic = all(b[1] < a[1] and b[2] < a[2] for a, b in zip(v, v[1:]))
            lasts.append((phi, p))
            print("  dphi %g seed %d: %d volume steps, last phi %.4f at P %.3g, Z %.3f; phi(P) %s"
                  % (dphi, k[2], idx, phi, p, z, "monotonic" if monotonic else "NOT monotonic"))
        print("  dphi %g: no packing below phi %.4f; the lowest pressure held %.3g"
              % (dphi, min(x[0] for x in lasts), min(x[1] for x in lasts)))


if __name__ == "__main__":
    main()
