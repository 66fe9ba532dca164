//! The JavaScript/TypeScript API (wasm-bindgen), one file per area. Everything exported here
//! is plain functions and classes over typed arrays; the logic lives in the modules it calls.

#[cfg(feature = "body-api")]
pub mod body;
#[cfg(feature = "calibration-api")]
pub mod calibration;
pub mod fusion;
pub mod live;
pub mod protocol;
pub mod recordings;
