/* A simulated LSM9DS0 at the register level, behind the same SPI seam as the real chip: the
 * driver runs unchanged on it (QEMU build, host tests). Output registers are filled from the
 * known motion (sim_motion) at the time of the read, with injected sensor errors
 * (raw = M · ideal + offset, counts: gain, misalignment and cross-axis terms for the
 * accelerometer, soft and hard iron for the magnetometer, an offset for the gyroscope) and
 * small deterministic noise of about the real chip's size. */
#ifndef SIM_LSM9DS0_SIM_H
#define SIM_LSM9DS0_SIM_H

#include <stdbool.h>

/* Noise σ, counts: accelerometer 3 mg at 0.061 mg/LSB, gyroscope ≈ 26 m°/s, magnetometer
 * ≈ 0.3 mgauss (the accelerometer's is what the static-window and six-position fits see). */
#define SIM_ACC_NOISE_COUNTS 49.0f
#define SIM_GYR_NOISE_COUNTS 3.0f
#define SIM_MAG_NOISE_COUNTS 4.0f

#include "drivers/spi_dev.h"
#include "protocol/messages.h"
#include "sim/sim_motion.h"

typedef struct {
    uint8_t g_regs[64], xm_regs[64];
    sim_motion_config_t motion;
    sim_error_model_t errors;
    uint64_t (*now_us)(void);
    uint32_t noise_state;
    bool noise_on;
    uint32_t transactions;
} lsm9ds0_sim_t;

void lsm9ds0_sim_init(lsm9ds0_sim_t *s, uint64_t (*now_us)(void));
/* The ideal sensor: identity matrices, zero offsets. */
void lsm9ds0_sim_clear_errors(lsm9ds0_sim_t *s);
/* An error model the simulation can apply: finite, matrix entries within ±4 and determinant
 * ≥ 0.1 (invertible, right-handed: a calibration can undo it), offsets within ±32768 counts. */
bool lsm9ds0_sim_error_model_ok(const sim_error_model_t *e);
spi_dev_t lsm9ds0_sim_g(lsm9ds0_sim_t *s);
spi_dev_t lsm9ds0_sim_xm(lsm9ds0_sim_t *s);

#endif
