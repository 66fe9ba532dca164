//! The shared calibration test vectors for the C firmware (tests/vectors/calibration/*.json at
//! the repository root; format in the README there). Each file holds one sensor's
//! coefficients, as fitted here from a simulated LSM9DS0, and raw → calibrated samples
//! computed by this crate's `apply`. The test checks on every run that the files hold what
//! the code produces and that the files' own coefficients reproduce their outputs, so they
//! cannot drift.
//!
//! Regenerate after a deliberate change: `UPDATE_VECTORS=1 cargo test --release --lib calibration::vectors`.

use std::path::PathBuf;

use super::accelerometer::{self, AccelSettings};
use super::calibration_set::{accel_json, gyro_json, mag_json, vec3_of};
use super::gyroscope::{self, GyroSettings};
use super::magnetometer::{self, MagSettings, TargetRadius};
use super::static_windows::tests::recording;
use super::static_windows::Position;
use crate::json::Json;
use crate::testkit::seeded_rng::SplitMix64;

const FORMAT: &str = "marg-calibration-vectors/1";
/// |C − expected| allowed per component in the output unit; float32 arithmetic on int16
/// counts stays well inside it.
const FLOAT32_TOLERANCE: f64 = 1e-4;
/// How closely a regenerated file must match the stored one (the generator uses libm's
/// sin/cos/ln, whose last bit may differ between platforms).
const REGENERATION_TOLERANCE: f64 = 1e-9;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors/calibration")
}

fn int16(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| x.round().clamp(-32768.0, 32767.0))
}

/// One vector file: header, coefficients, cases `{raw, calibrated[, calibrated_deadband]}`.
fn file(
    sensor: &str,
    description: &str,
    model: &str,
    calibration: Vec<(&'static str, Json)>,
    cases: Vec<Json>,
) -> Json {
    Json::Obj(vec![
        ("format".into(), Json::Str(FORMAT.into())),
        ("sensor".into(), Json::Str(sensor.into())),
        ("description".into(), Json::Str(description.into())),
        ("model".into(), Json::Str(model.into())),
        ("tolerance".into(), Json::Num(FLOAT32_TOLERANCE)),
        ("calibration".into(), Json::Obj(calibration.into_iter().map(|(k, v)| (k.to_string(), v)).collect())),
        ("cases".into(), Json::Arr(cases)),
    ])
}

fn case(raw: [f64; 3], calibrated: [f64; 3], deadband: Option<[f64; 3]>) -> Json {
    let mut m = vec![("raw".to_string(), Json::nums(&raw)), ("calibrated".to_string(), Json::nums(&calibrated))];
    if let Some(d) = deadband {
        m.push(("calibrated_deadband".to_string(), Json::nums(&d)));
    }
    Json::Obj(m)
}

/// Accelerometer at ±2 g (0.061 mg/LSB) with gain, misalignment and offset errors,
/// calibrated from a simulated six-position recording.
fn accelerometer_vectors() -> Json {
    use super::accelerometer::tests::{Sensor, LSB_PER_G, NOISE_G};
    let mut rng = SplitMix64::new(0xACC);
    let sensor = Sensor::random(&mut rng);
    let readings: Vec<[f64; 3]> = Position::ALL.iter().map(|p| sensor.raw(p.reading_g())).collect();
    let (t, v) = recording(&mut rng, &readings, 100.0, 1.2, 1.0, NOISE_G * LSB_PER_G, 0.3 * LSB_PER_G);
    let v: Vec<[f64; 3]> = v.into_iter().map(int16).collect();
    let cal = accelerometer::calibrate(&t, &v, &AccelSettings::default())
        .expect("simulated recording calibrates")
        .calibration;
    let dead = accelerometer::AccelCalibration { deadband: true, ..cal };
    let mut raws: Vec<[f64; 3]> = readings.iter().map(|r| int16(*r)).collect();
    raws.push(int16(sensor.raw([0.0, 0.0, 0.0])));
    raws.push([0.0; 3]);
    raws.push([32767.0, -32768.0, 1.0]);
    raws.extend((0..12).map(|_| int16(sensor.raw(rng.unit_vector()))));
    let cases = raws.iter().map(|&r| case(r, cal.apply(r), Some(dead.apply(r)))).collect();
    file(
        "accelerometer",
        "LSM9DS0-like accelerometer at ±2 g (int16 counts), calibrated from a simulated six-position recording",
        "calibrated_g[c] = raw_x·matrix[0][c] + raw_y·matrix[1][c] + raw_z·matrix[2][c] + matrix[3][c]; calibrated_deadband: components with |calibrated_g[c]| < 3·sigma_g[c] are 0",
        accel_json(&cal),
        cases,
    )
}

/// Gyroscope at ±245 °/s with an offset; offset and σ in counts (as in the firmware's
/// calibration block), output in rad/s.
fn gyroscope_vectors() -> Json {
    let mut rng = SplitMix64::new(0x6F0);
    let offset = [rng.range(-300.0, 300.0), rng.range(-300.0, 300.0), rng.range(-300.0, 300.0)];
    // 0.3 °/s noise ≈ 34 counts at 8.75 m°/s per count.
    let still: Vec<[f64; 3]> = (0..200).map(|_| int16(offset.map(|o| o + 34.0 * rng.normal()))).collect();
    let settings = GyroSettings { rad_s_per_raw: 8.75e-3f64.to_radians(), ..Default::default() };
    let cal = gyroscope::calibrate(&still, &settings).expect("still samples calibrate").calibration;
    let plain = gyroscope::GyroCalibration { deadband: false, ..cal };
    let mut raws: Vec<[f64; 3]> = still[..8].to_vec();
    raws.push(int16(offset));
    raws.push([0.0; 3]);
    raws.push([32767.0, -32768.0, 1.0]);
    raws.extend((0..9).map(|_| int16(offset.map(|o| o + rng.range(-500.0, 500.0)))));
    let cases = raws.iter().map(|&r| case(r, plain.apply(r), Some(cal.apply(r)))).collect();
    file(
        "gyroscope",
        "LSM9DS0-like gyroscope at ±245 °/s (int16 counts), offset and σ (counts) from 2 s at rest; output in rad/s",
        "calibrated[a] = (raw[a] − offset[a])·rad_s_per_raw; calibrated_deadband: 0 where |raw[a] − offset[a]| < 3·sigma[a]",
        gyro_json(&cal),
        cases,
    )
}

/// The gyroscope of [`gyroscope_vectors`] with a sensitivity/misalignment matrix G fitted from
/// simulated turns between still poses (gyroscope_rotations.rs; the sensor ±3 % gains, ±1°
/// cross-axis): the model of a format-2 calibration block.
fn gyroscope_matrix_vectors() -> Json {
    use super::gyroscope_rotations::calibrate_turns;
    use crate::testkit::gyroscope_simulation::{simulated_turns, GyroSensor};
    let mut rng = SplitMix64::new(0x6F2);
    let sensor = GyroSensor::random(&mut rng, 0.03, 1.0);
    let gain = calibrate_turns(&simulated_turns(&mut rng, &sensor, 14)).expect("varied turns calibrate").gain;
    let offset = [rng.range(-300.0, 300.0), rng.range(-300.0, 300.0), rng.range(-300.0, 300.0)];
    let still: Vec<[f64; 3]> = (0..200).map(|_| int16(offset.map(|o| o + 34.0 * rng.normal()))).collect();
    let settings = GyroSettings { rad_s_per_raw: 8.75e-3f64.to_radians(), ..Default::default() };
    let cal = gyroscope::GyroCalibration {
        gain,
        ..gyroscope::calibrate(&still, &settings).expect("still samples calibrate").calibration
    };
    let plain = gyroscope::GyroCalibration { deadband: false, ..cal };
    let mut raws: Vec<[f64; 3]> = still[..6].to_vec();
    raws.push(int16(offset));
    raws.push([0.0; 3]);
    raws.push([32767.0, -32768.0, 1.0]);
    // One axis outside the dead band, the others inside: G still mixes the one into all three.
    raws.push(int16([offset[0] + 400.0, offset[1], offset[2]]));
    raws.extend((0..10).map(|_| int16(offset.map(|o| o + rng.range(-20000.0, 20000.0)))));
    let cases = raws.iter().map(|&r| case(r, plain.apply(r), Some(cal.apply(r)))).collect();
    file(
        "gyroscope",
        "LSM9DS0-like gyroscope at ±245 °/s (int16 counts) with ±3 % sensitivity and ±1° cross-axis errors: offset and σ (counts) from 2 s at rest, gain G from 13 simulated turns between still poses; output in rad/s (a format-2 block)",
        "d[a] = raw[a] − offset[a]; calibrated[r] = Σ_a gain[r][a]·d[a]·rad_s_per_raw; calibrated_deadband: d[a] = 0 where |d[a]| < 3·sigma[a], then the same",
        gyro_json(&cal),
        cases,
    )
}

/// Magnetometer at ±2 gauss (0.08 mgauss/LSB) with hard and soft iron, calibrated to a unit
/// sphere (what the firmware applies).
fn magnetometer_vectors() -> Json {
    use super::magnetometer::tests::{random_distortion, raw_points, Distortion};
    use nalgebra::Vector3;
    let mut rng = SplitMix64::new(0x3A6);
    let field_lsb = 0.5 / 0.08e-3; // 50 µT = 0.5 gauss
    let d =
        Distortion { hard: Vector3::new(0.9, -0.6, 0.5) * field_lsb, ..random_distortion(&mut rng, field_lsb, 0.0) };
    let pts: Vec<[f64; 3]> = raw_points(&mut rng, &d, field_lsb, 0.01, 500, |_| true).into_iter().map(int16).collect();
    let cal = magnetometer::calibrate(&pts, &MagSettings { target: TargetRadius::Unit, ..Default::default() })
        .expect("covered sphere calibrates")
        .calibration;
    let mut raws: Vec<[f64; 3]> = pts[..16].to_vec();
    raws.push(int16(cal.hard_iron));
    raws.push([0.0; 3]);
    raws.push([32767.0, -32768.0, 1.0]);
    let cases = raws.iter().map(|&r| case(r, cal.apply(r), None)).collect();
    file(
        "magnetometer",
        "LSM9DS0-like magnetometer at ±2 gauss (int16 counts) with hard iron 1.2× the field and soft iron, fitted from 500 points; unit-sphere output",
        "calibrated[r] = Σ_c soft_iron[r][c]·(raw[c] − hard_iron[c])",
        mag_json(&cal),
        cases,
    )
}

/// Numbers equal within `tol` relative, everything else exactly.
fn close(a: &Json, b: &Json, tol: f64) -> bool {
    match (a, b) {
        (Json::Num(x), Json::Num(y)) => (x - y).abs() <= tol * x.abs().max(y.abs()) + 1e-15,
        (Json::Arr(x), Json::Arr(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| close(p, q, tol)),
        (Json::Obj(x), Json::Obj(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|((k, p), (l, q))| k == l && close(p, q, tol))
        }
        _ => a == b,
    }
}

/// Apply a file's own coefficients to its raw samples, independently of the Rust types (the
/// way the C side reads the file), and compare with its outputs.
fn check_self_consistent(v: &Json) {
    let sensor = v.get("sensor").and_then(Json::as_str).unwrap();
    let c = v.get("calibration").unwrap();
    let rows =
        |k: &str| c.get(k).and_then(Json::as_array).unwrap().iter().map(|r| vec3_of(r).unwrap()).collect::<Vec<_>>();
    let v3 = |k: &str| vec3_of(c.get(k).unwrap()).unwrap();
    for case in v.get("cases").and_then(Json::as_array).unwrap() {
        let raw = vec3_of(case.get("raw").unwrap()).unwrap();
        let (plain, dead): ([f64; 3], Option<[f64; 3]>) = match sensor {
            "accelerometer" => {
                let (x, s) = (rows("matrix"), v3("sigma_g"));
                let g = [0, 1, 2].map(|k| raw[0] * x[0][k] + raw[1] * x[1][k] + raw[2] * x[2][k] + x[3][k]);
                (g, Some([0, 1, 2].map(|k| if g[k].abs() < 3.0 * s[k] { 0.0 } else { g[k] })))
            }
            "gyroscope" => {
                let (o, s, k) = (v3("offset"), v3("sigma"), c.get("rad_s_per_raw").and_then(Json::as_f64).unwrap());
                // G (format 2), or the identity when the file has none (format 1).
                let g = if c.get("gain").is_some() {
                    rows("gain")
                } else {
                    vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                };
                let mix = |d: [f64; 3]| {
                    let d = d.map(|x| x * k);
                    [0, 1, 2].map(|r| g[r][0] * d[0] + g[r][1] * d[1] + g[r][2] * d[2])
                };
                let d = [0, 1, 2].map(|a| raw[a] - o[a]);
                (mix(d), Some(mix([0, 1, 2].map(|a| if d[a].abs() < 3.0 * s[a] { 0.0 } else { d[a] }))))
            }
            _ => {
                let (m, h) = (rows("soft_iron"), v3("hard_iron"));
                let d = [0, 1, 2].map(|a| raw[a] - h[a]);
                ([0, 1, 2].map(|r| m[r][0] * d[0] + m[r][1] * d[1] + m[r][2] * d[2]), None)
            }
        };
        let expect = vec3_of(case.get("calibrated").unwrap()).unwrap();
        assert!(
            (0..3).all(|a| (plain[a] - expect[a]).abs() <= 1e-12 * expect[a].abs().max(1.0)),
            "{sensor} {raw:?}: {plain:?} vs {expect:?}"
        );
        if let Some(d) = dead {
            assert_eq!(Some(d), case.get("calibrated_deadband").and_then(vec3_of), "{sensor} {raw:?}");
        }
    }
}

#[test]
fn shared_calibration_vectors_are_current() {
    let update = std::env::var_os("UPDATE_VECTORS").is_some();
    for (name, v) in [
        ("accelerometer", accelerometer_vectors()),
        ("gyroscope", gyroscope_vectors()),
        ("gyroscope_matrix", gyroscope_matrix_vectors()),
        ("magnetometer", magnetometer_vectors()),
    ] {
        check_self_consistent(&v);
        let path = dir().join(format!("{name}.json"));
        if update {
            std::fs::create_dir_all(dir()).unwrap();
            std::fs::write(&path, v.pretty() + "\n").unwrap();
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!("{}: {e}; run UPDATE_VECTORS=1 cargo test --release --lib calibration::vectors", path.display())
        });
        let stored = Json::parse(&text).unwrap();
        check_self_consistent(&stored);
        assert!(close(&stored, &v, REGENERATION_TOLERANCE), "{} differs from what the code produces; if the change is deliberate run UPDATE_VECTORS=1 cargo test --release --lib calibration::vectors", path.display());
    }
}
