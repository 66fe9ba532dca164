#!/usr/bin/env bash
# Regenerate the Limbs tab's bundled demo sessions (web/public/demo/limbs/), simulated by
# wasm-fusion's testkit: an arm and a leg of three modules each (still pose 0–3 s, each joint
# flexed alone, then free movement; `body_accuracy --limb-csv`, right side, facing 34.4° from
# east) and one foot module walking (`body_accuracy --walk-csv`, 100 Hz, normal pace), each
# written as module logs by csv_to_log (±8 g, ±2000 °/s, ±4 gauss counts, Madgwick on board).
# No public three-module limb recording with a licence that allows bundling was found; these are
# labelled as simulated in the app (web/src/limbs/limb-demo.ts).
set -euo pipefail
cd "$(dirname "$0")/.."
out=web/public/demo/limbs
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out/upper" "$out/lower" "$out/walk"
bash scripts/run-tool.sh body_accuracy --limb-csv "$tmp/upper" upper
bash scripts/run-tool.sh body_accuracy --limb-csv "$tmp/lower" lower
bash scripts/run-tool.sh body_accuracy --walk-csv "$tmp/walk.csv" 100 normal 2> /dev/null
for f in "$tmp"/upper/*.csv "$tmp"/lower/*.csv; do
  limb=$(basename "$(dirname "$f")")
  bash scripts/run-tool.sh csv_to_log "$f" "$out/$limb/$(basename "$f" .csv).BIN" --node 1
done
bash scripts/run-tool.sh csv_to_log "$tmp/walk.csv" "$out/walk/foot.BIN" --node 1
ls -l "$out"/*/
