// The review's verdict on a calibration, in plain words, from the fits' figures: what passes
// (the accelerometer's |g| in every direction, the magnetometer's coverage, fit error and |B| spread),
// what is only usable with care, and what the file holds. Pure: no DOM, no worker.
import type { AccelResult, GyroResult, MagFit } from './calibration-messages';

/** What the magnetometer step asks for (docs/calibration.md, "The wizard"). */
export const MAG_PASS = { coveragePct: 75, fitErrorPct: 3, spreadAfterPct: 1.5 };
/** The largest | |a| − 1 g | after calibration that passes, % of 1 g: over all directions for the
 * norm fit over still poses, over the six faces for the six-face fit. */
export const ACC_PASS_G_ERROR_PCT = 0.3;

/** A figure for the user: fixed digits, '–' when it is not a number. */
export const fmt = (v: number, digits = 3) => (Number.isFinite(v) ? v.toFixed(digits) : '–');

/** Each of the magnetometer step's figures against what it asks for. */
export function magFigures(f: MagFit): { coverage: boolean; fitError: boolean; spread: boolean } {
  return {
    coverage: f.coveragePct >= MAG_PASS.coveragePct,
    fitError: f.fitErrorPct <= MAG_PASS.fitErrorPct,
    spread: f.spreadAfterPct <= MAG_PASS.spreadAfterPct,
  };
}

/** The magnetometer fit passes every figure. */
export function magPasses(f: MagFit | undefined): boolean {
  if (!f) return false;
  const p = magFigures(f);
  return p.coverage && p.fitError && p.spread;
}

export interface ReviewInput {
  gyro?: GyroResult;
  /** rad/s per gyroscope count (0 when unknown). */
  gyroRadSPerRaw: number;
  accel?: AccelResult;
  mag?: MagFit;
  /** Which sensors the calibration set holds (accelerometer, gyroscope, magnetometer), when a
   * block was made: a set imported or kept from an earlier calibration may hold sensors not fitted now. */
  sections?: boolean[];
}

export interface Verdict {
  /** No problem found. */
  ok: boolean;
  text: string;
  problems: string[];
  good: string[];
}

export function reviewVerdict({ gyro, gyroRadSPerRaw, accel, mag: f, sections }: ReviewInput): Verdict {
  const problems: string[] = [];
  const good: string[] = [];
  if (accel) {
    if (accel.method === 'poses') {
      // The norm fit's worst is over all directions (its residuals and the spread of the poses);
      // its own warnings say where and what to add.
      if (accel.worstPct <= ACC_PASS_G_ERROR_PCT)
        good.push(
          `|g| within ${fmt(accel.worstPct, 2)} % of 1 g in every direction (from ${accel.windowsUsed} poses; ${fmt(accel.gErrorBeforePct, 1)} % before)`,
        );
      else if (accel.warnings.length === 0) problems.push(`|g| may be off by up to ${fmt(accel.worstPct, 2)} % in some direction`);
    } else if (accel.gErrorAfterPct > ACC_PASS_G_ERROR_PCT)
      problems.push(`|g| is still off by ${fmt(accel.gErrorAfterPct, 2)} % on some face`);
    else
      good.push(
        `|g| within ${fmt(accel.gErrorAfterPct, 2)} % of 1 g on the six faces (was ${fmt(accel.gErrorBeforePct, 1)} %; between the faces it may be worse unless they were level)`,
      );
    problems.push(...accel.warnings);
  }
  if (f) {
    // (Compared this way round, a figure that is not a number is not reported as a problem.)
    if (f.coveragePct < MAG_PASS.coveragePct) problems.push(`the magnetometer points cover only ${fmt(f.coveragePct, 0)} % of the sphere`);
    if (f.fitErrorPct > MAG_PASS.fitErrorPct)
      problems.push(`the ellipsoid fit error is ${fmt(f.fitErrorPct, 1)} % (a disturbed field, or motion too fast?)`);
    if (f.spreadAfterPct > MAG_PASS.spreadAfterPct) problems.push(`|B| still varies by ${fmt(f.spreadAfterPct, 2)} %`);
    if (problems.length === 0 || f.spreadAfterPct <= MAG_PASS.spreadAfterPct)
      good.push(`|B| spread ${fmt(f.spreadBeforePct, 1)} % → ${fmt(f.spreadAfterPct, 2)} %`);
    problems.push(...f.warnings);
  }
  if (gyro) good.push(`gyroscope offset measured (noise ${fmt(Math.max(...gyro.sigma) * gyroRadSPerRaw * (180 / Math.PI), 3)} °/s)`);
  const kept = [
    accel || !sections?.[0] ? '' : 'accelerometer',
    gyro || !sections?.[1] ? '' : 'gyroscope',
    f || !sections?.[2] ? '' : 'magnetometer',
  ].filter(Boolean);
  const text = problems.length
    ? `Usable with care: ${problems.join('; ')}.${good.length ? ` Good: ${good.join('; ')}.` : ''}`
    : good.length
      ? `Good calibration: ${good.join('; ')}.`
      : kept.length
        ? `Calibration file for the ${kept.join(', ')}.`
        : 'Nothing calibrated yet.';
  return { ok: problems.length === 0, text, problems, good };
}
