//! Benchmark of the modules' time base (npm run bench:sync): three modules whose clocks run
//! −40, 0 and +40 ppm, 30 min of session, aligned (1) by time-sync beacons over a jittered link
//! and (2) by taps at the start and the end alone; prints the residual misalignment between the
//! modules (ms, at the end and the largest over the session) and the joint-angle error that
//! misalignment causes on the simulated arm and leg (RMS over the session, °).
//!
//! The clocks and the link are simulated here (`sync_event_simulation`, the beacon model below);
//! `npm run bench:sync -- --qemu` (scripts/bench-sync-qemu.mjs) measures the beacons on three QEMU
//! modules in real time and uses `--shifts-ms` for their joint-angle error. Every figure is
//! measured on seeds the fits were not tuned on; `--seeds N` averages more of them.
//!
//! `--shifts-ms "a,b,c;a,b,c;…"`: the joint-angle error alone, for misalignments measured
//! elsewhere (ms late of the proximal, middle and distal module, one triple per instant of the
//! session): what `npm run bench:sync -- --qemu` measures on three QEMU modules.
//!
//! `cargo run --release --features testkit --bin clock_sync [-- --seeds N | --shifts-ms …]`

use wasm_fusion::body::joint_angles::{limb_angles_deg, segments_from_angles_deg};
use wasm_fusion::body::segment_chain::{Limb, Side};
use wasm_fusion::sync::clock_fit::{ClockFitSettings, ClockFitter};
use wasm_fusion::sync::session_alignment::align_session;
use wasm_fusion::testkit::limb_simulation::{simulate_limb, LimbSimSettings};
use wasm_fusion::testkit::seeded_rng::SplitMix64;
use wasm_fusion::testkit::sync_event_simulation::{tapped_session, TapSession};

const SESSION_S: f64 = 1800.0;
const PPM: [f64; 3] = [-40.0, 0.0, 40.0];
/// Host time of the session's true time 0, µs (Unix time, as the app's beacons carry).
const HOST_T0_US: f64 = 1_765_962_000_000_000.0;

/// Each module's clock at true time t: `t · (1 + ppm) + boot offset`.
fn clock_s(t_s: f64, ppm: f64, boot_s: f64) -> f64 {
    t_s * (1.0 + ppm * 1e-6) + boot_s
}

/// The beacon link: 15 ms at least, an exponential jitter of mean 40 ms, and 5 % of beacons held
/// up 0.2–0.5 s more (a Bluetooth retransmission).
fn latency_s(rng: &mut SplitMix64) -> f64 {
    let mut l = 0.015 + 0.040 * -(1.0 - rng.uniform()).ln();
    if rng.uniform() < 0.05 {
        l += rng.range(0.2, 0.5);
    }
    l
}

/// Misalignment of each module against module 1 (0 ppm) at true times `at_s`, s, by beacons.
fn beacon_residuals(seed: u64, at_s: &[f64]) -> Vec<[f64; 3]> {
    let mut rng = SplitMix64::new(seed);
    let boots: Vec<f64> = (0..3).map(|_| rng.range(5.0, 60.0)).collect();
    let maps: Vec<_> = (0..3)
        .map(|m| {
            let mut f = ClockFitter::new(ClockFitSettings::default());
            let mut t = 1.0;
            while t < SESSION_S {
                let device_s = clock_s(t + latency_s(&mut rng), PPM[m], boots[m]);
                f.push((HOST_T0_US + t * 1e6) as u64, (device_s * 1e6) as u64);
                t += 1.0;
            }
            f.fit().expect("beacons").map
        })
        .collect();
    at_s.iter()
        .map(|&t| {
            let host_s: Vec<f64> =
                (0..3).map(|m| maps[m].host_us((clock_s(t, PPM[m], boots[m]) * 1e6) as u64) * 1e-6).collect();
            [host_s[0] - host_s[1], 0.0, host_s[2] - host_s[1]]
        })
        .collect()
}

/// The same by taps alone: modules 0 and 2 against module 1, each pair a tapped session.
fn tap_residuals(seed: u64, at_s: &[f64]) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; at_s.len()];
    for (k, m) in [0usize, 2].into_iter().enumerate() {
        let session = TapSession {
            duration_s: SESSION_S,
            other_ppm: PPM[m] - PPM[1],
            other_offset_s: 0.3 * (k as f64 + 1.0),
            ..Default::default()
        };
        let (reference, other) = tapped_session(&session, seed * 10 + k as u64);
        let (rel_reference, rel_other) = (reference.from_first_sample(), other.from_first_sample());
        let clocks = [rel_reference.module_clock(), rel_other.module_clock()];
        let a = align_session(&clocks);
        for (i, &t) in at_s.iter().enumerate() {
            let ref_session = a[0].session_t_s(t - reference.t_s[0]);
            let other_session = a[1].session_t_s(clock_s(t, session.other_ppm, session.other_offset_s) - other.t_s[0]);
            out[i][m] = other_session - ref_session;
        }
    }
    out
}

/// What the starts alone leave: the drift, uncorrected (offsets assumed right at the start).
fn start_only_residuals(at_s: &[f64]) -> Vec<[f64; 3]> {
    at_s.iter().map(|&t| [t * (PPM[0] - PPM[1]) * 1e-6, 0.0, t * (PPM[2] - PPM[1]) * 1e-6]).collect()
}

/// RMS joint-angle error (°, all nine angles) on a simulated limb when segment k's data are
/// `shift_s[k]` late, over the limb's simulated movement.
fn joint_angle_rms_deg(limb: Limb, shifts: &[[f64; 3]], seed: u64) -> f64 {
    let sim = simulate_limb(&LimbSimSettings::new(limb, Side::Right, 100.0, seed));
    let (t, angles) = (&sim.t_s, &sim.angles_deg);
    let at = |time: f64| -> [f64; 9] {
        let i = t.partition_point(|&x| x <= time).clamp(1, t.len() - 1);
        let f = ((time - t[i - 1]) / (t[i] - t[i - 1])).clamp(0.0, 1.0);
        std::array::from_fn(|j| angles[i - 1][j] + f * (angles[i][j] - angles[i - 1][j]))
    };
    let (mut sum, mut n) = (0.0, 0usize);
    for shift in shifts {
        for i in (0..t.len()).step_by(5) {
            let segs: [_; 3] =
                std::array::from_fn(|k| segments_from_angles_deg(limb, Side::Right, &at(t[i] + shift[k]))[k]);
            let got = limb_angles_deg(limb, Side::Right, &segs);
            for j in 0..9 {
                let mut d = got[j] - angles[i][j];
                d = (d + 180.0).rem_euclid(360.0) - 180.0;
                sum += d * d;
                n += 1;
            }
        }
    }
    (sum / n as f64).sqrt()
}

fn spread_ms(r: &[f64; 3]) -> f64 {
    let (lo, hi) = r.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    (hi - lo) * 1e3
}

/// `a,b,c;a,b,c;…` (ms) as shifts in s.
fn parse_shifts_ms(text: &str) -> Result<Vec<[f64; 3]>, String> {
    text.split(';')
        .map(|triple| {
            let v: Vec<f64> = triple
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{triple:?}: {e}"))?;
            match v[..] {
                [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok([a * 1e-3, b * 1e-3, c * 1e-3]),
                _ => Err(format!("{triple:?}: three finite numbers (ms) per instant")),
            }
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.iter().position(|a| a == "--seeds").and_then(|i| args.get(i + 1)?.parse().ok()).unwrap_or(3);
    if let Some(i) = args.iter().position(|a| a == "--shifts-ms") {
        let shifts = match args.get(i + 1).map(|t| parse_shifts_ms(t)) {
            Some(Ok(s)) => s,
            Some(Err(e)) => {
                eprintln!("clock_sync: --shifts-ms {e}");
                std::process::exit(2);
            }
            None => {
                eprintln!("clock_sync: --shifts-ms needs \"a,b,c;a,b,c;…\" (ms)");
                std::process::exit(2);
            }
        };
        let (mut arm, mut leg) = (0.0, 0.0);
        for seed in 0..seeds {
            arm += joint_angle_rms_deg(Limb::Upper, &shifts, 300 + seed) / seeds as f64;
            leg += joint_angle_rms_deg(Limb::Lower, &shifts, 400 + seed) / seeds as f64;
        }
        println!("arm RMS deg {arm:.3}");
        println!("leg RMS deg {leg:.3}");
        return;
    }
    // Once a minute over the session, and at its end.
    let at_s: Vec<f64> = (1..=30).map(|m| m as f64 * 60.0 - if m == 30 { 5.0 } else { 0.0 }).collect();
    println!("clock_sync: three modules at -40, 0, +40 ppm, {SESSION_S} s of session, {seeds} seeds");
    println!("  beacons: 1 Hz, latency 15 ms + exp(40 ms), 5 % delayed 0.2-0.5 s more");
    println!("  taps: 3 taps of the modules held together at the start and 10 s before the end");
    println!(
        "{:<12} {:>16} {:>16} {:>16} {:>16}",
        "alignment", "end spread ms", "max spread ms", "arm RMS deg", "leg RMS deg"
    );
    for (name, which) in [("beacons", 0), ("taps", 1), ("start only", 2)] {
        let (mut end, mut max, mut arm, mut leg) = (0.0f64, 0.0f64, 0.0, 0.0);
        for seed in 0..seeds {
            let r = match which {
                0 => beacon_residuals(1000 + seed, &at_s),
                1 => tap_residuals(2000 + seed, &at_s),
                _ => start_only_residuals(&at_s),
            };
            end = end.max(spread_ms(r.last().unwrap()));
            max = max.max(r.iter().map(spread_ms).fold(0.0, f64::max));
            // Proximal, middle, distal segment = modules 0, 1, 2 (the worst case: ±40 ppm apart).
            arm += joint_angle_rms_deg(Limb::Upper, &r, 300 + seed) / seeds as f64;
            leg += joint_angle_rms_deg(Limb::Lower, &r, 400 + seed) / seeds as f64;
        }
        println!("{name:<12} {end:>16.2} {max:>16.2} {arm:>16.3} {leg:>16.3}");
    }
}
