//! wasm-fusion: the orientation, fusion and calibration core of the MARG module system.
//!
//! Data flows one way: bytes → frames → samples → calibrated samples → orientation → views.
//! This crate owns everything from frames to orientation; it is used natively (benchmarks,
//! command-line tools, tests) and in the browser through [`wasm_api`].

pub mod body;
pub mod calibration;
pub mod envelope;
pub mod filters;
pub mod log;
pub mod metrics;
pub mod orientation;
pub mod protocol;
pub mod seeded_rng;
pub mod wasm_api;
