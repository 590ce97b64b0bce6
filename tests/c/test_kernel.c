/* SPDX-License-Identifier: MIT */
#include <string.h>

#include "testutil.h"

static void assert_taps(const float *got, const double *want, int n, double tol)
{
    for (int k = 0; k < n; k++)
        assert_float_equal(got[k], want[k], tol);
}

static void test_binomial(void **state)
{
    float a[QF_MAX_TAPS];
    assert_int_equal(qf_kernel_binomial(4, a, QF_MAX_TAPS), QF_OK);
    const double b4[] = {1 / 16.0, 4 / 16.0, 6 / 16.0, 4 / 16.0, 1 / 16.0};
    assert_taps(a, b4, 5, 1e-9);
    assert_int_equal(qf_kernel_binomial(0, a, QF_MAX_TAPS), QF_OK);
    assert_float_equal(a[0], 1.0, 0.0);
    /* the largest order still sums to one and is symmetric */
    assert_int_equal(qf_kernel_binomial(QF_MAX_TAPS - 1, a, QF_MAX_TAPS), QF_OK);
    double sum = 0;
    for (int k = 0; k < QF_MAX_TAPS; k++)
        sum += a[k];
    assert_float_equal(sum, 1.0, 1e-6);
    assert_float_equal(a[3], a[QF_MAX_TAPS - 4], 0.0);
    assert_int_equal(qf_kernel_binomial(-1, a, QF_MAX_TAPS), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_binomial(QF_MAX_TAPS, a, QF_MAX_TAPS + 1), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_binomial(4, a, 4), QF_ERR_PARAM); /* 5 taps need cap 5 */
    assert_int_equal(qf_kernel_binomial(4, NULL, 5), QF_ERR_NULL);
}

static void test_truncate(void **state)
{
    const float k[] = {1, 2, 3, 4};
    float out[4];
    assert_int_equal(qf_kernel_truncate(k, 4, 2, out), QF_OK);
    const double want[] = {1 / 3.0, 2 / 3.0};
    assert_taps(out, want, 2, 1e-7);
    const float zero_sum[] = {1, -1, 5};
    assert_int_equal(qf_kernel_truncate(zero_sum, 3, 2, out), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_truncate(zero_sum, 3, 3, out), QF_OK);
    const float bad[] = {1, NAN};
    assert_int_equal(qf_kernel_truncate(bad, 2, 2, out), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_truncate(k, 4, 0, out), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_truncate(k, 4, 5, out), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_truncate(k, 0, 0, out), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_truncate(NULL, 4, 2, out), QF_ERR_NULL);
}

static void test_asymmetric(void **state)
{
    float a[QF_MAX_TAPS];
    int r = -5;
    /* thesis fig. 4.15: first 5 taps of the order-6 binomial, a[-3..1] */
    assert_int_equal(qf_kernel_asymmetric_binomial(4, a, QF_MAX_TAPS, &r), QF_OK);
    const double want4[] = {1 / 57.0, 6 / 57.0, 15 / 57.0, 20 / 57.0, 15 / 57.0};
    assert_taps(a, want4, 5, 1e-7);
    assert_int_equal(r, 1);
    assert_int_equal(qf_kernel_asymmetric_binomial(2, a, QF_MAX_TAPS, &r), QF_OK);
    const double want2[] = {1 / 7.0, 3 / 7.0, 3 / 7.0};
    assert_taps(a, want2, 3, 1e-7);
    assert_int_equal(r, 0);
    assert_int_equal(qf_kernel_asymmetric_binomial(8, a, QF_MAX_TAPS, &r), QF_OK);
    assert_int_equal(r, 2);
    assert_int_equal(qf_kernel_asymmetric_binomial(20, a, QF_MAX_TAPS, &r), QF_OK);
    assert_int_equal(qf_kernel_asymmetric_binomial(3, a, QF_MAX_TAPS, &r), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_asymmetric_binomial(0, a, QF_MAX_TAPS, &r), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_asymmetric_binomial(22, a, QF_MAX_TAPS, &r), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_asymmetric_binomial(4, a, 4, &r), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_asymmetric_binomial(4, a, QF_MAX_TAPS, NULL), QF_ERR_NULL);
}

static void test_window(void **state)
{
    const float k[] = {1, 2, 1, 7};
    float a[QF_MAX_TAPS];
    int past = -1, future = -1;
    assert_int_equal(qf_kernel_window(k, 3, -1, a, &past, &future), QF_OK);
    const double want[] = {0.25, 0.5, 0.25};
    assert_taps(a, want, 3, 1e-7);
    assert_int_equal(past, 1);
    assert_int_equal(future, 1);
    /* even length, symmetric request: R rounded down, L = R + 1 */
    assert_int_equal(qf_kernel_window(k, 4, -1, a, &past, &future), QF_OK);
    assert_int_equal(past, 2);
    assert_int_equal(future, 1);
    assert_int_equal(qf_kernel_window(k, 4, 0, a, &past, &future), QF_OK);
    assert_int_equal(past, 3);
    assert_int_equal(future, 0);
    assert_int_equal(qf_kernel_window(k, 1, -1, a, &past, &future), QF_OK);
    assert_int_equal(past + future, 0);
    assert_int_equal(qf_kernel_window(k, 4, 4, a, &past, &future), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_window(k, 4, -2, a, &past, &future), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_window(k, 0, -1, a, &past, &future), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_window(k, QF_MAX_TAPS + 1, -1, a, &past, &future), QF_ERR_PARAM);
    const float zero_sum[] = {1, -2, 1};
    assert_int_equal(qf_kernel_window(zero_sum, 3, -1, a, &past, &future), QF_ERR_PARAM);
    const float inf[] = {1, INFINITY, 1};
    assert_int_equal(qf_kernel_window(inf, 3, -1, a, &past, &future), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_window(k, 3, -1, a, NULL, &future), QF_ERR_NULL);
}

static void test_offset_mask_fig_3_3(void **state)
{
    /* [a-2..a2] -> [-a-2, -(a-2 + a-1), a1 + a2, a2] */
    const float a[] = {0.1f, 0.15f, 0.3f, 0.25f, 0.2f};
    float b[QF_MAX_TAPS];
    assert_int_equal(qf_kernel_offset_mask(a, 2, 2, b), QF_OK);
    const double want[] = {-0.1, -(0.1 + 0.15), 0.25 + 0.2, 0.2};
    assert_taps(b, want, 4, 1e-7);
    /* asymmetric L = 3, R = 1: three past entries, one future */
    qf_kernel_offset_mask(a, 3, 1, b);
    const double want31[] = {-0.1, -0.25, -0.55, 0.2};
    assert_taps(b, want31, 4, 1e-7);
    /* causal R = 0: only past entries */
    qf_kernel_offset_mask(a, 4, 0, b);
    const double want40[] = {-0.1, -0.25, -0.55, -0.8};
    assert_taps(b, want40, 4, 1e-7);
    assert_int_equal(qf_kernel_offset_mask(a, -1, 2, b), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_offset_mask(a, 20, 13, b), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_offset_mask(NULL, 2, 2, b), QF_ERR_NULL);
}

static void test_set_keys(void **state)
{
    float kernel[QF_MAX_TAPS] = {0};
    int length = 5, future = -1;
    assert_int_equal(qf_kernel_set(kernel, &length, &future, "kernel", "1,2,3"), QF_OK);
    assert_int_equal(length, 3);
    assert_float_equal(kernel[2], 3.0, 0.0);
    assert_int_equal(future, -1);
    assert_int_equal(qf_kernel_set(kernel, &length, &future, "future", "1"), QF_OK);
    assert_int_equal(future, 1);
    assert_int_equal(qf_kernel_set(kernel, &length, &future, "binomial", "2"), QF_OK);
    assert_int_equal(length, 3);
    assert_int_equal(future, -1);
    assert_float_equal(kernel[1], 0.5, 0.0);
    assert_int_equal(qf_kernel_set(kernel, &length, &future, "asymmetric", "4"), QF_OK);
    assert_int_equal(length, 5);
    assert_int_equal(future, 1);
    assert_float_equal(kernel[3], 20 / 57.0, 1e-7);

    const char *bad[][2] = {
        {"kernel", ""},       {"kernel", "1,,2"}, {"kernel", "1,nan"}, {"kernel", "1;2"},
        {"future", "x"},      {"future", "-2"},   {"future", "33"},    {"future", "1.5"},
        {"binomial", "-1"},   {"binomial", "33"}, {"binomial", "two"}, {"asymmetric", "3"},
        {"asymmetric", "22"}, {"taps", "3"},      {"kernel", "1,inf"}, {"asymmetric", "4.0"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        float before[QF_MAX_TAPS];
        for (int k = 0; k < QF_MAX_TAPS; k++)
            before[k] = kernel[k];
        assert_int_equal(qf_kernel_set(kernel, &length, &future, bad[i][0], bad[i][1]),
                         QF_ERR_PARAM);
        assert_int_equal(length, 5);
        assert_int_equal(future, 1);
        assert_memory_equal(before, kernel, sizeof before);
    }
    char many[256] = "1";
    for (int k = 1; k <= QF_MAX_TAPS; k++)
        strcat(many, ",1");
    assert_int_equal(qf_kernel_set(kernel, &length, &future, "kernel", many), QF_ERR_PARAM);
    assert_int_equal(qf_kernel_set(kernel, &length, &future, NULL, "1"), QF_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_binomial),
        cmocka_unit_test(test_truncate),
        cmocka_unit_test(test_asymmetric),
        cmocka_unit_test(test_window),
        cmocka_unit_test(test_offset_mask_fig_3_3),
        cmocka_unit_test(test_set_keys),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
