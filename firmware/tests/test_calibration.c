/* Calibration apply: the model of docs/protocol.md on hand-computed cases, and on the shared
 * vectors of tests/vectors/calibration when they exist (written by the calibration work in
 * wasm-fusion; skipped while absent). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "app/calibration.h"
#include "vector_json.h"

static void test_identity_passes_counts_through(void **state) {
    (void)state;
    calibration_t c;
    calibration_identity(&c);
    assert_true(calibration_valid(&c));
    const int16_t acc[3] = {100, -200, 16384}, gyr[3] = {5, -6, 7}, mag[3] = {-1000, 2000, 300};
    calibrated_t o;
    calibration_apply(&c, acc, gyr, mag, &o);
    for (int k = 0; k < 3; k++) {
        assert_true(o.acc_g[k] == (float)acc[k]);
        assert_true(o.gyr_counts[k] == (float)gyr[k]);
        assert_true(o.mag[k] == (float)mag[k]);
    }
}

static void test_model(void **state) {
    (void)state;
    calibration_t c;
    calibration_identity(&c);
    /* X: scale 1/16384 with an x←y cross term, offsets in the last row. */
    for (int i = 0; i < 12; i++) c.acc_x[i] = 0.0f;
    c.acc_x[0] = 1.0f / 16384, c.acc_x[3] = 0.5f / 16384; /* row y, column x */
    c.acc_x[4] = 1.0f / 16384, c.acc_x[8] = 1.0f / 16384;
    c.acc_x[9] = 0.01f, c.acc_x[10] = -0.02f, c.acc_x[11] = 0.03f;
    c.gyr_offset[0] = 10.0f, c.gyr_sigma[0] = 2.0f, c.gyr_sigma[1] = 2.0f;
    c.mag_mr0[0] = 100.0f, c.mag_mr[0] = 2.0f, c.mag_mr[1] = 1.0f; /* row 0 mixes x and y */
    c.crc = calibration_crc(&c);
    const int16_t acc[3] = {16384, 16384, -16384}, gyr[3] = {15, 5, 7}, mag[3] = {150, 10, 0};
    calibrated_t o;
    calibration_apply(&c, acc, gyr, mag, &o);
    assert_float_equal(o.acc_g[0], 1.0 + 0.5 + 0.01, 1e-6);
    assert_float_equal(o.acc_g[1], 1.0 - 0.02, 1e-6);
    assert_float_equal(o.acc_g[2], -1.0 + 0.03, 1e-6);
    assert_float_equal(o.gyr_counts[0], 0.0, 0); /* |15 − 10| < 3σ = 6 */
    assert_float_equal(o.gyr_counts[1], 0.0, 0); /* |5| < 6 */
    assert_float_equal(o.gyr_counts[2], 7.0, 0); /* σ = 0: no dead band */
    assert_float_equal(o.mag[0], 2.0 * 50 + 10, 1e-4);
    assert_float_equal(o.mag[1], 10.0, 1e-4);
}

static void test_validity(void **state) {
    (void)state;
    calibration_t c;
    calibration_identity(&c);
    c.acc_x[0] = NAN;
    c.crc = calibration_crc(&c);
    assert_false(calibration_valid(&c));
    calibration_identity(&c);
    c.crc ^= 1;
    assert_false(calibration_valid(&c));
    calibration_identity(&c);
    c.format = 3;
    c.crc = calibration_crc(&c);
    assert_false(calibration_valid(&c));
    /* Format 2 is valid, its matrix finite and covered by the CRC. */
    calibration_identity(&c);
    c.format = CAL_FORMAT_GYR_MATRIX;
    c.gyr_m[1] = 0.01f;
    c.crc = calibration_crc(&c);
    assert_true(calibration_valid(&c));
    c.gyr_m[1] = 0.02f;
    assert_false(calibration_valid(&c));
    c.gyr_m[1] = INFINITY;
    c.crc = calibration_crc(&c);
    assert_false(calibration_valid(&c));
}

/* The block's length and CRC follow its format: a format-1 block is the 144 bytes it always was
 * (the matrix not on the wire, the identity when read), a format-2 block 180 with the matrix
 * before the CRC; CAL_SET of the other format's length is bad_length. */
static void test_format_2_block_layout(void **state) {
    (void)state;
    calibration_t c;
    calibration_identity(&c);
    msg_t m = {.type = MSG_CAL_SET, .u.cal_set = c}, back;
    uint8_t buf[MSG_MAX_PAYLOAD_LEN];
    assert_int_equal(msg_pack(&m, buf), CALIBRATION_LEN);
    assert_int_equal(msg_unpack(PROTOCOL_VERSION, MSG_CAL_SET, buf, CALIBRATION_LEN, &back), MSG_OK);
    assert_true(back.u.cal_set.gyr_m[0] == 1.0f && back.u.cal_set.gyr_m[1] == 0.0f && back.u.cal_set.gyr_m[8] == 1.0f);
    assert_int_equal(msg_unpack(PROTOCOL_VERSION, MSG_CAL_SET, buf, CALIBRATION_FORMAT_2_LEN, &back),
                     MSG_ERR_BAD_LENGTH);
    c.format = CAL_FORMAT_GYR_MATRIX;
    c.gyr_m[0] = 1.03f, c.gyr_m[5] = -0.012f;
    c.crc = calibration_crc(&c);
    m.u.cal_set = c;
    assert_int_equal(msg_pack(&m, buf), CALIBRATION_FORMAT_2_LEN);
    assert_int_equal(msg_unpack(PROTOCOL_VERSION, MSG_CAL_SET, buf, CALIBRATION_LEN, &back), MSG_ERR_BAD_LENGTH);
    assert_int_equal(msg_unpack(PROTOCOL_VERSION, MSG_CAL_SET, buf, CALIBRATION_FORMAT_2_LEN, &back), MSG_OK);
    assert_memory_equal(back.u.cal_set.gyr_m, c.gyr_m, sizeof c.gyr_m);
    assert_true(calibration_valid(&back.u.cal_set));
    /* Applied after the offset and the dead band: one axis 1000 counts out mixes into the others. */
    const int16_t zero[3] = {0, 0, 0}, gyr[3] = {1000, 0, 0};
    calibrated_t o;
    c.gyr_m[3] = 0.02f;
    calibration_apply(&c, zero, gyr, zero, &o);
    assert_float_equal(o.gyr_counts[0], 1030.0f, 1e-3f);
    assert_float_equal(o.gyr_counts[1], 20.0f, 1e-3f);
    assert_float_equal(o.gyr_counts[2], 0.0f, 1e-6f);
}

/* The shared vectors of tests/vectors/calibration (format "marg-calibration-vectors/1",
 * written by wasm-fusion's calibration module): one file per sensor, its coefficients and
 * raw → calibrated cases, with and without the dead band. Skipped while the folder is absent. */
static double num_at(const cJSON *a, int i) { return cJSON_GetArrayItem(a, i)->valuedouble; }

static void expect_near(const char *what, int k, double got, double want, double tol) {
    if (fabs(got - want) > tol * fmax(1.0, fabs(want))) fail_msg("%s[%d]: %.9g, expected %.9g", what, k, got, want);
}

static int check_sensor_file(const char *path) {
    cJSON *v = vj_read_file(path);
    assert_non_null(v);
    const cJSON *fmt = cJSON_GetObjectItem(v, "format"), *sensor = cJSON_GetObjectItem(v, "sensor");
    if (!cJSON_IsString(fmt) || strcmp(fmt->valuestring, "marg-calibration-vectors/1") != 0 ||
        !cJSON_IsString(sensor)) {
        printf("%s: unknown format, skipped\n", path);
        cJSON_Delete(v);
        return 0;
    }
    const cJSON *cal = cJSON_GetObjectItem(v, "calibration");
    double tol = cJSON_GetObjectItem(v, "tolerance")->valuedouble;
    calibration_t c;
    calibration_identity(&c);
    double rad_s_per_raw = 1.0;
    const char *s = sensor->valuestring;
    if (strcmp(s, "accelerometer") == 0) {
        const cJSON *m = cJSON_GetObjectItem(cal, "matrix");
        for (int r = 0; r < 4; r++)
            for (int k = 0; k < 3; k++) c.acc_x[r * 3 + k] = (float)num_at(cJSON_GetArrayItem(m, r), k);
        for (int k = 0; k < 3; k++) c.acc_sigma_g[k] = (float)num_at(cJSON_GetObjectItem(cal, "sigma_g"), k);
    } else if (strcmp(s, "gyroscope") == 0) {
        rad_s_per_raw = cJSON_GetObjectItem(cal, "rad_s_per_raw")->valuedouble;
        for (int k = 0; k < 3; k++) {
            c.gyr_offset[k] = (float)num_at(cJSON_GetObjectItem(cal, "offset"), k);
            c.gyr_sigma[k] = (float)num_at(cJSON_GetObjectItem(cal, "sigma"), k);
        }
        /* G, when the file has it (the format-2 model). */
        const cJSON *g = cJSON_GetObjectItem(cal, "gain");
        if (g) {
            c.format = CAL_FORMAT_GYR_MATRIX;
            for (int r = 0; r < 3; r++)
                for (int k = 0; k < 3; k++) c.gyr_m[r * 3 + k] = (float)num_at(cJSON_GetArrayItem(g, r), k);
        }
    } else if (strcmp(s, "magnetometer") == 0) {
        const cJSON *m = cJSON_GetObjectItem(cal, "soft_iron");
        for (int r = 0; r < 3; r++)
            for (int k = 0; k < 3; k++) c.mag_mr[r * 3 + k] = (float)num_at(cJSON_GetArrayItem(m, r), k);
        for (int k = 0; k < 3; k++) c.mag_mr0[k] = (float)num_at(cJSON_GetObjectItem(cal, "hard_iron"), k);
    } else {
        printf("%s: unknown sensor %s, skipped\n", path, s);
        cJSON_Delete(v);
        return 0;
    }
    int n = 0;
    for (const cJSON *t = cJSON_GetObjectItem(v, "cases")->child; t; t = t->next, n++) {
        int16_t raw[3];
        for (int k = 0; k < 3; k++) raw[k] = (int16_t)num_at(cJSON_GetObjectItem(t, "raw"), k);
        for (int deadband = 0; deadband < 2; deadband++) {
            const cJSON *want = cJSON_GetObjectItem(t, deadband ? "calibrated_deadband" : "calibrated");
            if (!want) continue;
            c.flags = deadband ? (CAL_ACC_DEADBAND | CAL_GYR_DEADBAND) : 0;
            calibrated_t o;
            calibration_apply(&c, raw, raw, raw, &o);
            for (int k = 0; k < 3; k++) {
                double got = s[0] == 'a' ? o.acc_g[k] : s[0] == 'g' ? o.gyr_counts[k] * rad_s_per_raw : o.mag[k];
                expect_near(s, k, got, num_at(want, k), tol);
            }
        }
    }
    printf("%s: %d cases of the %s model agree\n", path, n, s);
    cJSON_Delete(v);
    return n > 0;
}

static void test_shared_vectors(void **state) {
    (void)state;
    char **paths;
    size_t n = vj_list_dir(VECTORS_DIR "/calibration", &paths);
    if (n == 0) {
        printf("tests/vectors/calibration absent: skipped\n");
        skip();
    }
    int used = 0;
    for (size_t i = 0; i < n; i++) used += check_sensor_file(paths[i]);
    vj_free_list(paths, n);
    if (!used) skip();
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identity_passes_counts_through),
        cmocka_unit_test(test_model),
        cmocka_unit_test(test_validity),
        cmocka_unit_test(test_format_2_block_layout),
        cmocka_unit_test(test_shared_vectors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
