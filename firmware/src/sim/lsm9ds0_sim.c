#include "lsm9ds0_sim.h"

#include <math.h>
#include <string.h>

#include "drivers/lsm9ds0.h"

void lsm9ds0_sim_clear_errors(lsm9ds0_sim_t *s) {
    memset(&s->errors, 0, sizeof s->errors);
    for (int k = 0; k < 3; k++) s->errors.acc_matrix[4 * k] = s->errors.mag_matrix[4 * k] = 1.0f;
    memset(s->gyr_matrix, 0, sizeof s->gyr_matrix);
    for (int k = 0; k < 3; k++) s->gyr_matrix[4 * k] = 1.0f;
}

static bool matrix_ok(const float m[9]) {
    for (int i = 0; i < 9; i++)
        if (!isfinite(m[i]) || fabsf(m[i]) > 4.0f) return false;
    const float det =
        m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
    return det >= 0.1f;
}

static bool offsets_ok(const float o[3]) {
    for (int i = 0; i < 3; i++)
        if (!isfinite(o[i]) || fabsf(o[i]) > 32768.0f) return false;
    return true;
}

bool lsm9ds0_sim_gyr_matrix_ok(const float m[9]) { return matrix_ok(m); }

bool lsm9ds0_sim_error_model_ok(const sim_error_model_t *e) {
    return matrix_ok(e->acc_matrix) && matrix_ok(e->mag_matrix) && offsets_ok(e->acc_offset) &&
           offsets_ok(e->gyr_offset) && offsets_ok(e->mag_offset);
}

/* Register reset values that matter here (DocID024763 register tables). */
#define CTRL_REG1_G_RESET 0x07  /* PD = 0: power-down */
#define CTRL_REG1_XM_RESET 0x07 /* AODR = 0000: accelerometer power-down */
#define CTRL_REG5_XM_RESET 0x18
#define CTRL_REG7_XM_RESET 0x02 /* MD = 10: magnetometer power-down */

void lsm9ds0_sim_init(lsm9ds0_sim_t *s, uint64_t (*now_us)(void)) {
    memset(s, 0, sizeof *s);
    s->g_regs[LSM9DS0_WHO_AM_I] = LSM9DS0_WHO_AM_I_G_VALUE;
    s->xm_regs[LSM9DS0_WHO_AM_I] = LSM9DS0_WHO_AM_I_XM_VALUE;
    s->g_regs[LSM9DS0_CTRL_REG1_G] = CTRL_REG1_G_RESET;
    s->xm_regs[LSM9DS0_CTRL_REG1_XM] = CTRL_REG1_XM_RESET;
    s->xm_regs[LSM9DS0_CTRL_REG5_XM] = CTRL_REG5_XM_RESET;
    s->xm_regs[LSM9DS0_CTRL_REG7_XM] = CTRL_REG7_XM_RESET;
    s->now_us = now_us;
    s->noise_state = 0x12345678u;
    s->noise_on = true;
    s->odr_scale = 1.0f;
    s->st_acc_mg = SIM_ST_ACC_MG;
    s->st_gyr_dps = SIM_ST_GYR_DPS;
    lsm9ds0_sim_clear_errors(s);
}

/* Uniform in [−1, 1] (xorshift32: deterministic runs). */
static float uniform(lsm9ds0_sim_t *s) {
    uint32_t x = s->noise_state;
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
    s->noise_state = x;
    return (float)(x >> 8) / 8388608.0f - 1.0f;
}

/* Near-Gaussian noise of standard deviation sigma: the sum of four uniforms (variance 4/3),
 * bounded at ±3.5σ. */
static float noise(lsm9ds0_sim_t *s, float sigma) {
    if (!s->noise_on) return 0.0f;
    return (uniform(s) + uniform(s) + uniform(s) + uniform(s)) * 0.8660254f * sigma;
}

/* out = m · v + offset (m row-major). */
static void affine(const float m[9], const float v[3], const float offset[3], float out[3]) {
    for (int i = 0; i < 3; i++) out[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2] + offset[i];
}

static void put(uint8_t *regs, uint8_t reg, float counts) {
    long v = lroundf(counts);
    if (v > 32767) v = 32767;
    if (v < -32768) v = -32768;
    uint16_t u = (uint16_t)(int16_t)v;
    regs[reg] = (uint8_t)u;
    regs[reg + 1] = (uint8_t)(u >> 8);
}

/* Low-pass cut-off of the gyroscope, Hz, by ODR code (DR) and BW code (DocID024763, DR/BW table). */
static float gyr_cutoff_hz(uint8_t ctrl1) {
    static const float fc[4][4] = {{12.5f, 25, 25, 25}, {12.5f, 25, 50, 70}, {20, 25, 50, 100}, {30, 35, 50, 100}};
    return fc[ctrl1 >> 6][(ctrl1 >> 4) & 3];
}

/* The motion at t_us, evaluated once for reads within 100 µs of each other (one sample's three
 * transactions) while the motion is unchanged. */
static const sim_reading_t *motion_at(lsm9ds0_sim_t *s, uint64_t t_us) {
    const uint64_t d = t_us > s->cached_us ? t_us - s->cached_us : s->cached_us - t_us;
    if (!s->cached || d > 100 || memcmp(&s->cached_motion, &s->motion, sizeof s->motion)) {
        sim_motion_at(&s->motion, t_us, &s->cached_reading);
        s->cached_motion = s->motion;
        s->cached_us = t_us;
        s->cached = true;
    }
    return &s->cached_reading;
}

/* The self-test's sign: +1, −1 or 0 (off), from CTRL_REG4_G ST (01 +, 11 −) or CTRL_REG2_XM AST
 * (01 +, 10 −). */
static float st_sign_g(uint8_t ctrl4) {
    const uint8_t st = (ctrl4 >> 1) & 3;
    return st == 1 ? 1.0f : st == 3 ? -1.0f : 0.0f;
}
static float st_sign_xm(uint8_t ctrl2) {
    const uint8_t st = (ctrl2 >> 1) & 3;
    return st == 1 ? 1.0f : st == 2 ? -1.0f : 0.0f;
}

/* The conversions' values, at t_us; sensitivities of the default ranges. */
static void convert_gyr(lsm9ds0_sim_t *s, uint64_t t_us) {
    const sim_reading_t r = *motion_at(s, t_us);
    const float tau_us = 1e6f / (2.0f * 3.14159265f * gyr_cutoff_hz(s->g_regs[LSM9DS0_CTRL_REG1_G]));
    const float settled = 1.0f - expf(-(float)(t_us - s->gyr.on_ns / 1000u) / tau_us);
    const float st_dps = st_sign_g(s->g_regs[LSM9DS0_CTRL_REG4_G]) * s->st_gyr_dps;
    float ideal[3], gyr[3];
    for (int k = 0; k < 3; k++) ideal[k] = (r.gyr_dps[k] + st_dps) * 1000.0f / 8.75f;
    affine(s->gyr_matrix, ideal, s->errors.gyr_offset, gyr);
    for (int k = 0; k < 3; k++)
        put(s->g_regs, (uint8_t)(LSM9DS0_OUT_X_L_G + 2 * k), gyr[k] * settled + noise(s, SIM_GYR_NOISE_COUNTS));
}

static void convert_acc(lsm9ds0_sim_t *s, uint64_t t_us) {
    const sim_reading_t r = *motion_at(s, t_us);
    float ideal[3], acc[3];
    for (int k = 0; k < 3; k++) ideal[k] = r.acc_g[k] * 1000.0f / 0.061f;
    affine(s->errors.acc_matrix, ideal, s->errors.acc_offset, acc);
    const float st_counts = st_sign_xm(s->xm_regs[LSM9DS0_CTRL_REG2_XM]) * s->st_acc_mg / 0.061f;
    for (int k = 0; k < 3; k++)
        put(s->xm_regs, (uint8_t)(LSM9DS0_OUT_X_L_A + 2 * k), acc[k] + st_counts + noise(s, SIM_ACC_NOISE_COUNTS));
}

static void convert_mag(lsm9ds0_sim_t *s, uint64_t t_us) {
    const sim_reading_t r = *motion_at(s, t_us);
    float ideal[3], mag[3];
    for (int k = 0; k < 3; k++) ideal[k] = r.mag_gauss[k] * 1000.0f / 0.08f;
    affine(s->errors.mag_matrix, ideal, s->errors.mag_offset, mag);
    for (int k = 0; k < 3; k++)
        put(s->xm_regs, (uint8_t)(LSM9DS0_OUT_X_L_M + 2 * k), mag[k] + noise(s, SIM_MAG_NOISE_COUNTS));
    if (s->xm_regs[LSM9DS0_CTRL_REG5_XM] & 0x80) put(s->xm_regs, LSM9DS0_OUT_TEMP_L_XM, 8.0f); /* 26 °C */
}

/* Bring one sensor up to now: the latest conversion due, flagged new (and overrun when one
 * before it, or the previous unread one, was lost); its values follow at the first read. */
static void advance(lsm9ds0_sim_stream_t *st, uint8_t *status, uint64_t now_ns) {
    if (st->period_ns == 0 || now_ns < st->next_ns) return;
    const uint64_t skipped = (now_ns - st->next_ns) / st->period_ns;
    const uint64_t t_ns = st->next_ns + skipped * st->period_ns;
    const bool overrun = skipped > 0 || (*status & LSM9DS0_ZYXDA);
    st->next_ns = t_ns + st->period_ns;
    st->pending = true;
    st->conversions++;
    *status = (uint8_t)(LSM9DS0_ZYXDA | 0x07 | (overrun ? LSM9DS0_ZYXOR | 0x70 : 0));
}

static void advance_all(lsm9ds0_sim_t *s) {
    const uint64_t now_ns = s->now_us() * 1000u;
    advance(&s->gyr, &s->g_regs[LSM9DS0_STATUS_REG_G], now_ns);
    advance(&s->acc, &s->xm_regs[LSM9DS0_STATUS_REG_A], now_ns);
    advance(&s->mag, &s->xm_regs[LSM9DS0_STATUS_REG_M], now_ns);
}

/* Reading a sensor's output registers: its pending conversion's values, now. */
static void values_for(lsm9ds0_sim_t *s, int die, uint8_t reg) {
    lsm9ds0_sim_stream_t *st = NULL;
    void (*convert)(lsm9ds0_sim_t *, uint64_t) = NULL;
    if (die == 0 && reg >= LSM9DS0_OUT_X_L_G && reg <= 0x2D) st = &s->gyr, convert = convert_gyr;
    else if (die == 1 && reg >= LSM9DS0_OUT_X_L_A && reg <= 0x2D) st = &s->acc, convert = convert_acc;
    else if (die == 1 && ((reg >= LSM9DS0_OUT_X_L_M && reg <= 0x0D) || reg == LSM9DS0_OUT_TEMP_L_XM || reg == 0x06))
        st = &s->mag, convert = convert_mag;
    if (!st || !st->pending) return;
    const uint64_t now = s->now_us();
    convert(s, now);
    st->sample_us = now;
    st->pending = false;
}

/* (Re)start a sensor at rate_hz (0: power it down). A rate change restarts the conversions. */
static void set_rate(lsm9ds0_sim_t *s, lsm9ds0_sim_stream_t *st, float rate_hz) {
    const uint64_t period_ns = rate_hz > 0 ? (uint64_t)llroundf(1e9f / (rate_hz * s->odr_scale)) : 0;
    if (period_ns == st->period_ns) return;
    st->period_ns = period_ns;
    if (!period_ns) return;
    st->on_ns = s->now_us() * 1000u;
    st->next_ns = st->on_ns + period_ns;
}

static void configure(lsm9ds0_sim_t *s) {
    static const float g_odr[4] = {95, 190, 380, 760};
    static const float a_odr[16] = {0, 3.125f, 6.25f, 12.5f, 25, 50, 100, 200, 400, 800, 1600};
    static const float m_odr[8] = {3.125f, 6.25f, 12.5f, 25, 50, 100};
    const uint8_t g1 = s->g_regs[LSM9DS0_CTRL_REG1_G], a1 = s->xm_regs[LSM9DS0_CTRL_REG1_XM];
    set_rate(s, &s->gyr, (g1 & 0x08) && (g1 & 0x07) ? g_odr[g1 >> 6] : 0);
    const float acc_hz = a1 & 0x07 ? a_odr[a1 >> 4] : 0;
    set_rate(s, &s->acc, acc_hz);
    float mag_hz =
        (s->xm_regs[LSM9DS0_CTRL_REG7_XM] & 0x03) == 0 ? m_odr[(s->xm_regs[LSM9DS0_CTRL_REG5_XM] >> 2) & 7] : 0;
    if (mag_hz > 50 && a_odr[a1 >> 4] <= 50) mag_hz = 50; /* 100 Hz needs AODR > 50 Hz */
    set_rate(s, &s->mag, mag_hz);
}

static bool read_only(int die, uint8_t reg) {
    if (reg == LSM9DS0_WHO_AM_I || reg == LSM9DS0_STATUS_REG_G || (reg >= 0x28 && reg <= 0x2D)) return true;
    return die == 1 && reg >= LSM9DS0_OUT_TEMP_L_XM && reg <= 0x0D;
}

void lsm9ds0_sim_select(lsm9ds0_sim_t *s, int die, bool selected) {
    lsm9ds0_sim_bus_t *b = &s->bus[die];
    if (selected && !b->selected) {
        s->transactions++;
        b->first = true;
        b->read_ends = 0;
    } else if (!selected && b->selected) {
        /* Reading the output registers to their end clears data-ready and overrun. */
        if (b->read_ends & 1) (die == 0 ? s->g_regs : s->xm_regs)[LSM9DS0_STATUS_REG_G] = 0;
        if (b->read_ends & 2) s->xm_regs[LSM9DS0_STATUS_REG_M] = 0;
    }
    b->selected = selected;
}

uint8_t lsm9ds0_sim_exchange(lsm9ds0_sim_t *s, int die, uint8_t mosi) {
    lsm9ds0_sim_bus_t *b = &s->bus[die];
    uint8_t *regs = die == 0 ? s->g_regs : s->xm_regs;
    if (!b->selected) return 0xFF; /* SDO is high-impedance: the bus's pull-up */
    if (b->first) {
        b->first = false;
        b->addr = mosi & 0x3F;
        b->read = mosi & LSM9DS0_SPI_READ;
        b->inc = mosi & LSM9DS0_SPI_AUTO_INC;
        if (b->read) advance_all(s);
        return 0xFF;
    }
    uint8_t out = 0xFF;
    if (b->read) {
        values_for(s, die, b->addr);
        out = regs[b->addr];
        if (b->addr == 0x2D) b->read_ends |= 1;
        if (die == 1 && b->addr == 0x0D) b->read_ends |= 2;
    } else if (!read_only(die, b->addr)) {
        regs[b->addr] = mosi;
        configure(s);
    }
    if (b->inc || !b->read) b->addr = (uint8_t)((b->addr + 1) & 0x3F);
    return out;
}

static int xfer(lsm9ds0_sim_t *s, int die, const uint8_t *tx, uint8_t *rx, size_t n) {
    lsm9ds0_sim_select(s, die, true);
    for (size_t i = 0; i < n; i++) {
        uint8_t b = lsm9ds0_sim_exchange(s, die, tx ? tx[i] : 0xFF);
        if (rx) rx[i] = b;
    }
    lsm9ds0_sim_select(s, die, false);
    return 0;
}

static int xfer_g(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n) { return xfer(ctx, 0, tx, rx, n); }
static int xfer_xm(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n) { return xfer(ctx, 1, tx, rx, n); }

spi_dev_t lsm9ds0_sim_g(lsm9ds0_sim_t *s) { return (spi_dev_t){xfer_g, s}; }
spi_dev_t lsm9ds0_sim_xm(lsm9ds0_sim_t *s) { return (spi_dev_t){xfer_xm, s}; }
