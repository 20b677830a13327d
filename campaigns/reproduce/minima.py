#!/usr/bin/env python3
"""campaigns/reproduce/minima.py DIR [QUANTITY]: phi(P_a) (or z, f_slide) of
each curve of an exported campaign (DIR/points.csv; export.sh writes it),
from the highest P_a to the lowest, and whether it has a minimum as
docs/reproduction.md section 1 reads one: an interior P_a whose mean is below
both neighbours' by more than twice their combined standard error. A curve
is the points that share every axis but the pressure; only each job's final
state (its last state_index) counts. Used for row 32 (Fig. S3).
Standard library only.
"""
import csv
import math
import os
import sys
from collections import defaultdict

AXES = ("method", "friction", "p_initial", "cycles", "steps", "dphi", "pdamp", "drag", "stress",
        "initial_kinetic_energy", "n_particles")


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: minima.py DIR [phi|z|f_slide]")
    q = sys.argv[2] if len(sys.argv) > 2 else "phi"
    last = {}
    with open(os.path.join(sys.argv[1], "points.csv"), newline="") as f:
        for r in csv.DictReader(f):
            if not r[q + "_mean"]:  # a point without a done job
                continue
            key = (tuple((a, r[a]) for a in AXES if a in r), float(r["pressure"]))
            if key not in last or int(r["state_index"]) > int(last[key]["state_index"]):
                last[key] = r
    curves = defaultdict(list)
    for (axes, p), r in last.items():
        curves[axes].append((p, float(r[q + "_mean"]), float(r[q + "_sem"] or "nan"), int(r["n"])))
    for axes, pts in sorted(curves.items()):
        pts.sort(reverse=True)
        name = ", ".join("%s %s" % (a, v) for a, v in axes if v)
        print("%s: %s" % (name, ", ".join("%g: %.4f ± %.4f (%d)" % p for p in pts)))
        found = []
        for i in range(1, len(pts) - 1):
            m, se = pts[i][1], pts[i][2]
            if all(pts[j][1] - m > 2 * math.hypot(se, pts[j][2]) for j in (i - 1, i + 1)):
                found.append("%g (%+.4f, %+.4f)" % (pts[i][0], pts[i - 1][1] - m, pts[i + 1][1] - m))
        print("  %s" % ("minimum at " + "; ".join(found) if found else "no minimum beyond 2 combined SE"))


if __name__ == "__main__":
    main()
