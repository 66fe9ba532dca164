/* A simulated LSM9DS0 at the register level, behind the same SPI seam as the real chip: the
 * driver runs unchanged on it (QEMU build, host tests). It behaves like the part in the ways a
 * driver can get wrong (ST DocID024763):
 *   - at power-up both dies are in power-down (CTRL_REG1_G PD = 0, AODR = 0, MD = 10) and the
 *     output registers read 0;
 *   - once enabled, each sensor converts at its output data rate on the chip's own oscillator
 *     (`odr_scale`: 1.01 = 1 % fast), the first conversion one period after the enable; the
 *     registers hold the last conversion until the next one (a read between two conversions
 *     repeats the values);
 *   - STATUS_REG_G/STATUS_REG_A (27h) and STATUS_REG_M (07h): ZYXDA when a conversion is new,
 *     ZYXOR when one was overwritten unread; reading the output registers clears them;
 *   - the gyroscope's output settles after power-up as the step response of its low-pass
 *     filter (cut-off from CTRL_REG1_G BW, 12.5 Hz at 190 Hz ODR: τ ≈ 13 ms);
 *   - the self-test: with CTRL_REG2_XM AST = 01 (10) the accelerometer, with CTRL_REG4_G ST = 01
 *     (11) the gyroscope reads `st_acc_mg` / `st_gyr_dps` more (less) on every axis.
 * Values come from the known motion (sim_motion), with injected sensor errors (raw = M · ideal +
 * offset, counts) and small deterministic noise of the chip's size. A conversion's values are
 * worked out when its output registers are first read (the motion at that time, one evaluation
 * shared by reads within 100 µs): within one ODR period of the conversion, and far cheaper in
 * QEMU than evaluating every conversion (`sample_us` says which time they are of). */
#ifndef SIM_LSM9DS0_SIM_H
#define SIM_LSM9DS0_SIM_H

#include <stdbool.h>

/* Noise σ, counts: accelerometer 3 mg at 0.061 mg/LSB, gyroscope ≈ 26 m°/s, magnetometer
 * ≈ 0.3 mgauss (the accelerometer's is what the static-window and six-position fits see). */
#define SIM_ACC_NOISE_COUNTS 49.0f
#define SIM_GYR_NOISE_COUNTS 3.0f
#define SIM_MAG_NOISE_COUNTS 4.0f
/* Self-test deflections of the simulated chip: inside the datasheet's limits (60–1700 mg,
 * 20–250 °/s at ±245 °/s). */
#define SIM_ST_ACC_MG 350.0f
#define SIM_ST_GYR_DPS 90.0f

#include "drivers/spi_dev.h"
#include "protocol/messages.h"
#include "sim/sim_motion.h"

/* One sensor's conversions. */
typedef struct {
    uint64_t period_ns; /* 0: powered down */
    uint64_t on_ns;     /* when it was enabled */
    uint64_t next_ns;   /* the next conversion */
    uint64_t sample_us; /* the time the values in the output registers are of (0: none yet) */
    uint32_t conversions;
    bool pending; /* converted, values not worked out yet (at the first read) */
} lsm9ds0_sim_stream_t;

/* The SPI transaction in progress on one die. */
typedef struct {
    bool selected, first;
    uint8_t addr;
    bool read, inc;
    uint8_t read_ends; /* bit 0: read OUT_Z_H (2Dh), bit 1: OUT_Z_H_M (0Dh): data-ready clears */
} lsm9ds0_sim_bus_t;

typedef struct {
    uint8_t g_regs[64], xm_regs[64];
    sim_motion_config_t motion;
    sim_error_model_t errors;
    float gyr_matrix[9]; /* sim_set_gyr_matrix: gyr = gyr_matrix · ideal + errors.gyr_offset */
    uint64_t (*now_us)(void);
    uint32_t noise_state;
    bool noise_on;
    uint32_t transactions;
    float odr_scale; /* the chip's oscillator against true time (1 = exact) */
    /* The self-test deflection on every axis while CTRL_REG2_XM AST / CTRL_REG4_G ST select it
     * (sign by the code): inside the datasheet's limits by default; tests set values outside. */
    float st_acc_mg, st_gyr_dps;
    lsm9ds0_sim_stream_t gyr, acc, mag;
    lsm9ds0_sim_bus_t bus[2]; /* 0 = G, 1 = XM */
    /* The last motion evaluation, shared by the reads of one sample. */
    sim_motion_config_t cached_motion;
    uint64_t cached_us;
    bool cached;
    sim_reading_t cached_reading;
} lsm9ds0_sim_t;

/* Power-up: registers at their reset values, both dies powered down. */
void lsm9ds0_sim_init(lsm9ds0_sim_t *s, uint64_t (*now_us)(void));
/* The ideal sensor: identity matrices (the gyroscope's too), zero offsets. */
void lsm9ds0_sim_clear_errors(lsm9ds0_sim_t *s);
/* An error model the simulation can apply: finite, matrix entries within ±4 and determinant
 * ≥ 0.1 (invertible, right-handed: a calibration can undo it), offsets within ±32768 counts. */
bool lsm9ds0_sim_error_model_ok(const sim_error_model_t *e);
/* A gyroscope sensitivity/misalignment matrix the simulation can apply (the same limits). */
bool lsm9ds0_sim_gyr_matrix_ok(const float m[9]);
/* Transactions (chip select held for the whole transfer). */
spi_dev_t lsm9ds0_sim_g(lsm9ds0_sim_t *s);
spi_dev_t lsm9ds0_sim_xm(lsm9ds0_sim_t *s);
/* The same byte by byte, for a register-level bus model: die 0 = G, 1 = XM. */
void lsm9ds0_sim_select(lsm9ds0_sim_t *s, int die, bool selected);
uint8_t lsm9ds0_sim_exchange(lsm9ds0_sim_t *s, int die, uint8_t mosi);

#endif
