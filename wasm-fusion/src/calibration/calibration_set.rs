//! A device's calibration as one JSON document (schema `marg-calibration/1`, described in
//! docs/calibration.md): the coefficients of each calibrated sensor with their units and the
//! sensor's range, the device id, the date, and the quality figures of each fit.
//!
//! ```json
//! {
//!   "schema": "marg-calibration/1",
//!   "device_id": "node-3", "created_utc": "2026-12-13T16:00:00Z",
//!   "accelerometer": { "raw_unit": "LSB", "range": 2, "range_unit": "g", "output_unit": "g",
//!                      "matrix": [[…3], […3], […3], […3]], "sigma_g": [3], "deadband": false,
//!                      "quality": { "residual_rms_mg": …, "max_magnitude_error_mg": …, "windows_used": 6 } },
//!   "gyroscope":     { "raw_unit": "LSB", "range": 245, "range_unit": "dps", "output_unit": "rad/s",
//!                      "rad_s_per_raw": …, "offset": [3], "sigma": [3], "deadband": true,
//!                      "quality": { "drift_rad_s": …, "samples": … } },
//!   "magnetometer":  { "raw_unit": "LSB", "range": 2, "range_unit": "gauss", "output_unit": "unit field",
//!                      "model": "general", "hard_iron": [3], "soft_iron": [[3], [3], [3]],
//!                      "field": …, "target_radius": 1,
//!                      "quality": { "fit_error_pct": …, "spread_before_pct": …, "spread_after_pct": …,
//!                                   "coverage_pct": …, "hard_iron_pct_of_field": …,
//!                                   "points_used": …, "outliers_removed": … } }
//! }
//! ```
//! Any of the three sensor sections may be absent. Unknown members are ignored on reading.

use super::accelerometer::{AccelCalibration, AccelQuality};
use super::gyroscope::{GyroCalibration, GyroFit, IDENTITY_GAIN};
use super::magnetometer::{MagCalibration, MagModel};
use super::quality::MagQuality;
use crate::json::Json;

/// The `schema` member of this version.
pub const SCHEMA: &str = "marg-calibration/1";

/// Units and range of one sensor, as recorded (free text units, e.g. "LSB", "µT", "g").
#[derive(Clone, Debug, PartialEq)]
pub struct SensorInfo {
    /// Unit of the raw samples the coefficients apply to.
    pub raw_unit: String,
    /// Full-scale range the sensor was calibrated at (e.g. 2 for ±2 g), if known.
    pub range: Option<f64>,
    /// Unit of `range` ("g", "dps", "gauss").
    pub range_unit: String,
    /// Unit of the calibrated output.
    pub output_unit: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct AccelSection {
    pub info: SensorInfo,
    pub calibration: AccelCalibration,
    pub quality: Option<AccelQuality>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct GyroSection {
    pub info: SensorInfo,
    pub calibration: GyroCalibration,
    /// `(drift_rad_s, samples)` of the fit.
    pub quality: Option<(f64, usize)>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MagSection {
    pub info: SensorInfo,
    pub calibration: MagCalibration,
    pub quality: Option<MagQuality>,
}

/// A device's calibration.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CalibrationSet {
    pub device_id: String,
    /// ISO 8601 UTC time of the calibration (the caller's clock; see [`iso8601_utc`]).
    pub created_utc: String,
    pub accelerometer: Option<AccelSection>,
    pub gyroscope: Option<GyroSection>,
    pub magnetometer: Option<MagSection>,
}

impl GyroSection {
    pub fn from_fit(info: SensorInfo, fit: &GyroFit) -> Self {
        Self { info, calibration: fit.calibration, quality: Some((fit.drift_rad_s, fit.samples)) }
    }
}

fn obj(members: Vec<(&str, Json)>) -> Json {
    Json::Obj(members.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

fn rows<const N: usize>(m: &[[f64; 3]; N]) -> Json {
    Json::Arr(m.iter().map(|r| Json::nums(r)).collect())
}

fn info_members(i: &SensorInfo) -> Vec<(&'static str, Json)> {
    vec![
        ("raw_unit", Json::Str(i.raw_unit.clone())),
        ("range", i.range.map_or(Json::Null, Json::Num)),
        ("range_unit", Json::Str(i.range_unit.clone())),
        ("output_unit", Json::Str(i.output_unit.clone())),
    ]
}

/// The JSON of an accelerometer calibration (without units or quality).
pub fn accel_json(c: &AccelCalibration) -> Vec<(&'static str, Json)> {
    vec![("matrix", rows(&c.matrix)), ("sigma_g", Json::nums(&c.sigma_g)), ("deadband", Json::Bool(c.deadband))]
}

pub fn accel_quality_json(q: &AccelQuality) -> Json {
    obj(vec![
        ("residual_rms_mg", Json::Num(q.residual_rms_mg)),
        ("max_magnitude_error_mg", Json::Num(q.max_magnitude_error_mg)),
        ("windows_used", Json::Num(q.windows_used as f64)),
    ])
}

/// The gyroscope section; `gain` (G, 3 rows) only when it is not the identity, so a set without
/// a sensitivity fit reads as before in any reader of the layout.
pub fn gyro_json(c: &GyroCalibration) -> Vec<(&'static str, Json)> {
    let mut v = vec![
        ("rad_s_per_raw", Json::Num(c.rad_s_per_raw)),
        ("offset", Json::nums(&c.offset)),
        ("sigma", Json::nums(&c.sigma)),
        ("deadband", Json::Bool(c.deadband)),
    ];
    if c.gain != IDENTITY_GAIN {
        v.push(("gain", rows(&c.gain)));
    }
    v
}

pub fn mag_json(c: &MagCalibration) -> Vec<(&'static str, Json)> {
    vec![
        ("model", Json::Str(c.model.name().into())),
        ("hard_iron", Json::nums(&c.hard_iron)),
        ("soft_iron", rows(&c.soft_iron)),
        ("field", Json::Num(c.field_raw)),
        ("target_radius", Json::Num(c.target_radius)),
    ]
}

pub fn mag_quality_json(q: &MagQuality) -> Json {
    obj(vec![
        ("fit_error_pct", Json::Num(q.fit_error_pct)),
        ("spread_before_pct", Json::Num(q.spread_before_pct)),
        ("spread_after_pct", Json::Num(q.spread_after_pct)),
        ("coverage_pct", Json::Num(q.coverage_pct)),
        ("hard_iron_pct_of_field", Json::Num(q.hard_iron_pct_of_field)),
        ("points_used", Json::Num(q.points_used as f64)),
        ("outliers_removed", Json::Num(q.outliers_removed as f64)),
        ("warnings", Json::Arr(q.warnings().into_iter().map(Json::Str).collect())),
    ])
}

fn section(info: &SensorInfo, coefficients: Vec<(&'static str, Json)>, quality: Option<Json>) -> Json {
    let mut m = info_members(info);
    m.extend(coefficients);
    if let Some(q) = quality {
        m.push(("quality", q));
    }
    obj(m)
}

impl CalibrationSet {
    pub fn to_json(&self) -> Json {
        let mut m = vec![
            ("schema", Json::Str(SCHEMA.into())),
            ("device_id", Json::Str(self.device_id.clone())),
            ("created_utc", Json::Str(self.created_utc.clone())),
        ];
        if let Some(a) = &self.accelerometer {
            m.push((
                "accelerometer",
                section(&a.info, accel_json(&a.calibration), a.quality.as_ref().map(accel_quality_json)),
            ));
        }
        if let Some(g) = &self.gyroscope {
            let q = g
                .quality
                .map(|(drift, n)| obj(vec![("drift_rad_s", Json::Num(drift)), ("samples", Json::Num(n as f64))]));
            m.push(("gyroscope", section(&g.info, gyro_json(&g.calibration), q)));
        }
        if let Some(s) = &self.magnetometer {
            m.push((
                "magnetometer",
                section(&s.info, mag_json(&s.calibration), s.quality.as_ref().map(mag_quality_json)),
            ));
        }
        obj(m)
    }

    /// Read a calibration set; errors name the member that is missing or wrong.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let root = Json::parse(text)?;
        if root.get("schema").and_then(Json::as_str) != Some(SCHEMA) {
            return Err(format!("not a calibration set: the schema member is not \"{SCHEMA}\""));
        }
        let text_of = |v: &Json, k: &str| v.get(k).and_then(Json::as_str).map(str::to_string).unwrap_or_default();
        let mut set = CalibrationSet {
            device_id: text_of(&root, "device_id"),
            created_utc: text_of(&root, "created_utc"),
            ..Default::default()
        };
        if let Some(a) = root.get("accelerometer") {
            let r = Reader { v: a, section: "accelerometer" };
            let m = r.rows::<4>("matrix")?;
            set.accelerometer = Some(AccelSection {
                info: r.info(),
                calibration: AccelCalibration { matrix: m, sigma_g: r.vec3("sigma_g")?, deadband: r.bool("deadband")? },
                quality: a
                    .get("quality")
                    .map(|q| {
                        let q = Reader { v: q, section: "accelerometer.quality" };
                        Ok::<_, String>(AccelQuality {
                            residual_rms_mg: q.num("residual_rms_mg")?,
                            max_magnitude_error_mg: q.num("max_magnitude_error_mg")?,
                            windows_used: q.num("windows_used")? as usize,
                        })
                    })
                    .transpose()?,
            });
        }
        if let Some(g) = root.get("gyroscope") {
            let r = Reader { v: g, section: "gyroscope" };
            set.gyroscope = Some(GyroSection {
                info: r.info(),
                calibration: GyroCalibration {
                    offset: r.vec3("offset")?,
                    sigma: r.vec3("sigma")?,
                    rad_s_per_raw: r.num("rad_s_per_raw")?,
                    deadband: r.bool("deadband")?,
                    // A file without it (written before the sensitivity fit): the identity.
                    gain: if g.get("gain").is_some() { r.rows::<3>("gain")? } else { IDENTITY_GAIN },
                },
                quality: g
                    .get("quality")
                    .map(|q| {
                        let q = Reader { v: q, section: "gyroscope.quality" };
                        Ok::<_, String>((q.num("drift_rad_s")?, q.num("samples")? as usize))
                    })
                    .transpose()?,
            });
        }
        if let Some(s) = root.get("magnetometer") {
            let r = Reader { v: s, section: "magnetometer" };
            let model = s
                .get("model")
                .and_then(Json::as_str)
                .and_then(MagModel::parse)
                .ok_or("magnetometer.model must be general, axis_aligned or sphere")?;
            set.magnetometer = Some(MagSection {
                info: r.info(),
                calibration: MagCalibration {
                    hard_iron: r.vec3("hard_iron")?,
                    soft_iron: r.rows::<3>("soft_iron")?,
                    field_raw: r.num("field")?,
                    target_radius: r.num("target_radius")?,
                    model,
                },
                quality: s
                    .get("quality")
                    .map(|q| {
                        let q = Reader { v: q, section: "magnetometer.quality" };
                        Ok::<_, String>(MagQuality {
                            fit_error_pct: q.num("fit_error_pct")?,
                            spread_before_pct: q.num("spread_before_pct")?,
                            spread_after_pct: q.num("spread_after_pct")?,
                            coverage_pct: q.num("coverage_pct")?,
                            hard_iron_pct_of_field: q.num("hard_iron_pct_of_field")?,
                            points_used: q.num("points_used")? as usize,
                            outliers_removed: q.num("outliers_removed")? as usize,
                        })
                    })
                    .transpose()?,
            });
        }
        Ok(set)
    }
}

/// Coefficients of the module's calibration block (CAL_SET / CALIBRATION, docs/protocol.md), in
/// its wire order: accelerometer X (12, g per count) and σ (3, g), gyroscope offset (3) and σ (3)
/// in counts, magnetometer MR (9, to the unit sphere) and MR0 (3, counts), then format 2's
/// gyroscope matrix G (9, row-major; the identity for a format-1 block).
pub const DEVICE_COEFFICIENTS: usize = 42;
/// The coefficients of a format-1 block (the first 33 of [`DEVICE_COEFFICIENTS`]).
pub const DEVICE_COEFFICIENTS_FORMAT_1: usize = 33;

/// The raw unit of a section fitted to a module's raw counts (the only ones a module takes).
pub const RAW_COUNTS: &str = "LSB";

/// Dead band flags of the block: bit 0 accelerometer, bit 1 gyroscope.
pub const DEVICE_FLAG_ACC_DEADBAND: u16 = 1;
pub const DEVICE_FLAG_GYR_DEADBAND: u16 = 2;

impl CalibrationSet {
    /// The module's calibration block with this set's sections put in: `current` is the block
    /// in force (the sections this set lacks keep its values). Every section must have been
    /// fitted to the module's raw counts; the magnetometer is rescaled to the unit sphere the
    /// firmware works with.
    pub fn device_block(
        &self,
        current: &[f64; DEVICE_COEFFICIENTS],
        current_flags: u16,
    ) -> Result<([f64; DEVICE_COEFFICIENTS], u16), String> {
        let counts = |info: &SensorInfo, name: &str| {
            if info.raw_unit == RAW_COUNTS {
                Ok(())
            } else {
                Err(format!("the {name} calibration was fitted to data in \"{}\", not to the module's raw counts: it cannot be sent to a module", info.raw_unit))
            }
        };
        let (mut k, mut flags) = (*current, current_flags);
        let mut put = |at: usize, values: &[f64]| k[at..at + values.len()].copy_from_slice(values);
        if let Some(a) = &self.accelerometer {
            counts(&a.info, "accelerometer")?;
            put(0, a.calibration.matrix.as_flattened());
            put(12, &a.calibration.sigma_g);
            flags = set_flag(flags, DEVICE_FLAG_ACC_DEADBAND, a.calibration.deadband);
        }
        if let Some(g) = &self.gyroscope {
            counts(&g.info, "gyroscope")?;
            put(15, &g.calibration.offset);
            put(18, &g.calibration.sigma);
            put(33, g.calibration.gain.as_flattened());
            flags = set_flag(flags, DEVICE_FLAG_GYR_DEADBAND, g.calibration.deadband);
        }
        if let Some(m) = &self.magnetometer {
            counts(&m.info, "magnetometer")?;
            let unit = 1.0 / m.calibration.target_radius;
            let mr: Vec<f64> = m.calibration.soft_iron.as_flattened().iter().map(|v| v * unit).collect();
            put(21, &mr);
            put(30, &m.calibration.hard_iron);
        }
        if let Some(i) = k.iter().position(|v| !v.is_finite()) {
            return Err(format!("coefficient {i} of the calibration block is not a finite number"));
        }
        Ok((k, flags))
    }
}

fn set_flag(flags: u16, bit: u16, on: bool) -> u16 {
    if on {
        flags | bit
    } else {
        flags & !bit
    }
}

/// Typed access to the members of one section, with errors that name them.
struct Reader<'a> {
    v: &'a Json,
    section: &'a str,
}

impl Reader<'_> {
    fn num(&self, k: &str) -> Result<f64, String> {
        self.v
            .get(k)
            .and_then(Json::as_f64)
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{}.{k} must be a number", self.section))
    }
    fn bool(&self, k: &str) -> Result<bool, String> {
        self.v.get(k).and_then(Json::as_bool).ok_or_else(|| format!("{}.{k} must be true or false", self.section))
    }
    fn vec3(&self, k: &str) -> Result<[f64; 3], String> {
        let err = || format!("{}.{k} must be 3 numbers", self.section);
        vec3_of(self.v.get(k).ok_or_else(err)?).ok_or_else(err)
    }
    fn rows<const N: usize>(&self, k: &str) -> Result<[[f64; 3]; N], String> {
        let err = || format!("{}.{k} must be {N} rows of 3 numbers", self.section);
        let a = self.v.get(k).and_then(Json::as_array).filter(|a| a.len() == N).ok_or_else(err)?;
        let mut out = [[0.0; 3]; N];
        for (o, r) in out.iter_mut().zip(a) {
            *o = vec3_of(r).ok_or_else(err)?;
        }
        Ok(out)
    }
    fn info(&self) -> SensorInfo {
        let s = |k: &str| self.v.get(k).and_then(Json::as_str).unwrap_or("").to_string();
        SensorInfo {
            raw_unit: s("raw_unit"),
            range: self.v.get("range").and_then(Json::as_f64),
            range_unit: s("range_unit"),
            output_unit: s("output_unit"),
        }
    }
}

/// Three finite numbers from a JSON array.
pub fn vec3_of(v: &Json) -> Option<[f64; 3]> {
    let a = v.as_array().filter(|a| a.len() == 3)?;
    let x = [a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?];
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// ISO 8601 UTC text (`YYYY-MM-DDThh:mm:ssZ`) of a Unix time in seconds (Howard Hinnant's
/// civil-from-days algorithm; no date crate needed).
pub fn iso8601_utc(unix_s: i64) -> String {
    let (days, secs) = (unix_s.div_euclid(86_400), unix_s.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", secs / 3600, secs / 60 % 60, secs % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_block_puts_the_sections_in_wire_order() {
        let mut set = example();
        set.magnetometer.as_mut().unwrap().info.raw_unit = RAW_COUNTS.into();
        let current: [f64; DEVICE_COEFFICIENTS] = std::array::from_fn(|i| 1000.0 + i as f64);
        let (k, flags) = set.device_block(&current, DEVICE_FLAG_ACC_DEADBAND).unwrap();
        assert_eq!(k[0..3], [6.1e-5, 1e-7, -2e-7]);
        assert_eq!(k[9..12], [0.01, -0.02, 0.03]);
        assert_eq!(k[12], 0.003);
        assert_eq!(k[15..18], [12.0, -30.5, 4.25]);
        assert_eq!(k[18], 30.0);
        assert!((k[21] - 1.01 / 48.2).abs() < 1e-15, "MR rescaled to the unit sphere");
        assert_eq!(k[30..33], [10.0, -20.0, 5.5]);
        assert_eq!(k[33..36], [1.02, 0.004, -0.003], "G after the magnetometer (format 2)");
        assert_eq!(flags, DEVICE_FLAG_GYR_DEADBAND, "acc dead band off, gyro on");
        // A set without a gyroscope keeps the module's values, G included.
        set.gyroscope = None;
        let (k, _) = set.device_block(&current, 0).unwrap();
        assert_eq!(k[15..21], current[15..21]);
        assert_eq!(k[33..42], current[33..42]);
        // A fit to other data than counts is refused with its unit named.
        set.magnetometer.as_mut().unwrap().info.raw_unit = "µT".into();
        assert!(set.device_block(&current, 0).unwrap_err().contains("\"µT\""));
    }

    fn example() -> CalibrationSet {
        let info = |raw: &str, range: f64, unit: &str, out: &str| SensorInfo {
            raw_unit: raw.into(),
            range: Some(range),
            range_unit: unit.into(),
            output_unit: out.into(),
        };
        CalibrationSet {
            device_id: "node-3".into(),
            created_utc: iso8601_utc(1_797_120_000),
            accelerometer: Some(AccelSection {
                info: info("LSB", 2.0, "g", "g"),
                calibration: AccelCalibration {
                    matrix: [[6.1e-5, 1e-7, -2e-7], [0.0, 6.2e-5, 0.0], [3e-7, 0.0, 6.0e-5], [0.01, -0.02, 0.03]],
                    sigma_g: [0.003, 0.0031, 0.0029],
                    deadband: false,
                },
                quality: Some(AccelQuality { residual_rms_mg: 0.4, max_magnitude_error_mg: 0.5, windows_used: 6 }),
            }),
            gyroscope: Some(GyroSection {
                info: info("LSB", 245.0, "dps", "rad/s"),
                calibration: GyroCalibration {
                    offset: [12.0, -30.5, 4.25],
                    sigma: [30.0, 31.0, 29.0],
                    rad_s_per_raw: 1.527e-4,
                    deadband: true,
                    gain: [[1.02, 0.004, -0.003], [-0.002, 0.985, 0.006], [0.003, -0.005, 1.01]],
                },
                quality: Some((0.001, 200)),
            }),
            magnetometer: Some(MagSection {
                info: info("µT", 4.0, "gauss", "µT"),
                calibration: MagCalibration {
                    hard_iron: [10.0, -20.0, 5.5],
                    soft_iron: [[1.01, 0.02, 0.0], [0.02, 0.98, 0.01], [0.0, 0.01, 1.0]],
                    field_raw: 48.2,
                    target_radius: 48.2,
                    model: MagModel::General,
                },
                quality: Some(MagQuality {
                    fit_error_pct: 1.1,
                    spread_before_pct: 20.0,
                    spread_after_pct: 1.0,
                    coverage_pct: 87.0,
                    hard_iron_pct_of_field: 48.0,
                    points_used: 990,
                    outliers_removed: 10,
                }),
            }),
        }
    }

    #[test]
    fn round_trip() {
        let set = example();
        let text = set.to_json().pretty();
        assert_eq!(CalibrationSet::from_json(&text).unwrap(), set);
        assert!(text.contains("\"created_utc\": \"2026-12-13T00:00:00Z\""), "{text}");
        let partial = CalibrationSet { accelerometer: None, magnetometer: None, ..set };
        assert_eq!(CalibrationSet::from_json(&partial.to_json().pretty()).unwrap(), partial);
    }

    #[test]
    fn a_file_without_the_gyroscope_gain_reads_as_the_identity() {
        let mut set = example();
        let text = set.to_json().pretty();
        assert!(text.contains("\"gain\""), "{text}");
        set.gyroscope.as_mut().unwrap().calibration.gain = IDENTITY_GAIN;
        let old = set.to_json().pretty();
        assert!(!old.contains("\"gain\""), "an identity G is not written (the layout of files before it)");
        assert_eq!(CalibrationSet::from_json(&old).unwrap(), set);
        let bad = text.replacen("\"gain\": [", "\"gain\": [[1, 2], ", 1);
        assert_eq!(CalibrationSet::from_json(&bad).unwrap_err(), "gyroscope.gain must be 3 rows of 3 numbers");
    }

    #[test]
    fn errors_name_the_member() {
        let mut j = example().to_json().pretty();
        j = j.replacen("\"hard_iron\": [10, -20, 5.5]", "\"hard_iron\": [10, -20]", 1);
        assert_eq!(CalibrationSet::from_json(&j).unwrap_err(), "magnetometer.hard_iron must be 3 numbers");
        assert!(CalibrationSet::from_json("{\"schema\": \"other\"}").unwrap_err().contains("not a calibration set"));
    }

    #[test]
    fn dates() {
        assert_eq!(iso8601_utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso8601_utc(951_782_400 + 3_723), "2000-02-29T01:02:03Z");
    }
}
