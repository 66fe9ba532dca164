//! Sensor calibration (paper section II.B–D, eqs. 2–9): accelerometer from six static
//! positions, gyroscope offset at rest, magnetometer hard and soft iron from an ellipsoid fit.
//!
//! * [`static_windows`] splits a recording into static windows and names the six positions;
//! * [`accelerometer`], [`gyroscope`], [`magnetometer`] fit one sensor each and hold the
//!   matching `apply` function (the model the firmware applies in C);
//! * [`quality`] holds the quality measures and their thresholds, [`order_statistics`] the
//!   median-type helpers of the fits;
//! * [`calibration_set`] is the JSON document that stores a device's calibration (written and
//!   read with [`crate::json`]); [`calibration_report`] is that document with the fit's
//!   report, as `npm run calibrate` and the Python package give it.
//!
//! Every fit returns a [`CalibrationError`] on input it cannot calibrate from, never NaN
//! coefficients. The messages say what the user should do.

// `!(x > limit)` is used on purpose throughout: unlike `x <= limit` it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accelerometer;
pub mod accelerometer_poses;
pub mod calibration_report;
pub mod calibration_set;
pub mod gyroscope;
pub mod gyroscope_rotations;
mod levenberg_marquardt;
pub mod magnetometer;
pub mod order_statistics;
pub mod quality;
pub mod static_windows;
#[cfg(test)]
mod vectors;

use std::fmt;

use static_windows::Position;

/// Why a calibration could not be computed. `Display` gives a message for the user.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationError {
    /// A sample holds NaN or infinity.
    NonFinite { index: usize },
    /// Not enough samples or points for the model.
    TooFewPoints { got: usize, need: usize },
    /// The magnetometer points lie (nearly) in a plane: the module was turned about one axis.
    PointsInPlane { thickness_pct: f64 },
    /// The magnetometer points cover too little of the sphere for any model.
    PoorCoverage { coverage_pct: f64, need_pct: f64 },
    /// The fitted quadric is not an ellipsoid (points far from any ellipsoid).
    NotAnEllipsoid,
    /// The calibrated points are too far from the sphere (RMS, % of its radius).
    FitErrorTooLarge { fit_error_pct: f64, max_pct: f64 },
    /// Some of the six accelerometer positions have no static window.
    MissingPositions { missing: Vec<Position> },
    /// Too few still poses for the norm fit (accelerometer_poses.rs).
    TooFewPoses { got: usize, need: usize },
    /// The static windows do not span the four dimensions the 12-coefficient model needs.
    DegenerateWindows,
    /// The turns between the still poses are all about nearly one axis: a gain is unseen.
    DegenerateTurns,
    /// No static window was found in the recording.
    NoStaticWindows,
    /// The gyroscope moved during its calibration window.
    Moving { sigma_rad_s: [f64; 3], drift_rad_s: f64 },
    /// The gyroscope offset is beyond what a gyroscope at rest reads.
    OffsetTooLarge { offset_rad_s: f64, max_rad_s: f64 },
    /// A setting is out of its range.
    InvalidSetting(String),
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use CalibrationError::*;
        match self {
            NonFinite { index } => write!(f, "sample {index} is NaN or infinite: remove invalid samples and try again"),
            TooFewPoints { got, need } => write!(f, "only {got} samples, {need} needed: record for longer"),
            PointsInPlane { thickness_pct } => write!(
                f,
                "the magnetometer points lie in a plane (thickness {thickness_pct:.1} % of their width): the module was turned about one axis only; turn it about the other axes too"
            ),
            PoorCoverage { coverage_pct, need_pct } => write!(
                f,
                "the magnetometer points cover {coverage_pct:.0} % of the sphere, {need_pct:.0} % needed: turn the module through more orientations (all faces up and down, with turns in between)"
            ),
            NotAnEllipsoid => write!(
                f,
                "the magnetometer points do not lie on an ellipsoid: keep away from magnets and iron while calibrating and turn the module through all orientations"
            ),
            FitErrorTooLarge { fit_error_pct, max_pct } => write!(
                f,
                "the magnetometer points are {fit_error_pct:.1} % off the fitted sphere (at most {max_pct} %): turn the module (not only move it) through all orientations, away from iron and magnets"
            ),
            MissingPositions { missing } => {
                let names: Vec<&str> = missing.iter().map(|p| p.name()).collect();
                write!(f, "no static window for position(s) {}: hold the module still for a few seconds on each of its six faces", names.join(", "))
            }
            TooFewPoses { got, need } => write!(
                f,
                "{got} still poses, at least {need} needed: hold the module still in {} more orientations, spread over all directions (faces up and down, corners up)",
                need - got
            ),
            DegenerateWindows => write!(f, "the static windows are all in nearly the same orientation: place the module on each of its six faces"),
            DegenerateTurns => write!(f, "the turns between the still poses are all about nearly one axis, so some of the gyroscope's sensitivity is unseen: turn the module about different axes between the poses (tip it over, not only round)"),
            NoStaticWindows => write!(f, "no static window found: hold the module still for at least a second in each position"),
            Moving { sigma_rad_s, drift_rad_s } => write!(
                f,
                "keep the module still: the gyroscope moved during calibration (σ = [{:.4}, {:.4}, {:.4}] rad/s, drift {drift_rad_s:.4} rad/s)",
                sigma_rad_s[0], sigma_rad_s[1], sigma_rad_s[2]
            ),
            OffsetTooLarge { offset_rad_s, max_rad_s } => write!(
                f,
                "keep the module still: the gyroscope reads {offset_rad_s:.3} rad/s, more than a gyroscope at rest ({max_rad_s:.3} rad/s); check the scale setting if it was still"
            ),
            InvalidSetting(s) => write!(f, "invalid setting: {s}"),
        }
    }
}

impl std::error::Error for CalibrationError {}

/// The first non-finite sample, as an error.
pub(crate) fn check_finite(points: &[[f64; 3]]) -> Result<(), CalibrationError> {
    match points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        Some(index) => Err(CalibrationError::NonFinite { index }),
        None => Ok(()),
    }
}
