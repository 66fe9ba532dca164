#include "rn41.h"

#include <stdbool.h>
#include <string.h>

#include "protocol/crc32.h"

static void send(const rn41_uart_t *u, const char *s) {
    size_t n = strlen(s);
    uint64_t deadline = u->now_us() + RN41_ANSWER_TIMEOUT_US;
    while (u->write((const uint8_t *)s, n) != n && u->now_us() < deadline)
        if (u->service) u->service();
}

static void idle(const rn41_uart_t *u, uint32_t us) {
    uint64_t end = u->now_us() + us;
    uint8_t drop[16];
    while (u->now_us() < end) {
        if (u->service) u->service();
        u->read(drop, sizeof drop); /* discard line noise */
    }
}

/* The next non-empty answer line; false on a timeout. */
static bool read_line(const rn41_uart_t *u, char *line, size_t cap) {
    size_t n = 0;
    uint64_t deadline = u->now_us() + RN41_ANSWER_TIMEOUT_US;
    while (u->now_us() < deadline) {
        if (u->service) u->service();
        uint8_t c;
        if (u->read(&c, 1) != 1) continue;
        if (c == '\n' || n == cap - 1) {
            line[n] = 0;
            if (n > 0) return true;
        } else if (c != '\r') {
            line[n++] = (char)c;
        }
    }
    return false;
}

/* Wait for a line containing `want`; "ERR" or "?" is a refusal. */
static rn41_status_t expect(const rn41_uart_t *u, const char *want) {
    char line[32];
    while (read_line(u, line, sizeof line)) {
        if (strstr(line, want)) return RN41_OK;
        if (strstr(line, "ERR") || strstr(line, "?")) return RN41_REFUSED;
    }
    return RN41_NO_ANSWER;
}

/* Ask a get command; true when the answer is `want`. */
static bool setting_is(const rn41_uart_t *u, const char *get, const char *want) {
    char line[32];
    send(u, get);
    return read_line(u, line, sizeof line) && strcmp(line, want) == 0;
}

static rn41_status_t set(const rn41_uart_t *u, const char *cmd, const char *value) {
    char line[40];
    size_t a = strlen(cmd), b = strlen(value);
    memcpy(line, cmd, a);
    memcpy(line + a, value, b);
    memcpy(line + a + b, "\r", 2);
    send(u, line);
    return expect(u, "AOK");
}

uint16_t rn41_parse_version(const char *line) {
    const char *v = strstr(line, "Ver");
    if (!v) return 0;
    v += 3;
    while (*v == ' ') v++;
    unsigned major = 0, minor = 0, digits = 0;
    for (; *v >= '0' && *v <= '9' && major < 100; v++) major = major * 10 + (unsigned)(*v - '0'), digits++;
    if (digits == 0 || *v != '.' || v[1] < '0' || v[1] > '9') return 0;
    v++;
    for (digits = 0; *v >= '0' && *v <= '9' && digits < 2; v++, digits++) minor = minor * 10 + (unsigned)(*v - '0');
    if (digits == 1) minor *= 10; /* "Ver 6.1" is 6.10 */
    return (uint16_t)(major * 100 + minor);
}

/* Ask "V" and read its first line (the copyright line after it is skipped by the next expect). */
static uint16_t read_version(const rn41_uart_t *u) {
    char line[48];
    send(u, "V\r");
    while (read_line(u, line, sizeof line)) {
        const uint16_t v = rn41_parse_version(line);
        if (v) return v;
        if (strstr(line, "ERR") || strstr(line, "?")) return 0;
    }
    return 0;
}

rn41_status_t rn41_configure(const rn41_uart_t *u, const char *name, uint16_t *fw_version_x100) {
    *fw_version_x100 = 0;
    size_t len = strlen(name);
    if (len == 0 || len > 20) return RN41_BAD_NAME;
    for (size_t i = 0; i < len; i++)
        if (name[i] < 0x21 || name[i] > 0x7E || name[i] == ',') return RN41_BAD_NAME;
    idle(u, RN41_COMMAND_GUARD_US);
    send(u, "$$$");
    rn41_status_t r = expect(u, "CMD");
    if (r != RN41_OK) return r; /* not in command mode: anything more would be data */
    bool changed = false;
    if (!setting_is(u, "GN\r", name)) {
        r = set(u, "SN,", name);
        changed = r == RN41_OK;
    }
    if (r == RN41_OK && !setting_is(u, "GU\r", RN41_BAUD_SETTING)) {
        r = set(u, "SU,", RN41_BAUD_SETTING);
        changed |= r == RN41_OK;
    }
    *fw_version_x100 = read_version(u);
    if (changed) {
        /* Set commands apply after a reboot; the module leaves command mode with it. */
        send(u, "R,1\r");
        rn41_status_t b = expect(u, "Reboot");
        idle(u, RN41_REBOOT_US);
        return r != RN41_OK ? r : b == RN41_OK ? RN41_CHANGED : b;
    }
    send(u, "---\r");
    rn41_status_t end = expect(u, "END");
    return r != RN41_OK ? r : end;
}

void rn41_name_from_uid(const uint8_t uid[12], char name[10]) {
    static const char hex[] = "0123456789ABCDEF";
    const uint32_t c = crc32(uid, 12);
    const uint16_t h = (uint16_t)(c ^ (c >> 16));
    memcpy(name, "MARG-", 5);
    for (int i = 0; i < 4; i++) name[5 + i] = hex[(h >> (12 - 4 * i)) & 0xF];
    name[9] = 0;
}
