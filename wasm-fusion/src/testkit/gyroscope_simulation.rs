//! A simulated gyroscope with sensitivity and cross-axis errors, turned between still poses: the
//! data of the gyroscope-sensitivity tests and of `npm run bench:calibration`.
//!
//! Two kinds of session: [`TurnPath::RandomAxes`] (each turn two rotations about random axes,
//! only the samples of the turn, a perfect offset: the first bench) and
//! [`TurnPath::WizardDirections`] (what the wizard asks a user to do: the 14 face and corner
//! directions in the wizard's order, each pose tilted, the module also spun about the vertical,
//! each turn integrated from the middle of the still pose before to the middle of the pose
//! after, with the start-up offset's error).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::calibration::accelerometer_poses::{missing_directions, TARGET_DIRECTIONS};
use crate::calibration::gyroscope_rotations::{residual_offset, trim_to_motion, Turn};
use crate::testkit::seeded_rng::SplitMix64;

/// Gyroscope noise at 100 Hz, rad/s rms per axis (the LSM9DS0 at ±245 °/s: 0.03 °/s/√Hz).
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

/// How the module is turned between its still poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TurnPath {
    /// Each turn two rotations about random axes, 45–90° each, 0.6 s each.
    RandomAxes,
    /// The wizard's target directions in its order (the next missing one; faces, then corners),
    /// each pose within `tilt_deg` of its direction; the shortest tilt there at `peak_dps`
    /// (speed ∝ sin²), then a spin about the vertical of up to ±`spin_deg` (a hand does not
    /// keep the heading), at the same peak rate.
    WizardDirections { tilt_deg: f64, spin_deg: f64, peak_dps: f64 },
}

/// A simulated calibration session's turns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnSimulation {
    pub path: TurnPath,
    pub rate_hz: f64,
    /// White noise of each gyroscope sample, rad/s rms per axis.
    pub gyr_noise_rad_s: f64,
    /// Noise of each pose's gravity direction, per component (unit vector).
    pub gravity_noise: f64,
    /// The start-up offset's error (rms per axis, rad/s): a constant left in every sample.
    pub offset_error_rad_s: f64,
    /// Still time integrated on each side of a turn, s (the wizard: half a pose; a pose is held
    /// twice as long). Only for [`TurnPath::WizardDirections`].
    pub still_s: f64,
    /// Take the offset left after the start-up again from the still poses' samples
    /// ([`residual_offset`]), as the wizard does.
    pub offset_from_still_poses: bool,
    /// Cut each turn's still ends ([`trim_to_motion`]), as the wizard does.
    pub trim_to_motion: bool,
}

impl TurnSimulation {
    /// The first bench: random axes, only the turns' samples, a perfect offset; a pose's gravity
    /// drawn anew for the turn before and the turn after it.
    pub const RANDOM_AXES: TurnSimulation = TurnSimulation {
        path: TurnPath::RandomAxes,
        rate_hz: RATE_HZ,
        gyr_noise_rad_s: GYRO_NOISE_RAD_S,
        gravity_noise: GRAVITY_NOISE,
        offset_error_rad_s: 0.0,
        still_s: 0.0,
        offset_from_still_poses: false,
        trim_to_motion: false,
    };
    /// What the wizard asks of a user: poses tilted up to 5° from its directions, spun up to ±45°
    /// about the vertical, 150 °/s peak (as the QEMU turn profile of the e2e test), 1.5 s poses
    /// integrated from their middle, the offset from the 2 s start-up (σ/√200), one gravity
    /// measurement per pose.
    pub const WIZARD: TurnSimulation = TurnSimulation {
        path: TurnPath::WizardDirections { tilt_deg: 5.0, spin_deg: 45.0, peak_dps: 150.0 },
        rate_hz: RATE_HZ,
        gyr_noise_rad_s: GYRO_NOISE_RAD_S,
        gravity_noise: GRAVITY_NOISE,
        offset_error_rad_s: GYRO_NOISE_RAD_S / 14.142_135_623_730_951,
        still_s: 0.75,
        offset_from_still_poses: true,
        trim_to_motion: true,
    };

    /// The σ the wizard's motion detector uses: the start-up's (the nominal noise even where a
    /// diagnosis switches the noise off, so that the detector stays the same).
    fn detector_sigma_rad_s(&self) -> f64 {
        self.gyr_noise_rad_s.max(GYRO_NOISE_RAD_S)
    }

    /// `poses` still poses and the `poses − 1` turns between them, read by `sensor`.
    pub fn turns(&self, rng: &mut SplitMix64, sensor: &GyroSensor, poses: usize) -> Vec<Turn> {
        let noisy_gravity = |rng: &mut SplitMix64, q: &UnitQuaternion<f64>| {
            let g = q.inverse_transform_vector(&Vector3::z());
            [0, 1, 2].map(|i| g[i] + self.gravity_noise * rng.normal())
        };
        let mut q = UnitQuaternion::from_matrix(&rng.rotation(std::f64::consts::PI));
        let offset_error = if self.offset_error_rad_s > 0.0 {
            Vector3::from_fn(|_, _| self.offset_error_rad_s * rng.normal())
        } else {
            Vector3::zeros()
        };
        let mut rec = Recorder { sim: self, k: sensor.k, offset_error, gyr_rad_s: Vec::new() };
        let TurnPath::WizardDirections { tilt_deg, spin_deg, peak_dps } = self.path else {
            let mut turns = Vec::new();
            for _ in 1..poses {
                let gravity_before = noisy_gravity(rng, &q);
                rec.gyr_rad_s.clear();
                for _ in 0..2 {
                    let axis = Vector3::from(rng.unit_vector());
                    let angle = rng.range(45f64, 90.0).to_radians() * if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                    rec.rotate(rng, &mut q, axis, angle, 0.6);
                }
                let dt_s = vec![1.0 / self.rate_hz; rec.gyr_rad_s.len()];
                let gyr_rad_s = std::mem::take(&mut rec.gyr_rad_s);
                turns.push(Turn { gyr_rad_s, dt_s, gravity_before, gravity_after: noisy_gravity(rng, &q) });
            }
            return turns;
        };
        // The whole session as recorded: the samples, each pose's samples and its gravity.
        let mut still: Vec<(usize, usize)> = Vec::new();
        let mut gravity: Vec<[f64; 3]> = Vec::new();
        let mut covered: Vec<[f64; 3]> = Vec::new();
        let peak = peak_dps.to_radians();
        let hold = (2.0 * self.still_s * self.rate_hz).round() as usize;
        for k in 0..poses {
            let next = missing_directions(&covered)
                .first()
                .copied()
                .unwrap_or_else(|| (rng.uniform() * TARGET_DIRECTIONS.len() as f64) as usize);
            let d = tilted(rng, TARGET_DIRECTIONS[next], tilt_deg);
            covered.push([d[0], d[1], d[2]]);
            let up = q.inverse_transform_vector(&Vector3::z());
            if k == 0 {
                // The session starts on the first direction.
                q *= UnitQuaternion::rotation_between(&d, &up).unwrap_or_default();
            } else {
                // The body rotation taking the sensor's up `up` to `d`: q' = q·r, q'⁻¹z = d.
                let cross = d.cross(&up);
                let angle = d.dot(&up).clamp(-1.0, 1.0).acos();
                let axis = if cross.norm() > 1e-6 {
                    cross.normalize()
                } else {
                    // Upside down: about any horizontal axis.
                    up.cross(&Vector3::from(rng.unit_vector())).normalize()
                };
                rec.rotate(rng, &mut q, axis, angle, 2.0 * angle / peak);
                let spin = rng.range(-spin_deg, spin_deg).to_radians();
                let up = q.inverse_transform_vector(&Vector3::z());
                rec.rotate(rng, &mut q, up, spin, 2.0 * spin.abs() / peak);
            }
            let from = rec.gyr_rad_s.len();
            for _ in 0..hold {
                rec.read(rng, Vector3::zeros());
            }
            still.push((from, rec.gyr_rad_s.len()));
            gravity.push(noisy_gravity(rng, &q));
        }
        let t_s: Vec<f64> = (0..rec.gyr_rad_s.len()).map(|i| i as f64 / self.rate_hz).collect();
        let mut gyr_rad_s = rec.gyr_rad_s;
        if self.offset_from_still_poses {
            if let Some(offset) = residual_offset(&gyr_rad_s, &t_s, &still, self.detector_sigma_rad_s()) {
                offset.remove(&mut gyr_rad_s, &t_s);
            }
        }
        // As the wizard cuts them: from the middle of the pose before to the middle of the pose after.
        still
            .windows(2)
            .zip(gravity.windows(2))
            .map(|(p, g)| {
                let (from, to) = ((p[0].0 + p[0].1) / 2, (p[1].0 + p[1].1) / 2);
                let mut turn = Turn {
                    gyr_rad_s: gyr_rad_s[from..to].to_vec(),
                    dt_s: vec![1.0 / self.rate_hz; to - from],
                    gravity_before: g[0],
                    gravity_after: g[1],
                };
                if self.trim_to_motion {
                    trim_to_motion(&mut turn, self.detector_sigma_rad_s());
                }
                turn
            })
            .collect()
    }
}

/// The gyroscope's readings of a session as they are taken.
struct Recorder<'a> {
    sim: &'a TurnSimulation,
    k: Matrix3<f64>,
    offset_error: Vector3<f64>,
    gyr_rad_s: Vec<[f64; 3]>,
}

impl Recorder<'_> {
    fn read(&mut self, rng: &mut SplitMix64, w_true: Vector3<f64>) {
        let w = self.k * w_true + self.offset_error;
        self.gyr_rad_s.push([0, 1, 2].map(|a| w[a] + self.sim.gyr_noise_rad_s * rng.normal()));
    }

    /// One rotation about a fixed body axis, speed ∝ sin²: the angle done by step i is
    /// angle·(x − sin(2πx)/2π), x = i/steps; the gyroscope reads the mean rate over each step.
    fn rotate(
        &mut self,
        rng: &mut SplitMix64,
        q: &mut UnitQuaternion<f64>,
        axis: Vector3<f64>,
        angle: f64,
        seconds: f64,
    ) {
        let rate_hz = self.sim.rate_hz;
        let steps = ((seconds * rate_hz).round() as usize).max(1);
        let tau = 2.0 * std::f64::consts::PI;
        let done = |i: usize| {
            let x = i as f64 / steps as f64;
            angle * (x - (tau * x).sin() / tau)
        };
        for i in 0..steps {
            let w_true = axis * (done(i + 1) - done(i)) * rate_hz;
            self.read(rng, w_true);
            *q *= UnitQuaternion::from_scaled_axis(w_true / rate_hz);
        }
    }
}

/// `d` turned by up to `tilt_deg` about a random axis.
fn tilted(rng: &mut SplitMix64, d: [f64; 3], tilt_deg: f64) -> Vector3<f64> {
    (rng.rotation(tilt_deg.to_radians()) * Vector3::from(d)).normalize()
}

/// `poses` still poses in random attitudes and the turns between them: each turn two rotations
/// about random axes (45–90° each, 1.2 s at 100 Hz, smooth speed), read by `sensor` with noise
/// ([`TurnSimulation::RANDOM_AXES`]).
pub fn simulated_turns(rng: &mut SplitMix64, sensor: &GyroSensor, poses: usize) -> Vec<Turn> {
    TurnSimulation::RANDOM_AXES.turns(rng, sensor, poses)
}
