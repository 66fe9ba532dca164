#include "message_json.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const sd_names[] = {"absent", "idle", "logging", "error", "full"};
static const char *const nack_names[] = {"none",         "unknown_type", "unknown_command", "bad_length",
                                         "bad_argument", "bad_version",  "bad_cal_crc",     "not_supported",
                                         "busy",         "flash_error",  "sd_error"};
static const struct {
    uint8_t opcode;
    const char *name;
} commands[] = {
    {OP_START_STREAM, "start_stream"},
    {OP_STOP_STREAM, "stop_stream"},
    {OP_SET_RATE, "set_rate"},
    {OP_START_LOG, "start_log"},
    {OP_STOP_LOG, "stop_log"},
    {OP_SET_NODE_ID, "set_node_id"},
    {OP_SAVE_CALIBRATION, "save_calibration"},
    {OP_REBOOT, "reboot"},
    {OP_GET_INFO, "get_info"},
    {OP_GET_STATUS, "get_status"},
    {OP_SIM_SET_MOTION, "sim_set_motion"},
    {OP_SIM_SET_POSE, "sim_set_pose"},
    {OP_SIM_SET_ERROR_MODEL, "sim_set_error_model"},
    {OP_TIME_BEACON, "time_beacon"},
    {OP_START_LOG_SESSION, "start_log_session"},
    {OP_SIM_SET_CLOCK_PPM, "sim_set_clock_ppm"},
    {OP_SIM_SET_GYR_MATRIX, "sim_set_gyr_matrix"},
    {OP_SELF_TEST, "self_test"},
};

static cJSON *num(double v) { return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull(); }
#define TO_S(kind, name) cJSON_AddItemToObject(o, #name, num((double)v->name));
#define TO_A(kind, name, n)                                                                                            \
    {                                                                                                                  \
        cJSON *a_ = cJSON_AddArrayToObject(o, #name);                                                                  \
        for (int i_ = 0; i_ < (n); i_++) cJSON_AddItemToArray(a_, num((double)v->name[i_]));                           \
    }
static double get(const cJSON *o, const char *name) {
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, name);
    return cJSON_IsNumber(x) ? x->valuedouble : NAN;
}
#define FROM_S(kind, name) v->name = (kind)get(o, #name);
#define FROM_A(kind, name, n)                                                                                          \
    {                                                                                                                  \
        const cJSON *a_ = cJSON_GetObjectItemCaseSensitive(o, #name);                                                  \
        for (int i_ = 0; i_ < (n); i_++) {                                                                             \
            const cJSON *x_ = cJSON_GetArrayItem(a_, i_);                                                              \
            v->name[i_] = (kind)(cJSON_IsNumber(x_) ? x_->valuedouble : NAN);                                          \
        }                                                                                                              \
    }

static const char *type_name(uint8_t t) {
    switch (t) {
    case MSG_SAMPLE: return "sample";
    case MSG_STATUS: return "status";
    case MSG_DEVICE_INFO: return "device_info";
    case MSG_LOG_START: return "log_start";
    case MSG_COMMAND: return "command";
    case MSG_ACK: return "ack";
    case MSG_NACK: return "nack";
    case MSG_CAL_GET: return "cal_get";
    case MSG_CAL_SET: return "cal_set";
    case MSG_CALIBRATION: return "calibration";
    case MSG_CAL_ACK: return "cal_ack";
    case MSG_TIME_SYNC: return "time_sync";
    case MSG_SELF_TEST_RESULT: return "self_test_result";
    default: return "?";
    }
}

/* The block's fields as its format has them: gyr_m in format 2 only. */
static void calibration_to_json(cJSON *o, const calibration_t *v) {
    CALIBRATION_V1_FIELDS(TO_S, TO_A)
    if (v->format == CAL_FORMAT_GYR_MATRIX) { CALIBRATION_GYR_FIELDS(TO_S, TO_A) }
    TO_S(u32, crc)
    cJSON_AddBoolToObject(o, "crc_ok", calibration_crc_ok(v));
}

cJSON *message_to_json(const msg_t *m, uint8_t seq) {
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "type", type_name(m->type));
    cJSON_AddNumberToObject(o, "version", m->version);
    cJSON_AddNumberToObject(o, "seq", seq);
    switch (m->type) {
    case MSG_SAMPLE: {
        const msg_sample_t *v = &m->u.sample;
        SAMPLE_FIELDS(TO_S, TO_A)
        break;
    }
    case MSG_STATUS: {
        const msg_status_t *v = &m->u.status;
        STATUS_FIELDS(TO_S, TO_A)
        cJSON_DeleteItemFromObject(o, "power");
        cJSON_AddBoolToObject(o, "charging", v->power & POWER_CHARGING);
        cJSON_AddBoolToObject(o, "power_good", v->power & POWER_GOOD);
        /* an enum value without a name: its number */
        if (v->sd_state < 5) cJSON_ReplaceItemInObject(o, "sd_state", cJSON_CreateString(sd_names[v->sd_state]));
        break;
    }
    case MSG_DEVICE_INFO: {
        const msg_device_info_t *v = &m->u.device_info;
        DEVICE_INFO_FIELDS(TO_S, TO_A)
        char hex[25];
        for (int i = 0; i < 12; i++) sprintf(hex + 2 * i, "%02x", v->serial[i]);
        cJSON_ReplaceItemInObject(o, "serial", cJSON_CreateString(hex));
        break;
    }
    case MSG_LOG_START: {
        const msg_log_start_t *v = &m->u.log_start;
        LOG_START_FIELDS(TO_S, TO_A)
        break;
    }
    case MSG_ACK: {
        const msg_ack_t *v = &m->u.ack;
        ACK_FIELDS(TO_S, TO_A)
        break;
    }
    case MSG_NACK: {
        const msg_nack_t *v = &m->u.nack;
        NACK_FIELDS(TO_S, TO_A)
        if (v->reason >= 1 && v->reason <= 10)
            cJSON_ReplaceItemInObject(o, "reason", cJSON_CreateString(nack_names[v->reason]));
        break;
    }
    case MSG_CALIBRATION: {
        const msg_calibration_t *v = &m->u.calibration;
        REPLY_FIELDS(TO_S, TO_A)
        calibration_to_json(o, &v->block);
        break;
    }
    case MSG_CAL_SET: calibration_to_json(o, &m->u.cal_set); break;
    case MSG_CAL_ACK: {
        const msg_cal_ack_t *v = &m->u.cal_ack;
        CAL_ACK_FIELDS(TO_S, TO_A)
        break;
    }
    case MSG_SELF_TEST_RESULT: {
        const msg_self_test_t *v = &m->u.self_test;
        SELF_TEST_FIELDS(TO_S, TO_A)
        break;
    }
    case MSG_TIME_SYNC: {
        const msg_time_sync_t *v = &m->u.time_sync;
        TIME_SYNC_FIELDS(TO_S, TO_A)
        break;
    }
    case MSG_COMMAND: {
        const msg_command_t *c = &m->u.command;
        for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
            if (commands[i].opcode == c->opcode) cJSON_AddStringToObject(o, "command", commands[i].name);
        if (c->opcode == OP_SET_RATE) cJSON_AddNumberToObject(o, "rate_hz", c->arg.rate_hz);
        if (c->opcode == OP_SET_NODE_ID) cJSON_AddNumberToObject(o, "node_id", c->arg.node_id);
        if (c->opcode == OP_SIM_SET_MOTION) {
            const sim_motion_t *v = &c->arg.sim_motion;
            SIM_MOTION_FIELDS(TO_S, TO_A)
        }
        if (c->opcode == OP_SIM_SET_POSE) {
            const sim_pose_t *v = &c->arg.sim_pose;
            SIM_POSE_FIELDS(TO_S, TO_A)
        }
        if (c->opcode == OP_SIM_SET_ERROR_MODEL) {
            const sim_error_model_t *v = &c->arg.sim_error_model;
            SIM_ERROR_MODEL_FIELDS(TO_S, TO_A)
        }
        if (c->opcode == OP_SIM_SET_GYR_MATRIX) {
            const sim_gyr_matrix_t *v = &c->arg.sim_gyr_matrix;
            SIM_GYR_MATRIX_FIELDS(TO_S, TO_A)
        }
        if (c->opcode == OP_TIME_BEACON) cJSON_AddNumberToObject(o, "host_t_us", (double)c->arg.host_t_us);
        if (c->opcode == OP_START_LOG_SESSION) cJSON_AddNumberToObject(o, "session_id", c->arg.session_id);
        if (c->opcode == OP_SIM_SET_CLOCK_PPM) cJSON_AddItemToObject(o, "ppm", num(c->arg.clock_ppm));
        break;
    }
    default: break;
    }
    return o;
}

/* An enum field: its name, or the number of a value without one. */
static int index_of(const char *const *names, int n, const cJSON *s) {
    if (cJSON_IsNumber(s)) return (int)s->valuedouble;
    for (int i = 0; i < n; i++)
        if (cJSON_IsString(s) && strcmp(names[i], s->valuestring) == 0) return i;
    return -1;
}

/* A block from its JSON: gyr_m when the format is 2, the identity otherwise. */
static void calibration_from_json(const cJSON *o, calibration_t *v) {
    CALIBRATION_V1_FIELDS(FROM_S, FROM_A)
    if (v->format == CAL_FORMAT_GYR_MATRIX) {
        CALIBRATION_GYR_FIELDS(FROM_S, FROM_A)
    } else {
        for (int i = 0; i < 9; i++) v->gyr_m[i] = i % 4 == 0 ? 1.0f : 0.0f;
    }
    FROM_S(u32, crc)
}

bool message_from_json(const cJSON *o, msg_t *m, uint8_t *seq) {
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(o, "type");
    if (!cJSON_IsString(t)) return false;
    memset(m, 0, sizeof *m);
    *seq = (uint8_t)get(o, "seq");
    m->version = (uint8_t)get(o, "version");
    static const uint8_t types[] = {MSG_SAMPLE,  MSG_STATUS,    MSG_DEVICE_INFO,     MSG_LOG_START, MSG_COMMAND,
                                    MSG_ACK,     MSG_NACK,      MSG_CAL_GET,         MSG_CAL_SET,   MSG_CALIBRATION,
                                    MSG_CAL_ACK, MSG_TIME_SYNC, MSG_SELF_TEST_RESULT};
    m->type = 0;
    for (size_t i = 0; i < sizeof types; i++)
        if (strcmp(type_name(types[i]), t->valuestring) == 0) m->type = types[i];
    switch (m->type) {
    case MSG_SAMPLE: {
        msg_sample_t *v = &m->u.sample;
        SAMPLE_FIELDS(FROM_S, FROM_A)
        return true;
    }
    case MSG_STATUS: {
        msg_status_t *v = &m->u.status;
        STATUS_FIELDS(FROM_S, FROM_A)
        v->power = (uint8_t)((cJSON_IsTrue(cJSON_GetObjectItem(o, "charging")) ? POWER_CHARGING : 0) |
                             (cJSON_IsTrue(cJSON_GetObjectItem(o, "power_good")) ? POWER_GOOD : 0));
        v->sd_state = (uint8_t)index_of(sd_names, 5, cJSON_GetObjectItem(o, "sd_state"));
        return true;
    }
    case MSG_DEVICE_INFO: {
        msg_device_info_t *v = &m->u.device_info;
        DEVICE_INFO_FIELDS(FROM_S, FROM_A)
        const cJSON *s = cJSON_GetObjectItem(o, "serial");
        for (int i = 0; i < 12 && cJSON_IsString(s); i++) {
            unsigned b;
            sscanf(s->valuestring + 2 * i, "%2x", &b);
            v->serial[i] = (uint8_t)b;
        }
        return true;
    }
    case MSG_LOG_START: {
        msg_log_start_t *v = &m->u.log_start;
        LOG_START_FIELDS(FROM_S, FROM_A)
        return true;
    }
    case MSG_ACK: {
        msg_ack_t *v = &m->u.ack;
        ACK_FIELDS(FROM_S, FROM_A)
        return true;
    }
    case MSG_NACK: {
        msg_nack_t *v = &m->u.nack;
        NACK_FIELDS(FROM_S, FROM_A)
        v->reason = (uint8_t)index_of(nack_names, 11, cJSON_GetObjectItem(o, "reason"));
        return true;
    }
    case MSG_CAL_GET: return true;
    case MSG_CAL_SET: calibration_from_json(o, &m->u.cal_set); return true;
    case MSG_CALIBRATION: {
        msg_calibration_t *r = &m->u.calibration;
        {
            msg_calibration_t *v = r;
            REPLY_FIELDS(FROM_S, FROM_A)
        }
        calibration_from_json(o, &r->block);
        return true;
    }
    case MSG_CAL_ACK: {
        msg_cal_ack_t *v = &m->u.cal_ack;
        CAL_ACK_FIELDS(FROM_S, FROM_A)
        return true;
    }
    case MSG_TIME_SYNC: {
        msg_time_sync_t *v = &m->u.time_sync;
        TIME_SYNC_FIELDS(FROM_S, FROM_A)
        return true;
    }
    case MSG_SELF_TEST_RESULT: {
        msg_self_test_t *v = &m->u.self_test;
        SELF_TEST_FIELDS(FROM_S, FROM_A)
        return true;
    }
    case MSG_COMMAND: {
        msg_command_t *c = &m->u.command;
        const cJSON *name = cJSON_GetObjectItem(o, "command");
        for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
            if (cJSON_IsString(name) && strcmp(commands[i].name, name->valuestring) == 0)
                c->opcode = commands[i].opcode;
        if (c->opcode == OP_SET_RATE) c->arg.rate_hz = (uint8_t)get(o, "rate_hz");
        if (c->opcode == OP_SET_NODE_ID) c->arg.node_id = (uint8_t)get(o, "node_id");
        if (c->opcode == OP_SIM_SET_MOTION) {
            sim_motion_t *v = &c->arg.sim_motion;
            SIM_MOTION_FIELDS(FROM_S, FROM_A)
        }
        if (c->opcode == OP_SIM_SET_POSE) {
            sim_pose_t *v = &c->arg.sim_pose;
            SIM_POSE_FIELDS(FROM_S, FROM_A)
        }
        if (c->opcode == OP_SIM_SET_ERROR_MODEL) {
            sim_error_model_t *v = &c->arg.sim_error_model;
            SIM_ERROR_MODEL_FIELDS(FROM_S, FROM_A)
        }
        if (c->opcode == OP_SIM_SET_GYR_MATRIX) {
            sim_gyr_matrix_t *v = &c->arg.sim_gyr_matrix;
            SIM_GYR_MATRIX_FIELDS(FROM_S, FROM_A)
        }
        if (c->opcode == OP_TIME_BEACON) c->arg.host_t_us = (uint64_t)get(o, "host_t_us");
        if (c->opcode == OP_START_LOG_SESSION) c->arg.session_id = (uint32_t)get(o, "session_id");
        if (c->opcode == OP_SIM_SET_CLOCK_PPM) c->arg.clock_ppm = (float)get(o, "ppm");
        return c->opcode != 0;
    }
    default: return false;
    }
}

cJSON *stats_to_json(const decode_stats_t *s) {
    cJSON *o = cJSON_CreateObject();
#define STAT(name) cJSON_AddNumberToObject(o, #name, s->name)
    STAT(frames);
    STAT(cobs_errors);
    STAT(crc_errors);
    STAT(oversize);
    STAT(too_short);
    STAT(bad_version);
    STAT(unknown_type);
    STAT(unknown_command);
    STAT(bad_length);
#undef STAT
    return o;
}
