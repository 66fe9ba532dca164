//! A simulated LSM9DS0 accelerometer with gain, cross-axis and offset errors, and still poses
//! reduced to static windows: the data of the accelerometer calibration tests and of
//! `npm run bench:calibration` (src/bin/calibration_accuracy.rs).

use nalgebra::{Matrix3, Vector3};

use crate::calibration::accelerometer::AccelCalibration;
use crate::calibration::accelerometer_poses::TARGET_DIRECTIONS;
use crate::calibration::static_windows::{Position, StaticWindow};
use crate::testkit::seeded_rng::SplitMix64;

/// LSM9DS0 at ±2 g: 0.061 mg/LSB.
pub const LSB_PER_G: f64 = 1.0 / 0.000061;
/// Noise at rest, g rms per axis (the LSM9DS0 shows a few mg at 100 Hz).
pub const NOISE_G: f64 = 0.003;

/// `raw = LSB_PER_G · (K · g + o)`, rounded to whole LSB after the noise.
pub struct AccelSensor {
    pub k: Matrix3<f64>,
    pub offset_g: Vector3<f64>,
}

impl AccelSensor {
    /// Gains within ±`gain`, cross-axis terms within ±`cross_deg`, offsets within ±`offset_g`.
    pub fn random(rng: &mut SplitMix64, gain: f64, cross_deg: f64, offset_g: f64) -> Self {
        let mis = cross_deg.to_radians();
        let gains = Matrix3::from_diagonal(&Vector3::new(
            rng.range(1.0 - gain, 1.0 + gain),
            rng.range(1.0 - gain, 1.0 + gain),
            rng.range(1.0 - gain, 1.0 + gain),
        ));
        let skew = Matrix3::from_fn(|r, c| if r == c { 1.0 } else { rng.range(-mis, mis) });
        let o = Vector3::new(
            rng.range(-offset_g, offset_g),
            rng.range(-offset_g, offset_g),
            rng.range(-offset_g, offset_g),
        );
        Self { k: gains * skew, offset_g: o }
    }

    /// The noise-free reading for gravity `g` (g), raw unit.
    pub fn raw(&self, g: [f64; 3]) -> [f64; 3] {
        let r = (self.k * Vector3::from(g) + self.offset_g) * LSB_PER_G;
        [r[0], r[1], r[2]]
    }

    /// A still pose of `n` samples (noise `NOISE_G`, whole LSB) reduced to its static window.
    pub fn window(&self, rng: &mut SplitMix64, g: [f64; 3], n: usize) -> StaticWindow {
        let samples: Vec<[f64; 3]> =
            (0..n).map(|_| self.raw(g).map(|x| (x + NOISE_G * LSB_PER_G * rng.normal()).round())).collect();
        let mean = [0, 1, 2].map(|a| samples.iter().map(|s| s[a]).sum::<f64>() / n as f64);
        let mut covariance = [[0.0; 3]; 3];
        for s in &samples {
            for r in 0..3 {
                for c in 0..3 {
                    covariance[r][c] += (s[r] - mean[r]) * (s[c] - mean[c]) / n as f64;
                }
            }
        }
        let dir = Vector3::from(g).normalize();
        let axis = dir.iamax();
        let tilt_deg = dir[axis].abs().min(1.0).acos().to_degrees();
        StaticWindow {
            start: 0,
            end: n,
            duration_s: n as f64 / 100.0,
            mean,
            covariance,
            position: (tilt_deg <= 20.0).then(|| Position::from_axis(axis, dir[axis] > 0.0)),
            tilt_deg,
        }
    }

    /// Worst | |calibrated| − 1 g | over `count` random orientations (noise-free readings).
    pub fn worst_magnitude_error(&self, rng: &mut SplitMix64, cal: &AccelCalibration, count: usize) -> f64 {
        (0..count)
            .map(|_| {
                let c = cal.apply(self.raw(rng.unit_vector()));
                ((c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() - 1.0).abs()
            })
            .fold(0.0, f64::max)
    }
}

/// The 14 target directions (faces and corners), each tilted by up to `tilt_deg`.
pub fn tilted_poses(rng: &mut SplitMix64, tilt_deg: f64) -> Vec<[f64; 3]> {
    TARGET_DIRECTIONS
        .iter()
        .map(|d| {
            let v = rng.rotation(tilt_deg.to_radians()) * Vector3::from(*d);
            [v[0], v[1], v[2]]
        })
        .collect()
}
