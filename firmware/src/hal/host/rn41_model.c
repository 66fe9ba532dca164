#include "rn41_model.h"

#include <string.h>

#define CONFIG_WINDOW_US 60000000u /* ST, factory 60 s */
#define GUARD_US 1000000u
#define REBOOT_US 500000u
#define BUF_SIZE 512u /* the module's UART-to-radio buffer (an assumption: a few hundred bytes) */

static struct {
    rn41_model_config_t cfg;
    bool cmd_mode, connected;
    char line[64];
    size_t line_len;
    char name[32], active_name[32], baud[8];
    char out[128]; /* answers to the MCU */
    size_t out_len, out_pos;
    int dollars;
    uint64_t now_us, last_rx_us, boot_us, deaf_until_us;
    uint32_t flash_writes, reboots, dropped;
    /* MCU → host: the module's buffer and what the host received */
    uint8_t buf[BUF_SIZE];
    size_t buf_len;
    uint64_t drained_us;
    uint8_t host_rx[1 << 16];
    size_t host_rx_len, host_rx_pos;
    /* host → MCU */
    uint8_t host_tx[4096];
    size_t host_tx_len, host_tx_pos;
} m;

void rn41_model_init(const rn41_model_config_t *config) {
    memset(&m, 0, sizeof m);
    m.cfg = *config;
    if (!m.cfg.link_bytes_per_s) m.cfg.link_bytes_per_s = 30000;
    strncpy(m.name, config->stored_name ? config->stored_name : "RN41-1A2B", sizeof m.name - 1);
    memcpy(m.active_name, m.name, sizeof m.name);
    memcpy(m.baud, "115K", 5);
}

static void answer(const char *s) {
    if (m.cfg.mute) return;
    size_t n = strlen(s);
    if (m.out_len + n > sizeof m.out) return;
    memcpy(m.out + m.out_len, s, n);
    m.out_len += n;
}

/* The radio link drains the buffer towards the host. */
static void drain(void) {
    if (m.now_us <= m.drained_us) return;
    uint64_t n = (m.now_us - m.drained_us) * m.cfg.link_bytes_per_s / 1000000u;
    if (n == 0) return;
    m.drained_us = m.now_us;
    if (n > m.buf_len) n = m.buf_len;
    for (size_t i = 0; i < n && m.host_rx_len < sizeof m.host_rx; i++) m.host_rx[m.host_rx_len++] = m.buf[i];
    memmove(m.buf, m.buf + n, m.buf_len - n);
    m.buf_len -= n;
}

static void to_host(uint8_t c) {
    if (!m.connected) return;
    drain();
    if (m.buf_len == BUF_SIZE) {
        m.dropped++;
        return;
    }
    m.buf[m.buf_len++] = c;
}

static void command(void) {
    m.line[m.line_len] = 0;
    m.line_len = 0;
    if (strncmp(m.line, "SN,", 3) == 0) {
        if (m.cfg.refuse_names) {
            answer("ERR\r\n");
        } else {
            memset(m.name, 0, sizeof m.name);
            strncpy(m.name, m.line + 3, sizeof m.name - 1);
            m.flash_writes++;
            answer("AOK\r\n");
        }
    } else if (strncmp(m.line, "SU,", 3) == 0) {
        memset(m.baud, 0, sizeof m.baud);
        strncpy(m.baud, m.line + 3, sizeof m.baud - 1);
        m.flash_writes++;
        answer("AOK\r\n");
    } else if (strcmp(m.line, "GN") == 0) {
        answer(m.name);
        answer("\r\n");
    } else if (strcmp(m.line, "GU") == 0) {
        answer(m.baud);
        answer("\r\n");
    } else if (strcmp(m.line, "V") == 0) {
        answer(m.cfg.version_line ? m.cfg.version_line : "Ver 6.15 04/26/2013");
        answer("\r\n(c) Roving Networks\r\n");
    } else if (strcmp(m.line, "R,1") == 0) {
        answer("Reboot!\r\n");
        /* The settings take effect now; the module is deaf while it restarts. */
        memcpy(m.active_name, m.name, sizeof m.name);
        m.cmd_mode = false;
        m.connected = false;
        m.reboots++;
        m.deaf_until_us = m.boot_us = m.now_us + REBOOT_US;
    } else if (strcmp(m.line, "---") == 0) {
        m.cmd_mode = false;
        answer("END\r\n");
    } else {
        answer("?\r\n");
    }
}

void rn41_model_from_mcu(uint8_t c, uint64_t now_us) {
    m.now_us = now_us;
    if (now_us < m.deaf_until_us) return;
    const bool guard_ok = now_us - m.last_rx_us >= GUARD_US || m.last_rx_us == 0;
    m.last_rx_us = now_us;
    if (m.cmd_mode) {
        if (c == '\r') command();
        else if (m.line_len < sizeof m.line - 1) m.line[m.line_len++] = (char)c;
        return;
    }
    /* "$$$" counts only after a quiet second and within the configuration window; otherwise
     * the '$' are data for the host. */
    const bool window = now_us - m.boot_us < (m.cfg.config_window_us ? m.cfg.config_window_us : CONFIG_WINDOW_US);
    if (c == '$' && window && (m.dollars > 0 || guard_ok)) {
        if (++m.dollars == 3) {
            m.cmd_mode = true;
            m.dollars = 0;
            answer("CMD\r\n");
        }
        return;
    }
    for (; m.dollars > 0; m.dollars--) to_host('$');
    to_host(c);
}

int rn41_model_to_mcu(uint64_t now_us, bool mcu_rts) {
    m.now_us = now_us;
    if (m.cfg.flow_control && !mcu_rts) return -1;
    if (m.out_pos < m.out_len) {
        uint8_t c = (uint8_t)m.out[m.out_pos++];
        if (m.out_pos == m.out_len) m.out_pos = m.out_len = 0;
        return c;
    }
    if (m.host_tx_pos < m.host_tx_len && m.connected && now_us >= m.deaf_until_us) return m.host_tx[m.host_tx_pos++];
    return -1;
}

bool rn41_model_rts(uint64_t now_us) {
    m.now_us = now_us;
    drain();
    return !m.cfg.flow_control || m.buf_len < BUF_SIZE * 3 / 4;
}

void rn41_model_connect(bool connected) {
    m.connected = connected;
    m.drained_us = m.now_us;
}

void rn41_model_host_send(const uint8_t *data, size_t n) {
    if (m.host_tx_pos == m.host_tx_len) m.host_tx_pos = m.host_tx_len = 0;
    for (size_t i = 0; i < n && m.host_tx_len < sizeof m.host_tx; i++) m.host_tx[m.host_tx_len++] = data[i];
}

size_t rn41_model_host_read(uint8_t *data, size_t max) {
    drain();
    size_t n = 0;
    while (n < max && m.host_rx_pos < m.host_rx_len) data[n++] = m.host_rx[m.host_rx_pos++];
    if (m.host_rx_pos == m.host_rx_len) m.host_rx_pos = m.host_rx_len = 0;
    return n;
}

void rn41_model_set_link_rate(uint32_t bytes_per_s) {
    drain();
    m.cfg.link_bytes_per_s = bytes_per_s;
}

/* The driver seam: the model keeps the clock. */
static size_t uart_write(const uint8_t *data, size_t n) {
    for (size_t i = 0; i < n; i++) rn41_model_from_mcu(data[i], m.now_us);
    return n;
}

static size_t uart_read(uint8_t *data, size_t max) {
    m.now_us += 100;
    size_t n = 0;
    int c;
    while (n < max && (c = rn41_model_to_mcu(m.now_us, true)) >= 0) data[n++] = (uint8_t)c;
    return n;
}

static uint64_t now(void) { return m.now_us; }

rn41_uart_t rn41_model_uart(void) { return (rn41_uart_t){uart_write, uart_read, NULL, now}; }
const char *rn41_model_name(void) { return m.name; }
const char *rn41_model_advertised_name(void) { return m.active_name; }
const char *rn41_model_baud(void) { return m.baud; }
bool rn41_model_in_command_mode(void) { return m.cmd_mode; }
uint64_t rn41_model_now_us(void) { return m.now_us; }
uint32_t rn41_model_flash_writes(void) { return m.flash_writes; }
uint32_t rn41_model_reboots(void) { return m.reboots; }
uint32_t rn41_model_dropped(void) { return m.dropped; }
