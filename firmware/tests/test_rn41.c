/* RN-41 configuration against a model of the module (hal/host/rn41_model.c): the name and baud
 * rate are stored only when they differ and take effect through "R,1" (M6 of the silicon
 * review: "SN" alone applies only after the module's next reboot); a module already set up is
 * left alone (no flash write, no reboot); a refused command or a dead module ends in bounded
 * time, never in command mode, and nothing follows an unanswered "$$$". The Bluetooth name is
 * told apart for chips of one lot (M1). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "drivers/rn41.h"
#include "hal/host/rn41_model.h"

static void test_sets_the_name_and_reboots_the_module(void **state) {
    (void)state;
    rn41_model_init(&(rn41_model_config_t){0}); /* a new module: factory name */
    rn41_uart_t u = rn41_model_uart();
    uint16_t version = 1;
    assert_int_equal(rn41_configure(&u, "MARG-0001", &version), RN41_CHANGED);
    assert_string_equal(rn41_model_name(), "MARG-0001");
    assert_string_equal(rn41_model_advertised_name(), "MARG-0001"); /* in force now, not at the next power cycle */
    assert_string_equal(rn41_model_baud(), "115K");
    assert_int_equal(rn41_model_reboots(), 1);
    assert_int_equal(rn41_model_flash_writes(), 1);
    assert_false(rn41_model_in_command_mode());
    assert_int_equal(version, 615); /* "Ver 6.15 04/26/2013", read before the reboot */
}

static void test_a_configured_module_is_left_alone(void **state) {
    (void)state;
    rn41_model_init(&(rn41_model_config_t){.stored_name = "MARG-0001"});
    rn41_uart_t u = rn41_model_uart();
    uint16_t version = 1;
    assert_int_equal(rn41_configure(&u, "MARG-0001", &version), RN41_OK);
    assert_int_equal(rn41_model_flash_writes(), 0);
    assert_int_equal(rn41_model_reboots(), 0);
    assert_false(rn41_model_in_command_mode());
    assert_int_equal(version, 615);
}

static void test_refused_name_leaves_command_mode(void **state) {
    (void)state;
    rn41_model_init(&(rn41_model_config_t){.refuse_names = true});
    rn41_uart_t u = rn41_model_uart();
    uint16_t version = 1;
    assert_int_equal(rn41_configure(&u, "MARG-0002", &version), RN41_REFUSED);
    assert_false(rn41_model_in_command_mode());
    assert_int_equal(rn41_model_reboots(), 0);
}

static void test_dead_module_times_out(void **state) {
    (void)state;
    rn41_model_init(&(rn41_model_config_t){.mute = true});
    rn41_uart_t u = rn41_model_uart();
    uint16_t version = 1;
    assert_int_equal(rn41_configure(&u, "MARG-0003", &version), RN41_NO_ANSWER);
    assert_true(rn41_model_now_us() < 5000000);
    assert_int_equal(version, 0);
}

/* An older firmware's line ("Ver 4.77 RN-41 11/19/09 (c) Roving Networks"), or an answer that is no
 * version: the settings still go through, the version is 0 and the module leaves command mode. */
static void test_reads_other_version_lines(void **state) {
    (void)state;
    rn41_model_init(&(rn41_model_config_t){.stored_name = "MARG-0004", .version_line = "Ver 4.77 RN-41 11/19/09"});
    rn41_uart_t u = rn41_model_uart();
    uint16_t version = 0;
    assert_int_equal(rn41_configure(&u, "MARG-0004", &version), RN41_OK);
    assert_int_equal(version, 477);
    rn41_model_init(&(rn41_model_config_t){.stored_name = "MARG-0004", .version_line = "?"});
    u = rn41_model_uart();
    assert_int_equal(rn41_configure(&u, "MARG-0004", &version), RN41_OK);
    assert_int_equal(version, 0);
    assert_false(rn41_model_in_command_mode());
    assert_int_equal(rn41_parse_version("Ver 6.1 01/02/2014"), 610);
    assert_int_equal(rn41_parse_version("Ver"), 0);
    assert_int_equal(rn41_parse_version("Ver .15"), 0);
    assert_int_equal(rn41_parse_version("CMD"), 0);
}

static void test_rejects_bad_names(void **state) {
    (void)state;
    rn41_model_init(&(rn41_model_config_t){0});
    rn41_uart_t u = rn41_model_uart();
    uint16_t version = 1;
    assert_int_equal(rn41_configure(&u, "", &version), RN41_BAD_NAME);
    assert_int_equal(rn41_configure(&u, "A,B", &version), RN41_BAD_NAME);
    assert_int_equal(rn41_configure(&u, "a name that is far too long", &version), RN41_BAD_NAME);
    assert_false(rn41_model_in_command_mode());
}

/* RM0090 §39.1: bytes 0–3 are the die's X/Y position on the wafer, byte 4 the wafer number,
 * bytes 5–11 the lot number in ASCII. Chips from one reel share the lot. */
static void test_names_differ_within_a_lot(void **state) {
    (void)state;
    uint8_t a[12] = {0x1F, 0x00, 0x2A, 0x00, 0x07, 'F', '4', '0', '5', 'R', 'G', '1'};
    uint8_t b[12], c[12];
    memcpy(b, a, 12), memcpy(c, a, 12);
    b[0] = 0x20; /* the neighbouring die */
    c[4] = 0x08; /* the same position on the next wafer */
    char na[10], nb[10], nc[10];
    rn41_name_from_uid(a, na), rn41_name_from_uid(b, nb), rn41_name_from_uid(c, nc);
    assert_int_equal(strlen(na), 9);
    assert_memory_equal(na, "MARG-", 5);
    assert_string_not_equal(na, nb);
    assert_string_not_equal(na, nc);
    assert_string_not_equal(nb, nc);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sets_the_name_and_reboots_the_module),
        cmocka_unit_test(test_a_configured_module_is_left_alone),
        cmocka_unit_test(test_refused_name_leaves_command_mode),
        cmocka_unit_test(test_dead_module_times_out),
        cmocka_unit_test(test_reads_other_version_lines),
        cmocka_unit_test(test_rejects_bad_names),
        cmocka_unit_test(test_names_differ_within_a_lot),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
