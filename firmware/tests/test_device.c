/* The whole device on the host: the app with the simulated sensor, a flash model and (for
 * logging) a mkfs.fat image, driven through its link exactly as a host would: frames in,
 * frames out, decoded with the C decoder. */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "app/device.h"
#include "drivers/rn41.h"
#include "hal/host/file_block_dev.h"
#include "hal/host/flash_model.h"
#include "protocol/encoder.h"

static uint64_t t_us;
static uint64_t now_us(void) { return t_us; }

/* Link: everything the device sends, decoded as it arrives. */
#define MAX_MSGS 4096
static struct {
    msg_t msgs[MAX_MSGS];
    uint8_t seqs[MAX_MSGS];
    int n;
    decoder_t dec;
    size_t space; /* bytes the link accepts per write call (SIZE_MAX = unlimited) */
    int reboots;
} link_state;

static size_t link_write(void *ctx, const uint8_t *data, size_t n) {
    if (n > link_state.space) return 0;
    for (size_t i = 0; i < n; i++) {
        decode_reject_t rej;
        msg_t m;
        uint8_t seq;
        if (decoder_push(&link_state.dec, data[i], &seq, &m, &rej) == DECODE_MESSAGE && link_state.n < MAX_MSGS) {
            link_state.msgs[link_state.n] = m;
            link_state.seqs[link_state.n++] = seq;
        }
    }
    return n;
}
static uint16_t battery(void *ctx) { return 3900; }
static uint8_t power(void *ctx) { return POWER_GOOD; }
static void reboot(void *ctx) { link_state.reboots++; }

/* The self-test's waits: the test's time passes. */
static void self_test_wait_us(void *ctx, uint32_t us) { t_us += us; }
static const device_io_t io = {link_write, battery, power, reboot, NULL, NULL, self_test_wait_us};
static const uint8_t serial[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};

typedef struct {
    device_t dev;
    lsm9ds0_sim_t sim;
    flash_model_t flash;
    flash_dev_t flash_dev;
    uint8_t host_seq;
} rig_t;

static void rig_boot(rig_t *r, bool keep_flash, sd_log_t *log) {
    memset(&link_state, 0, sizeof link_state);
    link_state.space = SIZE_MAX;
    decoder_init(&link_state.dec);
    if (!keep_flash) flash_model_init(&r->flash);
    r->flash_dev = flash_model_dev(&r->flash);
    sim_motion_config_t motion = r->sim.motion;
    lsm9ds0_sim_init(&r->sim, now_us);
    r->sim.motion = motion;
    t_us = 1000;
    device_init(&r->dev, &io, lsm9ds0_sim_g(&r->sim), lsm9ds0_sim_xm(&r->sim), &r->flash_dev, log, &r->sim, serial,
                t_us);
}

static void run_for(rig_t *r, uint64_t duration_us) {
    for (uint64_t end = t_us + duration_us; t_us < end; t_us += 500) device_poll(&r->dev, t_us);
}

static void send_msg(rig_t *r, const msg_t *m) {
    uint8_t buf[FRAME_MAX_WIRE_LEN];
    size_t n = msg_encode(m, r->host_seq++, buf, sizeof buf);
    device_rx(&r->dev, buf, n, t_us);
}

static void command(rig_t *r, uint8_t opcode, uint8_t arg) {
    msg_t m = {.type = MSG_COMMAND, .u.command = {.opcode = opcode}};
    m.u.command.arg.rate_hz = arg;
    send_msg(r, &m);
}

/* The last message of a type, or NULL. */
static const msg_t *last(uint8_t type) {
    for (int i = link_state.n - 1; i >= 0; i--)
        if (link_state.msgs[i].type == type) return &link_state.msgs[i];
    return NULL;
}

static int count(uint8_t type) {
    int c = 0;
    for (int i = 0; i < link_state.n; i++) c += link_state.msgs[i].type == type;
    return c;
}

static void expect_nack(uint8_t reason) {
    const msg_t *m = &link_state.msgs[link_state.n - 1];
    assert_int_equal(m->type, MSG_NACK);
    assert_int_equal(m->u.nack.reason, reason);
}

static void expect_ack(uint8_t opcode) {
    const msg_t *m = &link_state.msgs[link_state.n - 1];
    assert_int_equal(m->type, MSG_ACK);
    assert_int_equal(m->u.ack.opcode, opcode);
}

/* The calibration that undoes the simulated sensor's scale: counts → g and a unit field. */
static void true_calibration(calibration_t *c) {
    calibration_identity(c);
    for (int i = 0; i < 12; i++) c->acc_x[i] = 0;
    c->acc_x[0] = c->acc_x[4] = c->acc_x[8] = 0.061e-3f;
    for (int i = 0; i < 9; i++) c->mag_mr[i] = 0;
    c->mag_mr[0] = c->mag_mr[4] = c->mag_mr[8] = 0.08e-3f / 0.4561f; /* |B| = 0.456 gauss */
    c->crc = calibration_crc(c);
}

static void identity_error_model(sim_error_model_t *e) {
    *e = (sim_error_model_t){0};
    for (int k = 0; k < 3; k++) e->acc_matrix[4 * k] = e->mag_matrix[4 * k] = 1.0f;
}

static double angle_to_truth_deg(const rig_t *r) {
    sim_reading_t truth;
    sim_motion_at(&r->sim.motion, t_us, &truth);
    const float *q = r->dev.ahrs.q;
    double dot = 0;
    for (int i = 0; i < 4; i++) dot += q[i] * truth.quat_wxyz[i];
    return 2.0 * acos(fmin(1.0, fabs(dot))) * 57.29577951308232;
}

static void test_info_and_streaming(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    command(&r, OP_GET_INFO, 0);
    const msg_t *info = last(MSG_DEVICE_INFO);
    assert_non_null(info);
    assert_int_equal(info->u.device_info.hw_flags, 1);
    assert_int_equal(info->u.device_info.gyr_range_dps, 245);
    assert_memory_equal(info->u.device_info.serial, serial, 12);

    command(&r, OP_SET_NODE_ID, 3);
    expect_ack(OP_SET_NODE_ID);
    command(&r, OP_START_STREAM, 0);
    expect_ack(OP_START_STREAM);
    int before = count(MSG_SAMPLE);
    run_for(&r, 2000000);
    int n = count(MSG_SAMPLE) - before;
    assert_in_range(n, 199, 201);             /* 100 Hz */
    assert_in_range(count(MSG_STATUS), 1, 3); /* once a second */
    /* Steady 10 ms grid, node id in every sample, sequence numbers without gaps. */
    uint64_t prev = 0;
    for (int i = 0; i < link_state.n; i++) {
        const msg_t *m = &link_state.msgs[i];
        if (i > 0) assert_int_equal(link_state.seqs[i], (uint8_t)(link_state.seqs[i - 1] + 1));
        if (m->type != MSG_SAMPLE) continue;
        assert_int_equal(m->u.sample.node_id, 3);
        if (prev) assert_in_range(m->u.sample.t_us - prev, 9500, 10500);
        prev = m->u.sample.t_us;
    }
    command(&r, OP_SET_RATE, 5);
    expect_nack(NACK_BAD_ARGUMENT);
    command(&r, OP_SET_RATE, 101);
    expect_nack(NACK_BAD_ARGUMENT);
    command(&r, OP_SET_RATE, 50);
    expect_ack(OP_SET_RATE);
    before = count(MSG_SAMPLE);
    run_for(&r, 1000000);
    assert_in_range(count(MSG_SAMPLE) - before, 49, 51);
    command(&r, OP_STOP_STREAM, 0);
    before = count(MSG_SAMPLE);
    run_for(&r, 500000);
    assert_int_equal(count(MSG_SAMPLE), before);
    command(&r, OP_REBOOT, 0);
    expect_ack(OP_REBOOT);
    assert_int_equal(link_state.reboots, 1);
}

static void test_bad_input_is_nacked_or_dropped(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    uint8_t buf[600];
    /* Garbage and an oversize run: no answer. */
    for (size_t i = 0; i < sizeof buf; i++) buf[i] = (uint8_t)(i * 37 + 1) | 1;
    buf[100] = 0;
    device_rx(&r.dev, buf, sizeof buf, t_us);
    device_rx(&r.dev, (const uint8_t[]){0}, 1, t_us);
    assert_int_equal(link_state.n, 0);
    /* Bad CRC: dropped silently. */
    uint8_t payload[8] = {OP_START_STREAM};
    size_t n = frame_encode(PROTOCOL_VERSION, MSG_COMMAND, 1, payload, 1, buf, sizeof buf);
    buf[2] ^= 0x01;
    device_rx(&r.dev, buf, n, t_us);
    assert_int_equal(link_state.n, 0);
    assert_false(r.dev.streaming);
    /* CRC-valid but unusable: NACK with the reason, echoing seq and type. */
    n = frame_encode(PROTOCOL_VERSION, MSG_COMMAND, 77, (const uint8_t[]){0x55}, 1, buf, sizeof buf);
    device_rx(&r.dev, buf, n, t_us);
    expect_nack(NACK_UNKNOWN_COMMAND);
    assert_int_equal(last(MSG_NACK)->u.nack.req_seq, 77);
    assert_int_equal(last(MSG_NACK)->u.nack.opcode, 0x55);
    n = frame_encode(PROTOCOL_VERSION, MSG_COMMAND, 78, (const uint8_t[]){OP_SET_RATE}, 1, buf, sizeof buf);
    device_rx(&r.dev, buf, n, t_us);
    expect_nack(NACK_BAD_LENGTH);
    n = frame_encode(9, MSG_COMMAND, 79, (const uint8_t[]){OP_START_STREAM}, 1, buf, sizeof buf);
    device_rx(&r.dev, buf, n, t_us);
    expect_nack(NACK_BAD_VERSION);
    n = frame_encode(PROTOCOL_VERSION, 0x66, 80, NULL, 0, buf, sizeof buf);
    device_rx(&r.dev, buf, n, t_us);
    expect_nack(NACK_UNKNOWN_TYPE);
    msg_t sample = {.type = MSG_SAMPLE};
    send_msg(&r, &sample);
    expect_nack(NACK_NOT_SUPPORTED);
    msg_t motion = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_MOTION, .arg.sim_motion = {.profile = 9}}};
    send_msg(&r, &motion);
    expect_nack(NACK_BAD_ARGUMENT);
    motion.u.command.arg.sim_motion = (sim_motion_t){SIM_TUMBLE, NAN};
    send_msg(&r, &motion);
    expect_nack(NACK_BAD_ARGUMENT);
    motion.u.command.arg.sim_motion = (sim_motion_t){SIM_TAP, 16.5f}; /* a tap's peak is in g: ≤ 16 */
    send_msg(&r, &motion);
    expect_nack(NACK_BAD_ARGUMENT);
    msg_t errs = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_ERROR_MODEL}};
    identity_error_model(&errs.u.command.arg.sim_error_model);
    errs.u.command.arg.sim_error_model.acc_matrix[4] = NAN;
    send_msg(&r, &errs);
    expect_nack(NACK_BAD_ARGUMENT);
    identity_error_model(&errs.u.command.arg.sim_error_model);
    errs.u.command.arg.sim_error_model.mag_offset[2] = INFINITY;
    send_msg(&r, &errs);
    expect_nack(NACK_BAD_ARGUMENT);
    identity_error_model(&errs.u.command.arg.sim_error_model);
    errs.u.command.arg.sim_error_model.mag_matrix[8] = 0.0f; /* singular: no calibration undoes it */
    send_msg(&r, &errs);
    expect_nack(NACK_BAD_ARGUMENT);
    msg_t pose = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_POSE, .arg.sim_pose = {{1.02f, 0, 0, 0}}}};
    send_msg(&r, &pose); /* |q| 2 % off */
    expect_nack(NACK_BAD_ARGUMENT);
    pose.u.command.arg.sim_pose = (sim_pose_t){{0.70f, 0, NAN, 0.70f}};
    send_msg(&r, &pose);
    expect_nack(NACK_BAD_ARGUMENT);
    pose.u.command.arg.sim_pose = (sim_pose_t){{0, 0, 0, 1.005f}}; /* within 1 %: normalised */
    send_msg(&r, &pose);
    expect_ack(OP_SIM_SET_POSE);
    assert_float_equal(r.sim.motion.pose_wxyz[3], 1.0f, 1e-6f);
    /* 0x81 (the retired per-axis sim_set_errors) is no command any more. */
    n = frame_encode(PROTOCOL_VERSION, MSG_COMMAND, 81, (const uint8_t[]){0x81}, 1, buf, sizeof buf);
    device_rx(&r.dev, buf, n, t_us);
    expect_nack(NACK_UNKNOWN_COMMAND);
    /* Still answering, and the drops are counted in STATUS. */
    command(&r, OP_GET_STATUS, 0);
    const msg_t *st = last(MSG_STATUS);
    assert_non_null(st);
    assert_true(st->u.status.rx_errors >= 2);
    assert_int_equal(st->u.status.sd_state, SD_ABSENT);
    assert_true(st->u.status.flags & STATUS_CAL_DEFAULT);
    /* The hardware build refuses test-only commands. */
    r.dev.sim = NULL;
    msg_t still = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_MOTION}};
    send_msg(&r, &still);
    expect_nack(NACK_NOT_SUPPORTED);
    pose.u.command.arg.sim_pose = (sim_pose_t){{1, 0, 0, 0}};
    send_msg(&r, &pose);
    expect_nack(NACK_NOT_SUPPORTED);
    identity_error_model(&errs.u.command.arg.sim_error_model);
    send_msg(&r, &errs);
    expect_nack(NACK_NOT_SUPPORTED);
    /* No SD slot: start_log is refused. */
    command(&r, OP_START_LOG, 0);
    expect_nack(NACK_SD_ERROR);
}

static void test_calibration_round_trip_and_flash(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    msg_t set = {.type = MSG_CAL_SET};
    true_calibration(&set.u.cal_set);
    set.u.cal_set.crc ^= 1;
    send_msg(&r, &set);
    expect_nack(NACK_BAD_CAL_CRC);
    set.u.cal_set.crc ^= 1;
    send_msg(&r, &set);
    const msg_t *a = last(MSG_CAL_ACK);
    assert_non_null(a);
    assert_int_equal(a->u.cal_ack.crc, set.u.cal_set.crc);
    msg_t get = {.type = MSG_CAL_GET};
    send_msg(&r, &get);
    const msg_t *c = last(MSG_CALIBRATION);
    assert_non_null(c);
    assert_memory_equal(c->u.calibration.block.acc_x, set.u.cal_set.acc_x, sizeof set.u.cal_set.acc_x);
    assert_true(calibration_crc_ok(&c->u.calibration.block));
    command(&r, OP_SET_NODE_ID, 2);
    command(&r, OP_SET_RATE, 25);
    command(&r, OP_SAVE_CALIBRATION, 0);
    expect_ack(OP_SAVE_CALIBRATION);
    /* After a reboot the saved set is in force, with the node id and rate. */
    rig_boot(&r, true, NULL);
    assert_true(r.dev.cal_converts);
    assert_false(r.dev.cal_unsaved);
    assert_int_equal(r.dev.node_id, 2);
    assert_int_equal(r.dev.rate_hz, 25);
    assert_int_equal(r.dev.cal.cal_seq, 1);
    assert_true(r.dev.cal.acc_x[0] == set.u.cal_set.acc_x[0]);
}

/* cal_seq: a CAL_SET's is kept as the host sent it (CAL_ACK and CAL_GET show it) until a save,
 * which numbers the set from the flash store (newest stored + 1) and recomputes its CRC; the
 * set in force takes that number. STATUS says "unsaved" from the CAL_SET to the save. */
static void test_cal_seq_is_the_hosts_until_a_save_numbers_it(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    for (uint32_t k = 1; k <= 2; k++) {
        msg_t set = {.type = MSG_CAL_SET};
        true_calibration(&set.u.cal_set);
        set.u.cal_set.cal_seq = 42;
        set.u.cal_set.crc = calibration_crc(&set.u.cal_set);
        const uint8_t set_seq = r.host_seq;
        send_msg(&r, &set);
        const msg_cal_ack_t *a = &last(MSG_CAL_ACK)->u.cal_ack;
        assert_int_equal(a->cal_seq, 42);
        assert_int_equal(a->req_seq, set_seq);
        assert_int_equal(a->req_type, MSG_CAL_SET);
        command(&r, OP_GET_STATUS, 0);
        assert_true(last(MSG_STATUS)->u.status.flags & STATUS_CAL_UNSAVED);
        command(&r, OP_SAVE_CALIBRATION, 0);
        expect_ack(OP_SAVE_CALIBRATION);
        msg_t get = {.type = MSG_CAL_GET};
        send_msg(&r, &get);
        const calibration_t *c = &last(MSG_CALIBRATION)->u.calibration.block;
        assert_int_equal(c->cal_seq, k); /* the store's numbering: 1 on an empty store, then 2 */
        assert_true(calibration_crc_ok(c));
        assert_true(c->crc != set.u.cal_set.crc);
        command(&r, OP_GET_STATUS, 0);
        assert_false(last(MSG_STATUS)->u.status.flags & STATUS_CAL_UNSAVED);
    }
}

/* The start-up gyroscope measurement replaces the offset and σ of the set in force when it
 * completes (≈ 1.3 s after boot, the module still), also of a set a CAL_SET put in force before
 * then: CAL_GET shows the measured values and the block's new CRC, the rest as sent. */
static void test_the_start_up_measurement_replaces_the_gyroscope_part_of_an_early_cal_set(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    r.sim.errors.gyr_offset[0] = 150;
    msg_t set = {.type = MSG_CAL_SET};
    true_calibration(&set.u.cal_set);
    set.u.cal_set.gyr_offset[0] = 10, set.u.cal_set.gyr_sigma[0] = 2;
    set.u.cal_set.crc = calibration_crc(&set.u.cal_set);
    run_for(&r, 100000); /* before the measurement has begun (200 ms settling, then 100 samples) */
    send_msg(&r, &set);
    assert_int_equal(last(MSG_CAL_ACK)->u.cal_ack.crc, set.u.cal_set.crc);
    run_for(&r, 3000000);
    msg_t get = {.type = MSG_CAL_GET};
    send_msg(&r, &get);
    const calibration_t *c = &last(MSG_CALIBRATION)->u.calibration.block;
    assert_float_equal(c->gyr_offset[0], 150, 2);
    assert_true(c->gyr_sigma[0] > 0 && c->gyr_sigma[0] != 2.0f);
    assert_memory_equal(c->acc_x, set.u.cal_set.acc_x, sizeof c->acc_x);
    assert_true(calibration_crc_ok(c) && c->crc != set.u.cal_set.crc);
    assert_false(r.dev.gyr_offset_stored);
}

static void test_orientation_and_injected_errors(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    msg_t set = {.type = MSG_CAL_SET};
    true_calibration(&set.u.cal_set);
    send_msg(&r, &set);
    run_for(&r, 3000000);
    double good = angle_to_truth_deg(&r);
    assert_true(good < 1.5);
    assert_false(r.dev.gyr_offset_stored); /* still at start-up: offset measured */
    /* An accelerometer offset of ~0.2 g on x: the estimate tilts away ... */
    msg_t errs = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_ERROR_MODEL}};
    sim_error_model_t *e = &errs.u.command.arg.sim_error_model;
    identity_error_model(e);
    e->acc_offset[0] = 3300;
    send_msg(&r, &errs);
    expect_ack(OP_SIM_SET_ERROR_MODEL);
    run_for(&r, 5000000);
    double bad = angle_to_truth_deg(&r);
    assert_true(bad > 5.0);
    /* ... and the calibration that removes it brings it back. */
    true_calibration(&set.u.cal_set);
    set.u.cal_set.acc_x[9] = -3300 * 0.061e-3f;
    set.u.cal_set.crc = calibration_crc(&set.u.cal_set);
    send_msg(&r, &set);
    run_for(&r, 5000000);
    assert_true(angle_to_truth_deg(&r) < 1.5);
    /* Spinning about z at 45 °/s: the filter follows. */
    msg_t spin = {.type = MSG_COMMAND,
                  .u.command = {.opcode = OP_SIM_SET_MOTION, .arg.sim_motion = {SIM_SPIN_Z, 45.0f}}};

    send_msg(&r, &spin);
    run_for(&r, 4000000);
    assert_true(angle_to_truth_deg(&r) < 3.0);
    printf("angle to truth: calibrated %.2f°, with acc error %.2f°, spinning %.2f°\n", good, bad,
           angle_to_truth_deg(&r));
}

static void test_moving_at_start_up_keeps_the_stored_offset(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    r.sim.motion = (sim_motion_config_t){.profile = SIM_ROCK_X, .rate_dps = 60.0f};
    rig_boot(&r, false, NULL);
    command(&r, OP_START_STREAM, 0);
    run_for(&r, 2000000);
    assert_true(r.dev.gyr_offset_stored);
    assert_true(last(MSG_SAMPLE)->u.sample.flags & SAMPLE_GYR_OFFSET_STORED);
    assert_true(last(MSG_STATUS)->u.status.flags & STATUS_GYR_OFFSET_STORED);
}

/* Power-on: the sensor leaves power-down in device_init; its first conversions come 5–10 ms
 * later and the gyroscope's filter settles after that. The start-up measurement must still
 * find the module still and measure the true zero-rate level (H2 of the silicon review). */
static void test_start_up_measurement_after_power_on(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    r.sim.errors.gyr_offset[0] = 150, r.sim.errors.gyr_offset[2] = -90; /* a real part's zero-rate level */
    command(&r, OP_START_STREAM, 0);
    run_for(&r, 2000000);
    assert_false(r.dev.gyr_offset_stored);
    printf("start-up gyroscope offset %.1f %.1f %.1f counts, sigma %.2f\n", r.dev.cal.gyr_offset[0],
           r.dev.cal.gyr_offset[1], r.dev.cal.gyr_offset[2], r.dev.cal.gyr_sigma[0]);
    assert_float_equal(r.dev.cal.gyr_offset[0], 150, 2);
    assert_float_equal(r.dev.cal.gyr_offset[2], -90, 2);
    assert_true(r.dev.cal.gyr_sigma[0] < 5);
    /* The first sample carries the sensor's first conversion, not the power-on zeros. */
    const msg_t *first = NULL;
    for (int i = 0; i < link_state.n && !first; i++)
        if (link_state.msgs[i].type == MSG_SAMPLE) first = &link_state.msgs[i];
    assert_non_null(first);
    assert_false(first->u.sample.flags & SAMPLE_SENSOR_FAULT);
    assert_true(first->u.sample.mag[0] != 0 || first->u.sample.mag[1] != 0 || first->u.sample.mag[2] != 0);
}

/* The sensor converts on its own oscillator. At 100 Hz (the magnetometer's ODR) the samples lock
 * to its data-ready, whether it runs 1 % slow or fast: no sample repeats a magnetometer value
 * (L3 of the silicon review: before, samples beat against the conversions). */
static void test_samples_follow_the_sensor_clock(void **state) {
    (void)state;
    const float scales[2] = {0.99f, 1.01f};
    for (int c = 0; c < 2; c++) {
        static rig_t r;
        memset(&r, 0, sizeof r);
        rig_boot(&r, false, NULL);
        r.sim.odr_scale = scales[c];
        r.sim.noise_on = false; /* turning: every new conversion differs from the one before */
        r.sim.motion = (sim_motion_config_t){.profile = SIM_SPIN_Z, .rate_dps = 30.0f, .t0_us = t_us};
        device_init(&r.dev, &io, lsm9ds0_sim_g(&r.sim), lsm9ds0_sim_xm(&r.sim), &r.flash_dev, NULL, &r.sim, serial,
                    t_us); /* the sensor's rates apply when it is switched on */
        command(&r, OP_START_STREAM, 0);
        run_for(&r, 10000000);
        int samples = 0, repeats = 0, faults = 0;
        const msg_t *prev = NULL;
        for (int i = 0; i < link_state.n; i++) {
            const msg_t *m = &link_state.msgs[i];
            if (m->type != MSG_SAMPLE) continue;
            samples++;
            faults += (m->u.sample.flags & SAMPLE_SENSOR_FAULT) != 0;
            if (prev && !memcmp(prev->u.sample.mag, m->u.sample.mag, sizeof m->u.sample.mag)) repeats++;
            prev = m;
        }
        command(&r, OP_GET_STATUS, 0);
        printf("sensor clock ×%.2f: %d samples in 10 s, %d repeated magnetometer values, %d flagged, %u dropped\n",
               scales[c], samples, repeats, faults, last(MSG_STATUS)->u.status.samples_dropped);
        assert_int_equal(repeats, 0);
        assert_int_equal(faults, 0);
        assert_in_range(samples, (long)(1000 * fminf(scales[c], 1.0f)) - 3, 1001);
        assert_int_equal(last(MSG_STATUS)->u.status.samples_dropped, 0);
    }
}

/* A sensor that loses its configuration (a supply dip resets it to power-down) stops converting:
 * its repeated values are flagged, and after DEVICE_STALE_REINIT samples it is set up again. */
static void test_a_sensor_that_stops_converting_is_restarted(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    command(&r, OP_START_STREAM, 0);
    run_for(&r, 1000000);
    assert_false(last(MSG_SAMPLE)->u.sample.flags & SAMPLE_SENSOR_FAULT);
    lsm9ds0_sim_init(&r.sim, now_us); /* the chip's own power-on reset: power-down again */
    run_for(&r, 60000);
    assert_true(last(MSG_SAMPLE)->u.sample.flags & SAMPLE_SENSOR_FAULT);
    run_for(&r, 500000);
    assert_int_equal(r.dev.sensor_restarts, 1);
    assert_false(last(MSG_SAMPLE)->u.sample.flags & SAMPLE_SENSOR_FAULT);
    assert_true(device_healthy(&r.dev, t_us));
}

static void wait_us(uint32_t us) { t_us += us; }

/* save_calibration erases a flash sector: 1 s in which the device does nothing else (M2). The
 * samples of that second are counted as dropped, the clock stays right, and the grid goes on. */
static void test_a_save_while_streaming_counts_the_lost_second(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    r.flash.erase_us = 1000000;
    r.flash.wait_us = wait_us;
    command(&r, OP_START_STREAM, 0);
    run_for(&r, 1000000);
    const uint64_t t_before = last(MSG_SAMPLE)->u.sample.t_us;
    command(&r, OP_SAVE_CALIBRATION, 0);
    expect_ack(OP_SAVE_CALIBRATION);
    run_for(&r, 1000000);
    command(&r, OP_GET_STATUS, 0);
    const msg_status_t *st = &last(MSG_STATUS)->u.status;
    printf("save while streaming: %u samples dropped\n", st->samples_dropped);
    assert_in_range(st->samples_dropped, 99, 101);
    /* The first sample after the save is a second later on the device clock. */
    uint64_t after = 0;
    for (int i = 0; i < link_state.n && !after; i++)
        if (link_state.msgs[i].type == MSG_SAMPLE && link_state.msgs[i].u.sample.t_us > t_before)
            after = link_state.msgs[i].u.sample.t_us;
    assert_in_range(after - t_before, 1000000, 1011000);
}

static void test_slow_link_drops_whole_samples(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    command(&r, OP_START_STREAM, 0);
    link_state.space = 10; /* nothing fits */
    run_for(&r, 1000000);
    link_state.space = SIZE_MAX;
    command(&r, OP_GET_STATUS, 0);
    assert_true(last(MSG_STATUS)->u.status.samples_dropped >= 99);
    assert_int_equal(decode_stats_errors(&link_state.dec.stats), 0); /* no half frames */
}

/* sim_set_clock_ppm: the time base runs fast (or slow) from the time it shows, so t_us stays
 * continuous; the samples follow it (a crystal off its rate). */
static void test_clock_rate(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    const uint64_t timer0 = 5000000;
    assert_int_equal(device_clock_us(&r.dev, timer0), timer0); /* the timer itself after boot */
    msg_t m = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_CLOCK_PPM, .arg.clock_ppm = 40.0f}};
    send_msg(&r, &m);
    expect_ack(OP_SIM_SET_CLOCK_PPM);
    assert_int_equal(device_clock_us(&r.dev, timer0), timer0);
    assert_int_equal(device_clock_us(&r.dev, timer0 + 1000000000u), timer0 + 1000040000u); /* +40 ms in 1000 s */
    m.u.command.arg.clock_ppm = -25.5f;                                                    /* from where it is now */
    send_msg(&r, &m);
    expect_ack(OP_SIM_SET_CLOCK_PPM);
    assert_int_equal(device_clock_us(&r.dev, timer0 + 2000000000u), timer0 + 1000040000u + 999974500u);
    m.u.command.arg.clock_ppm = 1001.0f;
    send_msg(&r, &m);
    expect_nack(NACK_BAD_ARGUMENT);
}

/* The simulated motion stays on true time: a profile started by a command handled at device
 * time c starts at the timer reading where the clock showed c, not at the timer reading c (which
 * would shift every onset by the drift accumulated since the rate was set: what a benchmark of
 * the clock fit measures). */
static void test_motion_on_true_time(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    const uint64_t timer0 = 5000000, timer1 = timer0 + 100000000u; /* 100 s later */
    (void)device_clock_us(&r.dev, timer0);
    msg_t m = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_CLOCK_PPM, .arg.clock_ppm = 1000.0f}};
    send_msg(&r, &m);
    expect_ack(OP_SIM_SET_CLOCK_PPM);
    t_us = device_clock_us(&r.dev, timer1); /* the device time at timer1: 100 ms ahead */
    assert_int_equal(t_us, timer1 + 100000u);
    msg_t spin = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_MOTION}};
    spin.u.command.arg.sim_motion.profile = SIM_SPIN_Z;
    spin.u.command.arg.sim_motion.rate_dps = 90.0f;
    send_msg(&r, &spin);
    expect_ack(OP_SIM_SET_MOTION);
    assert_int_equal(r.sim.motion.t0_us, timer1);
    const float q[4] = {1, 0, 0, 0};
    msg_t pose = {.type = MSG_COMMAND, .u.command = {.opcode = OP_SIM_SET_POSE}};
    memcpy(pose.u.command.arg.sim_pose.quat_wxyz, q, sizeof q);
    send_msg(&r, &pose);
    expect_ack(OP_SIM_SET_POSE);
    assert_int_equal(r.sim.motion.t0_us, timer1);
}

static void test_sd_log_session(void **state) {
    (void)state;
    assert_int_equal(system("rm -f dev_sd.img && truncate -s 512M dev_sd.img && mkfs.fat -F 32 dev_sd.img >/dev/null"),
                     0);
    file_block_dev_t img;
    assert_int_equal(file_block_dev_open(&img, "dev_sd.img"), 0);
    block_dev_t bd = file_block_dev(&img);
    static sd_log_t log;
    sd_log_init(&log, &bd);
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, &log);
    msg_t start = {.type = MSG_COMMAND, .u.command = {.opcode = OP_START_LOG_SESSION, .arg.session_id = 0xC0FFEE01u}};
    send_msg(&r, &start);
    expect_ack(OP_START_LOG_SESSION);
    run_for(&r, 1500000);
    /* A beacon while logging: answered, and its pair written into the file too. */
    msg_t beacon = {.type = MSG_COMMAND, .u.command = {.opcode = OP_TIME_BEACON, .arg.host_t_us = 1765962000123456u}};
    send_msg(&r, &beacon);
    assert_int_equal(last(MSG_TIME_SYNC)->u.time_sync.host_t_us, 1765962000123456u);
    assert_int_equal(last(MSG_TIME_SYNC)->u.time_sync.t_us, t_us);
    run_for(&r, 1500000);
    command(&r, OP_GET_STATUS, 0);
    assert_int_equal(last(MSG_STATUS)->u.status.sd_state, SD_LOGGING);
    assert_int_equal(last(MSG_STATUS)->u.status.log_file, 1);
    command(&r, OP_STOP_LOG, 0);
    expect_ack(OP_STOP_LOG);
    command(&r, OP_START_LOG, 0); /* a second session: LOG00002.BIN */
    run_for(&r, 1000000);
    command(&r, OP_STOP_LOG, 0);
    file_block_dev_close(&img);
    assert_int_equal(system("fsck.fat -n dev_sd.img >/dev/null"), 0);
    assert_int_equal(system("rm -f log1.bin && mcopy -n -i dev_sd.img ::LOG00001.BIN log1.bin && mdir -i dev_sd.img "
                            "::LOG00002.BIN >/dev/null"),
                     0);

    /* The file is the spec's log: header frames, then samples, one decoder for all. */
    FILE *f = fopen("log1.bin", "rb");
    assert_non_null(f);
    decoder_t d;
    decoder_init(&d);
    int c, k = 0, samples = 0, statuses = 0, syncs = 0;
    uint32_t session_id = 0;
    uint8_t types[4] = {0};
    while ((c = fgetc(f)) != EOF) {
        msg_t m;
        uint8_t seq;
        decode_reject_t rej;
        if (decoder_push(&d, (uint8_t)c, &seq, &m, &rej) != DECODE_MESSAGE) continue;
        if (k < 4) types[k] = m.type;
        k++;
        if (m.type == MSG_LOG_START) session_id = m.u.log_start.session_id;
        if (m.type == MSG_TIME_SYNC) {
            syncs++;
            assert_int_equal(m.u.time_sync.host_t_us, 1765962000123456u);
        }
        if (m.type == MSG_SAMPLE) {
            samples++;
            assert_true(m.u.sample.flags & SAMPLE_LOGGING);
        }
        if (m.type == MSG_STATUS) {
            statuses++;
            assert_int_equal(m.u.status.sd_state, SD_LOGGING);
            assert_true(m.u.status.battery_mv > 0);
        }
    }
    fclose(f);
    assert_int_equal(types[0], MSG_LOG_START);
    assert_int_equal(types[1], MSG_DEVICE_INFO);
    assert_int_equal(types[2], MSG_CALIBRATION);
    assert_int_equal(types[3], MSG_SAMPLE);
    assert_int_equal(session_id, 0xC0FFEE01u);
    assert_int_equal(syncs, 1);
    assert_in_range(statuses, 2, 4); /* one a second over 3 s */
    assert_in_range(samples, 299, 301);
    assert_int_equal(decode_stats_errors(&d.stats), 0);
    remove("dev_sd.img");
    remove("log1.bin");
}

/* --- The self-test (docs/protocol.md, "Self-test"): a sound module passes; each fault fails its item. */

static msg_self_test_t self_test(rig_t *r) {
    const int before = count(MSG_SELF_TEST_RESULT);
    command(r, OP_SELF_TEST, 0);
    assert_int_equal(count(MSG_SELF_TEST_RESULT), before + 1);
    const msg_t *m = last(MSG_SELF_TEST_RESULT);
    assert_int_equal(m->u.self_test.req_type, MSG_COMMAND);
    assert_int_equal(m->u.self_test.opcode, OP_SELF_TEST);
    return m->u.self_test;
}

static void make_sd_image(void) {
    assert_int_equal(system("rm -f st_sd.img && truncate -s 512M st_sd.img && mkfs.fat -F 32 st_sd.img >/dev/null"), 0);
}

static void test_self_test_passes_on_a_sound_module(void **state) {
    (void)state;
    make_sd_image();
    file_block_dev_t img;
    assert_int_equal(file_block_dev_open(&img, "st_sd.img"), 0);
    block_dev_t bd = file_block_dev(&img);
    static sd_log_t log;
    sd_log_init(&log, &bd);
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, &log);
    run_for(&r, 1500000);
    command(&r, OP_SAVE_CALIBRATION, 0);
    expect_ack(OP_SAVE_CALIBRATION);
    command(&r, OP_START_STREAM, 0);
    run_for(&r, 100000);
    const uint64_t t0 = t_us;
    msg_self_test_t st = self_test(&r);
    for (int pass = 0; pass < 2; pass++) { /* twice: the test file is found and reused */
        assert_int_equal(st.g_who_am_i_result, ST_PASS), assert_int_equal(st.g_who_am_i, 0xD4);
        assert_int_equal(st.xm_who_am_i_result, ST_PASS), assert_int_equal(st.xm_who_am_i, 0x49);
        /* The simulated chip deflects by 350 mg and 90 °/s; noise and rounding stay far below the limits. */
        const int32_t acc[3] = {st.acc_st_x_mg, st.acc_st_y_mg, st.acc_st_z_mg};
        const int32_t gyr[3] = {st.gyr_st_x_mdps, st.gyr_st_y_mdps, st.gyr_st_z_mdps};
        for (int k = 0; k < 3; k++) assert_in_range(acc[k], 340, 360), assert_in_range(gyr[k], 89000, 91000);
        assert_int_equal(st.acc_st_x_mg_result & st.acc_st_y_mg_result & st.acc_st_z_mg_result, ST_PASS);
        assert_int_equal(st.gyr_st_x_mdps_result & st.gyr_st_y_mdps_result & st.gyr_st_z_mdps_result, ST_PASS);
        assert_int_equal(st.mag_field_mgauss_result, ST_PASS);
        assert_in_range(st.mag_field_mgauss, 440, 470); /* |(0.22, 0, −0.40)| gauss = 456 mgauss */
        assert_int_equal(st.sd_state_result, ST_PASS), assert_int_equal(st.sd_state, SD_IDLE);
        assert_int_equal(st.sd_free_mib_result, ST_PASS), assert_in_range(st.sd_free_mib, 400, 512);
        assert_int_equal(st.sd_write_read_bytes_result, ST_PASS), assert_int_equal(st.sd_write_read_bytes, 512);
        assert_int_equal(st.rn41_config_result, ST_NOT_CHECKED); /* only the hardware image configures it */
        assert_int_equal(st.rn41_baud, 115200);
        assert_int_equal(st.rn41_version_x100_result, ST_NOT_CHECKED);
        assert_int_equal(st.battery_mv_result, ST_PASS), assert_int_equal(st.battery_mv, 3900);
        assert_int_equal(st.charger_pins_result, ST_PASS), assert_int_equal(st.charger_pins, POWER_GOOD);
        assert_int_equal(st.cal_slot_0_seq_result, ST_PASS), assert_int_equal(st.cal_slot_0_seq, 1);
        assert_int_equal(st.cal_slot_1_seq_result, ST_NOT_CHECKED), assert_int_equal(st.cal_slot_1_seq, -1);
        if (pass == 0) st = self_test(&r);
    }
    assert_in_range(t_us - t0, 450000, 800000); /* two runs of ≈ 0.3 s each */
    /* Sampling goes on, without the deflection: the accelerometer reads 1 g again. */
    run_for(&r, 100000);
    const msg_sample_t *s = &last(MSG_SAMPLE)->u.sample;
    const double g =
        sqrt((double)s->acc[0] * s->acc[0] + (double)s->acc[1] * s->acc[1] + (double)s->acc[2] * s->acc[2]);
    assert_in_range((long)g, 16000, 16800);
    command(&r, OP_GET_STATUS, 0);
    assert_in_range(last(MSG_STATUS)->u.status.samples_dropped, 50, 130); /* the two runs' samples */
    file_block_dev_close(&img);
    assert_int_equal(system("fsck.fat -n st_sd.img >/dev/null && mdir -i st_sd.img ::SELFTEST.BIN >/dev/null"), 0);
    remove("st_sd.img");
}

/* An absent chip: SDO floats to the pull-up, every register reads 0xFF. */
static int absent_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n) {
    if (rx) memset(rx, 0xFF, n);
    return 0;
}

static void test_self_test_chip_absent(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    const spi_dev_t absent = {absent_xfer, NULL};
    device_init(&r.dev, &io, absent, absent, &r.flash_dev, NULL, &r.sim, serial, t_us);
    run_for(&r, 100000);
    const msg_self_test_t st = self_test(&r);
    assert_int_equal(st.g_who_am_i_result, ST_FAIL), assert_int_equal(st.g_who_am_i, 0xFF);
    assert_int_equal(st.xm_who_am_i_result, ST_FAIL), assert_int_equal(st.xm_who_am_i, 0xFF);
    /* Without the chip its own self-test cannot run. */
    assert_int_equal(st.acc_st_x_mg_result, ST_NOT_CHECKED);
    assert_int_equal(st.gyr_st_z_mdps_result, ST_NOT_CHECKED);
    assert_int_equal(st.mag_field_mgauss_result, ST_NOT_CHECKED);
    assert_int_equal(st.cal_slot_0_seq_result, ST_NOT_CHECKED); /* the rest is still checked: flash empty */
    assert_int_equal(st.battery_mv_result, ST_PASS);
}

static void test_self_test_wrong_id(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    r.sim.g_regs[LSM9DS0_WHO_AM_I] = 0xD7; /* another ST gyroscope (L3GD20H) where the LSM9DS0 should be */
    const msg_self_test_t st = self_test(&r);
    assert_int_equal(st.g_who_am_i_result, ST_FAIL), assert_int_equal(st.g_who_am_i, 0xD7);
    assert_int_equal(st.xm_who_am_i_result, ST_PASS);
    assert_int_equal(st.acc_st_x_mg_result, ST_NOT_CHECKED);
}

static void test_self_test_out_of_limits(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    run_for(&r, 300000);
    r.sim.st_acc_mg = 30.0f;   /* under 60 mg */
    r.sim.st_gyr_dps = 280.0f; /* over 250 °/s (the ±245 °/s range clips at 286 °/s) */
    msg_self_test_t st = self_test(&r);
    assert_int_equal(st.acc_st_x_mg_result, ST_FAIL), assert_in_range(st.acc_st_x_mg, 25, 35);
    assert_int_equal(st.acc_st_z_mg_result, ST_FAIL);
    assert_int_equal(st.gyr_st_x_mdps_result, ST_FAIL), assert_in_range(st.gyr_st_x_mdps, 251000, 290000);
    assert_int_equal(st.g_who_am_i_result, ST_PASS);
    /* Back inside the limits, the same module passes. */
    r.sim.st_acc_mg = 1600.0f, r.sim.st_gyr_dps = 25.0f;
    st = self_test(&r);
    assert_int_equal(st.acc_st_y_mg_result, ST_PASS), assert_in_range(st.acc_st_y_mg, 1590, 1610);
    assert_int_equal(st.gyr_st_y_mdps_result, ST_PASS), assert_in_range(st.gyr_st_y_mdps, 24000, 26000);
}

static void test_self_test_no_sd_card(void **state) {
    (void)state;
    static sd_log_t log;
    sd_log_init(&log, NULL); /* a slot, no card */
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, &log);
    const msg_self_test_t st = self_test(&r);
    assert_int_equal(st.sd_state_result, ST_FAIL), assert_int_equal(st.sd_state, SD_ABSENT);
    assert_int_equal(st.sd_free_mib_result, ST_NOT_CHECKED);
    assert_int_equal(st.sd_write_read_bytes_result, ST_NOT_CHECKED);
    assert_int_equal(st.g_who_am_i_result, ST_PASS);
}

static void test_self_test_corrupt_slot(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    run_for(&r, 1500000);
    command(&r, OP_SAVE_CALIBRATION, 0);
    command(&r, OP_SAVE_CALIBRATION, 0); /* both slots written: cal_seq 1 and 2 */
    msg_self_test_t st = self_test(&r);
    assert_int_equal(st.cal_slot_0_seq_result, ST_PASS), assert_int_equal(st.cal_slot_0_seq, 1);
    assert_int_equal(st.cal_slot_1_seq_result, ST_PASS), assert_int_equal(st.cal_slot_1_seq, 2);
    r.flash.mem[1][40] ^= 0x10; /* one bit of slot 1's block flipped */
    st = self_test(&r);
    assert_int_equal(st.cal_slot_0_seq_result, ST_PASS);
    assert_int_equal(st.cal_slot_1_seq_result, ST_FAIL), assert_int_equal(st.cal_slot_1_seq, -1);
}

/* The Bluetooth items report what the power-on configuration found (device_set_rn41). */
static void test_self_test_bluetooth_module(void **state) {
    (void)state;
    static rig_t r;
    memset(&r, 0, sizeof r);
    rig_boot(&r, false, NULL);
    device_set_rn41(&r.dev, RN41_OK, 615);
    msg_self_test_t st = self_test(&r);
    assert_int_equal(st.rn41_config_result, ST_PASS), assert_int_equal(st.rn41_config, RN41_OK);
    assert_int_equal(st.rn41_name_result, ST_PASS);
    assert_int_equal(st.rn41_version_x100_result, ST_PASS), assert_int_equal(st.rn41_version_x100, 615);
    device_set_rn41(&r.dev, RN41_CHANGED, 0); /* renamed, but it did not say its version */
    st = self_test(&r);
    assert_int_equal(st.rn41_config_result, ST_PASS);
    assert_int_equal(st.rn41_version_x100_result, ST_FAIL), assert_int_equal(st.rn41_version_x100, 0);
    device_set_rn41(&r.dev, RN41_NO_ANSWER, 0); /* a dead module */
    st = self_test(&r);
    assert_int_equal(st.rn41_config_result, ST_FAIL), assert_int_equal(st.rn41_config, RN41_NO_ANSWER);
    assert_int_equal(st.rn41_name_result, ST_FAIL);
    assert_int_equal(st.rn41_version_x100_result, ST_FAIL);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_info_and_streaming),
        cmocka_unit_test(test_bad_input_is_nacked_or_dropped),
        cmocka_unit_test(test_calibration_round_trip_and_flash),
        cmocka_unit_test(test_cal_seq_is_the_hosts_until_a_save_numbers_it),
        cmocka_unit_test(test_the_start_up_measurement_replaces_the_gyroscope_part_of_an_early_cal_set),
        cmocka_unit_test(test_orientation_and_injected_errors),
        cmocka_unit_test(test_moving_at_start_up_keeps_the_stored_offset),
        cmocka_unit_test(test_start_up_measurement_after_power_on),
        cmocka_unit_test(test_samples_follow_the_sensor_clock),
        cmocka_unit_test(test_a_sensor_that_stops_converting_is_restarted),
        cmocka_unit_test(test_a_save_while_streaming_counts_the_lost_second),
        cmocka_unit_test(test_slow_link_drops_whole_samples),
        cmocka_unit_test(test_clock_rate),
        cmocka_unit_test(test_motion_on_true_time),
        cmocka_unit_test(test_sd_log_session),
        cmocka_unit_test(test_self_test_passes_on_a_sound_module),
        cmocka_unit_test(test_self_test_chip_absent),
        cmocka_unit_test(test_self_test_wrong_id),
        cmocka_unit_test(test_self_test_out_of_limits),
        cmocka_unit_test(test_self_test_no_sd_card),
        cmocka_unit_test(test_self_test_corrupt_slot),
        cmocka_unit_test(test_self_test_bluetooth_module),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
