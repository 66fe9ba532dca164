//! Madgwick test vectors for the firmware (tests/vectors/madgwick/*.json at the repository
//! root): input samples and the orientation after every step of the published equations in f64
//! (`published_f64`, β = 0.12 rad/s, magnetometer on), the reference. Both f32 forms follow it
//! within the same 5e-5 per quaternion component: the firmware's port
//! (firmware/src/app/madgwick.c, firmware/tests/test_madgwick.c) and this crate's default f32
//! step (checked here). Generated and checked here so they cannot drift;
//! `UPDATE_VECTORS=1 cargo test --test madgwick_vectors` rewrites them.

use std::path::PathBuf;

use nalgebra::Vector3;
use serde_json::{json, Value};
use wasm_fusion::filters::madgwick::{Madgwick, MadgwickSettings};
use wasm_fusion::filters::{MargSample, OrientationFilter};
use wasm_fusion::orientation::{EulerZyx, Orientation};

const B_NWU_UT: [f64; 3] = [20.0, 0.0, -40.0];

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors/madgwick")
}

fn f32v(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

/// Inputs are rounded to f32 before the Rust filter sees them, so both sides start from the
/// same numbers.
fn round(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| x as f32 as f64)
}

struct Step {
    t_us: u64,
    acc: [f64; 3],
    gyr: [f64; 3],
    mag: Option<[f64; 3]>,
}

/// The reference: the published equations in f64.
const REFERENCE: MadgwickSettings = MadgwickSettings {
    beta: 0.12,
    zeta: 0.0,
    use_magnetometer: true,
    legacy_half_field_reference: false,
    max_gap_s: 1.0,
    published_f64: true,
};

fn run(description: &str, steps: &[Step]) -> Value {
    let mut f = Madgwick::new(REFERENCE);
    let mut out = Vec::new();
    for s in steps {
        let sample = MargSample {
            t_s: s.t_us as f64 * 1e-6,
            acc_m_s2: round(s.acc),
            gyr_rad_s: round(s.gyr),
            mag_ut: s.mag.map(round).unwrap_or([f64::NAN; 3]),
        };
        let flags = f.update(&sample);
        let q = f.orientation();
        out.push(json!({
            "t_us": s.t_us,
            "acc": f32v(&sample.acc_m_s2),
            "gyr": f32v(&sample.gyr_rad_s),
            "mag": s.mag.map(|m| f32v(&round(m))),
            "quat_wxyz": [q.w, q.i, q.j, q.k],
            "flags": flags,
        }));
    }
    json!({ "description": description, "beta": REFERENCE.beta, "steps": out })
}

/// Ideal readings plus a gyroscope bias and small deterministic noise, as a real sensor has:
/// an exact, noise-free input would hold the filter at its fixed point, where the normalised
/// gradient is round-off whose direction differs between f64 and f32.
fn measure(truth: &Orientation, w: Vector3<f64>) -> ([f64; 3], [f64; 3], [f64; 3]) {
    thread_local!(static SEED: std::cell::Cell<u64> = const { std::cell::Cell::new(0x2545_F491_4F6C_DD1D) });
    let noise = |scale: f64| -> Vector3<f64> {
        Vector3::from_fn(|_, _| {
            SEED.with(|s| {
                let x = s.get().wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                s.set(x);
                ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * scale
            })
        })
    };
    let acc = truth.inverse() * Vector3::new(0.0, 0.0, 9.81) + noise(0.02);
    let mag = truth.inverse() * Vector3::from(B_NWU_UT) + noise(0.3);
    let gyr = w + Vector3::new(0.01, -0.02, 0.005) + noise(0.003);
    (acc.into(), gyr.into(), mag.into())
}

/// Every case starts from a first sample 5–10° away from the truth: started exactly at its
/// fixed point, the normalised gradient is round-off noise whose direction differs between
/// f64 and f32 (real sensor noise hides this on the device).
fn cases() -> Vec<(&'static str, Value)> {
    let mut v = Vec::new();
    let off = |q: &Orientation, deg: f64| {
        *q * Orientation::from_scaled_axis(Vector3::new(1.0, 0.5, -0.7).normalize() * deg.to_radians())
    };

    // Start tilted, then still: the start-up orientation and the fixed point.
    let truth = EulerZyx::from_degrees(120.0, -30.0, 45.0).to_orientation();
    let steps: Vec<Step> = (0..50)
        .map(|i| {
            let (acc, gyr, mag) = measure(&if i == 0 { off(&truth, 8.0) } else { truth }, Vector3::zeros());
            Step { t_us: 1_000_000 + i * 10_000, acc, gyr, mag: Some(mag) }
        })
        .collect();
    v.push(("still_tilted", run("first sample 8° off, then still at yaw 120°, pitch −30°, roll 45°; 100 Hz", &steps)));

    // Rotating at a constant rate with a consistent field, from a start that is 10° off.
    let w = Vector3::new(0.3, -0.2, 0.5);
    let mut truth = EulerZyx::from_degrees(10.0, 5.0, 0.0).to_orientation();
    let mut steps = Vec::new();
    let (acc, _, mag) = measure(&Orientation::identity(), w);
    steps.push(Step { t_us: 0, acc, gyr: w.into(), mag: Some(mag) });
    for i in 1..400u64 {
        truth *= Orientation::from_scaled_axis(w * 0.01);
        let (acc, gyr, mag) = measure(&truth, w);
        steps.push(Step { t_us: i * 10_000, acc, gyr, mag: Some(mag) });
    }
    v.push(("rotating_from_wrong_start", run("constant rate (0.3, −0.2, 0.5) rad/s, start 10° off, 100 Hz, 4 s; every case: gyroscope bias (0.01, −0.02, 0.005) rad/s and small noise", &steps)));

    // IMU only (no magnetometer), with a gyroscope bias: the 6D filter.
    let truth = EulerZyx::from_degrees(0.0, 20.0, -10.0).to_orientation();
    let steps: Vec<Step> = (0..200)
        .map(|i| {
            let (acc, gyr, _) = measure(&if i == 0 { off(&truth, 10.0) } else { truth }, Vector3::zeros());
            Step { t_us: i * 20_000, acc, gyr, mag: None }
        })
        .collect();
    v.push(("imu_only_biased", run("no magnetometer, 50 Hz", &steps)));

    // Irregular steps and a gap: the time guard holds the orientation over a gap > 1 s.
    let truth = EulerZyx::from_degrees(-45.0, 0.0, 30.0).to_orientation();
    let times = [0u64, 10_000, 25_000, 30_000, 2_030_000, 2_040_000, 2_040_000, 2_050_000, 2_070_000];
    let steps: Vec<Step> = times
        .iter()
        .map(|&t| {
            let (acc, _, mag) = measure(&if t == 0 { off(&truth, 5.0) } else { truth }, Vector3::zeros());
            Step { t_us: t, acc, gyr: [0.2, 0.1, -0.3], mag: Some(mag) }
        })
        .collect();
    v.push(("irregular_steps_and_gap", run("irregular steps, a 2 s gap and a repeated timestamp", &steps)));
    v
}

#[test]
fn madgwick_vectors_on_disk_match_the_filter() {
    let d = dir();
    let cases = cases();
    if std::env::var_os("UPDATE_VECTORS").is_some() {
        std::fs::create_dir_all(&d).unwrap();
        for (name, v) in &cases {
            std::fs::write(d.join(format!("{name}.json")), serde_json::to_string(v).unwrap() + "\n").unwrap();
        }
    }
    for (name, v) in &cases {
        let text = std::fs::read_to_string(d.join(format!("{name}.json")))
            .unwrap_or_else(|e| panic!("{name}: {e} (UPDATE_VECTORS=1 writes it)"));
        let disk: Value = serde_json::from_str(&text).unwrap();
        // Compare as text parsed back, as the firmware test reads it (f32 → decimal → f64).
        let v: Value = serde_json::from_str(&serde_json::to_string(v).unwrap()).unwrap();
        assert_eq!(disk, v, "{name}.json differs from the filter (UPDATE_VECTORS=1 regenerates)");
    }
}

#[test]
fn the_f32_filter_follows_the_vectors_as_closely_as_the_firmware_must() {
    // The same check as firmware/tests/test_madgwick.c, on this crate's default (f32) filter.
    assert_eq!(
        MadgwickSettings { published_f64: true, ..Default::default() },
        REFERENCE,
        "the vectors are made with the default settings but the f64 form"
    );
    let mut worst = 0.0f64;
    for (name, v) in cases() {
        let mut worst_case = 0.0f64;
        let mut f = Madgwick::new(MadgwickSettings::default());
        for (k, st) in v["steps"].as_array().unwrap().iter().enumerate() {
            let v3 = |x: &Value| [0, 1, 2].map(|i| x[i].as_f64().unwrap());
            let sample = MargSample {
                t_s: st["t_us"].as_u64().unwrap() as f64 * 1e-6,
                acc_m_s2: v3(&st["acc"]),
                gyr_rad_s: v3(&st["gyr"]),
                mag_ut: if st["mag"].is_null() { [f64::NAN; 3] } else { v3(&st["mag"]) },
            };
            assert_eq!(u64::from(f.update(&sample)), st["flags"].as_u64().unwrap(), "{name} step {k}: flags");
            let q = f.orientation();
            let want = [0, 1, 2, 3].map(|i| st["quat_wxyz"][i].as_f64().unwrap());
            let dot: f64 = [q.w, q.i, q.j, q.k].iter().zip(&want).map(|(a, b)| a * b).sum();
            let sign = dot.signum();
            for (i, (a, b)) in [q.w, q.i, q.j, q.k].iter().zip(&want).enumerate() {
                let e = (sign * a - b).abs();
                worst = worst.max(e);
                worst_case = worst_case.max(e);
                assert!(e <= 5e-5, "{name} step {k}: q[{i}] = {a}, reference {b}");
            }
        }
        eprintln!("{name}: largest difference of the f32 filter {worst_case:.2e}");
    }
    assert!(worst > 0.0, "the default filter is the f32 form, so it cannot equal the f64 reference exactly");
    eprintln!("largest difference of the f32 filter from the f64 vectors: {worst:.2e}");
}
