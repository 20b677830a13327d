#!/usr/bin/python3
"""lmp_pack.py: one packing made by LAMMPS (the reference implementation),
by the same protocol and the same jamming criterion as granpack-solve.

    lmp_pack.py --n 500 --seed 3 --mu 0.2 --pressure 1e-3 [--p-initial 1e-1]
                [--ke 7.5e-4] [--pdamp 2.25] [--drag 0] [--hold-time T]
                [--hold-pressure-time PT] [--max-time T] --data OUT.data
                [--log OUT.log]

Placement is `create_atoms random` (overlaps allowed: the job's "overlapping"
placement) at phi0 = 0.05 in a cube, diameter 1, mass 1, dt 0.02,
gran/hooke/history with kn = kt = 1, gamma_n = gamma_t = 0.5, and
fix nph/sphere tri, Pdamp 2.25, pchain 0, ptemp 1, drag 0 (--pdamp and
--drag set them: the job's barostat.pdamp and barostat.drag, LAMMPS's drag
keyword, which multiplies the cell's strain rates by 1 - dt drag / Pdamp at
each cell half-kick as granpack's barostat does).  With
--p-initial the packing first jams there (method II).  With --ke the initial
velocities are Gaussian with zero momentum and exactly that translational
kinetic energy per particle.  --hold-time and --hold-pressure-time are the
job's jamming.hold_time and hold_pressure_time (docs/physics.md section 5):
each stage runs at least max(hold time, hold pressure time / P) and ends at
the first check after that which finds it jammed; --max-time is
jamming.max_time.

LAMMPS runs in chunks of one check interval, fix vector recording phi and the
barostat's pressure tensor at every step; after each chunk the detector of
solver/jamming.c (ported below, same defaults as the job schema) decides.
Prints one JSON line: phi, time and t_jam of the final stage, and its steps;
with a hold also the final stage's time_jammed and phi_jammed (its first
jamming), as granpack-solve's result states.
"""
import argparse
import json
import math
import sys

from lammps import lammps

DT = 0.02
PDAMP = 2.25
PHI0 = 0.05
KE_TOL, STRESS_TOL, SHEAR_TOL, PHI_TOL = 1e-4, 1e-2, 1e-3, 1e-4
CHECK_INTERVAL, WINDOW = 10.0, 200.0
LOG_TIME_STENCIL = 0.1


class JamDetector:
    """solver/jamming.c, sample for sample: one observe() per check interval
    with the ranges LAMMPS' fix vector collected over its steps (and the step
    before them, as jamming.c seeds each interval with the last step)."""

    def __init__(self, pdamp=PDAMP):
        self.pdamp = pdamp
        self.t, self.ke, self.iv = [], [], []
        self.peak = -1
        self.best_slope = 0.0
        self.t_jam = math.nan
        # The first check that found the stage jammed; from then on t_jam stays.
        self.t_jammed = self.phi_jammed = math.nan

    def _track_inflection(self, p_target):
        k = len(self.t) - 1
        if not math.isnan(self.t_jammed) or self.t[k] <= self.pdamp or not self.ke[k] > 0:
            return
        if not math.isnan(self.t_jam) and self.ke[k] < KE_TOL * p_target:
            return
        if self.peak < 0 or self.ke[k] > self.ke[self.peak]:
            self.peak, self.best_slope, self.t_jam = k, 0.0, math.nan
            return
        lt = math.log(self.t[k])
        j = k - 1
        while j > self.peak and math.log(self.t[j - 1]) >= lt - LOG_TIME_STENCIL:
            j -= 1
        if j < self.peak or not self.ke[j] > 0 or self.t[j] <= 0:
            return
        dl = lt - math.log(self.t[j])
        if dl <= 0:
            return
        slope = (math.log(self.ke[k]) - math.log(self.ke[j])) / dl
        if slope < self.best_slope:
            self.best_slope = slope
            self.t_jam = math.sqrt(self.t[k] * self.t[j])

    def sample(self, t, ke, p_target, phi_lo, phi_hi, stress_held, shear_mean, phi):
        """A check at stage time t; the interval's phi range, whether the
        diagonal stress criterion held at each of its steps, its mean
        P_xy, P_xz, P_yz (every interval has the same number of steps), and
        phi at the check's step."""
        if not self._jammed(t, ke, p_target, phi_lo, phi_hi, stress_held, shear_mean):
            return False
        if math.isnan(self.t_jammed):
            self.t_jammed, self.phi_jammed = t, phi
        return True

    def _jammed(self, t, ke, p_target, phi_lo, phi_hi, stress_held, shear_mean):
        """jamming.c's criterion at this check (which it records)."""
        self.t.append(t)
        self.ke.append(ke)
        self.iv.append((phi_lo, phi_hi, stress_held, shear_mean))
        self._track_inflection(p_target)
        if t <= self.pdamp or t < WINDOW or math.isnan(self.t_jam) or t < 2.0 * self.t_jam:
            return False
        if not ke < KE_TOL * p_target:
            return False
        back = math.ceil(WINDOW / CHECK_INTERVAL - 1e-9)
        if len(self.iv) < back:
            return False
        last = self.iv[-back:]
        if not all(v[2] for v in last):
            return False
        for a in range(3):
            if not abs(sum(v[3][a] for v in last) / back) < SHEAR_TOL * p_target:
                return False
        return max(v[1] for v in last) - min(v[0] for v in last) < PHI_TOL


def setup(lmp, args):
    side = (args.n * math.pi / 6.0 / PHI0) ** (1.0 / 3.0)
    for line in [
        "units lj", "atom_style sphere", "boundary p p p", "comm_modify vel yes",
        f"region cell prism 0 {side!r} 0 {side!r} 0 {side!r} 0 0 0 units box",
        "create_box 1 cell",
        f"create_atoms 1 random {args.n} {args.seed + 1000} NULL",
        f"set type 1 diameter 1.0 density {6.0 / math.pi!r}",
        f"pair_style gran/hooke/history 1.0 1.0 0.5 0.5 {args.mu!r} 1",
        "pair_coeff * *",
        "neighbor 0.3 bin", "neigh_modify delay 0 every 1 check yes",
        f"timestep {DT}",
        "compute ke all ke",
        "variable ke equal c_ke",
        "variable vol equal vol",
    ] + [f"variable {c} equal {c}" for c in ("pxx", "pyy", "pzz", "pxy", "pxz", "pyz")] + [
        "thermo_style custom step c_ke pxx pyy pzz pxy pxz pyz vol",
        "thermo_modify norm no",
        f"thermo {round(CHECK_INTERVAL / DT)}",
    ]:
        lmp.command(line)
    if args.ke > 0:
        temp = 2.0 * args.ke * args.n / (3 * args.n - 3)
        lmp.command(f"velocity all create 1.0 {args.seed + 2000} dist gaussian mom yes rot no")
        lmp.command(f"velocity all scale {temp!r}")


PRESSURE = ("pxx", "pyy", "pzz", "pxy", "pxz", "pyz")


def jam(lmp, n, p_target, args):
    """Runs at target p_target until jammed at or after the stage's hold;
    returns (stage time, detector, steps).  Each chunk is a run with setup
    (pre yes), so that new fix vectors record every step of it from the setup
    step on."""
    lmp.command(f"fix baro all nph/sphere tri {p_target!r} {p_target!r} {args.pdamp!r} "
                f"pchain 0 ptemp 1 drag {args.drag!r}")
    for a, c in enumerate(PRESSURE):
        lmp.command(f"variable b{c} equal c_baro_press[{a + 1}]")
    series = ("vol",) + tuple("b" + c for c in PRESSURE)
    for v in series:
        lmp.command(f"variable {v}_lo equal min(f_obs_{v})")
        lmp.command(f"variable {v}_hi equal max(f_obs_{v})")
        lmp.command(f"variable {v}_mean equal ave(f_obs_{v})")
    chunk = round(CHECK_INTERVAL / DT)
    det = JamDetector(args.pdamp)
    hold = stage_hold(args, p_target)
    steps = 0
    while steps * DT < args.max_time:
        for v in series:
            lmp.command(f"fix obs_{v} all vector 1 v_{v}")
        lmp.command(f"run {chunk} pre yes post no")
        steps += chunk
        lo = {v: lmp.extract_variable(f"{v}_lo") for v in series}
        hi = {v: lmp.extract_variable(f"{v}_hi") for v in series}
        shear_mean = [lmp.extract_variable(f"b{c}_mean") for c in PRESSURE[3:]]
        for v in series:
            lmp.command(f"unfix obs_{v}")
        tol = STRESS_TOL * p_target
        held = all(hi["b" + c] - p_target < tol and p_target - lo["b" + c] < tol for c in PRESSURE[:3])
        c = n * math.pi / 6.0
        if det.sample(steps * DT, lmp.extract_variable("ke") / n, p_target,
                      c / hi["vol"], c / lo["vol"], held, shear_mean,
                      c / lmp.extract_variable("vol")) and steps * DT >= hold:
            lmp.command("unfix baro")
            return steps * DT, det, steps
    again = "" if math.isnan(det.t_jammed) else \
        f" again after its hold of {hold} tau (it jammed at {det.t_jammed} tau)"
    raise RuntimeError(f"did not jam at P = {p_target}{again} within {args.max_time} tau")


def stage_hold(args, p_target):
    """The stage's least time: job.c's gp_job_stage_hold."""
    if args.hold_pressure_time == 0:
        return args.hold_time
    return max(args.hold_time, args.hold_pressure_time / p_target)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--mu", type=float, required=True)
    ap.add_argument("--pressure", type=float, required=True)
    ap.add_argument("--p-initial", type=float, default=0.0)
    ap.add_argument("--ke", type=float, default=0.0)
    ap.add_argument("--pdamp", type=float, default=PDAMP)
    ap.add_argument("--drag", type=float, default=0.0)
    ap.add_argument("--hold-time", type=float, default=0.0)
    ap.add_argument("--hold-pressure-time", type=float, default=0.0)
    ap.add_argument("--max-time", type=float, default=2e5)
    ap.add_argument("--data", required=True)
    ap.add_argument("--log", default="none")
    args = ap.parse_args()
    # As granpack-solve refuses them (job.c): a hold that could never end.
    if not args.hold_time >= 0 or not args.hold_pressure_time >= 0:
        ap.error("--hold-time and --hold-pressure-time must be >= 0")
    if not args.pdamp > 0 or not args.drag >= 0:
        ap.error("--pdamp must be > 0 and --drag >= 0")
    if not stage_hold(args, args.pressure) < args.max_time:
        ap.error(f"the hold at --pressure {args.pressure} is {stage_hold(args, args.pressure)} tau, "
                 f"must be < --max-time {args.max_time}")
    lmp = lammps(cmdargs=["-log", args.log, "-screen", "none", "-nocite"])
    setup(lmp, args)
    total = 0
    if args.p_initial > 0:
        total += jam(lmp, args.n, args.p_initial, args)[2]
    time, det, steps = jam(lmp, args.n, args.pressure, args)
    total += steps
    lmp.command(f"write_data {args.data}")
    phi = args.n * math.pi / 6.0 / lmp.extract_variable("vol")
    out = {"seed": args.seed, "phi": phi, "time": time, "t_jam": det.t_jam, "steps": total}
    if args.hold_time > 0 or args.hold_pressure_time > 0:
        out.update(time_jammed=det.t_jammed, phi_jammed=det.phi_jammed)
    print(json.dumps(out))
    lmp.close()


if __name__ == "__main__":
    try:
        main()
    except RuntimeError as e:
        print(f"lmp_pack.py: {e}", file=sys.stderr)
        sys.exit(1)
