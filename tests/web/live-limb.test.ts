// The live limb's parts in Node: the module track (one clock for modules on separate links) and
// the worker's live jobs on the real limbs package, checked against the recorded-session path
// (limb-jobs.ts) on the crate's simulated leg and walk.
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { beforeAll, describe, expect, it } from 'vitest';
import { analyseSession, FILTER } from '../../web/src/limbs/limb-jobs';
import { LiveLimbJobs } from '../../web/src/limbs/live-limb-jobs';
import { joinWindows, ModuleTrack, type TrackWindow } from '../../web/src/limbs/module-track';
import { LiveRow } from '../../web/src/live/live-messages';
import * as limbs from '../../web/src/wasm-pkg-limbs/wasm_fusion.js';
import { LEG_FILES, LEG_OPTIONS, openSession, simulate } from './simulated-sessions';

limbs.initSync({ module: readFileSync(fileURLToPath(new URL('../../web/src/wasm-pkg-limbs/wasm_fusion_bg.wasm', import.meta.url))) });

/** A live row (LiveRow layout) at module time `tS`, with a marker in the gyroscope. */
function row(tS: number, gyrX = 0): Float32Array {
  const r = new Float32Array(36);
  r[LiveRow.tS] = tS;
  r[LiveRow.filterQuat] = 1;
  r[LiveRow.gyr] = gyrX;
  return r;
}

describe('module track', () => {
  it('puts the module clock on the page clock by the least-delayed sample', () => {
    const track = new ModuleTrack();
    // Module time 0…, reaching the page 100 s later with 5–25 ms of link delay.
    for (let k = 0; k < 100; k++) track.push(row(k * 0.01), 100 + k * 0.01 + 0.005 + (k % 5) * 0.005);
    const w = track.window(-Infinity, Infinity);
    expect(w.tS.length).toBe(100);
    expect(w.tS[0]).toBeCloseTo(100.005, 9);
    expect(w.tS[99] - w.tS[0]).toBeCloseTo(0.99, 6); // module times are f32 in a row
    expect(track.latestS).toBeCloseTo(100.995, 6);
  });

  it('starts a new epoch when the module restarts or the link was away', () => {
    const track = new ModuleTrack();
    for (let k = 0; k < 10; k++) track.push(row(k * 0.01), 50 + k * 0.01);
    // Restarted module: its time starts again (the page clock went on 5 s).
    track.push(row(0), 55);
    expect(track.latestS).toBeCloseTo(55, 9);
    // Link away for 10 s; the live session's axis went on only by its 2 s gap.
    track.push(row(2.01), 65);
    expect(track.latestS).toBeCloseTo(65, 9);
    expect(track.length).toBe(12);
  });

  it('measures how far the orientation turned while the gyroscope was still (a filter settling)', () => {
    const track = new ModuleTrack();
    // 3 s at 100 Hz, no rate; the orientation turns about x at 5°/s for the first 2 s, then holds.
    for (let k = 0; k < 300; k++) {
      const r = row(k * 0.01);
      const half = (Math.min(k * 0.01, 2) * 5 * Math.PI) / 360;
      r[LiveRow.filterQuat] = Math.cos(half);
      r[LiveRow.filterQuat + 1] = Math.sin(half);
      track.push(r, 10 + k * 0.01);
    }
    expect(track.orientationChangeDeg(10, 11)).toBeCloseTo(4.95, 1);
    expect(track.orientationChangeDeg(10, 13)).toBeCloseTo(10, 1);
    expect(track.orientationChangeDeg(12.01, 13)).toBeLessThan(1e-3);
    expect(track.orientationChangeDeg(20, 21)).toBe(0);
  });

  it('gives the orientation at any time between its samples (three modules drawn at one time)', () => {
    const track = new ModuleTrack();
    const out = new Float32Array(4);
    expect(track.quatAt(0, out)).toBe(false);
    // 1 s at 100 Hz turning about z at 90°/s, on the page clock from 10 s; every other sample's
    // sign flipped (q and −q are one orientation).
    for (let k = 0; k < 100; k++) {
      const r = row(k * 0.01);
      const half = (k * 0.01 * 90 * Math.PI) / 360;
      const sign = k % 2 ? -1 : 1;
      r[LiveRow.filterQuat] = sign * Math.cos(half);
      r[LiveRow.filterQuat + 3] = sign * Math.sin(half);
      r[LiveRow.gyr + 2] = k;
      track.push(r, 10 + k * 0.01);
    }
    const angleDeg = (q: Float32Array) => (2 * Math.atan2(Math.abs(q[3]), Math.abs(q[0])) * 180) / Math.PI;
    // Between samples 40 and 41: 36.45°.
    const gyr = new Float32Array(3);
    expect(track.quatAt(10.405, out, gyr)).toBe(true);
    expect(Math.hypot(...out)).toBeCloseTo(1, 6);
    expect(angleDeg(out)).toBeCloseTo(36.45, 2);
    // The gyroscope at the same time (the samples' z rates 40 and 41).
    expect(gyr[2]).toBeCloseTo(40.5, 4);
    // Before the first and after the newest: those samples.
    track.quatAt(5, out);
    expect(angleDeg(out)).toBeCloseTo(0, 4);
    track.quatAt(20, out);
    expect(angleDeg(out)).toBeCloseTo(89.1, 3);
  });

  it('keeps every sample, and gives the gait its module clock, when samples come late', () => {
    const track = new ModuleTrack();
    // 100 Hz reaching the page 10 ms after it was sampled, except 1.8 s of it that come in one
    // burst at 4.8 s, up to 1.8 s late (a busy page): the page clock re-estimates the delay.
    const received = (k: number) => (k >= 300 && k < 480 ? 4.8 + (k - 300) * 1e-5 : k * 0.01 + 0.01);
    for (let k = 0; k < 600; k++) track.push(row(k * 0.01, k), 20 + received(k));
    const w = track.window(-Infinity, Infinity);
    expect(w.tS.length).toBe(600);
    expect(Array.from(w.tS).every((t, k) => k === 0 || t > w.tS[k - 1])).toBe(true);
    expect(Array.from(w.gyrRadS.filter((_, i) => i % 3 === 0))).toEqual(Array.from({ length: 600 }, (_, k) => k));
    // The module's own spacing, on the page clock at the newest sample.
    const g = track.moduleClockWindow(-Infinity);
    expect(g.tS.length).toBe(600);
    for (let k = 1; k < 600; k++) expect(g.tS[k] - g.tS[k - 1]).toBeCloseTo(0.01, 5);
    expect(g.tS[599]).toBe(track.latestS);
    expect(g.gyrRadS[3 * 599]).toBe(599);
    // Arrival, not sampling, says whether a module is silent.
    expect(track.lastReceivedS).toBeCloseTo(20 + received(599), 9);
    // After a restart (the module's clock goes back) the gait window starts there.
    for (let k = 0; k < 50; k++) track.push(row(k * 0.01, 1000 + k), 30 + k * 0.01);
    const r = track.moduleClockWindow(-Infinity);
    expect(r.tS.length).toBe(50);
    expect(r.gyrRadS[0]).toBe(1000);
  });

  it('follows a module clock slower than the page clock', () => {
    const track = new ModuleTrack();
    // An emulated module on a busy machine: 40 % slow, 30 s of page time, 10 ms of link delay.
    for (let k = 0; k < 3000; k++) track.push(row(k * 0.006), 1 + k * 0.01 + 0.01);
    expect(track.latestS).toBeGreaterThan(1 + 29.99 + 0.01 - 0.5);
    expect(track.latestS).toBeLessThanOrEqual(1 + 29.99 + 0.01 + 1e-6);
    const g = track.moduleClockWindow(-Infinity);
    expect(g.tS.length).toBe(3000);
    for (let k = 1; k < g.tS.length; k++) expect(g.tS[k] - g.tS[k - 1]).toBeCloseTo(0.006, 5);
  });

  it('keeps the last 90 s, gives windows, and windows join in time order', () => {
    const track = new ModuleTrack(1000);
    for (let k = 0; k < 1500; k++) track.push(row(k * 0.1, k), k * 0.1);
    expect(track.length).toBe(901); // 90 s at 10 Hz, both ends
    const a = track.window(99.95, 100.95);
    expect(Array.from(a.gyrRadS.filter((_, i) => i % 3 === 0))).toEqual(Array.from({ length: 10 }, (_, i) => 1000 + i));
    const b = track.window(100.45, 101.95);
    const j = joinWindows(a, b);
    expect(j.tS.length).toBe(20);
    expect(j.quatWxyz.length).toBe(80);
    expect(Array.from(j.tS).every((t, i) => i === 0 || t > j.tS[i - 1])).toBe(true);
    expect(track.rmsRateRadS(99.95, 100.95)).toBeCloseTo(
      Math.sqrt(Array.from({ length: 10 }, (_, i) => (1000 + i) ** 2).reduce((x, y) => x + y) / 10),
      3,
    );
    expect(track.rmsRateRadS(1e6, 1e7)).toBeNaN();
  });
});

describe('live limb jobs', () => {
  const dir = mkdtempSync(join(tmpdir(), 'live-limb-'));
  const LEG = LEG_FILES;
  const OPTIONS = LEG_OPTIONS;

  beforeAll(() => {
    simulate('--limb-csv', dir, 'lower');
    simulate('--walk-csv', join(dir, 'walk.csv'), '100', 'normal');
  }, 120_000);

  const open = (files: string[]) => openSession(limbs, dir, files);
  const trackOf = (rec: limbs.RecordingJs, i: number): TrackWindow => ({
    tS: rec.tS(i),
    quatWxyz: rec.trackQuaternions(i, FILTER),
    gyrRadS: rec.gyrRadS(i),
    accMS2: rec.accMS2(i),
  });

  it('gives, pose by pose, the angles and positions of the recorded-session analysis', () => {
    const rec = open(LEG);
    const tracks = [0, 1, 2].map((i) => trackOf(rec, i)) as [TrackWindow, TrackWindow, TrackWindow];
    const whole = analyseSession(limbs, rec, OPTIONS).limb!;
    rec.free();
    const live = new LiveLimbJobs(limbs);
    expect(() => live.pose(new Float32Array(12))).toThrow(/not aligned/);
    const a = live.align(OPTIONS, tracks);
    expect(a.jointNames).toEqual(['hip', 'knee', 'ankle']);
    expect(a.lengthsM[0]).toBeCloseTo(0.245 * 1.75, 6);
    let worst = 0;
    for (const tS of [1.5, 6.75, 10.3, 15, 22]) {
      const i = tracks[0].tS.findIndex((t) => t >= tS);
      expect(tracks.every((t) => t.tS[i] === tracks[0].tS[i])).toBe(true); // one time base
      const quats = new Float32Array(12);
      tracks.forEach((t, k) => {
        quats.set(t.quatWxyz.subarray(4 * i, 4 * i + 4), 4 * k);
      });
      const pose = live.pose(quats);
      const j = whole.tS.indexOf(tracks[0].tS[i]);
      expect(j, `t = ${tS} s in the analysed session`).toBeGreaterThanOrEqual(0);
      for (let k = 0; k < 9; k++) worst = Math.max(worst, Math.abs(pose.anglesDeg[k] - whole.anglesDeg[9 * j + k]));
      for (let k = 0; k < 12; k++) expect(pose.positionsM[k]).toBeCloseTo(whole.positionsM[12 * j + k], 5);
    }
    expect(worst).toBeLessThan(1e-3);
  });

  it('refines from flexion windows, and a failed alignment keeps the one in force', () => {
    const rec = open(LEG);
    const tracks = [0, 1, 2].map((i) => trackOf(rec, i)) as [TrackWindow, TrackWindow, TrackWindow];
    rec.free();
    const live = new LiveLimbJobs(limbs);
    // Told a wrong facing direction; the flexions (3–6, 6–9, 9–12 s) make it not matter.
    const refined = live.align(
      {
        ...OPTIONS,
        facingDeg: 0,
        flexionsS: [
          [3, 6],
          [6, 9],
          [9, 12],
        ],
      },
      tracks,
    );
    expect(refined.axisQuality!.every((q) => q > 0.9)).toBe(true);
    const i = tracks[0].tS.findIndex((t) => t >= 6.75);
    const quats = new Float32Array(12);
    tracks.forEach((t, k) => {
      quats.set(t.quatWxyz.subarray(4 * i, 4 * i + 4), 4 * k);
    });
    const before = live.pose(quats).anglesDeg;
    expect(before[3]).toBeGreaterThan(55); // the simulator's knee flexion, 60° at 6.75 s
    expect(Math.abs(before[4])).toBeLessThan(3);
    // The knee "flexion" window from the reference pose: it hardly moved there.
    expect(() =>
      live.align(
        {
          ...OPTIONS,
          flexionsS: [
            [3, 6],
            [0.5, 2.5],
            [9, 12],
          ],
        },
        tracks,
      ),
    ).toThrow(/knee flexion: the joint hardly moved/);
    expect(Array.from(live.pose(quats).anglesDeg)).toEqual(Array.from(before));
  });

  it('finds the still pose and each joint’s flexion in a growing live buffer where the recorded session finds them', () => {
    const rec = open(LEG);
    const tracks = [0, 1, 2].map((i) => trackOf(rec, i)) as [TrackWindow, TrackWindow, TrackWindow];
    const whole = analyseSession(limbs, rec, { ...OPTIONS, referenceAuto: true, flexionsS: 'auto' });
    rec.free();
    const [still, flexions] = [whole.referenceWindowS!, whole.flexionWindowsS!];
    const slice = (w: TrackWindow, fromS: number, toS: number): TrackWindow => {
      const a = w.tS.findIndex((t) => t >= fromS);
      const b = w.tS.findIndex((t) => t >= toS);
      return {
        tS: w.tS.slice(a, b),
        quatWxyz: w.quatWxyz.slice(4 * a, 4 * b),
        gyrRadS: w.gyrRadS.slice(3 * a, 3 * b),
        accMS2: w.accMS2.slice(3 * a, 3 * b),
      };
    };
    const upTo = (fromS: number, toS: number) => tracks.map((t) => slice(t, fromS, toS)) as [TrackWindow, TrackWindow, TrackWindow];
    const live = new LiveLimbJobs(limbs);
    // The simulated leg is still 0–3 s: not found before 2 s of it have come, then as in the file.
    expect(live.findStill('lower', upTo(0.5, 2.2))).toMatch(/no still pose found/);
    const found = live.findStill('lower', upTo(0.5, 3.6));
    expect(typeof found).not.toBe('string');
    expect((found as number[])[0]).toBeCloseTo(still[0], 1);
    // The buffer as it grows: the hip (3–6 s) alone first, then every joint, as the file's.
    const early = live.findFlexions('lower', still[1], upTo(still[1], 7.5));
    expect(early[0]![0]).toBeCloseTo(flexions[0][0], 1);
    expect(early[0]![1]).toBeCloseTo(flexions[0][1], 1);
    expect(early[2]).toBeUndefined();
    const all = live.findFlexions('lower', still[1], upTo(still[1], 12.8));
    for (let k = 0; k < 3; k++) for (let e = 0; e < 2; e++) expect(Math.abs(all[k]![e] - flexions[k][e]), `joint ${k}`).toBeLessThan(0.1);
  });

  it('finds the strides of the live foot module as the recorded-session analysis does', () => {
    const rec = open(['walk.csv']);
    const whole = analyseSession(limbs, rec, OPTIONS).gait!;
    const g = new LiveLimbJobs(limbs).gait(trackOf(rec, 0), 'foot');
    rec.free();
    expect(g.report.strides.length).toBe(20);
    expect(g.report.strides).toEqual(whole.report.strides);
    expect(g.moduleName).toBe('foot');
  });
});
