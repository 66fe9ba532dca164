#include "flash_store.h"

#include <string.h>

#include "app/calibration.h"
#include "protocol/crc32.h"
#include "protocol/le.h"

/* Slot layout: magic u32 | calibration block (own CRC) | node_id u8 | rate_hz u8 | 0xFFFF |
 * commit u32 = CRC-32 of everything before it. The magic names the block's length: "CAL1" a
 * format-1 block (144 bytes, the layout of every firmware before format 2, so their slots still
 * load), "CAL2" a format-2 block (180 bytes). The commit word is programmed last, so a slot cut
 * anywhere during its write fails the check (erased flash reads 0xFF…, 0 in QEMU). */
#define SLOT_MAGIC_FORMAT_1 0x314C4143u /* "CAL1" */
#define SLOT_MAGIC_FORMAT_2 0x324C4143u /* "CAL2" */
#define BLOCK_OFFSET 4u
#define SETTINGS_OFFSET(block_len) (BLOCK_OFFSET + (block_len))
#define COMMIT_OFFSET(block_len) (SETTINGS_OFFSET(block_len) + 4u)
#define SLOT_MAX_LEN (COMMIT_OFFSET(CALIBRATION_FORMAT_2_LEN) + 4u)
_Static_assert(COMMIT_OFFSET(CALIBRATION_LEN) % 4 == 0 && COMMIT_OFFSET(CALIBRATION_FORMAT_2_LEN) % 4 == 0,
               "flash words are 4 bytes");

/* The block as on the wire: CAL_SET's payload is exactly the block (CALIBRATION's has a reply
 * prefix before it). */
static void pack_cal(const calibration_t *c, uint8_t *out) {
    msg_t m = {.type = MSG_CAL_SET, .u.cal_set = *c};
    msg_pack(&m, out);
}

static bool read_slot(const flash_dev_t *f, unsigned slot, calibration_t *c, flash_settings_t *settings) {
    uint8_t buf[SLOT_MAX_LEN];
    if (f->read(f->ctx, slot, 0, buf, sizeof buf) != 0) return false;
    const uint8_t *p = buf;
    const uint32_t magic = le_get_u32(&p);
    size_t block_len;
    if (magic == SLOT_MAGIC_FORMAT_1) block_len = CALIBRATION_LEN;
    else if (magic == SLOT_MAGIC_FORMAT_2) block_len = CALIBRATION_FORMAT_2_LEN;
    else return false;
    p = buf + COMMIT_OFFSET(block_len);
    if (le_get_u32(&p) != crc32(buf, COMMIT_OFFSET(block_len))) return false;
    msg_t m;
    if (msg_unpack(PROTOCOL_VERSION, MSG_CAL_SET, buf + BLOCK_OFFSET, block_len, &m) != MSG_OK) return false;
    if (!calibration_valid(&m.u.cal_set)) return false;
    *c = m.u.cal_set;
    const size_t at = SETTINGS_OFFSET(block_len);
    *settings = (flash_settings_t){.node_id = buf[at], .rate_hz = buf[at + 1]};
    return true;
}

bool flash_store_load(const flash_dev_t *f, calibration_t *cal, flash_settings_t *settings) {
    calibration_t a, b;
    flash_settings_t sa, sb;
    bool va = read_slot(f, 0, &a, &sa), vb = read_slot(f, 1, &b, &sb);
    if (!va && !vb) return false;
    /* Wrapping comparison of the sequence numbers: newer = (int32)(b − a) > 0. */
    bool use_a = va && (!vb || (int32_t)(b.cal_seq - a.cal_seq) <= 0);
    *cal = use_a ? a : b;
    if (settings) *settings = use_a ? sa : sb;
    return true;
}

int flash_store_save(const flash_dev_t *f, calibration_t *c, const flash_settings_t *settings) {
    calibration_t cur[2];
    flash_settings_t ignored;
    bool v[2] = {read_slot(f, 0, &cur[0], &ignored), read_slot(f, 1, &cur[1], &ignored)};
    unsigned target = 0;
    uint32_t newest = 0;
    if (v[0] && v[1]) {
        bool one_newer = (int32_t)(cur[1].cal_seq - cur[0].cal_seq) > 0;
        newest = one_newer ? cur[1].cal_seq : cur[0].cal_seq;
        target = one_newer ? 0 : 1;
    } else if (v[0] || v[1]) {
        unsigned k = v[0] ? 0 : 1;
        newest = cur[k].cal_seq;
        target = 1 - k;
    }
    c->cal_seq = newest + 1;
    c->crc = calibration_crc(c);

    const size_t block_len = calibration_block_len(c->format), commit_at = COMMIT_OFFSET(block_len);
    uint8_t buf[COMMIT_OFFSET(CALIBRATION_FORMAT_2_LEN)];
    memset(buf, 0xFF, sizeof buf);
    uint8_t *p = buf;
    le_put_u32(&p, c->format == CAL_FORMAT_GYR_MATRIX ? SLOT_MAGIC_FORMAT_2 : SLOT_MAGIC_FORMAT_1);
    pack_cal(c, buf + BLOCK_OFFSET);
    buf[SETTINGS_OFFSET(block_len)] = settings ? settings->node_id : 0;
    buf[SETTINGS_OFFSET(block_len) + 1] = settings ? settings->rate_hz : 0;
    if (f->erase(f->ctx, target) != 0) return -1;
    if (f->program(f->ctx, target, 0, buf, commit_at) != 0) return -1;
    uint8_t commit[4];
    p = commit;
    le_put_u32(&p, crc32(buf, commit_at));
    if (f->program(f->ctx, target, (uint32_t)commit_at, commit, 4) != 0) return -1;
    calibration_t check;
    flash_settings_t check_settings;
    return read_slot(f, target, &check, &check_settings) && check.crc == c->crc ? 0 : -1;
}

flash_slot_state_t flash_store_slot(const flash_dev_t *f, unsigned slot, uint32_t *cal_seq) {
    calibration_t c;
    flash_settings_t settings;
    if (read_slot(f, slot, &c, &settings)) {
        *cal_seq = c.cal_seq;
        return FLASH_SLOT_VALID;
    }
    uint8_t buf[SLOT_MAX_LEN];
    if (f->read(f->ctx, slot, 0, buf, sizeof buf) != 0) return FLASH_SLOT_CORRUPT;
    bool ones = true, zeros = true;
    for (size_t i = 0; i < sizeof buf; i++) ones &= buf[i] == 0xFF, zeros &= buf[i] == 0x00;
    return ones || zeros ? FLASH_SLOT_EMPTY : FLASH_SLOT_CORRUPT;
}
