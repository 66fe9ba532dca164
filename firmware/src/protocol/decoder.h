/* Streaming decoder: one byte at a time in, messages out, in protocol versions 1 and 2. It
 * resynchronises on the next 0x00 after garbage or a corrupted frame, counts what it dropped
 * (each block once, under the first check it fails: the same counters as the Rust decoder,
 * checked against tests/vectors/protocol), and never reads or writes out of bounds. Its state
 * is a fixed ≈ 300-byte struct: no allocation. */
#ifndef PROTOCOL_DECODER_H
#define PROTOCOL_DECODER_H

#include <stdbool.h>

#include "frame.h"

typedef struct {
    uint32_t frames;
    uint32_t cobs_errors;
    uint32_t crc_errors;
    uint32_t oversize;
    uint32_t too_short;
    uint32_t bad_version;
    uint32_t unknown_type;
    uint32_t unknown_command;
    uint32_t bad_length;
} decode_stats_t;

typedef enum {
    DECODE_NONE = 0, /* nothing complete yet */
    DECODE_MESSAGE,  /* *msg holds a message */
    DECODE_REJECTED, /* CRC-valid frame that cannot be used: answer with NACK *reject */
    DECODE_DROPPED,  /* garbage (COBS, CRC, size): drop silently */
} decode_result_t;

/* Header of a rejected frame and why: what a NACK needs. */
typedef struct {
    uint8_t version;
    uint8_t seq;
    uint8_t type;
    uint8_t opcode; /* first payload byte of a COMMAND, else 0 */
    uint8_t reason; /* enum nack_reason */
} decode_reject_t;

typedef struct {
    uint8_t block[FRAME_MAX_ENCODED_LEN];
    uint16_t n;
    bool overflow;
    decode_stats_t stats;
} decoder_t;

void decoder_init(decoder_t *d);

/* Feed one byte. On DECODE_MESSAGE, *seq and *msg are set (msg->version: the frame's); on
 * DECODE_REJECTED, *reject. */
decode_result_t decoder_push(decoder_t *d, uint8_t byte, uint8_t *seq, msg_t *msg, decode_reject_t *reject);

uint32_t decode_stats_errors(const decode_stats_t *s);

#endif
