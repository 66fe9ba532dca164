/* Roving Networks RN-41 Bluetooth (SPP) module on a UART. In data mode it is a transparent
 * serial link and needs nothing; this driver only configures it at power-up through its
 * command mode (RN-41 command reference): "$$$" → "CMD", then the stored settings are read
 * ("GN" name, "GU" baud rate) and only those that differ are stored ("SN,<name>", "SU,115K" →
 * "AOK"); "V" gives the module's firmware version ("Ver 6.15 04/26/2013", then a copyright line),
 * kept for the self-test. Set commands take effect only after a reboot, so a change ends with "R,1" ("Reboot!");
 * no change ends with "---" ("END"). Every answer is awaited with a timeout; nothing is sent
 * after a "$$$" that got no "CMD" (a module outside its configuration window passes the bytes
 * to a connected host as data). */
#ifndef DRIVERS_RN41_H
#define DRIVERS_RN41_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    size_t (*write)(const uint8_t *data, size_t n); /* queue bytes (all or none) */
    size_t (*read)(uint8_t *data, size_t max);      /* non-blocking */
    void (*service)(void);                          /* keep the transmitter going, may be NULL */
    uint64_t (*now_us)(void);
} rn41_uart_t;

typedef enum {
    RN41_OK = 0,      /* settings were right already; back in data mode */
    RN41_CHANGED = 1, /* settings stored and the module rebooted with them */
    RN41_NO_ANSWER = -1,
    RN41_REFUSED = -2,
    RN41_BAD_NAME = -3
} rn41_status_t;

#define RN41_ANSWER_TIMEOUT_US 1500000u /* the module answers within ~100 ms; be generous */
#define RN41_COMMAND_GUARD_US 1100000u  /* ≥ 1 s of line silence is required around "$$$" */
#define RN41_REBOOT_US 1000000u         /* after "R,1": deaf while it restarts */
#define RN41_BAUD_SETTING "115K"

/* Make the module's stored name `name` (≤ 20 printable characters, no commas) and its baud
 * rate 115200, rebooting it if anything changed. Call after a power-on only: after an MCU-only
 * reset the module has kept running (and may be connected). `fw_version_x100` gets the module's
 * firmware version ×100 (615 for "Ver 6.15"), 0 when it did not say. */
rn41_status_t rn41_configure(const rn41_uart_t *uart, const char *name, uint16_t *fw_version_x100);

/* The version in a "V" answer line ("Ver 6.15 04/26/2013" → 615; "Ver 4.77 RN-41 …" → 477), 0 if
 * the line is not one. */
uint16_t rn41_parse_version(const char *line);

/* "MARG-XXXX", XXXX from a CRC-32 of the whole 96-bit unique id (its last bytes are lot-number
 * characters that a reel of chips shares, RM0090 §39.1). */
void rn41_name_from_uid(const uint8_t uid[12], char name[10]);

#endif
