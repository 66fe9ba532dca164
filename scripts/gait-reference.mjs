// `npm run bench:gait-reference [-- --json]`: gait events from real foot-mounted IMUs against a
// camera motion-capture reference. The data is gaitmap's example recording (MaD Lab, FAU Erlangen;
// MIT licence): a healthy subject's 2 × 20 m walk with an IMU on each foot (204.8 Hz, ±16 g,
// deg/s) and heel strikes (`ic`) and toe offs (`tc`) from the motion-capture system (100 Hz,
// converted to IMU samples by its authors). It comes inside gaitmap's source package on PyPI,
// fetched once with pip into node_modules/.cache (a package registry, as every other
// dependency). Each foot is written as a gait CSV and analysed by `npm run gait`'s binary; its
// strides are matched to the reference events.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { runTool } from './run-tool.mjs';

const repo = resolve(new URL('..', import.meta.url).pathname);
const VERSION = '2.6.0';
const cache = join(repo, 'node_modules/.cache/gaitmap');
const data = join(cache, `gaitmap-${VERSION}`, 'example_data');
const RATE_HZ = 204.8;
/** A detected event this close to a reference event is its match, s. */
const MATCH_S = 0.15;

/** gaitmap's sdist (holds example_data/), downloaded and unpacked once. */
function fetchData() {
  if (existsSync(join(data, 'stride_events_sample.csv'))) return;
  mkdirSync(cache, { recursive: true });
  try {
    execFileSync('python3', ['-m', 'pip', 'download', `gaitmap==${VERSION}`, '--no-deps', '--no-binary', ':all:', '--quiet', '-d', cache], {
      stdio: ['ignore', 'ignore', 'inherit'],
    });
  } catch (e) {
    throw new Error(`could not fetch gaitmap ${VERSION}'s source package with pip (python3 -m pip download): ${e.message}`);
  }
  const sdist = readdirSync(cache).find((f) => f === `gaitmap-${VERSION}.tar.gz`);
  if (!sdist) throw new Error(`pip did not leave gaitmap-${VERSION}.tar.gz in ${cache}`);
  execFileSync('tar', ['xzf', join(cache, sdist), '-C', cache, `gaitmap-${VERSION}/example_data`, `gaitmap-${VERSION}/LICENSE`]);
}

/** The two feet as gait CSVs (m/s², rad/s); the reference events per foot, s. */
function prepare(outDir) {
  const lines = readFileSync(join(data, 'imu_sample.csv'), 'utf8').trim().split('\n');
  const sensors = lines[0].split(',');
  const axes = lines[1].split(',');
  const rows = lines.slice(2).map((l) => l.split(',').map(Number));
  const files = {};
  for (const foot of ['left', 'right']) {
    const col = (axis) => {
      const i = sensors.findIndex((s, k) => s === `${foot}_sensor` && axes[k] === axis);
      if (i < 0) throw new Error(`imu_sample.csv has no ${foot}_sensor ${axis}`);
      return i;
    };
    const acc = ['acc_x', 'acc_y', 'acc_z'].map(col);
    const gyr = ['gyr_x', 'gyr_y', 'gyr_z'].map(col);
    const out = ['t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z'];
    for (const r of rows) {
      const t = r[0] / RATE_HZ;
      out.push([t.toFixed(6), ...acc.map((i) => r[i]), ...gyr.map((i) => ((r[i] * Math.PI) / 180).toFixed(7))].join(','));
    }
    files[foot] = join(outDir, `${foot}.csv`);
    writeFileSync(files[foot], `${out.join('\n')}\n`);
  }
  const ev = readFileSync(join(data, 'stride_events_sample.csv'), 'utf8').trim().split('\n');
  const head = ev[0].split(',');
  const at = (r, name) => r[head.indexOf(name)];
  const reference = { left: { heelStrikesS: [], toeOffsS: [] }, right: { heelStrikesS: [], toeOffsS: [] } };
  for (const line of ev.slice(1)) {
    const r = line.split(',');
    const ref = reference[at(r, 'foot')];
    for (const name of ['pre_ic', 'ic']) {
      const t = Number(at(r, name)) / RATE_HZ;
      if (Number.isFinite(t) && !ref.heelStrikesS.some((x) => Math.abs(x - t) < 1e-6)) ref.heelStrikesS.push(t);
    }
    ref.toeOffsS.push(Number(at(r, 'tc')) / RATE_HZ);
  }
  for (const ref of Object.values(reference)) ref.heelStrikesS.sort((a, b) => a - b);
  return { files, reference };
}

/** Match detected events to reference events (nearest within MATCH_S, one each). */
function match(detected, reference) {
  const errorsMs = [];
  let missed = 0;
  const used = new Set();
  for (const r of reference) {
    let best = -1;
    detected.forEach((d, i) => {
      if (!used.has(i) && Math.abs(d - r) <= MATCH_S && (best < 0 || Math.abs(d - r) < Math.abs(detected[best] - r))) best = i;
    });
    if (best < 0) missed++;
    else {
      used.add(best);
      errorsMs.push(1000 * (detected[best] - r));
    }
  }
  // Detections inside the span the reference covers that match none (outside it the reference
  // has no events: the turn and the ends of the walk).
  const [from, to] = [Math.min(...reference) - 0.5, Math.max(...reference) + 0.5];
  const extra = detected.filter((d, i) => !used.has(i) && d >= from && d <= to).length;
  const abs = errorsMs.map(Math.abs).sort((a, b) => a - b);
  const median = abs.length ? abs[Math.floor(abs.length / 2)] : NaN;
  const mean = errorsMs.length ? errorsMs.reduce((a, b) => a + b, 0) / errorsMs.length : NaN;
  return {
    reference: reference.length,
    matched: errorsMs.length,
    missed,
    extra,
    medianAbsMs: median,
    meanMs: mean,
    maxAbsMs: abs[abs.length - 1] ?? NaN,
  };
}

fetchData();
const outDir = join(cache, 'csv');
mkdirSync(outDir, { recursive: true });
const { files, reference } = prepare(outDir);
const results = {};
for (const foot of ['left', 'right']) {
  const json = runTool('gait', [files[foot]], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] });
  const report = JSON.parse(json);
  const hs = report.strides.map((s) => s.heel_strike_s);
  // A stride's end is the next heel strike: the last one counts too.
  const last = report.strides.at(-1)?.next_heel_strike_s;
  if (Number.isFinite(last)) hs.push(last);
  const to = report.strides.map((s) => s.toe_off_s);
  results[foot] = {
    strides: report.strides.length,
    heelStrike: match(hs, reference[foot].heelStrikesS),
    toeOff: match(to, reference[foot].toeOffsS),
  };
}

if (process.argv.includes('--json')) {
  console.log(JSON.stringify(results));
} else {
  const f = (v, d = 1) => (Number.isFinite(v) ? v.toFixed(d) : '–');
  console.log(`\nbench:gait-reference — gaitmap ${VERSION} example walk (real foot IMUs, 204.8 Hz) against motion capture\n`);
  console.log('| foot | event | reference | matched | missed | extra | median abs error ms | mean error ms | max abs ms |');
  console.log('|---|---|---|---|---|---|---|---|---|');
  for (const [foot, r] of Object.entries(results)) {
    for (const [name, m] of [
      ['heel strike', r.heelStrike],
      ['toe off', r.toeOff],
    ]) {
      console.log(
        `| ${foot} | ${name} | ${m.reference} | ${m.matched} | ${m.missed} | ${m.extra} | ${f(m.medianAbsMs)} | ${f(m.meanMs)} | ${f(m.maxAbsMs)} |`,
      );
    }
  }
}
