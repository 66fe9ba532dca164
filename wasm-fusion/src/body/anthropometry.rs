//! Segment lengths from body height by standard anthropometric ratios.
//!
//! Ratios (fraction of standing height H) from D. A. Winter, *Biomechanics and Motor Control of
//! Human Movement*, 4th ed., Wiley 2009, Fig. 4.1, which reproduces W. T. Dempster's segment
//! proportions as drawn by R. Drillis and R. Contini, "Body segment parameters", Technical
//! Report 1166-03, New York University, 1966. They are population averages (about ±5 % between
//! people): every length stays editable in [`super::segment_chain::SegmentChain`].

/// Upper arm, shoulder (glenohumeral centre) to elbow.
pub const UPPER_ARM_PER_HEIGHT: f64 = 0.186;
/// Forearm, elbow to wrist.
pub const FOREARM_PER_HEIGHT: f64 = 0.146;
/// Hand, wrist to the tip of the middle finger.
pub const HAND_PER_HEIGHT: f64 = 0.108;
/// Thigh, hip (greater trochanter) to knee.
pub const THIGH_PER_HEIGHT: f64 = 0.245;
/// Shank, knee to ankle (lateral malleolus).
pub const SHANK_PER_HEIGHT: f64 = 0.246;
/// Foot length, heel to toe tip.
pub const FOOT_LENGTH_PER_HEIGHT: f64 = 0.152;
/// Height of the ankle above the floor.
pub const ANKLE_HEIGHT_PER_HEIGHT: f64 = 0.039;
/// Height of the shoulder (acromion) above the floor.
pub const SHOULDER_HEIGHT_PER_HEIGHT: f64 = 0.818;
/// Height of the hip (greater trochanter) above the floor.
pub const HIP_HEIGHT_PER_HEIGHT: f64 = 0.530;

/// Lengths (m) of the three segments of a limb, proximal first, for a body height in metres.
pub fn upper_limb_lengths_m(height_m: f64) -> [f64; 3] {
    [UPPER_ARM_PER_HEIGHT, FOREARM_PER_HEIGHT, HAND_PER_HEIGHT].map(|r| r * height_m)
}

/// Thigh, shank and foot length (m) for a body height in metres.
pub fn lower_limb_lengths_m(height_m: f64) -> [f64; 3] {
    [THIGH_PER_HEIGHT, SHANK_PER_HEIGHT, FOOT_LENGTH_PER_HEIGHT].map(|r| r * height_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_for_a_175_cm_adult() {
        let arm = upper_limb_lengths_m(1.75);
        assert!((arm[0] - 0.3255).abs() < 1e-9 && (arm[1] - 0.2555).abs() < 1e-9);
        let leg = lower_limb_lengths_m(1.75);
        // Hip height ≈ thigh + shank + ankle height (Winter's figure is self-consistent to 1 cm).
        let sum = leg[0] + leg[1] + ANKLE_HEIGHT_PER_HEIGHT * 1.75;
        assert!((sum - HIP_HEIGHT_PER_HEIGHT * 1.75).abs() < 0.01, "{sum}");
    }
}
