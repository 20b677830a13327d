/* fuzz_checkpoint.c: the checkpoint reader, gp_checkpoint_read
 * (solver/checkpoint.c), reading the input from a memory file as a
 * checkpoint of one of the jobs of tests/fuzz/checkpoint-jobs/ (the one whose
 * echo the input's header names, else the first).
 *
 * The input's last 8 bytes are replaced by the FNV-1a checksum of the rest
 * before it is read: the reader refuses a file whose checksum is wrong
 * before it looks at any field, so without this almost every mutation would
 * stop there (tests/test_hardening.c covers damaged sums).  To reproduce a
 * finding with granpack-solve, write the fixed-up file: run the harness on
 * it with GP_FUZZ_WRITE_CHECKPOINT=FILE.  Likewise the header's solver
 * revision is replaced by this build's (the reader refuses another
 * revision's checkpoint, and the revision changes with every commit, so a
 * stored corpus would otherwise stop there); every other header field is
 * the input's.
 *
 * A checkpoint the reader accepts is then resumed as granpack-solve resumes
 * one: the protocol is continued (gp_protocol_run, stopped before its first
 * step: the stage's set-up when it was not started) and one time step taken,
 * so that a checkpoint that passes the reader's checks but that the solver
 * cannot continue from is found too. */
#include "fuzz_util.h"

#include <cjson/cJSON.h>

#include "checkpoint.h"
#include "job_json.h"
#include "provenance.h"
#include "checkpoint_jobs.h" /* generated from tests/fuzz/checkpoint-jobs/ *.json: checkpoint_jobs[] */
#include "protocol.h"

#define N_JOBS (sizeof checkpoint_jobs / sizeof checkpoint_jobs[0])
/* checkpoint.c's header: magic, format, byte order, the count and 11
 * record sizes, then the revision's length at REV_AT and its bytes, the job
 * hash and the job echo's length and bytes. */
#define REV_AT (8 + 3 * 4 + 11 * 4)
#define HEADER_BYTES (REV_AT + 4)
#define TRAILER_BYTES 8

static gp_job jobs[N_JOBS];
static char *keys[N_JOBS];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    for (size_t k = 0; k < N_JOBS; k++) {
        char err[1024];
        if (gp_job_parse(checkpoint_jobs[k], "checkpoint job", &jobs[k], err, sizeof err) != 0) {
            fprintf(stderr, "fuzz_checkpoint: %s\n", err);
            abort();
        }
        cJSON *echo = gp_job_to_json(&jobs[k]);
        keys[k] = echo ? cJSON_PrintUnformatted(echo) : NULL;
        cJSON_Delete(echo);
        if (!keys[k])
            abort();
    }
    return 0;
}

static uint64_t fnv1a(const uint8_t *b, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t k = 0; k < n; k++)
        h = (h ^ b[k]) * 0x100000001b3ULL;
    return h;
}

/* The input with its revision replaced by this build's, when its header
 * gets that far (else as it is); *size is updated. */
static uint8_t *with_our_revision(const uint8_t *data, size_t *size)
{
    const char *ours = gp_provenance_revision();
    uint32_t rev_len, our_len = (uint32_t)strlen(ours);
    size_t n = *size;
    if (n >= HEADER_BYTES && memcmp(data, "GPCKPT\0\n", 8) == 0) {
        memcpy(&rev_len, data + REV_AT, 4);
        if (rev_len <= n - HEADER_BYTES) {
            size_t rest = n - HEADER_BYTES - rev_len;
            uint8_t *buf = malloc(HEADER_BYTES + our_len + rest);
            if (!buf)
                abort();
            memcpy(buf, data, REV_AT);
            memcpy(buf + REV_AT, &our_len, 4);
            memcpy(buf + HEADER_BYTES, ours, our_len);
            memcpy(buf + HEADER_BYTES + our_len, data + HEADER_BYTES + rev_len, rest);
            *size = HEADER_BYTES + our_len + rest;
            return buf;
        }
    }
    uint8_t *buf = malloc(n ? n : 1);
    if (!buf)
        abort();
    if (n)
        memcpy(buf, data, n);
    return buf;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *buf = with_our_revision(data, &size);
    /* Where the job echo starts when the revision is ours. */
    const size_t key_at = HEADER_BYTES + strlen(gp_provenance_revision()) + 8 + 4;
    if (size >= HEADER_BYTES + TRAILER_BYTES) {
        uint64_t sum = fnv1a(buf, size - TRAILER_BYTES);
        memcpy(buf + size - TRAILER_BYTES, &sum, sizeof sum);
    }
    size_t which = 0;
    for (size_t k = 0; k < N_JOBS; k++) {
        size_t len = strlen(keys[k]);
        if (size >= key_at + len && memcmp(buf + key_at, keys[k], len) == 0)
            which = k;
    }
    const char *save = getenv("GP_FUZZ_WRITE_CHECKPOINT");
    if (save) {
        FILE *f = fopen(save, "wb");
        if (!f || fwrite(buf, 1, size, f) != size || fclose(f) != 0)
            perror(save);
    }
    char path[64], err[1024];
    fuzz_file(buf, size, path, sizeof path);
    free(buf);

    const gp_job *job = &jobs[which];
    gp_sim s;
    gp_protocol_pos pos;
    gp_outcome out;
    gp_checkpoint_extra extra;
    memset(&s, 0, sizeof s);
    memset(&pos, 0, sizeof pos);
    memset(&out, 0, sizeof out);
    memset(&extra, 0, sizeof extra);
    int rc = gp_checkpoint_read(path, job, keys[which], &s, &pos, &out, &extra, err, sizeof err);
    FUZZ_REQUIRE(rc == 0 || rc == -1, "gp_checkpoint_read returned %d", rc);
    if (rc != 0) {
        fuzz_check_error("gp_checkpoint_read", err);
    } else {
        fuzz_say("gp_checkpoint_read", "accepted");
        volatile int stop = 1;
        gp_protocol_io io = {&stop, NULL, NULL, NULL, 0.0, NULL};
        s.threads = 1;
        if (gp_protocol_run(&s, job, &pos, &out, &io) == 2)
            gp_sim_step(&s);
    }
    gp_sim_free(&s);
    gp_protocol_pos_free(&pos);
    gp_outcome_free(&out);
    return 0;
}
