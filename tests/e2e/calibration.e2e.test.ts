// The calibration wizard against the real firmware: QEMU runs the simulated-sensor image behind
// the bridge of `npm run device`; the test moves the simulated sensor with its test commands
// (poses, turns) while clicking through the wizard like a user, then checks what the module
// stores.
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { LiveRow } from '../../web/src/live/live-messages';
import { fusion } from '../web/wasm';
import {
  type App,
  openApp,
  type PositionName,
  quatFromAxisAngle,
  receiveFromDevice,
  SCREENSHOT_DIR,
  SIM_OPCODE,
  SIM_PROFILE,
  SIX_POSES,
  type SimErrorModel,
  sendToDevice,
  simErrorModelArgs,
  simGyrMatrixArgs,
  simMotionArgs,
  simPoseArgs,
  startFirmwareBridge,
} from './harness.mjs';

type Bridge = Awaited<ReturnType<typeof startFirmwareBridge>>;

let seq = 100;
const command = (opcode: number, args: Uint8Array) => fusion.encodeCommand(seq++ & 0xff, opcode, args);
const motion = (profile: number, rateDps: number) => command(SIM_OPCODE.setMotion, simMotionArgs(profile, rateDps));
const pose = (q: readonly number[]) => command(SIM_OPCODE.setPose, simPoseArgs(q));

/** Sensor errors the simulated module gets: gains, misalignment, offsets, hard and soft iron
 * (raw = M · ideal + offset, counts), all well beyond what the nominal scale factors hide. */
const INJECTED: Required<SimErrorModel> = {
  accMatrix: [1.03, 0.012, -0.006, 0.004, 0.975, 0.015, -0.009, 0.007, 1.018],
  accOffset: [410, -260, 180],
  gyrOffset: [35, -22, 14],
  magMatrix: [1.09, 0.05, 0.02, 0.05, 0.92, -0.04, 0.02, -0.04, 1.01],
  magOffset: [520, -310, 190],
};
/** The simulated gyroscope's sensitivity and misalignment (raw = M · ideal + offset): axes reading
 * 3 % high, 2.5 % low and 2 % high, each tilted ≈ 1° towards the others. */
const INJECTED_GYR = [1.03, 0.012, -0.014, 0.015, 0.975, 0.01, -0.009, 0.016, 1.02];
/** Peak rate of the simulated turns between poses, °/s (a brisk hand; within the ±245 °/s range). */
const TURN_PEAK_DPS = 150;

/** The simulated earth field (firmware/src/sim/sim_motion.c), NWU, gauss. */
const FIELD_NWU_GAUSS = [0.22, 0, -0.4];

type V3 = [number, number, number];
/** Earth vector e in sensor axes for the sensor-to-earth quaternion q: qᵀ-rotate. */
function earthToSensor(q: readonly number[], e: readonly number[]): V3 {
  const [w, x, y, z] = q;
  const r = [
    [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
  ];
  return [0, 1, 2].map((i) => r[0][i] * e[0] + r[1][i] * e[1] + r[2][i] * e[2]) as V3;
}
const mul = (m: readonly number[], v: readonly number[]): V3 =>
  [0, 1, 2].map((i) => m[i * 3] * v[0] + m[i * 3 + 1] * v[1] + m[i * 3 + 2] * v[2]) as V3;
const add = (a: readonly number[], b: readonly number[]): V3 => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const norm = (v: readonly number[]) => Math.hypot(v[0], v[1], v[2]);
const dot = (a: readonly number[], b: readonly number[]) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

/** Each raw gyroscope axis's sensitivity error, %: |row i of M| − 1 (what the wizard shows). */
const sensitivityPct = (m: readonly number[]) => [0, 1, 2].map((i) => (norm(m.slice(3 * i, 3 * i + 3)) - 1) * 100);

/** The rotation vector, °, the gyroscope integrates over each turn of a stream: samples (time,
 * rate in °/s) split into the runs where |rate| > 3 °/s, each widened by 5 still samples on either
 * side, integrated by the trapezoid rule on the module's time stamps. */
function integratedTurnsDeg(samples: { tS: number; dps: V3 }[]): V3[] {
  const moving = samples.map((s) => norm(s.dps) > 3);
  const turns: V3[] = [];
  for (let i = 0; i < samples.length; i++) {
    if (!moving[i] || (i > 0 && moving[i - 1])) continue;
    let end = i;
    while (end + 1 < samples.length && moving[end + 1]) end++;
    const [a, b] = [Math.max(1, i - 5), Math.min(samples.length - 1, end + 5)];
    const v: V3 = [0, 0, 0];
    for (let k = a; k <= b; k++) {
      const dt = samples[k].tS - samples[k - 1].tS;
      for (let j = 0; j < 3; j++) v[j] += ((samples[k].dps[j] + samples[k - 1].dps[j]) / 2) * dt;
    }
    if (end - i > 20) turns.push(v);
    i = end;
  }
  return turns;
}

const qmul = (a: readonly number[], b: readonly number[]) => [
  a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
  a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
  a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
  a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
];

/** Sensor-to-earth poses with each face and each corner of the module up (the wizard's target
 * directions), each tilted by 3–5° about a different horizontal axis. */
function tiltedPoses(): number[][] {
  const c = 1 / Math.sqrt(3);
  const up: V3[] = [
    [0, 0, 1],
    [0, 0, -1],
    [0, 1, 0],
    [0, -1, 0],
    [1, 0, 0],
    [-1, 0, 0],
  ];
  for (const x of [c, -c]) for (const y of [c, -c]) for (const z of [c, -c]) up.push([x, y, z]);
  return up.map((d, i) => {
    const a = (i * 2.4) % (2 * Math.PI);
    return qmul(quatFromAxisAngle([Math.cos(a), Math.sin(a), 0], 3 + (i % 3)), poseWithUp(d));
  });
}

/** The sensor-to-earth pose with sensor direction `d` (unit) up: the shortest rotation taking d
 * onto earth z (axis d × z). */
function poseWithUp(d: readonly number[]): number[] {
  const w = 1 + d[2];
  const q = w < 1e-6 ? [0, 1, 0, 0] : [w, d[1], -d[0], 0];
  const n = Math.hypot(...q);
  return q.map((v) => v / n);
}

/** Random unit quaternions (deterministic). */
function orientations(n: number): number[][] {
  let s = 7;
  const rnd = () => {
    s = (s * 1103515245 + 12345) % 2 ** 31;
    return (s / 2 ** 31) * 2 - 1;
  };
  return Array.from({ length: n }, () => {
    const q = [rnd(), rnd(), rnd(), rnd()];
    const l = Math.hypot(...q);
    return q.map((v) => v / l);
  });
}

/** Ask the module for its calibration and device info as a second client, and decode them. */
async function readModule(url: string): Promise<{ calibration: Record<string, unknown>; info: Record<string, unknown> }> {
  const listening = receiveFromDevice(url, 1500);
  await new Promise((r) => setTimeout(r, 100));
  await sendToDevice(url, fusion.encodeCalGet(seq++ & 0xff));
  await sendToDevice(url, fusion.encodeSimpleCommand(seq++ & 0xff, 'get_info'));
  const session = new fusion.LiveSession('');
  const messages = session.push(await listening) as Record<string, unknown>[];
  session.free();
  const calibration = messages.filter((m) => m.type === 'calibration').pop();
  const info = messages.filter((m) => m.type === 'device_info').pop();
  if (!calibration || !info) throw new Error(`no CALIBRATION / DEVICE_INFO in the answer (${messages.map((m) => m.type).join(', ')})`);
  return { calibration, info };
}

describe('calibration wizard with the firmware in QEMU', () => {
  let app: App;
  let bridge: Bridge;
  beforeAll(async () => {
    bridge = await startFirmwareBridge();
    app = await openApp();
    const { page } = app;
    await page.click('#tab-live');
    await page.fill('#virtual-url', bridge.url);
    await page.click('#connect-virtual');
    await page.waitForFunction(() => Number(document.body.dataset.liveSamples) > 100, undefined, { timeout: 30_000 });
  });
  afterAll(async () => {
    await app?.close();
    await bridge?.close();
  });

  it('calibrates a module with injected sensor errors, stores it on the module, and the module then reads 1 g and a constant |B| in any orientation', async () => {
    const { page } = app;
    await sendToDevice(bridge.url, command(SIM_OPCODE.setErrorModel, simErrorModelArgs(INJECTED)));
    await sendToDevice(bridge.url, command(SIM_OPCODE.setGyrMatrix, simGyrMatrixArgs(INJECTED_GYR)));
    await sendToDevice(bridge.url, pose(SIX_POSES['Z up']));
    // Record the whole session in the Live tab too: the next test calibrates from that log.
    await page.click('#live-record');
    await page.waitForSelector('body[data-live-recording=recording]');
    await page.click('#tab-calibration');
    await page.click('#cal-start');
    await page.waitForSelector('#cal-panel [data-role=gyro]', { timeout: 15_000 });
    // The 2 s mean of a gyroscope with ≈ 3 counts rms of noise (σ of the mean ≈ 0.2 counts):
    // within 1 count (≈ 5σ) of the injected offset, as the table shows it ("offset, counts" row).
    const measured = (await page.locator('#cal-panel [data-role=gyro] tr:nth-child(2) td').allTextContents()).map(Number);
    INJECTED.gyrOffset.forEach((o, k) => {
      expect(Math.abs(measured[k] - o), `gyroscope offset ${measured}`).toBeLessThan(1);
    });
    await page.click('#cal-panel [data-action=next]');

    // Fourteen still poses — each face and each corner up — each tilted by 3–5° as a hand or a
    // table leaves it, reached by turning the module (the gyroscope reads the turns), held until
    // the wizard has recorded it.
    await sendToDevice(bridge.url, motion(SIM_PROFILE.turn, TURN_PEAK_DPS));
    const poses = tiltedPoses();
    const started = Date.now();
    for (const [i, q] of poses.entries()) {
      // Straight from one pose to the next: a pose set mid-turn would step the rate (a hand's is
      // continuous), which the wizard's sample-by-sample integration cannot follow.
      await sendToDevice(bridge.url, pose(q));
      await page.waitForSelector(`body[data-cal-poses="${i + 1}"]`, { timeout: 15_000 });
      if (i === 2) await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-2-accel-three.png') });
    }
    const poseSeconds = (Date.now() - started) / 1000;
    // Held again in a pose already recorded: said so.
    await sendToDevice(bridge.url, pose(poses[0]));
    await expect
      .poll(async () => await page.textContent('#cal-panel [data-role=note]').catch(() => ''), { timeout: 10_000 })
      .toMatch(/already recorded/);
    const accel = (await page.textContent('#cal-panel [data-role=accel-result]'))!;
    const predictedWorst = Number(/worst over all directions ([\d.]+) %/.exec(accel)?.[1]);
    expect(predictedWorst, accel).toBeLessThan(0.3);
    expect(await page.textContent('#cal-panel .progress-count')).toMatch(/every direction covered/);
    // The gyroscope's sensitivity, fitted from the turns between the poses: the injected errors
    // (+3.0, −2.5, +2.0 %) within 0.3 percentage points.
    const shownPct = (await page.getAttribute('body', 'data-cal-gyro-gain'))?.split(' ').map(Number) ?? [];
    expect(shownPct, (await page.textContent('#cal-panel')) ?? '').toHaveLength(3);
    sensitivityPct(INJECTED_GYR).forEach((want, k) => {
      expect(Math.abs(shownPct[k] - want), `sensitivity shown ${shownPct}, injected ${sensitivityPct(INJECTED_GYR)}`).toBeLessThan(0.3);
    });
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-2-accel-done.png') });
    await page.click('#cal-panel [data-action=next]');

    // Turn the module through all directions until every figure passes.
    await sendToDevice(bridge.url, motion(3, 120)); // one pass over the sphere takes 3600/120 = 30 s
    await page.waitForSelector('body[data-cal-mag-pass=true]', { timeout: 90_000 });
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-3-mag-done.png') });
    await page.click('#tab-live');
    await page.click('#live-record');
    await page.waitForSelector('body[data-live-recording=stopped]');
    await page.click('#tab-calibration');
    await page.click('#cal-panel [data-action=next]');
    await page.waitForSelector('body[data-cal-step=review]');
    expect(await page.textContent('#cal-panel [data-role=verdict]')).toMatch(/^Good calibration/);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-4-review.png') });

    // The live check after sending is made in an orientation none of the poses had.
    // (+x and a little +y up: 27° from the X-up face, 39° from the nearest corners.)
    const checkPose = poseWithUp([2 / Math.sqrt(5), 1 / Math.sqrt(5), 0]);
    await sendToDevice(bridge.url, pose(checkPose));
    await page.click('#cal-panel [data-action=send]');
    await page.waitForSelector('body[data-cal-sent]', { timeout: 30_000 });
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-5-sent.png') });
    expect(await page.getAttribute('body', 'data-cal-sent'), (await page.textContent('#cal-panel'))!).toBe('ok');
    expect(Math.abs(Number(await page.getAttribute('body', 'data-cal-live-g')) - 1)).toBeLessThan(0.003);
    expect(await page.textContent('#cal-history')).toMatch(/sent/);

    // The gyroscope's G is on the module: a format-2 block whose G undoes the injected matrix.
    const before = await readModule(bridge.url);
    const G = before.calibration.gyr_m as number[];
    const gyrOffset = before.calibration.gyr_offset as number[];
    expect(G, 'a format-2 block carries gyr_m').toHaveLength(9);
    const GM = Array.from({ length: 9 }, (_, i) => {
      const [r, c] = [Math.floor(i / 3), i % 3];
      return G[3 * r] * INJECTED_GYR[c] + G[3 * r + 1] * INJECTED_GYR[3 + c] + G[3 * r + 2] * INJECTED_GYR[6 + c];
    });
    // G · M is a rotation: the norm fit fixes the accelerometer's frame, to which G aligns the
    // gyroscope, only up to a small rotation (|a| = 1 g holds in any rotated frame), so G undoes
    // M's scale and non-orthogonality: (G M)ᵀ (G M) = I.
    const GMtGM = Array.from({ length: 9 }, (_, i) => {
      const [r, c] = [Math.floor(i / 3), i % 3];
      return GM[r] * GM[c] + GM[3 + r] * GM[3 + c] + GM[6 + r] * GM[6 + c];
    });
    const worstGM = Math.max(...GMtGM.map((v, i) => Math.abs(v - (i % 4 === 0 ? 1 : 0))));
    // Three known turns of 120° about the sensor's x, y and z axes, streamed by the module: the
    // gyroscope integrated through the stored block (the firmware's calibration_apply: G · (raw −
    // offset)) against what it reads with the offset alone.
    await sendToDevice(bridge.url, fusion.encodeSimpleCommand(seq++ & 0xff, 'start_stream'));
    await sendToDevice(bridge.url, motion(SIM_PROFILE.turn, TURN_PEAK_DPS));
    const turnS = (2 * 120) / TURN_PEAK_DPS;
    const listening = receiveFromDevice(bridge.url, (3 * (turnS + 0.8) + 1.3) * 1000);
    await new Promise((r) => setTimeout(r, 300));
    // (The decoder takes samples once it has the module's DEVICE_INFO: its scale factors.)
    await sendToDevice(bridge.url, fusion.encodeSimpleCommand(seq++ & 0xff, 'get_info'));
    await new Promise((r) => setTimeout(r, 300));
    const axes: V3[] = [
      [1, 0, 0],
      [0, 1, 0],
      [0, 0, 1],
    ];
    let q = checkPose;
    for (const a of axes) {
      q = qmul(q, quatFromAxisAngle(a, 120));
      await sendToDevice(bridge.url, pose(q));
      await new Promise((r) => setTimeout(r, (turnS + 0.8) * 1000));
    }
    // The SAMPLEs' raw counts and the module's time stamps, as the Live tab decodes them.
    const session = new fusion.LiveSession('');
    session.push(await listening);
    const rows = session.takeSamples();
    const rowLength = session.rowLength;
    session.free();
    const streamed = Array.from({ length: rows.length / rowLength }, (_, r) => ({
      tS: rows[r * rowLength + LiveRow.tS],
      raw: Array.from(rows.subarray(r * rowLength + LiveRow.rawGyr, r * rowLength + LiveRow.rawGyr + 3)),
    }));
    const dpsPerCount = Number(before.info.gyr_mdps_per_lsb) / 1000;
    const rates = (m: number[]) =>
      streamed.map((s) => {
        const d = [0, 1, 2].map((k) => s.raw[k] - gyrOffset[k]);
        return { tS: s.tS, dps: mul(m, d).map((v) => v * dpsPerCount) as V3 };
      });
    // Per turn: the sensitivity error along its axis, and the part off the axis (the small
    // rotation between the calibrated frame and the simulator's body axes, see G · M above).
    const turnError = (turns: V3[]) => turns.map((v, k) => (dot(v, axes[k]) / 120 - 1) * 100);
    const offAxis = (turns: V3[]) => turns.map((v, k) => (norm(v.map((x, j) => x - dot(v, axes[k]) * axes[k][j])) / 120) * 100);
    const calibratedTurns = integratedTurnsDeg(rates(G));
    const rawTurns = integratedTurnsDeg(rates([1, 0, 0, 0, 1, 0, 0, 0, 1]));
    expect(calibratedTurns.length, `${streamed.length} samples`).toBe(3);
    expect(rawTurns.length).toBe(3);
    const calibratedPct = turnError(calibratedTurns);
    const rawPct = turnError(rawTurns);
    const fixed = (v: number[], digits: number) => v.map((x) => x.toFixed(digits)).join('/');
    console.log(
      `calibration e2e, gyroscope: shown sensitivity ${shownPct.join('/')} % (injected ${fixed(sensitivityPct(INJECTED_GYR), 2)} %); ` +
        `(G·M)ᵀ(G·M) within ${worstGM.toFixed(4)} of I; 120° turns about x/y/z, sensitivity along the axis ${fixed(calibratedPct, 3)} % ` +
        `with the block, ${fixed(rawPct, 2)} % with the offset alone; off the axis ${fixed(offAxis(calibratedTurns), 2)} % ` +
        `(${fixed(offAxis(rawTurns), 2)} % uncalibrated)`,
    );
    expect(worstGM).toBeLessThan(0.003);
    for (const [k, e] of calibratedPct.entries()) expect(Math.abs(e), `turn about axis ${k}: ${calibratedPct} %`).toBeLessThan(0.3);
    for (const [k, e] of rawPct.entries()) expect(Math.abs(e), `turn about axis ${k} uncalibrated: ${rawPct} %`).toBeGreaterThan(1.5);
    for (const e of offAxis(calibratedTurns)) expect(e, `off the axis: ${offAxis(calibratedTurns)} %`).toBeLessThan(1);

    // Restarted, the module still uses it (the QEMU image keeps its store in RAM across a reset).
    await sendToDevice(bridge.url, fusion.encodeSimpleCommand(seq++ & 0xff, 'reboot'));
    await new Promise((r) => setTimeout(r, 1500));
    const { calibration: c, info } = await readModule(bridge.url);
    await sendToDevice(bridge.url, fusion.encodeSimpleCommand(seq++ & 0xff, 'start_stream'));
    expect(c.crc_ok).toBe(true);
    // (The gyroscope's offset and σ are measured again at every start-up, as in the paper.)
    for (const k of ['acc_x', 'acc_sigma_g', 'mag_mr', 'mag_mr0']) expect(c[k], `${k} after the restart`).toEqual(before.calibration[k]);
    expect(Number(c.cal_seq)).toBeGreaterThan(0); // a saved set (the default has 0)
    // What the module stores, read by the test itself, recovers the injected errors: the stored
    // model applied to what the erroneous sensor reads gives 1 g and a constant |B| everywhere.
    const X = c.acc_x as number[];
    const MR = c.mag_mr as number[];
    const MR0 = c.mag_mr0 as number[];
    const countsPerG = 1000 / Number(info.acc_mg_per_lsb);
    const countsPerGauss = 1000 / Number(info.mag_mgauss_per_lsb);
    const g: number[] = [];
    const b: number[] = [];
    for (const q of orientations(500)) {
      const acc = add(mul(INJECTED.accMatrix, earthToSensor(q, [0, 0, countsPerG])), INJECTED.accOffset);
      g.push(norm([0, 1, 2].map((j) => acc[0] * X[j] + acc[1] * X[3 + j] + acc[2] * X[6 + j] + X[9 + j])));
      const mag = add(
        mul(
          INJECTED.magMatrix,
          earthToSensor(
            q,
            FIELD_NWU_GAUSS.map((v) => v * countsPerGauss),
          ),
        ),
        INJECTED.magOffset,
      );
      b.push(norm(mul(MR, [mag[0] - MR0[0], mag[1] - MR0[1], mag[2] - MR0[2]])));
    }
    const worstG = Math.max(...g.map((v) => Math.abs(v - 1)));
    const meanB0 = b.reduce((s, v) => s + v, 0) / b.length;
    console.log(
      `calibration e2e: 14 tilted poses recorded in ${poseSeconds.toFixed(0)} s (fit's predicted worst ${predictedWorst} %); stored block on 500 random orientations: worst | |g| − 1 | = ${(worstG * 100).toFixed(3)} %, |B| spread ${((Math.sqrt(b.reduce((s, v) => s + (v - meanB0) ** 2, 0) / b.length) / meanB0) * 100).toFixed(3)} %; live |a| after sending ${await page.getAttribute('body', 'data-cal-live-g')} g`,
    );
    expect(worstG).toBeLessThan(0.003); // |g| within 0.3 % of 1 g
    const meanB = b.reduce((s, v) => s + v, 0) / b.length;
    const spreadB = Math.sqrt(b.reduce((s, v) => s + (v - meanB) ** 2, 0) / b.length) / meanB;
    expect(spreadB).toBeLessThan(0.015); // |B| spread ≤ 1.5 %
    expect(app.consoleErrors).toEqual([]);
  });

  it('calibrates from the recorded log, exports the calibration and imports it again', async () => {
    const { page } = app;
    // The log recorded during the first test (the still poses, the turns between, the tumble).
    await page.click('#tab-live');
    const [recording] = await Promise.all([page.waitForEvent('download'), page.click('#live-recordings [data-action=download]')]);
    const logPath = join(SCREENSHOT_DIR, 'calibration-session.BIN');
    await recording.saveAs(logPath);
    await page.click('#tab-calibration');
    await page.setInputFiles('#cal-log', logPath);
    await page.waitForSelector('#cal-panel [data-role=verdict], #cal-panel [data-role=guidance]', { timeout: 30_000 });
    const review = (await page.textContent('#cal-panel'))!;
    expect(await page.locator('#cal-panel [data-role=verdict]').count(), review).toBe(1);
    expect(review, review).toMatch(/^4\. Review/);
    const after = Number(/worst over all directions: ([\d.]+) % after/.exec(review)?.[1]);
    expect(after, review).toBeLessThan(0.3);
    const spread = Number(/\|B\| spread: [\d.]+ % before → ([\d.]+) % after/.exec(review)?.[1]);
    expect(spread, review).toBeLessThan(1.5);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-from-log.png') });
    const tables = async () => (await page.locator('#cal-panel table.coefficients').allTextContents()).join('\n');
    const fromLog = await tables();

    const [exported] = await Promise.all([page.waitForEvent('download'), page.click('#cal-panel [data-action=export]')]);
    const jsonPath = join(SCREENSHOT_DIR, 'calibration-exported.json');
    await exported.saveAs(jsonPath);
    const json = JSON.parse(readFileSync(jsonPath, 'utf8'));
    expect(json.schema).toBe('marg-calibration/1');
    expect(Object.keys(json)).toEqual(expect.arrayContaining(['accelerometer', 'gyroscope', 'magnetometer']));
    await page.setInputFiles('#cal-import', jsonPath);
    await expect
      .poll(async () => await page.textContent('#cal-panel [data-role=note]').catch(() => ''), { timeout: 10_000 })
      .toMatch(/^Imported calibration-/);
    expect(await tables()).toBe(fromLog);
    expect(await page.textContent('#cal-history')).toMatch(/import calibration-.*json/);
  });

  it('gives guidance, not coefficients, for too few still poses', async () => {
    const { page } = app;
    await sendToDevice(bridge.url, pose(SIX_POSES['Z up']));
    await page.click('#cal-panel [data-action=restart]');
    await page.waitForSelector('#cal-panel [data-role=gyro]', { timeout: 15_000 });
    await page.click('#cal-panel [data-action=next]');
    for (const [i, name] of (['Z up', 'X up'] as PositionName[]).entries()) {
      await sendToDevice(bridge.url, pose(SIX_POSES[name]));
      await page.waitForSelector(`body[data-cal-poses="${i + 1}"]`, { timeout: 15_000 });
    }
    expect(await page.textContent('#cal-panel .progress-count')).toMatch(
      /2\/12 poses; no pose yet near: Z down, Y up, Y down, X down, corner/,
    );
    expect(await page.isDisabled('#cal-panel [data-action=next]')).toBe(true);
    expect(await page.locator('#cal-panel [data-role=accel-result]').count()).toBe(0);
  });

  it('measures the gyroscope at rest and guides a magnetometer turned in one plane instead of fitting it', async () => {
    const { page } = app;
    await sendToDevice(bridge.url, pose(SIX_POSES['Z up']));
    expect(await page.textContent('#cal-module')).toMatch(/node \d+, serial [0-9a-f]{24}/);
    await page.click('#cal-start');
    await page.waitForSelector('body[data-cal-step=gyro]');
    await page.waitForSelector('#cal-panel [data-role=gyro]', { timeout: 15_000 });
    const gyro = (await page.textContent('#cal-panel [data-role=gyro]'))!;
    expect(gyro).toMatch(/offset, counts/);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-1-gyro.png') });
    await page.click('#cal-panel [data-action=next]');
    await page.waitForSelector('body[data-cal-step=accel]');
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-2-accel-start.png') });
    // Skip the still poses here; spin about z only: the points lie in one plane.
    await page.click('#cal-panel [data-action=skip]');
    await page.waitForSelector('body[data-cal-step=mag]');
    await sendToDevice(bridge.url, motion(1, 60));
    await expect
      .poll(async () => await page.textContent('#cal-panel [data-role=guidance]').catch(() => ''), { timeout: 20_000 })
      .toMatch(/turn|axes|plane/i);
    expect(await page.isDisabled('#cal-panel [data-action=next]')).toBe(true);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'calibration-3-mag-one-plane.png') });
    expect(app.consoleErrors).toEqual([]);
  });
});
