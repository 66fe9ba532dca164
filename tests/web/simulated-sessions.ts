// Recordings written by the crate's simulator (`bench:body -- --limb-csv / --walk-csv`), opened
// with the real limbs package: the three-module limbs and the walks the web tests analyse.
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { runTool } from '../../scripts/run-tool.mjs';
import type { LimbOptions } from '../../web/src/limbs/limb-messages';
import type * as Limbs from '../../web/src/wasm-pkg-limbs/wasm_fusion.js';

export const LEG_FILES = ['1_thigh.csv', '2_shank.csv', '3_foot.csv'];
export const ARM_FILES = ['1_upper_arm.csv', '2_forearm.csv', '3_hand.csv'];

/** The simulated leg's session as the Limbs view is told it: the subject faced 34.4° (LimbSimSettings),
 * stood still from 0.5 s to 2.5 s, the modules in file order. */
export const LEG_OPTIONS: LimbOptions = {
  limb: 'lower',
  side: 'right',
  heightM: 1.75,
  facingDeg: 34.4,
  referenceFromS: 0.5,
  referenceToS: 2.5,
  modules: [0, 1, 2],
};

/** Run the simulator (body_accuracy) with these arguments; returns what it printed. */
export function simulate(...args: string[]): string {
  return runTool('body_accuracy', args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }) as string;
}

/** The files of one session in `dir`, opened as the Limbs worker opens them (modules by file). */
export function openSession(limbs: typeof Limbs, dir: string, files: string[]): Limbs.RecordingJs {
  let rec: Limbs.RecordingJs | undefined;
  for (const f of files) {
    const one = limbs.openRecording(readFileSync(join(dir, f)));
    one.setFileName(f);
    if (rec) rec.absorb(one);
    else rec = one;
  }
  if (!rec) throw new Error('no files');
  return rec;
}
