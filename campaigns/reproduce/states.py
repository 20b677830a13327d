#!/usr/bin/env python3
"""campaigns/reproduce/states.py DB NAME OUT.csv: what granpack export leaves
out of a campaign's done jobs, one row per job and state, from each stored
result (docs/database.md: jobs.result): the measured pressure tensor, the
cell's lengths and angles, the kinetic energy, t_jam, the stage's end time
and steps, phi and time at the first jamming of a held stage, and the
F_s/(mu F_n) histogram (its probabilities, ';'-separated, over the bin edges
in the column's name).  Rows join jobs.csv on `job` and `state_index`.
Reads DB only (opened read-only); standard library only.  Called by
export.sh.
"""
import csv
import json
import sqlite3
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: states.py DB NAME OUT.csv")
    db, name, out = sys.argv[1:]
    con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
    rows = con.execute(
        "SELECT j.id, j.seed, j.result FROM jobs j JOIN campaigns c ON c.id = j.campaign"
        " WHERE c.name = ? AND j.state = 'done' AND j.result IS NOT NULL ORDER BY j.id", (name,))
    header = ["job", "seed", "state_index", "state", "pxx", "pyy", "pzz", "pxy", "pxz", "pyz",
              "lx", "ly", "lz", "alpha", "beta", "gamma", "kinetic_energy", "t_jam", "time",
              "steps", "phi_jammed", "time_jammed", "histogram_edges", "histogram_probability"]
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for job, seed, text in rows:
            for s in json.loads(text).get("states", []):
                t = s.get("pressure_tensor") or [""] * 6
                l = s.get("cell_lengths") or [""] * 3
                a = s.get("cell_angles") or [""] * 3
                h = s.get("force_ratio_histogram") or {}
                w.writerow([job, seed, s.get("index"), s.get("label")] + list(t) + list(l) + list(a) +
                           [s.get("kinetic_energy"), s.get("t_jam"), s.get("time"), s.get("steps"),
                            s.get("phi_jammed", ""), s.get("time_jammed", ""),
                            ";".join("%g" % e for e in h.get("bin_edges", [])),
                            ";".join(repr(p) for p in h.get("probability", []))])


if __name__ == "__main__":
    main()
