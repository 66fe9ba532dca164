// The contract between the Limbs view and its worker (web/src/limbs/limb-worker.ts).
import type { TrackWindow } from './module-track';

export interface LimbOptions {
  limb: 'upper' | 'lower';
  side: 'left' | 'right';
  heightM: number;
  /** Segment lengths, m, proximal first; omitted: from the height (Winter's ratios, docs/body.md). */
  lengthsM?: [number, number, number];
  /** Direction the subject faced in the reference pose, degrees counter-clockwise from east. */
  facingDeg: number;
  /** The static reference pose, s from the start of the recording. */
  referenceFromS: number;
  referenceToS: number;
  /** Find the still pose instead (`findStillWindow`: the first 2 s in which every module held
   * still); the window used is in the result. */
  referenceAuto?: boolean;
  /** Module index (in the opened session) on each segment, proximal first. */
  modules: [number, number, number];
  /** Optional flexion of each joint alone, s from the start (`[from, to]` per joint, or none),
   * or 'auto': found after the reference pose (`findFlexionWindows`). Refines the alignment so
   * the facing direction no longer matters (docs/body.md). */
  flexionsS?: [number, number][] | 'auto';
  /** Where the module of a one- or two-module session sits (two: both the same): 'foot' (the
   * default) or 'shank' (heel strike and toe off only; foot flat and heel off are null). The
   * lower limb's gait always comes from its third module, the foot. */
  gaitSegment?: 'foot' | 'shank';
  /** Where adjacent segments' relative heading comes from: 'joints' (the hinge constraints of
   * knee/elbow and ankle/wrist, `analyseConstrainedLimb`: 6D modules, or 9D in a disturbed
   * field) or 'modules' (each module's own heading: the static pose and the flexion
   * refinement; needs 9D in an undisturbed field). Omitted: 'modules'. */
  heading?: 'joints' | 'modules';
}

/** The constrained limb's report (`LimbTrackJs.headingReportJson`, docs/body.md). */
export interface HeadingReport {
  joints: { joint: string; heading_source: string; trusted: boolean; axis_share: number | null }[];
  modules: {
    segment: string;
    magnetometer: boolean;
    mag_disturbed_share: number;
    heading_correction_rms_deg: number | null;
    heading_correction_max_deg: number | null;
  }[];
  warnings: string[];
  flexion_windows_s?: [number, number][];
}

export interface LimbData {
  tS: Float64Array;
  /** Root, two joints, distal end per sample: 12 values, m, body frame (x anterior, y up, z right). */
  positionsM: Float32Array;
  /** Nine joint angles per sample, degrees. */
  anglesDeg: Float32Array;
  angleNames: string[];
  jointNames: string[];
  lengthsM: number[];
}

export interface GaitData {
  moduleName: string;
  /** The report of `npm run gait` (strides, summary, activity). */
  report: GaitReport;
  tS: Float64Array;
  /** Foot pitch (toes up positive), or the shank's inclination (ankle ahead of the knee). */
  pitchDeg: Float32Array;
  /** The module's orientation (robust, sensor-to-ENU), 4 per sample. */
  quatWxyz: Float32Array;
  /** The module's "up" in its own frame (unit): mean vertical while the foot was flat (a shank:
   * while standing), the one the pitch is measured from. */
  upSensor: number[];
}

export interface GaitStride {
  heel_strike_s: number;
  foot_flat_s: number | null;
  heel_off_s: number | null;
  toe_off_s: number;
  stride_time_s: number;
  cadence_steps_min: number;
  stance_pct: number;
  swing_pct: number;
  pitch_heel_strike_deg: number;
  pitch_toe_off_deg: number;
  /** From the foot's trajectory (zero-velocity updates); null for a shank or a foot never still. */
  stride_length_m?: number | null;
  speed_m_s?: number | null;
  max_height_m?: number | null;
  /** In a turn (kept out of the summary of straight walking). */
  turn?: boolean;
}

export interface GaitReport {
  /** The segment the module was analysed as (always in the worker's reports; optional so that
   * an empty placeholder report needs none). */
  segment?: 'foot' | 'shank';
  /** Where the module sits (instep, heel_counter, lateral, foot, shank), found or given. */
  placement?: string;
  strides: GaitStride[];
  /** Why there are no strides (null when there are). */
  reason?: string | null;
  /** What a user must not miss (e.g. a "foot" that never stood still: a shank?). */
  warnings?: string[];
  swing_direction?: { confidence: number; ambiguous: boolean; reason: string | null };
  time_gaps?: { count: number; longest_s: number; unbridged: number; strides_dropped: number };
  sagittal_axis_sensor: number[];
  activity: { active_time_s: number; steps: number; mean_intensity_m_s2: number };
}

/** Both feet (`combineFeetJson`), when a session has exactly two modules: left first. */
export interface BilateralReport {
  steps: { foot: 'left' | 'right'; heel_strike_s: number; step_time_s: number }[];
  /** null where no figure could be computed (e.g. the feet never alternate). */
  mean_step_time_s: { left: number | null; right: number | null };
  step_time_asymmetry_pct: number | null;
  double_support_pct: { left: number | null; right: number | null };
}

export interface LimbResult {
  moduleNames: string[];
  /** The second foot of a two-module session, and both together. */
  rightGait?: GaitData;
  bilateral?: BilateralReport;
  limb?: LimbData;
  limbError?: string;
  /** Per refined segment, the share of its flexion explained by one axis (1 = a pure hinge). */
  axisQuality?: number[];
  /** The flexion windows the refinement used (typed or found), s, proximal joint first. */
  flexionWindowsS?: [number, number][];
  /** The still pose the alignment used (typed or found), s. */
  referenceWindowS?: [number, number];
  /** RMS angular rate of each limb module over that pose, rad/s, proximal first (still: < 0.15). */
  stillRatesRadS?: number[];
  /** Each module's angular rate |ω| for the session's timeline, rad/s, at most ~2000 points
   * (the largest of each stretch, so a movement is never smoothed away). */
  timeline?: { tS: Float64Array; rateRadS: Float32Array[] };
  /** The still pose was looked for and not found: which module moved. */
  stillError?: string;
  /** The flexions were looked for and not found: which joint did not move. */
  flexionError?: string;
  /** With `heading: 'joints'`: per joint its heading source, per module its field, warnings. */
  heading?: HeadingReport;
  gait?: GaitData;
  gaitError?: string;
  /** Exports, built in the worker. */
  bvh?: string;
  /** OpenSim orientation table (.sto) of the segments, for OpenSense. */
  sto?: string;
  anglesCsv?: string;
  eventsCsv?: string;
}

/** A live limb, aligned on the page (`LiveLimbJobs`, which keeps it for the poses that follow). */
export interface LiveLimbAlignment {
  lengthsM: number[];
  angleNames: string[];
  jointNames: string[];
  /** Per refined segment, as in `LimbResult`. */
  axisQuality?: number[];
}

/** A live limb's pose at one instant. */
export interface LiveLimbPose {
  /** Nine joint angles, degrees (order of `angleNames`). */
  anglesDeg: Float32Array;
  /** Root, two joints, distal end: 12 values, m, body frame. */
  positionsM: Float32Array;
}

/** The three live modules' windows, proximal first. */
export type LiveTracks = [TrackWindow, TrackWindow, TrackWindow];

/** The limbs worker's requests (`shared/worker-protocol.ts`). */
export interface LimbProtocol {
  analyse: { request: { files: File[]; options: LimbOptions }; answer: LimbResult };
  /** Gait of the live foot module over its recent samples. */
  'live-gait': { request: { track: TrackWindow; moduleName: string }; answer: GaitData };
  /** The live limb's still pose in the modules' recent tracks: `[from, to]` s, or why there is none. */
  'live-find-still': { request: { limb: LimbOptions['limb']; tracks: LiveTracks }; answer: [number, number] | string };
  /** Each joint's lone flexion after `fromS` in the modules' tracks (undefined: not flexed alone yet). */
  'live-find-flexions': {
    request: { limb: LimbOptions['limb']; fromS: number; tracks: LiveTracks };
    answer: ([number, number] | undefined)[];
  };
}
