//! `npm run bench:calibration` — accuracy of the accelerometer calibrations on simulated
//! LSM9DS0 sensors with the error model of issue 23 (gains ±4 %, cross-axis ±2°, offsets
//! ±150 mg, 3 mg rms noise, whole LSB, still poses of 1.5 s at 100 Hz): the norm fit over
//! still poses (accelerometer_poses.rs) beside the paper's six-face fit (accelerometer.rs) on
//! the same poses. Each line: worst and median over the sensors of the worst | |g| − 1 | in
//! 1000 random orientations, and the norm fit's own predicted worst. Then the gyroscope's
//! sensitivity and cross-axis fit from the turns between still poses (gyroscope_rotations.rs):
//! sensitivity errors ±3 %, cross-axis ±1°, noise 0.005 rad/s; the worst |G·K·ω − ω| / |ω|.

use nalgebra::Matrix3;
use wasm_fusion::calibration::accelerometer::calibrate_windows;
use wasm_fusion::calibration::accelerometer_poses::{calibrate_poses, missing_directions, PoseSettings};
use wasm_fusion::calibration::gyroscope_rotations::calibrate_turns;
use wasm_fusion::calibration::static_windows::StaticWindow;
use wasm_fusion::testkit::accelerometer_simulation::{tilted_poses, AccelSensor, LSB_PER_G};
use wasm_fusion::testkit::gyroscope_simulation::{simulated_turns, GyroSensor};
use wasm_fusion::testkit::seeded_rng::SplitMix64;

const SENSORS: u64 = 100;
const ORIENTATIONS: usize = 1000;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn line(name: &str, errors: &mut [f64]) {
    if errors.is_empty() {
        println!("{name:<58} no fit");
        return;
    }
    let worst = errors.iter().cloned().fold(0.0, f64::max);
    println!("{name:<58} worst {:>6.3} %   median {:>6.3} %   ({} sensors)", worst, median(errors), errors.len());
}

fn main() {
    println!("accelerometer, | |g| − 1 | over {ORIENTATIONS} orientations, {SENSORS} simulated sensors each");
    for tilt_deg in [0.0, 3.0, 5.0] {
        let (mut norm, mut predicted, mut six_same, mut six_only) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for seed in 0..SENSORS {
            let mut rng = SplitMix64::new(23_000 + seed);
            let sensor = AccelSensor::random(&mut rng, 0.04, 2.0, 0.15);
            let poses = tilted_poses(&mut rng, tilt_deg);
            let windows: Vec<StaticWindow> = poses.iter().map(|g| sensor.window(&mut rng, *g, 150)).collect();
            if let Ok(fit) = calibrate_poses(&windows, LSB_PER_G, &PoseSettings::default()) {
                norm.push(100.0 * sensor.worst_magnitude_error(&mut rng, &fit.calibration, ORIENTATIONS));
                predicted.push(fit.quality.predicted_worst_pct);
            }
            if let Ok((cal, _)) = calibrate_windows(&windows, LSB_PER_G, false) {
                six_same.push(100.0 * sensor.worst_magnitude_error(&mut rng, &cal, ORIENTATIONS));
            }
            if let Ok((cal, _)) = calibrate_windows(&windows[..6], LSB_PER_G, false) {
                six_only.push(100.0 * sensor.worst_magnitude_error(&mut rng, &cal, ORIENTATIONS));
            }
        }
        println!("poses within {tilt_deg}° of the 6 faces and 8 corners:");
        line("  norm fit, 14 poses", &mut norm);
        line("  norm fit, its predicted worst (3σ)", &mut predicted);
        line("  six-face fit, the same 14 poses (corners not used)", &mut six_same);
        line("  six-face fit, the 6 face poses only", &mut six_only);
    }
    for count in [12, 14, 20] {
        let (mut norm, mut predicted, mut refused) = (Vec::new(), Vec::new(), 0);
        for seed in 0..SENSORS {
            let mut rng = SplitMix64::new(24_000 + seed);
            let sensor = AccelSensor::random(&mut rng, 0.04, 2.0, 0.15);
            let windows: Vec<StaticWindow> = (0..count)
                .map(|_| {
                    let g = rng.unit_vector();
                    sensor.window(&mut rng, g, 150)
                })
                .collect();
            match calibrate_poses(&windows, LSB_PER_G, &PoseSettings::default()) {
                Ok(fit) => {
                    norm.push(100.0 * sensor.worst_magnitude_error(&mut rng, &fit.calibration, ORIENTATIONS));
                    predicted.push(fit.quality.predicted_worst_pct);
                }
                Err(_) => refused += 1,
            }
        }
        println!("{count} fully random poses ({refused} refused):");
        line("  norm fit", &mut norm);
        line("  norm fit, its predicted worst (3σ)", &mut predicted);
    }
    // Random poses as the wizard takes them: more until every target direction has one (and
    // at least 12).
    let (mut norm, mut predicted, mut counts) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 0..SENSORS {
        let mut rng = SplitMix64::new(26_000 + seed);
        let sensor = AccelSensor::random(&mut rng, 0.04, 2.0, 0.15);
        let mut directions: Vec<[f64; 3]> = Vec::new();
        while directions.len() < 12 || !missing_directions(&directions).is_empty() {
            directions.push(rng.unit_vector());
        }
        let windows: Vec<StaticWindow> = directions.iter().map(|g| sensor.window(&mut rng, *g, 150)).collect();
        counts.push(windows.len() as f64);
        if let Ok(fit) = calibrate_poses(&windows, LSB_PER_G, &PoseSettings::default()) {
            norm.push(100.0 * sensor.worst_magnitude_error(&mut rng, &fit.calibration, ORIENTATIONS));
            predicted.push(fit.quality.predicted_worst_pct);
        }
    }
    println!("random poses until every face and corner direction has one (median {} poses):", median(&mut counts));
    line("  norm fit", &mut norm);
    line("  norm fit, its predicted worst (3σ)", &mut predicted);
    println!("gyroscope sensitivity ±3 %, cross-axis ±1°, {SENSORS} simulated sensors, worst |G·K·ω − ω| / |ω|:");
    for poses in [8, 14] {
        let (mut before, mut after, mut refused) = (Vec::new(), Vec::new(), 0);
        for seed in 0..SENSORS {
            let mut rng = SplitMix64::new(25_000 + seed);
            let sensor = GyroSensor::random(&mut rng, 0.03, 1.0);
            let turns = simulated_turns(&mut rng, &sensor, poses);
            before.push(100.0 * sensor.worst_relative_error(&Matrix3::identity()));
            match calibrate_turns(&turns) {
                Ok(fit) => after.push(100.0 * sensor.worst_relative_error(&Matrix3::from_fn(|r, c| fit.gain[r][c]))),
                Err(_) => refused += 1,
            }
        }
        println!("{poses} still poses, {} turns between them ({refused} refused):", poses - 1);
        line("  uncalibrated", &mut before);
        line("  after the fit", &mut after);
    }
}
