//! Stride length, speed, foot clearance and heading change from a foot module: strapdown
//! integration with zero-velocity updates at mid-stance, the standard foot-mounted method (Foxlin,
//! IEEE CG&A 25(6):38, 2005; Mariani et al., J. Biomech. 43:2999, 2010; as in gaitmap's
//! forward–backward integration, Hannink et al., IEEE JBHI 21:85, 2017).
//!
//! Per stride, from one mid-stance to the next (the foot is still at both, so the module's
//! displacement between them is the stride, whichever point of the foot it sits on):
//! 1. **zero-velocity instant**: in each stance the window of `ZUPT_WINDOW_S` with the least
//!    gyroscope energy (gaitmap's `min_vel`); without one slower than `MAX_STILL_RATE_RAD_S` the
//!    foot never stood still (running, shuffling, a shank module): no trajectory;
//! 2. **orientation**: tilt from the accelerometer there (the foot is still: it reads gravity),
//!    heading 0, then the gyroscope integrated to the next zero-velocity instant;
//! 3. **velocity**: acceleration in the earth frame minus gravity (its magnitude as read at the
//!    start, so an accelerometer scale error cancels) integrated; the velocity left at the end (it
//!    must be zero) removed linearly over the stride;
//! 4. **position**: the velocity integrated. Stride length = horizontal distance between the two
//!    ends; clearance = the highest point above the line joining the ends (the module's own point:
//!    on the instep it rises about as high as the heel); heading change = the turn about the
//!    vertical of the foot's forward axis between the ends.

use nalgebra::{UnitQuaternion, Vector3};

/// Length of the still window at mid-stance, s.
const ZUPT_WINDOW_S: f64 = 0.05;
/// Mean rate in that window above which the foot did not stand still, rad/s.
const MAX_STILL_RATE_RAD_S: f64 = 0.6;

/// One stride's trajectory figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrideTrajectory {
    /// Sample indices of the two zero-velocity instants.
    pub from_index: usize,
    pub to_index: usize,
    pub length_m: f64,
    /// Displacement along the foot's forward axis at the start (negative: the foot moved
    /// backwards, or the forward axis is reversed).
    pub forward_m: f64,
    pub max_height_m: f64,
    /// Turn about the vertical from one mid-stance to the next, degrees (counter-clockwise +).
    pub heading_change_deg: f64,
}

/// The zero-velocity instant of a stance spanning samples `range`: the middle of the stillest
/// window, if the foot was still there.
pub fn zero_velocity_index(gyr_rad_s: &[[f64; 3]], dt_s: f64, range: std::ops::Range<usize>) -> Option<usize> {
    let w = ((ZUPT_WINDOW_S / dt_s).round() as usize).max(1);
    if range.end > gyr_rad_s.len() || range.len() < w {
        return None;
    }
    let energy: Vec<f64> = gyr_rad_s[range.clone()].iter().map(|g| Vector3::from(*g).norm_squared()).collect();
    let mut sum: f64 = energy[..w].iter().sum();
    let (mut best, mut best_sum) = (0, sum);
    for i in w..energy.len() {
        sum += energy[i] - energy[i - w];
        if sum < best_sum {
            best = i + 1 - w;
            best_sum = sum;
        }
    }
    ((best_sum / w as f64).sqrt() <= MAX_STILL_RATE_RAD_S).then_some(range.start + best + w / 2)
}

/// Integrate from zero-velocity instant `from` to `to`. `forward_sensor` is the foot's forward
/// axis in the sensor frame (unit).
pub fn stride_trajectory(
    acc_m_s2: &[[f64; 3]],
    gyr_rad_s: &[[f64; 3]],
    dt_s: f64,
    from: usize,
    to: usize,
    forward_sensor: &Vector3<f64>,
) -> Option<StrideTrajectory> {
    if to <= from + 1 || to >= acc_m_s2.len() {
        return None;
    }
    let h = ((ZUPT_WINDOW_S / dt_s / 2.0).round() as usize).max(1);
    let still_acc = |i: usize| {
        let r = i.saturating_sub(h)..(i + h + 1).min(acc_m_s2.len());
        r.clone().map(|k| Vector3::from(acc_m_s2[k])).sum::<Vector3<f64>>() / r.len() as f64
    };
    let a0 = still_acc(from);
    let gravity_m_s2 = a0.norm();
    let mut q = UnitQuaternion::rotation_between(&a0, &Vector3::z()).unwrap_or_else(UnitQuaternion::identity);
    let q_start = q;
    let n = to - from;
    let mut acc_earth = Vec::with_capacity(n + 1);
    let mut orientations = Vec::with_capacity(n + 1);
    for i in from..=to {
        if i > from {
            // The rate at the middle of the step (mean of its two ends).
            let w = 0.5 * (Vector3::from(gyr_rad_s[i - 1]) + Vector3::from(gyr_rad_s[i]));
            q *= UnitQuaternion::from_scaled_axis(w * dt_s);
        }
        orientations.push(q);
        acc_earth.push(q * Vector3::from(acc_m_s2[i]) - Vector3::z() * gravity_m_s2);
    }
    let mut v = vec![Vector3::zeros(); n + 1];
    for k in 1..=n {
        v[k] = v[k - 1] + 0.5 * (acc_earth[k - 1] + acc_earth[k]) * dt_s;
    }
    let drift = v[n];
    for (k, vk) in v.iter_mut().enumerate() {
        *vk -= drift * (k as f64 / n as f64);
    }
    let mut p = vec![Vector3::zeros(); n + 1];
    for k in 1..=n {
        p[k] = p[k - 1] + 0.5 * (v[k - 1] + v[k]) * dt_s;
    }
    let end = p[n];
    let max_height_m = (0..=n).map(|k| p[k].z - end.z * (k as f64 / n as f64)).fold(0.0, f64::max);
    let horizontal = |x: Vector3<f64>| Vector3::new(x.x, x.y, 0.0);
    let f0 = horizontal(q_start * forward_sensor).try_normalize(1e-6)?;
    let f1 = horizontal(orientations[n] * forward_sensor).try_normalize(1e-6)?;
    Some(StrideTrajectory {
        from_index: from,
        to_index: to,
        length_m: horizontal(end).norm(),
        forward_m: horizontal(end).dot(&f0),
        max_height_m,
        heading_change_deg: f0.cross(&f1).z.atan2(f0.dot(&f1)).to_degrees(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_foot_lifted_moved_and_turned_gives_its_stride() {
        // 100 Hz: still 0.2 s, then 1 s along x by 1.2 m with a 10 cm rise (sine bumps), turning
        // 30° about the vertical, then still again. The module is mounted rolled by 90° about x.
        let dt = 0.01;
        let mount = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 90f64.to_radians());
        let (mut acc, mut gyr) = (Vec::new(), Vec::new());
        let (len, rise, turn) = (1.2, 0.1, 30f64.to_radians());
        for i in 0..160 {
            let t = i as f64 * dt - 0.2;
            let u = (t / 1.0).clamp(0.0, 1.0);
            let moving = (0.0..1.0).contains(&t);
            let pi = std::f64::consts::PI;
            // x(u) = len (u − sin(2πu)/2π): velocity and acceleration zero at both ends.
            let ax = if moving { len * 2.0 * pi * (2.0 * pi * u).sin() } else { 0.0 };
            let az = if moving { rise * 2.0 * pi * pi * (2.0 * pi * u).cos() } else { 0.0 };
            let yaw_rate = if moving { turn * (1.0 - (2.0 * pi * u).cos()) } else { 0.0 };
            let yaw = turn * (u - (2.0 * pi * u).sin() / (2.0 * pi));
            // Earth-frame acceleration (the path's, along the start's x) plus gravity, in the sensor.
            let body = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * mount.inverse();
            let f = body.inverse() * Vector3::new(ax, 0.0, az + 9.81);
            let w = body.inverse() * Vector3::new(0.0, 0.0, yaw_rate);
            acc.push([f.x, f.y, f.z]);
            gyr.push([w.x, w.y, w.z]);
        }
        let from = zero_velocity_index(&gyr, dt, 0..20).unwrap();
        let to = zero_velocity_index(&gyr, dt, 125..160).unwrap();
        let forward = mount * Vector3::x();
        let s = stride_trajectory(&acc, &gyr, dt, from, to, &forward).unwrap();
        assert!((s.length_m - len).abs() < 0.01, "{s:?}");
        assert!((s.forward_m - len).abs() < 0.01, "{s:?}");
        // z(u) = rise (1 − cos 2πu)/2 peaks at `rise`.
        assert!((s.max_height_m - rise).abs() < 0.005, "{s:?}");
        assert!((s.heading_change_deg - 30.0).abs() < 0.5, "{s:?}");
        // Turning at 0.9–1.05 rad/s all along mid-swing: no zero-velocity instant.
        assert_eq!(zero_velocity_index(&gyr, dt, 60..80), None);
    }
}
