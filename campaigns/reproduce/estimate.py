#!/usr/bin/env python3
"""Cost plan of the reproduction campaigns (campaigns/reproduce/*.json).

`granpack submit --dry-run` prices each job with a C port of this model (scheduler/model/cost.c,
docs/guide.md "Planning"), with its own measured costs per step; this script, the model's
first form, prices each job from a model of its stages, calibrated on short runs of
granpack-solve at revision ea4776b on this 2-core AMD EPYC VM (docs/reproduction.md,
"Cost model", lists the runs):

  method I from the dilute state, drag f > 0: the cell reaches its terminal strain rate
      within Pdamp / (2 f) tau, and phi then grows linearly, d phi/dt = (pi/4) P_a / (f Pdamp)
      (measured 0.376 P_a at f = 1, Pdamp = 2, against 0.393 from the barostat equations), so
      t_jam = 0.9 f Pdamp / P_a (measured 0.73 and 0.98 of f Pdamp / P_a at 1e-3 and 1e-2);
  method I, drag 0: t_jam = 1000 tau (1e-4 / P_a)^0.57 (measured 270 and 1009 tau at 1e-3 and
      1e-4, N = 500, overlapping); the stage is also held up by the cell's ringing, which
      lasts longest at high pressure: at least 700 tau (1e-3), 3500 tau (1e-2), 5e4 tau (0.1, 1);
  a gas hotter than the applied pressure (initial kinetic energy, kinetic pressure, or the
      overlaps of `overlapping`, whose released energy gives P_kin ~ 2e-4) first expands and
      must cool by inelastic collisions: t_cool = 4.1 (P_0 / P_a)^0.3 / sqrt(P_a) tau (a
      hard-sphere gas cooling at constant pressure; it gives 500 tau where 600-800 was seen);
  the stage lasts max(2 t_jam, ringing, 400 tau) (jamming criterion (4) wants t >= 2 t_jam);
  a drop from a jammed packing to P_lo < P_hi / 10 (methods II-IV) unjams it and recompresses:
      0.63 of method I's t_jam (measured 1300-1420 tau for 0.1 -> 1e-4 at f = 0.1, Pdamp 2.25);
      a smaller drop or a jump up costs the ringing or 400 tau; a volume step of method V 500 tau;
  jamming.hold_time and jamming.hold_pressure_time / P_a (a field being added) lengthen a stage.

Rates (particle-steps per second per core): the compression half of a stage at 2.5e7, the
jammed half at 1e7, a hot gas's cooling at 4e7.  Measured here: 5e7 in the dilute gas
(N = 4000), 2.3e7 for a whole N = 4000 job (half of it jammed); the issue quotes 5-10e6 at
N = 4000; so the estimates carry a margin of about 1.7 (the model priced the measured
N = 4000 job at 6.4 s; it took 3.8 s).  Two threads (threads 2, N >= 2048) run 1.68 times as
fast as one (README, Speed) and count as two cores.

Usage: campaigns/reproduce/estimate.py [--jobs] [FILE.json ...]   (default: every campaign
of campaigns/reproduce/).  Prints, per campaign, the jobs, particle-steps, core-hours and
the longest job's hours on one core and on its threads.
"""
import glob
import itertools
import json
import math
import os
import sys

V_P = math.pi / 6            # volume of a sphere of diameter 1
R_COMP, R_DEN, R_GAS = 2.5e7, 1e7, 4e7
SPEEDUP = {1: 1.0, 2: 1.68}  # README, Speed: two threads at N = 4000
P_KIN_OVERLAP = 2e-4         # kinetic pressure once the overlaps of random placement are released


def ringing(p, drag):
    """Tau the cell takes to stop ringing at pressure p (drag 0; damped within ~400 tau otherwise)."""
    if drag > 0:
        return 400.0
    pts = [(1e-3, 700.0), (1e-2, 3500.0), (1e-1, 5e4), (1.0, 5e4)]
    if p <= pts[0][0]:
        return pts[0][1]
    for (p0, t0), (p1, t1) in zip(pts, pts[1:]):
        if p <= p1:
            a = (math.log(p) - math.log(p0)) / (math.log(p1) - math.log(p0))
            return math.exp(math.log(t0) + a * (math.log(t1) - math.log(t0)))
    return pts[-1][1]


def t_jam_dilute(p, drag, pdamp, p0):
    """(t_jam, t_cool) of a compression from the dilute state at applied pressure p."""
    t = 0.9 * drag * pdamp / p if drag > 0 else 1000.0 * (1e-4 / p) ** 0.57
    cool = 4.1 * (p0 / p) ** 0.3 / math.sqrt(p) if p0 > p else 0.0
    return max(t, cool), cool


def hold(job, p):
    j = job.get("jamming", {})
    return max(j.get("hold_time", 0.0), j.get("hold_pressure_time", 0.0) / p)


class Cost:
    def __init__(self):
        self.tau = 0.0
        self.seconds_per_step_per_particle = 0.0  # summed over the stages: sum(steps / rate)

    def stage(self, tau, dt, compress=0.0, gas=0.0):
        """A stage of tau: `gas` of it at the gas rate, `compress` at the compression rate, the rest jammed."""
        gas = min(gas, tau)
        compress = min(compress, tau - gas)
        rest = tau - gas - compress
        self.tau += tau
        self.seconds_per_step_per_particle += (gas / R_GAS + compress / R_COMP + rest / R_DEN) / dt


def job_cost(job):
    b, proto = job["barostat"], job["protocol"]
    drag, pdamp, dt = b["drag"], b["pdamp"], job.get("dt", 0.02)
    ini = job.get("initial", {})
    phi0 = job.get("phi0", 0.05)
    p0 = 0.0
    if ini.get("placement") == "overlapping":
        p0 += P_KIN_OVERLAP
    p0 += ini.get("kinetic_pressure", 0.0)
    p0 += 2.0 / 3.0 * (phi0 / V_P) * ini.get("kinetic_energy", 0.0)
    c = Cost()

    def from_dilute(p):
        tj, cool = t_jam_dilute(p, drag, pdamp, p0)
        tau = max(2 * tj, ringing(p, drag), 400.0, hold(job, p))
        c.stage(tau, dt, compress=tj - cool, gas=cool)

    def drop(p_hi, p_lo):
        if p_lo < p_hi / 10:
            tj = 0.63 * t_jam_dilute(p_lo, drag, pdamp, 0.0)[0]
            tau = max(2 * tj, ringing(p_lo, drag), 400.0, hold(job, p_lo))
            c.stage(tau, dt, compress=tj)
        else:
            c.stage(max(ringing(p_lo, drag), 400.0, hold(job, p_lo)), dt)

    def jump_up(p_hi):
        c.stage(max(ringing(p_hi, drag), 400.0, hold(job, p_hi)), dt)

    m = proto["method"]
    if m == "I":
        from_dilute(proto["pressure"])
    elif m == "II":
        from_dilute(proto["p_initial"])
        drop(proto["p_initial"], proto["pressure"])
    elif m == "III":
        from_dilute(proto["p_initial"])
        for k in range(proto["cycles"]):
            if k:
                jump_up(proto["p_initial"])
            drop(proto["p_initial"], proto["pressure"])
    elif m == "IV":
        from_dilute(proto["p_initial"])
        hi, lo, n = proto["p_initial"], proto["pressure"], proto["steps"]
        prev = hi
        for k in range(1, n + 1):
            p = hi - (hi - lo) * k / n
            drop(prev, p)
            prev = p
    elif m == "V":
        from_dilute(proto["p_initial"])
        dphi = proto.get("dphi", 0.01)
        for _ in range(int(math.ceil((0.66 - 0.59) / dphi)) + 1):
            c.stage(500.0, dt)
    return c


SCHEDULER = {"name", "description", "seeds", "max_attempts", "time_limit", "task_time_limit", "threads", "output"}


def axes(obj, path=()):
    """(path, values) of every value of obj, a list being an axis and a value a one-value axis."""
    for k, v in obj.items():
        if isinstance(v, dict):
            yield from axes(v, path + (k,))
        elif isinstance(v, list):
            yield path + (k,), v
        else:
            yield path + (k,), [v]


def put(d, path, v):
    for k in path[:-1]:
        d = d.setdefault(k, {})
    d[path[-1]] = v


def expand(camp):
    """The campaign's jobs (without seeds) as job dicts."""
    common = {k: v for k, v in camp.items() if k not in SCHEDULER and k != "protocols"}
    out = []
    for entry in camp["protocols"]:
        ax = list(axes(common)) + [(("protocol",) + p, v) for p, v in axes(entry)]
        for combo in itertools.product(*[v for _, v in ax]):
            job = {}
            for (path, _), v in zip(ax, combo):
                if path == ("initial_kinetic_energy",):
                    put(job, ("initial", "kinetic_energy"), v)
                else:
                    put(job, path, v)
            out.append(job)
    return out


def plan(path, show_jobs=False):
    camp = json.load(open(path))
    threads = camp.get("threads", 1)
    seeds = camp["seeds"]
    rows = []
    for job in expand(camp):
        c = job_cost(job)
        n = job["n_particles"]
        core_s = n * c.seconds_per_step_per_particle
        speed = SPEEDUP.get(threads, 1.0) if n >= 2048 else 1.0
        wall_s = core_s / speed
        rows.append((job, c, n * c.tau / job.get("dt", 0.02), core_s, wall_s, wall_s * threads))
    jobs = len(rows) * seeds
    psteps = sum(r[2] for r in rows) * seeds
    core_h = sum(r[5] for r in rows) * seeds / 3600
    longest_1 = max(r[3] for r in rows) / 3600
    longest = max(r[4] for r in rows) / 3600
    print(f"{camp['name']}: {jobs} jobs, {psteps:.2e} particle-steps, {core_h:.2f} core-hours; "
          f"longest job {longest_1:.2f} h on one core" + (f", {longest:.2f} h on {threads} threads" if threads > 1 else ""))
    if show_jobs:
        for job, c, ps, core_s, wall_s, _ in rows:
            p = job["protocol"]
            what = " ".join(f"{k}={v}" for k, v in p.items())
            print(f"    N={job['n_particles']} drag={job['barostat']['drag']} pdamp={job['barostat']['pdamp']} "
                  f"{what} ini={job.get('initial', {})} dt={job.get('dt', 0.02)}: {c.tau:.3g} tau, "
                  f"{ps:.2e} p-steps, {core_s / 60:.1f} core-min per seed")
    return jobs, psteps, core_h, longest


def main(argv):
    show = "--jobs" in argv
    files = [a for a in argv if a != "--jobs"]
    if not files:
        files = sorted(glob.glob(os.path.join(os.path.dirname(os.path.abspath(__file__)), "*.json")))
    total = 0.0
    for f in files:
        total += plan(f, show)[2]
    if len(files) > 1:
        print(f"all: {total:.1f} core-hours")


if __name__ == "__main__":
    main(sys.argv[1:])
