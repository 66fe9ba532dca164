//! The foot's (or shank's) medio-lateral axis in the sensor frame, whatever way the module is
//! mounted: in walking most rotation is flexion/extension, so the axis is the principal axis of
//! the angular velocity. Its sign is chosen so that swing is a positive (toes-up) rotation: the
//! swing's single turn (pitch from toe off to heel strike, 70–100°) is larger than either
//! negative one (loading response 15–25°, push-off 50–70°), so positive lobes carry the larger
//! sum of squared lobe integrals. A shank's stance is one backward turn about as large as its
//! swing (it rotates over the planted foot), so there the sign is that of the fastest rate: the
//! mid-swing peak (4–6 rad/s) is about twice the stance minima (the third moment is positive).
//! That sign is one cue of several ([`super::swing_direction`] weighs the others): how strongly
//! it decided is kept as `lobe_balance`.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::gait_events::Segment;

/// The axis and how much of the rotation it explains (largest eigenvalue / trace).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SagittalAxis {
    pub axis_sensor: Vector3<f64>,
    pub share: f64,
    /// How clearly the lobes chose the sign, 0…1: (P − N) / (P + N) of the sums of squared lobe
    /// integrals (a shank: third moment / sum of |g|³).
    pub lobe_balance: f64,
}

/// Rates below this are left out of the principal-axis fit (rest, noise, slow sway), rad/s.
const MIN_RATE_RAD_S: f64 = 1.0;

/// Principal axis of the (low-passed) angular velocity, signed so that swing is positive.
/// `None` without enough rotation (fewer than 10 samples above 1 rad/s).
pub fn sagittal_axis(gyr_rad_s: &[[f64; 3]], dt_s: f64, segment: Segment) -> Option<SagittalAxis> {
    let mut scatter = Matrix3::zeros();
    let mut n = 0;
    for w in gyr_rad_s {
        let w = Vector3::from(*w);
        if w.norm() > MIN_RATE_RAD_S {
            scatter += w * w.transpose();
            n += 1;
        }
    }
    if n < 10 {
        return None;
    }
    let eig = SymmetricEigen::new(scatter);
    let k = eig.eigenvalues.imax();
    let axis = eig.eigenvectors.column(k).into_owned().normalize();
    let share = eig.eigenvalues[k] / eig.eigenvalues.sum();
    if segment == Segment::Shank {
        let third: f64 = gyr_rad_s.iter().map(|w| Vector3::from(*w).dot(&axis).powi(3)).sum();
        let abs: f64 = gyr_rad_s.iter().map(|w| Vector3::from(*w).dot(&axis).abs().powi(3)).sum();
        let lobe_balance = if abs > 0.0 { third.abs() / abs } else { 0.0 };
        return Some(SagittalAxis { axis_sensor: if third >= 0.0 { axis } else { -axis }, share, lobe_balance });
    }
    // Lobes of the rate about the axis: integral of each run of one sign.
    let (mut positive, mut negative, mut lobe) = (0.0, 0.0, 0.0);
    let mut close = |lobe: f64| {
        if lobe > 0.0 {
            positive += lobe * lobe;
        } else {
            negative += lobe * lobe;
        }
    };
    let mut last_sign = 0.0;
    for w in gyr_rad_s {
        let g = Vector3::from(*w).dot(&axis);
        let sign = g.signum();
        if sign != last_sign {
            close(lobe);
            lobe = 0.0;
            last_sign = sign;
        }
        lobe += g * dt_s;
    }
    close(lobe);
    let lobe_balance =
        if positive + negative > 0.0 { (positive - negative).abs() / (positive + negative) } else { 0.0 };
    Some(SagittalAxis { axis_sensor: if positive >= negative { axis } else { -axis }, share, lobe_balance })
}
