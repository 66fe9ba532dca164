//! Gyroscope sensitivity and misalignment from the turns between still poses (Tedaldi, Pretto &
//! Menegatti 2014, "A robust and easy to implement method for IMU calibration without external
//! equipments", ICRA, section IV.B): the rotation the calibrated gyroscope integrates between
//! two still poses must turn the gravity direction of the first pose into that of the second,
//! both measured by the calibrated accelerometer.
//!
//! Model: `ω_rad_s = G · (raw − offset) · rad_s_per_raw`, `offset` from the still start-up
//! (gyroscope.rs), `G` a general 3×3 matrix (scale errors, cross-axis terms and the small rotation
//! between the gyroscope's and the accelerometer's axes: 9 unknowns, all observable, since the
//! accelerometer fixes the frame). For each turn k → k+1 the samples of the turn are integrated
//! with `G` (one rotation step per sample, `exp(ω dt)`), giving `R_k`; the residual is
//! `ĝ_{k+1} − R_kᵀ ĝ_k` (unit gravity directions in sensor axes). `G` minimises the sum of the
//! squared residuals, each turn's weighted by its noise (the two poses' gravity noise plus the
//! gyroscope's random walk over the turn's duration, [`TurnNoise`]: a 180° flip integrated over
//! 4 s is noisier than a 70° tilt over 2.5 s), by Levenberg–Marquardt (numeric Jacobian, from
//! `G = I`). A turn about the
//! vertical does not move gravity and says nothing about the gain along it, so the turns must be
//! about varied axes; `JᵀJ` near singular is refused.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::levenberg_marquardt::{damped_step, StepOutcome};
use super::CalibrationError;

type Params = SVector<f64, 9>;

/// One turn between two still poses: the gyroscope samples of the turn (offset removed,
/// rad/s at the nominal sensitivity), the time step of each, and the calibrated accelerometer's
/// gravity direction at the pose before and after.
#[derive(Clone, Debug, PartialEq)]
pub struct Turn {
    pub gyr_rad_s: Vec<[f64; 3]>,
    pub dt_s: Vec<f64>,
    pub gravity_before: [f64; 3],
    pub gravity_after: [f64; 3],
}

/// The fitted sensitivity matrix and how well the turns agree.
#[derive(Clone, Debug, PartialEq)]
pub struct GyroRotationFit {
    /// `G`, row-major: ω = G · ω_nominal.
    pub gain: [[f64; 3]; 3],
    /// RMS over the turns of the gravity-direction residual, degrees, before (G = I) and after.
    pub residual_before_deg: f64,
    pub residual_after_deg: f64,
    pub turns_used: usize,
}

/// The noise of a turn's residual, per component: `2·gravity² + gyr_density² · duration`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnNoise {
    /// The gyroscope's rate noise density, rad/s/√Hz (its angle random walk).
    pub gyr_density_rad_s_sqrt_hz: f64,
    /// A still pose's gravity direction noise, per component (a 1.5 s mean of the accelerometer).
    pub gravity: f64,
}

impl TurnNoise {
    /// The LSM9DS0 at ±245 °/s (0.03 °/s/√Hz) and ±2 g (3 mg rms at 100 Hz, 1.5 s poses). Only
    /// the ratio of the two matters to the fit.
    pub const LSM9DS0: TurnNoise = TurnNoise { gyr_density_rad_s_sqrt_hz: 0.0005, gravity: 0.0003 };

    fn variance(&self, duration_s: f64) -> f64 {
        2.0 * self.gravity.powi(2) + self.gyr_density_rad_s_sqrt_hz.powi(2) * duration_s
    }
}

/// Each turn's weight: its noise relative to the first turn's (equal turns weigh exactly 1).
fn weights(turns: &[Turn], noise: &TurnNoise) -> Vec<f64> {
    let variance = |t: &Turn| noise.variance(t.dt_s.iter().sum());
    let reference = turns.first().map(variance).unwrap_or(1.0);
    turns.iter().map(|t| (reference / variance(t)).sqrt()).collect()
}

fn matrix(p: &Params) -> Matrix3<f64> {
    Matrix3::from_row_slice(p.as_slice())
}

/// The residuals of every turn (3 each) for gain `g`, each turn's times its weight.
fn residuals(g: &Matrix3<f64>, turns: &[Turn], weights: &[f64], out: &mut Vec<f64>) {
    out.clear();
    for (turn, weight) in turns.iter().zip(weights) {
        let mut q = UnitQuaternion::identity();
        for (w, dt) in turn.gyr_rad_s.iter().zip(&turn.dt_s) {
            q *= UnitQuaternion::from_scaled_axis(g * Vector3::from(*w) * *dt);
        }
        // q: the sensor's attitude at the end relative to the start; gravity (fixed in the world)
        // seen in the sensor's axes turns the other way.
        let predicted = q.inverse_transform_vector(&Vector3::from(turn.gravity_before).normalize());
        let measured = Vector3::from(turn.gravity_after).normalize();
        out.extend((measured - predicted).iter().map(|e| e * weight));
    }
}

fn cost(g: &Matrix3<f64>, turns: &[Turn], weights: &[f64], buf: &mut Vec<f64>) -> f64 {
    residuals(g, turns, weights, buf);
    buf.iter().map(|e| e * e).sum()
}

/// The gyroscope's offset left after the start-up offset was removed, as the still poses of the
/// session show it: a straight line in time, least squares over every sample of the poses (a
/// slow warm-up drift is followed). The start-up window is 2 s; a dozen poses of 1.5 s hold ten
/// times as many still samples, and the turns integrate the offset over 2–4 s each: its error
/// there was the largest of the fit's systematic errors (`npm run bench:calibration -- --diagnose`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualOffset {
    /// Mean time of the still samples, s.
    pub t_mean_s: f64,
    /// The offset at `t_mean_s`, rad/s.
    pub offset_rad_s: [f64; 3],
    /// Its change per second, rad/s².
    pub drift_rad_s2: [f64; 3],
}

impl ResidualOffset {
    pub fn at(&self, t_s: f64) -> Vector3<f64> {
        Vector3::from(self.offset_rad_s) + Vector3::from(self.drift_rad_s2) * (t_s - self.t_mean_s)
    }

    /// Subtract the offset from every sample.
    pub fn remove(&self, gyr_rad_s: &mut [[f64; 3]], t_s: &[f64]) {
        for (w, t) in gyr_rad_s.iter_mut().zip(t_s) {
            let b = self.at(*t);
            *w = [0, 1, 2].map(|a| w[a] - b[a]);
        }
    }
}

/// The residual offset over the still poses' samples `[from, to)` of `gyr_rad_s` (times `t_s`);
/// a constant when the poses span little time (one pose). A sample the gyroscope sees moving
/// ([`moving_samples`], σ `sigma_rad_s`) is left out: the accelerometer's still window can take in
/// the slow end of a turn. `None` without finite still samples.
pub fn residual_offset(
    gyr_rad_s: &[[f64; 3]],
    t_s: &[f64],
    still: &[(usize, usize)],
    sigma_rad_s: f64,
) -> Option<ResidualOffset> {
    let n_all = gyr_rad_s.len().min(t_s.len());
    let kept: Vec<(f64, Vector3<f64>)> = still
        .iter()
        .flat_map(|&(from, to)| {
            let (from, to) = (from.min(n_all), to.min(n_all));
            // Motion judged against the pose's median rate: whatever offset is left.
            let window = &gyr_rad_s[from..to];
            let median = Vector3::from_fn(|a, _| {
                let mut v: Vec<f64> = window.iter().map(|w| w[a]).filter(|x| x.is_finite()).collect();
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(0.0)
            });
            let moving = moving_samples(window, sigma_rad_s, median);
            (from..to).zip(moving).filter(|(_, m)| !m).map(|(i, _)| (t_s[i], Vector3::from(gyr_rad_s[i])))
        })
        .filter(|(t, w)| t.is_finite() && w.iter().all(|v| v.is_finite()))
        .collect();
    let n = kept.len();
    if n == 0 {
        return None;
    }
    let t_mean_s = kept.iter().map(|(t, _)| t).sum::<f64>() / n as f64;
    let mean = kept.iter().map(|(_, w)| w).sum::<Vector3<f64>>() / n as f64;
    let stt: f64 = kept.iter().map(|(t, _)| (t - t_mean_s).powi(2)).sum();
    let stw: Vector3<f64> = kept.iter().map(|(t, w)| (w - mean) * (t - t_mean_s)).sum();
    // Samples spread over less than ±1 s (one pose): no drift can be told from noise.
    let drift = if stt > n as f64 { stw / stt } else { Vector3::zeros() };
    Some(ResidualOffset { t_mean_s, offset_rad_s: mean.into(), drift_rad_s2: drift.into() })
}

/// Which samples the gyroscope sees moving: the mean rate over 0.1 s (10 samples at 100 Hz; the
/// rate taken as 100 Hz, the LSM9DS0's) around each differs from `rest_rad_s` by more than 6σ of
/// such a mean, σ the rate noise at rest (rad/s; ≈ 0.5 °/s for the LSM9DS0).
pub fn moving_samples(gyr_rad_s: &[[f64; 3]], sigma_rad_s: f64, rest_rad_s: Vector3<f64>) -> Vec<bool> {
    const HALF: usize = 5;
    let n = gyr_rad_s.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(HALF), (i + HALF + 1).min(n));
            let mean = gyr_rad_s[a..b].iter().map(|w| Vector3::from(*w)).sum::<Vector3<f64>>() / (b - a) as f64;
            (mean - rest_rad_s).norm() > 6.0 * sigma_rad_s / ((b - a) as f64).sqrt()
        })
        .collect()
}

/// Time kept before the first and after the last moving sample of a turn, s: covers a hand's slow
/// start and settling, which stay below the motion threshold for a few samples only.
pub const MOTION_MARGIN_S: f64 = 0.25;

/// Cut the still ends off a turn. The wizard cuts each turn from the middle of the pose before to
/// the middle of the pose after (a static window of the accelerometer takes in the slow end of a
/// turn); those still halves add only the gyroscope's noise, as much as the turn itself
/// (`npm run bench:calibration -- --diagnose`). The turn is kept from [`MOTION_MARGIN_S`] before
/// its first moving sample ([`moving_samples`], σ `sigma_rad_s`) to the margin after the last.
/// A turn with no moving sample is left whole.
pub fn trim_to_motion(turn: &mut Turn, sigma_rad_s: f64) {
    let n = turn.gyr_rad_s.len();
    if n == 0 {
        return;
    }
    let dt_s = turn.dt_s.iter().sum::<f64>() / n as f64;
    let moving = moving_samples(&turn.gyr_rad_s, sigma_rad_s, Vector3::zeros());
    let (Some(first), Some(last)) = (moving.iter().position(|&m| m), moving.iter().rposition(|&m| m)) else {
        return;
    };
    let margin = (MOTION_MARGIN_S / dt_s).round() as usize;
    let (from, to) = (first.saturating_sub(margin), (last + margin + 1).min(n));
    turn.gyr_rad_s = turn.gyr_rad_s[from..to].to_vec();
    turn.dt_s = turn.dt_s[from..to].to_vec();
}

/// Fit `G` from at least 6 turns about varied axes, the LSM9DS0's noise ([`TurnNoise::LSM9DS0`]).
pub fn calibrate_turns(turns: &[Turn]) -> Result<GyroRotationFit, CalibrationError> {
    calibrate_turns_with(turns, &TurnNoise::LSM9DS0)
}

/// Fit `G` from at least 6 turns about varied axes, each weighted by `noise`.
pub fn calibrate_turns_with(turns: &[Turn], noise: &TurnNoise) -> Result<GyroRotationFit, CalibrationError> {
    const MIN_TURNS: usize = 6;
    if turns.len() < MIN_TURNS {
        return Err(CalibrationError::TooFewPoses { got: turns.len() + 1, need: MIN_TURNS + 1 });
    }
    for t in turns {
        let finite = t.gyr_rad_s.iter().flatten().chain(&t.dt_s).chain(&t.gravity_before).chain(&t.gravity_after);
        if t.gyr_rad_s.len() != t.dt_s.len() || !finite.into_iter().all(|v| v.is_finite()) {
            return Err(CalibrationError::InvalidSetting("a turn holds NaN samples or mismatched time steps".into()));
        }
    }
    let mut p = Params::from_row_slice(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    let mut buf = Vec::new();
    let weights = weights(turns, noise);
    let ones = vec![1.0; turns.len()];
    let before = (cost(&matrix(&p), turns, &ones, &mut buf) / turns.len() as f64).sqrt();
    let mut c = cost(&matrix(&p), turns, &weights, &mut buf);
    let n = 3 * turns.len();
    let mut lambda = 1e-3;
    let mut jtj = SMatrix::<f64, 9, 9>::zeros();
    for _ in 0..50 {
        // Numeric Jacobian (central differences): 9 parameters, a few thousand samples.
        residuals(&matrix(&p), turns, &weights, &mut buf);
        let e0 = buf.clone();
        let mut jac = vec![Params::zeros(); n];
        let h = 1e-6;
        let (mut plus, mut minus) = (Vec::new(), Vec::new());
        for k in 0..9 {
            let mut pp = p;
            pp[k] += h;
            residuals(&matrix(&pp), turns, &weights, &mut plus);
            pp[k] -= 2.0 * h;
            residuals(&matrix(&pp), turns, &weights, &mut minus);
            for i in 0..n {
                jac[i][k] = (plus[i] - minus[i]) / (2.0 * h);
            }
        }
        jtj = SMatrix::zeros();
        let mut jte = Params::zeros();
        for i in 0..n {
            jtj += jac[i] * jac[i].transpose();
            jte += jac[i] * e0[i];
        }
        let trial_cost = |trial: &Params| cost(&matrix(trial), turns, &weights, &mut buf);
        match damped_step(&mut p, &mut c, &mut lambda, &jtj, &jte, 1e-10, trial_cost) {
            StepOutcome::Improved => {}
            StepOutcome::Converged => break,
            StepOutcome::Singular => return Err(CalibrationError::DegenerateTurns),
        }
    }
    // Turns all about one axis leave a gain unseen.
    let chol = jtj.cholesky().ok_or(CalibrationError::DegenerateTurns)?;
    let pivots = chol.l_dirty().diagonal().map(|d| d * d);
    if !(pivots.min() > 1e-6 * jtj.trace()) {
        return Err(CalibrationError::DegenerateTurns);
    }
    let g = matrix(&p);
    Ok(GyroRotationFit {
        gain: [0, 1, 2].map(|r| [g[(r, 0)], g[(r, 1)], g[(r, 2)]]),
        residual_before_deg: before.to_degrees(),
        residual_after_deg: (cost(&g, turns, &ones, &mut buf) / turns.len() as f64).sqrt().to_degrees(),
        turns_used: turns.len(),
    })
}

/// What G says about the gyroscope, per raw axis: its sensitivity error, % (+3 = it reads 3 %
/// high), and its misalignment, ° (the angle between the direction the axis responds to and the
/// accelerometer's axis of the same name). The sensor's response is `K = G⁻¹` (nominal =
/// K · true): row i of K is what raw axis i measures. `None` when G is singular.
pub fn axis_errors(gain: &[[f64; 3]; 3]) -> Option<([f64; 3], [f64; 3])> {
    let k = Matrix3::from_fn(|r, c| gain[r][c]).try_inverse()?;
    let sensitivity_pct = [0, 1, 2].map(|i| 100.0 * (k.row(i).norm() - 1.0));
    let misalignment_deg = [0, 1, 2].map(|i| {
        let row = k.row(i);
        (row[i] / row.norm()).clamp(-1.0, 1.0).acos().to_degrees()
    });
    Some((sensitivity_pct, misalignment_deg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::gyroscope_simulation::{simulated_turns, GyroSensor};
    use crate::testkit::seeded_rng::SplitMix64;

    #[test]
    fn recovers_scale_and_cross_axis_errors() {
        // Issue 23: sensitivity errors ±3 %, cross-axis ±1° → residual ≤ 0.2 % after calibration.
        let mut worst = 0.0f64;
        for seed in 0..10 {
            let mut rng = SplitMix64::new(2323 + seed);
            let sensor = GyroSensor::random(&mut rng, 0.03, 1.0);
            let turns = simulated_turns(&mut rng, &sensor, 14);
            let fit = calibrate_turns(&turns).unwrap();
            let e = sensor.worst_relative_error(&Matrix3::from_fn(|r, c| fit.gain[r][c]));
            assert!(e < 0.002, "seed {seed}: {:.3} % ({fit:?})", 100.0 * e);
            assert!(fit.residual_after_deg < 0.3 * fit.residual_before_deg, "{fit:?}");
            worst = worst.max(e);
        }
        println!("gyroscope turns, 10 sensors ±3 % / ±1°: worst |G·K·ω − ω| / |ω| = {:.3} %", 100.0 * worst);
    }

    #[test]
    fn recovers_the_wizards_session() {
        // What the wizard asks (14 directions in its order, tilted, spun, 1.5 s poses, the
        // start-up offset's error), on seeds the bench does not use: ≤ 0.2 % with the offset
        // taken again from the poses and the still ends cut.
        use crate::testkit::gyroscope_simulation::TurnSimulation;
        let mut worst = 0.0f64;
        for seed in 0..10 {
            let mut rng = SplitMix64::new(7100 + seed);
            let sensor = GyroSensor::random(&mut rng, 0.03, 1.0);
            let turns = TurnSimulation::WIZARD.turns(&mut rng, &sensor, 14);
            let fit = calibrate_turns(&turns).unwrap();
            let e = sensor.worst_relative_error(&Matrix3::from_fn(|r, c| fit.gain[r][c]));
            assert!(e < 0.002, "seed {seed}: {:.3} %", 100.0 * e);
            worst = worst.max(e);
        }
        println!("the wizard's session, 10 sensors: worst {:.3} %", 100.0 * worst);
    }

    #[test]
    fn residual_offset_follows_a_drift_and_skips_motion() {
        // 3 poses of 1.5 s, 2 s apart, the offset 0.002 rad/s + 0.001 rad/s² · t on x, noise
        // 0.002 rad/s; a turn's slow end (0.05 rad/s) in the first 0.3 s of the second pose.
        let t_s: Vec<f64> = (0..700).map(|i| i as f64 / 100.0).collect();
        let mut rng = SplitMix64::new(3);
        let gyr: Vec<[f64; 3]> = t_s
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let slow_end = if (250..280).contains(&i) { 0.05 } else { 0.0 };
                [
                    0.002 + 0.001 * t + slow_end + 0.002 * rng.normal(),
                    0.002 * rng.normal(),
                    -0.001 + 0.002 * rng.normal(),
                ]
            })
            .collect();
        let still = [(0, 150), (250, 400), (500, 650)];
        let b = residual_offset(&gyr, &t_s, &still, 0.002).unwrap();
        // σ of the line at its ends ≈ 1.3·10⁻⁴ rad/s; the slow end, if kept, would add 2·10⁻³.
        for (t, want) in [(0.0, [0.002, 0.0, -0.001]), (6.0, [0.008, 0.0, -0.001])] {
            let got = b.at(t);
            for a in 0..3 {
                assert!((got[a] - want[a]).abs() < 5e-4, "at {t} s: {got:?}, want {want:?}");
            }
        }
        assert!(residual_offset(&gyr, &t_s, &[], 0.002).is_none());
        assert!(residual_offset(&gyr, &t_s, &[(800, 900)], 0.002).is_none());
    }

    #[test]
    fn trim_to_motion_keeps_the_turn_and_a_margin() {
        // 1 s still, a 0.5 s turn at 1 rad/s about z, 1 s still, at 100 Hz.
        let mut rng = SplitMix64::new(4);
        let gyr_rad_s: Vec<[f64; 3]> = (0..250)
            .map(|i| {
                let w = if (100..150).contains(&i) { 1.0 } else { 0.0 };
                [0.005 * rng.normal(), 0.005 * rng.normal(), w + 0.005 * rng.normal()]
            })
            .collect();
        let mut turn = Turn { gyr_rad_s, dt_s: vec![0.01; 250], gravity_before: [0.0; 3], gravity_after: [0.0; 3] };
        let whole = turn.clone();
        trim_to_motion(&mut turn, 0.005);
        // The 0.1 s mean sees the turn 5 samples early and late; 25 samples of margin each side.
        let kept = turn.gyr_rad_s.len();
        assert!((50 + 2 * 25..=50 + 2 * 31).contains(&kept), "{kept} samples kept");
        let angle = |t: &Turn| t.gyr_rad_s.iter().map(|w| w[2] * 0.01).sum::<f64>();
        assert!((angle(&turn) - 0.5).abs() < 0.005, "{}", angle(&turn));
        assert!((angle(&turn) - angle(&whole)).abs() < 0.005);
        // Nothing moves: left whole.
        let mut still = Turn { gyr_rad_s: vec![[0.0; 3]; 100], dt_s: vec![0.01; 100], ..whole };
        trim_to_motion(&mut still, 0.005);
        assert_eq!(still.gyr_rad_s.len(), 100);
    }

    #[test]
    fn axis_errors_read_the_sensor_matrix_back() {
        // A sensor reading 3 % high on x, 2 % low on y, with z tilted 1° towards x.
        let t = 1f64.to_radians();
        let k = Matrix3::new(1.03, 0.0, 0.0, 0.0, 0.98, 0.0, t.sin(), 0.0, t.cos());
        let g = k.try_inverse().unwrap();
        let (s, m) = axis_errors(&[0, 1, 2].map(|r| [g[(r, 0)], g[(r, 1)], g[(r, 2)]])).unwrap();
        for (got, want) in s.iter().zip([3.0, -2.0, 0.0]) {
            assert!((got - want).abs() < 1e-9, "{s:?}");
        }
        for (got, want) in m.iter().zip([0.0, 0.0, 1.0]) {
            assert!((got - want).abs() < 1e-9, "{m:?}");
        }
        assert_eq!(axis_errors(&[[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), None);
    }

    #[test]
    fn turns_about_one_axis_are_refused() {
        let mut rng = SplitMix64::new(5);
        let sensor = GyroSensor::random(&mut rng, 0.03, 1.0);
        let mut turns = simulated_turns(&mut rng, &sensor, 8);
        for t in &mut turns {
            // Every turn about the vertical: gravity never moves.
            for w in &mut t.gyr_rad_s {
                *w = [0.0, 0.0, w[2]];
            }
            t.gravity_before = [0.0, 0.0, 1.0];
            t.gravity_after = [0.0, 0.0, 1.0];
        }
        assert_eq!(calibrate_turns(&turns).unwrap_err(), CalibrationError::DegenerateTurns);
        assert!(matches!(calibrate_turns(&turns[..3]), Err(CalibrationError::TooFewPoses { .. })));
    }
}
