/* The simulated sensor's motion and error model (sim/sim_motion.c, sim/lsm9ds0_sim.c): the six
 * positions of the paper held by a pose, raw = M · ideal + offset through the real driver, the
 * noise level, the body rate of every profile against the derivative of its orientation, the
 * tumble's coverage of the sphere, turns between poses (SIM_TURN) and the tap (SIM_TAP). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "drivers/lsm9ds0.h"
#include "sim/lsm9ds0_sim.h"

#define H 0.70710678f
#define ONE_G_COUNTS (1000.0 / 0.061)
#define PI 3.14159265358979323846
#define DEG (PI / 180.0)
#define DEVICE_SETTLED_US 200000u /* the gyroscope's filter has settled after power-up */

static uint64_t t_now_us;
static uint64_t now_us(void) { return t_now_us; }

/* The six positions of the paper's Table I (wasm-fusion calibration::Position names), sensor-to-NWU,
 * and the axis that reads +1 g (sign +1) or −1 g. Also in tests/e2e/harness.mjs (SIX_POSES). */
static const struct {
    const char *name;
    float q[4];
    int axis, sign;
} six[] = {
    {"Z up", {1, 0, 0, 0}, 2, 1},     {"Z down", {0, 1, 0, 0}, 2, -1}, {"Y up", {H, H, 0, 0}, 1, 1},
    {"Y down", {H, -H, 0, 0}, 1, -1}, {"X up", {H, 0, -H, 0}, 0, 1},   {"X down", {H, 0, H, 0}, 0, -1},
};

static void qmul_d(const double a[4], const double b[4], double o[4]) {
    o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

/* Angle of the rotation between a and b, from the vector part of a* ⊗ b (acos of the dot
 * product would lose half the digits near 0). */
static double angle_deg(const double a[4], const float b[4]) {
    const double ac[4] = {a[0], -a[1], -a[2], -a[3]}, bd[4] = {b[0], b[1], b[2], b[3]};
    double d[4];
    qmul_d(ac, bd, d);
    return 2.0 * atan2(sqrt(d[1] * d[1] + d[2] * d[2] + d[3] * d[3]), fabs(d[0])) / DEG;
}

/* R(q)ᵀ e: an earth vector in sensor axes (written independently of the simulator's code). */
static void earth_in_sensor(const float q[4], const double e[3], double v[3]) {
    const double qc[4] = {q[0], -q[1], -q[2], -q[3]}, p[4] = {0, e[0], e[1], e[2]}, qd[4] = {q[0], q[1], q[2], q[3]};
    double t[4], r[4];
    qmul_d(qc, p, t);
    qmul_d(t, qd, r);
    for (int k = 0; k < 3; k++) v[k] = r[k + 1];
}

static void test_six_poses_read_one_g(void **state) {
    (void)state;
    for (size_t i = 0; i < sizeof six / sizeof six[0]; i++) {
        sim_motion_config_t m = {0};
        sim_motion_set_pose(&m, six[i].q, 5000);
        sim_reading_t r;
        sim_motion_at(&m, 2000000, &r);
        for (int k = 0; k < 3; k++) {
            assert_float_equal(r.acc_g[k], k == six[i].axis ? six[i].sign : 0.0f, 1e-6f);
            assert_float_equal(r.gyr_dps[k], 0.0f, 0.0f);
        }
        /* Through the register-level chip and the driver, with noise: the mean is ±1 g. */
        lsm9ds0_sim_t sim;
        t_now_us = 0;
        lsm9ds0_sim_init(&sim, now_us);
        sim_motion_set_pose(&sim.motion, six[i].q, 0);
        lsm9ds0_t s;
        assert_int_equal(lsm9ds0_init(&s, lsm9ds0_sim_g(&sim), lsm9ds0_sim_xm(&sim), &lsm9ds0_default_config),
                         LSM9DS0_OK);
        double mean[3] = {0};
        const int n = 2000;
        for (int j = 0; j < n; j++) {
            t_now_us = LSM9DS0_FIRST_DATA_US + 10000u * (uint64_t)j; /* from the first conversion on */
            lsm9ds0_raw_t raw;
            assert_int_equal(lsm9ds0_read(&s, &raw), LSM9DS0_OK);
            assert_int_equal(raw.fresh, LSM9DS0_NEW_ALL);
            for (int k = 0; k < 3; k++) mean[k] += raw.acc[k] / (double)n;
        }
        printf("%-6s raw accelerometer mean %8.1f %8.1f %8.1f counts\n", six[i].name, mean[0], mean[1], mean[2]);
        for (int k = 0; k < 3; k++)
            assert_float_equal(mean[k], k == six[i].axis ? six[i].sign * ONE_G_COUNTS : 0.0, 4.0);
    }
}

static void test_tilted_pose_and_validation(void **state) {
    (void)state;
    /* 40° about a skew axis: gravity and the field rotated into sensor axes. */
    const double ax[3] = {0.48, -0.6, 0.64}, a = 40 * DEG;
    const float q[4] = {(float)cos(a / 2), (float)(ax[0] * sin(a / 2)), (float)(ax[1] * sin(a / 2)),
                        (float)(ax[2] * sin(a / 2))};
    sim_motion_config_t m = {0};
    sim_motion_set_pose(&m, q, 0);
    sim_reading_t r;
    sim_motion_at(&m, 7000000, &r);
    double up[3], b[3];
    earth_in_sensor(q, (const double[]){0, 0, 1}, up);
    earth_in_sensor(q, (const double[]){0.22, 0, -0.40}, b);
    for (int k = 0; k < 4; k++) assert_float_equal(r.quat_wxyz[k], q[k], 1e-6f);
    for (int k = 0; k < 3; k++) {
        assert_float_equal(r.acc_g[k], up[k], 1e-6);
        assert_float_equal(r.mag_gauss[k], b[k], 1e-6);
    }
    /* Arguments: |q| within 1 %, finite; a pose is stored normalised. */
    assert_true(sim_pose_ok((const float[]){0, 0, 0.995f, 0}));
    assert_true(sim_pose_ok((const float[]){0.5f, 0.5f, 0.5f, 0.5f}));
    assert_false(sim_pose_ok((const float[]){1.02f, 0, 0, 0}));
    assert_false(sim_pose_ok((const float[]){0, 0, 0, 0}));
    assert_false(sim_pose_ok((const float[]){NAN, 0, 0, 1}));
    assert_false(sim_pose_ok((const float[]){INFINITY, 0, 0, 0}));
    sim_motion_set_pose(&m, (const float[]){0, 0, 0.995f, 0}, 0);
    assert_float_equal(m.pose_wxyz[2], 1.0f, 1e-7f);
    /* Motion after a pose starts from it. */
    m.profile = SIM_SPIN_Z, m.rate_dps = 90.0f, m.t0_us = 1000000;
    sim_motion_at(&m, 1000000, &r);
    assert_float_equal(r.quat_wxyz[2], 1.0f, 1e-6f);
    sim_motion_at(&m, 2000000, &r); /* 90° about sensor z after 1 s */
    const double want[4] = {0, sin(45 * DEG), cos(45 * DEG), 0};
    assert_true(angle_deg(want, r.quat_wxyz) < 1e-3);
}

static void test_error_model_reproduces_m_ideal_plus_offset(void **state) {
    (void)state;
    lsm9ds0_sim_t sim;
    t_now_us = 0;
    lsm9ds0_sim_init(&sim, now_us);
    sim.noise_on = false;
    sim.motion = (sim_motion_config_t){.profile = SIM_TUMBLE, .rate_dps = 120.0f};
    const sim_error_model_t e = {
        .acc_matrix = {1.03f, 0.012f, -0.02f, 0.015f, 0.97f, 0.01f, 0.02f, -0.008f, 1.02f},
        .acc_offset = {310.5f, -205.0f, 150.0f},
        .gyr_offset = {40.0f, -25.0f, 12.0f},
        .mag_matrix = {1.1f, 0.05f, 0.0f, 0.05f, 0.92f, 0.02f, 0.0f, 0.02f, 1.05f},
        .mag_offset = {400.0f, -300.0f, 250.0f},
    };
    assert_true(lsm9ds0_sim_error_model_ok(&e));
    sim.errors = e;
    lsm9ds0_t s;
    assert_int_equal(lsm9ds0_init(&s, lsm9ds0_sim_g(&sim), lsm9ds0_sim_xm(&sim), &lsm9ds0_default_config), LSM9DS0_OK);
    for (int j = 1; j <= 200; j++) {
        t_now_us = 1000 + 137000u * (uint64_t)j; /* orientations all over the tumble */
        lsm9ds0_raw_t raw;
        assert_int_equal(lsm9ds0_read(&s, &raw), LSM9DS0_OK);
        /* Each sensor's registers hold its last conversion: the truth at that time. */
        sim_reading_t r, ra, rm;
        sim_motion_at(&sim.motion, sim.gyr.sample_us, &r);
        sim_motion_at(&sim.motion, sim.acc.sample_us, &ra);
        sim_motion_at(&sim.motion, sim.mag.sample_us, &rm);
        for (int k = 0; k < 3; k++) r.acc_g[k] = ra.acc_g[k], r.mag_gauss[k] = rm.mag_gauss[k];
        for (int i = 0; i < 3; i++) {
            double acc = e.acc_offset[i], mag = e.mag_offset[i];
            for (int k = 0; k < 3; k++) {
                acc += e.acc_matrix[3 * i + k] * (r.acc_g[k] * 1000.0 / 0.061);
                mag += e.mag_matrix[3 * i + k] * (r.mag_gauss[k] * 1000.0 / 0.08);
            }
            assert_float_equal(raw.acc[i], acc, 0.51 + 1e-4 * fabs(acc)); /* rounding, float arithmetic */
            assert_float_equal(raw.mag[i], mag, 0.51 + 1e-4 * fabs(mag));
            assert_float_equal(raw.gyr[i], r.gyr_dps[i] * 1000.0 / 8.75 + e.gyr_offset[i],
                               0.51 + 1e-4 * fabs(r.gyr_dps[i] / 8.75e-3));
        }
    }
    /* Cleared: the ideal sensor. */
    lsm9ds0_sim_clear_errors(&sim);
    t_now_us = 30000000; /* a conversion of every sensor since the clearing */
    lsm9ds0_raw_t raw;
    assert_int_equal(lsm9ds0_read(&s, &raw), LSM9DS0_OK);
    sim_reading_t r, rm;
    sim_motion_at(&sim.motion, sim.acc.sample_us, &r);
    sim_motion_at(&sim.motion, sim.mag.sample_us, &rm);
    for (int k = 0; k < 3; k++) {
        assert_int_equal(raw.acc[k], lroundf(r.acc_g[k] * 1000.0f / 0.061f));
        assert_int_equal(raw.mag[k], lroundf(rm.mag_gauss[k] * 1000.0f / 0.08f));
    }
    /* Models the simulation refuses. */
    sim_error_model_t bad = sim.errors;
    bad.acc_matrix[4] = NAN;
    assert_false(lsm9ds0_sim_error_model_ok(&bad));
    bad = sim.errors, bad.mag_offset[1] = INFINITY;
    assert_false(lsm9ds0_sim_error_model_ok(&bad));
    bad = sim.errors, bad.mag_matrix[0] = 0.0f; /* singular */
    assert_false(lsm9ds0_sim_error_model_ok(&bad));
    bad = sim.errors, bad.acc_matrix[0] = -1.0f; /* a mirror image, not a sensor error */
    assert_false(lsm9ds0_sim_error_model_ok(&bad));
    bad = sim.errors, bad.gyr_offset[2] = 40000.0f;
    assert_false(lsm9ds0_sim_error_model_ok(&bad));
    assert_true(lsm9ds0_sim_error_model_ok(&sim.errors));
}

static void test_noise_is_the_chips_size(void **state) {
    (void)state;
    lsm9ds0_sim_t sim;
    t_now_us = 0;
    lsm9ds0_sim_init(&sim, now_us);
    lsm9ds0_t s;
    assert_int_equal(lsm9ds0_init(&s, lsm9ds0_sim_g(&sim), lsm9ds0_sim_xm(&sim), &lsm9ds0_default_config), LSM9DS0_OK);
    const int n = 5000;
    double sum[9] = {0}, sq[9] = {0};
    for (int j = 0; j < n; j++) {
        t_now_us = DEVICE_SETTLED_US + 10000u * (uint64_t)j;
        lsm9ds0_raw_t raw;
        assert_int_equal(lsm9ds0_read(&s, &raw), LSM9DS0_OK);
        for (int k = 0; k < 3; k++) {
            const double v[3] = {raw.acc[k], raw.gyr[k], raw.mag[k]};
            for (int c = 0; c < 3; c++) sum[3 * c + k] += v[c], sq[3 * c + k] += v[c] * v[c];
        }
    }
    for (int k = 0; k < 3; k++) {
        const double sd_acc = sqrt(sq[k] / n - pow(sum[k] / n, 2)),
                     sd_gyr = sqrt(sq[3 + k] / n - pow(sum[3 + k] / n, 2)),
                     sd_mag = sqrt(sq[6 + k] / n - pow(sum[6 + k] / n, 2));
        printf("noise axis %d: accelerometer %.2f mg, gyroscope %.2f counts, magnetometer %.2f counts (rms)\n", k,
               sd_acc * 0.061, sd_gyr, sd_mag);
        assert_in_range((long)(sd_acc * 0.061 * 100), 200, 400); /* 2–4 mg */
        assert_in_range((long)(sd_gyr * 10), 15, 60);            /* a few counts */
        assert_in_range((long)(sd_mag * 10), 15, 60);
    }
}

/* dq/dt = ½ q ⊗ (0, ω), ω the reported body rate. */
static void deriv(const sim_motion_config_t *m, double t_s, const double q[4], double dq[4]) {
    sim_reading_t r;
    sim_motion_at(m, (uint64_t)llround(t_s * 1e6), &r);
    const double w[4] = {0, r.gyr_dps[0] * DEG, r.gyr_dps[1] * DEG, r.gyr_dps[2] * DEG};
    qmul_d(q, w, dq);
    for (int k = 0; k < 4; k++) dq[k] *= 0.5;
}

/* Integrate the reported body rate (RK4, 1 ms steps, on the µs grid) and compare with the
 * simulator's own orientation: the gyroscope is the derivative of the truth. */
static double integrated_rate_error_deg(const sim_motion_config_t *m, double duration_s) {
    sim_reading_t r;
    sim_motion_at(m, 0, &r);
    double q[4] = {r.quat_wxyz[0], r.quat_wxyz[1], r.quat_wxyz[2], r.quat_wxyz[3]}, worst = 0;
    const double h = 1e-3;
    for (int i = 0; i < (int)llround(duration_s / h); i++) {
        const double t = i * h;
        double k1[4], k2[4], k3[4], k4[4], x[4];
        deriv(m, t, q, k1);
        for (int k = 0; k < 4; k++) x[k] = q[k] + h / 2 * k1[k];
        deriv(m, t + h / 2, x, k2);
        for (int k = 0; k < 4; k++) x[k] = q[k] + h / 2 * k2[k];
        deriv(m, t + h / 2, x, k3);
        for (int k = 0; k < 4; k++) x[k] = q[k] + h * k3[k];
        deriv(m, t + h, x, k4);
        for (int k = 0; k < 4; k++) q[k] += h / 6 * (k1[k] + 2 * k2[k] + 2 * k3[k] + k4[k]);
        if (i % 100 == 99) {
            sim_motion_at(m, (uint64_t)llround((t + h) * 1e6), &r);
            worst = fmax(worst, angle_deg(q, r.quat_wxyz));
        }
    }
    return worst;
}

static void test_gyro_is_the_derivative_of_the_orientation(void **state) {
    (void)state;
    const struct {
        uint8_t profile;
        float rate_dps;
        int pose; /* index in six[], −1: the default base */
    } cases[] = {{SIM_SPIN_Z, 90, -1}, {SIM_ROCK_X, 60, -1}, {SIM_TUMBLE, 120, -1}, {SIM_TUMBLE, 120, 0},
                 {SIM_TUMBLE, 120, 4}, {SIM_TUMBLE, -75, 3}, {SIM_TUMBLE, 200, 1}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        sim_motion_config_t m = {0};
        if (cases[i].pose >= 0) sim_motion_set_pose(&m, six[cases[i].pose].q, 0);
        m.profile = cases[i].profile, m.rate_dps = cases[i].rate_dps;
        const double err = integrated_rate_error_deg(&m, 30.0);
        printf("profile %d at %.0f °/s from %s: integrated gyroscope within %.4f° of the orientation over 30 s\n",
               cases[i].profile, cases[i].rate_dps, cases[i].pose >= 0 ? six[cases[i].pose].name : "the base", err);
        assert_true(err < 0.005);
    }
}

/* SIM_TURN: a pose set turns the module there at the rate (sin² profile), the gyroscope reading
 * the body rate about the turn's fixed axis, then holds it; a pose set mid-turn turns on from
 * where the module is (no jump). */
static void test_turn_reaches_the_pose_at_the_rate(void **state) {
    (void)state;
    const float from[4] = {0.9238795f, 0.3826834f, 0, 0}; /* 45° about x */
    const float to[4] = {H, 0, -H, 0};                    /* X up */
    sim_motion_config_t m = {0};
    sim_motion_set_pose(&m, from, 0);
    sim_motion_start(&m, SIM_TURN, 90.0f, 0);
    sim_motion_set_pose(&m, to, 0);
    /* The body rotation from → to: conj(from) ⊗ to, its angle and axis. */
    const double fc[4] = {from[0], -from[1], -from[2], -from[3]}, td[4] = {to[0], to[1], to[2], to[3]};
    double rel[4];
    qmul_d(fc, td, rel);
    const double s = sqrt(rel[1] * rel[1] + rel[2] * rel[2] + rel[3] * rel[3]);
    const double angle_deg_true = 2 * atan2(s, rel[0]) / DEG, duration_s = 2 * angle_deg_true / 90.0;
    assert_true(fabs(sim_turn_duration_s((float)(angle_deg_true * DEG), 90.0f) - duration_s) < 1e-5);
    double peak = 0, off_axis = 0;
    sim_reading_t r;
    for (int i = 0; i <= 1000; i++) {
        sim_motion_at(&m, (uint64_t)llround(i * duration_s * 1e3), &r); /* 1000 steps over the turn */
        const double w = sqrt(r.gyr_dps[0] * r.gyr_dps[0] + r.gyr_dps[1] * r.gyr_dps[1] + r.gyr_dps[2] * r.gyr_dps[2]);
        peak = fmax(peak, w);
        for (int k = 0; k < 3; k++) off_axis = fmax(off_axis, fabs(r.gyr_dps[k] - w * rel[k + 1] / s));
    }
    printf("turn of %.2f° at 90 °/s peak: %.3f s, peak rate %.3f °/s, off the turn's axis %.2g °/s\n", angle_deg_true,
           duration_s, peak, off_axis);
    assert_true(fabs(peak - 90.0) < 0.01);
    assert_true(off_axis < 1e-3);
    sim_motion_at(&m, (uint64_t)llround(duration_s * 1e6) + 1000, &r);
    assert_true(angle_deg((const double[]){to[0], to[1], to[2], to[3]}, r.quat_wxyz) < 1e-4);
    for (int k = 0; k < 3; k++) assert_true(r.gyr_dps[k] == 0.0f);
    /* The gyroscope integrates to the orientation: a turn, a held pose, a turn started mid-turn. */
    const double err = integrated_rate_error_deg(&m, 3.0);
    printf("turn: integrated gyroscope within %.4f° of the orientation over 3 s\n", err);
    assert_true(err < 0.005);
    sim_motion_config_t mid = m;
    sim_reading_t before, after;
    const uint64_t half_us = (uint64_t)llround(duration_s / 2 * 1e6);
    sim_motion_at(&mid, half_us, &before);
    sim_motion_set_pose(&mid, six[1].q, half_us);
    sim_motion_at(&mid, half_us, &after);
    const double b4[4] = {before.quat_wxyz[0], before.quat_wxyz[1], before.quat_wxyz[2], before.quat_wxyz[3]};
    assert_true(angle_deg(b4, after.quat_wxyz) < 1e-4);
    assert_true(mid.profile == SIM_TURN && mid.turn_rad > 0);
    /* Leaving SIM_TURN mid-turn holds the orientation reached; a pose then jumps again. */
    sim_motion_start(&mid, SIM_STILL, 0, half_us + 1000);
    sim_motion_at(&mid, half_us + 2000000, &after);
    assert_true(mid.turn_rad == 0.0f && mid.posed);
    for (int k = 0; k < 3; k++) assert_true(after.gyr_dps[k] == 0.0f);
    sim_motion_set_pose(&mid, to, half_us + 3000000);
    sim_motion_at(&mid, half_us + 3000000, &after);
    assert_true(angle_deg((const double[]){to[0], to[1], to[2], to[3]}, after.quat_wxyz) < 1e-4);
}

/* One of 100 equal-area cells: 10 bands of equal height in z × 10 sectors of longitude. */
static int cell_of(const float v[3]) {
    const double n = sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]);
    int band = (int)((v[2] / n + 1) / 2 * 10), sector = (int)((atan2(v[1], v[0]) + PI) / (2 * PI) * 10);
    if (band > 9) band = 9;
    if (sector > 9) sector = 9;
    return band * 10 + sector;
}

static void test_tumble_covers_the_sphere(void **state) {
    (void)state;
    for (int p = -1; p < 6; p++) {
        sim_motion_config_t m = {0};
        if (p >= 0) sim_motion_set_pose(&m, six[p].q, 0);
        m.profile = SIM_TUMBLE, m.rate_dps = 120.0f;
        sim_reading_t r;
        sim_motion_at(&m, 0, &r);
        const float *start = p >= 0 ? six[p].q : NULL;
        if (start) assert_true(angle_deg((const double[]){start[0], start[1], start[2], start[3]}, r.quat_wxyz) < 1e-3);
        bool field[100] = {0}, gravity[100] = {0};
        double max_rate = 0;
        for (int i = 0; i < 3000; i++) { /* 30 s at 100 Hz */
            sim_motion_at(&m, 10000u * (uint64_t)i, &r);
            field[cell_of(r.mag_gauss)] = gravity[cell_of(r.acc_g)] = true;
            for (int k = 0; k < 3; k++) max_rate = fmax(max_rate, fabs(r.gyr_dps[k]));
        }
        int nf = 0, ng = 0;
        for (int c = 0; c < 100; c++) nf += field[c], ng += gravity[c];
        printf("tumble at 120 °/s from %s: 30 s cover %d %% of the field directions, %d %% of gravity's; peak axis "
               "rate %.1f °/s\n",
               p >= 0 ? six[p].name : "the base", nf, ng, max_rate);
        assert_true(nf >= 90);
        assert_true(max_rate < 130.0); /* |ω| ≈ the spin rate: in the 245 °/s range up to ≈ 230 °/s */
    }
}

/* SIM_TAP: a sin² knock along sensor x of the given peak (g) for SIM_TAP_US, on top of gravity, from
 * the command's time; no rotation; before and after it the module holds its pose. */
static void test_tap_is_a_knock_along_x(void **state) {
    (void)state;
    const float pose[4] = {H, H, 0, 0}; /* Y up: gravity on y, the knock across it */
    const uint64_t t0_us = 5000000;
    sim_motion_config_t m = {0};
    sim_motion_set_pose(&m, pose, 0);
    sim_motion_start(&m, SIM_TAP, 1.9f, t0_us);
    sim_reading_t r;
    double impulse_g_s = 0, peak_g = 0, peak_at_us = 0;
    for (uint64_t t = t0_us - 20000; t < t0_us + 60000; t += 10) {
        sim_motion_at(&m, t, &r);
        for (int k = 0; k < 4; k++) assert_float_equal(r.quat_wxyz[k], pose[k], 1e-6f);
        for (int k = 0; k < 3; k++) assert_float_equal(r.gyr_dps[k], 0.0f, 0.0f);
        assert_float_equal(r.acc_g[1], 1.0f, 1e-6f);
        assert_float_equal(r.acc_g[2], 0.0f, 1e-6f);
        if (t < t0_us || t >= t0_us + SIM_TAP_US) assert_float_equal(r.acc_g[0], 0.0f, 1e-6f);
        impulse_g_s += r.acc_g[0] * 10e-6;
        if (r.acc_g[0] > peak_g) peak_g = r.acc_g[0], peak_at_us = (double)(t - t0_us);
    }
    printf("tap 1.9 g: peak %.4f g at %.0f µs, impulse %.5f g·s (%.5f expected)\n", peak_g, peak_at_us, impulse_g_s,
           1.9 * SIM_TAP_US * 1e-6 / 2);
    assert_true(fabs(peak_g - 1.9) < 1e-4);
    assert_true(fabs(peak_at_us - SIM_TAP_US / 2.0) <= 10.0);
    assert_true(fabs(impulse_g_s - 1.9 * SIM_TAP_US * 1e-6 / 2) < 1e-5); /* ∫ sin² = T / 2 */
    /* A negative peak knocks the other way; a later tap starts again from its own time. */
    sim_motion_start(&m, SIM_TAP, -1.0f, t0_us + 100000);
    sim_motion_at(&m, t0_us + 100000 + SIM_TAP_US / 2, &r);
    assert_float_equal(r.acc_g[0], -1.0f, 1e-5f);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_six_poses_read_one_g),
        cmocka_unit_test(test_tilted_pose_and_validation),
        cmocka_unit_test(test_error_model_reproduces_m_ideal_plus_offset),
        cmocka_unit_test(test_noise_is_the_chips_size),
        cmocka_unit_test(test_gyro_is_the_derivative_of_the_orientation),
        cmocka_unit_test(test_tumble_covers_the_sphere),
        cmocka_unit_test(test_turn_reaches_the_pose_at_the_rate),
        cmocka_unit_test(test_tap_is_a_knock_along_x),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
