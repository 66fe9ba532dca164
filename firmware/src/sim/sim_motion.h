/* Known motion for the simulated sensor: the ideal readings of a module with a given
 * orientation history. Earth frame NWU; field B = (0.22, 0, −0.40) gauss (inclination ≈ 61°).
 *
 * Every profile starts, at t0_us, from the pose: the one set by sim_set_pose, or the default
 * base orientation (roll 10°, pitch −5°, yaw 30°: no axis trivially aligned) while none is set.
 *
 * Turns (profile SIM_TURN): while it is in force, each sim_set_pose turns the module from its
 * current orientation to the new pose about a fixed body axis (the shortest rotation, angle θ),
 * as a hand does: the rate rises and falls as |rate_dps| · sin²(π t / T), T = 2θ / |rate_dps|,
 * so the rate is continuous and the gyroscope reads the true body rate throughout; then it holds
 * the pose. A pose set during a turn starts the next turn from where the module is.
 *
 * Tap (profile SIM_TAP): a knock of the modules held together. The acceleration along the sensor x
 * axis rises and falls as peak · sin²(π t / T), T = SIM_TAP_US, peak = rate_dps read in g (signed),
 * on top of the gravity reaction; no rotation, so the gyroscope reads no rate. Then it holds the
 * pose (a sync event for wasm-fusion's sync_event.rs, started on true time like every profile). */
#ifndef SIM_SIM_MOTION_H
#define SIM_SIM_MOTION_H

#include <stdbool.h>
#include <stdint.h>

/* Tumble: spin turns per sweep of the field direction from its start to its opposite. */
#define SIM_TUMBLE_TURNS 10
/* A tap's length, µs, and the largest peak a tap command takes, g. */
#define SIM_TAP_US 30000u
#define SIM_TAP_MAX_G 16.0f

typedef struct {
    uint8_t profile;    /* enum sim_motion (protocol/messages.h) */
    float rate_dps;     /* spin rate, the peak rate of the rocking or a turn, the tumble's spin rate; a tap's peak, g */
    uint64_t t0_us;     /* when the profile started */
    bool posed;         /* pose_wxyz is set (zero-initialised config = the default base) */
    float pose_wxyz[4]; /* unit quaternion, sensor-to-NWU */
    /* SIM_TURN: the turn in progress towards pose_wxyz (turn_rad 0: none, holding the pose). */
    float turn_from_wxyz[4]; /* the orientation the turn started from */
    float turn_axis[3];      /* unit body axis of the turn */
    float turn_rad;          /* its angle, 0..π */
} sim_motion_config_t;

typedef struct {
    float acc_g[3];   /* gravity reaction in sensor axes */
    float gyr_dps[3]; /* true body rate, sensor axes: dq/dt = ½ q ⊗ (0, ω) */
    float mag_gauss[3];
    float quat_wxyz[4]; /* truth, sensor-to-NWU */
} sim_reading_t;

void sim_motion_at(const sim_motion_config_t *m, uint64_t t_us, sim_reading_t *out);

/* A pose argument: finite, with |q| within 1 % of 1. */
bool sim_pose_ok(const float quat_wxyz[4]);
/* Hold still in this pose (normalised) from now on; later profiles start from it. Under SIM_TURN
 * with a rate, turn to it from the current orientation instead (and stay in SIM_TURN). */
void sim_motion_set_pose(sim_motion_config_t *m, const float quat_wxyz[4], uint64_t now_us);
/* Start a profile (sim_set_motion) now, from the pose in force; leaving a turn in progress holds
 * the orientation the module has reached. */
void sim_motion_start(sim_motion_config_t *m, uint8_t profile, float rate_dps, uint64_t now_us);
/* A turn's duration, s: T = 2θ / |rate| (0 for no turn). */
float sim_turn_duration_s(float angle_rad, float rate_dps);

#endif
