#include "sim_motion.h"

#include <math.h>

#include "protocol/messages.h"

#define PI_F 3.14159265f
#define DEG_TO_RAD (PI_F / 180)
#define ROCK_HZ 0.5f
/* Tumble: the sweep of the spin axis runs slower near the field's equator (where the spiral's
 * turns must lie closest for the cells to be hit) and faster near its poles; bounded rates. */
#define TUMBLE_PACE 0.15f

static const float up_nwu[3] = {0, 0, 1}, b_nwu_gauss[3] = {0.22f, 0.0f, -0.40f};

/* Base orientation: roll 10°, pitch −5°, yaw 30° (ZYX), so that no axis is trivially aligned. */
static void base_quat(float q[4]) {
    const float r = 10.0f * DEG_TO_RAD, p = -5.0f * DEG_TO_RAD, y = 30.0f * DEG_TO_RAD;
    const float cr = cosf(r / 2), sr = sinf(r / 2), cp = cosf(p / 2), sp = sinf(p / 2), cy = cosf(y / 2),
                sy = sinf(y / 2);
    q[0] = cr * cp * cy + sr * sp * sy;
    q[1] = sr * cp * cy - cr * sp * sy;
    q[2] = cr * sp * cy + sr * cp * sy;
    q[3] = cr * cp * sy - sr * sp * cy;
}

static void qmul(const float a[4], const float b[4], float o[4]) {
    o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

/* Rotation by angle (rad) about a unit axis. */
static void axis_angle(float ax, float ay, float az, float angle, float q[4]) {
    const float s = sinf(angle / 2);
    q[0] = cosf(angle / 2), q[1] = ax * s, q[2] = ay * s, q[3] = az * s;
}

/* v = R(q) e (transpose = false) or R(q)ᵀ e: an earth vector in sensor axes is R(q)ᵀ e. */
static void rotate(const float q[4], const float e[3], bool transpose, float v[3]) {
    const float w = q[0], x = q[1], y = q[2], z = q[3];
    const float r[3][3] = {
        {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
        {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
        {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
    };
    for (int i = 0; i < 3; i++)
        v[i] = transpose ? r[0][i] * e[0] + r[1][i] * e[1] + r[2][i] * e[2]
                         : r[i][0] * e[0] + r[i][1] * e[1] + r[i][2] * e[2];
}

/* The shortest rotation taking sensor z to the unit vector c. */
static void z_to(const float c[3], float g[4]) {
    if (c[2] < -0.999999f) {
        g[0] = 0, g[1] = 1, g[2] = 0, g[3] = 0; /* half a turn about x */
        return;
    }
    const float n = sqrtf(2 * (1 + c[2]));
    g[0] = (1 + c[2]) / n, g[1] = -c[1] / n, g[2] = c[0] / n, g[3] = 0;
}

/* Tumble: the field direction, in sensor axes, runs a spiral over the whole sphere. With c the
 * field direction in the pose's sensor axes and G the rotation taking z to c,
 *   q(t) = pose ⊗ G ⊗ R_y(θ) ⊗ R_z(ψ) ⊗ G*,   ψ = ω t,   θ = Ω t + p sin 2Ω t,   Ω = ω / 2N:
 * the module spins at ω about its body axis c while, in the earth frame, that axis turns over
 * slowly (its angle θ to the field goes 0 → π → 2π), so the field seen by the sensor spirals
 * from c to −c and back, N turns each way (N = SIM_TUMBLE_TURNS, p = TUMBLE_PACE).
 * Body rate: ω_body = R_G (θ' R_z(ψ)ᵀ y + ω z), |ω_body| ≈ ω. Starts from the pose (q(0) = pose). */
static void tumble(const float pose[4], float rate_dps, float t_s, float q[4], float gyr_dps[3]) {
    const float b_norm = sqrtf(b_nwu_gauss[0] * b_nwu_gauss[0] + b_nwu_gauss[2] * b_nwu_gauss[2]);
    const float b_unit[3] = {b_nwu_gauss[0] / b_norm, b_nwu_gauss[1] / b_norm, b_nwu_gauss[2] / b_norm};
    float c[3], g[4], g_conj[4];
    rotate(pose, b_unit, true, c);
    z_to(c, g);
    g_conj[0] = g[0], g_conj[1] = -g[1], g_conj[2] = -g[2], g_conj[3] = -g[3];
    const float psi = fmodf(rate_dps * t_s, 360.0f) * DEG_TO_RAD;
    const float phi = fmodf(rate_dps / (2 * SIM_TUMBLE_TURNS) * t_s, 360.0f) * DEG_TO_RAD; /* Ω t */
    const float theta = phi + TUMBLE_PACE * sinf(2 * phi);
    const float theta_dps = rate_dps / (2 * SIM_TUMBLE_TURNS) * (1 + 2 * TUMBLE_PACE * cosf(2 * phi));
    float a[4], b[4], t1[4], t2[4];
    axis_angle(0, 1, 0, theta, a);
    axis_angle(0, 0, 1, psi, b);
    qmul(pose, g, t1);
    qmul(t1, a, t2);
    qmul(t2, b, t1);
    qmul(t1, g_conj, q);
    const float w_inner[3] = {theta_dps * sinf(psi), theta_dps * cosf(psi), rate_dps};
    rotate(g, w_inner, false, gyr_dps);
}

float sim_turn_duration_s(float angle_rad, float rate_dps) {
    return rate_dps != 0.0f ? 2.0f * angle_rad / (fabsf(rate_dps) * DEG_TO_RAD) : 0.0f;
}

/* A turn t_s into it: the orientation and body rate of the sin² rate profile (sim_motion.h).
 * Angle φ(t) = ω_peak (t/2 − T/(4π) sin(2π t/T)), rate φ'(t) = ω_peak sin²(π t/T). Returns false
 * once the turn is over. */
static bool turn_at(const sim_motion_config_t *m, float t_s, float q[4], float gyr_dps[3]) {
    const float peak_dps = fabsf(m->rate_dps), duration_s = sim_turn_duration_s(m->turn_rad, m->rate_dps);
    if (m->turn_rad <= 0.0f || t_s >= duration_s) return false;
    const float x = PI_F * t_s / duration_s, s = sinf(x);
    const float angle = peak_dps * DEG_TO_RAD * (t_s / 2 - duration_s / (4 * PI_F) * sinf(2 * x));
    float rel[4];
    axis_angle(m->turn_axis[0], m->turn_axis[1], m->turn_axis[2], angle, rel);
    qmul(m->turn_from_wxyz, rel, q);
    for (int k = 0; k < 3; k++) gyr_dps[k] = peak_dps * s * s * m->turn_axis[k];
    return true;
}

void sim_motion_at(const sim_motion_config_t *m, uint64_t t_us, sim_reading_t *out) {
    /* Time since the profile started, wrapped at 1000 s to keep float angles precise. */
    const uint64_t dt_us = t_us > m->t0_us ? t_us - m->t0_us : 0;
    const float t_s = (float)(dt_us % 1000000000ull) * 1e-6f;
    float q0[4], rel[4] = {1, 0, 0, 0};
    if (m->posed) {
        for (int k = 0; k < 4; k++) q0[k] = m->pose_wxyz[k];
    } else {
        base_quat(q0);
    }
    for (int k = 0; k < 3; k++) out->gyr_dps[k] = 0.0f;
    if (m->profile == SIM_TUMBLE) {
        tumble(q0, m->rate_dps, t_s, out->quat_wxyz, out->gyr_dps);
    } else if (m->profile == SIM_TURN && turn_at(m, t_s, out->quat_wxyz, out->gyr_dps)) {
        /* turning; once over, it holds the pose (below) */
    } else {
        if (m->profile == SIM_SPIN_Z) {
            axis_angle(0, 0, 1, fmodf(m->rate_dps * t_s, 360.0f) * DEG_TO_RAD, rel);
            out->gyr_dps[2] = m->rate_dps;
        } else if (m->profile == SIM_ROCK_X) {
            const float w = 2 * PI_F * ROCK_HZ;
            const float amp = m->rate_dps * DEG_TO_RAD / w; /* rad */
            axis_angle(1, 0, 0, amp * sinf(w * t_s), rel);
            out->gyr_dps[0] = m->rate_dps * cosf(w * t_s);
        }
        qmul(q0, rel, out->quat_wxyz);
    }
    rotate(out->quat_wxyz, up_nwu, true, out->acc_g);
    rotate(out->quat_wxyz, b_nwu_gauss, true, out->mag_gauss);
    if (m->profile == SIM_TAP && dt_us < SIM_TAP_US) {
        const float s = sinf(PI_F * (float)dt_us / (float)SIM_TAP_US);
        out->acc_g[0] += m->rate_dps * s * s; /* the knock, on top of gravity */
    }
}

bool sim_pose_ok(const float q[4]) {
    float n2 = 0;
    for (int k = 0; k < 4; k++) {
        if (!isfinite(q[k])) return false;
        n2 += q[k] * q[k];
    }
    return n2 >= 0.99f * 0.99f && n2 <= 1.01f * 1.01f;
}

/* Hold the orientation the module has now as the pose. */
static void hold_current(sim_motion_config_t *m, uint64_t now_us) {
    sim_reading_t r;
    sim_motion_at(m, now_us, &r);
    for (int k = 0; k < 4; k++) m->pose_wxyz[k] = r.quat_wxyz[k];
    m->posed = true;
    m->turn_rad = 0.0f;
}

void sim_motion_set_pose(sim_motion_config_t *m, const float q[4], uint64_t now_us) {
    const float n = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    float to[4];
    for (int k = 0; k < 4; k++) to[k] = q[k] / n;
    if (m->profile == SIM_TURN && m->rate_dps != 0.0f) {
        hold_current(m, now_us); /* the turn starts where the module is, mid-turn or not */
        const float *from = m->pose_wxyz;
        const float from_conj[4] = {from[0], -from[1], -from[2], -from[3]};
        float rel[4];
        qmul(from_conj, to, rel); /* body-frame rotation from → to */
        if (rel[0] < 0)
            for (int k = 0; k < 4; k++) rel[k] = -rel[k]; /* the shorter way round */
        const float s = sqrtf(rel[1] * rel[1] + rel[2] * rel[2] + rel[3] * rel[3]);
        for (int k = 0; k < 4; k++) m->turn_from_wxyz[k] = from[k];
        m->turn_rad = s > 1e-6f ? 2.0f * atan2f(s, rel[0]) : 0.0f;
        for (int k = 0; k < 3; k++) m->turn_axis[k] = s > 1e-6f ? rel[k + 1] / s : 0.0f;
    } else {
        m->profile = SIM_STILL;
        m->rate_dps = 0.0f;
        m->turn_rad = 0.0f;
    }
    for (int k = 0; k < 4; k++) m->pose_wxyz[k] = to[k];
    m->posed = true;
    m->t0_us = now_us;
}

void sim_motion_start(sim_motion_config_t *m, uint8_t profile, float rate_dps, uint64_t now_us) {
    if (m->profile == SIM_TURN) hold_current(m, now_us);
    m->profile = profile;
    m->rate_dps = rate_dps;
    m->turn_rad = 0.0f;
    m->t0_us = now_us; /* from the pose in force */
}
