#!/usr/bin/env python3
"""make-corpus.py OUT BUILD: the fuzzers' seed corpora, made from the
repository's own files and from what its programs write, into OUT/<target>/
(OUT is emptied first).  BUILD holds granpack and granpack-solve (the normal
build).  Nothing here is committed: small hand-written seeds are in
tests/fuzz/seeds/<target>/, and the fuzzers read both.

  campaign     campaigns/*.json
  job          one job of each point of every campaign (granpack submit into a
               scratch database), and the job echoes of the results below
  result       the results of the jobs of tests/fuzz/checkpoint-jobs/ (run to
               the end: states, and "status": "error" for one that cannot jam)
  result_check the same results (fuzz_result_check checks them against their job)
  selector     the names and ids of the campaigns of campaigns/*.json, as
               --campaign takes them
  lammps_data  the final packings of those runs (output.final_data)
  checkpoint   checkpoints of those jobs (SIGTERM at several moments, and the
               last one of a run that failed), which fuzz_checkpoint reads as
               checkpoints of its jobs
"""
import glob
import hashlib
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time

TARGETS = ["job", "campaign", "lammps_data", "checkpoint", "result", "result_check", "selector"]
KILL_AFTER = [0.05, 0.2, 0.6, 2.0]  # seconds: SIGTERM, the solver writes a last checkpoint


def put(out, target, data, suffix=""):
    if isinstance(data, str):
        data = data.encode()
    name = hashlib.sha1(data).hexdigest()[:16] + suffix
    with open(os.path.join(out, target, name), "wb") as f:
        f.write(data)


def run_solver(solve, job_path, tmp, extra, kill_after=None):
    """Runs granpack-solve; SIGTERM after kill_after seconds if still running."""
    p = subprocess.Popen([solve, job_path] + extra, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp)
    try:
        p.wait(timeout=kill_after if kill_after else 120)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    return p.returncode


def main():
    out, build = sys.argv[1], sys.argv[2]
    solve = os.path.abspath(os.path.join(build, "granpack-solve"))
    granpack = os.path.abspath(os.path.join(build, "granpack"))
    shutil.rmtree(out, ignore_errors=True)
    for t in TARGETS:
        os.makedirs(os.path.join(out, t))
    with tempfile.TemporaryDirectory(prefix="granpack-corpus-") as tmp:
        # Campaigns, and the jobs they expand to.
        db = os.path.join(tmp, "campaigns.db")
        for k, c in enumerate(sorted(glob.glob("campaigns/*.json"))):
            shutil.copy(c, os.path.join(out, "campaign", os.path.basename(c)))
            with open(c) as f:
                put(out, "selector", str(json.load(f).get("name", "")))
            put(out, "selector", str(k + 1))
            subprocess.run([granpack, "--db", db, "submit", c], check=True, stdout=subprocess.DEVNULL)
        con = sqlite3.connect(db)
        for (job,) in con.execute("SELECT job FROM jobs WHERE seed = 1 ORDER BY id"):
            put(out, "job", job, ".json")
        con.close()

        jobs = sorted(glob.glob("tests/fuzz/checkpoint-jobs/*.json"))
        for k, path in enumerate(jobs):
            job_path = os.path.abspath(path)
            # Checkpoints of the job exactly as fuzz_checkpoint knows it.
            for t in KILL_AFTER:
                ckpt = os.path.join(tmp, "job.ckpt")
                if os.path.exists(ckpt):
                    os.unlink(ckpt)
                run_solver(solve, job_path, tmp, ["-o", os.path.join(tmp, "r.json"), "--checkpoint", ckpt,
                                                  "--checkpoint-interval", "0.001"], kill_after=t)
                if os.path.exists(ckpt):
                    with open(ckpt, "rb") as f:
                        put(out, "checkpoint", f.read(), ".ckpt")
            # The same job run to its end with a final packing: a result and a data file.
            with open(path) as f:
                job = json.load(f)
            data = os.path.join(tmp, "final%d.data" % k)
            job["output"] = {"final_data": data}
            jp = os.path.join(tmp, "job%d.json" % k)
            with open(jp, "w") as f:
                json.dump(job, f)
            result = os.path.join(tmp, "result%d.json" % k)
            run_solver(solve, jp, tmp, ["-o", result])
            if os.path.exists(result):
                with open(result) as f:
                    text = f.read()
                put(out, "result", text, ".json")
                put(out, "result_check", text, ".json")
                echo = json.loads(text).get("job")
                if echo:
                    put(out, "job", json.dumps(echo), ".json")
            if os.path.exists(data):
                with open(data) as f:
                    put(out, "lammps_data", f.read(), ".data")
    counts = ", ".join("%s %d" % (t, len(os.listdir(os.path.join(out, t)))) for t in TARGETS)
    print("make-corpus: %s: %s" % (out, counts))


if __name__ == "__main__":
    main()
