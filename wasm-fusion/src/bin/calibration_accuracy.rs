//! `npm run bench:calibration` — accuracy of the accelerometer calibrations on simulated
//! LSM9DS0 sensors with the error model of issue 23 (gains ±4 %, cross-axis ±2°, offsets
//! ±150 mg, 3 mg rms noise, whole LSB, still poses of 1.5 s at 100 Hz): the norm fit over
//! still poses (accelerometer_poses.rs) beside the paper's six-face fit (accelerometer.rs) on
//! the same poses. Each line: worst and median over the sensors of the worst | |g| − 1 | in
//! 1000 random orientations, and the norm fit's own predicted worst. Then the gyroscope's
//! sensitivity and cross-axis fit from the turns between still poses (gyroscope_rotations.rs):
//! sensitivity errors ±3 %, cross-axis ±1°, noise 0.005 rad/s; the worst |G·K·ω − ω| / |ω|, on
//! the first bench's turns (random axes, only the turns' samples) and on the wizard's session
//! (its directions and order, the start-up offset's error, the still halves of the poses).
//!
//! Options: `--seed-base N` adds N to every seed (a second set of sensors and sessions: what is
//! tuned on one set is checked on another); `--gyro` the gyroscope only; `--diagnose` the
//! gyroscope error budget (each noise source and the geometry switched off or changed in turn).

use nalgebra::Matrix3;
use wasm_fusion::calibration::accelerometer::calibrate_windows;
use wasm_fusion::calibration::accelerometer_poses::{calibrate_poses, missing_directions, PoseSettings};
use wasm_fusion::calibration::gyroscope_rotations::calibrate_turns;
use wasm_fusion::calibration::static_windows::StaticWindow;
use wasm_fusion::testkit::accelerometer_simulation::{tilted_poses, AccelSensor, LSB_PER_G};
use wasm_fusion::testkit::gyroscope_simulation::{GyroSensor, TurnPath, TurnSimulation};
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

fn accelerometer(seed_base: u64) {
    println!("accelerometer, | |g| − 1 | over {ORIENTATIONS} orientations, {SENSORS} simulated sensors each");
    for tilt_deg in [0.0, 3.0, 5.0] {
        let (mut norm, mut predicted, mut six_same, mut six_only) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for seed in 0..SENSORS {
            let mut rng = SplitMix64::new(seed_base + 23_000 + seed);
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
            let mut rng = SplitMix64::new(seed_base + 24_000 + seed);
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
        let mut rng = SplitMix64::new(seed_base + 26_000 + seed);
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
}

/// Worst and median over the sensors of the worst |G·K·ω − ω| / |ω| after the fit of `sim`'s
/// turns between `poses` still poses.
fn gyro_line(name: &str, sim: &TurnSimulation, poses: usize, seed_base: u64) {
    let mut after = Vec::new();
    let mut refused = 0;
    for seed in 0..SENSORS {
        let mut rng = SplitMix64::new(seed_base + 25_000 + seed);
        let sensor = GyroSensor::random(&mut rng, 0.03, 1.0);
        let turns = sim.turns(&mut rng, &sensor, poses);
        match calibrate_turns(&turns) {
            Ok(fit) => after.push(100.0 * sensor.worst_relative_error(&Matrix3::from_fn(|r, c| fit.gain[r][c]))),
            Err(_) => refused += 1,
        }
    }
    let refused = if refused > 0 { format!(", {refused} refused") } else { String::new() };
    line(&format!("{name}{refused}"), &mut after);
}

fn gyroscope(seed_base: u64, diagnose: bool) {
    println!("gyroscope sensitivity ±3 %, cross-axis ±1°, {SENSORS} simulated sensors, worst |G·K·ω − ω| / |ω|:");
    let mut before = Vec::new();
    for seed in 0..SENSORS {
        let mut rng = SplitMix64::new(seed_base + 25_000 + seed);
        before.push(100.0 * GyroSensor::random(&mut rng, 0.03, 1.0).worst_relative_error(&Matrix3::identity()));
    }
    line("  uncalibrated", &mut before);
    let random = TurnSimulation::RANDOM_AXES;
    let wizard = TurnSimulation::WIZARD;
    println!("random axes (each turn two rotations of 45–90°, only the turns' samples, exact offset):");
    gyro_line("  8 still poses, 7 turns", &random, 8, seed_base);
    gyro_line("  14 still poses, 13 turns", &random, 14, seed_base);
    println!("the wizard's session (its 14 directions in order, tilted ≤ 5°, spun ≤ ±45°, 150 °/s, 1.5 s poses):");
    let startup_offset = TurnSimulation { offset_from_still_poses: false, trim_to_motion: false, ..wizard };
    let untrimmed = TurnSimulation { trim_to_motion: false, ..wizard };
    gyro_line("  14 poses, the start-up offset, integrated middle to middle", &startup_offset, 14, seed_base);
    gyro_line("  14 poses, + the offset again from the still poses", &untrimmed, 14, seed_base);
    gyro_line("  14 poses, + the turns' still ends cut (the wizard)", &wizard, 14, seed_base);
    gyro_line("  12 poses, the wizard", &wizard, 12, seed_base);
    gyro_line("  20 poses, the wizard", &wizard, 20, seed_base);
    if !diagnose {
        return;
    }
    println!("error budget, 14 poses (each line changes one thing):");
    let quiet_gravity = |s: TurnSimulation| TurnSimulation { gravity_noise: 0.0, ..s };
    let quiet_gyro = |s: TurnSimulation| TurnSimulation { gyr_noise_rad_s: 0.0, ..s };
    // The same noise density (rad/s/√Hz) at another sample rate.
    let at_rate = |s: TurnSimulation, hz: f64| TurnSimulation {
        rate_hz: hz,
        gyr_noise_rad_s: s.gyr_noise_rad_s * (hz / s.rate_hz).sqrt(),
        ..s
    };
    for (name, sim) in [("random axes", random), ("wizard", wizard)] {
        println!("{name}:");
        gyro_line("  (a) gravity directions noise-free", &quiet_gravity(sim), 14, seed_base);
        gyro_line("  (b) gyroscope noise-free", &quiet_gyro(sim), 14, seed_base);
        gyro_line("  (b) both noise-free: integration and fit alone", &quiet_gyro(quiet_gravity(sim)), 14, seed_base);
        gyro_line("  (b) 50 Hz, same noise density", &at_rate(sim, 50.0), 14, seed_base);
        gyro_line("  (b) 200 Hz, same noise density", &at_rate(sim, 200.0), 14, seed_base);
        gyro_line("  (c) 28 poses, 27 turns", &sim, 28, seed_base);
        gyro_line(
            "  (c) gravity noise ÷ 2 (poses held 6 s)",
            &TurnSimulation { gravity_noise: sim.gravity_noise / 2.0, ..sim },
            14,
            seed_base,
        );
    }
    println!("wizard only:");
    let exact =
        TurnSimulation { offset_error_rad_s: 0.0, offset_from_still_poses: false, trim_to_motion: false, ..wizard };
    gyro_line("  (b) the start-up offset only", &startup_offset, 14, seed_base);
    gyro_line("  (b) the start-up offset only, noise-free", &quiet_gyro(quiet_gravity(startup_offset)), 14, seed_base);
    gyro_line("  (b) exact offset", &exact, 14, seed_base);
    gyro_line("  (b) exact offset, noise-free", &quiet_gyro(quiet_gravity(exact)), 14, seed_base);
    if let TurnPath::WizardDirections { tilt_deg, peak_dps, .. } = wizard.path {
        let no_spin =
            TurnSimulation { path: TurnPath::WizardDirections { tilt_deg, spin_deg: 0.0, peak_dps }, ..wizard };
        gyro_line("  (c) no spin about the vertical", &no_spin, 14, seed_base);
        let fast = TurnSimulation {
            path: TurnPath::WizardDirections { tilt_deg, spin_deg: 45.0, peak_dps: 2.0 * peak_dps },
            ..wizard
        };
        gyro_line("  (c) 300 °/s peak (shorter turns)", &fast, 14, seed_base);
    }
}

fn main() {
    let (mut seed_base, mut gyro_only, mut diagnose) = (0u64, false, false);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seed-base" => match args.next().and_then(|v| v.parse().ok()) {
                Some(v) => seed_base = v,
                None => {
                    eprintln!("--seed-base needs a whole number");
                    std::process::exit(2);
                }
            },
            "--gyro" => gyro_only = true,
            "--diagnose" => diagnose = true,
            other => {
                eprintln!("unknown option {other}: use --seed-base N, --gyro, --diagnose");
                std::process::exit(2);
            }
        }
    }
    println!("seed base {seed_base}");
    if !gyro_only {
        accelerometer(seed_base);
    }
    gyroscope(seed_base, diagnose);
}
