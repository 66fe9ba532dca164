//! The limb model: a chain of three rigid segments with lengths, hanging from a root joint
//! (shoulder or hip) whose trunk carries no module, and forward kinematics for joint positions.
//!
//! Segment frames (ISB-like, G. Wu et al., J. Biomech. 35:543, 2002 and 38:981, 2005): in the
//! reference pose every segment frame equals the **body frame**: x anterior, y superior (up),
//! z to the subject's right, for both sides. Upper limb reference pose: standing, arms hanging,
//! palms forward (anatomical position); lower limb: standing upright, foot flat. The arm
//! segments and the thigh and shank extend along −y from their proximal joint; the foot along +x
//! from the ankle (its length is the heel-to-toe length, drawn from the ankle for simplicity).

use nalgebra::Vector3;

use super::anthropometry;
use crate::orientation::Orientation;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limb {
    /// Upper arm, forearm, hand; joints shoulder, elbow, wrist.
    Upper,
    /// Thigh, shank, foot; joints hip, knee, ankle.
    Lower,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Limb {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "upper" => Some(Limb::Upper),
            "lower" => Some(Limb::Lower),
            _ => None,
        }
    }

    /// Segment names, proximal first.
    pub fn segment_names(self) -> [&'static str; 3] {
        match self {
            Limb::Upper => ["upper_arm", "forearm", "hand"],
            Limb::Lower => ["thigh", "shank", "foot"],
        }
    }

    /// Joint names: joint `k` is proximal to segment `k`.
    pub fn joint_names(self) -> [&'static str; 3] {
        match self {
            Limb::Upper => ["shoulder", "elbow", "wrist"],
            Limb::Lower => ["hip", "knee", "ankle"],
        }
    }

    /// Direction from the proximal to the distal end of segment `k`, in its own frame.
    pub fn segment_direction(self, k: usize) -> Vector3<f64> {
        match (self, k) {
            (Limb::Lower, 2) => Vector3::x(),
            _ => -Vector3::y(),
        }
    }
}

impl Side {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "left" => Some(Side::Left),
            "right" => Some(Side::Right),
            _ => None,
        }
    }
}

/// Three segments with their lengths and the position of the root joint.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentChain {
    pub limb: Limb,
    pub side: Side,
    /// Segment lengths, proximal first, m (editable; defaults from body height).
    pub lengths_m: [f64; 3],
    /// Root joint (shoulder or hip) in the body frame of the reference pose, m, floor at y = 0.
    pub root_position_m: Vector3<f64>,
}

impl SegmentChain {
    /// Default lengths and root height from the body height (Winter / Drillis–Contini ratios).
    pub fn from_height(limb: Limb, side: Side, height_m: f64) -> Self {
        let (lengths_m, root_height) = match limb {
            Limb::Upper => (anthropometry::upper_limb_lengths_m(height_m), anthropometry::SHOULDER_HEIGHT_PER_HEIGHT),
            Limb::Lower => (anthropometry::lower_limb_lengths_m(height_m), anthropometry::HIP_HEIGHT_PER_HEIGHT),
        };
        Self { limb, side, lengths_m, root_position_m: Vector3::new(0.0, root_height * height_m, 0.0) }
    }

    /// Positions of the three joints and the distal end (4 points), given each segment's
    /// orientation in the body frame (segment-to-body). Units of `root_position_m`.
    pub fn joint_positions(&self, segment_to_body: &[Orientation; 3]) -> [Vector3<f64>; 4] {
        let mut points = [self.root_position_m; 4];
        for k in 0..3 {
            points[k + 1] = points[k] + segment_to_body[k] * (self.limb.segment_direction(k) * self.lengths_m[k]);
        }
        points
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn reference_pose_and_flexed_elbow() {
        let chain = SegmentChain::from_height(Limb::Upper, Side::Right, 1.8);
        let id = Orientation::identity();
        let p = chain.joint_positions(&[id, id, id]);
        let total: f64 = chain.lengths_m.iter().sum();
        assert!((p[3] - (chain.root_position_m - Vector3::y() * total)).norm() < 1e-12, "hanging straight down");
        // Elbow flexed 90° about +z (the right-pointing axis): the forearm points anterior.
        let flexed = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
        let p = chain.joint_positions(&[id, flexed, flexed]);
        let forearm = (p[2] - p[1]).normalize();
        assert!((forearm - Vector3::x()).norm() < 1e-12, "{forearm}");
    }

    #[test]
    fn the_foot_points_forward() {
        let chain = SegmentChain::from_height(Limb::Lower, Side::Left, 1.7);
        let id = Orientation::identity();
        let p = chain.joint_positions(&[id, id, id]);
        assert!(((p[3] - p[2]).normalize() - Vector3::x()).norm() < 1e-12);
        assert!((p[2].y - 0.039 * 1.7).abs() < 0.02, "ankle height {}", p[2].y);
    }
}
