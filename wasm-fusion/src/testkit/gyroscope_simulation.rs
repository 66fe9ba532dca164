//! A simulated gyroscope with sensitivity and cross-axis errors, turned between still poses: the
//! data of the gyroscope-sensitivity tests and of `npm run bench:calibration`.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::calibration::gyroscope_rotations::Turn;
use crate::testkit::seeded_rng::SplitMix64;

/// Gyroscope noise at 100 Hz, rad/s rms per axis (the LSM9DS0 at ±245 °/s).
pub const GYRO_NOISE_RAD_S: f64 = 0.005;
/// Noise of a still pose's gravity direction from the calibrated accelerometer (a 1.5 s mean of
/// 3 mg samples), per component.
pub const GRAVITY_NOISE: f64 = 0.0003;
const RATE_HZ: f64 = 100.0;

/// `ω_read = K · ω_true` (offset already removed).
pub struct GyroSensor {
    pub k: Matrix3<f64>,
}

impl GyroSensor {
    /// Sensitivity errors within ±`gain`, cross-axis terms within ±`cross_deg`.
    pub fn random(rng: &mut SplitMix64, gain: f64, cross_deg: f64) -> Self {
        let mis = cross_deg.to_radians();
        let d = Matrix3::from_diagonal(&Vector3::new(
            rng.range(1.0 - gain, 1.0 + gain),
            rng.range(1.0 - gain, 1.0 + gain),
            rng.range(1.0 - gain, 1.0 + gain),
        ));
        Self { k: d * Matrix3::from_fn(|r, c| if r == c { 1.0 } else { rng.range(-mis, mis) }) }
    }

    /// Worst `|G·K·ω − ω| / |ω|` over all rate directions (the largest singular value of G·K − I).
    pub fn worst_relative_error(&self, g: &Matrix3<f64>) -> f64 {
        (g * self.k - Matrix3::identity()).singular_values().max()
    }
}

/// `poses` still poses in random attitudes and the turns between them: each turn two rotations
/// about random axes (45–90° each, 1.2 s at 100 Hz, smooth speed), read by `sensor` with noise.
pub fn simulated_turns(rng: &mut SplitMix64, sensor: &GyroSensor, poses: usize) -> Vec<Turn> {
    let noisy_gravity = |rng: &mut SplitMix64, q: &UnitQuaternion<f64>| {
        let g = q.inverse_transform_vector(&Vector3::z());
        [0, 1, 2].map(|i| g[i] + GRAVITY_NOISE * rng.normal())
    };
    let mut q = UnitQuaternion::from_matrix(&rng.rotation(std::f64::consts::PI));
    let mut turns = Vec::new();
    for _ in 1..poses {
        let gravity_before = noisy_gravity(rng, &q);
        let (mut gyr_rad_s, mut dt_s) = (Vec::new(), Vec::new());
        for _ in 0..2 {
            let axis = Vector3::from(rng.unit_vector());
            let angle = rng.range(45f64, 90.0).to_radians() * if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            let steps = (0.6 * RATE_HZ) as usize;
            // Speed ∝ sin²: the angle done by step i is angle·(x − sin(2πx)/2π), x = i/steps; the
            // gyroscope reads the mean rate over each step.
            let done = |i: usize| {
                let x = i as f64 / steps as f64;
                angle * (x - (2.0 * std::f64::consts::PI * x).sin() / (2.0 * std::f64::consts::PI))
            };
            for i in 0..steps {
                let w_true = axis * (done(i + 1) - done(i)) * RATE_HZ;
                let w = sensor.k * w_true;
                gyr_rad_s.push([0, 1, 2].map(|a| w[a] + GYRO_NOISE_RAD_S * rng.normal()));
                dt_s.push(1.0 / RATE_HZ);
                q *= UnitQuaternion::from_scaled_axis(w_true / RATE_HZ);
            }
        }
        turns.push(Turn { gyr_rad_s, dt_s, gravity_before, gravity_after: noisy_gravity(rng, &q) });
    }
    turns
}
