#include "calibration.h"

#include <math.h>

void calibration_apply(const calibration_t *c, const int16_t acc[3], const int16_t gyr[3], const int16_t mag[3],
                       calibrated_t *out) {
    const float x = acc[0], y = acc[1], z = acc[2];
    const bool acc_db = c->flags & CAL_ACC_DEADBAND, gyr_db = c->flags & CAL_GYR_DEADBAND;
    for (int k = 0; k < 3; k++) {
        float a = x * c->acc_x[0 * 3 + k] + y * c->acc_x[1 * 3 + k] + z * c->acc_x[2 * 3 + k] + c->acc_x[3 * 3 + k];
        out->acc_g[k] = acc_db && fabsf(a) < 3.0f * c->acc_sigma_g[k] ? 0.0f : a;
    }
    float g[3];
    for (int k = 0; k < 3; k++) {
        g[k] = (float)gyr[k] - c->gyr_offset[k];
        /* The paper's dead band: readings within 3σ of the offset are noise (σ is a raw axis's,
         * so it is decided before G mixes the axes). */
        if (gyr_db && fabsf(g[k]) < 3.0f * c->gyr_sigma[k]) g[k] = 0.0f;
    }
    for (int r = 0; r < 3; r++)
        out->gyr_counts[r] = c->gyr_m[r * 3 + 0] * g[0] + c->gyr_m[r * 3 + 1] * g[1] + c->gyr_m[r * 3 + 2] * g[2];
    float d[3];
    for (int k = 0; k < 3; k++) d[k] = (float)mag[k] - c->mag_mr0[k];
    for (int r = 0; r < 3; r++)
        out->mag[r] = c->mag_mr[r * 3 + 0] * d[0] + c->mag_mr[r * 3 + 1] * d[1] + c->mag_mr[r * 3 + 2] * d[2];
}

static bool all_finite(const float *v, int n) {
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return false;
    return true;
}

bool calibration_valid(const calibration_t *c) {
    if ((c->format != CAL_FORMAT && c->format != CAL_FORMAT_GYR_MATRIX) || !calibration_crc_ok(c)) return false;
    if (c->flags & ~(CAL_ACC_DEADBAND | CAL_GYR_DEADBAND)) return false;
    if (!all_finite(c->acc_x, 12) || !all_finite(c->acc_sigma_g, 3) || !all_finite(c->gyr_offset, 3) ||
        !all_finite(c->gyr_sigma, 3) || !all_finite(c->mag_mr, 9) || !all_finite(c->mag_mr0, 3) ||
        !all_finite(c->gyr_m, 9))
        return false;
    for (int k = 0; k < 3; k++)
        if (c->gyr_sigma[k] < 0.0f || c->acc_sigma_g[k] < 0.0f) return false;
    return true;
}
