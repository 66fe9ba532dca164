// Sending a calibration to the module and making sure it took: CAL_SET → the module's CAL_ACK →
// CAL_GET and the block read back compared with the one sent, exactly → save_calibration (to
// flash) → the live stream checked (|a| of calibrated samples, in an orientation none of the
// accelerometer fit's poses had, so the check is not one the fit was made to pass). Runs over a `ModuleChannel`
// without any DOM; each step is reported through `log` as it goes.
import { LiveRow } from '../live/live-messages';
import { ask, type ModuleChannel } from '../live/module-channel';
import { BLOCK_LENGTH, blockDifferences, blockOfMessage, wireCoefficients } from './device-block';

const STANDARD_GRAVITY_M_S2 = 9.80665;
/** The SAMPLE flag set when the module applied its calibration. */
const SAMPLE_CALIBRATED = 1;

export interface SendTiming {
  /** The live check averages this many calibrated samples… */
  liveCheckSamples: number;
  /** …arriving within this long, ms. */
  liveCheckTimeoutMs: number;
  /** Saving to flash may take this long, ms. */
  saveTimeoutMs: number;
}

/** (The live check waits for the user to turn the module away from the fit's poses: 20 s.) */
export const DEFAULT_SEND_TIMING: SendTiming = { liveCheckSamples: 100, liveCheckTimeoutMs: 20_000, saveTimeoutMs: 5000 };

/** The live check's orientation is at least this far from every pose of the fit, °. */
export const CHECK_AWAY_FROM_POSES_DEG = 15;

/** |a| of the live stream after sending, g. */
export interface LiveG {
  mean: number;
  sigma: number;
  /** Angle from the nearest pose of the fit, ° (undefined when no poses were given). */
  fromPosesDeg?: number;
}

/** Send `block` (42 coefficients in wire order, flags; in format 1 while its G is the identity) as the successor of calibration `calSeq`;
 * resolves with the live check, rejects at the first step that fails (NACK, no answer, a block
 * read back that differs, no calibrated samples). `poseDirections`: unit raw readings of the
 * accelerometer fit's poses; the live check then waits for an orientation away from all of them. */
export async function sendAndVerify(
  channel: ModuleChannel,
  block: { coefficients: number[]; flags: number },
  calSeq: number,
  log: (line: string) => void,
  timing: SendTiming = DEFAULT_SEND_TIMING,
  poseDirections: number[][] = [],
): Promise<LiveG> {
  log('Sending the coefficients (CAL_SET)…');
  const coefficients = wireCoefficients(block.coefficients);
  log(
    coefficients.length === BLOCK_LENGTH
      ? 'The block carries the gyroscope matrix (format 2).'
      : 'The block is format 1 (no gyroscope matrix fitted).',
  );
  const ack = await ask(channel, { kind: 'cal_set', calSeq, flags: block.flags, coefficients }, 'cal_ack');
  log(`The module put them in force (CRC ${Number(ack.crc).toString(16).padStart(8, '0')}).`);
  log('Reading them back (CAL_GET)…');
  const back = await ask(channel, { kind: 'command', name: 'cal_get' }, 'calibration');
  const read = blockOfMessage(back);
  const diff = blockDifferences(block.coefficients, read.coefficients);
  if (diff.length || read.flags !== block.flags || back.crc !== ack.crc) {
    throw new Error(
      `the calibration read back differs from the one sent (coefficients ${diff.join(', ') || 'none'}${read.flags !== block.flags ? ', flags' : ''})`,
    );
  }
  log(`Read back: all ${BLOCK_LENGTH} coefficients and the flags are exactly the ones sent.`);
  log('Saving to flash…');
  await ask(channel, { kind: 'command', name: 'save_calibration' }, 'ack', timing.saveTimeoutMs);
  log('Saved: the module uses this calibration after a restart too.');
  log(
    poseDirections.length
      ? `Checking the live stream: hold the module still in an orientation none of the ${poseDirections.length} poses had (at least ${CHECK_AWAY_FROM_POSES_DEG}° from each)…`
      : 'Checking the live stream…',
  );
  const g = await measureLiveG(channel, timing, poseDirections);
  const where = g.fromPosesDeg === undefined ? '' : `, ${g.fromPosesDeg.toFixed(0)}° from the nearest pose of the fit`;
  log(
    `The live stream is calibrated: |a| = ${g.mean.toFixed(4)} g (σ ${g.sigma.toFixed(4)} g over ${timing.liveCheckSamples} samples${where}${g.sigma > 0.01 ? '; the module was moving, so |a| is not |g|' : ''}).`,
  );
  return g;
}

/** Angle between the raw reading `v` and the nearest of the unit `directions`, °. */
function degFromNearest(v: number[], directions: number[][]): number {
  const n = Math.hypot(v[0], v[1], v[2]) || 1;
  const best = Math.max(...directions.map((d) => (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / n));
  return (Math.acos(Math.max(-1, Math.min(1, best))) * 180) / Math.PI;
}

/** Mean and σ of |a| over the module's next calibrated samples, g, away from `poseDirections`. */
function measureLiveG(channel: ModuleChannel, timing: SendTiming, poseDirections: number[][]): Promise<LiveG> {
  const values: number[] = [];
  let nearest = 180;
  return new Promise((resolve, reject) => {
    const done = (f: () => void) => {
      clearTimeout(timer);
      stop();
      f();
    };
    const timer = setTimeout(
      () =>
        done(() =>
          reject(
            new Error(
              poseDirections.length
                ? `no still orientation away from the fit's poses within ${timing.liveCheckTimeoutMs / 1000} s: turn the module to a new orientation and send again (or is it not streaming?)`
                : `no calibrated samples arrived within ${timing.liveCheckTimeoutMs / 1000} s (is the module streaming?)`,
            ),
          ),
        ),
      timing.liveCheckTimeoutMs,
    );
    const stop = channel.subscribe({
      rows(rows, length) {
        for (let r = 0; r < rows.length && values.length < timing.liveCheckSamples; r += length) {
          if (rows[r + LiveRow.node] !== channel.nodeId || !(rows[r + LiveRow.sampleFlags] & SAMPLE_CALIBRATED)) continue;
          if (poseDirections.length) {
            const raw = [rows[r + LiveRow.rawAcc], rows[r + LiveRow.rawAcc + 1], rows[r + LiveRow.rawAcc + 2]];
            const deg = degFromNearest(raw, poseDirections);
            // Near a pose of the fit: start again (the check is on one orientation, away from all).
            if (deg < CHECK_AWAY_FROM_POSES_DEG) {
              values.length = 0;
              nearest = 180;
              continue;
            }
            nearest = Math.min(nearest, deg);
          }
          values.push(Math.hypot(rows[r + LiveRow.acc], rows[r + LiveRow.acc + 1], rows[r + LiveRow.acc + 2]) / STANDARD_GRAVITY_M_S2);
        }
        if (values.length < timing.liveCheckSamples) return;
        const mean = values.reduce((s, x) => s + x, 0) / values.length;
        const sigma = Math.sqrt(values.reduce((s, x) => s + (x - mean) ** 2, 0) / values.length);
        done(() => resolve({ mean, sigma, fromPosesDeg: poseDirections.length ? nearest : undefined }));
      },
    });
  });
}
