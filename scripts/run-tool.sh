#!/usr/bin/env bash
# Runs one of wasm-fusion's command-line tools (wasm-fusion/src/bin/NAME.rs), release build:
#   scripts/run-tool.sh NAME [ARGS…]
# Every tool is built with the same features (cli: gzip input; testkit: simulators and metrics), so
# running one after another never rebuilds the library for a different feature set.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
export PATH="$HOME/.cargo/bin:$PATH"
name=$1
shift
exec cargo run --quiet --release --manifest-path "$repo/wasm-fusion/Cargo.toml" --features cli,testkit --bin "$name" -- "$@"
