// The Limbs tab's bundled demo sessions (web/public/demo/limbs/): no public three-module limb
// recording with a licence that allows bundling was found, so these are the project's own
// simulated sessions (wasm-fusion's testkit, written by `scripts/make-limb-demo.sh`), labelled as
// simulated wherever they are shown. Each is the protocol the guided flow asks for: stand still,
// flex each joint alone, move freely; the walk is one foot module over 20 strides.
import type { LimbOptions } from './limb-messages';

export type DemoId = 'upper' | 'lower' | 'walk';

export interface LimbDemo {
  label: string;
  limb: LimbOptions['limb'];
  /** The module logs, proximal segment first. */
  files: string[];
  /** The simulated subject's facing direction, ° counter-clockwise from east (LimbSimSettings). */
  facingDeg: number;
  /** Where the relative heading comes from. The arm's modules are 9-axis in the simulator's
   * undisturbed field, so their own headings hold and the arm shows the other method, the static
   * pose refined by one flexion per joint; the leg shows the heading from the joints (their
   * constraints, docs/body.md). The constraints would hold on the arm too (its elbow, which
   * pronates ±35°, is a 2-DoF joint since the hinge could not follow it). */
  heading: LimbOptions['heading'];
}

export const LIMB_DEMOS: Record<DemoId, LimbDemo> = {
  upper: {
    label: 'demo arm (simulated): still pose, shoulder, elbow and wrist flexed alone, then free movement',
    limb: 'upper',
    files: ['upper/1_upper_arm.BIN', 'upper/2_forearm.BIN', 'upper/3_hand.BIN'],
    facingDeg: 34.4,
    heading: 'modules',
  },
  lower: {
    label: 'demo leg (simulated): still pose, hip, knee and ankle flexed alone, then free movement',
    limb: 'lower',
    files: ['lower/1_thigh.BIN', 'lower/2_shank.BIN', 'lower/3_foot.BIN'],
    facingDeg: 34.4,
    heading: 'joints',
  },
  walk: {
    label: 'demo walk (simulated): one foot module, 20 strides at a normal pace',
    limb: 'lower',
    files: ['walk/foot.BIN'],
    facingDeg: 0,
    heading: 'joints',
  },
};

/** The demo's files, fetched from the site (precached for offline use). */
export async function demoFiles(id: DemoId): Promise<File[]> {
  const base = new URL(`${import.meta.env.BASE_URL}demo/limbs/`, location.href);
  return Promise.all(
    LIMB_DEMOS[id].files.map(async (path) => {
      const response = await fetch(new URL(path, base));
      if (!response.ok) throw new Error(`the demo file ${path} could not be loaded (${response.status})`);
      return new File([await response.blob()], path.split('/').pop()!);
    }),
  );
}
