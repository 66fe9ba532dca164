//! Accelerometer calibration from static positions (paper eqs. 2–6).
//!
//! Model (eq. 2): `[Ax1 Ay1 Az1] = [Ax Ay Az 1] · X`, `X` a 4×3 matrix of 12 coefficients: the
//! upper 3×3 block holds sensitivity and misalignment (raw unit → g), the last row the offsets
//! (g). Stacking one row per static window gives `Y = W · X` (eq. 4), `W` the k×4 matrix of
//! mean raw readings with a column of ones and `Y` the k×3 matrix of the ideal readings of
//! Table I (±1 g on one axis); its least-squares solution is `X = (WᵀW)⁻¹ WᵀY` (eq. 5),
//! solved here by Cholesky after checking that `WᵀW` is well-conditioned.
//!
//! Noise (eq. 6): σ per calibrated axis from the pooled covariance of the static windows.
//! The paper sets readings below 3σ to zero; that dead band is an option here, off by
//! default, because it zeroes the small components of gravity a tilted module measures.

use nalgebra::{Matrix3, Matrix4, Matrix4x3, Vector3, Vector4};

use super::static_windows::{find_static_windows, Position, StaticSettings, StaticWindow, WindowReport};
use super::CalibrationError;

/// Above this RMS residual (mg) the quality report warns: the windows were not level, the
/// housing's faces are not square to the sensor, or the module moved.
pub const WARN_RESIDUAL_MG: f64 = 20.0;

/// Settings of the accelerometer calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelSettings {
    pub windows: StaticSettings,
    /// Refuse to calibrate unless all six positions have a window (the paper's procedure).
    /// When false, any windows that span the four dimensions of the model are used.
    pub require_all_positions: bool,
    /// Apply the paper's 3σ dead band when calibrating samples.
    pub deadband: bool,
}

impl Default for AccelSettings {
    fn default() -> Self {
        Self { windows: StaticSettings::default(), require_all_positions: true, deadband: false }
    }
}

/// An accelerometer calibration: `calibrated_g = [x y z 1] · matrix`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelCalibration {
    /// The paper's X: rows for raw x, y, z (g per raw unit) and 1 (offset, g).
    pub matrix: [[f64; 3]; 4],
    /// Noise σ per calibrated axis at rest, g.
    pub sigma_g: [f64; 3],
    /// Set calibrated components below 3σ to zero.
    pub deadband: bool,
}

impl AccelCalibration {
    /// Calibrate one sample (raw unit → g).
    #[inline]
    pub fn apply(&self, raw: [f64; 3]) -> [f64; 3] {
        let x = &self.matrix;
        let mut out = [0.0; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let v = raw[0] * x[0][c] + raw[1] * x[1][c] + raw[2] * x[2][c] + x[3][c];
            *o = if self.deadband && v.abs() < 3.0 * self.sigma_g[c] { 0.0 } else { v };
        }
        out
    }
}

/// Quality of an accelerometer calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelQuality {
    /// RMS over the windows of |calibrated mean − ideal reading|, mg.
    pub residual_rms_mg: f64,
    /// Largest | |calibrated mean| − 1 g | over the windows, mg.
    pub max_magnitude_error_mg: f64,
    /// Windows used in the fit.
    pub windows_used: usize,
}

impl AccelQuality {
    /// Human-readable warnings (empty when within the thresholds).
    pub fn warnings(&self) -> Vec<String> {
        if self.residual_rms_mg > WARN_RESIDUAL_MG {
            vec![format!(
                "residual {:.1} mg is above {WARN_RESIDUAL_MG} mg: place the module on a level surface, square on each face, and keep it still",
                self.residual_rms_mg
            )]
        } else {
            Vec::new()
        }
    }
}

/// An accelerometer calibration with its quality and the windows it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct AccelFit {
    pub calibration: AccelCalibration,
    pub quality: AccelQuality,
    pub report: WindowReport,
}

/// Calibrate from a recording holding the six positions (`t_s` in s, `raw` in any raw unit).
pub fn calibrate(t_s: &[f64], raw: &[[f64; 3]], settings: &AccelSettings) -> Result<AccelFit, CalibrationError> {
    let report = find_static_windows(t_s, raw, &settings.windows)?;
    if settings.require_all_positions && !report.missing.is_empty() {
        return Err(CalibrationError::MissingPositions { missing: report.missing.clone() });
    }
    let (calibration, quality) = calibrate_windows(&report.windows, report.raw_per_g, settings.deadband)?;
    Ok(AccelFit { calibration, quality, report })
}

/// Least squares over static windows (those of the six positions; tilted ones are skipped).
/// `raw_per_g` only scales the problem for conditioning.
pub fn calibrate_windows(
    windows: &[StaticWindow],
    raw_per_g: f64,
    deadband: bool,
) -> Result<(AccelCalibration, AccelQuality), CalibrationError> {
    let used: Vec<(&StaticWindow, Position)> = windows.iter().filter_map(|w| w.position.map(|p| (w, p))).collect();
    if used.len() < 4 {
        return Err(CalibrationError::DegenerateWindows);
    }
    if !(raw_per_g > 0.0 && raw_per_g.is_finite()) {
        return Err(CalibrationError::InvalidSetting(format!("raw_per_g = {raw_per_g} must be positive")));
    }
    // Normal equations WᵀW X = WᵀY, with the raw columns of W in g (well-conditioned).
    let mut wtw = Matrix4::zeros();
    let mut wty = Matrix4x3::zeros();
    for (w, p) in &used {
        let row = Vector4::new(w.mean[0] / raw_per_g, w.mean[1] / raw_per_g, w.mean[2] / raw_per_g, 1.0);
        wtw += row * row.transpose();
        wty += row * Vector3::from(p.reading_g()).transpose();
    }
    // Windows all in one or two positions leave WᵀW (nearly) singular, and then one of the
    // Cholesky pivots (squared diagonal of L; their product is det WᵀW) is at the noise
    // level. Six positions give pivots of 1 or more against a trace of 12.
    let chol = wtw.cholesky().ok_or(CalibrationError::DegenerateWindows)?;
    let pivots = chol.l_dirty().diagonal().map(|d| d * d);
    if !(pivots.min() > 1e-4 * wtw.trace()) {
        return Err(CalibrationError::DegenerateWindows);
    }
    let x = chol.solve(&wty);
    let mut matrix = [[0.0; 3]; 4];
    for (r, row) in matrix.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = if r < 3 { x[(r, c)] / raw_per_g } else { x[(r, c)] };
        }
    }
    if !matrix.iter().flatten().all(|v| v.is_finite()) {
        return Err(CalibrationError::DegenerateWindows);
    }

    let windows_used: Vec<StaticWindow> = used.iter().map(|(w, _)| **w).collect();
    let sigma_g = pooled_sigma_g(&windows_used, &matrix);

    let calibration = AccelCalibration { matrix, sigma_g, deadband };
    let plain = AccelCalibration { deadband: false, ..calibration };
    let (mut sum2, mut max_mag) = (0.0f64, 0.0f64);
    for (w, p) in &used {
        let c = plain.apply(w.mean);
        let ideal = p.reading_g();
        sum2 += (0..3).map(|i| (c[i] - ideal[i]).powi(2)).sum::<f64>();
        max_mag = max_mag.max(((c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() - 1.0).abs());
    }
    let quality = AccelQuality {
        residual_rms_mg: 1e3 * (sum2 / used.len() as f64).sqrt(),
        max_magnitude_error_mg: 1e3 * max_mag,
        windows_used: used.len(),
    };
    Ok((calibration, quality))
}

/// Noise σ per calibrated axis, g (eq. 6): the windows' pooled raw covariance Σ carried
/// through the linear part of X, `cov_g = Aᵀ Σ A`.
pub fn pooled_sigma_g(windows: &[StaticWindow], matrix: &[[f64; 3]; 4]) -> [f64; 3] {
    let total: usize = windows.iter().map(StaticWindow::len).sum::<usize>().max(1);
    let mut pooled = Matrix3::zeros();
    for w in windows {
        pooled += Matrix3::from_fn(|r, c| w.covariance[r][c]) * (w.len() as f64 / total as f64);
    }
    let a = Matrix3::from_fn(|r, c| matrix[r][c]);
    let cov_g = a.transpose() * pooled * a;
    [cov_g[(0, 0)].sqrt(), cov_g[(1, 1)].sqrt(), cov_g[(2, 2)].sqrt()]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::calibration::static_windows::tests::recording;
    use crate::testkit::seeded_rng::SplitMix64;

    /// LSM9DS0 at ±2 g: 0.061 mg/LSB.
    pub(crate) const LSB_PER_G: f64 = 1.0 / 0.000061;
    /// Noise at rest, g rms per axis (the LSM9DS0 shows a few mg at 100 Hz).
    pub(crate) const NOISE_G: f64 = 0.003;

    /// A sensor with gain errors ±5 %, misalignments ±2° and offsets ±100 mg:
    /// `raw = LSB_PER_G · (K · g + o)`, rounded to whole LSB.
    pub(crate) struct Sensor {
        pub k: Matrix3<f64>,
        pub offset_g: Vector3<f64>,
    }

    impl Sensor {
        pub(crate) fn random(rng: &mut SplitMix64) -> Self {
            let mis = 2f64.to_radians();
            let gains = Matrix3::from_diagonal(&Vector3::new(
                rng.range(0.95, 1.05),
                rng.range(0.95, 1.05),
                rng.range(0.95, 1.05),
            ));
            let skew = Matrix3::from_fn(|r, c| if r == c { 1.0 } else { rng.range(-mis, mis) });
            Self {
                k: gains * skew,
                offset_g: Vector3::new(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), rng.range(-0.1, 0.1)),
            }
        }
        pub(crate) fn raw(&self, g: [f64; 3]) -> [f64; 3] {
            let r = (self.k * Vector3::from(g) + self.offset_g) * LSB_PER_G;
            [r[0], r[1], r[2]]
        }
        /// The calibration's offset row as the truth sees it: `−K⁻¹ o`, g.
        pub(crate) fn offset_row_g(&self) -> Vector3<f64> {
            -(self.k.try_inverse().unwrap() * self.offset_g)
        }
    }

    fn quantised(rng: &mut SplitMix64, v: [f64; 3]) -> [f64; 3] {
        v.map(|x| (x + NOISE_G * LSB_PER_G * rng.normal()).round())
    }

    #[test]
    fn six_positions_give_one_g_everywhere_and_the_offsets() {
        // Issue 4: 6 static windows of 1 s at 100 Hz → |g| within 0.2 % in any static
        // orientation, offsets within 2 mg. Twenty sensors.
        let (mut worst_g, mut worst_offset_g) = (0.0f64, 0.0f64);
        for seed in 0..20 {
            let mut rng = SplitMix64::new(100 + seed);
            let sensor = Sensor::random(&mut rng);
            let readings: Vec<[f64; 3]> = Position::ALL.iter().map(|p| sensor.raw(p.reading_g())).collect();
            // 1 s at rest plus the part of the swing that is still (the detector trims the
            // edges by half its 0.2 s window), noise added by `recording`, then whole LSB.
            let (t, v) = recording(&mut rng, &readings, 100.0, 1.2, 1.0, NOISE_G * LSB_PER_G, 0.3 * LSB_PER_G);
            let v: Vec<[f64; 3]> = v.iter().map(|x| x.map(f64::round)).collect();
            let fit = calibrate(&t, &v, &AccelSettings::default()).unwrap();
            assert_eq!(fit.quality.windows_used, 6, "seed {seed}");
            assert!(fit.report.windows.iter().all(|w| w.len() >= 100), "seed {seed}: windows shorter than 1 s");
            let cal = fit.calibration;
            let offset_err = (Vector3::from(cal.matrix[3]) - sensor.offset_row_g()).abs().max();
            assert!(offset_err < 0.002, "seed {seed}: offset off by {} mg", offset_err * 1e3);
            worst_offset_g = worst_offset_g.max(offset_err);
            for _ in 0..200 {
                let g = rng.unit_vector();
                let window: Vec<[f64; 3]> = (0..100).map(|_| quantised(&mut rng, sensor.raw(g))).collect();
                let mean = [0, 1, 2].map(|a| window.iter().map(|w| w[a]).sum::<f64>() / 100.0);
                let c = cal.apply(mean);
                let m = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                assert!((m - 1.0).abs() < 0.002, "seed {seed}: |g| = {m} at {g:?}");
                worst_g = worst_g.max((m - 1.0).abs());
            }
            assert!((cal.sigma_g[0] / NOISE_G - 1.0).abs() < 0.15, "seed {seed}: σ {:?}", cal.sigma_g);
            assert!(fit.quality.residual_rms_mg < 1.0 && fit.quality.warnings().is_empty());
        }
        println!(
            "accelerometer, 20 sensors × 200 orientations: worst | |g| − 1 | = {:.3} %, worst offset error = {:.2} mg",
            100.0 * worst_g,
            1e3 * worst_offset_g
        );
    }

    #[test]
    fn deadband_zeroes_small_components() {
        let cal = AccelCalibration {
            matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]],
            sigma_g: [0.01, 0.01, 0.01],
            deadband: true,
        };
        assert_eq!(cal.apply([0.02, -0.05, 1.0]), [0.0, -0.05, 1.0]);
        assert_eq!(AccelCalibration { deadband: false, ..cal }.apply([0.02, -0.05, 1.0]), [0.02, -0.05, 1.0]);
    }

    #[test]
    fn degenerate_windows_are_typed_errors() {
        let mut rng = SplitMix64::new(3);
        let sensor = Sensor::random(&mut rng);
        // All six windows in the same position.
        let same = vec![sensor.raw([0.0, 0.0, 1.0]); 6];
        let (t, v) = recording(&mut rng, &same, 100.0, 1.2, 1.0, NOISE_G * LSB_PER_G, 0.3 * LSB_PER_G);
        let e = calibrate(&t, &v, &AccelSettings::default()).unwrap_err();
        assert!(matches!(&e, CalibrationError::MissingPositions { missing } if missing.len() == 5), "{e:?}");
        assert!(e.to_string().contains("six faces"));
        let e = calibrate(&t, &v, &AccelSettings { require_all_positions: false, ..Default::default() }).unwrap_err();
        assert_eq!(e, CalibrationError::DegenerateWindows);
        // Only the three "up" positions and one more: W spans 4 dimensions, a fit exists.
        let four: Vec<[f64; 3]> = [Position::ZUp, Position::YUp, Position::XUp, Position::ZDown]
            .iter()
            .map(|p| sensor.raw(p.reading_g()))
            .collect();
        let (t, v) = recording(&mut rng, &four, 100.0, 1.2, 1.0, NOISE_G * LSB_PER_G, 0.3 * LSB_PER_G);
        assert!(calibrate(&t, &v, &AccelSettings { require_all_positions: false, ..Default::default() }).is_ok());
        let e = calibrate(&t, &v, &AccelSettings::default()).unwrap_err();
        assert!(
            matches!(&e, CalibrationError::MissingPositions { missing } if missing == &[Position::YDown, Position::XDown]),
            "{e:?}"
        );
    }
}
