/* Calibration flash store: save/load, alternation of slots, and a power cut at every step of
 * a save (every erase and word write) keeps either the previous set or the new one, never
 * something else and never nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "drivers/flash_store.h"
#include "hal/host/flash_model.h"
#include "protocol/crc32.h"

/* Offset of node_id in a slot (flash_store.c layout: magic, 144-byte calibration, settings). */
#define SLOT_SETTINGS_BYTE (4 + CALIBRATION_LEN)

static calibration_t make(float k) {
    calibration_t c;
    calibration_identity(&c);
    c.acc_x[9] = k;
    c.gyr_sigma[0] = 2.0f;
    c.crc = calibration_crc(&c);
    return c;
}

static void test_empty_flash_has_no_set(void **state) {
    (void)state;
    flash_model_t m;
    flash_model_init(&m);
    flash_dev_t f = flash_model_dev(&m);
    calibration_t c;
    assert_false(flash_store_load(&f, &c, NULL));
    memset(m.mem, 0, sizeof m.mem); /* QEMU's erased flash reads 0x00 */
    assert_false(flash_store_load(&f, &c, NULL));
}

static void test_saves_alternate_and_newest_wins(void **state) {
    (void)state;
    flash_model_t m;
    flash_model_init(&m);
    flash_dev_t f = flash_model_dev(&m);
    calibration_t got;
    for (int i = 1; i <= 5; i++) {
        calibration_t c = make((float)i);
        assert_int_equal(flash_store_save(&f, &c, NULL), 0);
        assert_int_equal(c.cal_seq, (uint32_t)i);
        assert_true(flash_store_load(&f, &got, NULL));
        assert_int_equal(got.cal_seq, (uint32_t)i);
        assert_true(got.acc_x[9] == (float)i);
    }
}

static void test_power_cut_at_every_step(void **state) {
    (void)state;
    /* Count the steps of one save first. */
    flash_model_t m;
    flash_model_init(&m);
    flash_dev_t f = flash_model_dev(&m);
    calibration_t a = make(1.0f), b = make(2.0f);
    assert_int_equal(flash_store_save(&f, &a, NULL), 0);
    assert_int_equal(flash_store_save(&f, &a, NULL), 0); /* both slots valid: the harder case */
    flash_model_t before = m;
    long start = m.steps;
    assert_int_equal(flash_store_save(&f, &b, NULL), 0);
    long steps = m.steps - start;
    assert_true(steps > 30);

    for (long cut = 0; cut <= steps; cut++) {
        m = before;
        m.steps = 0;
        m.cut_after = cut;
        calibration_t c = make(2.0f);
        int rc = flash_store_save(&f, &c, NULL);
        m.cut_after = -1;
        calibration_t got;
        assert_true(flash_store_load(&f, &got, NULL));
        if (rc == 0) {
            assert_true(got.acc_x[9] == 2.0f);
        } else {
            /* Cut: the old set (seq 2) or, if the commit word made it, the new one (seq 3). */
            assert_true((got.cal_seq == 2 && got.acc_x[9] == 1.0f) || (got.cal_seq == 3 && got.acc_x[9] == 2.0f));
        }
    }
}

static void test_corrupt_slot_is_ignored(void **state) {
    (void)state;
    flash_model_t m;
    flash_model_init(&m);
    flash_dev_t f = flash_model_dev(&m);
    calibration_t a = make(1.0f), b = make(2.0f);
    assert_int_equal(flash_store_save(&f, &a, NULL), 0); /* slot 0, seq 1 */
    assert_int_equal(flash_store_save(&f, &b, NULL), 0); /* slot 1, seq 2 */
    m.mem[1][20] ^= 0x10;                                /* a bit flips in the newest */
    calibration_t got;
    assert_true(flash_store_load(&f, &got, NULL));
    assert_int_equal(got.cal_seq, 1);
}

static void test_settings_travel_with_the_calibration(void **state) {
    (void)state;
    flash_model_t m;
    flash_model_init(&m);
    flash_dev_t f = flash_model_dev(&m);
    calibration_t c = make(1.0f), got;
    assert_int_equal(flash_store_save(&f, &c, &(flash_settings_t){.node_id = 3, .rate_hz = 50}), 0);
    assert_int_equal(flash_store_save(&f, &c, &(flash_settings_t){.node_id = 2, .rate_hz = 20}), 0);
    flash_settings_t s = {0};
    assert_true(flash_store_load(&f, &got, &s));
    assert_int_equal(s.node_id, 2);
    assert_int_equal(s.rate_hz, 20);
    m.mem[1][SLOT_SETTINGS_BYTE] ^= 0x01; /* a flipped settings bit fails the slot's CRC */
    assert_true(flash_store_load(&f, &got, &s));
    assert_int_equal(s.node_id, 3);
}

/* A format-1 slot exactly as the firmware before format 2 wrote it (magic "CAL1", the 144-byte
 * block, settings, commit CRC) still loads, with G the identity; a format-2 set saved after it
 * ("CAL2", 180 bytes) is the newest and keeps its matrix and settings; a power cut in that save
 * leaves the format-1 set. */
static void test_format_1_slots_load_and_format_2_saves(void **state) {
    (void)state;
    flash_model_t m;
    flash_model_init(&m);
    flash_dev_t f = flash_model_dev(&m);
    calibration_t old = make(1.0f);
    old.cal_seq = 4;
    old.crc = calibration_crc(&old);
    uint8_t slot[4 + CALIBRATION_LEN + 4 + 4];
    memset(slot, 0xFF, sizeof slot);
    const uint8_t magic[4] = {'C', 'A', 'L', '1'};
    memcpy(slot, magic, 4);
    msg_t msg = {.type = MSG_CAL_SET, .u.cal_set = old};
    assert_int_equal(msg_pack(&msg, slot + 4), CALIBRATION_LEN);
    slot[SLOT_SETTINGS_BYTE] = 5, slot[SLOT_SETTINGS_BYTE + 1] = 25;
    const uint32_t commit = crc32(slot, sizeof slot - 4);
    for (int i = 0; i < 4; i++) slot[sizeof slot - 4 + i] = (uint8_t)(commit >> (8 * i));
    f.erase(f.ctx, 0);
    f.program(f.ctx, 0, 0, slot, sizeof slot);
    calibration_t got;
    flash_settings_t s = {0};
    assert_true(flash_store_load(&f, &got, &s));
    assert_int_equal(got.format, CAL_FORMAT);
    assert_int_equal(got.cal_seq, 4);
    assert_int_equal(s.node_id, 5);
    assert_true(got.gyr_m[0] == 1.0f && got.gyr_m[1] == 0.0f && got.gyr_m[8] == 1.0f);

    calibration_t g = make(2.0f);
    g.format = CAL_FORMAT_GYR_MATRIX;
    g.gyr_m[0] = 1.03f, g.gyr_m[7] = -0.011f;
    g.crc = calibration_crc(&g);
    flash_model_t before = m;
    assert_int_equal(flash_store_save(&f, &g, &(flash_settings_t){.node_id = 6, .rate_hz = 50}), 0);
    assert_int_equal(g.cal_seq, 5);
    assert_true(flash_store_load(&f, &got, &s));
    assert_int_equal(got.format, CAL_FORMAT_GYR_MATRIX);
    assert_int_equal(got.cal_seq, 5);
    assert_true(got.gyr_m[0] == 1.03f && got.gyr_m[7] == -0.011f && got.acc_x[9] == 2.0f);
    assert_int_equal(s.node_id, 6);
    assert_int_equal(s.rate_hz, 50);
    assert_int_equal(flash_store_slot(&f, 1, &got.cal_seq), FLASH_SLOT_VALID);

    long steps = m.steps - before.steps;
    for (long cut = 0; cut < steps; cut++) {
        m = before;
        m.steps = 0;
        m.cut_after = cut;
        calibration_t c = g;
        int rc = flash_store_save(&f, &c, NULL);
        m.cut_after = -1;
        assert_true(flash_store_load(&f, &got, NULL));
        if (rc != 0)
            assert_true((got.cal_seq == 4 && got.format == CAL_FORMAT) || (got.cal_seq == 5 && got.format == 2));
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_format_1_slots_load_and_format_2_saves),
        cmocka_unit_test(test_empty_flash_has_no_set),
        cmocka_unit_test(test_saves_alternate_and_newest_wins),
        cmocka_unit_test(test_power_cut_at_every_step),
        cmocka_unit_test(test_corrupt_slot_is_ignored),
        cmocka_unit_test(test_settings_travel_with_the_calibration),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
