#include "messages.h"

#include "crc32.h"
#include "le.h"

#define PUT_S(kind, name) le_put_##kind(&p, v->name);
#define PUT_A(kind, name, n)                                                                                           \
    for (int i_ = 0; i_ < (n); i_++) le_put_##kind(&p, v->name[i_]);
#define GET_S(kind, name) v->name = le_get_##kind(&p);
#define GET_A(kind, name, n)                                                                                           \
    for (int i_ = 0; i_ < (n); i_++) v->name[i_] = le_get_##kind(&p);
#define LEN_S(kind, name) +sizeof(kind)
#define LEN_A(kind, name, n) +sizeof(kind) * (n)

/* (static inline: the version-1 layouts are read, never written, without an unused warning) */
#define DEFINE_CODEC(tag, type_t, FIELDS)                                                                              \
    enum { tag##_LEN = 0 FIELDS(LEN_S, LEN_A) };                                                                       \
    static inline uint8_t *put_##tag(uint8_t *p, const type_t *v) { FIELDS(PUT_S, PUT_A) return p; }                   \
    static inline const uint8_t *get_##tag(const uint8_t *p, type_t *v) { FIELDS(GET_S, GET_A) return p; }

DEFINE_CODEC(reply, msg_ack_t, REPLY_FIELDS)
DEFINE_CODEC(sample, msg_sample_t, SAMPLE_FIELDS)
DEFINE_CODEC(status, msg_status_t, STATUS_FIELDS)
DEFINE_CODEC(status_v1, msg_status_t, STATUS_V1_FIELDS)
DEFINE_CODEC(device_info, msg_device_info_t, DEVICE_INFO_FIELDS)
DEFINE_CODEC(device_info_v1, msg_device_info_t, DEVICE_INFO_V1_FIELDS)
DEFINE_CODEC(log_start, msg_log_start_t, LOG_START_FIELDS)
DEFINE_CODEC(log_start_base, msg_log_start_t, LOG_START_BASE_FIELDS)
DEFINE_CODEC(time_sync, msg_time_sync_t, TIME_SYNC_FIELDS)
DEFINE_CODEC(self_test, msg_self_test_t, SELF_TEST_FIELDS)
DEFINE_CODEC(self_test_r2, msg_self_test_t, SELF_TEST_R2_FIELDS)
DEFINE_CODEC(ack, msg_ack_t, ACK_FIELDS)
DEFINE_CODEC(nack, msg_nack_t, NACK_FIELDS)
DEFINE_CODEC(cal_v1, calibration_t, CALIBRATION_V1_FIELDS)
DEFINE_CODEC(cal_gyr, calibration_t, CALIBRATION_GYR_FIELDS)
DEFINE_CODEC(cal_ack, msg_cal_ack_t, CAL_ACK_FIELDS)
DEFINE_CODEC(cal_ack_v1, msg_cal_ack_t, CAL_ACK_V1_FIELDS)
DEFINE_CODEC(sim_motion, sim_motion_t, SIM_MOTION_FIELDS)
DEFINE_CODEC(sim_pose, sim_pose_t, SIM_POSE_FIELDS)
DEFINE_CODEC(sim_error_model, sim_error_model_t, SIM_ERROR_MODEL_FIELDS)
DEFINE_CODEC(sim_gyr_matrix, sim_gyr_matrix_t, SIM_GYR_MATRIX_FIELDS)

_Static_assert(reply_LEN == 3, "reply fields");
_Static_assert(sample_LEN == 47, "SAMPLE layout");
_Static_assert(status_v1_LEN == 26 && status_LEN == 29, "STATUS layout");
_Static_assert(device_info_v1_LEN == 35 && device_info_LEN == 39, "DEVICE_INFO layout");
_Static_assert(cal_v1_LEN + 4 == CALIBRATION_LEN && cal_v1_LEN + cal_gyr_LEN + 4 == CALIBRATION_FORMAT_2_LEN,
               "CALIBRATION layout");

size_t calibration_block_len(uint16_t format) {
    return format == CAL_FORMAT_GYR_MATRIX ? CALIBRATION_FORMAT_2_LEN : CALIBRATION_LEN;
}

/* A block laid out by its format: gyr_m only in format 2 (read as the identity otherwise). */
static uint8_t *put_calibration(uint8_t *p, const calibration_t *v) {
    p = put_cal_v1(p, v);
    if (v->format == CAL_FORMAT_GYR_MATRIX) p = put_cal_gyr(p, v);
    le_put_u32(&p, v->crc);
    return p;
}
static const uint8_t *get_calibration(const uint8_t *p, calibration_t *v) {
    p = get_cal_v1(p, v);
    if (v->format == CAL_FORMAT_GYR_MATRIX) p = get_cal_gyr(p, v);
    else
        for (int i = 0; i < 9; i++) v->gyr_m[i] = i % 4 == 0 ? 1.0f : 0.0f;
    v->crc = le_get_u32(&p);
    return p;
}
_Static_assert(cal_ack_LEN == 11, "CAL_ACK layout");
_Static_assert(log_start_base_LEN == 12 && log_start_LEN == 16, "LOG_START layout");
_Static_assert(time_sync_LEN == 19, "TIME_SYNC layout");
_Static_assert(self_test_r2_LEN == 3 + 19 * 5 && self_test_LEN == 3 + 20 * 5, "SELF_TEST_RESULT layout");
_Static_assert(sim_error_model_LEN == 108, "sim_set_error_model layout");

/* The CALIBRATION message: reply fields, then the block (version 1: the block only). */
static uint8_t *put_calibration_msg(uint8_t *p, const msg_calibration_t *v) {
    const msg_ack_t r = {v->req_seq, v->req_type, v->opcode};
    return put_calibration(put_reply(p, &r), &v->block);
}
static const uint8_t *get_calibration_msg(const uint8_t *p, uint8_t version, msg_calibration_t *v) {
    if (version >= 2) {
        msg_ack_t r;
        p = get_reply(p, &r);
        v->req_seq = r.req_seq, v->req_type = r.req_type, v->opcode = r.opcode;
    }
    return get_calibration(p, &v->block);
}

int msg_payload_len(uint8_t version, uint8_t type) {
    const bool v2 = version >= 2;
    switch (type) {
    case MSG_SAMPLE: return sample_LEN;
    case MSG_STATUS: return v2 ? status_LEN : status_v1_LEN;
    case MSG_DEVICE_INFO: return v2 ? device_info_LEN : device_info_v1_LEN;
    case MSG_LOG_START: return log_start_base_LEN; /* + session_id (revision 1), read when present */
    case MSG_TIME_SYNC: return v2 ? time_sync_LEN : -1;
    case MSG_SELF_TEST_RESULT: return v2 ? self_test_r2_LEN : -1; /* + later items, read when present */
    case MSG_ACK: return ack_LEN;
    case MSG_NACK: return nack_LEN;
    case MSG_CAL_GET: return 0;
    case MSG_CAL_SET: return CALIBRATION_LEN; /* format 1's; a block's own length follows its format */
    case MSG_CALIBRATION: return (v2 ? reply_LEN : 0) + CALIBRATION_LEN;
    case MSG_CAL_ACK: return v2 ? cal_ack_LEN : cal_ack_v1_LEN;
    default: return -1;
    }
}

bool msg_to_device(uint8_t type) { return type == MSG_COMMAND || type == MSG_CAL_GET || type == MSG_CAL_SET; }

int msg_command_args_len(uint8_t opcode) {
    switch (opcode) {
    case OP_START_STREAM:
    case OP_STOP_STREAM:
    case OP_START_LOG:
    case OP_STOP_LOG:
    case OP_SAVE_CALIBRATION:
    case OP_REBOOT:
    case OP_GET_INFO:
    case OP_GET_STATUS:
    case OP_SELF_TEST: return 0;
    case OP_SET_RATE:
    case OP_SET_NODE_ID: return 1;
    case OP_SIM_SET_MOTION: return sim_motion_LEN;
    case OP_SIM_SET_POSE: return sim_pose_LEN;
    case OP_SIM_SET_ERROR_MODEL: return sim_error_model_LEN;
    case OP_SIM_SET_GYR_MATRIX: return sim_gyr_matrix_LEN;
    case OP_TIME_BEACON: return 8;
    case OP_START_LOG_SESSION:
    case OP_SIM_SET_CLOCK_PPM: return 4;
    default: return -1;
    }
}

size_t msg_pack(const msg_t *m, uint8_t *payload) {
    uint8_t *p = payload;
    switch (m->type) {
    case MSG_SAMPLE: p = put_sample(p, &m->u.sample); break;
    case MSG_STATUS: p = put_status(p, &m->u.status); break;
    case MSG_DEVICE_INFO: p = put_device_info(p, &m->u.device_info); break;
    case MSG_LOG_START: p = put_log_start(p, &m->u.log_start); break;
    case MSG_ACK: p = put_ack(p, &m->u.ack); break;
    case MSG_NACK: p = put_nack(p, &m->u.nack); break;
    case MSG_CAL_GET: break;
    case MSG_CAL_SET: p = put_calibration(p, &m->u.cal_set); break;
    case MSG_CALIBRATION: p = put_calibration_msg(p, &m->u.calibration); break;
    case MSG_CAL_ACK: p = put_cal_ack(p, &m->u.cal_ack); break;
    case MSG_TIME_SYNC: p = put_time_sync(p, &m->u.time_sync); break;
    case MSG_SELF_TEST_RESULT: p = put_self_test(p, &m->u.self_test); break;
    case MSG_COMMAND: {
        const msg_command_t *c = &m->u.command;
        le_put_u8(&p, c->opcode);
        switch (c->opcode) {
        case OP_SET_RATE: le_put_u8(&p, c->arg.rate_hz); break;
        case OP_SET_NODE_ID: le_put_u8(&p, c->arg.node_id); break;
        case OP_SIM_SET_MOTION: p = put_sim_motion(p, &c->arg.sim_motion); break;
        case OP_SIM_SET_POSE: p = put_sim_pose(p, &c->arg.sim_pose); break;
        case OP_SIM_SET_ERROR_MODEL: p = put_sim_error_model(p, &c->arg.sim_error_model); break;
        case OP_SIM_SET_GYR_MATRIX: p = put_sim_gyr_matrix(p, &c->arg.sim_gyr_matrix); break;
        case OP_TIME_BEACON: le_put_u64(&p, c->arg.host_t_us); break;
        case OP_START_LOG_SESSION: le_put_u32(&p, c->arg.session_id); break;
        case OP_SIM_SET_CLOCK_PPM: le_put_f32(&p, c->arg.clock_ppm); break;
        default: break;
        }
        break;
    }
    default: break;
    }
    return (size_t)(p - payload);
}

msg_status_code_t msg_unpack(uint8_t version, uint8_t type, const uint8_t *payload, size_t len, msg_t *m) {
    int want = msg_payload_len(version, type);
    if (want < 0 && type != MSG_COMMAND) return MSG_ERR_UNKNOWN_TYPE;
    if (type == MSG_CAL_SET || type == MSG_CALIBRATION) {
        /* The block's length follows its format (the first field of the block). */
        const size_t at = (size_t)want - CALIBRATION_LEN;
        if (len >= at + 2) want = (int)(at + calibration_block_len((uint16_t)(payload[at] | payload[at + 1] << 8)));
    }
    /* A device→host payload may be longer (a later revision's fields, ignored); a request not. */
    if (want >= 0 && (len < (size_t)want || (msg_to_device(type) && len != (size_t)want))) return MSG_ERR_BAD_LENGTH;
    m->type = type;
    m->version = version;
    const uint8_t *p = payload;
    const bool v2 = version >= 2;
    switch (type) {
    case MSG_SAMPLE: get_sample(p, &m->u.sample); break;
    case MSG_STATUS:
        m->u.status = (msg_status_t){0};
        if (v2) get_status(p, &m->u.status);
        else get_status_v1(p, &m->u.status);
        break;
    case MSG_DEVICE_INFO:
        m->u.device_info = (msg_device_info_t){0};
        if (v2) get_device_info(p, &m->u.device_info);
        else get_device_info_v1(p, &m->u.device_info);
        break;
    case MSG_LOG_START:
        m->u.log_start = (msg_log_start_t){0};
        if (len >= log_start_LEN) get_log_start(p, &m->u.log_start);
        else get_log_start_base(p, &m->u.log_start);
        break;
    case MSG_TIME_SYNC: get_time_sync(p, &m->u.time_sync); break;
    case MSG_SELF_TEST_RESULT:
        m->u.self_test = (msg_self_test_t){0};
        if (len >= self_test_LEN) get_self_test(p, &m->u.self_test);
        else get_self_test_r2(p, &m->u.self_test);
        break;
    case MSG_ACK: get_ack(p, &m->u.ack); break;
    case MSG_NACK: get_nack(p, &m->u.nack); break;
    case MSG_CAL_GET: break;
    case MSG_CAL_SET: get_calibration(p, &m->u.cal_set); break;
    case MSG_CALIBRATION:
        m->u.calibration = (msg_calibration_t){0};
        get_calibration_msg(p, version, &m->u.calibration);
        break;
    case MSG_CAL_ACK:
        m->u.cal_ack = (msg_cal_ack_t){0};
        if (v2) get_cal_ack(p, &m->u.cal_ack);
        else get_cal_ack_v1(p, &m->u.cal_ack);
        break;
    case MSG_COMMAND: {
        if (len < 1) return MSG_ERR_BAD_LENGTH;
        msg_command_t *c = &m->u.command;
        c->opcode = le_get_u8(&p);
        int args = msg_command_args_len(c->opcode);
        if (args < 0) return MSG_ERR_UNKNOWN_COMMAND;
        if ((size_t)args != len - 1) return MSG_ERR_BAD_LENGTH;
        switch (c->opcode) {
        case OP_SET_RATE: c->arg.rate_hz = le_get_u8(&p); break;
        case OP_SET_NODE_ID: c->arg.node_id = le_get_u8(&p); break;
        case OP_SIM_SET_MOTION: get_sim_motion(p, &c->arg.sim_motion); break;
        case OP_SIM_SET_POSE: get_sim_pose(p, &c->arg.sim_pose); break;
        case OP_SIM_SET_ERROR_MODEL: get_sim_error_model(p, &c->arg.sim_error_model); break;
        case OP_SIM_SET_GYR_MATRIX: get_sim_gyr_matrix(p, &c->arg.sim_gyr_matrix); break;
        case OP_TIME_BEACON: c->arg.host_t_us = le_get_u64(&p); break;
        case OP_START_LOG_SESSION: c->arg.session_id = le_get_u32(&p); break;
        case OP_SIM_SET_CLOCK_PPM: c->arg.clock_ppm = le_get_f32(&p); break;
        default: break;
        }
        break;
    }
    default: return MSG_ERR_UNKNOWN_TYPE;
    }
    return MSG_OK;
}

uint32_t calibration_crc(const calibration_t *c) {
    uint8_t buf[CALIBRATION_FORMAT_2_LEN];
    size_t n = (size_t)(put_calibration(buf, c) - buf);
    return crc32(buf, n - 4);
}

bool calibration_crc_ok(const calibration_t *c) { return calibration_crc(c) == c->crc; }

void calibration_identity(calibration_t *c) {
    *c = (calibration_t){.format = CAL_FORMAT, .flags = CAL_GYR_DEADBAND};
    c->acc_x[0] = c->acc_x[4] = c->acc_x[8] = 1.0f;
    c->mag_mr[0] = c->mag_mr[4] = c->mag_mr[8] = 1.0f;
    c->gyr_m[0] = c->gyr_m[4] = c->gyr_m[8] = 1.0f;
    c->crc = calibration_crc(c);
}

bool calibration_converts(const calibration_t *c) {
    calibration_t id;
    calibration_identity(&id);
    for (int i = 0; i < 12; i++)
        if (c->acc_x[i] != id.acc_x[i]) return true;
    for (int i = 0; i < 9; i++)
        if (c->mag_mr[i] != id.mag_mr[i]) return true;
    for (int i = 0; i < 3; i++)
        if (c->mag_mr0[i] != id.mag_mr0[i]) return true;
    return false;
}
