// Web Worker of the calibration wizard: wasm-fusion's calibration fits (the package built with
// the feature calibration-api, loaded only here). It keeps the latest fit of each sensor, so the
// calibration set and the module's block are made from exactly what the user reviewed.

import { LiveRow } from '../live/live-messages';
import { serveRequests } from '../shared/worker-protocol';
import init, {
  type AccelCalibrationJs,
  CalibrationSetJs,
  calibrateAccelerometer,
  calibrateAccelerometerPoses,
  calibrateGyroscope,
  calibrateMagnetometer,
  findStaticWindows,
  type GyroCalibrationJs,
  LiveSession,
  type MagCalibrationJs,
  missingPoseDirections,
  poseTargetDirections,
  poseTargetNames,
  positionNames,
  sphereCellCentres,
  sphereCellsHit,
} from '../wasm-pkg-calibration/wasm_fusion.js';
import type {
  AccelResult,
  BlockResult,
  CalibrationProtocol,
  CountScales,
  GyroGainResult,
  GyroResult,
  LogResult,
  MagResult,
  PoseCoverage,
  PositionBlock,
  SensorRanges,
  WindowsResult,
} from './calibration-messages';
import { BLOCK_LENGTH, countScales } from './device-block';
import { MagPoints } from './mag-points';

const ready = init();
let gyroFit: GyroCalibrationJs | undefined;
let accelFit: AccelCalibrationJs | undefined;
let magFit: MagCalibrationJs | undefined;

const replace = <T extends { free(): void }>(old: T | undefined, next: T | undefined) => {
  old?.free();
  return next;
};

function gyro(gyr: Float64Array, scales: CountScales): GyroResult {
  // The dead band is the paper's (and the firmware's) default for the gyroscope.
  const fit = calibrateGyroscope(gyr, scales.radSPerRaw, true);
  gyroFit = replace(gyroFit, fit);
  return { offset: Array.from(fit.offset()), sigma: Array.from(fit.sigma()), driftRadS: fit.driftRadS };
}

/** G from the turns between the still poses: the gravity directions are the accelerometer fit's
 * calibrated pose means, the rates the offset fit's. */
function gyroGain(
  t: Float64Array,
  gyr: Float64Array,
  turns: CalibrationProtocol['gyro-gain']['request']['turns'],
  still: CalibrationProtocol['gyro-gain']['request']['still'],
): GyroGainResult {
  if (!gyroFit) throw new Error('the gyroscope offset is not measured (step 1), so its sensitivity cannot be fitted');
  if (!accelFit) throw new Error('the accelerometer is not calibrated yet, so the gravity directions are not known');
  const a = accelFit;
  const gravity = turns.flatMap((k) => [...a.apply(Float64Array.from(k.accBefore)), ...a.apply(Float64Array.from(k.accAfter))]);
  const fit = gyroFit.fitGain(
    gyr,
    t,
    Uint32Array.from(turns.flatMap((k) => [k.from, k.to])),
    Float64Array.from(gravity),
    Uint32Array.from(still.flatMap((p) => [p.from, p.to])),
  );
  try {
    return {
      gain: Array.from(fit.gain()),
      sensitivityPct: Array.from(fit.sensitivityPct()),
      misalignmentDeg: Array.from(fit.misalignmentDeg()),
      residualBeforeDeg: fit.residualBeforeDeg,
      residualAfterDeg: fit.residualAfterDeg,
      turns: fit.turnsUsed,
    };
  } finally {
    fit.free();
  }
}

function windows(t: Float64Array, acc: Float64Array, scales: CountScales): WindowsResult {
  const report = findStaticWindows(t, acc, scales.rawPerG);
  const w = report.windows();
  report.free();
  const out: WindowsResult['windows'] = [];
  for (let i = 0; i < w.length; i += 4) out.push({ start: w[i], end: w[i + 1], position: w[i + 2], tiltDeg: w[i + 3] });
  return { windows: out, names: positionNames() };
}

function mean3(xyz: Float64Array): [number, number, number] {
  const m: [number, number, number] = [0, 0, 0];
  const n = xyz.length / 3;
  for (let i = 0; i < xyz.length; i += 3) for (let k = 0; k < 3; k++) m[k] += xyz[i + k] / n;
  return m;
}

/** Fewest still poses the norm fit is run with (as the wizard's step asks). */
const MIN_POSES = 12;

/** Largest | |a| − 1 g | over the blocks' means: nominal scale (`rawPerG`) and calibrated. */
function blockErrors(blocks: PositionBlock[], scales: CountScales, fit: { apply(v: Float64Array): Float64Array }) {
  let before = 0;
  let after = 0;
  for (const b of blocks) {
    const m = mean3(b.acc);
    before = Math.max(before, Math.abs(Math.hypot(...m) / scales.rawPerG - 1));
    const c = fit.apply(Float64Array.from(m));
    after = Math.max(after, Math.abs(Math.hypot(c[0], c[1], c[2]) - 1));
  }
  return { before: before * 100, after: after * 100 };
}

/** The norm fit over still poses in any orientation (accelerometer_poses.rs). */
function accelPoses(blocks: PositionBlock[], scales: CountScales): AccelResult {
  const n = blocks.length;
  const means = new Float64Array(3 * n);
  const covariances = new Float64Array(9 * n);
  const counts = new Uint32Array(n);
  blocks.forEach((b, k) => {
    const m = mean3(b.acc);
    const len = b.acc.length / 3;
    means.set(m, 3 * k);
    counts[k] = len;
    for (let i = 0; i < b.acc.length; i += 3)
      for (let r = 0; r < 3; r++)
        for (let c = 0; c < 3; c++) covariances[9 * k + 3 * r + c] += ((b.acc[i + r] - m[r]) * (b.acc[i + c] - m[c])) / len;
  });
  // No dead band for the accelerometer: it would zero the small components of a tilted module.
  const poses = calibrateAccelerometerPoses(means, covariances, counts, scales.rawPerG, MIN_POSES, false);
  try {
    const [rms, maxMag, used, predicted] = poses.quality();
    const outliers = Array.from(poses.outliers());
    const kept = blocks.filter((_, i) => !outliers.includes(i));
    const { before, after } = blockErrors(kept, scales, poses);
    accelFit = replace(accelFit, poses.asCalibration());
    return {
      method: 'poses',
      matrix: Array.from(poses.matrix()),
      sigmaG: Array.from(poses.sigmaG()),
      residualRmsMg: rms,
      maxMagnitudeErrorMg: maxMag,
      windowsUsed: used,
      warnings: poses.warnings(),
      gErrorBeforePct: before,
      gErrorAfterPct: after,
      worstPct: Math.max(after, predicted),
      worstDirection: Array.from(poses.worstDirection()),
      residualsMg: Array.from(poses.residualsMg()),
      outliers,
      missingDirections: poses.missingDirections(),
      poseDirections: kept.map((b) => {
        const m = mean3(b.acc);
        const l = Math.hypot(...m);
        return m.map((v) => v / l);
      }),
    };
  } finally {
    poses.free();
  }
}

/** The paper's six-face fit over blocks of the six faces. */
function accelSixFace(blocks: PositionBlock[], scales: CountScales): AccelResult {
  const length = blocks.reduce((n, b) => n + b.t.length, 0);
  const t = new Float64Array(length);
  const acc = new Float64Array(length * 3);
  let at = 0;
  let offset = 0;
  for (const b of blocks) {
    // Each block on its own stretch of the time axis, a second apart: the fit finds each
    // block's window as it found it live, and the jumps between blocks are not static.
    const shift = offset - b.t[0];
    for (let i = 0; i < b.t.length; i++) t[at + i] = b.t[i] + shift;
    acc.set(b.acc, at * 3);
    at += b.t.length;
    offset = t[at - 1] + 1;
  }
  const fit = calibrateAccelerometer(t, acc, scales.rawPerG, true, false);
  accelFit = replace(accelFit, fit);
  const [rms, maxMag, used] = fit.quality();
  const { before, after } = blockErrors(blocks, scales, fit);
  return {
    method: 'six-face',
    matrix: Array.from(fit.matrix()),
    sigmaG: Array.from(fit.sigmaG()),
    residualRmsMg: rms,
    maxMagnitudeErrorMg: maxMag,
    windowsUsed: used,
    warnings: fit.warnings(),
    gErrorBeforePct: before,
    gErrorAfterPct: after,
    worstPct: after,
  };
}

function accel(blocks: PositionBlock[], scales: CountScales, sixFace = false): AccelResult {
  return sixFace ? accelSixFace(blocks, scales) : accelPoses(blocks, scales);
}

function poseCoverage(means: number[]): PoseCoverage {
  const names = poseTargetNames();
  const directions = poseTargetDirections();
  const missing = Array.from(missingPoseDirections(Float64Array.from(means)));
  return {
    missing: missing.map((i) => names[i]),
    missingDirections: missing.map((i) => [directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]]),
  };
}

/** Full scale of the magnetometer's signed 16-bit counts. */
const MAG_FULL_SCALE_COUNTS = 32768;

function mag(points: Float64Array): MagResult {
  try {
    // Target radius 1: the firmware's calibrated field is the unit sphere.
    const fit = calibrateMagnetometer(points, '', 1);
    magFit = replace(magFit, fit);
    const q = fit.quality();
    const calibrated = Float64Array.from(fit.apply(points));
    return {
      fit: {
        hardIron: Array.from(fit.hardIron()),
        softIron: Array.from(fit.softIron()),
        field: fit.field,
        model: fit.model,
        fitErrorPct: q[0],
        spreadBeforePct: q[1],
        spreadAfterPct: q[2],
        coveragePct: q[3],
        hardIronPctOfField: q[4],
        pointsUsed: q[5],
        outliersRemoved: q[6],
        // The magnetometer's counts are 16-bit whatever the range: full scale 32768.
        warnings: [...fit.warnings(), fit.rangeWarning(MAG_FULL_SCALE_COUNTS)].filter(Boolean),
        calibrated,
      },
      cells: sphereCellsHit(calibrated),
    };
  } catch (err) {
    magFit = replace(magFit, undefined);
    // Coverage so far, about the points' mean (the centre is not known without a fit).
    const m = mean3(points);
    const centred = points.map((v, i) => v - m[i % 3]);
    return { error: message(err), cells: sphereCellsHit(centred) };
  }
}

function block(serial: string, ranges: SensorRanges, current: number[], currentFlags: number): BlockResult {
  const set = new CalibrationSetJs(serial, new Date().toISOString().replace(/\.\d+Z$/, 'Z'));
  try {
    if (accelFit) set.setAccelerometer(accelFit, 'LSB', ranges.accG);
    if (gyroFit) set.setGyroscope(gyroFit, 'LSB', ranges.gyrDps);
    if (magFit) set.setMagnetometer(magFit, 'LSB', ranges.magGauss, 'unit field');
    return blockOf(set, current, currentFlags);
  } finally {
    set.free();
  }
}

function blockOf(set: CalibrationSetJs, current: number[], currentFlags: number): BlockResult {
  const k = set.deviceBlock(Float64Array.from(current), currentFlags);
  return {
    coefficients: Array.from(k.subarray(0, BLOCK_LENGTH)),
    flags: k[BLOCK_LENGTH],
    json: set.toJson(),
    sections: Array.from(set.sections(), Boolean),
    deviceId: set.deviceId,
  };
}

function importJson(json: string, current: number[], currentFlags: number): BlockResult {
  const set = CalibrationSetJs.fromJson(json);
  try {
    return blockOf(set, current, currentFlags);
  } finally {
    set.free();
  }
}

/** Calibrate from a recorded log: its static windows give the accelerometer (and the
 * gyroscope, from the longest one), all its magnetometer samples the ellipsoid. */
function fromLog(bytes: ArrayBuffer, wantedNode: number | null): LogResult {
  const session = new LiveSession('');
  let serial = '';
  let scales: CountScales | undefined;
  const t: number[] = [];
  const acc: number[] = [];
  const gyr: number[] = [];
  const points = new MagPoints();
  let node = wantedNode;
  try {
    const data = new Uint8Array(bytes);
    for (let at = 0; at < data.length; at += 1 << 16) {
      for (const m of session.push(data.subarray(at, at + (1 << 16))) as Record<string, unknown>[]) {
        if (m.type === 'device_info') {
          serial = String(m.serial);
          scales = countScales(m);
        }
      }
      const rows = session.takeSamples();
      const L = session.rowLength;
      for (let r = 0; r < rows.length; r += L) {
        node ??= rows[r + LiveRow.node];
        if (rows[r + LiveRow.node] !== node) continue;
        t.push(rows[r + LiveRow.tS]);
        for (let k = 0; k < 3; k++) {
          acc.push(rows[r + LiveRow.rawAcc + k]);
          gyr.push(rows[r + LiveRow.rawGyr + k]);
        }
        points.add(rows[r + LiveRow.rawMag], rows[r + LiveRow.rawMag + 1], rows[r + LiveRow.rawMag + 2]);
      }
    }
  } finally {
    session.free();
  }
  if (!scales || t.length === 0)
    throw new Error('no samples with device info in this file: is it a module log (LOGnnnnn.BIN or a live recording)?');
  const problems: string[] = [];
  const tt = Float64Array.from(t);
  const aa = Float64Array.from(acc);
  const found = windows(tt, aa, scales).windows;
  let gyroResult: GyroResult | undefined;
  let accelResult: AccelResult | undefined;
  const longest = found.reduce<(typeof found)[number] | undefined>(
    (best, w) => (!best || w.end - w.start > best.end - best.start ? w : best),
    undefined,
  );
  try {
    if (!longest) throw new Error('the module is never still in this log');
    gyroResult = gyro(Float64Array.from(gyr.slice(longest.start * 3, longest.end * 3)), scales);
  } catch (err) {
    gyroFit = replace(gyroFit, undefined);
    problems.push(`Gyroscope: ${message(err)}`);
  }
  try {
    const blocks = found.map((w) => ({ position: w.position, t: tt.slice(w.start, w.end), acc: aa.slice(w.start * 3, w.end * 3) }));
    // A log of the six faces only (the earlier wizard's procedure) has too few poses for the
    // norm fit: the six-face fit then, over the windows that are faces.
    const faces = blocks.filter((b) => b.position >= 0);
    accelResult = blocks.length >= MIN_POSES ? accel(blocks, scales) : accel(faces, scales, true);
  } catch (err) {
    accelFit = replace(accelFit, undefined);
    problems.push(`Accelerometer: ${message(err)}`);
  }
  const magResult = mag(points.points());
  if (magResult.error) problems.push(`Magnetometer: ${magResult.error}`);
  return { serial, nodeId: node ?? 0, samples: t.length, scales, gyro: gyroResult, accel: accelResult, mag: magResult, problems };
}

function message(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}

const forget = (sensor: 'gyro' | 'accel' | 'mag') => {
  if (sensor === 'gyro') gyroFit = replace(gyroFit, undefined);
  if (sensor === 'accel') accelFit = replace(accelFit, undefined);
  if (sensor === 'mag') magFit = replace(magFit, undefined);
  return null;
};

serveRequests<CalibrationProtocol>(
  {
    gyro: (r) => gyro(r.gyr, r.scales),
    'gyro-gain': (r) => gyroGain(r.t, r.gyr, r.turns, r.still),
    windows: (r) => windows(r.t, r.acc, r.scales),
    accel: (r) => {
      try {
        return accel(r.blocks, r.scales, r.sixFace);
      } catch (err) {
        accelFit = replace(accelFit, undefined);
        throw err;
      }
    },
    'pose-coverage': (r) => poseCoverage(r.means),
    mag: (r) => mag(r.mag),
    block: (r) => block(r.serial, r.ranges, r.current, r.currentFlags),
    import: (r) => importJson(r.json, r.current, r.currentFlags),
    log: (r) => fromLog(r.bytes, r.nodeId),
    forget: (r) => forget(r.sensor),
    'cell-centres': () => Float64Array.from(sphereCellCentres()),
    reset: () => {
      forget('gyro');
      forget('accel');
      return forget('mag');
    },
  },
  ready,
);
