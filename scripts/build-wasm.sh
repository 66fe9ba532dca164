#!/usr/bin/env bash
# Build wasm-fusion for the browser: cargo (wasm32, release) → wasm-bindgen (--target web) →
# wasm-opt (binaryen from npm; Debian's binaryen 108 produces modules that crash).
# Three packages (ignored by git), each post-processed only when its cargo output changed:
#   web/src/wasm-pkg/              the app's workers: decode, convert, fuse (no calibration fits:
#                                  a smaller download for everyone)
#   web/src/wasm-pkg-calibration/  the calibration wizard's worker: the same crate with the
#                                  feature calibration-api, loaded only when the wizard runs
#   web/src/wasm-pkg-limbs/        the Limbs view: the same crate with the feature body-api
#                                  (limb and gait analysis), loaded only by that view
# The others are built in target folders of their own, so switching features never rebuilds the
# first. Each names its features alone (--no-default-features): the defaults hold every API, for
# the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"

size_line() {
  local wasm=$1/wasm_fusion_bg.wasm size gz
  size=$(stat -c %s "$wasm")
  gz=$(gzip -9 -c "$wasm" | wc -c)
  echo "wasm-fusion: $wasm $((size / 1024)) KiB raw, $((gz / 1024)) KiB gzip" >&2
}

# build_package OUT TARGET_DIR CARGO_FEATURE_ARGS…
build_package() {
  local out=$1 target_dir=$2
  shift 2
  local raw=$target_dir/wasm32-unknown-unknown/release/wasm_fusion.wasm
  cargo build --quiet --release --target wasm32-unknown-unknown --lib --target-dir "$target_dir" "$@" --manifest-path wasm-fusion/Cargo.toml
  if [ -f "$out/wasm_fusion_bg.wasm" ] && [ "$out/wasm_fusion_bg.wasm" -nt "$raw" ]; then
    size_line "$out"
    return
  fi
  wasm-bindgen --target web --out-dir "$out" "$raw"
  node_modules/.bin/wasm-opt -O3 --enable-simd --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext --enable-mutable-globals \
    "$out/wasm_fusion_bg.wasm" -o "$out/wasm_fusion_bg.wasm"
  size_line "$out"
}

build_package web/src/wasm-pkg wasm-fusion/target --no-default-features
build_package web/src/wasm-pkg-calibration wasm-fusion/target/calibration-pkg --no-default-features --features calibration-api
build_package web/src/wasm-pkg-limbs wasm-fusion/target/limbs-pkg --no-default-features --features body-api
