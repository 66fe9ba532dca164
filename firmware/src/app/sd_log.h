/* SD card logging (docs/protocol.md, "SD log files"): LOGnnnnn.BIN, one per session, holding
 * 0x00, LOG_START, DEVICE_INFO, CALIBRATION, then the same SAMPLE frames as the link. Synced
 * once a second so a power cut keeps everything up to the last second. */
#ifndef APP_SD_LOG_H
#define APP_SD_LOG_H

#include <stdbool.h>

#include "drivers/fat32.h"
#include "protocol/messages.h"

typedef struct {
    fat32_t fs;
    fat32_file_t file;
    bool mounted, error, full;
    uint16_t file_no;
    uint8_t seq;
    uint32_t samples_dropped;
} sd_log_t;

/* Mount the card; a missing or unreadable card is reported as SD_ABSENT / SD_ERROR. */
void sd_log_init(sd_log_t *l, const block_dev_t *bd);
/* A new file whose LOG_START carries session_id (0: not started as part of a session). */
int sd_log_start(sd_log_t *l, uint64_t now_us, uint8_t rate_hz, uint32_t session_id, const msg_t *device_info,
                 const msg_t *calibration);
int sd_log_write(sd_log_t *l, const msg_t *m);
void sd_log_tick(sd_log_t *l, uint64_t now_us); /* once a second: sync */
int sd_log_stop(sd_log_t *l);
bool sd_log_is_open(const sd_log_t *l);
uint8_t sd_log_state(const sd_log_t *l); /* enum sd_state */

#endif
