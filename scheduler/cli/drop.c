/* cli/drop.c: granpack drop: takes points out of a campaign's results (or
 * back in, --undo) without deleting anything: a point fixed by another
 * setting, or one that is not wanted after all, leaves table, export,
 * report and the results view, and its queued jobs are cancelled; its jobs,
 * attempts and files stay, and the drop is a campaign version of its own
 * (granpack show --campaign NAME lists it). */
#include "cli.h"
#include "store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char usage[] =
    "usage: granpack drop [--db FILE] --campaign ID [--where LIST] [--undo]\n\n"
    "Drops points from a campaign's results: those matching --where, or all of the\n"
    "campaign's.  A dropped point leaves granpack table, export, report and the view\n"
    "results; its queued jobs are cancelled, so that granpack run neither runs nor counts\n"
    "them.  Nothing is deleted: its jobs, attempts and output files stay (granpack show,\n"
    "granpack jobs), and the drop is recorded as a new version of the campaign, with\n"
    "the command as its source (granpack show --campaign ID).  --undo takes the points\n"
    "back in (a version too); jobs the drop cancelled stay cancelled (granpack retry).\n"
    "A submission of the campaign's file again leaves dropped points dropped.\n";

static const char epilogue[] =
    "Exit status: 0, 1 when no point changed (all already dropped, or with --undo none\n"
    "was) or on an error, 2 for an unknown campaign or a --where that matches nothing.\n";

int gp_cmd_drop(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *where = NULL;
    int undo = 0, first;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "the campaign (id or name)"),
        GP_CLI_OPT_STRING("where", &where, "LIST",
                          "only the points with these values: AXIS=VALUE pairs separated by ',' (as "
                          "granpack retry --where; seed selects no point)"),
        GP_CLI_OPT_FLAG("undo", &undo, "take the points back into the results"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "drop", .usage = usage, .options = opts, .epilogue = epilogue};
    int rc = gp_cli_parse(&c, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (first != argc)
        return gp_cli_usage("drop", "unexpected argument \"%s\"", argv[first]);
    if (!campaign)
        return gp_cli_usage("drop", "say which campaign: --campaign ID");
    if (where && strstr(where, "seed="))
        return gp_cli_usage("drop", "--where: a point has every seed; seed selects no point");
    gp_store *s;
    long long id;
    rc = gp_cli_open_campaign("drop", gp_cli_db_path(db), 0, campaign, &s, &id);
    if (rc != 0)
        return rc;
    long long *ids = NULL;
    size_t n = 0;
    if (where) {
        rc = gp_cli_where("drop", s, id, where, &ids, &n);
        if (rc == 0 && n == 0) {
            gp_cli_error("drop", "no point of campaign %s matches --where %s", campaign, where);
            rc = GP_EXIT_USAGE;
        }
    }
    char source[1024];
    snprintf(source, sizeof source, "granpack drop%s%s%s", undo ? " --undo" : "", where ? " --where " : "",
             where ? where : "");
    long long points = 0, cancelled = 0;
    if (rc == 0 && gp_store_drop(s, id, ids, n, undo, source, &points, &cancelled) != 0) {
        gp_cli_error("drop", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0) {
        printf("%s %lld point%s of campaign %s", undo ? "took back" : "dropped", points, points == 1 ? "" : "s",
               campaign);
        if (cancelled)
            printf(" (%lld queued job%s cancelled)", cancelled, cancelled == 1 ? "" : "s");
        printf("\n");
        if (points == 0) {
            gp_cli_error("drop", "no point to %s: %s", undo ? "take back" : "drop",
                         undo ? "none of them is dropped" : "all of them are dropped already");
            rc = GP_EXIT_FAIL;
        }
    }
    free(ids);
    gp_store_close(s);
    return rc;
}
