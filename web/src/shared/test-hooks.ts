// Test hooks: values the app writes as data attributes for the end-to-end tests (tests/e2e) and
// the benchmarks (scripts/bench-*.mjs) to wait for and read. Every hook is named here, with
// what it says; the app sets them only through `setHook` (on <body>: `body[data-…]`) and
// `setElementHook` / the `elementHook` template directive (on the element named).
import { type ElementPart, nothing } from 'lit-html';
import { Directive, directive, type PartInfo, PartType } from 'lit-html/directive.js';

/** On <body>. */
export interface PageHooks {
  /** The tab shown. */
  tab: 'recording' | 'live' | 'calibration' | 'limbs';
  /** The built app's service worker: everything precached (first visit), or a new build waiting. */
  serviceWorker: 'offline-ready' | 'update-available';
  // Recordings
  /** WASM package version, once the recordings worker loaded it. */
  wasmVersion: string;
  /** The file being opened, its first part playing while the rest is read, all of it playing, or
   * refused. */
  state: 'loading' | 'streaming' | 'playing' | 'error';
  /** How far the recording shown is loaded, s, or "all". */
  loadedS: string;
  /** Sample index shown. */
  sample: number;
  /** Orientation source and comparison in the plots. */
  source: string;
  compare: string;
  /** Time range zoomed to, s: "from:to". */
  zoom: string;
  /** Files dropped together, by session (dropped-sessions.ts): "ID:FILE+FILE …", ID 8 hex
   * digits or "none" for the files without a session id; the first is the one opened. */
  droppedSessions: string;
  // Live
  /** Any link lost, any connected, or none. */
  live: 'disconnected' | 'connected' | 'lost';
  /** Samples in the selected module's plot window. */
  liveSamples: number;
  /** The selected module's measured rate, Hz (rounded). */
  liveRateHz: string;
  /** Heading taken as zero by Reset heading, °. */
  liveTareDeg: string;
  liveRecording: 'recording' | 'stopped';
  /** Why a recording chunk could not be stored. */
  liveRecordingError: string;
  /** The Update firmware panel's last outcome: "done" or "failed: …". */
  firmwareUpdate: string;
  /** *Record on modules* after its last click: "SESSION NAME:STATE,NAME:STATE…" (SESSION 8 hex
   * digits; STATE logging, failed, stopped; module-logging.ts). */
  moduleLogging: string;
  /** The last self-test: "passed", "failed N" (N items failed) or "error: …" (no answer, refused). */
  selfTest: string;
  // Calibration
  calStep: 'idle' | 'gyro' | 'accel' | 'mag' | 'review' | 'send';
  /** Accelerometer still poses recorded. */
  calPoses: number;
  /** The gyroscope sensitivity errors fitted from the turns, % per axis (space-separated). */
  calGyroGain: string;
  /** The magnetometer fit passes every figure. */
  calMagPass: boolean;
  /** Sent, read back, saved and checked; or not. */
  calSent: 'ok' | 'failed';
  /** |a| of the live stream after sending, g. */
  calLiveG: string;
  // Limbs
  /** What the Limbs tab shows (absent: the recorded-session source, before analysing). */
  limbs: 'analysing' | 'error' | 'limb' | 'gait' | 'none' | 'live' | 'live-limb';
  /** Sample index of the recorded limb shown. */
  limbSample: number;
  /** The live limb's step. */
  limbLive: 'idle' | 'capturing' | 'aligning' | 'aligned';
  /** The still pose of the live limb's alignment, s since the live view opened: "from:to". */
  limbLiveStillS: string;
  /** Joints whose live flexion was found and taken (0–3). */
  limbLiveFlexions: number;
  /** Live modules offered for the segments. */
  limbLiveModules: number;
  /** Live limb poses drawn. */
  limbLivePoses: number;
  /** The segment whose live module went silent (absent: all sending). */
  limbLiveSilent: string;
  /** The live limb's heading source per joint, "|"-separated, once it comes from the joints
   * (absent: the modules' own headings). */
  limbLiveHeading: string;
  /** The demo session open in the Limbs tab (absent: the user's files). */
  limbDemo: 'upper' | 'lower' | 'walk';
  /** The still pose the recorded limb was aligned from, s: "from:to". */
  limbStillS: string;
  /** The flexion windows it was refined with, s: "from-to,from-to,from-to" (absent: none). */
  limbFlexionsS: string;
}

/** On the element named. */
export interface ElementHooks {
  /** #summary: mean angle between the source and the comparison, ° (2 decimals). */
  meanDifferenceDeg: string;
  /** #plots, #limb-timeline: the time axis drawn, s: "min:max". */
  axisS: string;
  /** #plots: the gaps the lines break at, s: "before:after …". */
  gapsS: string;
  /** The orientation readout's Euler angles: yaw shown, ° (2 decimals). */
  yawDeg: string;
  /** A live module's row: samples in its plot window. */
  samples: number;
}

/** Set a hook on <body>; `undefined` removes it. */
export function setHook<K extends keyof PageHooks>(name: K, value: PageHooks[K] | undefined): void {
  if (value === undefined) delete document.body.dataset[name];
  else document.body.dataset[name] = String(value);
}

/** Set a hook on an element of the page's frame. */
export function setElementHook<K extends keyof ElementHooks>(element: HTMLElement, name: K, value: ElementHooks[K]): void {
  element.dataset[name] = String(value);
}

class ElementHookDirective extends Directive {
  constructor(part: PartInfo) {
    super(part);
    if (part.type !== PartType.ELEMENT) throw new Error('elementHook() is an element binding (inside an opening tag)');
  }

  render(_name: keyof ElementHooks, _value: unknown) {
    return nothing;
  }

  override update(part: ElementPart, [name, value]: [keyof ElementHooks, unknown]) {
    setElementHook(part.element as HTMLElement, name, value as never);
    return nothing;
  }
}

const elementHookDirective = directive(ElementHookDirective);

/** The same in a template: `<div ${elementHook('samples', n)}>`. */
export function elementHook<K extends keyof ElementHooks>(name: K, value: ElementHooks[K]) {
  return elementHookDirective(name, value);
}
