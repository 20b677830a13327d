/* fuzz_selector.c: the selectors of the commands (issue 28 item 3): the one
 * parser of ids, gp_util_parse_id (scheduler/model/util.c), and --campaign's
 * lookup, gp_store_find_campaign (scheduler/queue/submit.c), on a scratch
 * database of a few campaigns whose names look like ids.  A name selects
 * exactly its campaign; else only digits, 1 to LLONG_MAX, select the
 * campaign of that id; anything else selects nothing, with a one-line
 * error.  The database is made once, in $TMPDIR, and removed at exit. */
#include "fuzz_util.h"

#include <limits.h>
#include <sqlite3.h>

#include "queue/store.h"
#include "util.h"

static const struct {
    long long id;
    const char *name;
} campaigns[] = {{1, "alpha"}, {2, "1st-try"}, {3, "2"}, {7, "007"}, {9, "9223372036854775807"}};
#define N_CAMPAIGNS (sizeof campaigns / sizeof campaigns[0])

static char dir[4096], db_path[4200];
static gp_store *store;

static void remove_db(void)
{
    if (store)
        gp_store_close(store);
    static const char *const suffix[] = {"", "-wal", "-shm"};
    char p[4300];
    for (size_t i = 0; i < 3; i++) {
        snprintf(p, sizeof p, "%s%s", db_path, suffix[i]);
        unlink(p);
    }
    rmdir(dir);
}

static void make_db(void)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/granpack-fuzz-selector-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir))
        abort();
    snprintf(db_path, sizeof db_path, "%s/g.db", dir);
    char err[512];
    if (gp_store_open(db_path, GP_STORE_CREATE, &store, err, sizeof err) != 0) {
        fprintf(stderr, "fuzz_selector: %s\n", err);
        abort();
    }
    gp_store_close(store);
    store = NULL;
    sqlite3 *h;
    if (sqlite3_open(db_path, &h) != SQLITE_OK)
        abort();
    for (size_t i = 0; i < N_CAMPAIGNS; i++) {
        char *sql = sqlite3_mprintf("INSERT INTO campaigns (id, name, spec, seeds, max_attempts, time_limit,"
                                    " submitted) VALUES (%lld, %Q, '{}', 1, 1, 1, 0)",
                                    campaigns[i].id, campaigns[i].name);
        if (sqlite3_exec(h, sql, NULL, NULL, NULL) != SQLITE_OK)
            abort();
        sqlite3_free(sql);
    }
    sqlite3_close(h);
    if (gp_store_open(db_path, GP_STORE_READONLY, &store, err, sizeof err) != 0)
        abort();
    atexit(remove_db);
}

/* The id the text writes, by another route than the parser's: 1 to 19
 * digits after leading zeros, compared as strings with LLONG_MAX's; 0 for
 * none. */
static long long reference_id(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || strspn(s, "0123456789") != n)
        return 0;
    while (*s == '0')
        s++;
    n = strlen(s);
    if (n == 0 || n > 19 || (n == 19 && strcmp(s, "9223372036854775807") > 0))
        return 0;
    return strtoll(s, NULL, 10);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!store)
        make_db();
    char *text = fuzz_text(data, size);
    long long id = -1, want = reference_id(text);
    int rc = gp_util_parse_id(text, &id);
    FUZZ_REQUIRE(rc == (want ? 0 : -1), "\"%s\": gp_util_parse_id %d", text, rc);
    FUZZ_REQUIRE(want ? id == want : id == -1, "\"%s\": id %lld, not %lld", text, id, want);

    long long expect = 0, found = -1;
    for (size_t i = 0; i < N_CAMPAIGNS && !expect; i++)
        if (strcmp(campaigns[i].name, text) == 0)
            expect = campaigns[i].id;
    for (size_t i = 0; i < N_CAMPAIGNS && !expect && want; i++)
        if (campaigns[i].id == want)
            expect = want;
    rc = gp_store_find_campaign(store, text, &found);
    if (expect) {
        FUZZ_REQUIRE(rc == 0 && found == expect, "\"%s\": campaign %lld (rc %d), not %lld", text, found, rc, expect);
    } else {
        FUZZ_REQUIRE(rc != 0 && found == -1, "\"%s\" selected campaign %lld", text, found);
        char line[1024];
        gp_util_one_line(gp_store_errmsg(store), line, sizeof line);
        fuzz_check_error("gp_store_find_campaign", line);
    }
    free(text);
    return 0;
}
