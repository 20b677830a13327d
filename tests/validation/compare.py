#!/usr/bin/python3
"""compare.py: granpack-solve against LAMMPS, statistically (issues 3 and 4).

For every point below, six seeds are packed by both codes from the same kind
of initial state (overlapping uniform random positions, as `create_atoms
random` makes them), both packings are measured by the same analysis
(build/tests/tools/analyze_packing), and the seed means of phi and of the
rattler-free Z must agree within
    max(0.004, 3 SE) for phi and max(0.15, 3 SE) for Z,
SE being the standard error of the difference of the two means.  Each
packing is cached under the work directory, so an interrupted validation
continues where it stopped.

    compare.py [--work DIR] [--jobs K] [--points NAME,...] [--seeds S]
"""
import argparse
import concurrent.futures as cf
import hashlib
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(os.path.dirname(HERE))
SOLVE = os.path.join(TOP, "build", "granpack-solve")
ANALYZE = os.path.join(TOP, "build", "tests", "tools", "analyze_packing")
N = 500

# name: (friction, pressure, p_initial or None, initial KE per particle)
POINTS = {
    "I-mu0.2-P1e-2": (0.2, 1e-2, None, 0.0),
    "I-mu0.2-P1e-3": (0.2, 1e-3, None, 0.0),
    "I-mu0-P1e-3": (0.0, 1e-3, None, 0.0),
    "II-mu0.2-P1e-1to1e-3": (0.2, 1e-3, 1e-1, 0.0),
    "I-mu0.2-P1e-2-KE7.5e-4": (0.2, 1e-2, None, 7.5e-4),
}


def granpack_job(point, seed, data):
    mu, p, p_initial, ke = POINTS[point]
    protocol = {"method": "I", "pressure": p} if p_initial is None else \
        {"method": "II", "p_initial": p_initial, "pressure": p}
    initial = {"placement": "overlapping"}
    if ke > 0:
        initial["kinetic_energy"] = ke
    return {"n_particles": N, "seed": seed, "friction": mu,
            "barostat": {"pdamp": 2.25, "drag": 0.0, "stress": "tri"},
            "protocol": protocol, "initial": initial, "output": {"final_data": data}}


def analyze(data, mu):
    out = subprocess.run([ANALYZE, data, repr(mu)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def save(stem, m):
    tmp = stem + ".json.tmp"
    with open(tmp, "w") as f:
        json.dump(m, f)
    os.replace(tmp, stem + ".json")
    return m


def failed(stem, why, made_by):
    """A packing that did not jam is a result too: it is reported, never dropped."""
    return save(stem, {"failed": why, "made_by": made_by})


def not_killed(run, stem):
    """A run killed by a signal (an interrupted validation) is no result:
    nothing is cached, and the next `make validate` packs it again."""
    if run.returncode < 0:
        sys.exit(f"validation: {stem} was killed by signal {-run.returncode}; not cached")
    return run


def digest(code):
    """What a cached packing of `code` was made by: the solver binary, or the
    LAMMPS driver; a rebuilt solver or an edited driver packs again."""
    h = hashlib.sha256()
    for path in ([SOLVE] if code == "granpack" else [os.path.join(HERE, "lmp_pack.py")]):
        with open(path, "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:16]


def pack(work, code, point, seed):
    """One packing by one code, cached as DIR/point/code-seedS.json."""
    d = os.path.join(work, point)
    os.makedirs(d, exist_ok=True)
    stem = os.path.join(d, f"{code}-seed{seed}")
    made_by = digest(code)
    if os.path.exists(stem + ".json"):
        with open(stem + ".json") as f:
            cached = json.load(f)
        if cached.get("made_by") == made_by:
            return cached
    mu, p, p_initial, ke = POINTS[point]
    data = stem + ".data"
    if code == "granpack":
        with open(stem + ".job.json", "w") as f:
            json.dump(granpack_job(point, seed, data), f)
        run = not_killed(subprocess.run([SOLVE, stem + ".job.json", "-o", stem + ".result.json"],
                                        stderr=subprocess.PIPE, text=True), stem)
        if run.returncode != 0:
            return failed(stem, run.stderr.strip().splitlines()[-1] if run.stderr.strip() else "failed",
                          made_by)
        with open(stem + ".result.json") as f:
            final = json.load(f)["states"][-1]
        own = {"solver_phi": final["phi"], "solver_z": final["z"], "time": final["time"],
               "t_jam": final["t_jam"]}
    else:
        cmd = [sys.executable, os.path.join(HERE, "lmp_pack.py"), "--n", str(N), "--seed", str(seed),
               "--mu", repr(mu), "--pressure", repr(p), "--ke", repr(ke), "--data", data]
        if p_initial is not None:
            cmd += ["--p-initial", repr(p_initial)]
        run = not_killed(subprocess.run(cmd, capture_output=True, text=True), stem)
        if run.returncode != 0:
            return failed(stem, run.stderr.strip().splitlines()[-1] if run.stderr.strip() else "failed",
                          made_by)
        own = json.loads(run.stdout)
    m = analyze(data, mu)
    m.update({k: v for k, v in own.items() if k not in m})
    m["made_by"] = made_by
    return save(stem, m)


def mean_se(xs):
    n = len(xs)
    mean = sum(xs) / n
    var = sum((x - mean) ** 2 for x in xs) / (n - 1)
    return mean, math.sqrt(var / n), math.sqrt(var)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--work", default=os.path.join(TOP, "build", "validation"))
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--points", default=",".join(POINTS))
    ap.add_argument("--seeds", type=int, default=6)
    args = ap.parse_args()
    points = args.points.split(",")
    for p in points:
        if p not in POINTS:
            sys.exit(f"compare.py: unknown point '{p}' (known: {', '.join(POINTS)})")
    tasks = [(code, p, s) for p in points for s in range(1, args.seeds + 1) for code in ("lmp", "granpack")]
    results = {}
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        futures = {ex.submit(pack, args.work, *t): t for t in tasks}
        for k, fut in enumerate(cf.as_completed(futures), 1):
            t = futures[fut]
            r = results[t] = fut.result()
            what = r["failed"] if "failed" in r else f"phi {r['phi']:.4f} z {r['z']:.3f}"
            print(f"[{k}/{len(tasks)}] {t[1]} {t[0]} seed {t[2]}: {what}", file=sys.stderr, flush=True)
    failed = 0
    for t, r in sorted(results.items()):
        if "failed" in r:
            print(f"{t[1]}: {t[0]} seed {t[2]} did not give a packing: {r['failed']}")
            failed += 1
    seeds = range(1, args.seeds + 1)
    print(f"{'point':26} {'qty':3} {'granpack mean +- std':>20} {'lmp mean +- std':>20} {'diff':>8} "
          f"{'tol':>7}  verdict")
    for p in points:
        for q, floor in (("phi", 0.004), ("z", 0.15)):
            g = mean_se([results[("granpack", p, s)][q] for s in seeds if q in results[("granpack", p, s)]])
            lm = mean_se([results[("lmp", p, s)][q] for s in seeds if q in results[("lmp", p, s)]])
            diff = g[0] - lm[0]
            tol = max(floor, 3.0 * math.hypot(g[1], lm[1]))
            ok = abs(diff) <= tol
            failed += not ok
            print(f"{p:26} {q:3} {g[0]:11.4f} +- {g[2]:6.4f} {lm[0]:11.4f} +- {lm[2]:6.4f} "
                  f"{diff:+8.4f} {tol:7.4f}  {'ok' if ok else 'DIFFERENT'}")
    # The shared analysis must agree with the solver's own measurement.
    worst = max(abs(r["phi"] - r["solver_phi"]) + abs(r["z"] - r["solver_z"])
                for t, r in results.items() if t[0] == "granpack" and "failed" not in r)
    print(f"granpack: analyze_packing against the solver's own phi and Z: largest difference {worst:.2e}")
    if worst > 1e-9:
        failed += 1
    print(f"validation: {'passed' if not failed else f'{failed} check(s) failed'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
