#!/usr/bin/env python3
"""campaigns/reproduce/cycles.py [DIR]: the method III numbers that
docs/reproduction.md quotes for Figs. 3b and 4 (rows 8 and 12-15), from an
exported campaign's per-job CSV (DIR/jobs.csv, default
docs/reproduction/data/fig4-cycles-repro; export.sh writes it).

Per P_a,f: phi after cycles 1, 5, 10, 30 and 100 (mean ± SE over seeds),
each seed's least-squares slope of phi against ln N_cycle with its standard
error, and the mean of cycles 1-10 against 91-100. Then, per N_cycle, phi
against P_a,f and whether it has an interior minimum (Fig. 3b). The KWW
and logarithmic fits are granpack report's (fit_kww.csv, fit_log.csv).
Standard library only.
"""
import csv
import math
import os
import sys
from collections import defaultdict

CYCLES = (1, 5, 10, 30, 100)


def mean_se(v):
    n = len(v)
    m = sum(v) / n
    if n < 2:
        return m, float("nan")
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1))
    return m, sd / math.sqrt(n)


def slope(xs, ys):
    """Least-squares slope of ys against xs and its standard error."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    resid = sum((y - my - b * (x - mx)) ** 2 for x, y in zip(xs, ys))
    return b, math.sqrt(resid / (n - 2) / sxx)


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else "docs/reproduction/data/fig4-cycles-repro"
    phi = defaultdict(dict)  # (pressure, seed) -> {cycle: phi}
    with open(os.path.join(d, "jobs.csv"), newline="") as f:
        for r in csv.DictReader(f):
            if r["state"].startswith("cycle ") and r["phi"]:
                phi[(float(r["pressure"]), int(r["seed"]))][int(r["state"].split()[1])] = float(r["phi"])
    pressures = sorted({p for p, _ in phi}, reverse=True)
    at = {}  # (pressure, cycle) -> (mean, se, seeds)
    for p in pressures:
        seeds = sorted(s for q, s in phi if q == p)
        print("P_a,f = %g, seeds %s" % (p, " ".join(map(str, seeds))))
        for k in CYCLES:
            v = [phi[(p, s)][k] for s in seeds if k in phi[(p, s)]]
            if v:
                at[(p, k)] = mean_se(v) + (len(v),)
                print("  cycle %3d: phi %.4f ± %.4f (%d seeds)" % ((k,) + at[(p, k)]))
        for s in seeds:
            c = sorted(phi[(p, s)])
            if len(c) < 3:
                continue
            b, e = slope([math.log(k) for k in c], [phi[(p, s)][k] for k in c])
            early = [phi[(p, s)][k] for k in c if k <= 10]
            late = [phi[(p, s)][k] for k in c if k > c[-1] - 10]
            print("  seed %d: %d cycles, slope against ln N_cycle %+.5f ± %.5f; mean of the first"
                  " 10 %.4f, of the last 10 %.4f" % (s, len(c), b, e, sum(early) / len(early),
                                                     sum(late) / len(late)))
    print("Fig. 3b: phi against P_a,f after N_cycle cycles")
    for k in CYCLES:
        row = [(p, at[(p, k)]) for p in pressures if (p, k) in at]
        if len(row) < 3:
            continue
        inner = [i for i in range(1, len(row) - 1)
                 if row[i][1][0] + 2 * row[i][1][1] < min(row[i - 1][1][0], row[i + 1][1][0])]
        text = ", ".join("%g: %.4f ± %.4f" % (p, m[0], m[1]) for p, m in row)
        verdict = "minimum at %g" % row[inner[0]][0] if inner else "no minimum beyond 2 SE"
        print("  N_cycle %3d: %s; %s" % (k, text, verdict))


if __name__ == "__main__":
    main()
