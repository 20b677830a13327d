#!/usr/bin/env python3
"""campaigns/reproduce/cycles.py [DIR]: the method III numbers that
docs/reproduction.md quotes for Figs. 3b and 4 (rows 8 and 12-15), from an
exported campaign's per-job CSV (DIR/jobs.csv, default
docs/reproduction/data/fig4-cycles-repro; export.sh writes it).

Per P_a,f: phi after cycles 1, 5, 10, 30 and 100 (mean ± SE over seeds),
each seed's least-squares slope of phi against ln N_cycle with its standard
error, and the mean of cycles 1-10 against 91-100. Then, per N_cycle, phi
against P_a,f and whether it has an interior minimum (Fig. 3b). Last, the
seed-mean curve of each P_a,f fitted by both laws of granpack report
(fit_kww.csv, fit_log.csv; docs/physics.md) through a grid search, a check
on the report's fits that cannot stop early: KWW
  phi = phi_inf - (phi_inf - phi_0) exp(-(N / alpha)^beta)
and the logarithmic law
  phi = phi_f - dphi / (1 + B ln(1 + N / tau)),
each linear in its first two parameters for fixed (alpha, beta) or (B, tau),
which go over log grids (alpha, tau 1e-4 .. 1e8; beta 1e-4 .. 1e2; B 1e-4 ..
1e6); an optimum on the grid's edge means the data do not determine that
law. Unweighted; residual SD with 4 parameters. Standard library only.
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
    fits(phi, pressures)


def linear_fit(basis, y):
    """Least squares y = a + b basis: (residual sum of squares, a, b)."""
    n = len(y)
    mx, my = sum(basis) / n, sum(y) / n
    sxx = sum((x - mx) ** 2 for x in basis)
    if sxx <= 1e-300:
        return None
    b = sum((x - mx) * (v - my) for x, v in zip(basis, y)) / sxx
    a = my - b * mx
    return sum((v - a - b * x) ** 2 for x, v in zip(basis, y)), a, b


def grid_fit(ns, y, law):
    """The best (rss, p1, p2, a, b) of a law over its grid, and whether it is
    on the grid's edge."""
    g1 = [10 ** (i / 10) for i in range(-40, 81)]  # alpha or tau
    g2 = ([10 ** (i / 20) for i in range(-80, 41)] if law == "kww"  # beta
          else [10 ** (i / 10) for i in range(-40, 61)])  # B
    best, edge = None, False
    for i1, p1 in enumerate(g1):
        for i2, p2 in enumerate(g2):
            if law == "kww":  # exp(-(N/alpha)^beta), the power capped where exp is 0 anyway
                basis = [math.exp(-math.exp(min(p2 * math.log(n / p1), 6.5))) for n in ns]
            else:
                basis = [1.0 / (1.0 + p2 * math.log(1.0 + n / p1)) for n in ns]
            r = linear_fit(basis, y)
            if r and (best is None or r[0] < best[0]):
                best = (r[0], p1, p2, r[1], r[2])
                edge = i1 in (0, len(g1) - 1) or i2 in (0, len(g2) - 1)
    return best, edge


def fits(phi, pressures):
    print("Fits of the seed-mean phi(N_cycle), grid search")
    for p in pressures:
        seeds = [s for q, s in phi if q == p]
        common = sorted(set.intersection(*(set(phi[(p, s)]) for s in seeds)))
        y = [sum(phi[(p, s)][k] for s in seeds) / len(seeds) for k in common]
        if len(common) < 6:
            continue
        for law, names in (("kww", ("alpha", "beta", "phi_inf", "phi_0")),
                           ("log", ("tau", "B", "phi_f", "dphi"))):
            (rss, p1, p2, a, b), edge = grid_fit(common, y, law)
            second = a + b if law == "kww" else -b  # phi_0 = a + b at N -> 0; dphi = -b
            print("  P_a,f = %g %s: residual SD %.2g, %s %.3g, %s %.3g, %s %.4f, %s %.4f%s"
                  % (p, law.upper(), math.sqrt(rss / (len(y) - 4)), names[0], p1, names[1], p2,
                     names[2], a, names[3], second,
                     "; on the grid's edge: not determined" if edge else ""))


if __name__ == "__main__":
    main()
