// A simulated arm of three QEMU modules for the live limb: the poses of the arm, forearm and hand
// modules, the simulator's rocking as a known flexion, and the steps that connect the modules in
// the Live tab and align them in the Limbs tab. Shared by live-limbs.e2e.test.ts and
// `npm run bench:live -- --limb`.
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import WebSocket from 'ws';
import { runTool } from '../../scripts/run-tool.mjs';
import * as fusion from '../../web/src/wasm-pkg/wasm_fusion.js';
import { quatFromAxisAngle, SIM_OPCODE, simMotionArgs, simPoseArgs, startFirmwareBridge } from './harness.mjs';

fusion.initSync({ module: readFileSync(new URL('../../web/src/wasm-pkg/wasm_fusion_bg.wasm', import.meta.url)) });

/** The simulator's rocking (firmware/src/sim/sim_motion.c, ROCK_HZ): about the sensor x axis at
 * 0.5 Hz, the rate given as the peak rate, so the amplitude is rate / (2π · 0.5 Hz). */
export const ROCK_HZ = 0.5;
export const rockAmplitudeDeg = (peakRateDps) => peakRateDps / (2 * Math.PI * ROCK_HZ);

/** Quaternion product a ⊗ b, [w, x, y, z]. */
function qmul(a, b) {
  return [
    a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
    a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
    a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
    a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
  ];
}

// The subject faces north (90° counter-clockwise from east in the app's ENU frame). Every module
// sits on its segment with its x axis along the medio-lateral axis (east: NWU −y), turned about
// it by its own angle, so the simulator's rocking about sensor x is a flexion of that segment.
export const FACING_DEG = 90;
const MOUNTING_DEG = [25, -50, 130];
export const ARM_POSES = MOUNTING_DEG.map((deg) => qmul(quatFromAxisAngle([0, 0, 1], -90), quatFromAxisAngle([1, 0, 0], deg)));

/** A simulator command, repeated until the module ACKs it (right after QEMU starts, the firmware
 * may still be booting and miss it). */
export async function simCommandAcked(url, opcode, args) {
  await simCommandTogether([url], opcode, args);
}

/** Several modules' simulator command at once, over sockets opened first, so that they start
 * together (the rocking's phase starts when a module takes the command: three modules rocking in
 * phase are one segment chain turning rigidly). Sent again to all when one did not ACK. Resolves
 * with when the commands were sent (Date.now(), ms). */
export async function simCommandTogether(urls, opcode, args) {
  const sockets = await Promise.all(
    urls.map(async (url) => {
      const ws = new WebSocket(url);
      await new Promise((resolve, reject) => ws.once('open', resolve).once('error', reject));
      const decoder = new fusion.ProtocolDecoder();
      const acked = new Set();
      ws.on('message', (data) => {
        for (const m of decoder.push(new Uint8Array(data))) if (m.type === 'ack') acked.add(Number(m.req_seq));
      });
      return { ws, acked };
    }),
  );
  try {
    for (let seq = 10; seq <= 40; seq++) {
      const sentMs = Date.now();
      for (const { ws } of sockets) ws.send(Buffer.from([0, ...fusion.encodeCommand(seq, opcode, args)]));
      await new Promise((r) => setTimeout(r, 300));
      if (sockets.every(({ acked }) => acked.has(seq))) return sentMs;
    }
    const who = urls.length === 1 ? `the module at ${urls[0]} did not` : `the modules at ${urls.join(', ')} did not all`;
    throw new Error(`${who} acknowledge command 0x${opcode.toString(16)}`);
  } finally {
    for (const { ws } of sockets) ws.close();
  }
}

/** Rock these modules together, in phase, at this peak rate (°/s), for whole periods of the
 * rocking (so that they stop where they started), then hold them still in their arm poses. */
export async function rockTogether(bridges, indices, peakRateDps, periods = 2) {
  const urls = indices.map((k) => bridges[k].url);
  const sentMs = await simCommandTogether(urls, SIM_OPCODE.setMotion, simMotionArgs('rockX', peakRateDps));
  await new Promise((r) => setTimeout(r, Math.max(0, sentMs + (periods / ROCK_HZ) * 1000 - Date.now())));
  await Promise.all(indices.map((k) => simCommandAcked(bridges[k].url, SIM_OPCODE.setPose, simPoseArgs(ARM_POSES[k]))));
}

/** Rock a module about its x axis (its segment's flexion) at this peak rate, °/s. */
export const rock = (url, peakRateDps) => simCommandAcked(url, SIM_OPCODE.setMotion, simMotionArgs('rockX', peakRateDps));

/** Three QEMU modules (board ids 1–3: arm, forearm, hand), held still in their arm poses. */
export async function startArmModules() {
  const bridges = [];
  for (let k = 0; k < 3; k++) bridges.push(await startFirmwareBridge({ boardId: k + 1 }));
  await poseArm(bridges);
  return bridges;
}

/** The live limb readout's nine angles ("elbow flexion" → degrees). */
export async function readoutAngles(page) {
  // One line per joint: "elbow flexion 12.3°, abduction -0.4°, pronation 0.1°".
  const lines = await page.$$eval('#limb-readout div', (divs) => divs.map((d) => d.textContent ?? ''));
  const out = {};
  for (const line of lines) {
    const joint = line.split(' ')[0];
    for (const m of line.slice(joint.length).matchAll(/([a-z ]+?) (-?\d+\.\d)°/g)) out[`${joint} ${m[1].trim()}`] = Number(m[2]);
  }
  return out;
}

/** Largest |angle| of each readout angle over `ms` (read every 50 ms); `derived` adds angles of
 * its own to each reading (e.g. a sum of two) before the largest are taken. */
export async function readoutExtremes(page, ms, derived = (a) => a) {
  const max = {};
  for (const end = Date.now() + ms; Date.now() < end; ) {
    for (const [k, v] of Object.entries(derived(await readoutAngles(page)))) max[k] = Math.max(max[k] ?? 0, Math.abs(v));
    await page.waitForTimeout(50);
  }
  return max;
}

/** Hold each module still in its arm pose. */
export const poseArm = (bridges) =>
  Promise.all(bridges.map((b, k) => simCommandAcked(b.url, SIM_OPCODE.setPose, simPoseArgs(ARM_POSES[k]))));

/** Connect the three modules in the Live tab (unless they are), choose them for arm, forearm
 * and hand in the Limbs tab's live source, and look for the still pose again from now (the
 * button; the still pose is then found by itself). */
export async function alignLiveArm(page, bridges) {
  await page.click('#tab-live');
  if ((await page.locator('#live-nodes .module').count()) === 0) {
    for (const b of bridges) {
      await page.fill('#virtual-url', b.url);
      await page.click('#connect-virtual');
    }
  }
  await page.waitForFunction(() => document.querySelectorAll('#live-nodes .module').length >= 3, undefined, { timeout: 30_000 });
  await page.click('#tab-limbs');
  await page.selectOption('#limb-source', 'live');
  await page.selectOption('#limb-kind', 'upper');
  if ((await page.getAttribute('#limb-advanced', 'open')) === null) await page.click('#limb-advanced summary');
  await page.fill('#limb-facing', String(FACING_DEG));
  await page.dispatchEvent('#limb-facing', 'change');
  // One module per segment, by the link it came on.
  for (let k = 0; k < 3; k++) {
    const value = await page.$eval(
      `#limb-live-module-${k}`,
      (s, url) => [...s.options].find((o) => o.text.includes(url))?.value ?? '',
      bridges[k].url,
    );
    if (!value) throw new Error(`no live module from ${bridges[k].url} to choose`);
    await page.selectOption(`#limb-live-module-${k}`, value);
  }
  await page.click('#limb-live-reference');
  await page.waitForSelector('body[data-limb-live=aligned]', { timeout: 30_000 });
}

/** The crate's simulated arm session (still 0–3 s, each joint flexed alone for 3 s, then free
 * movement; facing 34.4°) as three module logs of `durationS` in `out`, after 10 s more of the
 * still pose. */
export function simulatedArmLogs(out, durationS) {
  runTool('body_accuracy', ['--limb-csv', out, 'upper']);
  return ['1_upper_arm', '2_forearm', '3_hand'].map((name) => {
    // 10 s more of the reference pose first (the first sample held, with the sensor noise of
    // the recording's own first second), so the capture has time to find it.
    const [header, ...rows] = readFileSync(join(out, `${name}.csv`), 'utf8')
      .trim()
      .split('\n');
    const dt = Number(rows[1].split(',')[0]) - Number(rows[0].split(',')[0]);
    const still = Math.round(10 / dt);
    const shift = (row, byS) => {
      const [t, ...rest] = row.split(',');
      return [(Number(t) + byS).toFixed(6), ...rest].join(',');
    };
    const prefix = Array.from({ length: still }, (_, i) => shift(rows[i % Math.round(1 / dt)], (i - (i % Math.round(1 / dt))) * dt));
    const csv = join(out, `${name}-still.csv`);
    writeFileSync(csv, `${[header, ...prefix, ...rows.map((r) => shift(r, still * dt))].join('\n')}\n`);
    const file = join(out, `${name}.BIN`);
    runTool('csv_to_log', [csv, file, '--duration', String(durationS)]);
    return readFileSync(file);
  });
}
