//! Limb motion capture and gait analysis on top of the orientation filters.
//!
//! * [`anthropometry`], [`segment_chain`]: the three-segment limb model and forward kinematics;
//! * [`sensor_alignment`]: module-to-segment alignment from a reference pose and a hinge movement;
//! * [`joint_angles`]: ISB-like joint angles;
//! * [`limb_session`]: three modules → segment orientations, joint angles, joint positions;
//! * [`limb_simulation`], [`limb_accuracy`]: synthetic three-module limbs with known angles;
//!
//! Conventions and measured figures: docs/body.md.

pub mod anthropometry;
pub mod joint_angles;
pub mod limb_accuracy;
pub mod limb_session;
pub mod limb_simulation;
pub mod segment_chain;
pub mod sensor_alignment;
