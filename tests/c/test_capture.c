/* SPDX-License-Identifier: MIT */
/* Capture reader and PSS writer (port/common/capture.c): the thesis's
 * table 4.2 example lines, CSV, exact decimal times, and malformed input. */
#include <stdio.h>
#include <string.h>

#include "testutil.h"
#include "capture.h"

/* The first two entries of session 2 as printed in thesis table 4.2. */
static const char thesis_lines[] =
    "21.0001 : -0.193 -0.185 0.044 ((0.085335] -0.699060 -0.705084 -0.083000) 0.054 -0.187 "
    "0.051 ((0.374793] 0.002215 -0.927106 -0.000763)\n"
    "21.0640 : -0.193 -0.185 0.044 ((0.084453] -0.698900 -0.705541 -0.081353) 0.054 -0.187 "
    "0.051 ((0.375382] 0.003061 -0.926860 -0.002957)\n";

static qfc_reader reader; /* large (read buffer): static */

static int open_text(const char *text, qfc_format fmt)
{
    return qfc_open_mem(&reader, text, strlen(text), fmt, "mem");
}

/* Reads text to the end; returns records read, -1 on error (message in
 * reader). */
static int count_records(const char *text, qfc_format fmt)
{
    if (open_text(text, fmt) != 0) return -1;
    qfc_record rec;
    int n = 0, st;
    while ((st = qfc_next(&reader, &rec)) == 1)
        n++;
    return st < 0 ? -1 : n;
}

static void assert_error(const char *text, qfc_format fmt, const char *expected)
{
    assert_int_equal(count_records(text, fmt), -1);
    const char *msg = qfc_error(&reader);
    if (!strstr(msg, expected)) fail_msg("error '%s' lacks '%s'", msg, expected);
}

static void test_thesis_example_lines(void **state)
{
    qfc_record rec;
    for (int fmt = 0; fmt < 2; fmt++) { /* auto and explicit pss */
        assert_int_equal(open_text(thesis_lines, fmt ? QFC_PSS : QFC_AUTO), 0);
        assert_int_equal(qfc_next(&reader, &rec), 1);
        assert_true(rec.t_ns == INT64_C(21000100000));
        assert_int_equal(rec.ndev, 2);
        assert_true(rec.dev[0].has_p && rec.dev[1].has_p);
        assert_true(rec.dev[0].p.x == -0.193f && rec.dev[0].p.y == -0.185f &&
                    rec.dev[0].p.z == 0.044f);
        assert_true(rec.dev[0].q.w == 0.085335f && rec.dev[0].q.x == -0.699060f &&
                    rec.dev[0].q.y == -0.705084f && rec.dev[0].q.z == -0.083000f);
        assert_true(rec.dev[1].p.x == 0.054f && rec.dev[1].p.z == 0.051f);
        assert_true(rec.dev[1].q.w == 0.374793f && rec.dev[1].q.y == -0.927106f &&
                    rec.dev[1].q.z == -0.000763f);
        assert_int_equal(qfc_next(&reader, &rec), 1);
        assert_true(rec.t_ns == INT64_C(21064000000));
        assert_true(rec.dev[1].q.x == 0.003061f && rec.dev[0].q.z == -0.081353f);
        assert_int_equal(qfc_next(&reader, &rec), 0);
        assert_int_equal(qfc_next(&reader, &rec), 0);
        assert_int_equal(reader.format, QFC_PSS);
        qfc_close(&reader);
    }
}

static void test_writer_reproduces_thesis_lines(void **state)
{
    FILE *f = tmpfile();
    assert_non_null(f);
    qfc_record rec;
    assert_int_equal(open_text(thesis_lines, QFC_AUTO), 0);
    while (qfc_next(&reader, &rec) == 1)
        assert_int_equal(qfc_write_pss(f, &rec), 0);
    char back[1024] = {0};
    rewind(f);
    size_t n = fread(back, 1, sizeof back - 1, f);
    fclose(f);
    assert_int_equal(n, strlen(thesis_lines));
    assert_string_equal(back, thesis_lines);
}

static void test_writer_nan_negative_time_and_no_position(void **state)
{
    qfc_record rec;
    memset(&rec, 0, sizeof rec);
    rec.t_ns = -INT64_C(1500050000); /* -1.50005 s rounds half away to -1.5001 */
    rec.ndev = 1;
    rec.dev[0].q = (qf_quat){NAN, NAN, NAN, NAN};
    rec.dev[0].p = (qf_vec3){5.0f, 6.0f, 7.0f};
    rec.dev[0].has_p = 0; /* written as zeros */
    FILE *f = tmpfile();
    assert_non_null(f);
    assert_int_equal(qfc_write_pss(f, &rec), 0);
    rec.ndev = 0;
    assert_int_equal(qfc_write_pss(f, &rec), -1);
    char back[256] = {0};
    rewind(f);
    assert_true(fread(back, 1, sizeof back - 1, f) > 0);
    fclose(f);
    assert_string_equal(back, "-1.5001 : 0.000 0.000 0.000 ((nan] nan nan nan)\n");
}

static void test_seconds_exact(void **state)
{
    static const struct {
        const char *text;
        int64_t ns;
    } ok[] = {
        {"21.0001", INT64_C(21000100000)},
        {"0", 0},
        {"-0", 0},
        {"+3", INT64_C(3000000000)},
        {".5", INT64_C(500000000)},
        {"5.", INT64_C(5000000000)},
        {"1706706424.8986781", INT64_C(1706706424898678100)},
        {"1706706408.530490758", INT64_C(1706706408530490758)},
        {"-0.003678952473958", -INT64_C(3678952)},
        {"866.0666666666666", INT64_C(866066666667)},
        {"1.5e-3", INT64_C(1500000)},
        {"2E+2", INT64_C(200000000000)},
        {"1e9", INT64_C(1000000000000000000)},
        {"0.0000000005", 1},
        {"-0.0000000005", -1},
        {"0.00000000049999", 0},
        {"1e-30", 0},
        {"9223372036.854775807", INT64_MAX},
        {"-9223372036.854775807", -INT64_MAX},
        {"-9223372036.854775808", INT64_MIN}, /* fits: the int64 range is asymmetric */
        {"-9223372036.8547758075", INT64_MIN},
        {"-9.223372036854775808e9", INT64_MIN},
        {"-922337203685477580.8e-8", INT64_MIN},
        {"00000000000000000000000000001", INT64_C(1000000000)},
    };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        int64_t t = -42;
        if (qfc_parse_seconds(ok[i].text, &t) != 0) fail_msg("'%s' rejected", ok[i].text);
        if (t != ok[i].ns) fail_msg("'%s' -> %lld", ok[i].text, (long long)t);
    }
    static const char *const bad[] = {"",    "abc", "1.2.3", "nan",  "inf",  "1e",
                                      "--1", ".",   "1e+",   " 1",   "1 ",   "0x10",
                                      "1,5", "-",   "e5",    "1e5x", "-nan", "+inf"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        int64_t t = 7;
        if (qfc_parse_seconds(bad[i], &t) != -1) fail_msg("'%s' not malformed", bad[i]);
        assert_true(t == 7);
    }
    /* well-formed but beyond int64 ns: out of range (-2), not malformed */
    static const char *const far[] = {"9223372036.854775808",
                                      "9223372036.8547758075",
                                      "-9223372036.854775809",
                                      "-9223372036.8547758085",
                                      "9.3e9",
                                      "-9.3e9",
                                      "1e10",
                                      "1e1000000",
                                      "-1e999999999999",
                                      "18446744073.709551616",
                                      "99999999999999999999",
                                      "9223372037"};
    for (size_t i = 0; i < sizeof far / sizeof far[0]; i++) {
        int64_t t = 7;
        if (qfc_parse_seconds(far[i], &t) != -2) fail_msg("'%s' not out of range", far[i]);
        assert_true(t == 7);
    }
}

/* Every int64 boundary, written in several spellings: the bound itself is
 * accepted exactly, one nanosecond beyond it is out of range, for both
 * signs (the class of the INT64_MIN case, not the one case). */
static void test_seconds_int64_boundaries(void **state)
{
    static const struct {
        int64_t ns;       /* the bound */
        const char *mag;  /* its magnitude's digits */
        const char *over; /* one ns beyond */
    } bound[] = {{INT64_MAX, "9223372036854775807", "9223372036854775808"},
                 {INT64_MIN, "9223372036854775808", "9223372036854775809"}};
    char text[96];
    for (size_t b = 0; b < 2; b++) {
        const char *sign = bound[b].ns < 0 ? "-" : "";
        for (int form = 0; form < 3; form++) {
            for (int over = 0; over < 2; over++) {
                const char *m = over ? bound[b].over : bound[b].mag;
                if (form == 0) /* seconds with 9 decimals */
                    snprintf(text, sizeof text, "%s%.10s.%s", sign, m, m + 10);
                else if (form == 1) /* all digits as ns, exponent -9 */
                    snprintf(text, sizeof text, "%s%se-9", sign, m);
                else /* leading zeros and a scientific mantissa */
                    snprintf(text, sizeof text, "%s000%.1s.%se9", sign, m, m + 1);
                int64_t t = 7;
                const int st = qfc_parse_seconds(text, &t);
                if (over) {
                    if (st != -2) fail_msg("'%s' gave %d, not out of range", text, st);
                    assert_true(t == 7);
                } else {
                    if (st != 0) fail_msg("'%s' gave %d", text, st);
                    if (t != bound[b].ns) fail_msg("'%s' -> %lld", text, (long long)t);
                }
            }
        }
    }
}

static void test_csv_positions_nan_extra_columns(void **state)
{
    const char *text = "\xEF\xBB\xBFt,qw,qx,qy,qz,gyr,px,py,pz,movement\r\n"
                       "# a comment\r\n"
                       "\r\n"
                       "0.5, 1, 0, 0, 0, junk, 0.1, 0.2, 0.3, 1\r\n"
                       "1.000000001,nan,NaN,nan,nan,,nan,nan,nan,\r\n"
                       "1.5e0,-0.5,0.5,0.5,0.5,x,1,2,3,0";
    assert_int_equal(open_text(text, QFC_AUTO), 0);
    qfc_record rec;
    assert_int_equal(qfc_next(&reader, &rec), 1);
    assert_int_equal(reader.format, QFC_CSV);
    assert_true(rec.t_ns == INT64_C(500000000));
    assert_int_equal(rec.ndev, 1);
    assert_true(rec.dev[0].has_p);
    assert_true(rec.dev[0].q.w == 1.0f && rec.dev[0].q.x == 0.0f);
    assert_true(rec.dev[0].p.x == 0.1f && rec.dev[0].p.y == 0.2f && rec.dev[0].p.z == 0.3f);
    assert_int_equal(qfc_next(&reader, &rec), 1);
    assert_true(rec.t_ns == INT64_C(1000000001));
    assert_true(isnan(rec.dev[0].q.w) && isnan(rec.dev[0].q.x) && isnan(rec.dev[0].p.z));
    assert_int_equal(qfc_next(&reader, &rec), 1); /* last line without newline */
    assert_true(rec.t_ns == INT64_C(1500000000));
    assert_true(rec.dev[0].q.w == -0.5f && rec.dev[0].p.z == 3.0f);
    assert_int_equal(qfc_next(&reader, &rec), 0);
    qfc_close(&reader);
}

static void test_csv_without_positions(void **state)
{
    assert_int_equal(open_text("t,qw,qx,qy,qz\n-1,0,1,0,0\n", QFC_CSV), 0);
    qfc_record rec;
    assert_int_equal(qfc_next(&reader, &rec), 1);
    assert_false(rec.dev[0].has_p);
    assert_true(rec.t_ns == -INT64_C(1000000000) && rec.dev[0].q.x == 1.0f);
    assert_int_equal(qfc_next(&reader, &rec), 0);
}

static void test_malformed_inputs(void **state)
{
    assert_error("t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,zero,0\n", QFC_AUTO,
                 "mem:3: malformed number in column qy: 'zero'");
    assert_error("t,qw,qx,qy,qz\n0,1,0,0\n", QFC_AUTO, "mem:2: expected 5 fields");
    assert_error("t,qw,qx,qy,qz\n0,1,0,0,0,9\n", QFC_AUTO, "mem:2: expected 5 fields");
    assert_error("t,qw,qx,qy,qz\n0,1,,0,0\n", QFC_AUTO, "mem:2: malformed number in column qx");
    assert_error("t,qw,qx,qy,qz\nx,1,0,0,0\n", QFC_AUTO, "mem:2: malformed number in column t");
    /* a time beyond int64 ns says so, in both formats */
    assert_error("t,qw,qx,qy,qz\n9.3e9,1,0,0,0\n", QFC_AUTO,
                 "mem:2: number out of range in column t: '9.3e9'");
    assert_error("9.3e9 : 0 0 0 ((1] 0 0 0)\n", QFC_AUTO, "mem:1: time out of range: '9.3e9'");
    assert_error("-9223372036.854775809 : 0 0 0 ((1] 0 0 0)\n", QFC_PSS, "time out of range");
    assert_int_equal(count_records("-9223372036.854775808 : 0 0 0 ((1] 0 0 0)\n", QFC_PSS), 1);
    assert_int_equal(count_records("t,qw,qx,qy,qz\n-9223372036.854775808,1,0,0,0\n", QFC_CSV), 1);
    assert_error("t,qw,qx,qy,qz\n0,1e99,0,0,0\n", QFC_AUTO, "mem:2: number out of range");
    assert_error("t,qx,qw,qy,qz\n", QFC_AUTO, "mem:1: CSV header must start with t,qw,qx,qy,qz");
    assert_error("t,qw,qx\n", QFC_CSV, "mem:1: CSV header must start");
    assert_error("t,qw,qx,qy,qz,px,py\n", QFC_CSV, "mem:1: need all of px,py,pz");
    assert_error("t,qw,qx,qy,qz,px,py,pz,px\n", QFC_CSV, "mem:1: column px appears twice");
    assert_error("hello world\n", QFC_AUTO, "mem:1: cannot tell the format");
    assert_error("1 : 0 0 0 ((1] 0 0 0)\n2 : 0 0 0 ((1] 0 0 0) 0 0 0 ((1] 0 0 0)\n", QFC_AUTO,
                 "mem:2: 2 devices, but earlier records have 1");
    assert_error("1 : 0 0 0 (1] 0 0 0)\n", QFC_PSS, "mem:1: expected '(('");
    assert_error("1 : 0 0 0 ((1 0 0 0)\n", QFC_PSS, "mem:1: expected ']'");
    assert_error("1 : 0 0 0 ((1] 0 0 0\n", QFC_PSS, "mem:1: expected ')', found end of line");
    assert_error("1 : 0 0 ((1] 0 0 0)\n", QFC_PSS, "mem:1: expected translation z, found '('");
    assert_error("1 : 0 0 0 ((1] 0 0.0.0 0)\n", QFC_PSS, "mem:1: malformed quaternion y");
    assert_error("1 :\n", QFC_PSS, "mem:1: no device data");
    assert_error("1 0 0 0 ((1] 0 0 0)\n", QFC_PSS, "mem:1: expected ':'");
    assert_error("t,qw,qx,qy,qz\n", QFC_PSS, "mem:1: malformed time");
    assert_error("\n\nx : 0 0 0 ((1] 0 0 0)\n", QFC_AUTO, "mem:3: malformed time: 'x'");
    /* more than QFC_MAX_DEVICES devices */
    static char many[2048];
    strcpy(many, "1 :");
    for (int d = 0; d <= QFC_MAX_DEVICES; d++)
        strcat(many, " 0 0 0 ((1] 0 0 0)");
    strcat(many, "\n");
    assert_error(many, QFC_AUTO, "mem:1: more than 8 devices");
    /* NUL byte inside a line */
    static const char nul[] = "t,qw,qx,qy,qz\n0,1\0,0,0,0\n";
    assert_int_equal(qfc_open_mem(&reader, nul, sizeof nul - 1, QFC_AUTO, "mem"), 0);
    qfc_record rec;
    assert_int_equal(qfc_next(&reader, &rec), -1);
    assert_non_null(strstr(qfc_error(&reader), "mem:2: NUL byte"));
    assert_int_equal(qfc_next(&reader, &rec), -1); /* sticky */
    /* candump syntax errors */
    assert_error("(1.000000) vcan0 07A8#00\n", QFC_AUTO, "mem:1: candump: expected ID#DATA");
    assert_error("(1.0) vcan0 07A80000#0G\n", QFC_AUTO, "mem:1: candump: bad data bytes");
    assert_error("(1.0) vcan0 07A80000#001122334455667788\n", QFC_CANDUMP, "bad data bytes");
    assert_error("(x) vcan0 07A80000#00\n", QFC_CANDUMP, "bad timestamp");
    /* missing files */
    assert_int_equal(qfc_open(&reader, "/nonexistent/capture.pss", QFC_AUTO), -1);
    assert_non_null(strstr(qfc_error(&reader), "/nonexistent/capture.pss: cannot open"));
}

/* One candump -L line of a frame, as can-utils prints it. */
static size_t candump_line(char *out, size_t cap, double t, const qf_can_frame *f)
{
    int n = snprintf(out, cap, "(%.6f) vcan0 %08X#%s", t, (unsigned)f->id, f->fd ? "#4" : "");
    for (unsigned i = 0; i < f->len; i++)
        n += snprintf(out + n, cap - (size_t)n, "%02X", f->data[i]);
    n += snprintf(out + n, cap - (size_t)n, "\n");
    return (size_t)n;
}

static qf_wire_pose pose_of(uint8_t device, uint32_t seq)
{
    qf_wire_pose p;
    memset(&p, 0, sizeof p);
    p.device = device;
    p.flags = QF_WIRE_F_VALID | QF_WIRE_F_POSITION;
    p.seq = seq;
    p.t_ns = 1000000000LL + (int64_t)seq * 4000000;
    p.p.x = 0.5f * (float)device;
    p.p.y = -0.25f;
    p.p.z = (float)seq;
    p.q.w = 0.6f;
    p.q.x = 0.8f;
    p.q.y = 0.0f;
    p.q.z = (float)device * 0.125f;
    return p;
}

/* Two devices, classic fragments interleaved, FD frames, foreign traffic,
 * a remote frame, an error frame; a lost fragment is a dropout. */
static void test_candump_log(void **state)
{
    static char text[65536];
    size_t n = 0;
    n += (size_t)snprintf(text, sizeof text,
                          "(0.5) vcan0 123#DEADBEEF\n(0.5) vcan0 07A80000#R\n"
                          "(0.5) vcan0 20000004#0000000000000000\n");
    for (uint32_t seq = 0; seq < 4; seq++) {
        qf_can_frame f[2][QF_CAN_FRAGMENTS];
        for (uint8_t d = 0; d < 2; d++) {
            qf_wire_pose p = pose_of(d, seq);
            if (seq == 3) { /* FD */
                assert_int_equal(qf_can_encode_fd(&p, QF_CAN_DEFAULT_BASE, &f[d][0]), QF_WIRE_OK);
            } else {
                assert_int_equal(qf_can_fragment(&p, QF_CAN_DEFAULT_BASE, f[d], QF_CAN_FRAGMENTS),
                                 QF_CAN_FRAGMENTS);
            }
        }
        unsigned nk = seq == 3 ? 1 : QF_CAN_FRAGMENTS;
        for (unsigned k = 0; k < nk; k++)
            for (int d = 0; d < 2; d++) {
                if (seq == 1 && d == 1 && k == 4) continue; /* lost: device 1 of record 1 */
                n += candump_line(text + n, sizeof text - n, 1.0 + seq * 0.004, &f[d][k]);
            }
    }
    assert_int_equal(open_text(text, QFC_AUTO), 0);
    qfc_record rec;
    for (uint32_t seq = 0; seq < 4; seq++) {
        assert_int_equal(qfc_next(&reader, &rec), 1);
        assert_int_equal(rec.ndev, 2);
        assert_true(rec.t_ns == 1000000000LL + (int64_t)seq * 4000000);
        for (uint8_t d = 0; d < 2; d++) {
            qf_wire_pose want = pose_of(d, seq);
            assert_int_equal(rec.dev[d].has_p, 1);
            if (seq == 1 && d == 1) {
                assert_true(rec.dev[d].q.w != rec.dev[d].q.w); /* NaN: a dropout */
                continue;
            }
            assert_true(rec.dev[d].q.w == want.q.w && rec.dev[d].q.z == want.q.z);
            assert_true(rec.dev[d].p.x == want.p.x && rec.dev[d].p.z == want.p.z);
        }
    }
    assert_int_equal(qfc_next(&reader, &rec), 0);
    assert_int_equal(reader.format, QFC_CANDUMP);
}

static void test_line_too_long(void **state)
{
    static char text[3 * QFC_LINE_MAX];
    strcpy(text, "t,qw,qx,qy,qz\n1,1,0,0,0\n2,1,0,0,0");
    size_t n = strlen(text);
    /* pad the third line with blanks to exactly QFC_LINE_MAX - 1 bytes: accepted */
    size_t line3 = n - strlen("2,1,0,0,0");
    memset(text + n, ' ', QFC_LINE_MAX - 1 - (n - line3));
    text[line3 + QFC_LINE_MAX - 1] = '\n';
    text[line3 + QFC_LINE_MAX] = '\0';
    assert_int_equal(count_records(text, QFC_AUTO), 2);
    /* one byte more: rejected with the line number */
    text[line3 + QFC_LINE_MAX - 1] = ' ';
    text[line3 + QFC_LINE_MAX] = '\n';
    text[line3 + QFC_LINE_MAX + 1] = '\0';
    assert_error(text, QFC_AUTO, "mem:3: line longer than 4095 bytes");
    /* same without any newline at all */
    text[line3 + QFC_LINE_MAX] = ' ';
    assert_error(text, QFC_AUTO, "mem:3: line longer than 4095 bytes");
}

static void test_many_lines_cross_buffer_refills(void **state)
{
    /* about 8 buffer fills of lines of varying length */
    static char text[8 * QFC_BUF_SIZE];
    size_t n = (size_t)sprintf(text, "t,qw,qx,qy,qz,px,py,pz\n");
    int lines = 0;
    uint64_t rng = 12345;
    while (n + 200 < sizeof text) {
        int pad = (int)(tu_rand(&rng) * 60);
        n += (size_t)sprintf(text + n, "%d.%03d,%*s0.5,-0.5,0.5,-0.5,%d,0,0\n", lines / 1000,
                             lines % 1000, pad, "", lines);
        lines++;
    }
    assert_int_equal(open_text(text, QFC_AUTO), 0);
    qfc_record rec;
    for (int i = 0; i < lines; i++) {
        assert_int_equal(qfc_next(&reader, &rec), 1);
        assert_true(rec.t_ns == (int64_t)i * 1000000);
        assert_true(rec.dev[0].p.x == (float)i);
        assert_true(rec.dev[0].q.y == 0.5f);
    }
    assert_int_equal(qfc_next(&reader, &rec), 0);
    assert_true(reader.line == lines + 1);
}

static void test_empty_and_blank_inputs(void **state)
{
    assert_int_equal(count_records("", QFC_AUTO), 0);
    assert_int_equal(count_records("\n\n# only comments\n   \n", QFC_AUTO), 0);
    assert_int_equal(count_records("t,qw,qx,qy,qz\n", QFC_AUTO), 0);
    assert_int_equal(qfc_open_mem(&reader, NULL, 0, QFC_AUTO, NULL), 0);
    qfc_record rec;
    assert_int_equal(qfc_next(&reader, &rec), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_thesis_example_lines),
        cmocka_unit_test(test_seconds_int64_boundaries),
        cmocka_unit_test(test_writer_reproduces_thesis_lines),
        cmocka_unit_test(test_writer_nan_negative_time_and_no_position),
        cmocka_unit_test(test_seconds_exact),
        cmocka_unit_test(test_csv_positions_nan_extra_columns),
        cmocka_unit_test(test_csv_without_positions),
        cmocka_unit_test(test_malformed_inputs),
        cmocka_unit_test(test_line_too_long),
        cmocka_unit_test(test_candump_log),
        cmocka_unit_test(test_many_lines_cross_buffer_refills),
        cmocka_unit_test(test_empty_and_blank_inputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
