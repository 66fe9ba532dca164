#!/usr/bin/env bash
# Regenerate the bundled demo log: the first 120 s of BROAD trial 01 (CC BY 4.0, Laidig, Caruso,
# Cereatti, Seel, Data 6(7):72, 2021), every 3rd sample (≈ 95 Hz, the module's rate), written in
# the module's log format by wasm-fusion's csv_to_log.
# The bundled file was written in protocol version 1 and is kept so: it is the fixture that proves
# version-1 logs stay readable (wasm-fusion/tests/version_1_logs.rs). This script now writes version 2.
set -euo pipefail
cd "$(dirname "$0")/.."
src=../shared/broad/01_undisturbed_slow_rotation_A.csv.gz
out=web/public/demo/DEMO0001.BIN
tmp=$(mktemp --suffix=.csv)
trap 'rm -f "$tmp"' EXIT
zcat "$src" | awk -F, 'NR == 1 || $1 < 120.0' > "$tmp"
bash scripts/run-tool.sh csv_to_log "$tmp" "$out" --every 3 --node 1
