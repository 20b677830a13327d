/* test_main.h: the main() of a cmocka test program, written once.
 *
 * GP_TEST_MAIN(name, setup, teardown, cmocka_unit_test(a), ...) defines
 * main() to run the listed tests as one cmocka group called name, with the
 * group setup and teardown given (NULL for none), and to return cmocka's
 * count of failed tests.  Include it after <cmocka.h>. */
#ifndef GP_TEST_MAIN_H
#define GP_TEST_MAIN_H

#define GP_TEST_MAIN(name, setup, teardown, ...)                               \
    int main(void)                                                             \
    {                                                                          \
        const struct CMUnitTest gp_tests_[] = {__VA_ARGS__};                   \
        return cmocka_run_group_tests_name(name, gp_tests_, setup, teardown);  \
    }

#endif
