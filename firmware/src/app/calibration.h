/* The calibration model of docs/protocol.md (and of wasm-fusion/src/calibration), applied to
 * raw counts:
 *   accelerometer (g):  [ax ay az] = [x y z 1] · X        (X 4×3, row-major)
 *                       dead band (flag): 0 where |a| < 3σ_g
 *   gyroscope (counts): g = raw − offset; dead band (flag): 0 where |g| < 3σ; then G · g
 *                       (G = gyr_m, format 2; the identity in format 1)
 *   magnetometer:       M1 = MR · (M − MR0)               (unit field) */
#ifndef APP_CALIBRATION_H
#define APP_CALIBRATION_H

#include <stdbool.h>
#include <stdint.h>

#include "protocol/messages.h"

typedef struct {
    float acc_g[3];
    float gyr_counts[3];
    float mag[3];
} calibrated_t;

void calibration_apply(const calibration_t *c, const int16_t acc[3], const int16_t gyr[3], const int16_t mag[3],
                       calibrated_t *out);

/* A set the device may put in force: known format, matching CRC, finite coefficients, σ ≥ 0. */
bool calibration_valid(const calibration_t *c);

#endif
