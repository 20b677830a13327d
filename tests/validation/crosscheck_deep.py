#!/usr/bin/python3
"""crosscheck_deep.py: granpack-solve against LAMMPS at the paper's minimum (issue 25, item 3a).

compare.py validates at N = 500 and P >= 1e-3.  This packs one deep point in
both codes, by compare.py's protocol (method I, overlapping random placement
at phi0 0.05, tri stress) and compare.py's analysis
(build/tests/tools/analyze_packing): by default mu 0.2, P_a = 1e-4,
Pdamp 2.25, drag 0.1, N = 2000, seeds 1..3.  It prints per code the seed
means of phi and of the rattler-free Z with their standard errors, and
compares them twice: by compare.py's tolerance, max(0.004, 3 SE) for phi and
max(0.15, 3 SE) for Z, and by 3 SE alone, SE being the standard error of the
difference of the two means.  Per-seed numbers (phi, Z, stage time, t_jam,
steps, CPU seconds), the solver's revision and LAMMPS's version go to
OUT/crosscheck-deep.json and .csv.  Packings are cached under --work as
compare.py caches them (a rebuilt solver or an edited lmp_pack.py packs
again).  Exit status 1 when a quantity differs by compare.py's tolerance or
a packing failed.

    crosscheck_deep.py [--n 2000] [--seeds 3] [--mu 0.2] [--pressure 1e-4]
                       [--pdamp 2.25] [--drag 0.1] [--jobs 2] [--work DIR] [--out DIR]
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
import compare  # noqa: E402  (its protocol, analysis, cache and statistics)

HERE, TOP = compare.HERE, compare.TOP
FLOORS = (("phi", 0.004), ("z", 0.15))  # compare.py's tolerance floors
FIELDS = ("code", "seed", "phi", "z", "z_all", "rattler_fraction", "contacts", "time", "t_jam", "steps",
          "cpu_s", "made_by")


def point_name(a):
    return f"I-mu{a.mu:g}-P{a.pressure:g}-pdamp{a.pdamp:g}-drag{a.drag:g}-N{a.n}"


def job(a, seed, data):
    """compare.py's granpack job at this point, with N, Pdamp and drag set."""
    name = point_name(a)
    compare.POINTS.setdefault(name, (a.mu, a.pressure, None, 0.0))
    j = compare.granpack_job(name, seed, data)
    j["n_particles"] = a.n
    j["barostat"].update(pdamp=a.pdamp, drag=a.drag)
    return j


def timed(cmd, stem):
    """Runs cmd with stdout and stderr to stem.out and stem.err; returns
    (exit code, stdout, stderr, CPU seconds of the child)."""
    with open(stem + ".out", "w") as out, open(stem + ".err", "w") as err:
        proc = subprocess.Popen(cmd, stdout=out, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    compare.not_killed(proc, stem)
    with open(stem + ".out") as out, open(stem + ".err") as err:
        return proc.returncode, out.read(), err.read(), usage.ru_utime + usage.ru_stime


def pack(a, code, seed):
    """One packing by one code, cached as WORK/point/code-seedS.json."""
    d = os.path.join(a.work, point_name(a))
    os.makedirs(d, exist_ok=True)
    stem = os.path.join(d, f"{code}-seed{seed}")
    made_by = compare.digest(code)
    if os.path.exists(stem + ".json"):
        with open(stem + ".json") as f:
            cached = json.load(f)
        if cached.get("made_by") == made_by:
            return cached
    data = stem + ".data"
    if code == "granpack":
        with open(stem + ".job.json", "w") as f:
            json.dump(job(a, seed, data), f)
        cmd = [compare.SOLVE, stem + ".job.json", "-o", stem + ".result.json", "--threads", "1"]
    else:
        cmd = [sys.executable, os.path.join(HERE, "lmp_pack.py"), "--n", str(a.n), "--seed", str(seed),
               "--mu", repr(a.mu), "--pressure", repr(a.pressure), "--pdamp", repr(a.pdamp),
               "--drag", repr(a.drag), "--data", data]
    rc, out, err, cpu = timed(cmd, stem)
    if rc != 0:
        return compare.failed(stem, err.strip().splitlines()[-1] if err.strip() else "failed", made_by)
    if code == "granpack":
        with open(stem + ".result.json") as f:
            final = json.load(f)["states"][-1]
        own = {"solver_phi": final["phi"], "solver_z": final["z"], "time": final["time"],
               "t_jam": final["t_jam"], "steps": final["steps"]}
    else:
        own = json.loads(out)
    m = compare.analyze(data, a.mu)
    m.update({k: v for k, v in own.items() if k not in m})
    m.update(cpu_s=cpu, made_by=made_by)
    return compare.save(stem, m)


def versions():
    solve = subprocess.run([compare.SOLVE, "--version"], check=True, capture_output=True, text=True).stdout
    from lammps import lammps
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    v = lmp.version()
    lmp.close()
    return solve.strip().splitlines(), v


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--mu", type=float, default=0.2)
    ap.add_argument("--pressure", type=float, default=1e-4)
    ap.add_argument("--pdamp", type=float, default=2.25)
    ap.add_argument("--drag", type=float, default=0.1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--work", default=os.path.join(TOP, "build", "crosscheck-deep"))
    ap.add_argument("--out", default=os.path.join(TOP, "docs", "reproduction", "data", "lmp-crosscheck"))
    a = ap.parse_args()
    if a.seeds < 2:
        ap.error("--seeds must be >= 2 (a standard error needs two)")
    seeds = range(1, a.seeds + 1)
    # LAMMPS first: it is the slower, so two jobs end together.
    tasks = [(code, s) for code in ("lmp", "granpack") for s in seeds]
    res = {}
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futures = {ex.submit(pack, a, *t): t for t in tasks}
        for k, fut in enumerate(cf.as_completed(futures), 1):
            t = futures[fut]
            r = res[t] = fut.result()
            what = r["failed"] if "failed" in r else \
                f"phi {r['phi']:.4f} z {r['z']:.3f} t_jam {r['t_jam']:.0f} time {r['time']:.0f} " \
                f"({r['cpu_s']:.0f} s CPU)"
            print(f"[{k}/{len(tasks)}] {t[0]} seed {t[1]}: {what}", file=sys.stderr, flush=True)
    bad = [t for t, r in res.items() if "failed" in r]
    for t in sorted(bad):
        print(f"{t[0]} seed {t[1]} did not give a packing: {res[t]['failed']}")
    solve_version, lmp_version = versions()
    print(f"{point_name(a)}: method I, overlapping placement at phi0 0.05, tri stress, seeds 1..{a.seeds}")
    print(f"granpack: {' / '.join(solve_version[:2])}; LAMMPS {lmp_version}")
    print(f"{'code':8} {'n':>2} {'phi mean +- SE':>20} {'Z mean +- SE':>18} {'t_jam':>7} {'time':>7} "
          f"{'steps':>8} {'CPU s':>6}")
    stats = {}
    for code in ("granpack", "lmp"):
        ok = [res[(code, s)] for s in seeds if "failed" not in res[(code, s)]]
        if len(ok) < 2:
            continue
        st = stats[code] = {q: compare.mean_se([r[q] for r in ok]) for q in ("phi", "z", "t_jam", "time",
                                                                              "steps")}
        st["n"] = len(ok)
        st["cpu_s"] = sum(r["cpu_s"] for r in ok)
        print(f"{code:8} {len(ok):2} {st['phi'][0]:11.4f} +- {st['phi'][1]:.4f} {st['z'][0]:9.3f} +- "
              f"{st['z'][1]:.3f} {st['t_jam'][0]:7.0f} {st['time'][0]:7.0f} {st['steps'][0]:8.0f} "
              f"{st['cpu_s'] / len(ok):6.0f}")
    verdicts = {}
    failed = len(bad)
    if len(stats) == 2:
        print(f"{'qty':3} {'granpack - lmp':>14} {'3 SE':>7} {'tol':>7}  {'compare.py verdict':18}  3 SE verdict")
        for q, floor in FLOORS:
            g, lm = stats["granpack"][q], stats["lmp"][q]
            diff = g[0] - lm[0]
            se = math.hypot(g[1], lm[1])
            tol = max(floor, 3.0 * se)
            v = verdicts[q] = {"diff": diff, "se": se, "tol": tol, "within_tol": abs(diff) <= tol,
                               "within_3se": abs(diff) <= 3.0 * se, "diff_over_se": diff / se if se else None}
            failed += not v["within_tol"]
            print(f"{q:3} {diff:+14.4f} {3 * se:7.4f} {tol:7.4f}  {'ok' if v['within_tol'] else 'DIFFERENT':18}"
                  f"  {'ok' if v['within_3se'] else 'DIFFERENT'} ({abs(diff) / se:.2f} SE)")
    else:
        failed += 1
    worst = max((abs(r["phi"] - r["solver_phi"]) + abs(r["z"] - r["solver_z"])
                 for t, r in res.items() if t[0] == "granpack" and "failed" not in r), default=math.nan)
    print(f"granpack: analyze_packing against the solver's own phi and Z: largest difference {worst:.2e}")
    if not worst <= 1e-9:
        failed += 1
    os.makedirs(a.out, exist_ok=True)
    rows = [dict({"code": t[0], "seed": t[1]}, **{k: r.get(k) for k in FIELDS[2:]}, failed=r.get("failed"))
            for t, r in sorted(res.items())]
    with open(os.path.join(a.out, "crosscheck-deep.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS + ("failed",))
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(a.out, "crosscheck-deep.json"), "w") as f:
        json.dump({"command": " ".join(["tests/validation/crosscheck_deep.py"] + sys.argv[1:]),
                   "point": {"method": "I", "placement": "overlapping", "phi0": 0.05, "stress": "tri",
                             "n": a.n, "seeds": list(seeds), "friction": a.mu, "pressure": a.pressure,
                             "pdamp": a.pdamp, "drag": a.drag},
                   "granpack_solve_version": solve_version, "lammps_version": lmp_version,
                   "packings": rows,
                   "summary": {c: {q: ({"mean": s[0], "se": s[1], "std": s[2]} if isinstance(s, tuple) else s)
                                   for q, s in st.items()} for c, st in stats.items()},
                   "comparison": verdicts, "analysis_vs_solver": worst,
                   "passed": not failed}, f, indent=1)
        f.write("\n")
    print(f"crosscheck: {'passed' if not failed else f'{failed} check(s) failed'} "
          f"(per-seed numbers in {os.path.relpath(a.out, TOP)})")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
