// The live limb's heading from its joints (the file analysis' method, docs/body.md "Limbs
// indoors"): once the limb has moved for CONSTRAIN_AFTER_S after the reference pose, the
// reference pose and that movement are analysed as a recorded session would be
// (`startLiveConstrainedLimb`: joint axes from the movement, 2-DoF or hinge constraints), and
// from then on the causal heading trackers in Rust go on with each drawn frame's newest
// samples. Without it a 6-axis module's heading drifts on its own and a 9-axis one follows a
// disturbed field. The sources per joint are what the Limbs view shows.
import type * as Limbs from '../wasm-pkg-limbs/wasm_fusion.js';
import { jointNames, moduleTracks } from './limb-jobs';
import type { LimbOptions, LiveLimbPose } from './limb-messages';
import type { TrackWindow } from './module-track';

type LimbsModule = typeof Limbs;

/** Movement after the reference pose before the joints' axes are identified, s (the axis fit
 * needs both segments moving against each other for a while). */
export const CONSTRAIN_AFTER_S = 30;
/** A failed attempt (too little movement) is tried again this much later, s. */
export const RETRY_AFTER_S = 10;

/** Where each joint's heading comes from, proximal first. */
export interface LiveHeadingSources {
  jointNames: string[];
  /** "2-DoF constraint", "hinge constraint", "magnetometer", "gyroscope", … per joint. */
  sources: string[];
  trusted: boolean[];
  warnings: string[];
}

/** One line for the status: the source per joint. */
export function describeSources(s: LiveHeadingSources): string {
  const joints = s.jointNames.map((name, k) => `${name}: ${s.sources[k]}${s.trusted[k] ? '' : ' (not trusted)'}`);
  return `heading from the joints — ${joints.join('; ')}`;
}

export class LiveConstrainedHeading {
  private limb?: Limbs.LiveConstrainedLimbJs;

  constructor(private readonly wasm: LimbsModule) {}

  get started(): boolean {
    return this.limb !== undefined;
  }

  /** Analyse `tracks` (segment order, one clock: the reference pose `options.referenceFromS`–
   * `referenceToS` and the movement since) and start the trackers from their last sample.
   * Throws when the movement constrains no joint (the previous state is kept). */
  start(options: LimbOptions, tracks: [TrackWindow, TrackWindow, TrackWindow]): LiveHeadingSources {
    const modules = moduleTracks(this.wasm, tracks);
    try {
      const flexions = Array.isArray(options.flexionsS) ? options.flexionsS.flat() : [];
      const limb = this.wasm.startLiveConstrainedLimb(
        options.limb,
        options.side,
        options.heightM,
        options.facingDeg,
        options.referenceFromS,
        options.referenceToS,
        new Float64Array(flexions),
        new Float64Array(options.lengthsM ?? []),
        tracks[0].tS,
        modules,
      );
      const report = JSON.parse(limb.headingReportJson()) as { warnings: string[] };
      const sources = {
        jointNames: jointNames(options.limb),
        sources: limb.headingSources(),
        trusted: Array.from(limb.headingTrusted(), (t) => t === 1),
        warnings: report.warnings,
      };
      // No joint constrained (too little movement yet): the modules' own headings stay.
      if (!sources.sources.some((s) => s.includes('constraint'))) {
        limb.free();
        throw new Error(report.warnings.join('; ') || 'no joint constraint found');
      }
      this.limb?.free();
      this.limb = limb;
      return sources;
    } finally {
      modules.free();
    }
  }

  /** The pose from the three modules' samples at `tS` (the tracks' clock): orientations
   * (12 values, w x y z each) and gyroscopes (9, rad/s). */
  pose(tS: number, quatsWxyz: Float32Array, gyrRadS: Float32Array): LiveLimbPose {
    if (!this.limb) throw new Error('the constrained heading has not started');
    this.limb.update(tS, quatsWxyz, gyrRadS);
    return { anglesDeg: this.limb.anglesDeg(), positionsM: this.limb.jointPositionsM() };
  }

  /** Back to the modules' own headings (a new reference pose, other modules). */
  stop(): void {
    this.limb?.free();
    this.limb = undefined;
  }
}
