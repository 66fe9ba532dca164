/* Messages → wire bytes. */
#ifndef PROTOCOL_ENCODER_H
#define PROTOCOL_ENCODER_H

#include "frame.h"

/* Frame m with sequence number seq into out, in protocol version 2 (m->version is not looked
 * at: the device speaks one version); FRAME_MAX_WIRE_LEN bytes always suffice. Returns the wire
 * length, 0 if it did not fit. */
size_t msg_encode(const msg_t *m, uint8_t seq, uint8_t *out, size_t cap);

#endif
