// `npm run bench:sync -- --qemu [--minutes M] [--ppm-scale K] [--events N]`: the time sync on three
// real QEMU firmware modules whose time bases run −40, 0 and +40 ppm (× K; `sim_set_clock_ppm`),
// streaming for M minutes (30 / K by default) while this script sends each a time beacon a second
// as the app does and fits each module's clock with the app's own code (the live worker's
// `LiveSession`: its TIME_SYNC answers feed `sync/clock_fit.rs`).
//
// The ground truth is one the firmware cannot fake: N times in the session the script sends one
// `sim_set_motion` spin to the three modules at once. Each module's simulated motion starts when it
// handles the command, on true time; the spin's onset is found in the streamed samples (the
// magnetometer's heading, extrapolated back to where it left the still one: a fraction of a
// sample) and mapped onto the host's time base with the module's fitted clock. The three onsets
// happened at the host time the command was sent plus each module's delivery delay, measured as
// half its ACK's round trip (the delay is in [0, round trip]; the figures print the bound). What
// remains is the misalignment the fit leaves: its spread over the modules, at the end and the
// largest, with the clock fitted over the whole session (as a recording is read) and as the live
// view had it then. The joint-angle error those misalignments cause on the simulated arm and leg
// is `clock_sync --shifts-ms`'s arithmetic (the simulated benchmark's, reused).
//
// Time compressed: `--ppm-scale 10` runs 3 min at −400/0/+400 ppm, the same accumulated drift as
// 30 min at ±40 ppm (72 ms apart at the end), with 10 × fewer beacons for the fit (conservative).
import { loadavg } from 'node:os';
import WebSocket from 'ws';
import { SIM_OPCODE, simClockPpmArgs, simMotionArgs, simPoseArgs, startFirmwareBridge } from '../tests/e2e/harness.mjs';
import { simCommandTogether } from '../tests/e2e/live-arm.mjs';
import * as fusion from '../web/src/wasm-pkg/wasm_fusion.js';
import { runTool } from './run-tool.mjs';

const BASE_PPM = [-40, 0, 40];
/** The spin's rate, °/s: within every gyroscope range of the module (245 dps and up). */
const SPIN_DPS = 200;
/** Samples after the onset whose heading locates it (0.3 s at 100 Hz: 60° of turn). */
const ONSET_SAMPLES = 30;
/** An event is tried again (up to `ATTEMPTS` times) while a module's ACK took longer than this
 * round trip: the delivery delay is known to half of it. */
const GOOD_RTT_MS = 4;
const ATTEMPTS = 4;
const BEACON_INTERVAL_MS = 1000; // web/src/live/module-links.ts, beaconIntervalMs
const ANSWER_TIMEOUT_MS = 3000; // the app's ask()

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
/** The app's host clock: Unix time, ms (`performance.timeOrigin + performance.now()`). */
const hostNowMs = () => performance.timeOrigin + performance.now();

function option(name, fallback) {
  const i = process.argv.indexOf(name);
  if (i < 0) return fallback;
  const v = Number(process.argv[i + 1]);
  if (!Number.isFinite(v) || v <= 0) throw new Error(`${name} needs a positive number, got ${process.argv[i + 1]}`);
  return v;
}

/** One module: its link, the app's live session fitting its clock, and its streamed samples. */
function connect(url) {
  const ws = new WebSocket(url);
  const session = new fusion.LiveSession('');
  const decoder = new fusion.ProtocolDecoder();
  const m = {
    url,
    ws,
    session,
    /** Streamed samples: device time (µs), magnetometer x, y and gyroscope z (counts). */
    t_us: [],
    mag_x: [],
    mag_y: [],
    gyr_z: [],
    /** The first sample's device time after DEVICE_INFO (before it the live session has no scale
     * factors and skips samples): the origin of the session's time axis (`clock()`'s t). */
    t0_us: undefined,
    info: false,
    /** Answers by (opcode, seq) → host ms of arrival. */
    answers: new Map(),
    beacons: 0,
  };
  ws.binaryType = 'nodebuffer';
  ws.on('message', (data) => {
    const bytes = new Uint8Array(data);
    const arrivedMs = hostNowMs();
    session.push(bytes);
    session.takeSamples(); // the live worker's rows; this benchmark reads the samples below
    for (const msg of decoder.push(bytes)) {
      if (msg.type === 'device_info') m.info = true;
      if (msg.type === 'sample') {
        if (m.info) m.t0_us ??= msg.t_us;
        m.t_us.push(msg.t_us);
        m.mag_x.push(msg.mag[0]);
        m.mag_y.push(msg.mag[1]);
        m.gyr_z.push(msg.gyr[2]);
      } else if (msg.type === 'ack' || msg.type === 'nack' || msg.type === 'time_sync' || msg.type === 'device_info') {
        m.answers.set(`${msg.opcode}/${msg.req_seq}`, { arrivedMs, msg });
      }
    }
  });
  return new Promise((resolve, reject) => ws.once('open', () => resolve(m)).once('error', reject));
}

/** The module's device time on the host's time base (Unix ms) by a `LiveSession.clock()`. */
function hostMsOf(m, clock, tUs) {
  const [tRefS, hostRefMs, driftPpm] = clock;
  const tS = (tUs - m.t0_us) * 1e-6;
  return hostRefMs + (tS - tRefS) * 1000 * (1 - driftPpm * 1e-6);
}

async function answer(m, key, timeoutMs) {
  const end = performance.now() + timeoutMs;
  while (performance.now() < end) {
    const a = m.answers.get(key);
    if (a) {
      m.answers.delete(key);
      return a;
    }
    await sleep(1);
  }
  return undefined;
}

/** A beacon a second, as the app's module links send them: the next one a second after the
 * answer (or the 3 s timeout). */
async function beaconLoop(m, running) {
  while (running.on) {
    const frame = m.session.timeBeacon(hostNowMs() * 1000);
    const key = `${0x0b}/${m.session.lastSeq}`;
    m.ws.send(frame);
    if (await answer(m, key, ANSWER_TIMEOUT_MS)) m.beacons++;
    await sleep(BEACON_INTERVAL_MS);
  }
}

let simSeq = 0;
/** One simulator command to every module at once (one send each, back to back); resolves with
 * the host time it was sent and each module's round trip to its ACK, ms. */
async function together(modules, opcode, args) {
  const seq = 100 + (simSeq++ % 100);
  const frame = Buffer.from([0, ...fusion.encodeCommand(seq, opcode, args)]);
  const sentMs = hostNowMs();
  for (const m of modules) m.ws.send(frame);
  const acks = await Promise.all(modules.map((m) => answer(m, `${opcode}/${seq}`, ANSWER_TIMEOUT_MS)));
  return { sentMs, rttMs: acks.map((a) => (a && a.msg.type === 'ack' ? a.arrivedMs - sentMs : Number.POSITIVE_INFINITY)) };
}

/** The spin's onset in module m's samples after host time `sentMs`, device µs: the first sample
 * turning, then the heading of the next ONSET_SAMPLES (magnetometer x, y: sensor z is up) fitted by
 * a line and followed back to the still heading before it. */
function onsetUs(m, fromUs) {
  const start = m.t_us.findIndex((t) => t >= fromUs);
  if (start < 20)
    throw new Error(
      `${m.url}: no still samples before the spin (from ${fromUs} µs; ${m.t_us.length} samples, ${m.t_us[0]} … ${m.t_us.at(-1)} µs; ${m.beacons} beacons)`,
    );
  const still = Array.from({ length: 20 }, (_, k) => start - 20 + k);
  const gz0 = still.reduce((s, i) => s + m.gyr_z[i], 0) / still.length;
  const first = m.gyr_z.findIndex((g, i) => i >= start && Math.abs(g - gz0) > 200);
  if (first < 0 || first + ONSET_SAMPLES > m.t_us.length) throw new Error(`${m.url}: the spin was not seen in the samples`);
  const heading = (i) => Math.atan2(m.mag_y[i], m.mag_x[i]);
  const h0 = Math.atan2(
    still.reduce((s, i) => s + Math.sin(heading(i)), 0),
    still.reduce((s, i) => s + Math.cos(heading(i)), 0),
  );
  const wrap = (a) => Math.atan2(Math.sin(a), Math.cos(a));
  // Least squares of (t, turned angle) over the samples after the onset.
  const pts = Array.from({ length: ONSET_SAMPLES }, (_, k) => [(m.t_us[first + k] - m.t_us[first]) * 1e-6, wrap(heading(first + k) - h0)]);
  const n = pts.length;
  const mx = pts.reduce((s, p) => s + p[0], 0) / n;
  const my = pts.reduce((s, p) => s + p[1], 0) / n;
  const slope = pts.reduce((s, p) => s + (p[0] - mx) * (p[1] - my), 0) / pts.reduce((s, p) => s + (p[0] - mx) ** 2, 0);
  const rateDps = Math.abs((slope * 180) / Math.PI);
  if (Math.abs(rateDps - SPIN_DPS) > 0.05 * SPIN_DPS)
    throw new Error(`${m.url}: the heading turned at ${rateDps.toFixed(1)} °/s, not ${SPIN_DPS}`);
  const backS = mx - my / slope; // where the line crosses the still heading
  return m.t_us[first] + backS * 1e6;
}

const spread = (xs) => Math.max(...xs) - Math.min(...xs);
const fmt = (xs, digits = 2) => xs.map((x) => x.toFixed(digits)).join(' / ');

async function main() {
  const scale = option('--ppm-scale', 1);
  const minutes = option('--minutes', 30 / scale);
  const events = Math.round(option('--events', 6));
  const ppm = BASE_PPM.map((p) => p * scale);
  if (Math.max(...ppm.map(Math.abs)) > 1000)
    throw new Error(`--ppm-scale ${scale}: sim_set_clock_ppm takes at most ±1000 ppm (scale ≤ 25)`);
  const sessionS = minutes * 60;
  if (sessionS < 60) throw new Error(`--minutes ${minutes}: at least 1 (a minute of beacons fits the drift)`);
  const loadStart = loadavg();
  console.log(
    `bench:sync --qemu: three QEMU modules at ${ppm.join(', ')} ppm, ${minutes} min of session, ${events} spin events, ` +
      `beacons 1 Hz (load ${loadStart.map((x) => x.toFixed(1)).join(' ')})`,
  );
  const bridges = [];
  const running = { on: true };
  try {
    for (let k = 0; k < 3; k++) bridges.push(await startFirmwareBridge({ boardId: k + 1 }));
    const urls = bridges.map((b) => b.url);
    // The crystals' rates from boot, then the still pose the spins start from (sensor z up: the
    // spin turns the field's horizontal part in the x-y plane).
    for (let k = 0; k < 3; k++) await simCommandTogether([urls[k]], SIM_OPCODE.setClockPpm, simClockPpmArgs(ppm[k]));
    await simCommandTogether(urls, SIM_OPCODE.setPose, simPoseArgs([1, 0, 0, 0]));
    const modules = await Promise.all(urls.map(connect));
    // The app's handshake: DEVICE_INFO first (the samples' scale factors), then the stream.
    for (const m of modules) {
      m.ws.send(Buffer.from([0, ...m.session.command('get_info')]));
      if (!(await answer(m, `${0x09}/${m.session.lastSeq}`, ANSWER_TIMEOUT_MS))) throw new Error(`${m.url}: no DEVICE_INFO`);
      m.ws.send(m.session.command('start_stream'));
    }
    const startMs = hostNowMs();
    const beaconing = modules.map((m) => beaconLoop(m, running));
    const results = [];
    for (let e = 0; e < events; e++) {
      const atS = events === 1 ? sessionS - 10 : 30 + ((sessionS - 40) * e) / (events - 1);
      await sleep(Math.max(0, startMs + atS * 1000 - hostNowMs()));
      let best;
      for (let attempt = 0; attempt < ATTEMPTS; attempt++) {
        const spin = await together(modules, SIM_OPCODE.setMotion, simMotionArgs('spinZ', SPIN_DPS));
        await sleep(800);
        await together(modules, SIM_OPCODE.setPose, simPoseArgs([1, 0, 0, 0]));
        await sleep(700);
        if (!best || Math.max(...spin.rttMs) < Math.max(...best.rttMs))
          best = { ...spin, liveClocks: modules.map((m) => m.session.clock()) };
        if (Math.max(...spin.rttMs) <= GOOD_RTT_MS) break;
      }
      if (!Number.isFinite(Math.max(...best.rttMs))) throw new Error(`event ${e + 1}: a module did not acknowledge the spin`);
      // The device time of the send on each module's live clock, less 0.3 s: the search for the
      // onset starts there, the 0.2 s before it still (an attempt before ended 0.7 s before).
      best.onsetsUs = modules.map((m, k) => {
        const [tRefS, hostRefMs, driftPpm] = best.liveClocks[k];
        const sentTS = tRefS + (best.sentMs - 300 - hostRefMs) / 1000 / (1 - driftPpm * 1e-6);
        return onsetUs(m, m.t0_us + sentTS * 1e6);
      });
      best.atS = (best.sentMs - startMs) / 1000;
      results.push(best);
      console.log(
        `  event ${e + 1} at ${best.atS.toFixed(0)} s: ACK round trips ${fmt(best.rttMs, 1)} ms, live drifts ${fmt(
          best.liveClocks.map((c) => c[2]),
          1,
        )} ppm`,
      );
    }
    running.on = false;
    await Promise.all(beaconing);
    const finalClocks = modules.map((m) => m.session.clock());
    // Misalignment of each module at each event: its onset on the fitted time base less the host
    // time it happened at (sent + half the round trip), ms.
    const misalign = (clocks, r) => modules.map((m, k) => hostMsOf(m, clocks[k], r.onsetsUs[k]) - (r.sentMs + r.rttMs[k] / 2));
    const rows = results.map((r) => ({
      atS: r.atS,
      rawMs: spread(modules.map((m, k) => hostMsOf(m, finalClocks[k], r.onsetsUs[k]) - r.sentMs)),
      finalMs: misalign(finalClocks, r),
      liveMs: misalign(r.liveClocks, r),
      boundMs: Math.max(...r.rttMs) / 2,
    }));
    console.log('\nper module (fitted over the whole session):');
    modules.forEach((m, k) => {
      const [, , driftPpm, beacons] = finalClocks[k];
      const bootMs = hostMsOf(m, finalClocks[k], 0) - startMs;
      console.log(
        `  ${m.url}: set ${ppm[k]} ppm, fitted drift ${driftPpm.toFixed(1)} ppm, offset ${bootMs.toFixed(1)} ms (its t_us 0 on the host's time base, from the session's start), ${beacons} beacons`,
      );
    });
    console.log(
      `\n${'event at s'.padEnd(11)} ${'onsets ms'.padStart(10)} ${'fit ms'.padStart(8)} ${'live ms'.padStart(8)} ${'± ms'.padStart(6)}`,
    );
    for (const r of rows)
      console.log(
        `${r.atS.toFixed(0).padEnd(11)} ${r.rawMs.toFixed(2).padStart(10)} ${spread(r.finalMs).toFixed(2).padStart(8)} ${spread(r.liveMs)
          .toFixed(2)
          .padStart(8)} ${r.boundMs.toFixed(2).padStart(6)}`,
      );
    const last = rows[rows.length - 1];
    const largest = (key) => Math.max(...rows.map((r) => spread(r[key])));
    console.log(
      `\nresidual misalignment from beacons (spread of the three modules; ± half the largest ACK round trip):` +
        `\n  fitted over the session: at the end ${spread(last.finalMs).toFixed(2)} ms (± ${last.boundMs.toFixed(2)}), largest ${largest('finalMs').toFixed(2)} ms` +
        `\n  live (the fit as the live view had it): at the end ${spread(last.liveMs).toFixed(2)} ms, largest ${largest('liveMs').toFixed(2)} ms` +
        `\n  (onsets unfitted for the delivery delay: largest spread ${Math.max(...rows.map((r) => r.rawMs)).toFixed(2)} ms)`,
    );
    // Joint angles: module 1, 2, 3 = proximal, middle, distal segment (−, 0, + ppm), each late by
    // its misalignment against the middle one.
    const shifts = rows.map((r) => r.finalMs.map((x) => x - r.finalMs[1]).join(',')).join(';');
    const angles = runTool('clock_sync', ['--shifts-ms', shifts], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] });
    console.log(
      `joint-angle error from these misalignments (simulated arm and leg, RMS over the session):\n  ${angles.trim().split('\n').join('\n  ')}`,
    );
    console.log(
      `load at the end: ${loadavg()
        .map((x) => x.toFixed(1))
        .join(' ')}`,
    );
    for (const m of modules) m.ws.close();
  } finally {
    running.on = false;
    for (const b of bridges) await b.close();
  }
}

main().catch((e) => {
  console.error(`bench:sync --qemu: ${e.message}`);
  process.exit(1);
});
