/* fuzz_result.c: the scheduler's reader of solver results, gp_result_parse
 * (scheduler/model/result.c). */
#include "fuzz_util.h"

#include "result.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size), err[1024];
    gp_result r;
    if (gp_result_parse(text, &r, err, sizeof err) != 0) {
        fuzz_check_error("gp_result_parse", err);
    } else {
        fuzz_say("gp_result_parse", "accepted");
        FUZZ_REQUIRE(!r.ok || r.n_states > 0, "an ok result without states");
        for (size_t i = 0; i < r.n_states; i++)
            FUZZ_REQUIRE(r.states[i].label && r.states[i].label == r.labels[i], "state %zu without its label", i);
        gp_result_free(&r);
    }
    free(text);
    return 0;
}
