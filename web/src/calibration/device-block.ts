// The module's calibration block (CAL_SET / CALIBRATION, docs/protocol.md) as the wizard handles
// it: 42 coefficients in wire order (format 1's 33, then format 2's gyroscope matrix G) plus
// flags. The mapping from a calibration set to the block is wasm-fusion's
// (CalibrationSetJs.deviceBlock); this file only reads the device's messages.
import type { CountScales } from './calibration-messages';

export const BLOCK_LENGTH = 42;
/** The coefficients of a format-1 block: all but G. */
export const FORMAT_1_LENGTH = 33;
const IDENTITY_3X3 = [1, 0, 0, 0, 1, 0, 0, 0, 1];

/** Where each coefficient group starts in the block, and its length; the CALIBRATION message's
 * field of each group (docs/protocol.md). */
export const BLOCK_LAYOUT = {
  accX: [0, 12, 'acc_x'],
  accSigmaG: [12, 3, 'acc_sigma_g'],
  gyrOffset: [15, 3, 'gyr_offset'],
  gyrSigma: [18, 3, 'gyr_sigma'],
  magMr: [21, 9, 'mag_mr'],
  magMr0: [30, 3, 'mag_mr0'],
  gyrM: [33, 9, 'gyr_m'],
} as const;

export type BlockSection = keyof typeof BLOCK_LAYOUT;

/** One coefficient group of a block (a copy). */
export function blockSection(coefficients: readonly number[], section: BlockSection): number[] {
  const [at, length] = BLOCK_LAYOUT[section];
  return coefficients.slice(at, at + length);
}

export interface DeviceBlock {
  coefficients: number[];
  flags: number;
  calSeq: number;
}

/** The block of a CALIBRATION message (fields as in docs/protocol.md); a format-1 block has no
 * `gyr_m`: its G is the identity. */
export function blockOfMessage(m: Record<string, unknown>): DeviceBlock {
  const coefficients = new Array<number>(BLOCK_LENGTH).fill(NaN);
  for (const [at, length, field] of Object.values(BLOCK_LAYOUT)) {
    const values = (m[field] ?? (field === 'gyr_m' ? IDENTITY_3X3 : [])) as (number | null)[];
    for (let i = 0; i < length; i++) coefficients[at + i] = values[i] ?? NaN; // a NaN on the wire arrives as null
  }
  return {
    coefficients,
    flags: Number(m.flags),
    calSeq: Number(m.cal_seq),
  };
}

/** Indices where the block read back differs from the one sent (compared as the f32 the wire
 * carries, exactly). */
export function blockDifferences(sent: number[], readBack: number[]): number[] {
  const out: number[] = [];
  for (let i = 0; i < BLOCK_LENGTH; i++) if (!Object.is(Math.fround(sent[i]), Math.fround(readBack[i]))) out.push(i);
  return out;
}

/** The coefficients to send: format 1's 33 while G is exactly the identity (every firmware reads
 * that block), all 42 (format 2) once G holds a fit. */
export function wireCoefficients(coefficients: readonly number[]): number[] {
  const g = coefficients.slice(FORMAT_1_LENGTH, BLOCK_LENGTH);
  const identity = g.every((v, i) => Object.is(Math.fround(v), IDENTITY_3X3[i]));
  return coefficients.slice(0, identity ? FORMAT_1_LENGTH : BLOCK_LENGTH);
}

/** Scale factors of a module's counts from its DEVICE_INFO. */
export function countScales(info: Record<string, unknown>): CountScales {
  return { rawPerG: 1000 / Number(info.acc_mg_per_lsb), radSPerRaw: (Number(info.gyr_mdps_per_lsb) / 1000) * (Math.PI / 180) };
}

/** The firmware's default block, in force when its flash holds none (docs/protocol.md): the
 * wizard's starting point when the module's block cannot be read. */
export const IDENTITY_BLOCK: DeviceBlock = {
  coefficients: [1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, ...IDENTITY_3X3],
  flags: 2,
  calSeq: 0,
};
