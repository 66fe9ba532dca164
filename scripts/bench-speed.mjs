// `npm run bench:speed`: samples per second of every filter, native (release) and WASM (Node),
// on the longest trial in ../shared/broad (or the file given), plus the size of the optimised
// .wasm (raw and gzip). Prints a table; `--json` prints the same as JSON.
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { gunzipSync, gzipSync } from 'node:zlib';
import * as fusion from '../web/src/wasm-pkg/wasm_fusion.js';
import { runTool } from './run-tool.mjs';

const args = process.argv.slice(2);
const json = args.includes('--json');
const broad = new URL('../../shared/broad/', import.meta.url).pathname;
const file =
  args.find((a) => !a.startsWith('--')) ??
  readdirSync(broad)
    .filter((f) => f.endsWith('.csv.gz'))
    .map((f) => join(broad, f))
    .sort((a, b) => statSync(b).size - statSync(a).size)[0];

const native = JSON.parse(
  runTool('bench_speed', ['--json', file], {
    encoding: 'utf8',
    stdio: ['ignore', 'pipe', 'inherit'],
  }),
);

const wasmPath = new URL('../web/src/wasm-pkg/wasm_fusion_bg.wasm', import.meta.url);
const wasmBytes = readFileSync(wasmPath);
fusion.initSync({ module: wasmBytes });
const raw = readFileSync(file);
const rec = fusion.openRecording(file.endsWith('.gz') ? gunzipSync(raw) : raw);
const [t, acc, gyr, mag] = [rec.tS(0), rec.accMS2(0), rec.gyrRadS(0), rec.mag(0)];
const wasm = {};
for (const name of fusion.filterNames()) {
  fusion.fuse(name, '', t, acc, gyr, mag, 'enu').free(); // warm-up
  let reps = 0;
  const start = performance.now();
  while (performance.now() - start < 1000) {
    fusion.fuse(name, '', t, acc, gyr, mag, 'enu').free();
    reps++;
  }
  wasm[name] = { samples_per_s: (reps * t.length) / ((performance.now() - start) / 1000) };
}
const size = { raw_bytes: wasmBytes.length, gzip_bytes: gzipSync(wasmBytes, { level: 9 }).length };

if (json) {
  console.log(JSON.stringify({ file: native.file, samples: native.samples, native: native.native, wasm, wasm_size: size }, null, 2));
} else {
  console.log(`${native.file}, ${native.samples} samples (batch API: whole recording per call)\n`);
  console.log('| filter | native M samples/s | WASM (Node) M samples/s | WASM / native |');
  console.log('|---|---|---|---|');
  for (const name of Object.keys(wasm)) {
    const n = native.native[name].samples_per_s;
    const w = wasm[name].samples_per_s;
    console.log(`| ${name} | ${(n / 1e6).toFixed(2)} | ${(w / 1e6).toFixed(2)} | ${((100 * w) / n).toFixed(0)} % |`);
  }
  console.log(
    `\nwasm-fusion .wasm (wasm-opt -O3): ${(size.raw_bytes / 1024).toFixed(1)} KiB raw, ${(size.gzip_bytes / 1024).toFixed(1)} KiB gzip`,
  );
}
