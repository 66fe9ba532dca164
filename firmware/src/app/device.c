#include "device.h"

#include <math.h>
#include <string.h>

#include "app/calibration.h"
#include "app/self_test.h"
#include "drivers/flash_store.h"
#include "protocol/encoder.h"

#define DEG_TO_RAD 0.017453292f

static void send(device_t *d, const msg_t *m, bool is_sample) {
    uint8_t buf[FRAME_MAX_WIRE_LEN];
    size_t n = msg_encode(m, d->tx_seq, buf, sizeof buf);
    if (n && d->io.link_write(d->io.ctx, buf, n) == n) {
        d->tx_seq++;
    } else if (is_sample) {
        d->samples_dropped++; /* link slower than the samples: drop whole frames, never half */
    }
}

static void ack(device_t *d, uint8_t seq, uint8_t type, uint8_t opcode) {
    msg_t m = {.type = MSG_ACK, .u.ack = {.req_seq = seq, .req_type = type, .opcode = opcode}};
    send(d, &m, false);
}

static void nack(device_t *d, uint8_t seq, uint8_t type, uint8_t opcode, uint8_t reason) {
    msg_t m = {.type = MSG_NACK, .u.nack = {.req_seq = seq, .req_type = type, .opcode = opcode, .reason = reason}};
    send(d, &m, false);
}

/* The answers name their request (docs/protocol.md, "Requests and answers"); the messages nobody
 * asked for (STATUS once a second, the SD log's header) name none: all three fields 0. */
typedef struct {
    uint8_t seq, type, opcode;
} request_t;
static const request_t unasked = {0, 0, 0};

static void device_info(const device_t *d, request_t q, msg_device_info_t *i) {
    *i = (msg_device_info_t){
        .req_seq = q.seq,
        .req_type = q.type,
        .opcode = q.opcode,
        .fw_version = {FW_VERSION_MAJOR, FW_VERSION_MINOR, FW_VERSION_PATCH},
        .protocol_version = PROTOCOL_VERSION,
        .node_id = d->node_id,
        .hw_flags = d->sim ? 1 : 0,
        .acc_range_g = d->imu.config.acc_range_g,
        .mag_range_gauss = d->imu.config.mag_range_gauss,
        .gyr_range_dps = d->imu.config.gyr_range_dps,
        .acc_mg_per_lsb = d->imu.acc_mg_per_lsb,
        .gyr_mdps_per_lsb = d->imu.gyr_mdps_per_lsb,
        .mag_mgauss_per_lsb = d->imu.mag_mgauss_per_lsb,
        .max_rate_hz = RATE_MAX_HZ,
        .protocol_revision = PROTOCOL_REVISION,
    };
    memcpy(i->serial, d->serial, 12);
}

static uint16_t board_status(const device_t *d) { return d->io.board_status ? d->io.board_status(d->io.ctx) : 0; }
static bool supply_low(const device_t *d) { return board_status(d) & STATUS_LOW_SUPPLY; }

static msg_t status_message(const device_t *d, request_t q, uint64_t now_us) {
    bool logging = d->log && sd_log_is_open(d->log);
    msg_t m = {.type = MSG_STATUS};
    msg_status_t *s = &m.u.status;
    s->req_seq = q.seq, s->req_type = q.type, s->opcode = q.opcode;
    s->t_us = now_us;
    s->battery_mv = d->io.battery_mv ? d->io.battery_mv(d->io.ctx) : 0;
    s->power = d->io.power_flags ? d->io.power_flags(d->io.ctx) : 0;
    s->sd_state = d->log ? sd_log_state(d->log) : SD_ABSENT;
    s->samples_dropped = d->samples_dropped + (d->log ? d->log->samples_dropped : 0);
    s->rx_errors = d->rx.stats.cobs_errors + d->rx.stats.crc_errors + d->rx.stats.oversize + d->rx.stats.too_short;
    s->rate_hz = d->rate_hz;
    s->node_id = d->node_id;
    s->flags =
        (uint16_t)((d->streaming ? STATUS_STREAMING : 0) | (logging ? STATUS_LOGGING : 0) |
                   (d->gyr_offset_stored ? STATUS_GYR_OFFSET_STORED : 0) | (d->cal_converts ? 0 : STATUS_CAL_DEFAULT) |
                   (d->sim ? STATUS_SIMULATED : 0) | (d->sensor_fault ? STATUS_SENSOR_FAULT : 0) |
                   (d->cal_unsaved ? STATUS_CAL_UNSAVED : 0) | board_status(d));
    s->log_file = logging ? d->log->file_no : 0;
    return m;
}

static void send_status(device_t *d, request_t q, uint64_t now_us) {
    msg_t m = status_message(d, q, now_us);
    send(d, &m, false);
}

static void restart_timing(device_t *d, uint64_t now_us) { d->next_sample_us = now_us; }

void device_set_rn41(device_t *d, int8_t rn41_status, uint16_t rn41_version_x100) {
    d->rn41_configured = true;
    d->rn41_status = rn41_status;
    d->rn41_version_x100 = rn41_version_x100;
}

uint64_t device_clock_us(device_t *d, uint64_t timer_us) {
    d->last_timer_us = timer_us;
    if (d->clock_ppb == 0) return timer_us - d->anchor_timer_us + d->anchor_clock_us;
    const int64_t dt_us = (int64_t)(timer_us - d->anchor_timer_us);
    /* |ppb| ≤ 1e6 and dt < 2^43 µs (100 days): the product stays within int64. */
    return d->anchor_clock_us + (uint64_t)(dt_us + dt_us * d->clock_ppb / 1000000000);
}

#if FW_SIMULATED
/* The timer reading at which the time base shows clock_us: the simulated motion runs on the
 * timer (true time), so a profile started at the device time of a command starts at this. */
static uint64_t timer_at_clock_us(const device_t *d, uint64_t clock_us) {
    const int64_t dt_us = (int64_t)(clock_us - d->anchor_clock_us);
    if (d->clock_ppb == 0) return d->anchor_timer_us + (uint64_t)dt_us;
    /* dt / (1 + ppb·1e-9) = dt − dt·ppb / (1e9 + ppb): within int64 as in device_clock_us. */
    return d->anchor_timer_us + (uint64_t)(dt_us - dt_us * d->clock_ppb / (1000000000 + d->clock_ppb));
}

/* The clock runs at the new rate from now on, continuing from the time it shows now. */
static void set_clock_ppb(device_t *d, int32_t ppb) {
    const uint64_t timer_us = d->last_timer_us;
    d->anchor_clock_us = device_clock_us(d, timer_us);
    d->anchor_timer_us = timer_us;
    d->clock_ppb = ppb;
}
#endif

static int start_log(device_t *d, uint32_t session_id, uint64_t now_us) {
    if (!d->log || supply_low(d)) return -1;
    msg_t info = {.type = MSG_DEVICE_INFO}, cal = {.type = MSG_CALIBRATION, .u.calibration.block = d->cal};
    device_info(d, unasked, &info.u.device_info);
    return sd_log_start(d->log, now_us, d->rate_hz, session_id, &info, &cal);
}

void device_init(device_t *d, const device_io_t *io, spi_dev_t imu_g, spi_dev_t imu_xm, const flash_dev_t *flash,
                 sd_log_t *log, lsm9ds0_sim_t *sim, const uint8_t serial[12], uint64_t now_us) {
    memset(d, 0, sizeof *d);
    d->io = *io;
    d->flash = flash;
    d->log = log;
    d->sim = sim;
    memcpy(d->serial, serial, 12);
    d->rate_hz = DEVICE_DEFAULT_RATE_HZ;
    d->imu_ok = lsm9ds0_init(&d->imu, imu_g, imu_xm, &lsm9ds0_default_config) == LSM9DS0_OK;
    d->sensor_fault = !d->imu_ok;
    flash_settings_t settings;
    if (flash && flash_store_load(flash, &d->cal, &settings)) {
        d->node_id = settings.node_id;
        if (settings.rate_hz >= RATE_MIN_HZ && settings.rate_hz <= RATE_MAX_HZ) d->rate_hz = settings.rate_hz;
    } else {
        calibration_identity(&d->cal);
    }
    d->cal_converts = calibration_converts(&d->cal);
    /* Until the start-up measurement says otherwise, the stored offset is what we have. */
    d->gyr_offset_stored = true;
    gyro_startup_init(&d->gyro, DEVICE_DEFAULT_RATE_HZ);
    madgwick_init(&d->ahrs, &madgwick_default_settings);
    decoder_init(&d->rx);
    /* The sensor has just been switched on: the first sample once it has converted. */
    d->sensor_on_us = d->last_sample_us = now_us;
    d->next_sample_us = now_us + LSM9DS0_FIRST_DATA_US;
    d->next_status_us = now_us + DEVICE_STATUS_PERIOD_US;
}

static void handle_command(device_t *d, uint8_t seq, const msg_command_t *c, uint64_t now_us) {
    const uint8_t op = c->opcode;
    if (op >= 0x80 && !d->sim) {
        nack(d, seq, MSG_COMMAND, op, NACK_NOT_SUPPORTED);
        return;
    }
    switch (op) {
    case OP_START_STREAM: d->streaming = true; break;
    case OP_STOP_STREAM: d->streaming = false; break;
    case OP_SET_RATE:
        if (c->arg.rate_hz < RATE_MIN_HZ || c->arg.rate_hz > RATE_MAX_HZ) {
            nack(d, seq, MSG_COMMAND, op, NACK_BAD_ARGUMENT);
            return;
        }
        d->rate_hz = c->arg.rate_hz;
        restart_timing(d, now_us);
        break;
    case OP_START_LOG:
    case OP_START_LOG_SESSION:
        if (start_log(d, op == OP_START_LOG_SESSION ? c->arg.session_id : 0, now_us) != 0) {
            nack(d, seq, MSG_COMMAND, op, NACK_SD_ERROR);
            return;
        }
        break;
    case OP_TIME_BEACON: {
        /* The pair of clocks goes to the host and, while logging, into the file: a log maps onto
         * the host's time base later without the link (docs/protocol.md, "Time sync"). */
        msg_t m = {
            .type = MSG_TIME_SYNC,
            .u.time_sync = {
                .req_seq = seq, .req_type = MSG_COMMAND, .opcode = op, .host_t_us = c->arg.host_t_us, .t_us = now_us}};
        send(d, &m, false);
        if (d->log && sd_log_is_open(d->log)) sd_log_write(d->log, &m);
        return;
    }
    case OP_STOP_LOG:
        if (d->log && sd_log_stop(d->log) != 0) {
            nack(d, seq, MSG_COMMAND, op, NACK_SD_ERROR);
            return;
        }
        break;
    case OP_SET_NODE_ID: d->node_id = c->arg.node_id; break;
    case OP_SAVE_CALIBRATION:
        /* Below the PVD threshold the flash may not erase or program (x32 needs VDD ≥ 2.7 V). The
         * store numbers the set (newest stored cal_seq + 1) and the set in force takes that
         * number and its CRC. */
        if (!d->flash || supply_low(d) ||
            flash_store_save(d->flash, &d->cal, &(flash_settings_t){d->node_id, d->rate_hz}) != 0) {
            nack(d, seq, MSG_COMMAND, op, NACK_FLASH_ERROR);
            return;
        }
        d->cal_unsaved = false;
        break;
    case OP_REBOOT:
        ack(d, seq, MSG_COMMAND, op);
        if (d->log) sd_log_stop(d->log);
        if (d->io.reboot) d->io.reboot(d->io.ctx);
        return;
    case OP_GET_INFO: {
        msg_t m = {.type = MSG_DEVICE_INFO};
        device_info(d, (request_t){seq, MSG_COMMAND, op}, &m.u.device_info);
        send(d, &m, false);
        return;
    }
    case OP_GET_STATUS: send_status(d, (request_t){seq, MSG_COMMAND, op}, now_us); return;
    case OP_SELF_TEST: {
        /* Blocks ≈ 0.3 s (the sensor's self-test), as save_calibration blocks for its erase: the
         * samples due meanwhile are counted as dropped by device_poll. */
        msg_t m = {.type = MSG_SELF_TEST_RESULT,
                   .u.self_test = {.req_seq = seq, .req_type = MSG_COMMAND, .opcode = op}};
        self_test_run(d, &m.u.self_test, now_us);
        send(d, &m, false);
        return;
    }
#if FW_SIMULATED
    /* Test-only commands: compiled into the simulated-sensor builds only. */
    case OP_SIM_SET_MOTION:
        if (c->arg.sim_motion.profile > SIM_TAP || !isfinite(c->arg.sim_motion.rate_dps) ||
            fabsf(c->arg.sim_motion.rate_dps) > (c->arg.sim_motion.profile == SIM_TAP ? SIM_TAP_MAX_G : 2000.0f)) {
            nack(d, seq, MSG_COMMAND, op, NACK_BAD_ARGUMENT);
            return;
        }
        /* from the pose in force, on true time */
        sim_motion_start(&d->sim->motion, c->arg.sim_motion.profile, c->arg.sim_motion.rate_dps,
                         timer_at_clock_us(d, now_us));
        break;
    case OP_SIM_SET_POSE:
        if (!sim_pose_ok(c->arg.sim_pose.quat_wxyz)) {
            nack(d, seq, MSG_COMMAND, op, NACK_BAD_ARGUMENT);
            return;
        }
        sim_motion_set_pose(&d->sim->motion, c->arg.sim_pose.quat_wxyz, timer_at_clock_us(d, now_us));
        break;
    case OP_SIM_SET_ERROR_MODEL:
        if (!lsm9ds0_sim_error_model_ok(&c->arg.sim_error_model)) {
            nack(d, seq, MSG_COMMAND, op, NACK_BAD_ARGUMENT);
            return;
        }
        d->sim->errors = c->arg.sim_error_model;
        break;
    case OP_SIM_SET_GYR_MATRIX:
        if (!lsm9ds0_sim_gyr_matrix_ok(c->arg.sim_gyr_matrix.gyr_matrix)) {
            nack(d, seq, MSG_COMMAND, op, NACK_BAD_ARGUMENT);
            return;
        }
        memcpy(d->sim->gyr_matrix, c->arg.sim_gyr_matrix.gyr_matrix, sizeof d->sim->gyr_matrix);
        break;
    case OP_SIM_SET_CLOCK_PPM:
        if (!isfinite(c->arg.clock_ppm) || fabsf(c->arg.clock_ppm) > 1000.0f) {
            nack(d, seq, MSG_COMMAND, op, NACK_BAD_ARGUMENT);
            return;
        }
        set_clock_ppb(d, (int32_t)lroundf(c->arg.clock_ppm * 1000.0f));
        break;
#endif
    default: nack(d, seq, MSG_COMMAND, op, NACK_UNKNOWN_COMMAND); return;
    }
    ack(d, seq, MSG_COMMAND, op);
}

static void handle(device_t *d, uint8_t seq, const msg_t *m, uint64_t now_us) {
    /* Version 1 frames decode, but this device speaks version 2 only: the NACK (a version-2
     * frame) tells the host which version to use. */
    if (m->version != PROTOCOL_VERSION) {
        nack(d, seq, m->type, m->type == MSG_COMMAND ? m->u.command.opcode : 0, NACK_BAD_VERSION);
        return;
    }
    switch (m->type) {
    case MSG_COMMAND: handle_command(d, seq, &m->u.command, now_us); break;
    case MSG_CAL_GET: {
        msg_t r = {.type = MSG_CALIBRATION,
                   .u.calibration = {.req_seq = seq, .req_type = MSG_CAL_GET, .opcode = 0, .block = d->cal}};
        send(d, &r, false);
        break;
    }
    case MSG_CAL_SET: {
        const calibration_t *c = &m->u.cal_set;
        if (!calibration_crc_ok(c)) {
            nack(d, seq, MSG_CAL_SET, 0, NACK_BAD_CAL_CRC);
        } else if (!calibration_valid(c)) {
            nack(d, seq, MSG_CAL_SET, 0, NACK_BAD_ARGUMENT);
        } else {
            /* In force as sent (its cal_seq too, until a save numbers it). A start-up measurement
             * still running replaces its gyroscope part when it completes, as any set's. */
            d->cal = *c;
            d->cal_converts = calibration_converts(c);
            d->cal_unsaved = true;
            msg_t r = {.type = MSG_CAL_ACK,
                       .u.cal_ack = {.req_seq = seq, .req_type = MSG_CAL_SET, .cal_seq = c->cal_seq, .crc = c->crc}};
            send(d, &r, false);
        }
        break;
    }
    default: nack(d, seq, m->type, 0, NACK_NOT_SUPPORTED); break; /* a device→host message */
    }
}

void device_rx(device_t *d, const uint8_t *data, size_t n, uint64_t now_us) {
    for (size_t i = 0; i < n; i++) {
        msg_t m;
        uint8_t seq;
        decode_reject_t rej;
        switch (decoder_push(&d->rx, data[i], &seq, &m, &rej)) {
        case DECODE_MESSAGE: handle(d, seq, &m, now_us); break;
        case DECODE_REJECTED:
            /* A frame of another version is refused for its version, whatever else is wrong
             * with it (docs/protocol.md, "Receiving"): the host learns which version to use. */
            nack(d, rej.seq, rej.type, rej.opcode, rej.version != PROTOCOL_VERSION ? NACK_BAD_VERSION : rej.reason);
            break;
        default: break; /* garbage: counted in rx stats, never answered */
        }
    }
}

static void sensor_on(device_t *d, uint64_t now_us) {
    d->imu_ok = lsm9ds0_init(&d->imu, d->imu.g, d->imu.xm, &d->imu.config) == LSM9DS0_OK;
    d->sensor_on_us = now_us;
    d->stale_run = 0;
    d->sensor_restarts++;
}

static void take_sample(device_t *d, uint64_t now_us) {
    lsm9ds0_raw_t raw;
    bool fault = !d->imu_ok || lsm9ds0_read(&d->imu, &raw) != LSM9DS0_OK;
    if (fault) raw = d->last_raw; /* repeat the last good values, flagged */
    /* A sensor with no new conversion repeats its previous values: flagged too. */
    bool stale = !fault && raw.fresh != LSM9DS0_NEW_ALL;
    d->stale_run = stale ? (uint16_t)(d->stale_run + 1) : 0;
    fault |= stale;
    d->sensor_fault = fault;
    d->last_raw = raw;
    d->last_sample_us = now_us;
    if (d->stale_run >= DEVICE_STALE_REINIT) sensor_on(d, now_us);

    /* The start-up measurement: settled, new data only (DocID024763: the first conversion comes
     * one ODR period after power-down is left, and the gyroscope's filter then settles). */
    if (!fault && now_us - d->sensor_on_us >= DEVICE_SENSOR_SETTLE_US && gyro_startup_add(&d->gyro, raw.gyr, raw.mag) &&
        d->gyro.still) {
        gyro_startup_result(&d->gyro, d->cal.gyr_offset, d->cal.gyr_sigma);
        d->cal.crc = calibration_crc(&d->cal);
        d->gyr_offset_stored = false;
    }
    calibrated_t c;
    calibration_apply(&d->cal, raw.acc, raw.gyr, raw.mag, &c);
    const float k = d->imu.gyr_mdps_per_lsb * 1e-3f * DEG_TO_RAD;
    const float gyr_rad_s[3] = {c.gyr_counts[0] * k, c.gyr_counts[1] * k, c.gyr_counts[2] * k};
    madgwick_update(&d->ahrs, now_us, c.acc_g, gyr_rad_s, c.mag);

    bool logging = d->log && sd_log_is_open(d->log);
    msg_t m = {.type = MSG_SAMPLE};
    msg_sample_t *s = &m.u.sample;
    s->t_us = now_us;
    s->node_id = d->node_id;
    bool clipped = false;
    for (int i = 0; i < 3; i++) {
        s->acc[i] = raw.acc[i], s->gyr[i] = raw.gyr[i], s->mag[i] = raw.mag[i];
        clipped |= raw.acc[i] == INT16_MAX || raw.acc[i] == INT16_MIN || raw.gyr[i] == INT16_MAX ||
                   raw.gyr[i] == INT16_MIN || raw.mag[i] == INT16_MAX || raw.mag[i] == INT16_MIN;
    }
    s->temp_cdeg = raw.temp_cdeg;
    memcpy(s->quat_wxyz, d->ahrs.q, sizeof s->quat_wxyz);
    s->flags =
        (uint16_t)((d->cal_converts ? SAMPLE_CALIBRATED : 0) | (d->gyr_offset_stored ? SAMPLE_GYR_OFFSET_STORED : 0) |
                   (fault ? SAMPLE_SENSOR_FAULT : 0) | (clipped ? SAMPLE_CLIPPED : 0) |
                   (d->sim ? SAMPLE_SIMULATED : 0) | (logging ? SAMPLE_LOGGING : 0));
    if (d->streaming) send(d, &m, true);
    if (logging) sd_log_write(d->log, &m);
}

/* A due sample waits (up to a quarter period) until all three sensors have new data. */
static bool sensor_ready(device_t *d, uint64_t now_us, uint64_t period_us) {
    if (!d->imu_ok || now_us - d->next_sample_us >= period_us / 4) return true;
    uint8_t ready;
    if (lsm9ds0_data_ready(&d->imu, &ready) != LSM9DS0_OK || ready == LSM9DS0_NEW_ALL) return true;
    d->sample_waited = true;
    return false;
}

void device_poll(device_t *d, uint64_t now_us) {
    const uint64_t period_us = 1000000u / d->rate_hz;
    if (!d->imu_ok && now_us - d->sensor_on_us >= DEVICE_STATUS_PERIOD_US) sensor_on(d, now_us); /* try again */
    if (now_us >= d->next_sample_us && sensor_ready(d, now_us, period_us)) {
        /* More than a period late (a long command, a slow card, a flash erase): count what was
         * skipped and restart the grid instead of sending a burst. After waiting for the
         * sensor, restart it from the sensor's data. */
        if (now_us - d->next_sample_us >= period_us) {
            d->samples_dropped += (uint32_t)((now_us - d->next_sample_us) / period_us);
            d->next_sample_us = now_us;
        } else if (d->sample_waited) {
            d->next_sample_us = now_us;
        }
        d->sample_waited = false;
        d->next_sample_us += period_us;
        take_sample(d, now_us);
    }
    /* Below the PVD threshold: close the log while the card can still take the writes. */
    if (d->log && sd_log_is_open(d->log) && supply_low(d)) sd_log_stop(d->log);
    if (now_us >= d->next_status_us) {
        d->next_status_us = now_us + DEVICE_STATUS_PERIOD_US;
        if (d->streaming) send_status(d, unasked, now_us);
        /* The log gets a STATUS every second too (docs/protocol.md): its battery and drop track. */
        if (d->log && sd_log_is_open(d->log)) {
            msg_t m = status_message(d, unasked, now_us);
            sd_log_write(d->log, &m);
        }
        if (d->log) sd_log_tick(d->log, now_us);
    }
}

bool device_healthy(const device_t *d, uint64_t now_us) { return now_us - d->last_sample_us <= DEVICE_HEALTHY_GAP_US; }
