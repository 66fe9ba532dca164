//! Foot pitch (toes up positive, degrees): the elevation of the foot's forward axis above the
//! horizontal, from the crate's offline orientation filter (`robust_offline` without a
//! magnetometer: inclination from the accelerometer, the whole recording forwards and backwards,
//! so the first strides are as good as the last; heading does not enter the elevation).
//!
//! The forward axis in the sensor frame is `up × sagittal axis`, with "up" the mean vertical of
//! the module during the foot-flat phases (so the pitch is 0 when the foot is flat, however the
//! module is mounted) and the sagittal axis from [`super::sagittal_axis`] (positive = toes up).

use nalgebra::Vector3;

use crate::filters::registry::run_batch;
use crate::filters::SampleSeries;
use crate::orientation::{EarthFrame, Orientation};

/// The module's orientation (sensor to earth) per sample from `robust_offline` without a
/// magnetometer: the pitch of any candidate axis is read from these.
pub fn module_orientations(series: &SampleSeries) -> Result<Vec<Orientation>, String> {
    let out = run_batch("robust_offline", "", series, EarthFrame::Enu)?;
    Ok((0..out.len()).map(|i| out.orientation(i)).collect())
}

/// Pitch per sample, and the "up" it is measured from (unit, sensor frame). `flat` are sample
/// ranges where the foot is flat (or the shank upright; at least one sample); without any, the
/// samples turning slower than 0.3 rad/s stand in for them.
pub fn foot_pitch_deg(
    orientations: &[Orientation],
    gyr_rad_s: &[[f64; 3]],
    axis_sensor: &Vector3<f64>,
    flat: &[std::ops::Range<usize>],
) -> Result<(Vec<f64>, Vector3<f64>), String> {
    let up_in_sensor = |i: usize| orientations[i].inverse() * Vector3::z();
    let mut up = Vector3::zeros();
    for r in flat {
        for i in r.clone() {
            up += up_in_sensor(i);
        }
    }
    if up.norm() == 0.0 {
        for (i, g) in gyr_rad_s.iter().enumerate() {
            if Vector3::from(*g).norm() < 0.3 {
                up += up_in_sensor(i);
            }
        }
    }
    let up = up.try_normalize(1e-9).ok_or("no sample where the foot was flat or still")?;
    let forward =
        up.cross(axis_sensor).try_normalize(1e-6).ok_or("the sagittal axis is vertical when the foot is flat")?;
    Ok((orientations.iter().map(|q| ((q * forward).z.clamp(-1.0, 1.0)).asin().to_degrees()).collect(), up))
}

/// Linear interpolation of a per-sample series at time `t_s`.
pub fn value_at(t_s: &[f64], values: &[f64], time_s: f64) -> f64 {
    let i = t_s.partition_point(|&t| t < time_s);
    if i == 0 {
        return values[0];
    }
    if i >= t_s.len() {
        return values[values.len() - 1];
    }
    let u = (time_s - t_s[i - 1]) / (t_s[i] - t_s[i - 1]);
    values[i - 1] + u * (values[i] - values[i - 1])
}
