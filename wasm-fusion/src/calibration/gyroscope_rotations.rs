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
//! squared residuals (Levenberg–Marquardt, numeric Jacobian, from `G = I`). A turn about the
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

fn matrix(p: &Params) -> Matrix3<f64> {
    Matrix3::from_row_slice(p.as_slice())
}

/// The residuals of every turn (3 each) for gain `g`.
fn residuals(g: &Matrix3<f64>, turns: &[Turn], out: &mut Vec<f64>) {
    out.clear();
    for turn in turns {
        let mut q = UnitQuaternion::identity();
        for (w, dt) in turn.gyr_rad_s.iter().zip(&turn.dt_s) {
            q *= UnitQuaternion::from_scaled_axis(g * Vector3::from(*w) * *dt);
        }
        // q: the sensor's attitude at the end relative to the start; gravity (fixed in the world)
        // seen in the sensor's axes turns the other way.
        let predicted = q.inverse_transform_vector(&Vector3::from(turn.gravity_before).normalize());
        let measured = Vector3::from(turn.gravity_after).normalize();
        out.extend((measured - predicted).iter());
    }
}

fn cost(g: &Matrix3<f64>, turns: &[Turn], buf: &mut Vec<f64>) -> f64 {
    residuals(g, turns, buf);
    buf.iter().map(|e| e * e).sum()
}

/// Fit `G` from at least 6 turns about varied axes.
pub fn calibrate_turns(turns: &[Turn]) -> Result<GyroRotationFit, CalibrationError> {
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
    let mut c = cost(&matrix(&p), turns, &mut buf);
    let before = (c / turns.len() as f64).sqrt();
    let n = 3 * turns.len();
    let mut lambda = 1e-3;
    let mut jtj = SMatrix::<f64, 9, 9>::zeros();
    for _ in 0..50 {
        // Numeric Jacobian (central differences): 9 parameters, a few thousand samples.
        residuals(&matrix(&p), turns, &mut buf);
        let e0 = buf.clone();
        let mut jac = vec![Params::zeros(); n];
        let h = 1e-6;
        let (mut plus, mut minus) = (Vec::new(), Vec::new());
        for k in 0..9 {
            let mut pp = p;
            pp[k] += h;
            residuals(&matrix(&pp), turns, &mut plus);
            pp[k] -= 2.0 * h;
            residuals(&matrix(&pp), turns, &mut minus);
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
        let trial_cost = |trial: &Params| cost(&matrix(trial), turns, &mut buf);
        match damped_step(&mut p, &mut c, &mut lambda, &jtj, &jte, 1e-10, trial_cost) {
            StepOutcome::Improved => {}
            StepOutcome::Converged => break,
            StepOutcome::Singular => return Err(CalibrationError::DegenerateWindows),
        }
    }
    // Turns all about one axis leave a gain unseen.
    let chol = jtj.cholesky().ok_or(CalibrationError::DegenerateWindows)?;
    let pivots = chol.l_dirty().diagonal().map(|d| d * d);
    if !(pivots.min() > 1e-6 * jtj.trace()) {
        return Err(CalibrationError::DegenerateWindows);
    }
    let g = matrix(&p);
    Ok(GyroRotationFit {
        gain: [0, 1, 2].map(|r| [g[(r, 0)], g[(r, 1)], g[(r, 2)]]),
        residual_before_deg: before.to_degrees(),
        residual_after_deg: (c / turns.len() as f64).sqrt().to_degrees(),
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
        assert_eq!(calibrate_turns(&turns).unwrap_err(), CalibrationError::DegenerateWindows);
        assert!(matches!(calibrate_turns(&turns[..3]), Err(CalibrationError::TooFewPoses { .. })));
    }
}
