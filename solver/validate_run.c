/* validate_run.c: the validation mode of granpack-solve (see validate_run.h). */
#include "validate_run.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <time.h>
#include <stdlib.h>
#include <string.h>

#include "integrate.h"
#include "isa.h"
#include "lammps_io.h"
#include "stress.h"

typedef struct {
    const char *data, *dump, *thermo, *write_data;
    long steps, dump_every, thermo_every, threads;
    int stress_set;
    gp_stress_mode stress;
    int fixed_box;
    double pressure, pdamp, drag, dt, mu, kn, kt, gamma_n, gamma_t, skin;
} options;

void gp_validate_usage(FILE *out)
{
    fprintf(out,
            "Validation mode (compare step by step with lmp):\n"
            "  granpack-solve --data FILE --steps N [--stress tri|tri-couple|ortho|iso|none]\n"
            "                 [--pressure P] [--pdamp T] [--drag D] [--dt DT] [--friction MU]\n"
            "                 [--kn K] [--kt K] [--gamma-n G] [--gamma-t G] [--skin S]\n"
            "                 [--dump FILE [--dump-every K]] [--thermo FILE [--thermo-every K]]\n"
            "                 [--write-data FILE] [--threads N]\n"
            "  Reads a LAMMPS data file (atom_style sphere, triclinic, Velocities with angular\n"
            "  velocities), runs N steps (stress 'none' keeps the box fixed) and writes a LAMMPS\n"
            "  dump custom file (id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz)\n"
            "  and a thermo file (step time volume pxx pyy pzz pxy pxz pyz ke lx ly lz xy xz yz);\n"
            "  --write-data writes the final state as a LAMMPS data file; --threads runs the\n"
            "  step on N threads, or auto (the numbers do not depend on it).\n"
            "  Defaults: pressure 1e-3, pdamp 2.25, drag 0, dt 0.02, friction 0, kn = kt = 1,\n"
            "  gamma-n = gamma-t = 0.5, skin 0.3, every 1.\n");
}

static int bad_option(const char *opt, const char *what, const char *value)
{
    fprintf(stderr, "granpack-solve: --%s: %s, got '%s'\n", opt, what, value);
    return 2;
}

static int number_option(const char *opt, const char *s, double min, int strict, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v) || (strict ? !(v > min) : !(v >= min))) {
        char what[64];
        snprintf(what, sizeof what, "must be a finite number %s %g", strict ? ">" : ">=", min);
        return bad_option(opt, what, s);
    }
    *out = v;
    return 0;
}

static int count_option(const char *opt, const char *s, long min, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < min) {
        char what[64];
        snprintf(what, sizeof what, "must be an integer >= %ld", min);
        return bad_option(opt, what, s);
    }
    *out = v;
    return 0;
}

static int stress_option(const char *s, options *o)
{
    static const struct { const char *name; gp_stress_mode mode; } modes[] = {
        {"tri", GP_STRESS_TRI}, {"tri-couple", GP_STRESS_TRI_COUPLE},
        {"ortho", GP_STRESS_ORTHO}, {"iso", GP_STRESS_ISO}};
    if (strcmp(s, "none") == 0) {
        o->fixed_box = 1;
        return 0;
    }
    for (size_t k = 0; k < sizeof modes / sizeof modes[0]; k++)
        if (strcmp(s, modes[k].name) == 0) {
            o->stress = modes[k].mode;
            return 0;
        }
    return bad_option("stress", "unknown stress mode (expected tri, tri-couple, ortho, iso or none)", s);
}

static int parse_options(int argc, char **argv, options *o)
{
    static const struct option longopts[] = {
        {"data", required_argument, 0, 'D'},     {"steps", required_argument, 0, 'n'},
        {"stress", required_argument, 0, 's'},   {"pressure", required_argument, 0, 'P'},
        {"pdamp", required_argument, 0, 'T'},    {"drag", required_argument, 0, 'g'},
        {"dt", required_argument, 0, 't'},       {"friction", required_argument, 0, 'm'},
        {"kn", required_argument, 0, 'k'},       {"kt", required_argument, 0, 'K'},
        {"gamma-n", required_argument, 0, 'a'},  {"gamma-t", required_argument, 0, 'b'},
        {"skin", required_argument, 0, 'S'},     {"dump", required_argument, 0, 'd'},
        {"dump-every", required_argument, 0, 'e'}, {"thermo", required_argument, 0, 'o'},
        {"thermo-every", required_argument, 0, 'E'}, {"write-data", required_argument, 0, 'W'},
        {"threads", required_argument, 0, 'j'},
        {0, 0, 0, 0}};
    *o = (options){.steps = -1, .dump_every = 1, .thermo_every = 1, .threads = 1, .stress = GP_STRESS_TRI,
                   .pressure = 1e-3, .pdamp = 2.25, .dt = 0.02, .kn = 1, .kt = 1,
                   .gamma_n = 0.5, .gamma_t = 0.5, .skin = 0.3};
    optind = 1;
    int c, rc = 0;
    while (rc == 0 && (c = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
        switch (c) {
        case 'D': o->data = optarg; break;
        case 'n': rc = count_option("steps", optarg, 0, &o->steps); break;
        case 's': rc = stress_option(optarg, o); break;
        case 'P': rc = number_option("pressure", optarg, 0.0, 1, &o->pressure); break;
        case 'T': rc = number_option("pdamp", optarg, 0.0, 1, &o->pdamp); break;
        case 'g': rc = number_option("drag", optarg, 0.0, 0, &o->drag); break;
        case 't': rc = number_option("dt", optarg, 0.0, 1, &o->dt); break;
        case 'm': rc = number_option("friction", optarg, 0.0, 0, &o->mu); break;
        case 'k': rc = number_option("kn", optarg, 0.0, 1, &o->kn); break;
        case 'K': rc = number_option("kt", optarg, 0.0, 1, &o->kt); break;
        case 'a': rc = number_option("gamma-n", optarg, 0.0, 0, &o->gamma_n); break;
        case 'b': rc = number_option("gamma-t", optarg, 0.0, 0, &o->gamma_t); break;
        case 'S': rc = number_option("skin", optarg, 0.0, 1, &o->skin); break;
        case 'd': o->dump = optarg; break;
        case 'e': rc = count_option("dump-every", optarg, 1, &o->dump_every); break;
        case 'o': o->thermo = optarg; break;
        case 'E': rc = count_option("thermo-every", optarg, 1, &o->thermo_every); break;
        case 'W': o->write_data = optarg; break;
        case 'j':
            if (strcmp(optarg, "auto") == 0) {
                o->threads = -1; /* by the particles, once read */
                break;
            }
            rc = count_option("threads", optarg, 1, &o->threads);
            if (!rc && o->threads > 256)
                rc = bad_option("threads", "must be at most 256", optarg);
            break;
        default: fprintf(stderr, "granpack-solve: unknown option (see --help)\n"); return 2;
        }
    }
    if (rc)
        return rc;
    if (optind < argc) {
        fprintf(stderr, "granpack-solve: unexpected argument '%s' in validation mode\n", argv[optind]);
        return 2;
    }
    if (!o->data || o->steps < 0) {
        fprintf(stderr, "granpack-solve: validation mode needs --data FILE and --steps N\n");
        return 2;
    }
    return 0;
}

static void write_thermo_row(FILE *f, const gp_sim *s)
{
    double k[6], pt[6];
    gp_stress_kinetic_tensor(&s->p, k);
    gp_stress_pressure_tensor(k, s->virial, &s->box, pt);
    const gp_box *b = &s->box;
    fprintf(f, "%ld %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
            s->step, s->time, gp_box_volume(b), pt[0], pt[1], pt[2], pt[3], pt[4], pt[5],
            gp_stress_translational_ke(&s->p), b->h[0], b->h[1], b->h[2], b->xy, b->xz, b->yz);
}

static FILE *open_output(const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        fprintf(stderr, "granpack-solve: %s: cannot write: %s\n", path, strerror(errno));
    return f;
}

/* ", governed: 12 % of steps on one thread, 3 changes" when a governor ran. */
static const char *governed_text(const gp_sim *s, char *buf, size_t len)
{
    const gp_governor *g = s->governor;
    if (!g || g->total_steps == 0)
        return "";
    snprintf(buf, len, " (governed: %.0f %% of steps on one thread, %ld changes)",
             100.0 * (double)g->steps_on_one / (double)g->total_steps, g->changes);
    return buf;
}

static int write_outputs(const options *o, const gp_sim *s, FILE *dump, FILE *thermo)
{
    if (dump && s->step % o->dump_every == 0 && gp_lammps_write_dump_frame(dump, s->step, &s->box, &s->p, s->threads)) {
        fprintf(stderr, "granpack-solve: %s: out of memory writing the dump\n", o->dump);
        return 1;
    }
    if (thermo && s->step % o->thermo_every == 0)
        write_thermo_row(thermo, s);
    return 0;
}

static int run(const options *o, gp_sim *s)
{
    FILE *dump = o->dump ? open_output(o->dump) : NULL;
    char *dump_buffer = dump ? gp_lammps_stream_buffer(dump) : NULL;
    FILE *thermo = o->thermo ? open_output(o->thermo) : NULL;
    int rc = 0;
    if ((o->dump && !dump) || (o->thermo && !thermo))
        rc = 1;
    if (thermo)
        fprintf(thermo, "# step time volume pxx pyy pzz pxy pxz pyz ke lx ly lz xy xz yz\n");
    gp_sim_status st = rc ? GP_SIM_OK : gp_sim_setup(s);
    if (!rc && st == GP_SIM_OK)
        rc = write_outputs(o, s, dump, thermo);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; !rc && st == GP_SIM_OK && k < o->steps; k++) {
        st = gp_sim_step(s);
        if (st == GP_SIM_OK)
            rc = write_outputs(o, s, dump, thermo);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    char gov[96];
    double loop = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    double mom[3];
    gp_particles_momentum(&s->p, mom);
    /* The run's cost and sanity checks, CoMD style. */
    if (!rc && st == GP_SIM_OK)
        printf("granpack-solve: %ld steps of %d particles in %.3f s (loop), %.4f us/particle-step, "
               "%.4g particle-steps/s; %ld rebuilds, %ld flips, %ld near-list builds (%d entries), "
               "|momentum| %.2e; %s path, %d threads%s\n",
               o->steps, s->p.n, loop, o->steps ? 1e6 * loop / ((double)o->steps * s->p.n) : 0.0,
               loop > 0 ? (double)o->steps * s->p.n / loop : 0.0, s->rebuilds, s->flips,
               s->contacts.near.builds, s->contacts.near.n,
               sqrt(mom[0] * mom[0] + mom[1] * mom[1] + mom[2] * mom[2]), gp_isa_name(gp_isa_active()),
               s->governor ? s->governor->max : s->threads > 1 ? s->threads : 1, governed_text(s, gov, sizeof gov));
    if (st != GP_SIM_OK) {
        fprintf(stderr, "granpack-solve: %s: step %ld: %s\n", o->data, s->step, gp_sim_status_text(st));
        rc = 1;
    }
    if (!rc && o->write_data && gp_lammps_write_data(o->write_data, &s->box, &s->p, "granpack-solve validation run", s->threads)) {
        fprintf(stderr, "granpack-solve: %s: cannot write: %s\n", o->write_data, strerror(errno));
        rc = 1;
    }
    if (dump && fclose(dump))
        rc = 1;
    free(dump_buffer);
    if (thermo && fclose(thermo))
        rc = 1;
    return rc;
}

int gp_validate_main(int argc, char **argv)
{
    options o;
    int rc = parse_options(argc, argv, &o);
    if (rc)
        return rc;
    gp_sim s;
    memset(&s, 0, sizeof s);
    char err[512];
    /* The file is read on the run's threads (auto: the cores', as the
     * particle count is not known yet). */
    const int read_threads = o.threads < 0 ? gp_cores_available() : (int)o.threads;
    if (gp_lammps_read_data(o.data, &s.box, &s.p, read_threads, err, sizeof err)) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        return 2;
    }
    s.law = (gp_contact_law){o.kn, o.kt, o.gamma_n, o.gamma_t, o.mu, o.dt};
    s.skin = o.skin;
    s.barostat_on = !o.fixed_box;
    s.threads = o.threads < 0 ? gp_threads_auto(s.p.n, gp_cores_available()) : (int)o.threads;
    gp_governor governor;
    int governed = gp_governor_from_env(&governor, s.threads, err, sizeof err);
    if (governed < 0) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        gp_sim_free(&s);
        return 2;
    }
    s.governor = governed ? &governor : NULL;
    if (s.barostat_on)
        gp_barostat_init(&s.baro, o.stress, o.pressure, o.pdamp, o.drag, o.dt, s.p.n, &s.box);
    rc = run(&o, &s);
    gp_sim_free(&s);
    return rc;
}
