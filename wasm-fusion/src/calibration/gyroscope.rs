//! Gyroscope calibration at rest (paper eqs. 7–8): offset = mean of each axis over a window at
//! rest, σ = its standard deviation; calibrated = raw − offset, with readings below 3σ set to
//! zero (the paper's dead band, on by default here as in the paper, which runs this at every
//! start-up). The dead band removes the noise at rest but also any true rate below 3σ.
//!
//! A gyroscope that turned during the window would give a wrong offset, so the window is
//! checked first: a standard deviation above the noise of a still sensor, or a mean that
//! differs between the two halves of the window, means motion. A constant slow rotation looks
//! exactly like an offset and cannot be told apart; [`GyroSettings::max_offset_rad_s`] bounds it.

use super::{check_finite, CalibrationError};

/// Settings of the gyroscope calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroSettings {
    /// Sensitivity: rad/s per raw unit (1 when the samples are in rad/s; 8.75e-3 °/s per LSB
    /// = 1.527e-4 for the LSM9DS0 at ±245 °/s).
    pub rad_s_per_raw: f64,
    /// Largest σ of any axis of a still gyroscope, rad/s (the LSM9DS0 shows ≈ 0.005 rad/s at
    /// 100 Hz; a hand-held module ≥ 0.03).
    pub max_sigma_rad_s: f64,
    /// Largest change of the mean between the two halves of the window, rad/s.
    pub max_drift_rad_s: f64,
    /// Largest plausible offset, rad/s (the LSM9DS0's zero-rate level is ±10 °/s at ±245 °/s;
    /// 20 °/s leaves a margin).
    pub max_offset_rad_s: f64,
    /// Apply the 3σ dead band when calibrating samples.
    pub deadband: bool,
}

impl Default for GyroSettings {
    fn default() -> Self {
        Self {
            rad_s_per_raw: 1.0,
            max_sigma_rad_s: 0.02,
            max_drift_rad_s: 0.01,
            max_offset_rad_s: 20f64.to_radians(),
            deadband: true,
        }
    }
}

/// Fewest samples for an offset (0.2 s at 100 Hz).
pub const MIN_SAMPLES: usize = 20;

/// The gain of a gyroscope without a sensitivity/misalignment calibration.
pub const IDENTITY_GAIN: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// A gyroscope calibration: `calibrated_rad_s = G · (raw − offset) · rad_s_per_raw`, G the
/// sensitivity/misalignment matrix of gyroscope_rotations.rs (the identity when not fitted).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroCalibration {
    /// Mean at rest, raw unit.
    pub offset: [f64; 3],
    /// Standard deviation at rest, raw unit.
    pub sigma: [f64; 3],
    /// rad/s per raw unit.
    pub rad_s_per_raw: f64,
    /// Set readings within 3σ of the offset to zero.
    pub deadband: bool,
    /// G, row-major, unit-free: applied after the offset and the dead band.
    pub gain: [[f64; 3]; 3],
}

impl GyroCalibration {
    /// Calibrate one sample (raw unit → rad/s). The dead band is decided per axis on
    /// `raw − offset` (σ is a raw axis's noise), before G mixes the axes.
    #[inline]
    pub fn apply(&self, raw: [f64; 3]) -> [f64; 3] {
        let mut d = [0.0; 3];
        for (a, o) in d.iter_mut().enumerate() {
            let v = raw[a] - self.offset[a];
            *o = if self.deadband && v.abs() < 3.0 * self.sigma[a] { 0.0 } else { v * self.rad_s_per_raw };
        }
        self.gain.map(|row| row[0] * d[0] + row[1] * d[1] + row[2] * d[2])
    }
}

/// A gyroscope calibration with its quality.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroFit {
    pub calibration: GyroCalibration,
    /// Largest change of the mean between the two halves of the window, rad/s.
    pub drift_rad_s: f64,
    pub samples: usize,
}

/// Calibrate from samples taken at rest (any raw unit; see [`GyroSettings::rad_s_per_raw`]).
pub fn calibrate(raw: &[[f64; 3]], settings: &GyroSettings) -> Result<GyroFit, CalibrationError> {
    if !(settings.rad_s_per_raw > 0.0 && settings.rad_s_per_raw.is_finite()) {
        return Err(CalibrationError::InvalidSetting(format!(
            "rad_s_per_raw = {} must be positive",
            settings.rad_s_per_raw
        )));
    }
    check_finite(raw)?;
    if raw.len() < MIN_SAMPLES {
        return Err(CalibrationError::TooFewPoints { got: raw.len(), need: MIN_SAMPLES });
    }
    let mean = |s: &[[f64; 3]]| [0, 1, 2].map(|a| s.iter().map(|v| v[a]).sum::<f64>() / s.len() as f64);
    let offset = mean(raw);
    let sigma =
        [0, 1, 2].map(|a| (raw.iter().map(|v| (v[a] - offset[a]).powi(2)).sum::<f64>() / raw.len() as f64).sqrt());
    let (first, second) = raw.split_at(raw.len() / 2);
    let (m1, m2) = (mean(first), mean(second));
    let k = settings.rad_s_per_raw;
    let drift_rad_s = (0..3).map(|a| (m2[a] - m1[a]).abs() * k).fold(0.0, f64::max);
    let sigma_rad_s = sigma.map(|s| s * k);
    if sigma_rad_s.iter().any(|&s| s > settings.max_sigma_rad_s) || drift_rad_s > settings.max_drift_rad_s {
        return Err(CalibrationError::Moving { sigma_rad_s, drift_rad_s });
    }
    let offset_rad_s = (offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2]).sqrt() * k;
    if offset_rad_s > settings.max_offset_rad_s {
        return Err(CalibrationError::OffsetTooLarge { offset_rad_s, max_rad_s: settings.max_offset_rad_s });
    }
    Ok(GyroFit {
        calibration: GyroCalibration {
            offset,
            sigma,
            rad_s_per_raw: k,
            deadband: settings.deadband,
            gain: IDENTITY_GAIN,
        },
        drift_rad_s,
        samples: raw.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::seeded_rng::SplitMix64;

    /// LSM9DS0 at ±245 °/s: 8.75 m°/s per LSB.
    const RAD_S_PER_LSB: f64 = 8.75e-3 * std::f64::consts::PI / 180.0;

    fn still(rng: &mut SplitMix64, offset_lsb: [f64; 3], noise_lsb: f64, n: usize) -> Vec<[f64; 3]> {
        (0..n).map(|_| offset_lsb.map(|o| (o + noise_lsb * rng.normal()).round())).collect()
    }

    #[test]
    fn offset_and_sigma_at_rest() {
        let mut rng = SplitMix64::new(21);
        let settings = GyroSettings { rad_s_per_raw: RAD_S_PER_LSB, ..Default::default() };
        // ≈ 0.3 °/s noise (34 LSB), offsets of a few °/s.
        let raw = still(&mut rng, [120.0, -340.0, 55.0], 34.0, 200);
        let fit = calibrate(&raw, &settings).unwrap();
        let c = fit.calibration;
        for (a, truth) in [120.0, -340.0, 55.0].iter().enumerate() {
            // The mean of 200 samples is good to 34/√200 ≈ 2.4 LSB (1 σ).
            assert!((c.offset[a] - truth).abs() < 10.0, "axis {a}: {}", c.offset[a]);
            assert!((c.sigma[a] / 34.0 - 1.0).abs() < 0.15, "axis {a}: σ {}", c.sigma[a]);
        }
        // Dead band: a still reading gives 0; a turn of 1 rad/s is kept, in rad/s.
        assert_eq!(c.apply(raw[0]), [0.0; 3]);
        let turning = [120.0 + 1.0 / RAD_S_PER_LSB, -340.0, 55.0];
        let w = c.apply(turning);
        assert!((w[0] - (turning[0] - c.offset[0]) * RAD_S_PER_LSB).abs() < 1e-12 && w[1] == 0.0);
        let plain = GyroCalibration { deadband: false, ..c };
        assert_ne!(plain.apply(raw[0])[0], 0.0);
    }

    #[test]
    fn motion_is_refused() {
        let mut rng = SplitMix64::new(22);
        let s = GyroSettings::default();
        // Hand-held: σ 0.05 rad/s.
        let shaky: Vec<[f64; 3]> =
            (0..200).map(|_| [0.05 * rng.normal(), 0.05 * rng.normal(), 0.05 * rng.normal()]).collect();
        let e = calibrate(&shaky, &s).unwrap_err();
        assert!(
            matches!(e, CalibrationError::Moving { .. }) && e.to_string().starts_with("keep the module still"),
            "{e}"
        );
        // A turn starting half-way through: low σ per half but a drift.
        let turn: Vec<[f64; 3]> = (0..200).map(|i| [if i < 100 { 0.01 } else { 0.04 }, 0.0, 0.0]).collect();
        assert!(matches!(calibrate(&turn, &s).unwrap_err(), CalibrationError::Moving { .. }));
        // Turning steadily at 30 °/s.
        let steady = vec![[30f64.to_radians(), 0.0, 0.0]; 200];
        assert!(matches!(calibrate(&steady, &s).unwrap_err(), CalibrationError::OffsetTooLarge { .. }));
    }

    #[test]
    fn bad_input() {
        let s = GyroSettings::default();
        assert_eq!(
            calibrate(&[[0.0; 3]; 5], &s).unwrap_err(),
            CalibrationError::TooFewPoints { got: 5, need: MIN_SAMPLES }
        );
        let mut v = vec![[0.0; 3]; 50];
        v[9][2] = f64::INFINITY;
        assert_eq!(calibrate(&v, &s).unwrap_err(), CalibrationError::NonFinite { index: 9 });
        assert!(matches!(
            calibrate(&v, &GyroSettings { rad_s_per_raw: 0.0, ..s }),
            Err(CalibrationError::InvalidSetting(_))
        ));
    }
}
