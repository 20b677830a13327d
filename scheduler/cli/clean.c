/* cli/clean.c: granpack clean --outputs: removes the output files
 * (outputs.h) of one campaign, OUTPUTS/CAMPAIGN, or of all, OUTPUTS
 * (--dir, $GRANPACK_OUTPUTS or DB.outputs), and says each file it removed.  Jobs stay done: their results
 * are in the database; the files are not. */
#include "cli.h"
#include "outputs.h"
#include "store.h"
#include "util.h"

#include <errno.h>
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char usage[] =
    "usage: granpack clean --outputs [--db FILE] [--dir DIR] (--campaign ID | --all)\n\n"
    "Removes the output files a campaign's \"output\" asked for (LAMMPS data files,\n"
    "time series, trajectories): DB.outputs/CAMPAIGN/ for --campaign, all of\n"
    "DB.outputs/ for --all, printing each file removed and a count.  Jobs stay done,\n"
    "with their results.  Refused (exit 2) while a job of the campaign (of any, with\n"
    "--all) is running, as its solver is writing there; an interrupted job queued\n"
    "with a checkpoint then starts afresh (same result) and writes its files again.\n"
    "Each point's point.json (its parameters) goes with its files, uncounted.\n";

static long removed_files, failures;

static int remove_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)ftw;
    if (flag == FTW_DP) {
        if (rmdir(path) != 0) {
            gp_cli_error("clean", "%s: %s", path, strerror(errno));
            failures++;
        }
        return 0;
    }
    if (unlink(path) != 0) {
        gp_cli_error("clean", "%s: %s", path, strerror(errno));
        failures++;
        return 0;
    }
    const char *base = strrchr(path, '/');
    if (strcmp(base ? base + 1 : path, GP_OUTPUTS_POINT_FILE) == 0)
        return 0; /* the parameters of a point, no output file */
    printf("removed %s\n", path);
    removed_files++;
    return 0;
}

int gp_cmd_clean(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *outputs_dir = NULL;
    int outputs = 0, all = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_FLAG("outputs", &outputs, "remove output files (the only thing clean removes)"),
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "the campaign (id or name)"),
        GP_CLI_OPT_FLAG("all", &all, "every campaign's"),
        GP_CLI_OPT_STRING("dir", &outputs_dir, "DIR",
                          "the outputs directory the runs wrote to (granpack run --outputs; default "
                          "$GRANPACK_OUTPUTS, else DB.outputs)"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "clean", .usage = usage, .options = opts, .no_args = 1};
    int rc = gp_cli_parse(&c, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    if (!outputs)
        return gp_cli_usage("clean", "say what to remove: --outputs");
    if (!campaign == !all)
        return gp_cli_usage("clean", "give --campaign ID or --all (and not both)");
    const char *path = gp_cli_db_path(db);
    gp_store *s;
    long long id = 0;
    rc = gp_cli_open_campaign("clean", path, GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    gp_campaign_counts *v;
    size_t n;
    if (gp_store_counts(s, id, &v, &n) != 0) {
        gp_cli_error("clean", "%s", gp_store_errmsg(s));
        gp_store_close(s);
        return GP_EXIT_FAIL;
    }
    gp_store_close(s);
    char name[128] = "";
    long long running = 0;
    for (size_t i = 0; i < n; i++)
        running += v[i].n[GP_JOB_RUNNING];
    if (campaign && n > 0)
        snprintf(name, sizeof name, "%s", v[0].name);
    int bad_name = campaign && n > 0 && !gp_util_name_ok(v[0].name);
    free(v);
    /* A name from a database edited by hand ("../x") must not lead the
     * removal out of DB.outputs. */
    if (bad_name) {
        gp_cli_error("clean", "%s: campaign %lld's name \"%s\" is no campaign name (letters, digits, "
                     "'_', '.', '-'): not a directory under %s.outputs", path, id, name, path);
        return GP_EXIT_USAGE;
    }
    if (running > 0) {
        gp_cli_error("clean", "%lld job%s of %s %s running and writing there: stop the run first",
                     running, running == 1 ? "" : "s", campaign ? name : "the database",
                     running == 1 ? "is" : "are");
        return GP_EXIT_USAGE;
    }
    char dir[4096], target[4096 + 160];
    if (gp_outputs_dir(path, outputs_dir, dir, sizeof dir) != 0) {
        gp_cli_error("clean", "outputs directory: %s", strerror(errno));
        return GP_EXIT_FAIL;
    }
    snprintf(target, sizeof target, "%s%s%s", dir, campaign ? "/" : "", campaign ? name : "");
    removed_files = failures = 0;
    if (access(target, F_OK) == 0 && nftw(target, remove_one, 16, FTW_DEPTH | FTW_PHYS) != 0) {
        gp_cli_error("clean", "%s: %s", target, strerror(errno));
        return GP_EXIT_FAIL;
    }
    printf("removed %ld output file%s of %s%s\n", removed_files, removed_files == 1 ? "" : "s",
           campaign ? "campaign " : "all campaigns", campaign ? name : "");
    return failures ? GP_EXIT_FAIL : GP_EXIT_OK;
}
