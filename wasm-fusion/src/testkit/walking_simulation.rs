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
//!
//! A **shank** module (`segment: Segment::Shank`, [`simulate_shank_walk`]) gets the same
//! mounting, noise, bias, impact and clock model on a shank driven by its sagittal angular
//! rate over the gait cycle, built from the shape measured by Aminian et al. (J. Biomech.
//! 35:689, 2002) and Salarian et al. (IEEE TBME 51:1434, 2004): a sharp backward turn just after
//! heel strike (loading response, its minimum 20–30 ms after contact; Aminian's gyroscope heel
//! strikes lag the footswitch by ~10 ms), a slower one in mid-stance, a fast one at toe off (knee
//! flexion in pre-swing, its minimum 5–10 ms before toe off; Aminian found no significant toe-off
//! error from it), then the forward swing peaking at 4.5 / 5.5 / 6.2 rad/s (slow / normal / fast)
//! and slowing to a small backward turn before contact. Inclination (ankle ahead of the knee
//! positive) 19–25° at heel strike, −24 to −29° at toe off, least −31 to −36° just after it. The
//! thigh model (hip flexion −10…+32°) only moves the knee, so the sensor's specific force includes
//! the translation of the knee and the rotation about it (sensor 40 % down the shank, 4 cm in
//! front). The knee flexion the two imply peaks at ~43° in swing (real gait: ~60°; the model's
//! thigh flexes late): a limitation of the path of the knee, not of the shank's rotation.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};

use super::limb_simulation::{push_noisy, random_rotation};
use super::seeded_rng::SplitMix64;
use crate::body::anthropometry::{lower_limb_lengths_m, HIP_HEIGHT_PER_HEIGHT};
use crate::body::gait_events::Segment;
use crate::log::physical_units::STANDARD_GRAVITY_M_S2;
use crate::orientation::Orientation;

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
    /// The segment the module is on (foot or shank).
    pub segment: Segment,
    pub rate_hz: f64,
    pub speed: WalkingSpeed,
    pub strides: usize,
    /// Still standing before and after, s.
    pub standing_s: f64,
    pub seed: u64,
    /// Random mounting of the module on the segment (false: sensor axes = segment axes x
    /// forward, z up).
    pub random_mounting: bool,
    pub gyr_noise_rad_s: f64,
    pub acc_noise_m_s2: f64,
    pub gyr_bias_rad_s: f64,
    pub acc_bias_m_s2: f64,
    /// Peak of the heel-strike impact, m/s².
    pub impact_m_s2: f64,
    /// Foot: peak of the forefoot slap, m/s² (0: none), and its time after heel strike, s. A
    /// module on the heel counter sees it larger than the heel's contact; in real walks it comes
    /// ≈ 48 ms after contact (the model's own foot flat, by its slower loading turn, later).
    pub forefoot_slap_m_s2: f64,
    pub forefoot_slap_after_hs_s: f64,
}

impl WalkSimSettings {
    pub fn new(rate_hz: f64, speed: WalkingSpeed, seed: u64) -> Self {
        Self {
            segment: Segment::Foot,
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
            forefoot_slap_m_s2: 0.0,
            forefoot_slap_after_hs_s: 0.048,
        }
    }
}

/// The true events of one gait cycle, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueStride {
    pub heel_strike_s: f64,
    /// Foot flat and heel off (`None` for a shank: they are not modelled there).
    pub foot_flat_s: Option<f64>,
    pub heel_off_s: Option<f64>,
    pub toe_off_s: f64,
    /// The next heel strike (end of the stride).
    pub next_heel_strike_s: f64,
    /// Foot pitch (toes up positive) at heel strike and toe off, degrees; for a shank its
    /// inclination (ankle ahead of the knee positive).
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
    /// `v_sensor = segment_to_sensor ⊗ v_segment` (segment frame when standing: x forward,
    /// y left, z up).
    pub segment_to_sensor: Orientation,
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

/// One swing of the foot: from a toe off at `toe_off_s` (pitch `pitch_to_rad`, after a push-off
/// of `push_off_s`) with the toe at `toe_x_m`, to the heel strike at `heel_strike_s` with the heel
/// at `heel_x_m`; the pitch peaks at `pitch_max_rad` and is flat again `flat_after_s` after the
/// strike.
#[derive(Clone, Copy)]
struct Swing {
    toe_off_s: f64,
    push_off_s: f64,
    pitch_to_rad: f64,
    toe_x_m: f64,
    heel_strike_s: f64,
    heel_x_m: f64,
    pitch_max_rad: f64,
    flat_after_s: f64,
}

impl Swing {
    /// The pose at `t` (toe off ≤ `t` < heel strike).
    fn pose(&self, t: f64) -> FootPose {
        let Swing {
            toe_off_s: t_to,
            push_off_s: d_push,
            pitch_to_rad: to,
            toe_x_m: toe_x,
            heel_strike_s: t_hs,
            heel_x_m: heel_x,
            pitch_max_rad: pitch_max,
            flat_after_s,
        } = *self;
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
        let heel =
            [hermite(heel_to[0], v_to[0], heel_x, 0.0, d, s), hermite(heel_to[1], v_to[1], 0.0, 0.0, d, s) + clearance];
        FootPose { pitch_rad: pitch, heel_m: heel, swing: Some(s / d) }
    }
}

impl Walk {
    fn pitch_push_off(c_to_rad: f64, s: f64, d: f64) -> f64 {
        // Toes-down rate grows to its largest at toe off: θ = θ_TO (1 − cos(π u / 2)).
        c_to_rad * (1.0 - (0.5 * PI * (s / d).clamp(0.0, 1.0)).cos())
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
                return FootPose {
                    pitch_rad: p,
                    heel_m: [toe_x - FOOT_LENGTH_M * p.cos(), -FOOT_LENGTH_M * p.sin()],
                    swing: None,
                };
            }
            let swing = Swing {
                toe_off_s: to,
                push_off_s: to - ho,
                pitch_to_rad: to_pitch,
                toe_x_m: toe_x,
                heel_strike_s: first_hs,
                heel_x_m: self.heel_x_m[0],
                pitch_max_rad: c0.pitch_max_rad,
                flat_after_s: c0.flat_s,
            };
            return swing.pose(t);
        }
        let k = self.starts_s.partition_point(|&s| s <= t) - 1;
        let c = &self.cycles[k];
        let s = t - self.starts_s[k];
        let heel_x = self.heel_x_m[k];
        let last = k + 1 >= n;
        if s < c.flat_s {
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
            return FootPose {
                pitch_rad: p,
                heel_m: [toe_x - FOOT_LENGTH_M * p.cos(), -FOOT_LENGTH_M * p.sin()],
                swing: None,
            };
        }
        let t0 = self.starts_s[k];
        let swing = Swing {
            toe_off_s: t0 + c.toe_off_s,
            push_off_s: c.toe_off_s - c.heel_off_s,
            pitch_to_rad: next.pitch_to_rad,
            toe_x_m: toe_x,
            heel_strike_s: self.starts_s[k + 1],
            heel_x_m: self.heel_x_m[k + 1],
            pitch_max_rad: next.pitch_max_rad,
            flat_after_s: next.flat_s,
        };
        swing.pose(t)
    }
}

/// Simulate one walk of the module's segment.
pub fn simulate_walk(s: &WalkSimSettings) -> SimulatedWalk {
    match s.segment {
        Segment::Foot => simulate_foot_walk(s),
        Segment::Shank => simulate_shank_walk(s),
    }
}

fn simulate_foot_walk(s: &WalkSimSettings) -> SimulatedWalk {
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
    let walk = Walk {
        cycles: cycles.clone(),
        starts_s: starts_s.clone(),
        heel_x_m,
        first_heel_off_s: first_ho,
        first_toe_off_s: first_to,
    };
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
            foot_flat_s: Some(hs + c.flat_s),
            heel_off_s: Some(hs + c.heel_off_s),
            toe_off_s: hs + c.toe_off_s,
            next_heel_strike_s: starts_s[k + 1],
            pitch_heel_strike_deg: pitch_at(hs),
            pitch_toe_off_deg: pitch_at(hs + c.toe_off_s),
        });
    }
    let mut toe_offs_s = vec![first_to];
    toe_offs_s.extend(strides.iter().map(|s| s.toe_off_s));

    let slaps_s: Vec<f64> = starts_s.iter().map(|hs| hs + s.forefoot_slap_after_hs_s).collect();
    let (t_s, acc_m_s2, gyr_rad_s) =
        sample_rigid_segment(s, pose, foot_to_sensor, (&starts_s, &slaps_s), end_s, (gyr_bias, acc_bias), &mut rng);
    SimulatedWalk {
        t_s,
        acc_m_s2,
        gyr_rad_s,
        strides,
        heel_strikes_s: starts_s,
        toe_offs_s,
        segment_to_sensor: foot_to_sensor,
    }
}

/// The module's readings of a rigid segment that moves as `pose(t)` (segment-to-earth
/// orientation and the sensor's position, m), from a random sampling phase until `end_s`:
/// angular rate and specific force by central differences, plus each heel strike's impact (a
/// damped oscillation along the segment's vertical and a little backwards, and a smaller one
/// about its lateral axis: the foot's, which reaches the shank through the ankle), each forefoot
/// slap's (the same ring, a little forwards), bias and noise.
fn sample_rigid_segment(
    s: &WalkSimSettings,
    pose: impl Fn(f64) -> (Orientation, Vector3<f64>),
    segment_to_sensor: Orientation,
    (heel_strikes_s, slaps_s): (&[f64], &[f64]),
    end_s: f64,
    (gyr_bias, acc_bias): (Vector3<f64>, Vector3<f64>),
    rng: &mut SplitMix64,
) -> (Vec<f64>, Vec<f32>, Vec<f32>) {
    let dt = 1.0 / s.rate_hz;
    let t0 = rng.uniform() * dt;
    let n = ((end_s - t0) / dt) as usize;
    let (mut t_s, mut acc_m_s2, mut gyr_rad_s) =
        (Vec::with_capacity(n), Vec::with_capacity(3 * n), Vec::with_capacity(3 * n));
    let h = 1e-4;
    for i in 0..n {
        let t = t0 + i as f64 * dt;
        let (q_minus, p_minus) = pose(t - h);
        let (q_segment, p) = pose(t);
        let (q_plus, p_plus) = pose(t + h);
        let q_sensor = q_segment * segment_to_sensor.inverse();
        let w_segment = (q_minus.inverse() * q_plus).scaled_axis() / (2.0 * h);
        let mut acc_earth = (p_plus - 2.0 * p + p_minus) / (h * h) + Vector3::z() * STANDARD_GRAVITY_M_S2;
        let mut w_extra = Vector3::zeros();
        let k = heel_strikes_s.partition_point(|&hs| hs <= t);
        if k > 0 {
            let tau = t - heel_strikes_s[k - 1];
            let ring = (-tau / IMPACT_TAU_S).exp() * (2.0 * PI * IMPACT_HZ * tau).sin();
            acc_earth += q_segment * Vector3::new(-0.3, 0.0, 1.0) * (s.impact_m_s2 * ring);
            w_extra = Vector3::new(0.0, 1.0, 0.0) * (1.0 * ring);
        }
        let k = slaps_s.partition_point(|&ff| ff <= t);
        if k > 0 {
            let tau = t - slaps_s[k - 1];
            let ring = (-tau / IMPACT_TAU_S).exp() * (2.0 * PI * IMPACT_HZ * tau).sin();
            acc_earth += q_segment * Vector3::new(0.3, 0.0, 1.0) * (s.forefoot_slap_m_s2 * ring);
        }
        t_s.push(t);
        push_noisy(&mut gyr_rad_s, segment_to_sensor * (w_segment + w_extra) + gyr_bias, s.gyr_noise_rad_s, rng);
        push_noisy(&mut acc_m_s2, q_sensor.inverse() * acc_earth + acc_bias, s.acc_noise_m_s2, rng);
    }
    (t_s, acc_m_s2, gyr_rad_s)
}

/// One lobe of a segment's angular rate over the gait cycle: a raised cosine from
/// `centre − before` to `centre + after` (phase, 0 = heel strike, period 1), peak `height`
/// rad/s at the nominal stride time. Smooth (zero slope at both ends and at the peak).
#[derive(Clone, Copy, Debug)]
struct RateLobe {
    centre: f64,
    before: f64,
    after: f64,
    height_rad_s: f64,
}

impl RateLobe {
    #[cfg(test)]
    fn value(&self, x: f64) -> f64 {
        if x <= -self.before || x >= self.after {
            return 0.0;
        }
        let w = if x < 0.0 { self.before } else { self.after };
        0.5 * self.height_rad_s * (1.0 + (PI * x / w).cos())
    }

    /// ∫ value from −∞ to x (phase × rad/s).
    fn integral_to(&self, x: f64) -> f64 {
        let (b, a, h) = (self.before, self.after, 0.5 * self.height_rad_s);
        if x <= -b {
            0.0
        } else if x < 0.0 {
            h * (x + b + b / PI * (PI * x / b).sin())
        } else if x < a {
            h * (b + x + a / PI * (PI * x / a).sin())
        } else {
            h * (a + b)
        }
    }

    fn area(&self) -> f64 {
        0.5 * self.height_rad_s * (self.before + self.after)
    }
}

/// A periodic sagittal angle made of rate lobes: `angle(φ) = angle(0) + T ∫₀^φ Σ lobes`, the
/// negative lobes scaled so that one cycle turns back to where it started.
#[derive(Clone, Debug)]
struct LobeProfile {
    lobes: Vec<RateLobe>,
    at_heel_strike_rad: f64,
    nominal_stride_s: f64,
}

impl LobeProfile {
    fn new(mut lobes: Vec<RateLobe>, at_heel_strike_deg: f64, nominal_stride_s: f64) -> Self {
        let positive: f64 = lobes.iter().map(RateLobe::area).filter(|a| *a > 0.0).sum();
        let negative: f64 = -lobes.iter().map(RateLobe::area).filter(|a| *a < 0.0).sum::<f64>();
        for l in lobes.iter_mut().filter(|l| l.height_rad_s < 0.0) {
            l.height_rad_s *= positive / negative;
        }
        Self { lobes, at_heel_strike_rad: at_heel_strike_deg.to_radians(), nominal_stride_s }
    }

    /// Rate at phase `phi` (any real; period 1), rad per unit of phase (the tests check the
    /// angle's derivative against it).
    #[cfg(test)]
    fn rate_per_phase(&self, phi: f64) -> f64 {
        let p = phi.rem_euclid(1.0);
        self.lobes.iter().map(|l| (-1..=1).map(|m| l.value(p - l.centre - m as f64)).sum::<f64>()).sum::<f64>()
            * self.nominal_stride_s
    }

    fn angle_rad(&self, phi: f64) -> f64 {
        let p = phi.rem_euclid(1.0);
        let turn: f64 = self
            .lobes
            .iter()
            .map(|l| {
                (-1..=1)
                    .map(|m| l.integral_to(p - l.centre - m as f64) - l.integral_to(-l.centre - m as f64))
                    .sum::<f64>()
            })
            .sum();
        self.at_heel_strike_rad + turn * self.nominal_stride_s
    }
}

/// Shank and thigh models for one speed: stance share, shank and thigh angle profiles, stride
/// length (m).
fn shank_gait(speed: WalkingSpeed) -> (f64, LobeProfile, LobeProfile, f64) {
    // (stride s, stance share, swing peak rad/s, shank inclination at HS deg, stride length m)
    let (t, stance, peak, hs_deg, length) = match speed {
        WalkingSpeed::Slow => (1.25, 0.64, 4.5, 19.0, 1.0),
        WalkingSpeed::Normal => (1.08, 0.61, 5.5, 22.0, 1.35),
        WalkingSpeed::Fast => (0.92, 0.58, 6.2, 25.0, 1.7),
    };
    let swing = 1.0 - stance;
    let k = peak / 5.5;
    let lobe =
        |centre: f64, before: f64, after: f64, height_rad_s: f64| RateLobe { centre, before, after, height_rad_s };
    // Heights of the backward (negative) lobes are relative: they are scaled to turn the shank
    // back by as much as the swing turns it forward.
    let shank = LobeProfile::new(
        vec![
            // Terminal swing: the forward swing slows and turns slightly back before contact.
            lobe(-0.03, 0.06, 0.04, -0.8 * k),
            // Loading response: the fastest backward turn, starting at contact.
            lobe(0.022, 0.02, 0.08, -2.4 * k),
            // Mid-stance: the shank rolls over the foot.
            lobe(0.3, 0.25, 0.22, -1.4 * k),
            // Pre-swing: knee flexion, fastest at toe off.
            lobe(stance - 0.005, 0.16, 0.08, -2.6 * k),
            // Swing: the ankle swings forward (two lobes: a fuller shape than one raised cosine).
            lobe(stance + 0.6 * swing, 0.2, 0.14, 0.8 * peak),
            lobe(stance + 0.6 * swing, 0.24, 0.2, 0.2 * peak),
        ],
        hs_deg,
        t,
    );
    // The thigh (hip flexion, for the knee's path): extends through stance to −8…−11°, flexes in
    // early swing to about 32° and settles to 30° at contact.
    let thigh = LobeProfile::new(
        vec![
            lobe(0.27, 0.27, 0.27, -2.4 * k),
            lobe(stance + 0.2 * swing, 0.1, 0.25, 4.0 * k),
            lobe(0.95, 0.06, 0.05, -0.8 * k),
        ],
        30.0,
        t,
    );
    (stance, shank, thigh, length)
}

/// Phase of the walk at time t: cycle j spans `[starts[j], starts[j+1])`; its phase rate is
/// blended between neighbouring strides (cubic Hermite) so the rates stay continuous.
struct PhaseClock {
    starts_s: Vec<f64>,
}

impl PhaseClock {
    fn rate_at_knot(&self, j: usize) -> f64 {
        let d = |i: usize| self.starts_s[i + 1] - self.starts_s[i];
        let last = self.starts_s.len() - 2;
        match j {
            0 => 1.0 / d(0),
            j if j > last => 1.0 / d(last),
            j => 2.0 / (d(j - 1) + d(j)),
        }
    }

    fn phase(&self, t: f64) -> f64 {
        let last = self.starts_s.len() - 2;
        let j = self.starts_s.partition_point(|&s| s <= t).saturating_sub(1).min(last);
        let d = self.starts_s[j + 1] - self.starts_s[j];
        j as f64 + hermite(0.0, self.rate_at_knot(j), 1.0, self.rate_at_knot(j + 1), d, t - self.starts_s[j])
    }

    /// The time of phase `phi` (bisection; the phase increases monotonically).
    fn time_of(&self, phi: f64) -> f64 {
        let j = (phi.floor() as usize).min(self.starts_s.len() - 2);
        let (mut lo, mut hi) = (self.starts_s[j], self.starts_s[j + 1]);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.phase(mid) < phi {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// Sensor on the shank, in the shank frame from the knee (x anterior, y left, z up), m: on the
/// tibia, 40 % down, 4 cm in front of the axis.
const SENSOR_BELOW_KNEE_PER_SHANK: f64 = 0.4;
const SENSOR_ANTERIOR_M: f64 = 0.04;
/// Start and end of walking: the angles ramp in and out over this long, s.
const RAMP_S: f64 = 0.5;
/// Walking starts and ends at this phase of the cycle (mid-stance, shank near upright).
const START_PHASE: f64 = 0.3;

/// Simulate one walk recorded by a shank module (see the module documentation).
pub fn simulate_shank_walk(s: &WalkSimSettings) -> SimulatedWalk {
    let mut rng = SplitMix64::new(s.seed);
    let heading = rng.range(-PI, PI);
    let shank_to_sensor = if s.random_mounting { random_rotation(&mut rng) } else { Orientation::identity() };
    let (stance, shank, thigh, stride_length_m) = shank_gait(s.speed);
    let nominal_s = shank.nominal_stride_s;
    // Cycle 0 is the one walking starts in (mid-stance); heel strikes 1 … strides + 1 bound the
    // true strides; walking ends in the stance after the last.
    let n_cycles = s.strides + 2;
    let durations: Vec<f64> = (0..n_cycles + 1).map(|_| nominal_s * (1.0 + 0.03 * rng.normal())).collect();
    let mut starts_s = vec![s.standing_s - START_PHASE * durations[0]];
    for d in &durations {
        starts_s.push(starts_s[starts_s.len() - 1] + d);
    }
    let clock = PhaseClock { starts_s: starts_s.clone() };
    let walk_start_s = s.standing_s;
    let walk_end_s = clock.time_of((n_cycles - 1) as f64 + START_PHASE);
    let end_s = walk_end_s + RAMP_S + s.standing_s;
    // Envelope of the walking movement and its integral (for the hip's forward progression).
    let envelope = |t: f64| -> (f64, f64) {
        let up = |x: f64| {
            if x <= 0.0 {
                0.0
            } else if x >= RAMP_S {
                x - 0.5 * RAMP_S
            } else {
                0.5 * (x - RAMP_S / PI * (PI * x / RAMP_S).sin())
            }
        };
        (ease((t - walk_start_s) / RAMP_S) - ease((t - walk_end_s) / RAMP_S), up(t - walk_start_s) - up(t - walk_end_s))
    };
    let [thigh_m, shank_m, _] = lower_limb_lengths_m(1.75);
    let hip_height_m = HIP_HEIGHT_PER_HEIGHT * 1.75;
    let speed_m_s = stride_length_m / nominal_s;
    let walk_dir = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading);
    let sensor_on_shank = Vector3::new(SENSOR_ANTERIOR_M, 0.0, -SENSOR_BELOW_KNEE_PER_SHANK * shank_m);
    // Shank orientation (shank frame to earth) and sensor position at time t.
    let pose = |t: f64| {
        let (e, travelled) = envelope(t);
        let phi = clock.phase(t);
        let tilt = e * shank.angle_rad(phi);
        let hip_flexion = e * thigh.angle_rad(phi);
        // Small out-of-plane turns over the cycle (internal rotation, adduction).
        let yaw = e * 4f64.to_radians() * (2.0 * PI * phi + 1.0).sin();
        let roll = e * 3f64.to_radians() * (2.0 * PI * phi).sin();
        let q_shank = walk_dir
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -tilt)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll);
        let hip = walk_dir * Vector3::new(speed_m_s * travelled, 0.0, hip_height_m + e * 0.02 * (4.0 * PI * phi).cos());
        let knee = hip + walk_dir * Vector3::new(thigh_m * hip_flexion.sin(), 0.0, -thigh_m * hip_flexion.cos());
        (q_shank, knee + q_shank * sensor_on_shank)
    };

    let heel_strikes_s: Vec<f64> = (1..n_cycles).map(|j| starts_s[j]).collect();
    let toe_offs_s: Vec<f64> = (0..n_cycles - 1).map(|j| clock.time_of(j as f64 + stance)).collect();
    let tilt_deg = |t: f64| (envelope(t).0 * shank.angle_rad(clock.phase(t))).to_degrees();
    let strides: Vec<TrueStride> = (0..s.strides)
        .map(|k| TrueStride {
            heel_strike_s: heel_strikes_s[k],
            foot_flat_s: None,
            heel_off_s: None,
            toe_off_s: toe_offs_s[k + 1],
            next_heel_strike_s: heel_strikes_s[k + 1],
            pitch_heel_strike_deg: tilt_deg(heel_strikes_s[k]),
            pitch_toe_off_deg: tilt_deg(toe_offs_s[k + 1]),
        })
        .collect();

    let gyr_bias = Vector3::from_fn(|_, _| rng.range(-1.0, 1.0) * s.gyr_bias_rad_s);
    let acc_bias = Vector3::from_fn(|_, _| rng.range(-1.0, 1.0) * s.acc_bias_m_s2);
    let (t_s, acc_m_s2, gyr_rad_s) =
        sample_rigid_segment(s, pose, shank_to_sensor, (&heel_strikes_s, &[]), end_s, (gyr_bias, acc_bias), &mut rng);
    SimulatedWalk { t_s, acc_m_s2, gyr_rad_s, strides, heel_strikes_s, toe_offs_s, segment_to_sensor: shank_to_sensor }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_is_continuous_and_at_rest_when_flat() {
        let sim = simulate_walk(&WalkSimSettings {
            random_mounting: false,
            gyr_noise_rad_s: 0.0,
            acc_noise_m_s2: 0.0,
            gyr_bias_rad_s: 0.0,
            acc_bias_m_s2: 0.0,
            ..WalkSimSettings::new(500.0, WalkingSpeed::Normal, 3)
        });
        assert_eq!(sim.strides.len(), 20);
        let g = |i: usize| {
            Vector3::new(sim.gyr_rad_s[3 * i], sim.gyr_rad_s[3 * i + 1], sim.gyr_rad_s[3 * i + 2]).cast::<f64>()
        };
        let a = |i: usize| {
            Vector3::new(sim.acc_m_s2[3 * i], sim.acc_m_s2[3 * i + 1], sim.acc_m_s2[3 * i + 2]).cast::<f64>()
        };
        for s in &sim.strides {
            // Mid foot-flat: still, measuring gravity only.
            let i = sim.t_s.partition_point(|&t| t < 0.5 * (s.foot_flat_s.unwrap() + s.heel_off_s.unwrap()));
            assert!(
                g(i).norm() < 1e-6 && (a(i) - Vector3::z() * STANDARD_GRAVITY_M_S2).norm() < 1e-3,
                "{} {}",
                g(i),
                a(i)
            );
            let (ff, ho) = (s.foot_flat_s.unwrap(), s.heel_off_s.unwrap());
            assert!(s.heel_strike_s < ff && ff < ho && ho < s.toe_off_s && s.toe_off_s < s.next_heel_strike_s);
            assert!(s.pitch_heel_strike_deg > 8.0 && s.pitch_toe_off_deg < -40.0, "{s:?}");
        }
        // No jumps in the angular rate from the phase joins (impacts aside): max step per 2 ms.
        let max_step = (1..sim.t_s.len()).map(|i| (g(i) - g(i - 1)).norm()).fold(0.0, f64::max);
        assert!(max_step < 1.5, "largest gyroscope step {max_step} rad/s");
        let peak = (0..sim.t_s.len()).map(|i| g(i).y.abs()).fold(0.0, f64::max);
        assert!(peak > 5.0 && peak < 12.0, "mid-swing rate {peak} rad/s");
    }
    #[test]
    fn the_shank_model_has_the_published_rate_shape() {
        for speed in [WalkingSpeed::Slow, WalkingSpeed::Normal, WalkingSpeed::Fast] {
            let sim = simulate_walk(&WalkSimSettings {
                segment: Segment::Shank,
                random_mounting: false,
                gyr_noise_rad_s: 0.0,
                acc_noise_m_s2: 0.0,
                gyr_bias_rad_s: 0.0,
                acc_bias_m_s2: 0.0,
                impact_m_s2: 0.0,
                ..WalkSimSettings::new(500.0, speed, 4)
            });
            assert_eq!(sim.strides.len(), 20);
            // The knee flexion the thigh and shank models imply (hip flexion − shank inclination)
            // stays in the normal walking range: 0–10° at contact, 55–70° peak in swing.
            let (_, shank, thigh, _) = shank_gait(speed);
            let knee = |phi: f64| (thigh.angle_rad(phi) - shank.angle_rad(phi)).to_degrees();
            let knee_peak = (0..1000).map(|i| knee(i as f64 / 1000.0)).fold(f64::MIN, f64::max);
            let knee_least = (0..1000).map(|i| knee(i as f64 / 1000.0)).fold(f64::MAX, f64::min);
            println!("{speed:?}: knee {knee_least:.1}…{knee_peak:.1}°, at contact {:.1}°", knee(0.0));
            assert!(
                (-5.0..12.0).contains(&knee(0.0)) && (40.0..75.0).contains(&knee_peak) && knee_least > -8.0,
                "{speed:?}"
            );
            // The angle is the integral of the rate lobes: a cycle closes, and dθ/dφ matches.
            assert!((shank.angle_rad(0.999_999) - shank.angle_rad(0.0)).abs() < 1e-4);
            for phi in [0.01, 0.2, 0.5, 0.63, 0.8, 0.97] {
                let d = (shank.angle_rad(phi + 1e-6) - shank.angle_rad(phi - 1e-6)) / 2e-6;
                assert!((d - shank.rate_per_phase(phi)).abs() < 1e-4, "{phi}: {d} vs {}", shank.rate_per_phase(phi));
            }
            // Sagittal rate, swing positive: the module's −y (tilt is about −y, see `pose`).
            let g = |i: usize| -sim.gyr_rad_s[3 * i + 1] as f64;
            let at = |t: f64| sim.t_s.partition_point(|&x| x < t);
            for st in &sim.strides {
                let peak = (at(st.toe_off_s)..at(st.next_heel_strike_s)).map(g).fold(0.0, f64::max);
                assert!((4.0..7.0).contains(&peak), "{speed:?}: mid-swing peak {peak} rad/s");
                // A sharp minimum just after heel strike and one around toe off, both negative.
                let loading =
                    (at(st.heel_strike_s)..at(st.heel_strike_s + 0.1)).min_by(|&a, &b| g(a).total_cmp(&g(b))).unwrap();
                let push =
                    (at(st.toe_off_s - 0.15)..at(st.toe_off_s + 0.05)).min_by(|&a, &b| g(a).total_cmp(&g(b))).unwrap();
                assert!(g(loading) < -1.0 && g(push) < -1.0, "{speed:?}: {} {}", g(loading), g(push));
                assert!(
                    (sim.t_s[push] - st.toe_off_s).abs() < 0.03,
                    "{speed:?}: toe-off minimum {} s from toe off",
                    sim.t_s[push] - st.toe_off_s
                );
                assert!(sim.t_s[loading] > st.heel_strike_s && sim.t_s[loading] < st.heel_strike_s + 0.04);
                // Forward tilt at heel strike, backward at toe off (degrees).
                assert!(
                    (15.0..30.0).contains(&st.pitch_heel_strike_deg) && (-40.0..-20.0).contains(&st.pitch_toe_off_deg),
                    "{speed:?}: {st:?}"
                );
            }
            // Standing at the start and end: still, measuring gravity only.
            let a = |i: usize| {
                Vector3::new(sim.acc_m_s2[3 * i], sim.acc_m_s2[3 * i + 1], sim.acc_m_s2[3 * i + 2]).cast::<f64>()
            };
            for i in [at(1.0), sim.t_s.len() - 10] {
                assert!(
                    g(i).abs() < 1e-9 && (a(i) - Vector3::z() * STANDARD_GRAVITY_M_S2).norm() < 1e-6,
                    "{} {}",
                    g(i),
                    a(i)
                );
            }
        }
        // Continuous: at 2 kHz no step between samples in the rate or the specific force (the
        // steepest real change, loading, is 0.3 rad/s and 9 m/s² per 2 ms).
        let sim = simulate_walk(&WalkSimSettings {
            segment: Segment::Shank,
            strides: 4,
            gyr_noise_rad_s: 0.0,
            acc_noise_m_s2: 0.0,
            impact_m_s2: 0.0,
            ..WalkSimSettings::new(2000.0, WalkingSpeed::Slow, 5)
        });
        let v = |x: &[f32], i: usize| Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]).cast::<f64>();
        let max_step =
            (1..sim.t_s.len()).map(|i| (v(&sim.gyr_rad_s, i) - v(&sim.gyr_rad_s, i - 1)).norm()).fold(0.0, f64::max);
        let max_acc_step =
            (1..sim.t_s.len()).map(|i| (v(&sim.acc_m_s2, i) - v(&sim.acc_m_s2, i - 1)).norm()).fold(0.0, f64::max);
        assert!(max_step < 0.1 && max_acc_step < 3.0, "steps {max_step} rad/s, {max_acc_step} m/s² per 0.5 ms");
    }
}
