/* A model of the RN-41 for host tests (Roving Networks "Bluetooth Data Module Command
 * Reference", rn-bluetooth-um / RN-BT-DATA-UG):
 *   - command mode: "$$$" (no line end) after ≥ 1 s of silence and within the configuration
 *     window (ST, 60 s after power-up or reboot) → "CMD"; outside it the three '$' are data;
 *   - "GN"/"GU" answer the stored name / baud rate; "V" the firmware version line and a copyright
 *     line ("Ver 6.15 04/26/2013", "(c) Roving Networks"); "SN,<name>", "SU,<rate>" → "AOK" store them
 *     in the module's flash (counted) and take effect only after "R,1" (→ "Reboot!", the module
 *     restarts, ~0.5 s deaf) or a power cycle; "---" → "END"; anything else → "?";
 *   - data mode: bytes from the MCU go to the connected host (dropped when none), through a
 *     buffer the radio link drains at `link_bytes_per_s`; with `flow_control` (RTS/CTS wired)
 *     the module holds the MCU off (its RTS) when the buffer is 3/4 full, else it drops bytes;
 *     bytes from the host come to the MCU, held while the MCU's RTS is off (with flow control).
 * Time: rn41_model_uart() (the driver seam) keeps its own clock, 100 µs per poll of the UART;
 * the byte-level calls take the time from the caller (a register-level UART model). */
#ifndef HAL_HOST_RN41_MODEL_H
#define HAL_HOST_RN41_MODEL_H

#include <stdbool.h>

#include "drivers/rn41.h"

typedef struct {
    bool mute;                 /* a dead module: never answers */
    bool refuse_names;         /* answers "ERR" to SN */
    bool flow_control;         /* RTS/CTS wired to the MCU's CTS (PA11) / RTS (PA12) */
    uint32_t link_bytes_per_s; /* the radio link's throughput (0: 30 kB/s) */
    const char *stored_name;   /* in its flash at power-up (NULL: the factory "RN41-1A2B") */
    uint32_t config_window_us; /* ST: how long after (re)boot "$$$" is honoured (0: 60 s) */
    const char *version_line;  /* what "V" answers first (NULL: "Ver 6.15 04/26/2013") */
} rn41_model_config_t;

void rn41_model_init(const rn41_model_config_t *config); /* power-up */
rn41_uart_t rn41_model_uart(void);
const char *rn41_model_name(void);            /* the stored name (what GN answers) */
const char *rn41_model_advertised_name(void); /* the name in force since its last (re)boot */
const char *rn41_model_baud(void);            /* the stored baud rate, "115K" */
bool rn41_model_in_command_mode(void);
uint64_t rn41_model_now_us(void);
uint32_t rn41_model_flash_writes(void); /* settings stored (SN, SU …) */
uint32_t rn41_model_reboots(void);
uint32_t rn41_model_dropped(void); /* bytes lost because its buffer was full */

/* Byte level, at the caller's time. */
void rn41_model_from_mcu(uint8_t c, uint64_t now_us);
int rn41_model_to_mcu(uint64_t now_us, bool mcu_rts); /* −1: nothing to send */
bool rn41_model_rts(uint64_t now_us);                 /* asserted: the MCU may send */
/* The host at the other end of the Bluetooth link. */
void rn41_model_connect(bool connected);
void rn41_model_host_send(const uint8_t *data, size_t n);
size_t rn41_model_host_read(uint8_t *data, size_t max); /* what has reached the host */
void rn41_model_set_link_rate(uint32_t bytes_per_s);

#endif
