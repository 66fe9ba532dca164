#include "sd_log.h"

#include <string.h>

#include "protocol/encoder.h"

void sd_log_init(sd_log_t *l, const block_dev_t *bd) {
    memset(l, 0, sizeof *l);
    l->mounted = bd && fat32_mount(&l->fs, bd) == FAT32_OK;
}

bool sd_log_is_open(const sd_log_t *l) { return l->file.open; }

uint8_t sd_log_state(const sd_log_t *l) {
    if (!l->mounted) return SD_ABSENT;
    if (l->full) return SD_FULL;
    if (l->error) return SD_ERROR;
    return l->file.open ? SD_LOGGING : SD_IDLE;
}

static int put(sd_log_t *l, const msg_t *m) {
    uint8_t buf[FRAME_MAX_WIRE_LEN];
    size_t n = msg_encode(m, l->seq++, buf, sizeof buf);
    fat32_status_t r = fat32_append(&l->file, buf, n);
    if (r == FAT32_ERR_FULL) l->full = true;
    if (r) l->error = true;
    return r ? -1 : 0;
}

int sd_log_start(sd_log_t *l, uint64_t now_us, uint8_t rate_hz, uint32_t session_id, const msg_t *device_info,
                 const msg_t *calibration) {
    if (!l->mounted) return -1;
    if (l->file.open) sd_log_stop(l);
    uint32_t n = fat32_next_number(&l->fs, "LOG", "BIN");
    if (n > 99999) return -1;
    char name[12];
    memcpy(name, "LOG00000BIN", 12);
    for (int i = 7; i >= 3; i--, n /= 10) name[i] = (char)('0' + n % 10);
    l->error = false;
    l->seq = 0;
    if (fat32_create(&l->fs, &l->file, name) != FAT32_OK) {
        l->error = true;
        return -1;
    }
    l->file_no = (uint16_t)((name[3] - '0') * 10000 + (name[4] - '0') * 1000 + (name[5] - '0') * 100 +
                            (name[6] - '0') * 10 + (name[7] - '0'));
    const uint8_t idle = 0; /* a leading delimiter, as the spec's file header */
    msg_t start = {
        .type = MSG_LOG_START,
        .u.log_start = {
            .log_format = 1, .file_no = l->file_no, .t_us = now_us, .rate_hz = rate_hz, .session_id = session_id}};
    if (fat32_append(&l->file, &idle, 1) || put(l, &start) || put(l, device_info) || put(l, calibration) ||
        fat32_sync(&l->file)) {
        l->error = true;
        return -1;
    }
    return 0;
}

int sd_log_write(sd_log_t *l, const msg_t *m) {
    if (!l->file.open || l->error) {
        l->samples_dropped++;
        return -1;
    }
    return put(l, m);
}

void sd_log_tick(sd_log_t *l, uint64_t now_us) {
    (void)now_us;
    if (l->file.open && !l->error && fat32_sync(&l->file) != FAT32_OK) l->error = true;
}

int sd_log_stop(sd_log_t *l) {
    if (!l->file.open) return 0;
    return fat32_close(&l->file) == FAT32_OK ? 0 : -1;
}
