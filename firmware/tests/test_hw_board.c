/* The hardware image on its board, in the register-file model (tests/hw_rig.h): the findings of
 * the silicon review that live in the hardware layer, each as what the module does on its
 * board — SD logging at 21 MHz, the start-up measurement at power-on, the Bluetooth names of one
 * lot, the RN-41 configured once, a flash erase while streaming, a sagging supply, the battery
 * reading near dropout, the caches after a save, the watchdog, a crystal that fails, the ADC's
 * power, a slow radio link, an empty card slot. */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "app/device.h"
#include "hal/stm32f4/hal.h"
#include "hw_rig.h"

#define IMG "hw_board.img"

device_t *fw_device(void);

static void booted(const board_config_t *board) { hw_expect_running(hw_power_on(board)); }
static void run_ms(uint32_t ms) { hw_expect_running(hw_run_ms(ms)); }

static const msg_status_t *status_now(void) {
    hw_command(OP_GET_STATUS, 0);
    run_ms(30);
    const msg_t *m = hw_last(MSG_STATUS);
    assert_non_null(m);
    return &m->u.status;
}

/* How far the device clock is behind the model's, from the last STATUS (its bytes' transit,
 * a few ms, included). */
static int64_t clock_skew_us(void) {
    for (int i = hw_host.n - 1; i >= 0; i--)
        if (hw_host.msgs[i].type == MSG_STATUS)
            return (int64_t)hw_host.rx_us[i] - (int64_t)hw_host.msgs[i].u.status.t_us;
    fail_msg("no STATUS");
    return 0;
}

static bool raw_contains(const char *s) {
    const size_t n = strlen(s);
    for (size_t i = 0; i + n <= hw_host.raw_len; i++)
        if (!memcmp(hw_host.raw + i, s, n)) return true;
    return false;
}

/* H1: logging to the card through the hardware SPI2 at 21 MHz. The card model flips bits when
 * the clock is above what the pins' OSPEEDR class allows; with the pins at "fast" (and CRC on)
 * the log is intact. */
static void test_sd_log_at_21_mhz(void **state) {
    (void)state;
    hw_make_sd_image(IMG);
    board_config_t board = hw_default_board(IMG);
    booted(&board);
    hw_command(OP_START_LOG, 0);
    hw_command(OP_START_STREAM, 0);
    run_ms(3000);
    hw_command(OP_STOP_LOG, 0);
    run_ms(100);
    assert_int_equal(hw_reply(OP_START_LOG)->type, MSG_ACK);
    assert_int_equal(hw_reply(OP_STOP_LOG)->type, MSG_ACK);
    const sd_card_model_stats_t *sd = sd_card_model_stats();
    printf("SD at 21 MHz: %ld bytes, %ld flipped, %ld blocks written, CRC %s\n", sd->bytes, sd->flipped,
           sd->blocks_written, sd->crc_on ? "on" : "off");
    assert_int_equal(sd->flipped, 0);
    assert_true(sd->crc_on);
    board_close();
    assert_int_equal(system("fsck.fat -n " IMG " >/dev/null"), 0);
    assert_int_equal(system("rm -f hw_log.bin && mcopy -n -i " IMG " ::LOG00001.BIN hw_log.bin"), 0);
    FILE *f = fopen("hw_log.bin", "rb");
    assert_non_null(f);
    decoder_t d;
    decoder_init(&d);
    int c, samples = 0;
    while ((c = fgetc(f)) != EOF) {
        msg_t m;
        uint8_t seq;
        decode_reject_t rej;
        if (decoder_push(&d, (uint8_t)c, &seq, &m, &rej) == DECODE_MESSAGE && m.type == MSG_SAMPLE) samples++;
    }
    fclose(f);
    assert_in_range(samples, 290, 301);
    assert_int_equal(decode_stats_errors(&d.stats), 0);
    remove("hw_log.bin");
}

/* H2: at power-on the sensor has only just left power-down; the hardware image's start-up
 * measurement must still find the module still and measure the zero-rate level. */
static void test_start_up_measurement_at_power_on(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    board_power_on(&board);
    board_sensor()->errors.gyr_offset[0] = 150, board_sensor()->errors.gyr_offset[1] = -60;
    hw_expect_running(stm32_model_boot());
    rn41_model_connect(true);
    run_ms(2000);
    assert_false(status_now()->flags & STATUS_GYR_OFFSET_STORED);
    assert_float_equal(fw_device()->cal.gyr_offset[0], 150, 3);
    assert_float_equal(fw_device()->cal.gyr_offset[1], -60, 3);
    assert_int_equal(board_sensor_corrupted(), 0);
}

/* M1 and M6: two modules of one lot (their unique ids differ only in the die's position) get
 * different names, in force at once (R,1); a module already named is not written again. */
static void test_bluetooth_names_of_one_lot(void **state) {
    (void)state;
    char names[2][32];
    for (int i = 0; i < 2; i++) {
        board_config_t board = hw_default_board(NULL);
        board.mcu.uid[0] = (uint8_t)(0x1F + i); /* the neighbouring die on the wafer */
        booted(&board);
        strcpy(names[i], rn41_model_advertised_name());
        assert_memory_equal(names[i], "MARG-", 5);
        assert_string_equal(rn41_model_name(), names[i]);
        assert_int_equal(rn41_model_flash_writes(), 1);
        assert_int_equal(rn41_model_reboots(), 1);
    }
    printf("two dies of one lot: %s, %s\n", names[0], names[1]);
    assert_string_not_equal(names[0], names[1]);
    /* Power-cycled, the module keeps its name: read, not written. */
    board_config_t board = hw_default_board(NULL);
    board.mcu.uid[0] = 0x20;
    board.rn41.stored_name = names[1];
    booted(&board);
    assert_int_equal(rn41_model_flash_writes(), 0);
    assert_int_equal(rn41_model_reboots(), 0);
}

/* The hardware image's self-test reports the RN-41 its power-on configuration talked to: the
 * settings and the firmware version it said ("V"), and the chip's own self-test on the board. */
static void test_self_test_reports_the_bluetooth_module(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    board.rn41.version_line = "Ver 4.77 RN-41 11/19/09";
    booted(&board);
    rn41_model_connect(true);
    hw_command(OP_SELF_TEST, 0);
    run_ms(1000);
    const msg_t *m = hw_last(MSG_SELF_TEST_RESULT);
    assert_non_null(m);
    const msg_self_test_t *st = &m->u.self_test;
    assert_int_equal(st->rn41_config_result, ST_PASS), assert_int_equal(st->rn41_config, 1 /* RN41_CHANGED */);
    assert_int_equal(st->rn41_version_x100_result, ST_PASS), assert_int_equal(st->rn41_version_x100, 477);
    assert_int_equal(st->g_who_am_i_result, ST_PASS);
}

/* M6: after an MCU-only reset (reboot, a fault, the watchdog) the RN-41 has kept running and a
 * host may be connected: nothing of command mode may reach it. */
static void test_no_command_mode_after_an_mcu_reset(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    board.rn41.config_window_us = 5000000; /* ST,5: a shorter window than the factory 60 s */
    booted(&board);
    run_ms(6000); /* past the module's configuration window */
    hw_command(OP_REBOOT, 0);
    assert_int_equal(hw_run_ms(1000), STM32_RESET_SOFTWARE);
    hw_expect_running(hw_reboot());
    run_ms(3000);
    assert_false(raw_contains("$$$"));
    assert_false(raw_contains("---"));
    hw_command(OP_GET_INFO, 0);
    run_ms(50);
    assert_non_null(hw_last(MSG_DEVICE_INFO));
    assert_int_equal(rn41_model_reboots(), 1); /* only the power-on configuration */
}

/* M2: save_calibration erases a sector (1 s here) while streaming. The clock keeps time (SysTick
 * runs from SRAM), the samples of that second are counted as dropped, and a command sent during
 * the erase is received (USART1 too). */
static void test_flash_erase_while_streaming(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    booted(&board);
    hw_command(OP_START_STREAM, 0);
    run_ms(500);
    hw_command(OP_SAVE_CALIBRATION, 0);
    run_ms(200); /* the erase has begun */
    hw_command(OP_GET_STATUS, 0);
    run_ms(1500);
    const msg_t *ack = hw_reply(OP_SAVE_CALIBRATION);
    assert_non_null(ack);
    assert_int_equal(ack->type, MSG_ACK);
    int statuses = 0;
    for (int i = 0; i < hw_host.n; i++) statuses += hw_host.msgs[i].type == MSG_STATUS;
    assert_true(statuses >= 1); /* the GET_STATUS sent during the erase was answered */
    const msg_status_t *st = status_now();
    const int64_t skew_us = clock_skew_us();
    printf("erase while streaming: %u samples dropped, device clock %lld µs behind, %u flash stalls of the CPU\n",
           st->samples_dropped, (long long)skew_us, stm32_model_stats.flash_stalls);
    assert_in_range(st->samples_dropped, 90, 120);
    assert_in_range(skew_us, 0, 20000); /* its transit (before #24: the erase time, 1 s) */
    assert_int_equal(stm32_model_stats.uart_overruns, 0);
}

/* M3: the supply sags to 2.55 V (the battery at 2.75 V, the regulator in dropout). The clock stays
 * legal (7 wait states), the PVD reports it, flash and SD writes are refused; after a reset the
 * brown-out level programmed at the first start holds the chip in reset. */
static void test_supply_sag(void **state) {
    (void)state;
    hw_make_sd_image(IMG);
    board_config_t board = hw_default_board(IMG);
    booted(&board);
    hw_command(OP_START_LOG, 0);
    hw_command(OP_START_STREAM, 0);
    run_ms(1000);
    board_set_battery(2750);
    run_ms(200);
    const msg_status_t *st = status_now();
    assert_true(st->flags & STATUS_LOW_SUPPLY);
    assert_false(st->flags & STATUS_LOGGING); /* the log was closed while the card could take it */
    hw_command(OP_SAVE_CALIBRATION, 0);
    run_ms(100);
    assert_int_equal(hw_reply(OP_SAVE_CALIBRATION)->type, MSG_NACK);
    assert_int_equal(hw_reply(OP_SAVE_CALIBRATION)->u.nack.reason, NACK_FLASH_ERROR);
    assert_int_equal(stm32_model_stats.low_voltage_flash_ops, 0);
    hw_command(OP_REBOOT, 0);
    assert_int_equal(hw_run_ms(1000), STM32_RESET_SOFTWARE);
    assert_int_equal(hw_reboot(), STM32_RESET_BROWNOUT); /* BOR level 3: 2.55 V < 2.7 V */
    board_set_battery(3900);
    hw_expect_running(hw_reboot());
    run_ms(100);
    assert_true(status_now()->flags & STATUS_BROWNOUT_RESET);
    board_close();
    assert_int_equal(system("fsck.fat -n " IMG " >/dev/null"), 0);
}

/* M4: the battery reading as the battery runs down through the regulator's dropout. */
static void test_battery_reading_through_dropout(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    booted(&board);
    const uint32_t levels[] = {4200, 3900, 3600, 3400, 3300, 3100};
    for (size_t i = 0; i < sizeof levels / sizeof levels[0]; i++) {
        board_set_battery(levels[i]);
        run_ms(20);
        const uint16_t mv = status_now()->battery_mv;
        printf("battery %u mV (VDDA %u mV): reads %u mV\n", levels[i], board_vdd_mv(), mv);
        assert_in_range(mv, levels[i] * 98 / 100, levels[i] * 102 / 100);
    }
}

/* L2: the second save writes the slot the first one left in the ART data cache. The caches are
 * reset after every erase and every program (ST's HAL does the same), so the check after writing
 * reads the flash whatever the cache's replacement policy. (With the model's LRU policy the
 * store's read pattern evicts every stale line before it is read: this is the one finding the
 * model cannot make fail; the resets are counted instead.) */
static void test_two_saves_verify(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    booted(&board);
    for (int i = 0; i < 2; i++) {
        const uint32_t resets = stm32_model_stats.dcache_resets;
        hw_command(OP_SET_NODE_ID, (uint8_t)(i + 5));
        hw_command(OP_SAVE_CALIBRATION, 0);
        run_ms(1500);
        assert_int_equal(hw_reply(OP_SAVE_CALIBRATION)->type, MSG_ACK);
        assert_true(stm32_model_stats.dcache_resets - resets >= 3); /* after the erase and both programs */
    }
    hw_command(OP_REBOOT, 0);
    assert_int_equal(hw_run_ms(1000), STM32_RESET_SOFTWARE);
    hw_expect_running(hw_reboot());
    run_ms(50);
    assert_int_equal(fw_device()->node_id, 6);
    assert_int_equal(fw_device()->cal.cal_seq, 2);
}

/* L4: the watchdog. A lockup (the loop never comes back) and a loop that runs but takes no
 * samples both reset the module within the documented timeout; a healthy module runs on (the
 * start-up with the RN-41 and a 1 s erase included), and the next run reports the cause. */
static void test_watchdog(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    booted(&board);
    hw_command(OP_START_STREAM, 0);
    hw_command(OP_SAVE_CALIBRATION, 0);
    run_ms(20000); /* healthy: fed, never expires */
    const uint64_t t0 = board_now_us();
    assert_int_equal(stm32_model_hang_us(30000000), STM32_RESET_WATCHDOG);
    const uint64_t hang_ms = (board_now_us() - t0) / 1000;
    printf("watchdog: a hang reset after %llu ms (documented %u ms)\n", (unsigned long long)hang_ms,
           WATCHDOG_TIMEOUT_MS);
    assert_in_range(hang_ms, WATCHDOG_TIMEOUT_MS - 100, WATCHDOG_TIMEOUT_MS + 100);
    hw_expect_running(hw_reboot());
    run_ms(100);
    assert_true(status_now()->flags & STATUS_WATCHDOG_RESET);
    /* The loop runs on but takes no samples. */
    fw_device()->next_sample_us = UINT64_MAX;
    const uint64_t t1 = board_now_us();
    assert_int_equal(hw_run_ms(30000), STM32_RESET_WATCHDOG);
    const uint64_t stuck_ms = (board_now_us() - t1) / 1000;
    printf("watchdog: a loop without samples reset after %llu ms\n", (unsigned long long)stuck_ms);
    assert_in_range(stuck_ms, WATCHDOG_TIMEOUT_MS, WATCHDOG_TIMEOUT_MS + DEVICE_HEALTHY_GAP_US / 1000 + 100);
}

/* L4: the crystal stops while streaming. The clock security system switches to HSI and the NMI
 * rebuilds 168 MHz from it: the stream goes on at 100 Hz, and STATUS says so. */
static void test_crystal_fails_while_streaming(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    booted(&board);
    hw_command(OP_START_STREAM, 0);
    run_ms(1000);
    status_now();
    const int64_t skew_before = clock_skew_us();
    const int before = hw_count(MSG_SAMPLE);
    stm32_model_fail_hse();
    /* A byte that leaves the UART while the NMI rebuilds the PLL from HSI goes at the wrong baud
     * rate, as on the chip: whether one does depends on where in the stream the crystal fails.
     * After the rebuild, none may. */
    run_ms(5);
    const uint32_t garbled_at_switch = stm32_model_stats.uart_garbled;
    run_ms(1995);
    const int after = hw_count(MSG_SAMPLE) - before;
    const msg_status_t *st = status_now();
    printf("crystal lost: %d samples in the next 2 s, HCLK %u Hz, %u bytes garbled during the switch\n", after,
           stm32_model_hclk_hz(), garbled_at_switch);
    assert_in_range(after, 195, 202);
    assert_true(st->flags & STATUS_CLOCK_FAULT);
    assert_int_equal(stm32_model_hclk_hz(), 168000000u);
    assert_true(garbled_at_switch <= 2);
    assert_int_equal(stm32_model_stats.uart_garbled, garbled_at_switch);
    printf("crystal lost: the device clock %lld µs behind before, %lld µs after\n", (long long)skew_before,
           (long long)clock_skew_us());
    const int64_t drift = clock_skew_us() - skew_before;
    assert_true(drift > -10000 && drift < 10000); /* a STATUS queued behind samples: ±10 ms of transit */
}

/* L5: the ADC is powered only for the readings (one a second). */
static void test_adc_powered_only_to_convert(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    booted(&board);
    hw_command(OP_START_STREAM, 0);
    const uint64_t on0 = stm32_model_stats.adc_on_ns, t0 = stm32_model_time_ns();
    run_ms(10000);
    const double share = (double)(stm32_model_stats.adc_on_ns - on0) / (double)(stm32_model_time_ns() - t0);
    printf("ADC powered %.4f %% of the time, %u conversions, %u unsettled\n", share * 100,
           stm32_model_stats.adc_conversions, stm32_model_stats.adc_unsettled);
    assert_true(share < 0.001);
    assert_int_equal(stm32_model_stats.adc_unsettled, 0);
}

/* L6: the radio link slows to 2 kB/s for 3 s while streaming 5.6 kB/s. With RTS/CTS the module
 * holds the MCU off instead of dropping bytes: the host gets only whole frames, and what could
 * not be sent is counted in samples_dropped. */
static void test_slow_radio_link(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    board.rn41.flow_control = true;
    booted(&board);
    hw_command(OP_START_STREAM, 0);
    run_ms(1000);
    rn41_model_set_link_rate(2000);
    run_ms(3000);
    rn41_model_set_link_rate(30000);
    run_ms(2000);
    const msg_status_t *st = status_now();
    printf("slow link: module dropped %u bytes, device counted %u samples dropped, host decoder errors %u\n",
           rn41_model_dropped(), st->samples_dropped, decode_stats_errors(&hw_host.dec.stats));
    assert_int_equal(rn41_model_dropped(), 0);
    assert_int_equal(decode_stats_errors(&hw_host.dec.stats), 0);
    assert_true(st->samples_dropped > 100);
}

/* L7: no card in the slot: MISO is never read floating. */
static void test_empty_card_slot(void **state) {
    (void)state;
    board_config_t board = hw_default_board(NULL);
    booted(&board);
    assert_int_equal(status_now()->sd_state, SD_ABSENT);
    assert_int_equal(stm32_model_stats.spi_floating_reads, 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sd_log_at_21_mhz),
        cmocka_unit_test(test_start_up_measurement_at_power_on),
        cmocka_unit_test(test_bluetooth_names_of_one_lot),
        cmocka_unit_test(test_self_test_reports_the_bluetooth_module),
        cmocka_unit_test(test_no_command_mode_after_an_mcu_reset),
        cmocka_unit_test(test_flash_erase_while_streaming),
        cmocka_unit_test(test_supply_sag),
        cmocka_unit_test(test_battery_reading_through_dropout),
        cmocka_unit_test(test_two_saves_verify),
        cmocka_unit_test(test_watchdog),
        cmocka_unit_test(test_crystal_fails_while_streaming),
        cmocka_unit_test(test_adc_powered_only_to_convert),
        cmocka_unit_test(test_slow_radio_link),
        cmocka_unit_test(test_empty_card_slot),
    };
    int r = cmocka_run_group_tests(tests, NULL, NULL);
    board_close();
    remove(IMG);
    return r;
}
