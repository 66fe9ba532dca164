//! Calibration API for the browser wizard: raw samples in (typed arrays, `x, y, z`
//! interleaved, any raw unit), coefficients and quality figures out, plus the calibration set
//! JSON (schema `marg-calibration/1`, docs/calibration.md). Errors are the calibration's own
//! messages, which tell the user what to do.

use wasm_bindgen::prelude::*;

use crate::calibration::accelerometer::{self, AccelCalibration, AccelQuality, AccelSettings};
use crate::calibration::accelerometer_poses::{self, calibrate_poses, PoseFit, PoseSettings, TARGET_DIRECTIONS};
use crate::calibration::calibration_set::{
    AccelSection, CalibrationSet, GyroSection, MagSection, SensorInfo, DEVICE_COEFFICIENTS,
    DEVICE_COEFFICIENTS_FORMAT_1,
};
use crate::calibration::gyroscope::{self, GyroCalibration, GyroFit, GyroSettings, IDENTITY_GAIN};
use crate::calibration::gyroscope_rotations::{
    axis_errors, calibrate_turns, residual_offset, trim_to_motion, GyroRotationFit, Turn,
};
use crate::calibration::magnetometer::{self, MagCalibration, MagModel, MagSettings, TargetRadius};
use crate::calibration::quality::{cell_centre, cells_hit, MagQuality, SPHERE_CELLS};
use crate::calibration::static_windows::{find_static_windows, Position, StaticSettings, StaticWindow, WindowReport};

fn js_err(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// `[x, y, z, x, y, z, …]` → points; the length must be a multiple of 3.
fn points(xyz: &[f64]) -> Result<Vec<[f64; 3]>, JsError> {
    if !xyz.len().is_multiple_of(3) {
        return Err(JsError::new(&format!("{} values: need 3 per sample (x, y, z)", xyz.len())));
    }
    Ok(xyz.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

fn apply_all(xyz: &[f64], f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<f64> {
    xyz.chunks_exact(3).flat_map(|c| f([c[0], c[1], c[2]])).collect()
}

fn info(raw_unit: &str, range: Option<f64>, range_unit: &str, output_unit: &str) -> SensorInfo {
    SensorInfo { raw_unit: raw_unit.into(), range, range_unit: range_unit.into(), output_unit: output_unit.into() }
}

/// Names of the six positions ("Z up", "Z down", "Y up", …), in the order of the paper's
/// Table I; `StaticWindowsJs.windows()` refers to them by index.
#[wasm_bindgen(js_name = positionNames)]
pub fn position_names() -> Vec<String> {
    Position::ALL.iter().map(|p| p.name().to_string()).collect()
}

/// Static windows of an accelerometer recording and the positions they are.
#[wasm_bindgen]
pub struct StaticWindowsJs {
    report: WindowReport,
}

#[wasm_bindgen]
impl StaticWindowsJs {
    /// 4 values per window: first sample, one past the last sample, position index into
    /// `positionNames()` (−1 when tilted), angle from the nearest sensor axis (degrees).
    pub fn windows(&self) -> Vec<f64> {
        let index =
            |p: Option<Position>| p.and_then(|p| Position::ALL.iter().position(|&q| q == p)).map_or(-1.0, |i| i as f64);
        self.report.windows.iter().flat_map(|w| [w.start as f64, w.end as f64, index(w.position), w.tilt_deg]).collect()
    }
}

/// Find the static windows (`rawPerG`: raw units per g, or undefined to estimate it).
#[wasm_bindgen(js_name = findStaticWindows)]
pub fn find_static_windows_js(
    t_s: &[f64],
    acc_raw: &[f64],
    raw_per_g: Option<f64>,
) -> Result<StaticWindowsJs, JsError> {
    let settings = StaticSettings { raw_per_g, ..Default::default() };
    find_static_windows(t_s, &points(acc_raw)?, &settings).map(|report| StaticWindowsJs { report }).map_err(js_err)
}

/// An accelerometer calibration: `calibrated_g = [x y z 1] · matrix`.
#[wasm_bindgen]
pub struct AccelCalibrationJs {
    calibration: AccelCalibration,
    quality: AccelQuality,
}

#[wasm_bindgen]
impl AccelCalibrationJs {
    /// The 4×3 matrix X, row-major (rows multiply x, y, z, 1).
    pub fn matrix(&self) -> Vec<f64> {
        self.calibration.matrix.iter().flatten().copied().collect()
    }
    /// Noise σ per calibrated axis, g.
    #[wasm_bindgen(js_name = sigmaG)]
    pub fn sigma_g(&self) -> Vec<f64> {
        self.calibration.sigma_g.to_vec()
    }
    /// `[residual_rms_mg, max_magnitude_error_mg, windows_used]`.
    pub fn quality(&self) -> Vec<f64> {
        let q = &self.quality;
        vec![q.residual_rms_mg, q.max_magnitude_error_mg, q.windows_used as f64]
    }
    pub fn warnings(&self) -> Vec<String> {
        self.quality.warnings()
    }
    /// Calibrate samples (3 per sample, raw unit) → g.
    pub fn apply(&self, acc_raw: &[f64]) -> Vec<f64> {
        apply_all(acc_raw, |v| self.calibration.apply(v))
    }
}

/// Calibrate the accelerometer from a recording of the six positions.
#[wasm_bindgen(js_name = calibrateAccelerometer)]
pub fn calibrate_accelerometer(
    t_s: &[f64],
    acc_raw: &[f64],
    raw_per_g: Option<f64>,
    require_all_positions: bool,
    deadband: bool,
) -> Result<AccelCalibrationJs, JsError> {
    let mut s = AccelSettings { require_all_positions, deadband, ..Default::default() };
    s.windows.raw_per_g = raw_per_g;
    let fit = accelerometer::calibrate(t_s, &points(acc_raw)?, &s).map_err(js_err)?;
    Ok(AccelCalibrationJs { calibration: fit.calibration, quality: fit.quality })
}

/// An accelerometer calibration from still poses in any orientation (the norm fit,
/// accelerometer_poses.rs): the same 4×3 matrix as the six-face fit.
#[wasm_bindgen]
pub struct AccelPosesFitJs {
    fit: PoseFit,
}

#[wasm_bindgen]
impl AccelPosesFitJs {
    /// The 4×3 matrix X, row-major (rows multiply x, y, z, 1).
    pub fn matrix(&self) -> Vec<f64> {
        self.fit.calibration.matrix.iter().flatten().copied().collect()
    }
    /// Noise σ per calibrated axis, g.
    #[wasm_bindgen(js_name = sigmaG)]
    pub fn sigma_g(&self) -> Vec<f64> {
        self.fit.calibration.sigma_g.to_vec()
    }
    /// `[residual_rms_mg, max_magnitude_error_mg, poses_used, predicted_worst_pct]`.
    pub fn quality(&self) -> Vec<f64> {
        let q = &self.fit.quality;
        vec![q.residual_rms_mg, q.max_magnitude_error_mg, q.poses_used as f64, q.predicted_worst_pct]
    }
    /// The calibrated direction where the worst |g| error is predicted (unit vector).
    #[wasm_bindgen(js_name = worstDirection)]
    pub fn worst_direction(&self) -> Vec<f64> {
        self.fit.quality.worst_direction.to_vec()
    }
    /// | |calibrated mean| − 1 g | of every pose given, mg (outliers included).
    #[wasm_bindgen(js_name = residualsMg)]
    pub fn residuals_mg(&self) -> Vec<f64> {
        self.fit.residuals_mg.clone()
    }
    /// Indices of the poses left out as outliers.
    pub fn outliers(&self) -> Vec<u32> {
        self.fit.quality.outliers.iter().map(|(i, _)| *i as u32).collect()
    }
    /// Names of the target directions (faces, corners) no pose has covered.
    #[wasm_bindgen(js_name = missingDirections)]
    pub fn missing_directions(&self) -> Vec<String> {
        self.fit.quality.missing_directions.iter().map(|&i| accelerometer_poses::direction_name(i)).collect()
    }
    pub fn warnings(&self) -> Vec<String> {
        self.fit.quality.warnings()
    }
    /// The same calibration as the six-face fit's type (for `CalibrationSetJs.setAccelerometer`).
    #[wasm_bindgen(js_name = asCalibration)]
    pub fn as_calibration(&self) -> AccelCalibrationJs {
        AccelCalibrationJs { calibration: self.fit.calibration, quality: self.fit.quality.summary() }
    }
    /// Calibrate samples (3 per sample, raw unit) → g.
    pub fn apply(&self, acc_raw: &[f64]) -> Vec<f64> {
        apply_all(acc_raw, |v| self.fit.calibration.apply(v))
    }
}

/// The norm fit over still poses: per pose its mean (3 values, raw unit), covariance (9, raw
/// unit², row-major) and number of samples. `rawPerG` scales the problem.
#[wasm_bindgen(js_name = calibrateAccelerometerPoses)]
pub fn calibrate_accelerometer_poses(
    means: &[f64],
    covariances: &[f64],
    counts: &[u32],
    raw_per_g: f64,
    min_poses: u32,
    deadband: bool,
) -> Result<AccelPosesFitJs, JsError> {
    let n = counts.len();
    if means.len() != 3 * n || covariances.len() != 9 * n {
        return Err(JsError::new(&format!(
            "{n} poses need {} means and {} covariance values, got {} and {}",
            3 * n,
            9 * n,
            means.len(),
            covariances.len()
        )));
    }
    let windows: Vec<StaticWindow> = (0..n)
        .map(|k| {
            let mean = [means[3 * k], means[3 * k + 1], means[3 * k + 2]];
            let c = &covariances[9 * k..9 * k + 9];
            StaticWindow {
                start: 0,
                end: counts[k] as usize,
                duration_s: 0.0,
                mean,
                covariance: [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]],
                position: None,
                tilt_deg: 0.0,
            }
        })
        .collect();
    crate::calibration::check_finite(&windows.iter().map(|w| w.mean).collect::<Vec<_>>()).map_err(js_err)?;
    let settings = PoseSettings { min_poses: min_poses as usize, deadband, ..Default::default() };
    calibrate_poses(&windows, raw_per_g, &settings).map(|fit| AccelPosesFitJs { fit }).map_err(js_err)
}

/// The directions a spread of still poses should cover (faces, then corners), 3 values each.
#[wasm_bindgen(js_name = poseTargetDirections)]
pub fn pose_target_directions() -> Vec<f64> {
    TARGET_DIRECTIONS.iter().flatten().copied().collect()
}

/// Their names ("Z up", "corner +x +y −z up").
#[wasm_bindgen(js_name = poseTargetNames)]
pub fn pose_target_names() -> Vec<String> {
    (0..TARGET_DIRECTIONS.len()).map(accelerometer_poses::direction_name).collect()
}

/// Indices into `poseTargetNames()` of the directions none of the readings (3 values each, any
/// unit) is within `COVERED_WITHIN_DEG` of.
#[wasm_bindgen(js_name = missingPoseDirections)]
pub fn missing_pose_directions(readings: &[f64]) -> Result<Vec<u32>, JsError> {
    Ok(accelerometer_poses::missing_directions(&points(readings)?).into_iter().map(|i| i as u32).collect())
}

/// A gyroscope calibration: `calibrated_rad_s = (raw − offset) · radSPerRaw`.
#[wasm_bindgen]
pub struct GyroCalibrationJs {
    fit: GyroFit,
}

#[wasm_bindgen]
impl GyroCalibrationJs {
    /// Offset, raw unit.
    pub fn offset(&self) -> Vec<f64> {
        self.fit.calibration.offset.to_vec()
    }
    /// σ at rest, raw unit.
    pub fn sigma(&self) -> Vec<f64> {
        self.fit.calibration.sigma.to_vec()
    }
    #[wasm_bindgen(getter, js_name = driftRadS)]
    pub fn drift_rad_s(&self) -> f64 {
        self.fit.drift_rad_s
    }
    /// Calibrate samples (3 per sample, raw unit) → rad/s.
    pub fn apply(&self, gyr_raw: &[f64]) -> Vec<f64> {
        apply_all(gyr_raw, |v| self.fit.calibration.apply(v))
    }
    /// G, row-major (the identity until `fitGain`).
    pub fn gain(&self) -> Vec<f64> {
        self.fit.calibration.gain.as_flattened().to_vec()
    }
    /// Fit G from the turns between still poses (gyroscope_rotations.rs) and keep it in this
    /// calibration. `gyrRaw` the samples of the whole recording (3 each, raw unit), `tS` their
    /// times; `bounds` 2 per turn: the first sample of the turn and one past its last;
    /// `gravity` 6 per turn: the calibrated accelerometer's mean at the pose before, then after;
    /// `still` 2 per still pose (first sample, one past the last): the offset this calibration
    /// measured at the start is corrected by what is left of it over those samples (a line in
    /// time, `residual_offset`; none when empty). Each turn's still ends are cut
    /// (`trim_to_motion`, with this calibration's σ). No dead band (a slow turn is signal).
    #[wasm_bindgen(js_name = fitGain)]
    pub fn fit_gain(
        &mut self,
        gyr_raw: &[f64],
        t_s: &[f64],
        bounds: &[u32],
        gravity: &[f64],
        still: &[u32],
    ) -> Result<GyroGainJs, JsError> {
        // A failed fit leaves no G from earlier turns behind.
        self.fit.calibration.gain = IDENTITY_GAIN;
        let raw = points(gyr_raw)?;
        let n = bounds.len() / 2;
        if raw.len() != t_s.len() || bounds.len() != 2 * n || gravity.len() != 6 * n {
            return Err(JsError::new(&format!(
                "{} samples, {} times, {} bounds and {} gravity values: need one time per sample, 2 bounds and 6 gravity values per turn",
                raw.len(),
                t_s.len(),
                bounds.len(),
                gravity.len()
            )));
        }
        let still: Vec<(usize, usize)> =
            still.chunks(2).map(|p| (p[0] as usize, p.get(1).map_or(0, |&e| e as usize))).collect();
        if let Some((k, (from, to))) = still.iter().enumerate().find(|(_, &(from, to))| from >= to || to > raw.len()) {
            return Err(JsError::new(&format!("still pose {k}: samples {from}..{to} are not inside the recording")));
        }
        let c = &self.fit.calibration;
        let mut gyr_rad_s: Vec<[f64; 3]> =
            raw.iter().map(|v| [0, 1, 2].map(|a| (v[a] - c.offset[a]) * c.rad_s_per_raw)).collect();
        let sigma_rad_s = c.sigma.iter().cloned().fold(0.0, f64::max) * c.rad_s_per_raw;
        if let Some(offset) = residual_offset(&gyr_rad_s, t_s, &still, sigma_rad_s) {
            offset.remove(&mut gyr_rad_s, t_s);
        }
        let mut turns = Vec::with_capacity(n);
        for k in 0..n {
            let (from, to) = (bounds[2 * k] as usize, bounds[2 * k + 1] as usize);
            if from == 0 || from >= to || to > raw.len() {
                return Err(JsError::new(&format!("turn {k}: samples {from}..{to} are not inside the recording")));
            }
            if !raw[from..to].iter().flatten().chain(&t_s[from - 1..to]).all(|v| v.is_finite()) {
                // Before the still ends are cut: a NaN anywhere in the turn is an error, not trimmed away.
                return Err(JsError::new(&format!("turn {k} holds NaN samples or times")));
            }
            let g = &gravity[6 * k..6 * k + 6];
            let mut turn = Turn {
                gyr_rad_s: gyr_rad_s[from..to].to_vec(),
                // Each sample holds the rate since the one before it.
                dt_s: (from..to).map(|i| t_s[i] - t_s[i - 1]).collect(),
                gravity_before: [g[0], g[1], g[2]],
                gravity_after: [g[3], g[4], g[5]],
            };
            trim_to_motion(&mut turn, sigma_rad_s);
            turns.push(turn);
        }
        let fit = calibrate_turns(&turns).map_err(js_err)?;
        let (sensitivity_pct, misalignment_deg) =
            axis_errors(&fit.gain).ok_or_else(|| JsError::new("the fitted gyroscope matrix is singular"))?;
        self.fit.calibration.gain = fit.gain;
        Ok(GyroGainJs { fit, sensitivity_pct, misalignment_deg })
    }
}

/// G fitted from the turns between still poses, and what it says per axis.
#[wasm_bindgen]
pub struct GyroGainJs {
    fit: GyroRotationFit,
    sensitivity_pct: [f64; 3],
    misalignment_deg: [f64; 3],
}

#[wasm_bindgen]
impl GyroGainJs {
    /// G, row-major.
    pub fn gain(&self) -> Vec<f64> {
        self.fit.gain.as_flattened().to_vec()
    }
    /// Each raw axis's sensitivity error, % (+3: it reads 3 % high).
    #[wasm_bindgen(js_name = sensitivityPct)]
    pub fn sensitivity_pct(&self) -> Vec<f64> {
        self.sensitivity_pct.to_vec()
    }
    /// Each raw axis's misalignment from the accelerometer's axis, °.
    #[wasm_bindgen(js_name = misalignmentDeg)]
    pub fn misalignment_deg(&self) -> Vec<f64> {
        self.misalignment_deg.to_vec()
    }
    /// RMS gravity-direction residual over the turns, °, with G = I and with the fit.
    #[wasm_bindgen(getter, js_name = residualBeforeDeg)]
    pub fn residual_before_deg(&self) -> f64 {
        self.fit.residual_before_deg
    }
    #[wasm_bindgen(getter, js_name = residualAfterDeg)]
    pub fn residual_after_deg(&self) -> f64 {
        self.fit.residual_after_deg
    }
    #[wasm_bindgen(getter, js_name = turnsUsed)]
    pub fn turns_used(&self) -> usize {
        self.fit.turns_used
    }
}

/// Gyroscope offset and σ from samples at rest (`radSPerRaw`: 1 for rad/s input).
#[wasm_bindgen(js_name = calibrateGyroscope)]
pub fn calibrate_gyroscope(gyr_raw: &[f64], rad_s_per_raw: f64, deadband: bool) -> Result<GyroCalibrationJs, JsError> {
    let s = GyroSettings { rad_s_per_raw, deadband, ..Default::default() };
    gyroscope::calibrate(&points(gyr_raw)?, &s).map(|fit| GyroCalibrationJs { fit }).map_err(js_err)
}

/// A magnetometer calibration: `calibrated = softIron · (raw − hardIron)`.
#[wasm_bindgen]
pub struct MagCalibrationJs {
    calibration: MagCalibration,
    quality: MagQuality,
}

#[wasm_bindgen]
impl MagCalibrationJs {
    /// Hard iron, raw unit.
    #[wasm_bindgen(js_name = hardIron)]
    pub fn hard_iron(&self) -> Vec<f64> {
        self.calibration.hard_iron.to_vec()
    }
    /// Soft-iron matrix, 3×3 row-major.
    #[wasm_bindgen(js_name = softIron)]
    pub fn soft_iron(&self) -> Vec<f64> {
        self.calibration.soft_iron.iter().flatten().copied().collect()
    }
    /// Fitted field magnitude, raw unit.
    #[wasm_bindgen(getter)]
    pub fn field(&self) -> f64 {
        self.calibration.field_raw
    }
    /// "general", "axis_aligned" or "sphere".
    #[wasm_bindgen(getter)]
    pub fn model(&self) -> String {
        self.calibration.model.name().to_string()
    }
    /// `[fit_error_pct, spread_before_pct, spread_after_pct, coverage_pct,
    /// hard_iron_pct_of_field, points_used, outliers_removed]` (see docs/calibration.md).
    pub fn quality(&self) -> Vec<f64> {
        let q = &self.quality;
        vec![
            q.fit_error_pct,
            q.spread_before_pct,
            q.spread_after_pct,
            q.coverage_pct,
            q.hard_iron_pct_of_field,
            q.points_used as f64,
            q.outliers_removed as f64,
        ]
    }
    pub fn warnings(&self) -> Vec<String> {
        self.quality.warnings()
    }
    /// Calibrate samples (3 per sample, raw unit).
    /// The largest share of the full scale (raw unit, e.g. 32768 counts) the raw readings reach
    /// on an axis, %, and the warning when it is above the limit ('' otherwise).
    #[wasm_bindgen(js_name = rangeUsedPct)]
    pub fn range_used_pct(&self, full_scale_raw: f64) -> f64 {
        self.calibration.range_used_pct(full_scale_raw)
    }
    #[wasm_bindgen(js_name = rangeWarning)]
    pub fn range_warning(&self, full_scale_raw: f64) -> String {
        crate::calibration::quality::range_warning(self.range_used_pct(full_scale_raw)).unwrap_or_default()
    }
    pub fn apply(&self, mag_raw: &[f64]) -> Vec<f64> {
        apply_all(mag_raw, |v| self.calibration.apply(v))
    }
}

/// Hard and soft iron from points of a module turned through all orientations. `model`:
/// "" (by coverage), "general", "axis_aligned" or "sphere"; `targetRadius`: the calibrated
/// field magnitude (e.g. 1, or the local field in µT), undefined = the fitted field.
#[wasm_bindgen(js_name = calibrateMagnetometer)]
pub fn calibrate_magnetometer(
    mag_raw: &[f64],
    model: &str,
    target_radius: Option<f64>,
) -> Result<MagCalibrationJs, JsError> {
    let model = match model {
        "" => None,
        m => Some(
            MagModel::parse(m)
                .ok_or_else(|| JsError::new(&format!("unknown model '{m}' (general, axis_aligned, sphere)")))?,
        ),
    };
    let target = target_radius.map_or(TargetRadius::FitField, TargetRadius::Field);
    let fit = magnetometer::calibrate(&points(mag_raw)?, &MagSettings { model, target, ..Default::default() })
        .map_err(js_err)?;
    Ok(MagCalibrationJs { calibration: fit.calibration, quality: fit.quality })
}

/// A calibration set being put together; `toJson()` gives the document. (Reading one back
/// is `JSON.parse` in JavaScript; its coefficients go to the `apply…` functions below.)
#[wasm_bindgen]
pub struct CalibrationSetJs {
    set: CalibrationSet,
}

#[wasm_bindgen]
impl CalibrationSetJs {
    /// An empty set; `createdUtc` is ISO 8601 (e.g. `new Date().toISOString()`).
    #[wasm_bindgen(constructor)]
    pub fn new(device_id: &str, created_utc: &str) -> CalibrationSetJs {
        Self {
            set: CalibrationSet { device_id: device_id.into(), created_utc: created_utc.into(), ..Default::default() },
        }
    }
    /// Read a set (`marg-calibration/1`); the error names what is missing or wrong.
    #[wasm_bindgen(js_name = fromJson)]
    pub fn from_json(text: &str) -> Result<CalibrationSetJs, JsError> {
        CalibrationSet::from_json(text).map(|set| Self { set }).map_err(|e| JsError::new(&e))
    }
    #[wasm_bindgen(js_name = toJson)]
    pub fn to_json(&self) -> String {
        self.set.to_json().pretty()
    }
    #[wasm_bindgen(getter, js_name = deviceId)]
    pub fn device_id(&self) -> String {
        self.set.device_id.clone()
    }
    /// Which sections the set holds: `[accelerometer, gyroscope, magnetometer]`.
    pub fn sections(&self) -> Vec<u8> {
        vec![
            self.set.accelerometer.is_some() as u8,
            self.set.gyroscope.is_some() as u8,
            self.set.magnetometer.is_some() as u8,
        ]
    }
    /// The module's calibration block with this set's sections put in (wire order of CAL_SET,
    /// docs/protocol.md): `current` the coefficients in force (33 of a format-1 block, whose
    /// gyroscope matrix is the identity, or 42 of a format-2 one), `currentFlags` their flags.
    /// Returns 43 values: the 42 coefficients of a format-2 block, then the flags.
    #[wasm_bindgen(js_name = deviceBlock)]
    pub fn device_block(&self, current: &[f64], current_flags: u16) -> Result<Vec<f64>, JsError> {
        let mut padded = current.to_vec();
        if padded.len() == DEVICE_COEFFICIENTS_FORMAT_1 {
            padded.extend(IDENTITY_GAIN.as_flattened());
        }
        let current: [f64; DEVICE_COEFFICIENTS] = coefficients(&padded, "current")?;
        let (k, flags) = self.set.device_block(&current, current_flags).map_err(|e| JsError::new(&e))?;
        Ok(k.iter().copied().chain([f64::from(flags)]).collect())
    }
    /// `range` in g (e.g. 2 for ±2 g), undefined when unknown.
    #[wasm_bindgen(js_name = setAccelerometer)]
    pub fn set_accelerometer(&mut self, c: &AccelCalibrationJs, raw_unit: &str, range: Option<f64>) {
        self.set.accelerometer = Some(AccelSection {
            info: info(raw_unit, range, "g", "g"),
            calibration: c.calibration,
            quality: Some(c.quality),
        });
    }
    /// `range` in °/s.
    #[wasm_bindgen(js_name = setGyroscope)]
    pub fn set_gyroscope(&mut self, c: &GyroCalibrationJs, raw_unit: &str, range: Option<f64>) {
        self.set.gyroscope = Some(GyroSection::from_fit(info(raw_unit, range, "dps", "rad/s"), &c.fit));
    }
    /// `range` in gauss; `outputUnit` e.g. "µT" or "unit field".
    #[wasm_bindgen(js_name = setMagnetometer)]
    pub fn set_magnetometer(&mut self, c: &MagCalibrationJs, raw_unit: &str, range: Option<f64>, output_unit: &str) {
        self.set.magnetometer = Some(MagSection {
            info: info(raw_unit, range, "gauss", output_unit),
            calibration: c.calibration,
            quality: Some(c.quality),
        });
    }
}

fn coefficients<const N: usize>(values: &[f64], name: &str) -> Result<[f64; N], JsError> {
    <[f64; N]>::try_from(values).map_err(|_| JsError::new(&format!("{name} needs {N} values, got {}", values.len())))
}

/// Calibrate accelerometer samples with stored coefficients: `matrix` the 4×3 X row-major
/// (a set's `accelerometer.matrix` flattened), `sigmaG` 3 values (used by the dead band).
#[wasm_bindgen(js_name = applyAccelerometer)]
pub fn apply_accelerometer(
    matrix: &[f64],
    sigma_g: &[f64],
    deadband: bool,
    acc_raw: &[f64],
) -> Result<Vec<f64>, JsError> {
    let m: [f64; 12] = coefficients(matrix, "matrix")?;
    let c = AccelCalibration {
        matrix: [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]], [m[9], m[10], m[11]]],
        sigma_g: coefficients(sigma_g, "sigmaG")?,
        deadband,
    };
    Ok(apply_all(acc_raw, |v| c.apply(v)))
}

/// Calibrate gyroscope samples with stored coefficients (offset and σ in the raw unit).
#[wasm_bindgen(js_name = applyGyroscope)]
pub fn apply_gyroscope(
    offset: &[f64],
    sigma: &[f64],
    rad_s_per_raw: f64,
    deadband: bool,
    gyr_raw: &[f64],
) -> Result<Vec<f64>, JsError> {
    let c = GyroCalibration {
        offset: coefficients(offset, "offset")?,
        sigma: coefficients(sigma, "sigma")?,
        rad_s_per_raw,
        deadband,
        gain: IDENTITY_GAIN,
    };
    Ok(apply_all(gyr_raw, |v| c.apply(v)))
}

/// Calibrate magnetometer samples with stored coefficients: `hardIron` 3 values, `softIron`
/// the 3×3 matrix row-major.
#[wasm_bindgen(js_name = applyMagnetometer)]
pub fn apply_magnetometer(hard_iron: &[f64], soft_iron: &[f64], mag_raw: &[f64]) -> Result<Vec<f64>, JsError> {
    let m: [f64; 9] = coefficients(soft_iron, "softIron")?;
    let c = MagCalibration {
        hard_iron: coefficients(hard_iron, "hardIron")?,
        soft_iron: [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]],
        ..MagCalibration::identity()
    };
    Ok(apply_all(mag_raw, |v| c.apply(v)))
}

/// Which of the 100 equal-area sphere cells (the coverage measure) hold at least one of the
/// directions (`x, y, z` interleaved, any length): 1 per cell hit.
#[wasm_bindgen(js_name = sphereCellsHit)]
pub fn sphere_cells_hit(xyz: &[f64]) -> Result<Vec<u8>, JsError> {
    let p = points(xyz)?;
    Ok(cells_hit(p.into_iter().filter(|v| v.iter().all(|c| c.is_finite()) && v != &[0.0; 3])).map(u8::from).to_vec())
}

/// Unit vectors at the middles of the 100 cells (`x, y, z` interleaved), for drawing them.
#[wasm_bindgen(js_name = sphereCellCentres)]
pub fn sphere_cell_centres() -> Vec<f64> {
    (0..SPHERE_CELLS).flat_map(cell_centre).collect()
}
