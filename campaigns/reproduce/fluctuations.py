#!/usr/bin/env python3
"""campaigns/reproduce/fluctuations.py DB NAME OUT.csv: the approach to the
applied pressure of every done job of campaign NAME, from its time series
(output.time_series; DB.outputs/NAME/POINT/seed-N.series.txt), one row per
job: how fast the measured pressure first reaches P_a, how far it
overshoots, how much it fluctuates afterwards, and how often the cell's
volume turns around before jamming.  Claim #5 of docs/reproduction.md
(Fig. S1: "the time to pack increases and fluctuations decrease with
increasing f_drag and decreasing pressure"; "lower values of drag approach
the applied pressure faster but with more oscillations").

Columns, for method I's jobs (one stage, at P_a), others left out:
  t_reach       first sample time with P >= P_a (tau)
  overshoot     max P / P_a - 1 over the stage
  rms_after     rms of P / P_a - 1 over the samples from t_reach to the
                stage's end
  turns         sign changes of the volume's increments between the first
                sample and t_jam: the cell's oscillations, as sampled
  t_jam, samples, dt_sample
Standard library only; reads DB read-only, and finds each series file
with `granpack show JOB --json` (GRANPACK, default build/granpack).
"""
import csv
import json
import math
import os
import sqlite3
import subprocess
import sys


def series(path):
    """[(time, stage, pressure, volume)] of a series file."""
    out = []
    with open(path) as f:
        cols = None
        for line in f:
            if line.startswith("#"):
                cols = line[1:].split()
                continue
            v = line.split()
            if cols is None or len(v) != len(cols):
                continue
            r = dict(zip(cols, v))
            out.append((float(r["time"]), r["stage"], float(r["pressure"]), float(r["volume"])))
    return out


def summary(rows, pa, t_jam):
    stage = rows[0][1]
    rows = [r for r in rows if r[1] == stage]
    t_reach = next((t for t, _, p, _ in rows if p >= pa), float("nan"))
    overshoot = max(p for _, _, p, _ in rows) / pa - 1
    after = [p / pa - 1 for t, _, p, _ in rows if t >= t_reach]
    rms = math.sqrt(sum(x * x for x in after) / len(after)) if after else float("nan")
    vols = [v for t, _, _, v in rows if t <= t_jam]
    turns, last = 0, 0
    for a, b in zip(vols, vols[1:]):
        d = (b > a) - (b < a)
        if d and last and d != last:
            turns += 1
        if d:
            last = d
    dt = rows[1][0] - rows[0][0] if len(rows) > 1 else float("nan")
    return t_reach, overshoot, rms, turns, len(rows), dt


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: fluctuations.py DB NAME OUT.csv")
    db, name, out = sys.argv[1:]
    con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
    rows = con.execute("SELECT j.id, j.seed, j.job, j.result FROM jobs j JOIN campaigns c"
                       " ON c.id = j.campaign WHERE c.name = ? AND j.state = 'done' ORDER BY j.id",
                       (name,)).fetchall()
    gp = os.environ.get("GRANPACK", "build/granpack")

    def series_path(job):
        """The job's time series file, as granpack show reports it."""
        shown = json.loads(subprocess.run([gp, "--db", db, "show", str(job), "--json"], check=True,
                                          capture_output=True, text=True).stdout)
        return next((f["path"] for f in shown.get("files", []) if f.get("kind") == "time_series"
                     and f.get("exists")), None)

    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["job", "seed", "pressure", "drag", "pdamp", "t_reach", "overshoot", "rms_after",
                    "turns", "t_jam", "samples", "dt_sample"])
        for job, seed, jobtext, restext in rows:
            spec = json.loads(jobtext)
            if spec.get("protocol", {}).get("method") != "I":
                continue  # one stage at one pressure: what the claim is about
            path = series_path(job)
            if not path:
                continue
            path = path if os.path.isabs(path) else os.path.join(os.path.dirname(os.path.abspath(db)), path)
            res = json.loads(restext)
            pa = spec["protocol"]["pressure"]
            t_jam = res["states"][0]["t_jam"]
            b = spec.get("barostat", {})
            s = series(path)
            if len(s) < 2:
                continue
            t_reach, overshoot, rms, turns, samples, dt = summary(s, pa, t_jam)
            w.writerow([job, seed, pa, b.get("drag", ""), b.get("pdamp", ""), "%.6g" % t_reach,
                        "%.6g" % overshoot, "%.6g" % rms, turns, "%.6g" % t_jam, samples, "%.6g" % dt])


if __name__ == "__main__":
    main()
