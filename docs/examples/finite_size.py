#!/usr/bin/env python3
"""A finite-size table from a granpack database, with nothing but Python's
standard library (sqlite3, csv, statistics).

For each campaign, number of particles N and applied pressure P_a, prints the
number of seeds n and the mean, the sample standard deviation (SD) and the
standard error of the mean (SE = SD / sqrt(n)) of the volume fraction phi and
of the coordination number Z (rattlers removed), as CSV on standard output:

    python3 docs/examples/finite_size.py [--campaign NAME] [--state LABEL] [DB]

DB is the database file (default granpack.db).  It reads the view `results`
(docs/database.md): one row per job and state, every parameter a column.
Only done jobs count.  Each job gives its end state (its last state: "final"
for methods I and II, the last cycle or step otherwise), or the state named by
--state ("final", "cycle 10", ...).

The rows of one (campaign, N, P_a) should be the seeds of one parameter point:
when other parameters vary within the campaign too (friction, say), their
points are pooled, and a note on standard error names how many.  `granpack
export` gives the same means and SDs per point (phi_mean, phi_std, z_mean,
z_std); tests/test_docs_example.c checks that they agree.
"""
import argparse
import csv
import math
import os
import sqlite3
import statistics
import sys
import urllib.parse

COLUMNS = ["campaign", "n_particles", "pressure", "n",
           "phi_mean", "phi_sd", "phi_se", "z_mean", "z_sd", "z_se"]


def end_states(db, campaign, state):
    """(campaign, n_particles, pressure, point, phi, z) of each done job's state."""
    # mode=ro: read only, as granpack's own readers are; works while runners write.
    con = sqlite3.connect("file:%s?mode=ro" % urllib.parse.quote(os.path.abspath(db)), uri=True)
    try:
        where = ["r.job_state = 'done'", "r.phi IS NOT NULL"]
        args = []
        if campaign is not None:
            where.append("(r.campaign = ? OR CAST(r.campaign_id AS TEXT) = ?)")
            args += [campaign, campaign]
        if state is not None:
            where.append("r.state_label = ?")
            args.append(state)
        else:  # the job's last state
            where.append("r.state_index = (SELECT MAX(s.state_index) FROM results s WHERE s.job = r.job)")
        sql = ("SELECT r.campaign, r.n_particles, r.pressure, r.point, r.phi, r.z FROM results r WHERE "
               + " AND ".join(where))
        return con.execute(sql, args).fetchall()
    finally:
        con.close()


def stats(values):
    """mean, sample SD and SE (None where fewer than two values)."""
    mean = statistics.fmean(values)
    if len(values) < 2:
        return mean, None, None
    sd = statistics.stdev(values)
    return mean, sd, sd / math.sqrt(len(values))


def fmt(x):
    return "" if x is None else "%.10g" % x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("db", nargs="?", default="granpack.db", help="database (default granpack.db)")
    ap.add_argument("--campaign", help="only this campaign (name or id)")
    ap.add_argument("--state", help="this state label instead of each job's end state")
    a = ap.parse_args()

    try:
        rows = end_states(a.db, a.campaign, a.state)
    except sqlite3.Error as e:
        print("finite_size.py: %s: %s" % (a.db, e), file=sys.stderr)
        return 1
    groups = {}
    for campaign, n, p, point, phi, z in rows:
        g = groups.setdefault((campaign, n, p), {"points": set(), "phi": [], "z": []})
        g["points"].add(point)
        g["phi"].append(phi)
        g["z"].append(z)
    if not groups:
        print("finite_size.py: no done jobs%s in %s" % (" of " + a.campaign if a.campaign else "", a.db),
              file=sys.stderr)
        return 1

    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(COLUMNS)
    # pressure is NULL (None) for method V, which has no applied pressure.
    for key in sorted(groups, key=lambda k: (k[0], k[1], -1 if k[2] is None else k[2])):
        g = groups[key]
        if len(g["points"]) > 1:
            print("finite_size.py: %s N = %s P_a = %s pools %d parameter points (other parameters vary)"
                  % (key[0], key[1], key[2], len(g["points"])), file=sys.stderr)
        row = [key[0], key[1], fmt(key[2]), len(g["phi"])]
        for name in ("phi", "z"):
            row += [fmt(v) for v in stats(g[name])]
        out.writerow(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
