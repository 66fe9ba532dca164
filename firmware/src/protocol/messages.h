/* The messages of the link protocol (docs/protocol.md) and their payload layouts, in version 2
 * (what the device speaks) and version 1 (read only: a device NACKs version-1 requests).
 *
 * Each layout is written once, as an X-macro field list in wire order: the structs, the packer,
 * the unpacker and the test's JSON conversion are all generated from it, so they cannot
 * disagree. S(kind, name) is a scalar field, A(kind, name, n) an array. Every answer begins
 * with the reply fields (REPLY_FIELDS: which request it answers; all 0 when it answers none). */
#ifndef PROTOCOL_MESSAGES_H
#define PROTOCOL_MESSAGES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define PROTOCOL_VERSION 2u
/* Additions within version 2 this firmware has (DEVICE_INFO protocol_revision). */
/* 1: time sync (time_beacon, TIME_SYNC), sessions (start_log_session, LOG_START session_id), the
 * test-only clock rate. */
/* 2: the self-test (self_test, SELF_TEST_RESULT). */
#define PROTOCOL_REVISION 2u

enum msg_type {
    MSG_SAMPLE = 0x01,
    MSG_STATUS = 0x02,
    MSG_DEVICE_INFO = 0x03,
    MSG_LOG_START = 0x04,
    MSG_TIME_SYNC = 0x05,        /* revision 1: the answer to time_beacon, also logged */
    MSG_SELF_TEST_RESULT = 0x06, /* revision 2: the answer to self_test */
    MSG_COMMAND = 0x10,
    MSG_ACK = 0x11,
    MSG_NACK = 0x12,
    MSG_CAL_GET = 0x20,
    MSG_CAL_SET = 0x21,
    MSG_CALIBRATION = 0x22,
    MSG_CAL_ACK = 0x23,
};

enum opcode {
    OP_START_STREAM = 0x01,
    OP_STOP_STREAM = 0x02,
    OP_SET_RATE = 0x03,
    OP_START_LOG = 0x04,
    OP_STOP_LOG = 0x05,
    OP_SET_NODE_ID = 0x06,
    OP_SAVE_CALIBRATION = 0x07,
    OP_REBOOT = 0x08,
    OP_GET_INFO = 0x09,
    OP_GET_STATUS = 0x0A,
    OP_TIME_BEACON = 0x0B,       /* revision 1 */
    OP_START_LOG_SESSION = 0x0C, /* revision 1 */
    OP_SELF_TEST = 0x0D,         /* revision 2 */
    OP_SIM_SET_MOTION = 0x80,    /* test-only: simulated-sensor build */
    /* 0x81 retired (sim_set_errors, per-axis gain + offset): superseded by 0x83, now unknown. */
    OP_SIM_SET_POSE = 0x82,
    OP_SIM_SET_ERROR_MODEL = 0x83,
    OP_SIM_SET_CLOCK_PPM = 0x84, /* revision 1 */
    OP_SIM_SET_GYR_MATRIX = 0x85,
};

enum nack_reason {
    NACK_UNKNOWN_TYPE = 1,
    NACK_UNKNOWN_COMMAND = 2,
    NACK_BAD_LENGTH = 3,
    NACK_BAD_ARGUMENT = 4,
    NACK_BAD_VERSION = 5,
    NACK_BAD_CAL_CRC = 6,
    NACK_NOT_SUPPORTED = 7,
    NACK_BUSY = 8,
    NACK_FLASH_ERROR = 9,
    NACK_SD_ERROR = 10,
};

enum sample_flag {
    SAMPLE_CALIBRATED = 1u << 0, /* the set in force converts the accelerometer or magnetometer */
    SAMPLE_GYR_OFFSET_STORED = 1u << 1,
    SAMPLE_SENSOR_FAULT = 1u << 2,
    SAMPLE_CLIPPED = 1u << 3,
    SAMPLE_SIMULATED = 1u << 4,
    SAMPLE_LOGGING = 1u << 5,
};

enum status_flag {
    STATUS_STREAMING = 1u << 0,
    STATUS_LOGGING = 1u << 1,
    STATUS_GYR_OFFSET_STORED = 1u << 2,
    STATUS_CAL_DEFAULT = 1u << 3, /* the set in force converts neither (both parts identity) */
    STATUS_SIMULATED = 1u << 4,
    STATUS_SENSOR_FAULT = 1u << 5,
    /* From the board (hardware image): why it last reset and what it runs on. */
    STATUS_WATCHDOG_RESET = 1u << 6, /* this run began with a watchdog reset (the last one hung) */
    STATUS_BROWNOUT_RESET = 1u << 7, /* this run began with a brown-out reset (the supply fell below 2.7 V) */
    STATUS_LOW_SUPPLY = 1u << 8,     /* VDD is under the PVD threshold (2.9 V): no flash writes, SD log closed */
    STATUS_CLOCK_FAULT = 1u << 9,    /* the crystal failed: running on the internal oscillator (±1 %) */
    STATUS_CAL_UNSAVED = 1u << 10,   /* the set in force came from a CAL_SET not saved since */
};

/* The result of one self-test item (docs/protocol.md, "SELF_TEST_RESULT"). */
enum self_test_result { ST_NOT_CHECKED = 0, ST_PASS = 1, ST_FAIL = 2 };

enum sd_state { SD_ABSENT = 0, SD_IDLE = 1, SD_LOGGING = 2, SD_ERROR = 3, SD_FULL = 4 };

/* SIM_TURN: each later sim_set_pose turns the module to the new pose at the rate (sim_motion.h).
 * SIM_TAP: one knock (the argument is its peak, g), then still (sim_motion.h). */
enum sim_motion { SIM_STILL = 0, SIM_SPIN_Z = 1, SIM_ROCK_X = 2, SIM_TUMBLE = 3, SIM_TURN = 4, SIM_TAP = 5 };

/* calibration_t.flags: the paper's dead bands (components below 3σ set to 0). */
#define CAL_ACC_DEADBAND 0x0001u
#define CAL_GYR_DEADBAND 0x0002u

#define RATE_MIN_HZ 10u
#define RATE_MAX_HZ 100u
#define CAL_FORMAT 1u
/* Format 2: format 1's fields, then the gyroscope matrix gyr_m, then the CRC. */
#define CAL_FORMAT_GYR_MATRIX 2u

/* power byte of STATUS */
#define POWER_CHARGING 0x01u
#define POWER_GOOD 0x02u

/* The field tables are laid out by hand (clang-format breaks X-macro lists arbitrarily). */
// clang-format off
/* The request an answer names: its frame's seq and type, and a COMMAND's opcode (else 0). */
#define REPLY_FIELDS(S, A) S(u8, req_seq) S(u8, req_type) S(u8, opcode)
#define SAMPLE_FIELDS(S, A) \
    S(u64, t_us) S(u8, node_id) S(u16, flags) A(i16, acc, 3) A(i16, gyr, 3) A(i16, mag, 3) S(i16, temp_cdeg) A(f32, quat_wxyz, 4)
/* The version-1 fields of STATUS and DEVICE_INFO; version 2 puts REPLY_FIELDS before them and
 * appends protocol_revision to DEVICE_INFO. */
#define STATUS_V1_FIELDS(S, A)                                                                                  \
    S(u64, t_us) S(u16, battery_mv) S(u8, power) S(u8, sd_state) S(u32, samples_dropped) S(u32, rx_errors) \
    S(u8, rate_hz) S(u8, node_id) S(u16, flags) S(u16, log_file)
#define STATUS_FIELDS(S, A) REPLY_FIELDS(S, A) STATUS_V1_FIELDS(S, A)
#define DEVICE_INFO_V1_FIELDS(S, A)                                                                             \
    A(u8, fw_version, 3) S(u8, protocol_version) A(u8, serial, 12) S(u8, node_id) S(u8, hw_flags) S(u8, acc_range_g) \
    S(u8, mag_range_gauss) S(u16, gyr_range_dps) S(f32, acc_mg_per_lsb) S(f32, gyr_mdps_per_lsb)               \
    S(f32, mag_mgauss_per_lsb) S(u8, max_rate_hz)
#define DEVICE_INFO_FIELDS(S, A) REPLY_FIELDS(S, A) DEVICE_INFO_V1_FIELDS(S, A) S(u8, protocol_revision)
/* Version 1 and version 2 revision 0 end before session_id (12 bytes): read as 0. */
#define LOG_START_BASE_FIELDS(S, A) S(u8, log_format) S(u16, file_no) S(u64, t_us) S(u8, rate_hz)
#define LOG_START_FIELDS(S, A) LOG_START_BASE_FIELDS(S, A) S(u32, session_id)
#define TIME_SYNC_FIELDS(S, A) REPLY_FIELDS(S, A) S(u64, host_t_us) S(u64, t_us)
/* Self-test items, each a result (enum self_test_result) and its measured value, in wire order;
 * later items are only ever appended (docs/protocol.md, "SELF_TEST_RESULT"). */
#define ST_ITEM(S, name) S(u8, name##_result) S(i32, name)
#define SELF_TEST_R2_FIELDS(S, A) REPLY_FIELDS(S, A) \
    ST_ITEM(S, g_who_am_i) ST_ITEM(S, xm_who_am_i) \
    ST_ITEM(S, acc_st_x_mg) ST_ITEM(S, acc_st_y_mg) ST_ITEM(S, acc_st_z_mg) \
    ST_ITEM(S, gyr_st_x_mdps) ST_ITEM(S, gyr_st_y_mdps) ST_ITEM(S, gyr_st_z_mdps) \
    ST_ITEM(S, mag_field_mgauss) \
    ST_ITEM(S, sd_state) ST_ITEM(S, sd_free_mib) ST_ITEM(S, sd_write_read_bytes) \
    ST_ITEM(S, rn41_config) ST_ITEM(S, rn41_name) ST_ITEM(S, rn41_baud) \
    ST_ITEM(S, battery_mv) ST_ITEM(S, charger_pins) \
    ST_ITEM(S, cal_slot_0_seq) ST_ITEM(S, cal_slot_1_seq)
/* Revision 2 as first released ends before rn41_version_x100 (98 bytes): read as not checked. */
#define SELF_TEST_FIELDS(S, A) SELF_TEST_R2_FIELDS(S, A) ST_ITEM(S, rn41_version_x100)
#define ACK_FIELDS(S, A) REPLY_FIELDS(S, A)
#define NACK_FIELDS(S, A) REPLY_FIELDS(S, A) S(u8, reason)
/* Calibration coefficients (model in docs/protocol.md): the CRC covers every field before it. */
/* The block: format 1's coefficients, format 2's gyroscope matrix (not on the wire in format 1,
 * the identity in memory), the CRC of the bytes before it. */
#define CALIBRATION_V1_FIELDS(S, A)                                                                             \
    S(u16, format) S(u32, cal_seq) S(u16, flags) A(f32, acc_x, 12) A(f32, acc_sigma_g, 3) A(f32, gyr_offset, 3) \
    A(f32, gyr_sigma, 3) A(f32, mag_mr, 9) A(f32, mag_mr0, 3)
#define CALIBRATION_GYR_FIELDS(S, A) A(f32, gyr_m, 9)
#define CALIBRATION_FIELDS(S, A) CALIBRATION_V1_FIELDS(S, A) CALIBRATION_GYR_FIELDS(S, A) S(u32, crc)
#define CAL_ACK_V1_FIELDS(S, A) S(u32, cal_seq) S(u32, crc)
#define CAL_ACK_FIELDS(S, A) REPLY_FIELDS(S, A) CAL_ACK_V1_FIELDS(S, A)
#define SIM_MOTION_FIELDS(S, A) S(u8, profile) S(f32, rate_dps)
#define SIM_POSE_FIELDS(S, A) A(f32, quat_wxyz, 4)
#define SIM_GYR_MATRIX_FIELDS(S, A) A(f32, gyr_matrix, 9)
/* raw = matrix · ideal counts + offset (counts); matrices row-major. */
#define SIM_ERROR_MODEL_FIELDS(S, A) \
    A(f32, acc_matrix, 9) A(f32, acc_offset, 3) A(f32, gyr_offset, 3) A(f32, mag_matrix, 9) A(f32, mag_offset, 3)

typedef uint8_t u8;
typedef uint16_t u16;
typedef int16_t i16;
typedef int32_t i32;
typedef uint32_t u32;
typedef uint64_t u64;
typedef float f32;

#define MSG_STRUCT_S(kind, name) kind name;
#define MSG_STRUCT_A(kind, name, n) kind name[n];
typedef struct { SAMPLE_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_sample_t;
typedef struct { STATUS_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_status_t;
typedef struct { DEVICE_INFO_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_device_info_t;
typedef struct { LOG_START_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_log_start_t;
typedef struct { TIME_SYNC_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_time_sync_t;
typedef struct { ACK_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_ack_t;
typedef struct { SELF_TEST_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_self_test_t;
typedef struct { NACK_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_nack_t;
typedef struct { CALIBRATION_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } calibration_t;
/* CALIBRATION: the reply fields, then the block. */
typedef struct { REPLY_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) calibration_t block; } msg_calibration_t;
typedef struct { CAL_ACK_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } msg_cal_ack_t;
typedef struct { SIM_MOTION_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } sim_motion_t;
typedef struct { SIM_POSE_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } sim_pose_t;
typedef struct { SIM_GYR_MATRIX_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } sim_gyr_matrix_t;
typedef struct { SIM_ERROR_MODEL_FIELDS(MSG_STRUCT_S, MSG_STRUCT_A) } sim_error_model_t;
// clang-format on

typedef struct {
    uint8_t opcode;
    union {
        uint8_t rate_hz;
        uint8_t node_id;
        sim_motion_t sim_motion;
        sim_pose_t sim_pose;
        sim_error_model_t sim_error_model;
        sim_gyr_matrix_t sim_gyr_matrix;
        uint64_t host_t_us;  /* time_beacon */
        uint32_t session_id; /* start_log_session */
        float clock_ppm;     /* sim_set_clock_ppm */
    } arg;
} msg_command_t;

typedef struct {
    uint8_t type;    /* enum msg_type */
    uint8_t version; /* of the frame it was decoded from (1 or 2); the encoder always writes 2 */
    union {
        msg_sample_t sample;
        msg_status_t status;
        msg_device_info_t device_info;
        msg_log_start_t log_start;
        msg_command_t command;
        msg_ack_t ack;
        msg_nack_t nack;
        calibration_t cal_set; /* MSG_CAL_SET */
        msg_calibration_t calibration;
        msg_cal_ack_t cal_ack;
        msg_time_sync_t time_sync;
        msg_self_test_t self_test;
    } u;
} msg_t;

#define CALIBRATION_LEN 144u          /* a format-1 block */
#define CALIBRATION_FORMAT_2_LEN 180u /* + gyr_m */
#define MSG_MAX_PAYLOAD_LEN 240u      /* version 1: 200 */

typedef enum {
    MSG_OK = 0,
    MSG_ERR_UNKNOWN_TYPE = NACK_UNKNOWN_TYPE,
    MSG_ERR_UNKNOWN_COMMAND = NACK_UNKNOWN_COMMAND,
    MSG_ERR_BAD_LENGTH = NACK_BAD_LENGTH,
} msg_status_code_t;

/* Layout length of a type in a protocol version (1 or 2): exact for a host→device type, the
 * least for a device→host one (a longer payload carries fields of a later revision, ignored);
 * -1 for COMMAND (1 + its arguments) and unknown types. */
int msg_payload_len(uint8_t version, uint8_t type);
/* COMMAND, CAL_GET, CAL_SET: the types a device receives. */
bool msg_to_device(uint8_t type);
/* Argument length of a command opcode, -1 when unknown. */
int msg_command_args_len(uint8_t opcode);

/* Write the version-2 payload of m (at most MSG_MAX_PAYLOAD_LEN bytes); returns its length. */
size_t msg_pack(const msg_t *m, uint8_t *payload);
/* Parse a payload of the given type and protocol version (1 or 2; m->version is set). The
 * calibration CRC is not checked here. */
msg_status_code_t msg_unpack(uint8_t version, uint8_t type, const uint8_t *payload, size_t len, msg_t *m);

/* Wire length of a block of this format: format 2's, or format 1's for any other (an unknown
 * format is read with format 1's layout and refused by calibration_valid). */
size_t calibration_block_len(uint16_t format);
/* CRC-32 the calibration should carry (over all fields before crc). */
uint32_t calibration_crc(const calibration_t *c);
bool calibration_crc_ok(const calibration_t *c);
void calibration_identity(calibration_t *c);
/* The set converts the accelerometer or the magnetometer: acc_x, or mag_mr / mag_mr0, is not
 * exactly the identity set's (docs/protocol.md, "Calibration"). */
bool calibration_converts(const calibration_t *c);

#endif
