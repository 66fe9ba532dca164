//! Where the module sits, found from the data (or given: `--placement`): on the shank or on the
//! foot, and where on the foot.
//!
//! * **Foot or shank**: a foot stands still in every stance (foot flat, ~25–35 % of a stride);
//!   a shank never does while walking (it rotates over the planted foot at ~1 rad/s through
//!   stance). The share of walking time spent in short still periods (`MAX_STILL_RATE_RAD_S`,
//!   60 ms … 1 s; longer ones are standing) tells them apart: ≥ `MIN_FOOT_STILL_SHARE` is a foot.
//! * **Where on the foot**: from the module's z axis, taken to be normal to its case (the IMU
//!   chip's z axis is normal to the board it is soldered on, as in our module, Xsens MTw,
//!   NilsPod, Shimmer), against the foot's axes found while walking: along the vertical of the
//!   foot-flat phases → on the instep (top of the foot); along the medio-lateral (swing) axis →
//!   on the lateral (or medial) side of the shoe; along the forward axis → on the heel counter
//!   (the back of the shoe). Further than `MAX_AXIS_ANGLE_DEG` from all three: `foot`, place not
//!   known. The events use the same rules everywhere (heel contact told from the forefoot slap by
//!   the foot's rotation, not by where the module is); the placement is reported so the figures
//!   can be compared per placement, as the module's place changes what it measures.

use nalgebra::Vector3;

use super::gait_events::Segment;

/// Where the module is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    Instep,
    HeelCounter,
    Lateral,
    /// On the foot, where not known.
    Foot,
    Shank,
}

impl Placement {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "instep" => Some(Self::Instep),
            "heel_counter" | "heel" => Some(Self::HeelCounter),
            "lateral" => Some(Self::Lateral),
            "foot" => Some(Self::Foot),
            "shank" => Some(Self::Shank),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Instep => "instep",
            Self::HeelCounter => "heel_counter",
            Self::Lateral => "lateral",
            Self::Foot => "foot",
            Self::Shank => "shank",
        }
    }

    pub fn segment(self) -> Segment {
        match self {
            Self::Shank => Segment::Shank,
            _ => Segment::Foot,
        }
    }
}

/// Rates below this count as still, rad/s.
const MAX_STILL_RATE_RAD_S: f64 = 0.5;
/// Still periods this long count (shorter: a turning point of the rotation), s.
const MIN_STILL_S: f64 = 0.06;
/// Still periods longer than this are standing, not a stance of walking, s.
const MAX_STANCE_STILL_S: f64 = 1.0;
/// A sample belongs to walking when a rate above this lies within `WALKING_SPAN_S`.
const WALKING_RATE_RAD_S: f64 = 2.0;
const WALKING_SPAN_S: f64 = 1.0;
/// Walking time spent still that makes a foot.
pub const MIN_FOOT_STILL_SHARE: f64 = 0.1;
/// Largest angle of the module's z axis from a foot axis that names the placement, degrees.
const MAX_AXIS_ANGLE_DEG: f64 = 35.0;

/// Share of walking time (standing left out) spent in the short still periods of stances.
pub fn stance_still_share(gyr_lp_rad_s: &[[f64; 3]], dt_s: f64) -> f64 {
    let n = gyr_lp_rad_s.len();
    let rate: Vec<f64> = gyr_lp_rad_s.iter().map(|w| Vector3::from(*w).norm()).collect();
    // Walking: within WALKING_SPAN_S of a fast rotation (a running window of the last fast sample).
    let span = (WALKING_SPAN_S / dt_s).ceil() as usize;
    let mut walking = vec![false; n];
    let mut last_fast: Option<usize> = None;
    for i in 0..n {
        if rate[i] > WALKING_RATE_RAD_S {
            last_fast = Some(i);
        }
        walking[i] = last_fast.is_some_and(|j| i - j <= span);
    }
    last_fast = None;
    for i in (0..n).rev() {
        if rate[i] > WALKING_RATE_RAD_S {
            last_fast = Some(i);
        }
        walking[i] |= last_fast.is_some_and(|j| j - i <= span);
    }
    let (min_len, max_len) = ((MIN_STILL_S / dt_s).round() as usize, (MAX_STANCE_STILL_S / dt_s).round() as usize);
    let (mut still, mut total, mut run) = (0usize, 0usize, 0usize);
    for i in 0..=n {
        let is_still = i < n && rate[i] < MAX_STILL_RATE_RAD_S;
        if is_still {
            run += 1;
            continue;
        }
        // A still run ended before sample i: samples i-run..i.
        if run > 0 {
            let inside = (i - run..i).filter(|&k| walking[k]).count();
            // Longer runs are standing: not walking time at all.
            if run <= max_len {
                total += inside;
                if run >= min_len {
                    still += inside;
                }
            }
            run = 0;
        }
        if i < n && walking[i] {
            total += 1;
        }
    }
    if total == 0 {
        0.0
    } else {
        still as f64 / total as f64
    }
}

/// The segment from the still share.
pub fn segment_from_still_share(share: f64) -> Segment {
    if share >= MIN_FOOT_STILL_SHARE {
        Segment::Foot
    } else {
        Segment::Shank
    }
}

/// Where on the foot, from the module's z axis against the foot's vertical (`up_sensor`) and
/// medio-lateral axis (`axis_sensor`), both unit vectors in the sensor frame; and the angle,
/// degrees, between z and the axis that named it.
pub fn placement_on_foot(up_sensor: &Vector3<f64>, axis_sensor: &Vector3<f64>) -> (Placement, f64) {
    let forward = up_sensor.cross(axis_sensor).normalize();
    let z = Vector3::z();
    let candidates =
        [(Placement::Instep, up_sensor.dot(&z)), (Placement::Lateral, axis_sensor.dot(&z)), (Placement::HeelCounter, forward.dot(&z))];
    let (p, c) = candidates.into_iter().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())).unwrap();
    let angle = c.abs().clamp(0.0, 1.0).acos().to_degrees();
    (if angle <= MAX_AXIS_ANGLE_DEG { p } else { Placement::Foot }, angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_module_axis_names_the_place_on_the_foot() {
        let (up, ml) = (Vector3::z(), Vector3::y());
        assert_eq!(placement_on_foot(&up, &ml).0, Placement::Instep);
        // Module turned so that its z axis is the foot's medio-lateral axis: on the side.
        assert_eq!(placement_on_foot(&Vector3::x(), &Vector3::z()).0, Placement::Lateral);
        // z along forward (up × ml): on the back (or front) of the shoe.
        assert_eq!(placement_on_foot(&Vector3::y(), &Vector3::x()).0, Placement::HeelCounter);
        let oblique = Vector3::new(1.0, 1.0, 1.0).normalize();
        let other = Vector3::new(1.0, -1.0, 0.0).normalize();
        assert_eq!(placement_on_foot(&oblique, &other).0, Placement::Foot);
    }
}
