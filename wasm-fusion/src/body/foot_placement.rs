//! Where the module sits, found from the data (or given: `--placement`): on the shank or on the
//! foot, and where on the foot.
//!
//! * **Foot or shank**: a foot stands still in every stance (foot flat); a shank never does
//!   while walking (it rotates over the planted foot at ~1 rad/s through stance). The least
//!   rotation rate of each stance (a 0.1 s mean, between two fast runs), its lower tercile over
//!   the walk, is ≤ 0.43 rad/s on every real foot here (IPOL 2023, gaitmap) and ≥ 0.40 rad/s on
//!   the simulated shank: too close to decide by, so a shank is never assumed (it is given:
//!   `--placement shank`), and a "foot" at or above `MAX_FOOT_STANCE_RATE_RAD_S` is reported
//!   with a warning that it looks like a shank. (The share of time spent still does not work: a
//!   fast walk's foot flat lasts only ~0.15 s, broken into pieces by any still threshold.)
//! * **Where on the foot**: from the module's z axis, taken to be normal to its case (the IMU
//!   chip's z axis is normal to the board it is soldered on, as in our module, Xsens MTw,
//!   NilsPod, Shimmer), against the foot's axes found while walking: within
//!   `MAX_INSTEP_TILT_DEG` of the vertical of the foot-flat phases → on the instep (top of the
//!   foot, which slopes: its modules are tilted 20–60°); else along the medio-lateral (swing)
//!   axis → on the lateral (or medial) side of the shoe; along the forward axis → on the heel
//!   counter (the back of the shoe); further than `MAX_AXIS_ANGLE_DEG` from both: `foot`, place
//!   not known. The events use the same rules everywhere (heel contact told from the forefoot slap by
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

/// Rates above this are a swing (a foot's and a shank's swing peaks reach 4–10 rad/s), rad/s.
const SWING_RATE_RAD_S: f64 = 2.0;
/// Two swings further apart than this are not consecutive strides (standing between), s.
const MAX_STANCE_S: f64 = 2.0;
/// Window over which the least rate of a stance is averaged, s.
const STILL_WINDOW_S: f64 = 0.1;
/// A median least stance rate below this makes a foot, rad/s.
pub const MAX_FOOT_STANCE_RATE_RAD_S: f64 = 0.5;
/// Largest tilt of the module's z axis from the vertical on the instep, degrees (halfway
/// between the instep's usual 40° and the 90° of the shoe's upright back and sides).
const MAX_INSTEP_TILT_DEG: f64 = 65.0;
/// Largest angle of the module's z axis from the medio-lateral (forward) axis on the side (back)
/// of the shoe, degrees.
const MAX_AXIS_ANGLE_DEG: f64 = 40.0;

/// The least rotation rate of the stances of a walk: between each two swings (runs faster than
/// `SWING_RATE_RAD_S`, at most `MAX_STANCE_S` apart) the least `STILL_WINDOW_S` mean of the rate,
/// and of those the lower tercile (a stride also has short dips between its fast runs, around
/// toe off and heel strike: they are not the stance). A foot stands still at foot flat, a shank
/// keeps rotating over the planted foot. `None` without two consecutive swings.
pub fn stance_least_rate_rad_s(gyr_lp_rad_s: &[[f64; 3]], dt_s: f64) -> Option<f64> {
    let rate: Vec<f64> = gyr_lp_rad_s.iter().map(|w| Vector3::from(*w).norm()).collect();
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < rate.len() {
        if rate[i] <= SWING_RATE_RAD_S {
            i += 1;
            continue;
        }
        let start = i;
        while i < rate.len() && rate[i] > SWING_RATE_RAD_S {
            i += 1;
        }
        runs.push((start, i));
    }
    let w = ((STILL_WINDOW_S / dt_s).round() as usize).max(1);
    let max_gap = (MAX_STANCE_S / dt_s).round() as usize;
    let mut least: Vec<f64> = runs
        .windows(2)
        .filter(|p| p[1].0 - p[0].1 <= max_gap && p[1].0 - p[0].1 >= w)
        .map(|p| {
            let r = &rate[p[0].1..p[1].0];
            let mut sum: f64 = r[..w].iter().sum();
            let mut best = sum;
            for k in w..r.len() {
                sum += r[k] - r[k - w];
                best = best.min(sum);
            }
            best / w as f64
        })
        .collect();
    if least.is_empty() {
        return None;
    }
    least.sort_by(f64::total_cmp);
    Some(least[least.len() / 3])
}

/// The segment from the least stance rate (a foot without a measure: the usual case).
pub fn segment_from_stance_rate(least_rate_rad_s: Option<f64>) -> Segment {
    match least_rate_rad_s {
        Some(r) if r >= MAX_FOOT_STANCE_RATE_RAD_S => Segment::Shank,
        _ => Segment::Foot,
    }
}

/// Where on the foot, from the module's z axis against the foot's vertical (`up_sensor`) and
/// medio-lateral axis (`axis_sensor`), both unit vectors in the sensor frame; and the angle,
/// degrees, between z and the axis that named it. The instep slopes (its module is tilted
/// 20–60° forward, IPOL 2023's 220 recordings), the shoe's back and sides stand nearly upright:
/// z within `MAX_INSTEP_TILT_DEG` of the vertical is the instep, else the nearer of the
/// medio-lateral and forward axes within `MAX_AXIS_ANGLE_DEG` names the side or the back.
pub fn placement_on_foot(up_sensor: &Vector3<f64>, axis_sensor: &Vector3<f64>) -> (Placement, f64) {
    let forward = up_sensor.cross(axis_sensor).normalize();
    let angle = |v: &Vector3<f64>| v.dot(&Vector3::z()).abs().clamp(0.0, 1.0).acos().to_degrees();
    let tilt = angle(up_sensor);
    if tilt <= MAX_INSTEP_TILT_DEG {
        return (Placement::Instep, tilt);
    }
    let (lateral, back) = (angle(axis_sensor), angle(&forward));
    let (p, a) = if lateral <= back { (Placement::Lateral, lateral) } else { (Placement::HeelCounter, back) };
    (if a <= MAX_AXIS_ANGLE_DEG { p } else { Placement::Foot }, a)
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
        // An instep module tilted 40° forward (the slope of the instep) is still on the instep.
        let tilted = Vector3::new(40f64.to_radians().sin(), 0.0, 40f64.to_radians().cos());
        assert_eq!(placement_on_foot(&tilted, &ml).0, Placement::Instep);
        // z 70° from up and 48° from both the medio-lateral and the forward axis: on the foot,
        // place unknown. (Foot frame: up x, medio-lateral y, forward z = x × y; `v` is the
        // module's z in it.)
        let c = 70f64.to_radians().cos();
        let v = Vector3::new(c, ((1.0 - c * c) / 2.0).sqrt(), ((1.0 - c * c) / 2.0).sqrt());
        let q = nalgebra::UnitQuaternion::rotation_between(&v, &Vector3::z()).unwrap();
        let (p, angle) = placement_on_foot(&(q * Vector3::x()), &(q * Vector3::y()));
        assert_eq!(p, Placement::Foot, "{angle}°");
    }
}
