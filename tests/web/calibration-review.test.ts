// The calibration review's verdict (web/src/calibration/review-verdict.ts): from the fits'
// figures to the plain-words text and the pass flags, without a DOM.
import { describe, expect, it } from 'vitest';
import type { AccelResult, GyroResult, MagFit } from '../../web/src/calibration/calibration-messages';
import { fmt, MAG_PASS, magFigures, magPasses, reviewVerdict } from '../../web/src/calibration/review-verdict';

const accel = (after: number, warnings: string[] = []): AccelResult => ({
  method: 'six-face',
  matrix: [],
  sigmaG: [],
  residualRmsMg: 1,
  maxMagnitudeErrorMg: 1,
  windowsUsed: 6,
  warnings,
  gErrorBeforePct: 2.345,
  gErrorAfterPct: after,
  worstPct: after,
});

/** A norm fit over 14 poses: `worst` over all directions, `after` at the poses. */
const poses = (worst: number, after: number, warnings: string[] = []): AccelResult => ({
  ...accel(after, warnings),
  method: 'poses',
  windowsUsed: 14,
  worstPct: worst,
});

const mag = (f: Partial<MagFit> = {}): MagFit => ({
  hardIron: [],
  softIron: [],
  field: 1,
  model: 'ellipsoid',
  fitErrorPct: 1,
  spreadBeforePct: 12.34,
  spreadAfterPct: 0.8,
  coveragePct: 90,
  hardIronPctOfField: 5,
  pointsUsed: 500,
  outliersRemoved: 0,
  warnings: [],
  calibrated: new Float64Array(),
  ...f,
});

const gyro: GyroResult = { offset: [10, -3, 4], sigma: [3, 5, 4], driftRadS: 0 };
/** rad/s per count of ±250 °/s at 8.75 mdps/LSB. */
const RAD_S_PER_RAW = (8.75 / 1000) * (Math.PI / 180);

describe('reviewVerdict', () => {
  it('is a good calibration when every sensor passes', () => {
    const v = reviewVerdict({ gyro, gyroRadSPerRaw: RAD_S_PER_RAW, accel: accel(0.12), mag: mag() });
    expect(v.ok).toBe(true);
    expect(v.problems).toEqual([]);
    expect(v.text).toBe(
      'Good calibration: |g| within 0.12 % of 1 g on the six faces (was 2.3 %; between the faces it may be worse unless they were level); |B| spread 12.3 % → 0.80 %; gyroscope offset measured (noise 0.044 °/s).',
    );
  });

  it('names every figure that does not pass, and the fits’ warnings, and still says what is good', () => {
    const v = reviewVerdict({
      gyroRadSPerRaw: 0,
      accel: accel(0.5, ['position Z down was held only 1 s']),
      mag: mag({ coveragePct: 40, fitErrorPct: 4.2, warnings: ['large hard iron'] }),
    });
    expect(v.ok).toBe(false);
    expect(v.problems).toEqual([
      '|g| is still off by 0.50 % on some face',
      'position Z down was held only 1 s',
      'the magnetometer points cover only 40 % of the sphere',
      'the ellipsoid fit error is 4.2 % (a disturbed field, or motion too fast?)',
      'large hard iron',
    ]);
    // The spread passes, so it is named as good even with problems elsewhere.
    expect(v.text).toBe(
      'Usable with care: |g| is still off by 0.50 % on some face; position Z down was held only 1 s; the magnetometer points cover only 40 % of the sphere; the ellipsoid fit error is 4.2 % (a disturbed field, or motion too fast?); large hard iron. Good: |B| spread 12.3 % → 0.80 %.',
    );
  });

  it('leaves the spread out of the good things when it fails too', () => {
    const v = reviewVerdict({ gyroRadSPerRaw: 0, mag: mag({ spreadAfterPct: 2 }) });
    expect(v.problems).toEqual(['|B| still varies by 2.00 %']);
    expect(v.good).toEqual([]);
    expect(v.text).toBe('Usable with care: |B| still varies by 2.00 %.');
  });

  it('describes an imported file by the sensors it holds', () => {
    expect(reviewVerdict({ gyroRadSPerRaw: 0, sections: [true, false, true] }).text).toBe(
      'Calibration file for the accelerometer, magnetometer.',
    );
    expect(reviewVerdict({ gyroRadSPerRaw: 0 }).text).toBe('Nothing calibrated yet.');
    // A sensor fitted now is not "kept".
    expect(reviewVerdict({ gyro, gyroRadSPerRaw: RAD_S_PER_RAW, sections: [false, true, false] }).text).toMatch(
      /^Good calibration: gyroscope/,
    );
  });

  it('judges the norm fit by its worst over all directions, not by the poses it used', () => {
    const good = reviewVerdict({ gyroRadSPerRaw: 0, accel: poses(0.05, 0.01) });
    expect(good.text).toBe('Good calibration: |g| within 0.05 % of 1 g in every direction (from 14 poses; 2.3 % before).');
    // Good at the poses, poor between them: the fit's warning says where; no second line.
    const warning =
      '|g| may be off by up to 0.80 % near the direction (0.0, 0.0, -1.0) of the sensor: add still poses with that side up and nearby';
    const poor = reviewVerdict({ gyroRadSPerRaw: 0, accel: poses(0.8, 0.01, [warning]) });
    expect(poor.ok).toBe(false);
    expect(poor.problems).toEqual([warning]);
    expect(reviewVerdict({ gyroRadSPerRaw: 0, accel: poses(0.8, 0.01) }).problems).toEqual([
      '|g| may be off by up to 0.80 % in some direction',
    ]);
    expect(reviewVerdict({ gyroRadSPerRaw: 0, accel: poses(0.3, 0.3) }).ok).toBe(true);
  });

  it('reports the |g| limit exactly at 0.3 % as passing', () => {
    expect(reviewVerdict({ gyroRadSPerRaw: 0, accel: accel(0.3) }).ok).toBe(true);
    expect(reviewVerdict({ gyroRadSPerRaw: 0, accel: accel(0.30001) }).ok).toBe(false);
  });
});

describe('the magnetometer figures', () => {
  it('pass each at its limit, and together', () => {
    const atLimits = mag({ coveragePct: MAG_PASS.coveragePct, fitErrorPct: MAG_PASS.fitErrorPct, spreadAfterPct: MAG_PASS.spreadAfterPct });
    expect(magFigures(atLimits)).toEqual({ coverage: true, fitError: true, spread: true });
    expect(magPasses(atLimits)).toBe(true);
    expect(magFigures(mag({ coveragePct: 74.9 })).coverage).toBe(false);
    expect(magPasses(mag({ fitErrorPct: 3.1 }))).toBe(false);
    expect(magPasses(undefined)).toBe(false);
  });

  it('are shown with fixed digits, a dash when not a number', () => {
    expect([fmt(1.23456), fmt(1.25, 1), fmt(NaN), fmt(Infinity, 2)]).toEqual(['1.235', '1.3', '–', '–']);
  });
});
