//! wasm-fusion: the orientation, fusion and calibration core of the MARG module system.
//!
//! Data flows one way: bytes → frames → samples → calibrated samples → orientation → views.
//! This crate owns everything from frames to orientation; it is used natively (benchmarks,
//! command-line tools, tests) and in the browser through [`wasm_api`].
//!
//! Modules, in the order of the data flow: [`protocol`] (the link's frames and messages),
//! [`log`] (recorded files → samples in physical units), [`sync`] (the modules' clocks on one
//! time base), [`calibration`] (the sensor models and their fits), [`filters`] (orientation from
//! samples) on [`orientation`] (quaternion and Euler conventions), [`body`] (limbs and gait on
//! top of the filters), [`envelope`] (plot decimation), [`json`] (the one JSON value, reader and
//! writer), [`firmware_image`] (the firmware as the files programmers read) and [`wasm_api`] (the
//! JavaScript API over all of them).
//!
//! `testkit` (simulators, accuracy harnesses, the BROAD metric, fixtures) exists for the tests,
//! benchmarks and tools only: it is compiled for `cfg(test)` and the feature `testkit`, never
//! into the WASM packages.

pub mod body;
pub mod calibration;
pub mod envelope;
pub mod filters;
pub mod firmware_image;
pub mod json;
pub mod log;
pub mod orientation;
pub mod protocol;
pub mod sync;
#[cfg(any(test, feature = "testkit"))]
pub mod testkit;
pub mod wasm_api;
