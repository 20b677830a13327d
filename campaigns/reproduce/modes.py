#!/usr/bin/env python3
"""campaigns/reproduce/modes.py [DIR]: the Fig. S4 numbers that
docs/reproduction.md quotes (rows 33 and 34), from an exported campaign's
per-point CSV (DIR/points.csv, default
docs/reproduction/data/figS4-stress-modes-repro; export.sh writes it).

Row 33, the stress constraint changes neither phi nor Z: per friction and
P_a, phi and Z of each constraint (tri, tri-couple, ortho: mean ± SE over
seeds) and the largest difference between two constraints in units of their
combined standard error, sqrt(SE_a^2 + SE_b^2); then, since two or three
seeds give each point a poor SE of its own, the same differences in units of
a pooled one: the seed SD pooled over the nine points of each P_a (three
frictions, three constraints), times sqrt(1/n_a + 1/n_b), and how many of the
pairs are more than 2 of those apart (about 1 in 20 would be by chance).
Row 34, Z is monotonic in P_a at every friction: per friction and
constraint, Z from the highest P_a to the lowest and whether it only falls.
Only the final state of each job (its last state_index) counts.
Standard library only.
"""
import csv
import math
import os
import sys
from collections import defaultdict


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else "docs/reproduction/data/figS4-stress-modes-repro"
    last = {}
    with open(os.path.join(d, "points.csv"), newline="") as f:
        for r in csv.DictReader(f):
            key = (float(r["friction"]), float(r["pressure"]), r["stress"])
            if key not in last or int(r["state_index"]) > int(last[key]["state_index"]):
                last[key] = r
    frictions = sorted({k[0] for k in last})
    pressures = sorted({k[1] for k in last}, reverse=True)
    modes = sorted({k[2] for k in last})
    worst = defaultdict(float)
    print("Row 33: the constraints at each point (phi, Z: mean ± SE, seeds)")
    for mu in frictions:
        for p in pressures:
            rows = [(m, last[(mu, p, m)]) for m in modes if (mu, p, m) in last]
            parts = ["%s %.4f ± %.4f, %.3f ± %.3f (%s)" % (m, float(r["phi_mean"]), float(r["phi_sem"] or 0),
                                                         float(r["z_mean"]), float(r["z_sem"] or 0), r["n"])
                     for m, r in rows]
            gap = {}
            for q in ("phi", "z"):
                g = 0.0
                for a in range(len(rows)):
                    for b in range(a + 1, len(rows)):
                        ra, rb = rows[a][1], rows[b][1]
                        se = math.hypot(float(ra[q + "_sem"] or 0), float(rb[q + "_sem"] or 0))
                        diff = abs(float(ra[q + "_mean"]) - float(rb[q + "_mean"]))
                        g = max(g, diff / se if se > 0 else float("inf"))
                gap[q] = g
                worst[q] = max(worst[q], g)
            print("  mu %g P_a %g: %s; largest gap %.1f SE in phi, %.1f SE in Z"
                  % (mu, p, "; ".join(parts), gap["phi"], gap["z"]))
    print("  largest gap anywhere: %.1f SE in phi, %.1f SE in Z" % (worst["phi"], worst["z"]))
    print("Row 33 with the seed SD pooled per P_a")
    for q in ("phi", "z"):
        over, pairs, big = 0, 0, (0.0, None)
        for p in pressures:
            pts = [last[k] for k in last if k[1] == p]
            dof = sum(int(r["n"]) - 1 for r in pts)
            if dof < 1:
                continue
            sd = math.sqrt(sum((int(r["n"]) - 1) * float(r[q + "_std"] or 0) ** 2 for r in pts) / dof)
            for mu in frictions:
                rows = [last[(mu, p, m)] for m in modes if (mu, p, m) in last]
                for a in range(len(rows)):
                    for b in range(a + 1, len(rows)):
                        se = sd * math.sqrt(1.0 / int(rows[a]["n"]) + 1.0 / int(rows[b]["n"]))
                        g = abs(float(rows[a][q + "_mean"]) - float(rows[b][q + "_mean"])) / se
                        pairs += 1
                        over += g > 2
                        if g > big[0]:
                            big = (g, "mu %g P_a %g %s against %s" % (mu, p, rows[a]["stress"], rows[b]["stress"]))
            print("  %s at P_a %g: pooled seed SD %.4g (%d degrees of freedom)" % (q, p, sd, dof))
        print("  %s: %d of %d pairs more than 2 pooled SE apart; the largest %.1f (%s)"
              % (q, over, pairs, big[0], big[1]))
    print("Row 34: Z from the highest P_a to the lowest")
    for mu in frictions:
        for m in modes:
            z = [float(last[(mu, p, m)]["z_mean"]) for p in pressures if (mu, p, m) in last]
            falls = all(b < a for a, b in zip(z, z[1:]))
            print("  mu %g %s: %s; %s" % (mu, m, " ".join("%.3f" % v for v in z),
                                          "monotonic" if falls else "NOT monotonic"))


if __name__ == "__main__":
    main()
