#include "self_test.h"

#include <string.h>

#include "drivers/flash_store.h"
#include "drivers/rn41.h"

#define ITEM(r, name, result, value) ((r)->name##_result = (uint8_t)(result), (r)->name = (int32_t)(value))
#define PASS_IF(ok) ((ok) ? ST_PASS : ST_FAIL)

static void sensor(device_t *d, msg_self_test_t *r) {
    uint8_t g_id = 0, xm_id = 0;
    const bool bus_ok = lsm9ds0_who_am_i(&d->imu.g, &d->imu.xm, &g_id, &xm_id) == LSM9DS0_OK;
    ITEM(r, g_who_am_i, PASS_IF(bus_ok && g_id == LSM9DS0_WHO_AM_I_G_VALUE), bus_ok ? g_id : -1);
    ITEM(r, xm_who_am_i, PASS_IF(bus_ok && xm_id == LSM9DS0_WHO_AM_I_XM_VALUE), bus_ok ? xm_id : -1);
    /* The chip's self-test needs the chip, set up, and a way to wait. */
    if (r->g_who_am_i_result != ST_PASS || r->xm_who_am_i_result != ST_PASS || !d->io.wait_us) return;
    if (!d->imu_ok) d->imu_ok = lsm9ds0_init(&d->imu, d->imu.g, d->imu.xm, &d->imu.config) == LSM9DS0_OK;
    lsm9ds0_self_test_t st;
    if (!d->imu_ok || lsm9ds0_self_test(&d->imu, d->io.wait_us, d->io.ctx, &st) != LSM9DS0_OK) {
        ITEM(r, acc_st_x_mg, ST_FAIL, -1), ITEM(r, acc_st_y_mg, ST_FAIL, -1), ITEM(r, acc_st_z_mg, ST_FAIL, -1);
        ITEM(r, gyr_st_x_mdps, ST_FAIL, -1), ITEM(r, gyr_st_y_mdps, ST_FAIL, -1), ITEM(r, gyr_st_z_mdps, ST_FAIL, -1);
        ITEM(r, mag_field_mgauss, ST_FAIL, -1);
        return;
    }
    ITEM(r, acc_st_x_mg, PASS_IF(lsm9ds0_self_test_acc_ok(st.acc_mg[0])), st.acc_mg[0]);
    ITEM(r, acc_st_y_mg, PASS_IF(lsm9ds0_self_test_acc_ok(st.acc_mg[1])), st.acc_mg[1]);
    ITEM(r, acc_st_z_mg, PASS_IF(lsm9ds0_self_test_acc_ok(st.acc_mg[2])), st.acc_mg[2]);
    ITEM(r, gyr_st_x_mdps, PASS_IF(lsm9ds0_self_test_gyr_ok(st.gyr_mdps[0])), st.gyr_mdps[0]);
    ITEM(r, gyr_st_y_mdps, PASS_IF(lsm9ds0_self_test_gyr_ok(st.gyr_mdps[1])), st.gyr_mdps[1]);
    ITEM(r, gyr_st_z_mdps, PASS_IF(lsm9ds0_self_test_gyr_ok(st.gyr_mdps[2])), st.gyr_mdps[2]);
    const bool mag_ok =
        st.mag_fresh && st.mag_mgauss >= SELF_TEST_MAG_MIN_MGAUSS && st.mag_mgauss < SELF_TEST_MAG_MAX_MGAUSS;
    ITEM(r, mag_field_mgauss, PASS_IF(mag_ok), st.mag_fresh ? st.mag_mgauss : -1);
}

static void sd_card(device_t *d, msg_self_test_t *r, uint64_t now_us) {
    if (!d->log) return; /* a build without a card slot (QEMU) */
    const uint8_t state = sd_log_state(d->log);
    ITEM(r, sd_state, PASS_IF(state == SD_IDLE || state == SD_LOGGING), state);
    if (!d->log->mounted) return;
    uint32_t free_mib = 0;
    const bool free_ok = fat32_free_mib(&d->log->fs, &free_mib) == FAT32_OK;
    ITEM(r, sd_free_mib, PASS_IF(free_ok && free_mib >= SELF_TEST_SD_MIN_FREE_MIB), free_ok ? (int32_t)free_mib : -1);
    /* Not while a log is open (its clusters are not in the FAT yet) or at low supply (no writes). */
    const bool low = d->io.board_status && (d->io.board_status(d->io.ctx) & STATUS_LOW_SUPPLY);
    if (sd_log_is_open(d->log) || low) return;
    const bool rw_ok = fat32_check_file(&d->log->fs, SELF_TEST_FILE_NAME83, (uint32_t)now_us) == FAT32_OK;
    ITEM(r, sd_write_read_bytes, PASS_IF(rw_ok), rw_ok ? BLOCK_SIZE : 0);
}

static void bluetooth(const device_t *d, msg_self_test_t *r) {
    /* The name is the chip's id's (rn41_name_from_uid): MARG- and four hex digits, sent as their number. */
    char name[10];
    rn41_name_from_uid(d->serial, name);
    int32_t digits = 0;
    for (int i = 5; i < 9; i++) digits = digits * 16 + (name[i] <= '9' ? name[i] - '0' : name[i] - 'A' + 10);
    const int result = !d->rn41_configured ? ST_NOT_CHECKED : PASS_IF(d->rn41_status >= 0);
    ITEM(r, rn41_config, result, d->rn41_configured ? d->rn41_status : 0);
    ITEM(r, rn41_name, result, digits);
    ITEM(r, rn41_baud, result, 115200);
    /* A module that took the settings but did not say its version has an unknown firmware. */
    const int version_result = !d->rn41_configured ? ST_NOT_CHECKED : PASS_IF(d->rn41_version_x100 > 0);
    ITEM(r, rn41_version_x100, version_result, d->rn41_version_x100);
}

static void power_supply(device_t *d, msg_self_test_t *r) {
    const uint16_t mv = d->io.battery_mv ? d->io.battery_mv(d->io.ctx) : 0;
    if (mv) ITEM(r, battery_mv, PASS_IF(mv >= SELF_TEST_BATTERY_MIN_MV && mv <= SELF_TEST_BATTERY_MAX_MV), mv);
    if (!d->io.power_flags) return;
    /* CHG low (charging) without PGOOD low (input power) cannot happen on a sound board. */
    const uint8_t pins = d->io.power_flags(d->io.ctx);
    ITEM(r, charger_pins, PASS_IF(!(pins & POWER_CHARGING) || (pins & POWER_GOOD)), pins);
}

static void calibration_slots(const device_t *d, msg_self_test_t *r) {
    if (!d->flash) return;
    uint32_t seq[2] = {0, 0};
    for (unsigned k = 0; k < 2; k++) {
        const flash_slot_state_t s = flash_store_slot(d->flash, k, &seq[k]);
        const int result = s == FLASH_SLOT_VALID ? ST_PASS : s == FLASH_SLOT_CORRUPT ? ST_FAIL : ST_NOT_CHECKED;
        const int32_t value = s == FLASH_SLOT_VALID ? (int32_t)seq[k] : -1;
        if (k == 0) ITEM(r, cal_slot_0_seq, result, value);
        else ITEM(r, cal_slot_1_seq, result, value);
    }
}

void self_test_run(device_t *d, msg_self_test_t *r, uint64_t now_us) {
    const uint8_t seq = r->req_seq, type = r->req_type, opcode = r->opcode;
    memset(r, 0, sizeof *r); /* every item not checked until its check runs */
    r->req_seq = seq, r->req_type = type, r->opcode = opcode;
    sensor(d, r);
    sd_card(d, r, now_us);
    bluetooth(d, r);
    power_supply(d, r);
    calibration_slots(d, r);
}
