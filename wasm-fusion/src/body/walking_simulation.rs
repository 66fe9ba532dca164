//! Synthetic walking recorded by one foot module, with known gait events (test support and the
//! `body_accuracy` figures).
//!
//! The foot is a rigid segment (heel to toe, `foot_length_m`) moved by a kinematic model of the
//! gait cycle in the sagittal plane, plus small out-of-plane roll and yaw in swing:
//!
//! * heel strike (HS): the heel touches the ground; the foot's pitch (toes up positive) reached
//!   its maximum `hs_lead_s` earlier, in terminal swing, as in real gait;
//! * HS → foot flat (FF): the foot rotates down about the heel;
//! * FF → heel off (HO): flat and still;
//! * HO → toe off (TO): it rotates about the toe, faster and faster (push-off);
//! * TO → HS (swing): the pitch passes its minimum `to_lag_s` after TO, rises through mid-swing
//!   to its maximum, and the heel travels one stride length along a smooth path.
//!
//! The module sits on the instep at any orientation. Gyroscope = angular velocity in the sensor
//! frame; accelerometer = specific force (the module's linear acceleration plus gravity
//! reaction) plus the heel-strike impact, a damped 30 Hz oscillation of 2.5 g; both with white
//! noise, a constant bias, stride-to-stride variability and a random phase of the sampling clock.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};

use super::limb_simulation::{push_noisy, random_rotation, GRAVITY_M_S2};
use crate::orientation::Orientation;
use crate::seeded_rng::SplitMix64;

/// Walking speed classes with typical temporal parameters (stride time and stance share from
/// the gait literature for healthy adults, e.g. J. Perry, *Gait Analysis*, 1992).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WalkingSpeed {
    Slow,
    Normal,
    Fast,
}

#[derive(Clone, Copy, Debug)]
pub struct WalkSimSettings {
    pub rate_hz: f64,
    pub speed: WalkingSpeed,
    pub strides: usize,
    /// Still standing before and after, s.
    pub standing_s: f64,
    pub seed: u64,
    /// Random mounting of the module on the foot (false: sensor axes = foot axes x forward, z up).
    pub random_mounting: bool,
    pub gyr_noise_rad_s: f64,
    pub acc_noise_m_s2: f64,
    pub gyr_bias_rad_s: f64,
    pub acc_bias_m_s2: f64,
    /// Peak of the heel-strike impact, m/s².
    pub impact_m_s2: f64,
}

impl WalkSimSettings {
    pub fn new(rate_hz: f64, speed: WalkingSpeed, seed: u64) -> Self {
        Self {
            rate_hz,
            speed,
            strides: 20,
            standing_s: 3.0,
            seed,
            random_mounting: true,
            gyr_noise_rad_s: 0.005,
            acc_noise_m_s2: 0.05,
            gyr_bias_rad_s: 0.0175,
            acc_bias_m_s2: 0.1,
            impact_m_s2: 25.0,
        }
    }
}

/// The true events of one gait cycle, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueStride {
    pub heel_strike_s: f64,
    pub foot_flat_s: f64,
    pub heel_off_s: f64,
    pub toe_off_s: f64,
    /// The next heel strike (end of the stride).
    pub next_heel_strike_s: f64,
    /// Foot pitch (toes up positive) at heel strike and toe off, degrees.
    pub pitch_heel_strike_deg: f64,
    pub pitch_toe_off_deg: f64,
}

impl TrueStride {
    pub fn stride_time(&self) -> f64 {
        self.next_heel_strike_s - self.heel_strike_s
    }
}

pub struct SimulatedWalk {
    pub t_s: Vec<f64>,
    pub acc_m_s2: Vec<f32>,
    pub gyr_rad_s: Vec<f32>,
    /// Complete strides (heel strike to heel strike).
    pub strides: Vec<TrueStride>,
    /// Every true heel strike and toe off, including the first toe off and the last heel strike.
    pub heel_strikes_s: Vec<f64>,
    pub toe_offs_s: Vec<f64>,
    /// `v_sensor = segment_to_sensor ⊗ v_foot` (foot frame: x forward, y left, z up).
    pub foot_to_sensor: Orientation,
}

impl SimulatedWalk {
    /// The recording as the CSV that `npm run gait` reads.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut out = String::from("t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
        for (i, t) in self.t_s.iter().enumerate() {
            let a = &self.acc_m_s2[3 * i..3 * i + 3];
            let g = &self.gyr_rad_s[3 * i..3 * i + 3];
            let _ = writeln!(out, "{t:.6},{},{},{},{},{},{}", a[0], a[1], a[2], g[0], g[1], g[2]);
        }
        out
    }
}

/// One gait cycle's parameters (with stride-to-stride variability), times relative to HS.
#[derive(Clone, Copy, Debug)]
struct Cycle {
    stride_s: f64,
    flat_s: f64,
    heel_off_s: f64,
    toe_off_s: f64,
    length_m: f64,
    pitch_max_rad: f64,
    /// Pitch at toe off (negative: toes down).
    pitch_to_rad: f64,
}

const FOOT_LENGTH_M: f64 = 0.26;
/// Sensor on the instep, in the foot frame from the heel, m.
const SENSOR_ON_FOOT_M: [f64; 3] = [0.12, 0.0, 0.06];
/// Pitch maximum before heel strike, and pitch minimum after toe off, s.
const HS_LEAD_S: f64 = 0.02;
const TO_LAG_S: f64 = 0.04;
const IMPACT_TAU_S: f64 = 0.012;
const IMPACT_HZ: f64 = 30.0;

fn cycle(speed: WalkingSpeed, rng: &mut SplitMix64) -> Cycle {
    // (stride s, stance share, pitch at HS deg, pitch at TO deg, stride length m)
    let (t, stance, hs, to, len) = match speed {
        WalkingSpeed::Slow => (1.25, 0.64, 15.0, -50.0, 1.0),
        WalkingSpeed::Normal => (1.08, 0.61, 20.0, -60.0, 1.35),
        WalkingSpeed::Fast => (0.92, 0.58, 25.0, -68.0, 1.7),
    };
    let stride_s = t * (1.0 + 0.03 * rng.normal());
    let stance = stance + 0.01 * rng.normal();
    Cycle {
        stride_s,
        flat_s: 0.09 * stride_s,
        heel_off_s: (stance - 0.24) * stride_s,
        toe_off_s: stance * stride_s,
        length_m: len * (1.0 + 0.03 * rng.normal()),
        pitch_max_rad: (hs + 2.0 * rng.normal()).to_radians(),
        pitch_to_rad: (to + 3.0 * rng.normal()).to_radians(),
    }
}

/// Raised-cosine step from 0 to 1 with zero slope at both ends.
fn ease(u: f64) -> f64 {
    0.5 * (1.0 - (PI * u.clamp(0.0, 1.0)).cos())
}

/// Cubic Hermite between (p0, v0) and (p1, v1) over `d` seconds, at time `s` into it.
fn hermite(p0: f64, v0: f64, p1: f64, v1: f64, d: f64, s: f64) -> f64 {
    let u = (s / d).clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * p0 + (u3 - 2.0 * u2 + u) * d * v0 + (-2.0 * u3 + 3.0 * u2) * p1 + (u3 - u2) * d * v1
}

/// The foot's state at one time: pitch (rad), heel position (forward, up; m), swing share for
/// the out-of-plane wobble (0 outside swing, 0…1 in swing).
struct FootPose {
    pitch_rad: f64,
    heel_m: [f64; 2],
    swing: Option<f64>,
}

/// The walk as a list of cycles; cycle k starts at `starts[k]` (its heel strike) with the heel
/// at `heel_x[k]`. Before the first heel strike the foot stands, then makes one push-off and
/// swing (the first step).
struct Walk {
    cycles: Vec<Cycle>,
    starts_s: Vec<f64>,
    heel_x_m: Vec<f64>,
    /// The first push-off: heel off and toe off, s.
    first_heel_off_s: f64,
    first_toe_off_s: f64,
}

impl Walk {
    fn pitch_push_off(c_to_rad: f64, s: f64, d: f64) -> f64 {
        // Toes-down rate grows to its largest at toe off: θ = θ_TO (1 − cos(π u / 2)).
        c_to_rad * (1.0 - (0.5 * PI * (s / d).clamp(0.0, 1.0)).cos())
    }

    /// Pose during swing from a toe off (pitch `to`, push-off duration `d_push`) at `t_to` with
    /// the toe at `toe_x`, to the heel strike at `t_hs` with the heel at `heel_x`.
    #[allow(clippy::too_many_arguments)]
    fn swing_pose(t: f64, t_to: f64, d_push: f64, to: f64, toe_x: f64, t_hs: f64, heel_x: f64, pitch_max: f64, flat_after_s: f64) -> FootPose {
        let rate_to = to * 0.5 * PI / d_push; // rad/s (negative)
        let pitch_min = to + rate_to * TO_LAG_S * 2.0 / PI;
        let t_min = t_to + TO_LAG_S;
        let t_max = t_hs - HS_LEAD_S;
        let pitch = if t < t_min {
            // The toes-down rate decays to zero: r(s) = r_TO cos(π s / 2 / lag).
            to + rate_to * TO_LAG_S * 2.0 / PI * (0.5 * PI * (t - t_to) / TO_LAG_S).sin()
        } else if t < t_max {
            pitch_min + (pitch_max - pitch_min) * ease((t - t_min) / (t_max - t_min))
        } else {
            // From the maximum down to flat, over the lead and the loading response.
            pitch_max * (1.0 - ease((t - t_max) / (HS_LEAD_S + flat_after_s)))
        };
        // Heel: from its place at toe off (moving as the foot turns about the toe) to the strike.
        let heel_to = [toe_x - FOOT_LENGTH_M * to.cos(), -FOOT_LENGTH_M * to.sin()];
        let v_to = [FOOT_LENGTH_M * rate_to * to.sin(), -FOOT_LENGTH_M * rate_to * to.cos()];
        let d = t_hs - t_to;
        let s = t - t_to;
        let clearance = 0.03 * (PI * s / d).sin().powi(2);
        let heel = [hermite(heel_to[0], v_to[0], heel_x, 0.0, d, s), hermite(heel_to[1], v_to[1], 0.0, 0.0, d, s) + clearance];
        FootPose { pitch_rad: pitch, heel_m: heel, swing: Some(s / d) }
    }

    fn pose(&self, t: f64) -> FootPose {
        let n = self.cycles.len();
        let first_hs = self.starts_s[0];
        if t < first_hs {
            let (ho, to) = (self.first_heel_off_s, self.first_toe_off_s);
            let c0 = &self.cycles[0];
            let toe_x = self.heel_x_m[0] - c0.length_m + FOOT_LENGTH_M;
            if t < ho {
                return FootPose { pitch_rad: 0.0, heel_m: [toe_x - FOOT_LENGTH_M, 0.0], swing: None };
            }
            let to_pitch = c0.pitch_to_rad;
            if t < to {
                let p = Self::pitch_push_off(to_pitch, t - ho, to - ho);
                return FootPose { pitch_rad: p, heel_m: [toe_x - FOOT_LENGTH_M * p.cos(), -FOOT_LENGTH_M * p.sin()], swing: None };
            }
            return Self::swing_pose(t, to, to - ho, to_pitch, toe_x, first_hs, self.heel_x_m[0], c0.pitch_max_rad, c0.flat_s);
        }
        let k = self.starts_s.partition_point(|&s| s <= t) - 1;
        let c = &self.cycles[k];
        let s = t - self.starts_s[k];
        let heel_x = self.heel_x_m[k];
        let last = k + 1 >= n;
        if s < c.flat_s || last && s < c.flat_s {
            // Loading response: about the heel, the pitch continuing from its maximum.
            let p = c.pitch_max_rad * (1.0 - ease((s + HS_LEAD_S) / (HS_LEAD_S + c.flat_s)));
            return FootPose { pitch_rad: p, heel_m: [heel_x, 0.0], swing: None };
        }
        if last || s < c.heel_off_s {
            return FootPose { pitch_rad: 0.0, heel_m: [heel_x, 0.0], swing: None };
        }
        let toe_x = heel_x + FOOT_LENGTH_M;
        let next = &self.cycles[k + 1];
        if s < c.toe_off_s {
            let p = Self::pitch_push_off(next.pitch_to_rad, s - c.heel_off_s, c.toe_off_s - c.heel_off_s);
            return FootPose { pitch_rad: p, heel_m: [toe_x - FOOT_LENGTH_M * p.cos(), -FOOT_LENGTH_M * p.sin()], swing: None };
        }
        let t0 = self.starts_s[k];
        Self::swing_pose(
            t,
            t0 + c.toe_off_s,
            c.toe_off_s - c.heel_off_s,
            next.pitch_to_rad,
            toe_x,
            self.starts_s[k + 1],
            self.heel_x_m[k + 1],
            next.pitch_max_rad,
            next.flat_s,
        )
    }
}

/// Simulate one walk.
pub fn simulate_walk(s: &WalkSimSettings) -> SimulatedWalk {
    let mut rng = SplitMix64::new(s.seed);
    let heading = rng.range(-PI, PI);
    let foot_to_sensor = if s.random_mounting { random_rotation(&mut rng) } else { Orientation::identity() };
    // Cycle k's pitch at toe off belongs to the push-off *ending* cycle k−1's stance, so each
    // cycle carries the toe-off pitch of the push-off that precedes its heel strike.
    let cycles: Vec<Cycle> = (0..s.strides + 1).map(|_| cycle(s.speed, &mut rng)).collect();
    let c0 = cycles[0];
    let first_ho = s.standing_s;
    let push_s = c0.toe_off_s - c0.heel_off_s;
    let first_to = first_ho + push_s;
    let first_swing_s = c0.stride_s - c0.toe_off_s;
    let mut starts_s = vec![first_to + first_swing_s];
    let mut heel_x_m = vec![0.0];
    for k in 1..cycles.len() {
        starts_s.push(starts_s[k - 1] + cycles[k - 1].stride_s);
        heel_x_m.push(heel_x_m[k - 1] + cycles[k].length_m);
    }
    let walk = Walk { cycles: cycles.clone(), starts_s: starts_s.clone(), heel_x_m, first_heel_off_s: first_ho, first_toe_off_s: first_to };
    let end_s = starts_s[cycles.len() - 1] + cycles[cycles.len() - 1].flat_s + s.standing_s;

    let gyr_bias = Vector3::from_fn(|_, _| rng.range(-1.0, 1.0) * s.gyr_bias_rad_s);
    let acc_bias = Vector3::from_fn(|_, _| rng.range(-1.0, 1.0) * s.acc_bias_m_s2);
    let sensor_on_foot = Vector3::from(SENSOR_ON_FOOT_M);
    let walk_dir = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading);
    let pose = |t: f64| {
        let f = walk.pose(t);
        let (roll, yaw) = match f.swing {
            Some(u) => (4f64.to_radians() * (2.0 * PI * u).sin(), 3f64.to_radians() * (PI * u).sin().powi(2)),
            None => (0.0, 0.0),
        };
        let foot = walk_dir
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -f.pitch_rad)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll);
        let heel = walk_dir * Vector3::new(f.heel_m[0], 0.0, f.heel_m[1]);
        (foot, heel + foot * sensor_on_foot)
    };

    let mut strides = Vec::new();
    let pitch_at = |t: f64| walk.pose(t).pitch_rad.to_degrees();
    for k in 0..cycles.len() - 1 {
        let hs = starts_s[k];
        let c = &cycles[k];
        strides.push(TrueStride {
            heel_strike_s: hs,
            foot_flat_s: hs + c.flat_s,
            heel_off_s: hs + c.heel_off_s,
            toe_off_s: hs + c.toe_off_s,
            next_heel_strike_s: starts_s[k + 1],
            pitch_heel_strike_deg: pitch_at(hs),
            pitch_toe_off_deg: pitch_at(hs + c.toe_off_s),
        });
    }
    let mut toe_offs_s = vec![first_to];
    toe_offs_s.extend(strides.iter().map(|s| s.toe_off_s));

    let dt = 1.0 / s.rate_hz;
    let t0 = rng.uniform() * dt;
    let n = ((end_s - t0) / dt) as usize;
    let mut out = SimulatedWalk {
        t_s: Vec::with_capacity(n),
        acc_m_s2: Vec::with_capacity(3 * n),
        gyr_rad_s: Vec::with_capacity(3 * n),
        strides,
        heel_strikes_s: starts_s.clone(),
        toe_offs_s,
        foot_to_sensor,
    };
    let h = 1e-4;
    for i in 0..n {
        let t = t0 + i as f64 * dt;
        let (q_minus, p_minus) = pose(t - h);
        let (q_foot, p) = pose(t);
        let (q_plus, p_plus) = pose(t + h);
        let q_sensor = q_foot * foot_to_sensor.inverse();
        let w_foot = (q_minus.inverse() * q_plus).scaled_axis() / (2.0 * h);
        let mut acc_earth = (p_plus - 2.0 * p + p_minus) / (h * h) + Vector3::z() * GRAVITY_M_S2;
        let mut w_extra = Vector3::zeros();
        // The most recent heel strike's impact: a damped oscillation along the foot's vertical
        // (and a little backwards), and a smaller one about its lateral axis.
        let k = starts_s.partition_point(|&hs| hs <= t);
        if k > 0 {
            let tau = t - starts_s[k - 1];
            let ring = (-tau / IMPACT_TAU_S).exp() * (2.0 * PI * IMPACT_HZ * tau).sin();
            acc_earth += q_foot * Vector3::new(-0.3, 0.0, 1.0) * (s.impact_m_s2 * ring);
            w_extra = Vector3::new(0.0, 1.0, 0.0) * (1.0 * ring);
        }
        out.t_s.push(t);
        push_noisy(&mut out.gyr_rad_s, foot_to_sensor * (w_foot + w_extra) + gyr_bias, s.gyr_noise_rad_s, &mut rng);
        push_noisy(&mut out.acc_m_s2, q_sensor.inverse() * acc_earth + acc_bias, s.acc_noise_m_s2, &mut rng);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_is_continuous_and_at_rest_when_flat() {
        let sim = simulate_walk(&WalkSimSettings { random_mounting: false, gyr_noise_rad_s: 0.0, acc_noise_m_s2: 0.0, gyr_bias_rad_s: 0.0, acc_bias_m_s2: 0.0, ..WalkSimSettings::new(500.0, WalkingSpeed::Normal, 3) });
        assert_eq!(sim.strides.len(), 20);
        let g = |i: usize| Vector3::new(sim.gyr_rad_s[3 * i], sim.gyr_rad_s[3 * i + 1], sim.gyr_rad_s[3 * i + 2]).cast::<f64>();
        let a = |i: usize| Vector3::new(sim.acc_m_s2[3 * i], sim.acc_m_s2[3 * i + 1], sim.acc_m_s2[3 * i + 2]).cast::<f64>();
        for s in &sim.strides {
            // Mid foot-flat: still, measuring gravity only.
            let i = sim.t_s.partition_point(|&t| t < 0.5 * (s.foot_flat_s + s.heel_off_s));
            assert!(g(i).norm() < 1e-6 && (a(i) - Vector3::z() * GRAVITY_M_S2).norm() < 1e-3, "{} {}", g(i), a(i));
            assert!(s.heel_strike_s < s.foot_flat_s && s.foot_flat_s < s.heel_off_s && s.heel_off_s < s.toe_off_s && s.toe_off_s < s.next_heel_strike_s);
            assert!(s.pitch_heel_strike_deg > 8.0 && s.pitch_toe_off_deg < -40.0, "{s:?}");
        }
        // No jumps in the angular rate from the phase joins (impacts aside): max step per 2 ms.
        let max_step = (1..sim.t_s.len()).map(|i| (g(i) - g(i - 1)).norm()).fold(0.0, f64::max);
        assert!(max_step < 1.5, "largest gyroscope step {max_step} rad/s");
        let peak = (0..sim.t_s.len()).map(|i| g(i).y.abs()).fold(0.0, f64::max);
        assert!(peak > 5.0 && peak < 12.0, "mid-swing rate {peak} rad/s");
    }
}
