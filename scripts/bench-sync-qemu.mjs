// `npm run bench:sync -- --qemu [--taps] [--minutes M] [--ppm-scale K] [--events N]`: the time sync on three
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
//
// `--taps`: modules logging alone, no beacons at all. Four taps (`sim_set_motion` profile 5, a
// knock) go to the three modules at once 8 s into the session and again 22 s before its end, as a
// user knocks the modules together; each module's streamed bytes are opened as one session by the
// app's own reader (`openRecording`, `absorb`, `completeSession`: wasm-fusion's
// sync/session_alignment.rs and sync/sync_event.rs find the taps and fit offset and drift). The
// spins, sent at other times, are the ground truth as above, mapped by that alignment. A tap
// reaches each module after its own delivery delay, which a real knock does not have: the figures
// are given as measured and less the taps' measured delivery spread (half each tap's ACK round
// trip, the modules' difference interpolated between the start and the end).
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
    /** Everything the module sent (`--taps`: opened as its log by the app's reader), and when
     * each sample arrived (host ms: a rough clock to find the spins in the samples). */
    chunks: [],
    arrivedMs: [],
  };
  ws.binaryType = 'nodebuffer';
  ws.on('message', (data) => {
    const bytes = new Uint8Array(data);
    const arrivedMs = hostNowMs();
    m.chunks.push(bytes);
    session.push(bytes);
    session.takeSamples(); // the live worker's rows; this benchmark reads the samples below
    for (const msg of decoder.push(bytes)) {
      if (msg.type === 'device_info') m.info = true;
      if (msg.type === 'sample') {
        if (m.info) m.t0_us ??= msg.t_us;
        m.t_us.push(msg.t_us);
        m.arrivedMs.push(arrivedMs);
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

/** One spin event: the spin to all three at once (tried again while a round trip is long), then
 * back to the still pose; its onset in each module's samples. `snapshot()` is taken at each
 * attempt (the live clocks then); `deviceUsAt(state, k, hostMs)` maps a host time onto module k's
 * clock, roughly (the onset is searched from 0.3 s before the send). */
async function spinEvent(modules, snapshot, deviceUsAt) {
  let best;
  for (let attempt = 0; attempt < ATTEMPTS; attempt++) {
    const spin = await together(modules, SIM_OPCODE.setMotion, simMotionArgs('spinZ', SPIN_DPS));
    await sleep(800);
    await together(modules, SIM_OPCODE.setPose, simPoseArgs([1, 0, 0, 0]));
    await sleep(700);
    if (!best || Math.max(...spin.rttMs) < Math.max(...best.rttMs)) best = { ...spin, state: snapshot() };
    if (Math.max(...spin.rttMs) <= GOOD_RTT_MS) break;
  }
  if (!Number.isFinite(Math.max(...best.rttMs))) throw new Error('a module did not acknowledge the spin');
  // The search for the onset starts 0.3 s before the send, the 0.2 s before it still (an attempt
  // before ended 0.7 s before).
  best.onsetsUs = modules.map((m, k) => onsetUs(m, deviceUsAt(best.state, k, best.sentMs - 300)));
  return best;
}

/** Joint angles: module 1, 2, 3 = proximal, middle, distal segment (−, 0, + ppm), each late by
 * its misalignment (ms, per event) against the middle one. */
function jointAngleLines(misalignMs) {
  const shifts = misalignMs.map((x) => x.map((v) => v - x[1]).join(',')).join(';');
  const angles = runTool('clock_sync', ['--shifts-ms', shifts], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] });
  return `joint-angle error from these misalignments (simulated arm and leg, RMS over the session):\n  ${angles
    .trim()
    .split('\n')
    .join('\n  ')}`;
}

/** The beacon mode: a beacon a second to each module, its clock fitted by the live session. */
async function runBeacons(modules, { sessionS, events, ppm }) {
  const running = { on: true };
  const startMs = hostNowMs();
  const beaconing = modules.map((m) => beaconLoop(m, running));
  const results = [];
  try {
    for (let e = 0; e < events; e++) {
      const atS = events === 1 ? sessionS - 10 : 30 + ((sessionS - 40) * e) / (events - 1);
      await sleep(Math.max(0, startMs + atS * 1000 - hostNowMs()));
      // The device time of a host time on each module's live clock at the attempt.
      const best = await spinEvent(
        modules,
        () => modules.map((m) => m.session.clock()),
        (liveClocks, k, hostMs) => {
          const [tRefS, hostRefMs, driftPpm] = liveClocks[k];
          return modules[k].t0_us + (tRefS + (hostMs - hostRefMs) / 1000 / (1 - driftPpm * 1e-6)) * 1e6;
        },
      );
      best.liveClocks = best.state;
      best.atS = (best.sentMs - startMs) / 1000;
      results.push(best);
      console.log(
        `  event ${e + 1} at ${best.atS.toFixed(0)} s: ACK round trips ${fmt(best.rttMs, 1)} ms, live drifts ${fmt(
          best.liveClocks.map((c) => c[2]),
          1,
        )} ppm`,
      );
    }
  } finally {
    running.on = false;
    await Promise.all(beaconing);
  }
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
  console.log(jointAngleLines(rows.map((r) => r.finalMs)));
}

/** The taps' peak, g: within the default ±2 g range (gravity lies across the knock). */
const TAP_G = 1.9;
/** The beats between a burst's taps, s: irregular (a steady beat gives the correlation side peaks). */
const TAP_BEATS_S = [0.55, 0.72, 0.48];
/** When the bursts start: s into the session, and s before its end. */
const TAPS_START_S = 8;
const TAPS_BEFORE_END_S = 22;

/** A burst of taps to the three modules at once: each tap's send and round trips. */
async function tapBurst(modules) {
  const taps = [];
  for (let i = 0; i <= TAP_BEATS_S.length; i++) {
    const t = await together(modules, SIM_OPCODE.setMotion, simMotionArgs('tap', TAP_G));
    if (!Number.isFinite(Math.max(...t.rttMs))) throw new Error('a module did not acknowledge a tap');
    taps.push(t);
    if (i < TAP_BEATS_S.length) await sleep(Math.max(0, t.sentMs + TAP_BEATS_S[i] * 1000 - hostNowMs()));
  }
  const atMs = taps.reduce((a, t) => a + t.sentMs, 0) / taps.length;
  // Each module's mean delivery delay over the burst (half the round trip), less module 1's.
  const delayMs = modules.map((_, k) => taps.reduce((a, t) => a + t.rttMs[k] / 2, 0) / taps.length);
  return { atMs, taps, lateMs: delayMs.map((d) => d - delayMs[0]), largestRttMs: Math.max(...taps.flatMap((t) => t.rttMs)) };
}

/** A module's device time at a host time, roughly: its samples' least-delayed arrival over the
 * 10 s before (no beacons: only to find the spin in the samples, ± a few ms of link latency). */
function roughDeviceUs(m, hostMs) {
  let best = Number.POSITIVE_INFINITY;
  for (let i = m.arrivedMs.length - 1; i >= 0 && m.arrivedMs[i] > hostMs - 10000; i--)
    best = Math.min(best, m.arrivedMs[i] - m.t_us[i] / 1000);
  if (!Number.isFinite(best)) throw new Error(`${m.url}: no samples in the 10 s before ${hostMs} ms`);
  return (hostMs - best) * 1000;
}

/** The taps mode: no beacons; taps at the start and the end, spins as the ground truth. */
async function runTaps(modules, { sessionS, events, ppm }) {
  const startMs = hostNowMs();
  const spinsAtS = Array.from({ length: events }, (_, e) => (events === 1 ? sessionS - 10 : 30 + ((sessionS - 40) * e) / (events - 1)));
  const plan = [
    { atS: TAPS_START_S, kind: 'taps' },
    { atS: sessionS - TAPS_BEFORE_END_S, kind: 'taps' },
    ...spinsAtS.map((atS) => ({ atS, kind: 'spin' })),
  ].sort((a, b) => a.atS - b.atS);
  const bursts = [];
  const spins = [];
  for (const step of plan) {
    await sleep(Math.max(0, startMs + step.atS * 1000 - hostNowMs()));
    if (step.kind === 'taps') {
      const b = await tapBurst(modules);
      bursts.push(b);
      console.log(
        `  taps at ${((b.atMs - startMs) / 1000).toFixed(0)} s: ${b.taps.length}, delivery later than module 1's ${fmt(b.lateMs, 2)} ms (largest ACK round trip ${b.largestRttMs.toFixed(1)} ms)`,
      );
    } else {
      const r = await spinEvent(
        modules,
        () => null,
        (_, k, hostMs) => roughDeviceUs(modules[k], hostMs),
      );
      r.atS = (r.sentMs - startMs) / 1000;
      spins.push(r);
      console.log(`  spin event ${spins.length} at ${r.atS.toFixed(0)} s: ACK round trips ${fmt(r.rttMs, 1)} ms`);
    }
  }
  // Each module's stream as its log file, opened together as one session by the app's reader.
  let rec;
  const t0Us = [];
  modules.forEach((m, k) => {
    // A log file is a 0x00 delimiter and the link's frames (as the app's live recorder writes it).
    const bytes = new Uint8Array(1 + m.chunks.reduce((n, c) => n + c.length, 0));
    let at = 1;
    for (const c of m.chunks) {
      bytes.set(c, at);
      at += c.length;
    }
    const one = fusion.openRecording(bytes);
    one.setFileName(`module ${k + 1}`);
    if (one.moduleCount !== 1 || one.tS(0).length !== m.t_us.length)
      throw new Error(`${m.url}: its stream read as ${one.moduleCount} module(s), ${one.tS(0).length} of ${m.t_us.length} samples`);
    t0Us.push(m.t_us[0]); // the file's time axis starts at its first sample
    if (rec) rec.absorb(one);
    else rec = one;
  });
  rec.completeSession();
  const align = modules.map((_, k) => {
    const [offsetS, driftPpm] = rec.alignment(k);
    return { method: rec.alignmentMethod(k), offsetS, driftPpm };
  });
  console.log('\nper module (the app reading the three streams as one session, no beacons):');
  for (const [k, a] of align.entries())
    console.log(
      `  ${modules[k].url}: set ${ppm[k]} ppm (${(ppm[k] - ppm[0]).toFixed(0)} against module 1), aligned by ${a.method}: offset ${(a.offsetS * 1000).toFixed(1)} ms, drift ${a.driftPpm.toFixed(1)} ppm`,
    );
  const unaligned = align.slice(1).filter((a) => a.method !== 'sync_events');
  if (unaligned.length)
    throw new Error(
      `the taps aligned ${3 - 1 - unaligned.length} of the 2 other modules by start and end events (${align.map((a) => a.method).join(', ')})`,
    );
  const sessionMs = (k, tUs) => (align[k].offsetS + ((tUs - t0Us[k]) * 1e-6) / (1 + align[k].driftPpm * 1e-6)) * 1000;
  // The taps' delivery difference at a host time: linear between the two bursts, as the
  // start-and-end fit carries it.
  const [b0, b1] = bursts;
  const lateAt = (k, hostMs) => b0.lateMs[k] + ((b1.lateMs[k] - b0.lateMs[k]) * (hostMs - b0.atMs)) / (b1.atMs - b0.atMs);
  const rows = spins.map((r) => {
    const measured = modules.map((_, k) => sessionMs(k, r.onsetsUs[k]) - (r.sentMs + r.rttMs[k] / 2));
    return {
      atS: r.atS,
      measured,
      corrected: measured.map((x, k) => x + lateAt(k, r.sentMs)),
      boundMs: Math.max(...r.rttMs) / 2 + Math.max(b0.largestRttMs, b1.largestRttMs) / 2,
    };
  });
  console.log(`\n${'event at s'.padEnd(11)} ${'taps ms'.padStart(8)} ${'less taps delivery ms'.padStart(22)} ${'± ms'.padStart(6)}`);
  for (const r of rows)
    console.log(
      `${r.atS.toFixed(0).padEnd(11)} ${spread(r.measured).toFixed(2).padStart(8)} ${spread(r.corrected).toFixed(2).padStart(22)} ${r.boundMs
        .toFixed(2)
        .padStart(6)}`,
    );
  const last = rows[rows.length - 1];
  const largest = (key) => Math.max(...rows.map((r) => spread(r[key])));
  console.log(
    `\nresidual misalignment from taps alone (spread of the three modules; ± half the largest spin and tap round trips):` +
      `\n  as measured: at the end ${spread(last.measured).toFixed(2)} ms (± ${last.boundMs.toFixed(2)}), largest ${largest('measured').toFixed(2)} ms` +
      `\n  less the taps' measured delivery spread: at the end ${spread(last.corrected).toFixed(2)} ms, largest ${largest('corrected').toFixed(2)} ms`,
  );
  console.log(jointAngleLines(rows.map((r) => r.corrected)));
}

async function main() {
  const scale = option('--ppm-scale', 1);
  const minutes = option('--minutes', 30 / scale);
  const events = Math.round(option('--events', 6));
  const taps = process.argv.includes('--taps');
  const ppm = BASE_PPM.map((p) => p * scale);
  if (Math.max(...ppm.map(Math.abs)) > 1000)
    throw new Error(`--ppm-scale ${scale}: sim_set_clock_ppm takes at most ±1000 ppm (scale ≤ 25)`);
  const sessionS = minutes * 60;
  if (sessionS < 60) throw new Error(`--minutes ${minutes}: at least 1 (a minute of beacons fits the drift)`);
  if (taps && sessionS < 2 * 60 + 10)
    throw new Error(`--taps --minutes ${minutes}: at least 2.2 (the end taps are looked for only past two minutes)`);
  const loadStart = loadavg();
  console.log(
    `bench:sync --qemu: three QEMU modules at ${ppm.join(', ')} ppm, ${minutes} min of session, ${events} spin events, ` +
      `${taps ? 'no beacons: taps at the start and the end' : 'beacons 1 Hz'} (load ${loadStart.map((x) => x.toFixed(1)).join(' ')})`,
  );
  const bridges = [];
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
    await (taps ? runTaps : runBeacons)(modules, { sessionS, events, ppm });
    console.log(
      `load at the end: ${loadavg()
        .map((x) => x.toFixed(1))
        .join(' ')}`,
    );
    for (const m of modules) m.ws.close();
  } finally {
    for (const b of bridges) await b.close();
  }
}

main().catch((e) => {
  console.error(`bench:sync --qemu: ${e.message}`);
  process.exit(1);
});
