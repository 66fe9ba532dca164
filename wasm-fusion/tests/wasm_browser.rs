//! The same checks as `wasm_node.rs`, in headless Chromium.
#![cfg(target_arch = "wasm32")]

#[path = "wasm_common.rs"]
#[macro_use]
mod wasm_common;
#[path = "wasm_body.rs"]
#[macro_use]
mod wasm_body;

use wasm_bindgen_test::*;
wasm_bindgen_test_configure!(run_in_browser);

shared_wasm_tests!();
body_wasm_tests!();
