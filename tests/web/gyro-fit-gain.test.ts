// GyroCalibrationJs.fitGain, called as the calibration worker calls it, on the built WASM package
// (wasm-pkg-calibration, in Node): the gyroscope's sensitivity/misalignment G from the turns between
// still poses of a simulated session with a known sensor matrix, and the clear errors for input it
// cannot fit (too few turns, NaN, bounds outside the recording, mismatched lengths, turns that
// never move gravity).
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { beforeAll, describe, expect, it } from 'vitest';
import * as cal from '../../web/src/wasm-pkg-calibration/wasm_fusion.js';

type V3 = [number, number, number];
type Q = [number, number, number, number];

const RATE_HZ = 100;
/** The LSM9DS0's nominal 8.75 m°/s per count. */
const RAD_S_PER_RAW = ((8.75e-3 * Math.PI) / 180) as number;
/** The sensor's response K (raw ∝ K · ω): axes +3 %, −2 %, +1.5 %, ≈ 1° cross-axis. */
const K = [1.03, 0.015, -0.012, 0.01, 0.98, 0.017, -0.016, 0.011, 1.015];
const OFFSET_RAW: V3 = [35, -22, 14];

const qmul = (a: Q, b: Q): Q => [
  a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
  a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
  a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
  a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
];
const axisAngle = (a: V3, rad: number): Q => {
  const n = Math.hypot(...a);
  const s = Math.sin(rad / 2) / n;
  return [Math.cos(rad / 2), a[0] * s, a[1] * s, a[2] * s];
};
/** Earth up (z) in sensor axes for the sensor-to-earth q: the third row of R(q). */
const upInSensor = ([w, x, y, z]: Q): V3 => [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)];
const mul = (m: readonly number[], v: readonly number[]): V3 =>
  [0, 1, 2].map((i) => m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2]) as V3;

/** Deterministic noise, uniform in ±a (a 3-count sensor's size at a = 5). */
function noise(seed: number) {
  let s = seed;
  return (a: number) => {
    s = (s * 1103515245 + 12345) % 2 ** 31;
    return (s / 2 ** 31 - 0.5) * 2 * a;
  };
}

interface Session {
  gyr: Float64Array;
  t: Float64Array;
  bounds: Uint32Array;
  gravity: Float64Array;
  still: Float64Array;
  /** 2 per still pose: its first sample and one past its last (the start-up hold included). */
  stillBounds: Uint32Array;
}

/** A session as the wizard records it: 2 s still (the offset), then `axes.length` turns of 90–150°
 * at 100 Hz with the sin² rate profile of a hand (peak 150 °/s), 1 s still between them. Bounds
 * run from the middle of one still pose to the middle of the next; gravity is the exact direction
 * (the calibrated accelerometer's). */
function session(axes: V3[], seed = 1, offsetShiftRaw: V3 = [0, 0, 0]): Session {
  const n = noise(seed);
  const gyr: number[] = [];
  const t: number[] = [];
  let q: Q = [0.96, 0.1, -0.02, 0.26];
  const norm = Math.hypot(...q);
  q = q.map((v) => v / norm) as Q;
  const push = (w: V3) => {
    t.push(t.length / RATE_HZ);
    // The offset moves by `offsetShiftRaw` once the start-up window is over (a warm-up drift).
    const shift = t.length >= 2 * RATE_HZ ? offsetShiftRaw : [0, 0, 0];
    const raw = mul(K, w).map((v, k) => v / RAD_S_PER_RAW + OFFSET_RAW[k] + shift[k] + n(5));
    gyr.push(...raw);
  };
  const stillBounds: number[] = [];
  const hold = (s: number) => {
    stillBounds.push(t.length);
    for (let i = 0; i < s * RATE_HZ; i++) push([0, 0, 0]);
    stillBounds.push(t.length);
  };
  hold(2);
  const still = Float64Array.from(gyr);
  const bounds: number[] = [];
  const gravity: number[] = [];
  const peak = (150 * Math.PI) / 180;
  for (const [k, a] of axes.entries()) {
    const theta = ((90 + ((k * 37) % 60)) * Math.PI) / 180;
    const duration = (2 * theta) / peak;
    const unit = a.map((v) => v / Math.hypot(...a)) as V3;
    const before = upInSensor(q);
    bounds.push(t.length - Math.round(RATE_HZ / 2));
    const start = t.length / RATE_HZ;
    for (;;) {
      const tau = t.length / RATE_HZ - start;
      if (tau > duration) break;
      const rate = peak * Math.sin((Math.PI * tau) / duration) ** 2;
      push(unit.map((v) => v * rate) as V3);
    }
    q = qmul(q, axisAngle(unit, theta));
    hold(1);
    bounds.push(t.length - Math.round(RATE_HZ / 2));
    gravity.push(...before, ...upInSensor(q));
  }
  return {
    gyr: Float64Array.from(gyr),
    t: Float64Array.from(t),
    bounds: Uint32Array.from(bounds),
    gravity: Float64Array.from(gravity),
    still,
    stillBounds: Uint32Array.from(stillBounds),
  };
}

const VARIED: V3[] = [
  [1, 0, 0],
  [0, 1, 0],
  [1, 1, 0],
  [0, 1, 1],
  [1, 0, 1],
  [1, -1, 0.5],
  [-0.5, 1, 1],
  [1, 0.3, -1],
];

/** G · K, row-major. */
const timesK = (G: number[]) =>
  Array.from({ length: 9 }, (_, i) => {
    const [r, c] = [Math.floor(i / 3), i % 3];
    return G[3 * r] * K[c] + G[3 * r + 1] * K[3 + c] + G[3 * r + 2] * K[6 + c];
  });
const worstEntry = (GK: number[]) => Math.max(...GK.map((v, i) => Math.abs(v - (i % 4 === 0 ? 1 : 0))));

beforeAll(() => {
  cal.initSync({ module: readFileSync(fileURLToPath(new URL('../../web/src/wasm-pkg-calibration/wasm_fusion_bg.wasm', import.meta.url))) });
});

describe('GyroCalibrationJs.fitGain', () => {
  it('recovers the sensor matrix from the turns between still poses and keeps G in the calibration', () => {
    const s = session(VARIED);
    const fit = cal.calibrateGyroscope(s.still, RAD_S_PER_RAW, true);
    expect(Array.from(fit.gain())).toEqual([1, 0, 0, 0, 1, 0, 0, 0, 1]);
    const g = fit.fitGain(s.gyr, s.t, s.bounds, s.gravity, s.stillBounds);
    const G = Array.from(g.gain());
    const GK = timesK(G);
    // G undoes K: every entry of G · K within 0.2 % of the identity's.
    GK.forEach((v, i) => {
      expect(Math.abs(v - (i % 4 === 0 ? 1 : 0)), `G · K = ${GK}`).toBeLessThan(0.002);
    });
    // What the wizard shows per axis: |row i of K| − 1 and its angle to axis i.
    const sensitivity = Array.from(g.sensitivityPct());
    const misalignment = Array.from(g.misalignmentDeg());
    [0, 1, 2].forEach((i) => {
      const row = K.slice(3 * i, 3 * i + 3);
      const n = Math.hypot(...row);
      expect(Math.abs(sensitivity[i] - (n - 1) * 100), `sensitivity ${sensitivity}`).toBeLessThan(0.2);
      expect(Math.abs(misalignment[i] - (Math.acos(row[i] / n) * 180) / Math.PI), `misalignment ${misalignment}`).toBeLessThan(0.1);
    });
    expect(g.turnsUsed).toBe(VARIED.length);
    expect(g.residualAfterDeg).toBeLessThan(0.1 * g.residualBeforeDeg);
    // The calibration now carries G.
    expect(Array.from(fit.gain())).toEqual(G);
    g.free();
    fit.free();
  });

  it('takes an offset that moved after the start-up from the still poses', () => {
    // 20 counts (0.18 °/s) more on each axis after the 2 s start-up window: integrated over each
    // turn it reads as a sensitivity error the start-up offset cannot explain.
    const s = session(VARIED, 1, [20, -20, 20]);
    const fit = cal.calibrateGyroscope(s.still, RAD_S_PER_RAW, true);
    const startupOnly = fit.fitGain(s.gyr, s.t, s.bounds, s.gravity, new Uint32Array());
    const startupError = worstEntry(timesK(Array.from(startupOnly.gain())));
    startupOnly.free();
    const withPoses = fit.fitGain(s.gyr, s.t, s.bounds, s.gravity, s.stillBounds);
    const posesError = worstEntry(timesK(Array.from(withPoses.gain())));
    withPoses.free();
    expect(startupError, 'the start-up offset alone').toBeGreaterThan(0.003);
    expect(posesError, `with the still poses (start-up alone: ${startupError})`).toBeLessThan(0.002);
    const bad = s.stillBounds.slice();
    bad[bad.length - 1] = s.t.length + 1;
    expect(() => fit.fitGain(s.gyr, s.t, s.bounds, s.gravity, bad)).toThrow(/still pose .* not inside the recording/);
    fit.free();
  });

  it('refuses too few turns, NaN, bounds outside the recording, mismatched lengths and turns that never move gravity, with the identity left', () => {
    const s = session(VARIED);
    const fit = cal.calibrateGyroscope(s.still, RAD_S_PER_RAW, true);
    const attempt = (gyr: Float64Array, t: Float64Array, bounds: Uint32Array, gravity: Float64Array) => {
      let message = '';
      try {
        fit.fitGain(gyr, t, bounds, gravity, s.stillBounds).free();
      } catch (err) {
        message = (err as Error).message;
      }
      // A failed fit leaves no G behind.
      expect(Array.from(fit.gain())).toEqual([1, 0, 0, 0, 1, 0, 0, 0, 1]);
      return message;
    };
    // 3 turns (4 poses): at least 6 turns are needed.
    expect(attempt(s.gyr, s.t, s.bounds.slice(0, 6), s.gravity.slice(0, 18))).toMatch(/4 still poses, at least 7 needed/);
    const nanGyr = s.gyr.slice();
    nanGyr[3 * (s.bounds[0] + 10) + 1] = Number.NaN;
    expect(attempt(nanGyr, s.t, s.bounds, s.gravity)).toMatch(/NaN/);
    const nanGravity = s.gravity.slice();
    nanGravity[4] = Number.NaN;
    expect(attempt(s.gyr, s.t, s.bounds, nanGravity)).toMatch(/NaN/);
    const outside = s.bounds.slice();
    outside[outside.length - 1] = s.t.length + 5;
    expect(attempt(s.gyr, s.t, outside, s.gravity)).toMatch(/not inside the recording/);
    expect(attempt(s.gyr, s.t.slice(1), s.bounds, s.gravity)).toMatch(/one time per sample/);
    expect(attempt(s.gyr, s.t, s.bounds, s.gravity.slice(1))).toMatch(/6 gravity values per turn/);
    // Every turn about the vertical: gravity never moves, the gains are unseen.
    const vertical = session(VARIED.map(() => [0, 0, 1] as V3));
    const flat = Float64Array.from(Array.from(vertical.gravity, (_, i) => (i % 3 === 2 ? 1 : 0)));
    expect(attempt(vertical.gyr, vertical.t, vertical.bounds, flat)).toMatch(
      /all about nearly one axis.*turn the module about different axes/,
    );
    fit.free();
  });
});
