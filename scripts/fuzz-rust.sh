#!/usr/bin/env bash
# Short libFuzzer runs of the Rust decoders that read untrusted bytes (wasm-fusion/fuzz/): the
# Recordings view's file reader (logs, CSV) and the link's frame decoder. Built on stable Rust:
# libfuzzer-sys links libFuzzer, and rustc's sanitizer-coverage pass gives it coverage feedback
# (what cargo-fuzz sets up, without nightly). Seeds: the protocol vectors, the demo log, a BROAD
# CSV head. Usage: scripts/fuzz-rust.sh [seconds per target]   (prints executions per target)
# A crash leaves its input in wasm-fusion/fuzz/artifacts/<target>/; make it a regression test.
set -euo pipefail
cd "$(dirname "$0")/../wasm-fusion/fuzz"
secs=${1:-20}
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 -Cllvm-args=-sanitizer-coverage-inline-8bit-counters \
-Cllvm-args=-sanitizer-coverage-pc-table -Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing"
# An explicit --target keeps RUSTFLAGS off build scripts (they are not linked with libFuzzer).
triple=$(rustc -vV | sed -n "s/^host: //p")
cargo build --quiet --release --bins --target "$triple"
seeds=target/seeds
rm -rf "$seeds" && mkdir -p "$seeds"
for f in ../../tests/vectors/protocol/*.json; do
  # The first byte of a fuzz input chooses the chunk size; the rest is the file.
  { printf '\x07'; sed -n 's/^  "hex": "\([0-9a-f]*\)",$/\1/p' "$f" | xxd -r -p; } >"$seeds/$(basename "$f" .json)"
done
{ printf '\x3f'; head -c 6000 ../../web/public/demo/DEMO0001.BIN; } >"$seeds/demo_head"
{ printf '\xff'; printf 't_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,0,0,9.81,0,0,0\n0.01,0,0,9.8,0.1,0,0\n'; } >"$seeds/csv_head"
for target in recording_reader log_frames protocol_decoder; do
  corpus=target/corpus/$target
  mkdir -p "$corpus" "artifacts/$target"
  echo "--- fuzz (Rust): $target for ${secs} s"
  "target/$triple/release/$target" -max_total_time="$secs" -max_len=8192 -print_final_stats=1 -artifact_prefix="artifacts/$target/" \
    "$corpus" "$seeds" 2>"target/$target.log" || { tail -40 "target/$target.log"; exit 1; }
  grep -E "stat::number_of_executed_units|stat::new_units_added" "target/$target.log" | tr '\n' ' '
  echo
done
