// The live limb's heading from the joints (web/src/limbs/live-constrained-heading.ts) in Node on
// the real limbs package: started from the first part of a simulated 6-axis leg session, then
// fed sample by sample as the live limb feeds it, against the file analysis of the whole session
// with the same heading method (`analyseConstrainedLimb`, centred windows).
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { beforeAll, describe, expect, it } from 'vitest';
import { moduleTracks } from '../../web/src/limbs/limb-jobs';
import { describeSources, LiveConstrainedHeading } from '../../web/src/limbs/live-constrained-heading';
import type { TrackWindow } from '../../web/src/limbs/module-track';
import * as limbs from '../../web/src/wasm-pkg-limbs/wasm_fusion.js';
import { LEG_FILES, LEG_OPTIONS, openSession, simulate } from './simulated-sessions';

limbs.initSync({ module: readFileSync(fileURLToPath(new URL('../../web/src/wasm-pkg-limbs/wasm_fusion_bg.wasm', import.meta.url))) });

/** 6-axis fusion: each module's heading drifts on its own. */
const FILTER_6D = 'robust_imu';
/** The simulated session: reference pose 0–3 s, flexions 3–12 s, free movement 12–102 s. */
const MOVEMENT_S = 90;
/** The live limb starts its trackers here, s. */
const START_S = 60;

type Tracks = [TrackWindow, TrackWindow, TrackWindow];

describe('live constrained heading', () => {
  const dir = mkdtempSync(join(tmpdir(), 'live-heading-'));
  let tracks: Tracks;

  beforeAll(() => {
    simulate('--limb-csv', dir, 'lower', String(MOVEMENT_S));
    const rec = openSession(limbs, dir, LEG_FILES);
    // One time base (the simulator samples the three modules together).
    tracks = [0, 1, 2].map((i) => ({
      tS: rec.tS(i),
      quatWxyz: rec.trackQuaternions(i, FILTER_6D),
      gyrRadS: rec.gyrRadS(i),
      accMS2: rec.accMS2(i),
    })) as Tracks;
    rec.free();
  }, 180_000);

  const cut = (t: TrackWindow, n: number): TrackWindow => ({
    tS: t.tS.subarray(0, n),
    quatWxyz: t.quatWxyz.subarray(0, 4 * n),
    gyrRadS: t.gyrRadS.subarray(0, 3 * n),
    accMS2: t.accMS2.subarray(0, 3 * n),
  });

  it('goes on sample by sample as the file analysis of the whole session', () => {
    const n = tracks[0].tS.length;
    const split = tracks[0].tS.findIndex((t) => t >= START_S);
    // The file analysis: the whole session, the same 6-axis tracks.
    const all = moduleTracks(limbs, tracks);
    const whole = limbs.analyseConstrainedLimb(
      'lower',
      'right',
      1.75,
      LEG_OPTIONS.facingDeg,
      0.5,
      2.5,
      new Float64Array(),
      false,
      new Float64Array(),
      tracks[0].tS,
      all,
    );
    all.free();
    const wholeAngles = whole.anglesDeg();
    const wholeReport = JSON.parse(whole.headingReportJson()!) as { joints: { heading_source: string }[] };
    whole.free();

    const live = new LiveConstrainedHeading(limbs);
    expect(live.started).toBe(false);
    expect(() => live.pose(0, new Float32Array(12), new Float32Array(9))).toThrow(/not started/);
    const sources = live.start(LEG_OPTIONS, tracks.map((t) => cut(t, split)) as Tracks);
    expect(live.started).toBe(true);
    // The same source per joint as the file analysis: the knee's and the ankle's from their
    // constraints, the hip's from the (drifting) gyroscope, warned.
    expect(sources.sources).toEqual(wholeReport.joints.map((j) => j.heading_source));
    expect(sources.sources[1]).toMatch(/constraint/);
    expect(sources.sources[2]).toMatch(/constraint/);
    expect(sources.trusted[0]).toBe(false);
    expect(describeSources(sources)).toContain('knee: ');

    const quats = new Float32Array(12);
    const gyrs = new Float32Array(9);
    const sq = new Array(9).fill(0);
    for (let i = split; i < n; i++) {
      tracks.forEach((t, k) => {
        quats.set(t.quatWxyz.subarray(4 * i, 4 * i + 4), 4 * k);
        gyrs.set(t.gyrRadS.subarray(3 * i, 3 * i + 3), 3 * k);
      });
      const pose = live.pose(tracks[0].tS[i], quats, gyrs);
      expect(pose.positionsM.length).toBe(12);
      for (let j = 0; j < 9; j++) {
        let d = pose.anglesDeg[j] - wholeAngles[9 * i + j];
        d -= 360 * Math.round(d / 360);
        sq[j] += d * d;
      }
    }
    const rms = sq.map((s) => Math.sqrt(s / (n - split)));
    // Knee and ankle (their heading from the constraints): within a few degrees of the file
    // analysis; the knee's flexion closest (its axis is square to the vertical). Both against
    // the simulator's truth on this session: the Rust test
    // body_online_two_dof_ankle_matches_the_offline_one_and_the_truth (the ankle's rotation
    // was once half a turn apart here: the whole-session offset on the mirrored branch).
    expect(rms[3], `knee flexion ${rms[3].toFixed(2)}° RMS from the file analysis`).toBeLessThan(2);
    for (let j = 4; j < 9; j++) expect(rms[j], `angle ${j}: ${rms[j].toFixed(2)}° RMS`).toBeLessThan(5);

    // Bad input: a clear error, the trackers kept.
    expect(() => live.pose(200, new Float32Array(11), gyrs)).toThrow(/three orientations/);
    expect(() => live.pose(200, quats, new Float32Array(9).fill(Number.NaN))).toThrow(/not finite/);
    expect(live.pose(tracks[0].tS[n - 1], quats, gyrs).anglesDeg.length).toBe(9);
    live.stop();
    expect(live.started).toBe(false);
  }, 120_000);

  it('says why when the movement does not identify the joints, and keeps what it had', () => {
    // Only the reference pose: the axis fit needs both segments of a joint moving against each
    // other.
    const few = tracks[0].tS.findIndex((t) => t >= 2.9);
    const live = new LiveConstrainedHeading(limbs);
    expect(() => live.start(LEG_OPTIONS, tracks.map((t) => cut(t, few)) as Tracks)).toThrow(/knee: too little movement/);
    expect(live.started).toBe(false);
  });
});
