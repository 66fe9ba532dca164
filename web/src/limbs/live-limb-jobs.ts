// The live limb's analysis: find the still pose and each joint's flexion in the modules' recent
// tracks (the recorded session's detectors, body/still_window.rs and body/flexion_windows.rs, run
// again on the live buffer as it grows), align three live modules from them and keep that
// alignment for the poses that follow, one per drawn frame (once the limb has moved, the heading
// from the joints' constraints, live-constrained-heading.ts); the gait of the live foot module
// over its recent samples. Plain functions over the loaded limbs package, so Node tests run the same
// code.
import type * as Limbs from '../wasm-pkg-limbs/wasm_fusion.js';
import { gaitOfTrack, jointNames, moduleTracks, newLimbSession } from './limb-jobs';
import type { GaitData, LimbOptions, LiveLimbAlignment, LiveLimbPose } from './limb-messages';
import { LiveConstrainedHeading } from './live-constrained-heading';

export { CONSTRAIN_AFTER_S, describeSources, RETRY_AFTER_S } from './live-constrained-heading';

import type { TrackWindow } from './module-track';

type LimbsModule = typeof Limbs;

export class LiveLimbJobs {
  private session?: Limbs.LimbSessionJs;
  private readonly at = new Float64Array(1);
  /** The heading from the joints, once the limb has moved (`live-constrained-heading`). */
  readonly heading: LiveConstrainedHeading;

  constructor(private readonly wasm: LimbsModule) {
    this.heading = new LiveConstrainedHeading(wasm);
  }

  /** Align from the tracks (segment order, one clock). A failed alignment keeps the previous one. */
  align(options: LimbOptions, tracks: [TrackWindow, TrackWindow, TrackWindow]): LiveLimbAlignment {
    const modules = moduleTracks(this.wasm, tracks);
    try {
      const session = newLimbSession(this.wasm, options, modules);
      try {
        let axisQuality: number[] | undefined;
        const flexions = Array.isArray(options.flexionsS) ? options.flexionsS : [];
        if (flexions.length) {
          if (flexions.length !== 3) throw new Error('a flexion of each of the three joints is needed (or none)');
          axisQuality = flexions.map(([from, to], k) => {
            try {
              return session.refineWithFlexion(k, from, to, modules);
            } catch (e) {
              throw new Error(`${jointNames(options.limb)[k]} flexion: ${(e as Error).message}`);
            }
          });
        }
        this.session?.free();
        this.session = session;
        return {
          lengthsM: Array.from(session.lengthsM()),
          angleNames: this.wasm.jointAngleNames(options.limb),
          jointNames: jointNames(options.limb),
          axisQuality,
        };
      } catch (e) {
        session.free();
        throw e;
      }
    } finally {
      modules.free();
    }
  }

  /** The first stretch in which the three modules held still together (`findStillWindow`, the
   * recorded session's detector), `[from, to]` s on the tracks' clock, or why there is none. */
  findStill(limb: LimbOptions['limb'], tracks: [TrackWindow, TrackWindow, TrackWindow]): [number, number] | string {
    const modules = moduleTracks(this.wasm, tracks);
    try {
      const w = this.wasm.findStillWindow(limb, tracks[0].tS[0], modules);
      return [w[0], w[1]];
    } catch (e) {
      return (e as Error).message;
    } finally {
      modules.free();
    }
  }

  /** Each joint's lone flexion after `fromS` (`findEachFlexionWindow`), `[from, to]` s, or
   * undefined for a joint not flexed alone (yet). */
  findFlexions(
    limb: LimbOptions['limb'],
    fromS: number,
    tracks: [TrackWindow, TrackWindow, TrackWindow],
  ): ([number, number] | undefined)[] {
    const modules = moduleTracks(this.wasm, tracks);
    try {
      const w = this.wasm.findEachFlexionWindow(limb, fromS, modules);
      return [0, 1, 2].map((k) => (Number.isFinite(w[2 * k]) ? [w[2 * k], w[2 * k + 1]] : undefined));
    } finally {
      modules.free();
    }
  }

  /** The pose from the three modules' latest orientations (12 values, w x y z each). */
  pose(quatsWxyz: Float32Array): LiveLimbPose {
    if (!this.session) throw new Error('the live limb is not aligned: capture the reference pose first');
    if (quatsWxyz.length !== 12) throw new Error('three orientations (w x y z each) are needed');
    const at = this.at;
    const modules = moduleTracks(
      this.wasm,
      [0, 1, 2].map((k) => ({ tS: at, quatWxyz: quatsWxyz.subarray(4 * k, 4 * k + 4) })),
    );
    try {
      const track = this.session.track(at, modules);
      try {
        return { anglesDeg: track.anglesDeg(), positionsM: track.jointPositionsM() };
      } finally {
        track.free();
      }
    } finally {
      modules.free();
    }
  }

  /** Gait of the foot module over `track`. */
  gait(track: TrackWindow, moduleName: string): GaitData {
    return gaitOfTrack(this.wasm, track, moduleName)[0];
  }
}
