//! Orientation types and conversions.
//!
//! Conventions used everywhere in this crate:
//! * Quaternions are Hamilton, scalar first `[w, x, y, z]`, and describe the orientation of the
//!   **sensor frame relative to the earth frame**: `v_earth = q ⊗ [0, v_sensor] ⊗ q*`.
//! * Euler angles are the aerospace ZYX sequence: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`,
//!   yaw about the earth Z axis, pitch about the once-turned Y axis, roll about the sensor X axis.
//! * Earth frames: NWU (x north, y west, z up; Madgwick's native frame), ENU (x east, y north,
//!   z up; BROAD's ground truth), NED (x north, y east, z down; aviation).
//!
//! The types are nalgebra's; this module adds the conventions and the checks around them.

use nalgebra::{Matrix3, Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};

/// Unit quaternion, sensor-to-earth, Hamilton, scalar first.
pub type Orientation = UnitQuaternion<f64>;

/// Build an orientation from `[w, x, y, z]`, normalising it. Returns `None` for a zero or
/// non-finite quaternion.
pub fn orientation_from_wxyz(q: [f64; 4]) -> Option<Orientation> {
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    let norm = raw.norm();
    if !norm.is_finite() || norm < 1e-12 {
        return None;
    }
    Some(UnitQuaternion::new_unchecked(raw / norm))
}

/// `[w, x, y, z]` of an orientation.
pub fn wxyz(q: &Orientation) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Euler angles of the aerospace ZYX sequence, in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerZyx {
    /// Rotation about the earth Z axis, (-π, π].
    pub yaw_rad: f64,
    /// Rotation about the intermediate Y axis, [-π/2, π/2].
    pub pitch_rad: f64,
    /// Rotation about the sensor X axis, (-π, π].
    pub roll_rad: f64,
}

impl EulerZyx {
    pub fn from_degrees(yaw_deg: f64, pitch_deg: f64, roll_deg: f64) -> Self {
        Self { yaw_rad: yaw_deg.to_radians(), pitch_rad: pitch_deg.to_radians(), roll_rad: roll_deg.to_radians() }
    }

    /// `[yaw, pitch, roll]` in degrees.
    pub fn to_degrees(&self) -> [f64; 3] {
        [self.yaw_rad.to_degrees(), self.pitch_rad.to_degrees(), self.roll_rad.to_degrees()]
    }

    /// The orientation `Rz(yaw) · Ry(pitch) · Rx(roll)`.
    pub fn to_orientation(&self) -> Orientation {
        let (cy, sy) = ((self.yaw_rad * 0.5).cos(), (self.yaw_rad * 0.5).sin());
        let (cp, sp) = ((self.pitch_rad * 0.5).cos(), (self.pitch_rad * 0.5).sin());
        let (cr, sr) = ((self.roll_rad * 0.5).cos(), (self.roll_rad * 0.5).sin());
        UnitQuaternion::new_normalize(Quaternion::new(
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        ))
    }

    /// Euler angles of an orientation. Near gimbal lock (|pitch| → 90°) yaw and roll are no
    /// longer separable; the split returned there is still a valid decomposition.
    pub fn from_orientation(q: &Orientation) -> Self {
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let sin_pitch = (2.0 * (w * y - x * z)).clamp(-1.0, 1.0);
        Self {
            yaw_rad: (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)),
            pitch_rad: sin_pitch.asin(),
            roll_rad: (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y)),
        }
    }
}

/// Pitch closer to ±90° than this is reported as near gimbal lock (degrees).
pub const GIMBAL_LOCK_MARGIN_DEG: f64 = 10.0;
/// |sin pitch| at that margin, cos(10°): the per-sample test without trigonometry.
pub const GIMBAL_LOCK_SIN_PITCH: f64 = 0.984_807_753_012_208;

/// True when |pitch| is within `margin_deg` of 90°, where yaw and roll become ill-defined
/// (small changes of orientation swing them by large amounts).
#[inline]
pub fn near_gimbal_lock(q: &Orientation, margin_deg: f64) -> bool {
    // |sin pitch| ≥ sin(90° − margin) ⇔ |sin pitch| ≥ cos(margin)
    abs_sin_pitch(q) >= margin_deg.to_radians().cos()
}

/// [`near_gimbal_lock`] at the default margin, without trigonometry (per-sample use).
#[inline]
pub fn near_default_gimbal_lock(q: &Orientation) -> bool {
    abs_sin_pitch(q) >= GIMBAL_LOCK_SIN_PITCH
}

#[inline]
fn abs_sin_pitch(q: &Orientation) -> f64 {
    (2.0 * (q.w * q.j - q.i * q.k)).abs()
}

/// Rotation matrix (sensor-to-earth: `v_earth = R · v_sensor`).
pub fn rotation_matrix(q: &Orientation) -> Matrix3<f64> {
    q.to_rotation_matrix().into_inner()
}

/// Orientation from a rotation matrix; the matrix is re-orthonormalised first.
/// Returns `None` for a matrix that is not close to a proper rotation.
pub fn orientation_from_matrix(m: &Matrix3<f64>) -> Option<Orientation> {
    if !m.iter().all(|v| v.is_finite()) || (m.determinant() - 1.0).abs() > 0.1 {
        return None;
    }
    let rotation = Rotation3::from_matrix_eps(m, 1e-12, 100, Rotation3::identity());
    Some(UnitQuaternion::from_rotation_matrix(&rotation))
}

/// Earth reference frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EarthFrame {
    /// x north, y west, z up.
    Nwu,
    /// x east, y north, z up.
    Enu,
    /// x north, y east, z down.
    Ned,
}

impl EarthFrame {
    /// Matrix taking coordinates in NWU to coordinates in this frame.
    fn matrix_from_nwu(self) -> Matrix3<f64> {
        match self {
            EarthFrame::Nwu => Matrix3::identity(),
            // east = -west, north = north, up = up
            EarthFrame::Enu => Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
            // north = north, east = -west, down = -up
            EarthFrame::Ned => Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "nwu" => Some(EarthFrame::Nwu),
            "enu" => Some(EarthFrame::Enu),
            "ned" => Some(EarthFrame::Ned),
            _ => None,
        }
    }
}

/// Express a sensor-to-earth orientation in another earth frame: `q_to = q_change ⊗ q_from`.
pub fn change_earth_frame(q: &Orientation, from: EarthFrame, to: EarthFrame) -> Orientation {
    let change = to.matrix_from_nwu() * from.matrix_from_nwu().transpose();
    let change = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(change));
    change * q
}

/// An angle in (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let r = a.rem_euclid(std::f64::consts::TAU);
    if r > std::f64::consts::PI {
        r - std::f64::consts::TAU
    } else {
        r
    }
}

/// Angle of the rotation between two orientations, radians in [0, π].
pub fn angle_between(a: &Orientation, b: &Orientation) -> f64 {
    // atan2 of the vector part stays accurate for tiny angles, where acos(w) does not.
    let d = a.inverse() * b;
    2.0 * d.imag().norm().atan2(d.w.abs())
}

/// Orientation from one accelerometer and one magnetometer sample (any units), in the given
/// earth frame. The accelerometer measures "up" at rest; the magnetometer's horizontal part
/// points north. Returns `None` when either vector is zero/non-finite or they are parallel.
pub fn orientation_from_acc_mag(acc: [f64; 3], mag: [f64; 3], frame: EarthFrame) -> Option<Orientation> {
    let up = Unit::try_new(Vector3::from(acc), 1e-12)?;
    let m = Vector3::from(mag);
    let west = Unit::try_new(up.cross(&m), 1e-9 * m.norm().max(1e-30))?;
    let north = west.cross(&up);
    // Rows of the sensor-to-NWU matrix are the NWU axes expressed in sensor coordinates.
    let r = Matrix3::from_rows(&[north.transpose(), west.transpose(), up.transpose()]);
    if !r.iter().all(|v| v.is_finite()) {
        return None;
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Some(change_earth_frame(&q, EarthFrame::Nwu, frame))
}

/// Orientation from one accelerometer sample only (heading set to zero), in the given frame.
pub fn orientation_from_acc(acc: [f64; 3], frame: EarthFrame) -> Option<Orientation> {
    let up = Unit::try_new(Vector3::from(acc), 1e-12)?;
    // Shortest rotation taking the measured up (sensor frame) to earth z: yaw = 0 in NWU.
    let q = UnitQuaternion::rotation_between(&up, &Vector3::z())
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    Some(change_earth_frame(&q, EarthFrame::Nwu, frame))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn quat_strategy() -> impl Strategy<Value = Orientation> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter_map("non-zero", |(w, x, y, z)| orientation_from_wxyz([w, x, y, z]))
    }

    #[test]
    fn euler_matches_nalgebra_zyx() {
        let e = EulerZyx::from_degrees(30.0, 20.0, -10.0);
        let ours = e.to_orientation();
        let theirs = UnitQuaternion::from_euler_angles(e.roll_rad, e.pitch_rad, e.yaw_rad);
        assert!(angle_between(&ours, &theirs) < 1e-12);
    }

    #[test]
    fn yaw_is_about_earth_z() {
        // Yaw 90° turns the sensor x axis from north to west in NWU.
        let q = EulerZyx::from_degrees(90.0, 0.0, 0.0).to_orientation();
        let x_earth = q * Vector3::x();
        assert!((x_earth - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn gimbal_lock_constant_matches_the_margin() {
        assert!((GIMBAL_LOCK_SIN_PITCH - GIMBAL_LOCK_MARGIN_DEG.to_radians().cos()).abs() < 1e-15);
    }

    #[test]
    fn gimbal_lock_indicator() {
        assert!(near_gimbal_lock(&EulerZyx::from_degrees(10.0, 85.0, 3.0).to_orientation(), 10.0));
        assert!(near_gimbal_lock(&EulerZyx::from_degrees(10.0, -89.0, 3.0).to_orientation(), 10.0));
        assert!(!near_gimbal_lock(&EulerZyx::from_degrees(10.0, 70.0, 3.0).to_orientation(), 10.0));
    }

    #[test]
    fn frame_changes() {
        // A sensor whose x axis points north.
        let q_nwu = Orientation::identity();
        let q_enu = change_earth_frame(&q_nwu, EarthFrame::Nwu, EarthFrame::Enu);
        assert!(((q_enu * Vector3::x()) - Vector3::y()).norm() < 1e-12, "north is ENU +y");
        // BROAD README: q_ENU = [cos45°, 0, 0, sin45°] ⊗ q_NWU
        let expected = orientation_from_wxyz([(PI / 4.0).cos(), 0.0, 0.0, (PI / 4.0).sin()]).unwrap();
        assert!(angle_between(&q_enu, &expected) < 1e-12);
        let q_ned = change_earth_frame(&q_enu, EarthFrame::Enu, EarthFrame::Ned);
        assert!(((q_ned * Vector3::z()) + Vector3::z()).norm() < 1e-12, "sensor z (up) is NED -z");
        let back = change_earth_frame(&q_ned, EarthFrame::Ned, EarthFrame::Nwu);
        assert!(angle_between(&back, &q_nwu) < 1e-12);
    }

    #[test]
    fn acc_mag_initialisation() {
        let truth = EulerZyx::from_degrees(-40.0, 15.0, 25.0).to_orientation();
        // Earth field in NWU: north and down (dip 60°), gravity reaction up.
        let b_earth = Vector3::new(20.0, 0.0, -40.0);
        let acc = truth.inverse() * Vector3::new(0.0, 0.0, 9.81);
        let mag = truth.inverse() * b_earth;
        let q = orientation_from_acc_mag(acc.into(), mag.into(), EarthFrame::Nwu).unwrap();
        assert!(angle_between(&q, &truth) < 1e-9);
        assert!(orientation_from_acc_mag([0.0; 3], mag.into(), EarthFrame::Nwu).is_none());
        assert!(orientation_from_acc_mag(acc.into(), acc.into(), EarthFrame::Nwu).is_none());
        assert!(orientation_from_acc_mag([f64::NAN, 0.0, 1.0], mag.into(), EarthFrame::Nwu).is_none());
        let tilt = orientation_from_acc(acc.into(), EarthFrame::Nwu).unwrap();
        let up = tilt * Vector3::from(acc).normalize();
        assert!((up - Vector3::z()).norm() < 1e-12);
        let down = orientation_from_acc([0.0, 0.0, -1.0], EarthFrame::Nwu).unwrap();
        assert!(((down * Vector3::new(0.0, 0.0, -1.0)) - Vector3::z()).norm() < 1e-12);
    }

    proptest! {
        #[test]
        fn euler_round_trip(yaw in -179.0..179.0f64, pitch in -85.0..85.0f64, roll in -179.0..179.0f64) {
            let e = EulerZyx::from_degrees(yaw, pitch, roll);
            let back = EulerZyx::from_orientation(&e.to_orientation()).to_degrees();
            prop_assert!((back[0] - yaw).abs() < 1e-9);
            prop_assert!((back[1] - pitch).abs() < 1e-9);
            prop_assert!((back[2] - roll).abs() < 1e-9);
        }

        #[test]
        fn quaternion_euler_quaternion(q in quat_strategy()) {
            let back = EulerZyx::from_orientation(&q).to_orientation();
            prop_assert!(angle_between(&q, &back) < 1e-6);
        }

        #[test]
        fn matrix_round_trip(q in quat_strategy()) {
            let back = orientation_from_matrix(&rotation_matrix(&q)).unwrap();
            prop_assert!(angle_between(&q, &back) < 1e-9);
        }

        #[test]
        fn composition_matches_matrices(a in quat_strategy(), b in quat_strategy()) {
            let composed = rotation_matrix(&(a * b));
            prop_assert!((composed - rotation_matrix(&a) * rotation_matrix(&b)).norm() < 1e-9);
        }

        #[test]
        fn normalisation(w in -10.0..10.0f64, x in -10.0..10.0f64, y in -10.0..10.0f64, z in -10.0..10.0f64) {
            if let Some(q) = orientation_from_wxyz([w, x, y, z]) {
                let n = wxyz(&q).iter().map(|v| v * v).sum::<f64>();
                prop_assert!((n - 1.0).abs() < 1e-12);
            }
        }

        #[test]
        fn frame_round_trip(q in quat_strategy()) {
            for (a, b) in [(EarthFrame::Nwu, EarthFrame::Enu), (EarthFrame::Enu, EarthFrame::Ned), (EarthFrame::Ned, EarthFrame::Nwu)] {
                let back = change_earth_frame(&change_earth_frame(&q, a, b), b, a);
                prop_assert!(angle_between(&q, &back) < 1e-9);
            }
        }
    }
}
