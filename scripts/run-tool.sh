#!/usr/bin/env bash
# Runs one of wasm-fusion's command-line tools (wasm-fusion/src/bin/NAME.rs), release build:
#   scripts/run-tool.sh NAME [ARGS…]
#   scripts/run-tool.sh --build NAME…   (build them only: a test suite's set-up, before its timeouts run)
# Every tool is built with the same features (cli: gzip input; testkit: simulators and metrics), so
# running one after another never rebuilds the library for a different feature set.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
export PATH="$HOME/.cargo/bin:$PATH"
features=(--features cli,testkit)
if [ "$1" = --build ]; then
  shift
  bins=()
  for name in "$@"; do bins+=(--bin "$name"); done
  exec cargo build --quiet --release --manifest-path "$repo/wasm-fusion/Cargo.toml" "${features[@]}" "${bins[@]}"
fi
name=$1
shift
exec cargo run --quiet --release --manifest-path "$repo/wasm-fusion/Cargo.toml" "${features[@]}" --bin "$name" -- "$@"
