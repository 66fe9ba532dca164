#include "decoder.h"

#include <string.h>

#include "crc32.h"

void decoder_init(decoder_t *d) { memset(d, 0, sizeof *d); }

uint32_t decode_stats_errors(const decode_stats_t *s) {
    return s->cobs_errors + s->crc_errors + s->oversize + s->too_short + s->bad_version + s->unknown_type +
           s->unknown_command + s->bad_length;
}

static decode_result_t finish_block(decoder_t *d, uint8_t *seq, msg_t *msg, decode_reject_t *reject) {
    uint8_t body[FRAME_MAX_BODY_LEN];
    int n = cobs_decode(d->block, d->n, body, sizeof body);
    if (n < 0) {
        d->stats.cobs_errors++;
        return DECODE_DROPPED;
    }
    if ((size_t)n < FRAME_HEADER_LEN + FRAME_CRC_LEN) {
        d->stats.too_short++;
        return DECODE_DROPPED;
    }
    size_t data_len = (size_t)n - FRAME_CRC_LEN;
    uint32_t crc = (uint32_t)body[data_len] | (uint32_t)body[data_len + 1] << 8 | (uint32_t)body[data_len + 2] << 16 |
                   (uint32_t)body[data_len + 3] << 24;
    if (crc32(body, data_len) != crc) {
        d->stats.crc_errors++;
        return DECODE_DROPPED;
    }
    const uint8_t *payload = body + FRAME_HEADER_LEN;
    size_t payload_len = data_len - FRAME_HEADER_LEN;
    *reject = (decode_reject_t){.version = body[0],
                                .seq = body[2],
                                .type = body[1],
                                .opcode = body[1] == MSG_COMMAND && payload_len ? payload[0] : 0};
    /* Versions 1 and 2 are read (the device then refuses version 1 itself); every version keeps
     * this frame layer, so a NACK can name the request whatever its version. */
    if (body[0] < 1 || body[0] > PROTOCOL_VERSION) {
        d->stats.bad_version++;
        reject->reason = NACK_BAD_VERSION;
        return DECODE_REJECTED;
    }
    msg_status_code_t st = msg_unpack(body[0], body[1], payload, payload_len, msg);
    switch (st) {
    case MSG_OK:
        d->stats.frames++;
        *seq = body[2];
        return DECODE_MESSAGE;
    case MSG_ERR_UNKNOWN_TYPE: d->stats.unknown_type++; break;
    case MSG_ERR_UNKNOWN_COMMAND: d->stats.unknown_command++; break;
    case MSG_ERR_BAD_LENGTH: d->stats.bad_length++; break;
    }
    reject->reason = (uint8_t)st;
    return DECODE_REJECTED;
}

decode_result_t decoder_push(decoder_t *d, uint8_t byte, uint8_t *seq, msg_t *msg, decode_reject_t *reject) {
    if (byte != 0) {
        if (d->n < sizeof d->block) {
            d->block[d->n++] = byte;
        } else {
            d->overflow = true;
        }
        return DECODE_NONE;
    }
    decode_result_t r = DECODE_NONE; /* an empty block is an idle delimiter */
    if (d->overflow) {
        d->stats.oversize++;
        r = DECODE_DROPPED;
    } else if (d->n > 0) {
        r = finish_block(d, seq, msg, reject);
    }
    d->n = 0;
    d->overflow = false;
    return r;
}
