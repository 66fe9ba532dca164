import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { ONBOARD, RecordingSession } from '../../web/src/recordings/recording-jobs';
import { byteStream, ColumnMappingNeeded, readRecording } from '../../web/src/shared/read-recording';
import { fusion } from './wasm';

const here = (p: string) => fileURLToPath(new URL(p, import.meta.url));
const demoLog = () => new Uint8Array(readFileSync(here('../../web/public/demo/DEMO0001.BIN')));
const broadTrial = here('../../../shared/broad/01_undisturbed_slow_rotation_A.csv.gz');

function toArrayBuffer(b: Uint8Array): ArrayBuffer {
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength) as ArrayBuffer;
}

/** Open a file as the worker does (streamed in chunks) and return what the UI receives. */
async function open(name: string, bytes: Uint8Array) {
  const rec = await readRecording(fusion, await byteStream(new Blob([toArrayBuffer(bytes)])));
  const { session, recording } = RecordingSession.open(fusion, name, rec);
  return { ...recording, session };
}

/** RMS angle between two quaternion arrays over samples from `from`, degrees. */
function rmsAngleDeg(a: Float32Array, b: Float32Array, from: number): number {
  let sum2 = 0;
  let n = 0;
  for (let i = from; i < a.length / 4; i++) {
    const dot = Math.abs(a[4 * i] * b[4 * i] + a[4 * i + 1] * b[4 * i + 1] + a[4 * i + 2] * b[4 * i + 2] + a[4 * i + 3] * b[4 * i + 3]);
    if (!Number.isFinite(dot)) continue;
    sum2 += (2 * Math.acos(Math.min(1, dot))) ** 2;
    n++;
  }
  return (Math.sqrt(sum2 / n) * 180) / Math.PI;
}

describe('recording jobs (worker logic, real WASM)', () => {
  it('opens the bundled demo log: header, units, on-board orientation, battery', async () => {
    const rec = await open('DEMO0001.BIN', demoLog());
    expect(rec.summary.format).toBe('log');
    expect(rec.summary.firmwareVersion).toMatch(/^\d+\.\d+\.\d+$/);
    expect(rec.summary.calibrated).toBe(false);
    expect(rec.summary.bytesSkipped).toBe(0);
    expect(rec.summary.batteryTimeMv.length).toBeGreaterThan(100);
    expect(rec.modules).toHaveLength(1);
    const m = rec.modules[0];
    expect(m.nodeId).toBe(1);
    expect(m.rateHz).toBeGreaterThan(94);
    expect(m.rateHz).toBeLessThan(96);
    expect(m.magUnit).toBe('uT');
    expect(m.sources).toContain(ONBOARD);
    expect(m.sources[0]).toBe(fusion.filterNames()[0]);
    expect(m.track.source).toBe(m.sources[0]);
    expect(m.track.quatWxyz.length).toBe(4 * m.tS.length);
    // At rest at the start the accelerometer reads about 1 g (nominal scale factors): the first
    // points of the acceleration envelope.
    const plot = rec.session.plot(0, m.track.source, ONBOARD, 0, 2, 1000);
    const points = plot.acc.length / 4;
    const g = Math.hypot(plot.acc[points], plot.acc[2 * points], plot.acc[3 * points]);
    expect(g).toBeGreaterThan(9.5);
    expect(g).toBeLessThan(10.1);
    // The browser's filter and the on-board Madgwick agree to a few degrees on this slow trial,
    // and the difference plot says the same.
    const onboard = rec.session.track(0, ONBOARD);
    expect(onboard.eulerDeg.length).toBe(3 * m.tS.length);
    expect(rmsAngleDeg(m.track.quatWxyz, onboard.quatWxyz, 1000)).toBeLessThan(8);
    const whole = rec.session.plot(0, m.track.source, ONBOARD, -Infinity, Infinity, 500);
    expect(whole.difference.length).toBe(2 * 1000);
    expect(Math.max(...whole.difference.subarray(1000))).toBeLessThan(30);
    expect(whole.euler.length).toBe(4 * 1000);
    rec.session.free();
  });

  it('fuses a gzip BROAD CSV close to its optical reference', async () => {
    const rec = await open('01.csv.gz', new Uint8Array(readFileSync(broadTrial)));
    expect(rec.summary.format).toBe('csv');
    const m = rec.modules[0];
    expect(m.tS.length).toBeGreaterThan(50_000);
    expect(m.sources).toContain('reference');
    const truth = rec.session.track(0, 'reference').quatWxyz;
    expect(truth.length).toBe(4 * m.tS.length);
    for (let i = 0; i < m.tS.length; i += 997) {
      expect(Math.abs(Math.hypot(...m.track.quatWxyz.subarray(4 * i, 4 * i + 4)) - 1)).toBeLessThan(1e-6);
    }
    expect(rmsAngleDeg(m.track.quatWxyz, truth, 3000)).toBeLessThan(4);
    rec.session.free();
  });

  it('keeps what it can of a damaged log and says where the damage is', async () => {
    const bytes = demoLog();
    const damaged = new Uint8Array(bytes.length - 33);
    damaged.set(bytes.subarray(0, damaged.length));
    for (const at of [20_000, 20_001, 300_000]) damaged[at] ^= 0x5a; // bit flips, file cut inside a frame
    const rec = await open('damaged.BIN', damaged);
    const clean = await open('clean.BIN', bytes);
    expect(rec.summary.bytesSkipped).toBeGreaterThan(0);
    expect(rec.summary.truncatedTail).toBe(true);
    expect(rec.summary.framesDropped).toBeGreaterThanOrEqual(2);
    const ranges = rec.summary.skippedRanges;
    expect(ranges.some((_: number, k: number) => k % 2 === 0 && ranges[k] <= 20_000 && 20_000 < ranges[k] + ranges[k + 1])).toBe(true);
    const lost = clean.modules[0].tS.length - rec.modules[0].tS.length;
    expect(lost).toBeGreaterThanOrEqual(2);
    expect(lost).toBeLessThanOrEqual(4);
    // Frames lost mid-file show as gaps in the module's frame counter; the cut tail does not.
    expect(Math.abs(rec.modules[0].missingSamples - lost)).toBeLessThanOrEqual(1);
    rec.session.free();
    clean.session.free();
  });

  it('exports CSV that the app reads back as the same samples', async () => {
    const rec = await open('DEMO0001.BIN', demoLog());
    const m = rec.modules[0];
    const { csv, rows } = rec.session.exportCsv(0, m.track.source, 10, 20);
    expect(rows).toBeGreaterThan(900);
    const text = await csv.text();
    expect(text.split('\n')[0]).toMatch(/^t_s,q_w,q_x,q_y,q_z,yaw_deg,pitch_deg,roll_deg,acc_x/);
    const back = await open('export.csv', new TextEncoder().encode(text));
    const b = back.modules[0];
    expect(b.tS.length).toBe(rows);
    // The re-opened file's first samples equal the original's at t = 10 s.
    const first = m.tS.findIndex((t) => t >= 10);
    const original = rec.session.plot(0, m.track.source, '', m.tS[first], m.tS[first + 1], 100);
    const reread = back.session.plot(0, b.track.source, '', 0, b.tS[1], 100);
    expect(reread.acc.length).toBe(original.acc.length);
    for (let k = 2; k < reread.acc.length; k++) expect(reread.acc[k]).toBeCloseTo(original.acc[k], 4);
    for (let k = 2; k < reread.gyr.length; k++) expect(reread.gyr[k]).toBeCloseTo(original.gyr[k], 4);
    rec.session.free();
    back.session.free();
  });

  it('gives clear errors for files that are not recordings', async () => {
    await expect(open('bad.csv', new TextEncoder().encode('hello,world\n1,2\n'))).rejects.toThrow(
      /not a layout the app knows, and it cannot be mapped: .*fewer than two rows/,
    );
    await expect(open('empty', new Uint8Array())).rejects.toThrow(/empty/);
    await expect(open('binary', new Uint8Array([0xff, 0xfe, 0x01, 0x02]))).rejects.toThrow(/neither/);
  });
  it('asks for a column mapping for a CSV of unknown columns, opens it with one, and exports OpenSim orientations', async () => {
    const bytes = new Uint8Array(readFileSync(here('../vectors/import/unknown-columns.csv')));
    const asked = await readRecording(fusion, await byteStream(new Blob([toArrayBuffer(bytes)])), undefined, () => undefined).catch(
      (e) => e,
    );
    expect(asked).toBeInstanceOf(ColumnMappingNeeded);
    const proposal = (asked as ColumnMappingNeeded).proposal;
    expect(proposal.headerLine).toBe('stamp,k1,k2,k3,k4,k5,k6,note');
    expect(proposal.mapping).toBe('time=0 ms; acc=1,2,3 g; gyr=4,5,6 deg/s');
    const rec = await readRecording(fusion, await byteStream(new Blob([toArrayBuffer(bytes)])), undefined, (h) =>
      h === proposal.headerLine ? proposal.mapping! : undefined,
    );
    rec.setFileName('unknown-columns.csv');
    const { session, recording } = RecordingSession.open(fusion, 'unknown-columns.csv', rec);
    expect(recording.summary.importer).toBe('CSV with a column mapping');
    expect(recording.modules[0].tS.length).toBe(200);
    const { columns } = session.exportSto('madgwick');
    expect(columns).toEqual(['unknown_columns_imu']);
    session.free();
  });
});
