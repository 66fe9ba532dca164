// The live limb: three modules streaming in the Live tab, one per segment, aligned here from a
// still pose and then from one flexion per joint, both found by themselves in the live buffer (the
// recorded session's detectors, run again in the Limbs worker as the samples come: no button, no
// typed seconds), then drawn at every frame from the modules' latest orientations. The windows
// found are shown on a live timeline, where dragging sets them again. The alignment and the poses are computed here,
// where the limb is drawn, by the limbs package loaded on the page when live mode is first shown
// (a pose is three quaternions through the aligned chain, a few microseconds: a round trip to the
// worker cost more than the pose, and put every frame a frame behind). This class keeps the
// modules' recent samples (on one clock) and leads the user through the steps. From a lower
// limb's foot module the gait of the last minute is re-analysed every few seconds, in the Limbs
// worker too.
import { html, render } from 'lit-html';
import type { LiveFeed } from '../live/live-feed';
import { byId } from '../shared/dom';
import { setHook } from '../shared/test-hooks';
import type { WorkerClient } from '../shared/worker-client';
import type { AnswerOf, RequestOf } from '../shared/worker-protocol';
import type { GaitData, LimbOptions, LimbProtocol, LiveLimbAlignment, LiveLimbPose } from './limb-messages';
import { type LiveStepsState, STILL_RAD_S } from './limb-steps';
import { CONSTRAIN_AFTER_S, describeSources, LiveLimbJobs, RETRY_AFTER_S } from './live-limb-jobs';
import { joinWindows, ModuleTrack, type TrackWindow } from './module-track';
import type { WindowTarget } from './session-timeline';

/** How long the still pose is held, s (the detector's `min_duration_s`, body/still_window.rs). */
export const REFERENCE_S = 2;
/** The still pose is looked for in the last STILL_SEARCH_S of the live buffer, every FIND_EVERY_MS. */
const STILL_SEARCH_S = 6;
/** The flexions are looked for in the last FLEXION_SEARCH_S after the still pose. */
const FLEXION_SEARCH_S = 40;
const FIND_EVERY_MS = 400;
/** A joint's flexion is taken once it has lasted this long, s, or has ended (the joint stopped,
 * or another joint moved) FLEXION_ENDED_S before the newest sample. */
const FLEXION_ENOUGH_S = 3;
const FLEXION_ENDED_S = 1.2;
/** The live timeline covers the last TIMELINE_S, in bins of TIMELINE_BIN_S. */
const TIMELINE_S = 40;
const TIMELINE_BIN_S = 0.05;
/** The filter's orientation turns less than this over the still pose, degrees: else it is
 * still settling (after a movement), and the pose is looked for again later. */
const SETTLED_DEG = 1;
/** A chosen module silent for longer than this is reported, s. */
const SILENT_S = 1;
/** The gait table covers the foot's last GAIT_WINDOW_S, re-analysed every GAIT_EVERY_S. */
const GAIT_WINDOW_S = 60;
const GAIT_EVERY_S = 3;

export type LiveLimbState = 'idle' | 'capturing' | 'aligning' | 'aligned';

/** The live timeline: each chosen module's |ω| (rad/s, the largest of each bin) at `tS` (s since
 * the live view started), and the windows found or set, on the same axis. */
export interface LiveTimeline {
  tS: Float64Array;
  rateRadS: Float32Array[];
  stillS?: [number, number];
  flexionsS: ([number, number] | undefined)[];
}

export interface LiveLimbEvents {
  status(text: string, error?: boolean): void;
  aligned(alignment: LiveLimbAlignment): void;
  /** A pose at page time `tS`. */
  pose(pose: LiveLimbPose, tS: number): void;
  gait(gait: GaitData | undefined, error?: string): void;
  /** The guided steps' state changed. */
  steps(state: LiveStepsState): void;
  timeline(timeline: LiveTimeline): void;
}

const nowS = () => performance.now() / 1000;

type Tracks = [TrackWindow, TrackWindow, TrackWindow];

/** What of the options an alignment depends on, as one comparable string. */
const settingsKey = (o: LimbOptions) => JSON.stringify([o.limb, o.side, o.heightM, o.lengthsM, o.facingDeg]);

export class LiveLimb {
  private readonly tracks = [new ModuleTrack(), new ModuleTrack(), new ModuleTrack()];
  /** The module chosen for each segment (LiveModuleInfo keys; '' none). */
  private readonly chosenKeys = ['', '', ''];
  private segmentNames = ['arm', 'forearm', 'hand'];
  /** The modules offered: key and text. */
  private moduleOptions: [string, string][] = [['', '—']];
  /** What the user is asked to do now. */
  private stepText = '';
  /** The joints of the alignment in force, proximal first. */
  private joints: string[] = [];
  private unsubscribe?: () => void;
  private state: LiveLimbState = 'idle';
  /** Look for the still pose by itself once three modules are chosen (off after an alignment
   * failed: the button looks again). */
  private autoCapture = true;
  /** What is wrong with the still pose now (a module silent or moving), or how far it is. */
  private stillNote = '';
  /** Each joint's flexion window found (page clock), and whether it is taken (complete). */
  private flexionWindows: ([number, number] | undefined)[] = [undefined, undefined, undefined];
  private flexionTaken = [false, false, false];
  /** The alignment in force used the flexions. */
  private refined = false;
  private lastFindMs = -Infinity;
  /** A detector request is in the limbs worker (one at a time: the next waits for its answer). */
  private findInFlight = false;
  /** Bumped when the windows are set again (a new search, a reset, a drag): an answer to an
   * older request is dropped. */
  private findEpoch = 0;
  /** Flexions are looked for after this (page clock, s): past windows an alignment refused. */
  private flexionSearchFromS = -Infinity;
  /** The detectors on the live buffer, run in the limbs worker: each request's round trip, and
   * the part of it on the page (copying the windows out of the tracks and posting them), ms (read
   * by `npm run bench:live`). */
  readonly findMs: number[] = [];
  readonly findPageMs: number[] = [];
  private reference?: [number, number];
  /** The modules' samples over the reference pose, kept for a later refinement. */
  private referenceTracks?: Tracks;
  /** The samples the alignment in force came from (aligned again when the settings change). */
  private alignedTracks?: Tracks;
  private hasAlignment = false;
  /** The limb settings of the alignment in force (`settingsKey`). */
  private alignedWith = '';
  /** The flexion windows of the alignment in force. */
  private alignedFlexions: [number, number][] = [];
  private lastStatus = { text: '', error: false };
  private captureFromS = 0;
  private active = false;
  private gaitInFlight = false;
  private lastGaitS = -Infinity;
  private frame = 0;
  /** The segment whose module is silent (−1: none). */
  private silentSegment = -1;
  /** Page time when live mode was last shown, s: the origin of the live gait table's times. */
  private originS = 0;
  /** When the oldest row of a chosen module not yet in a drawn pose reached the page, ms
   * (performance.now()). */
  private oldestRowMs = Infinity;
  /** When the live worker posted that row (decoded and fused), and when the page took it, ms. */
  private oldestRowPostedMs = Infinity;
  private oldestRowBackMs = Infinity;
  /** When this animation frame's callback began, ms. */
  private frameStartMs = 0;
  /** Poses drawn, and for each one showing newer samples than the last: the time from those
   * samples' bytes reaching the page to the drawn limb, ms, and its parts: the live worker
   * (bytes → frames → samples → orientation, and back), the wait for the next animation frame
   * (with whatever else the page did before it), the pose and the drawing (read by
   * `npm run bench:live`). */
  posesDrawn = 0;
  readonly latenciesMs: number[] = [];
  readonly workerMs: number[] = [];
  /** Of `workerMs`: from the bytes to the worker posting the rows (the hop there, decoding,
   * fusion), and from that to the page taking them (the hop back, the page busy meanwhile). */
  readonly toPostedMs: number[] = [];
  readonly postedToPageMs: number[] = [];
  readonly frameWaitMs: number[] = [];
  readonly drawMs: number[] = [];
  /** Time to compute each pose on the page, ms (read by `npm run bench:live`). */
  readonly poseMs: number[] = [];
  /** The limb's alignment and poses, on the page (loaded when live mode is first shown). */
  private jobs?: Promise<LiveLimbJobs>;
  private jobsReady?: LiveLimbJobs;
  /** Page time at which the heading from the joints is (next) tried, s. */
  private constrainAtS = Infinity;

  constructor(
    readonly panel: HTMLElement,
    private readonly feed: LiveFeed,
    /** The limbs worker (read by `npm run bench:live`). */
    readonly client: WorkerClient<LimbProtocol>,
    private readonly options: () => LimbOptions,
    private readonly on: LiveLimbEvents,
  ) {
    this.setState('idle');
  }

  /** The panel: a module per segment, the buttons, the step. */
  private render(): void {
    const busy = this.state === 'aligning';
    render(
      html`<div class="limb-live-modules">${this.segmentNames.map(
        (name, k) =>
          html`<label><span data-role="segment">${name} </span><select id=${`limb-live-module-${k}`} @change=${(e: Event) => this.choose(k, (e.target as HTMLSelectElement).value)} @focus=${() => this.renderModules()}>${this.moduleOptions.map(
            ([v, t]) => html`<option value=${v} ?selected=${v === this.chosenKeys[k]}>${t}</option>`,
          )}</select></label>`,
      )}</div><div class="limb-live-buttons"><button id="limb-live-reference" type="button" title="the still pose and the flexions are found by themselves; this starts again from the still pose" ?disabled=${busy} @click=${() => this.startReference()}>Start again from the still pose</button></div><div id="limb-live-step" role="status">${this.stepText}</div>`,
      this.panel,
    );
    // The selections are the model's (an option list that changed keeps them).
    this.chosenKeys.forEach((key, k) => {
      const select = byId(`limb-live-module-${k}`, HTMLSelectElement);
      if (select.value !== key) select.value = key;
    });
  }

  private setStep(text: string): void {
    if (text === this.stepText) return;
    this.stepText = text;
    this.render();
    this.emitSteps();
  }

  /** The step bar's view of the live session. */
  private emitSteps(): void {
    if (!this.active) return;
    const live = this.feed.liveModules().length;
    const chosen = this.chosenKeys.filter(Boolean).length;
    this.on.steps({
      modules: this.segmentNames.map((s, k) => `${s}: ${this.moduleOptions.find(([v]) => v === this.chosenKeys[k])?.[1] ?? '—'}`),
      modulesOk: chosen === 3 && new Set(this.chosenKeys).size === 3,
      modulesNote: live < 3 ? `${live} module${live === 1 ? '' : 's'} streaming: connect three in the Live tab` : '',
      state: this.state,
      stillS: this.hasAlignment ? this.reference : undefined,
      stillNote: this.stillNote,
      jointNames: this.joints.length
        ? this.joints
        : this.options().limb === 'upper'
          ? ['shoulder', 'elbow', 'wrist']
          : ['hip', 'knee', 'ankle'],
      flexionsS: this.flexionWindows,
      flexionsTaken: this.flexionTaken,
      refined: this.refined,
      originS: this.originS,
    });
  }

  private choose(k: number, key: string): void {
    this.chosenKeys[k] = key;
    this.modulesChanged();
  }

  /** Live mode shown (true) or left (false): subscribe to the feed and draw while shown. */
  setActive(active: boolean): void {
    if (active === this.active) return;
    this.active = active;
    if (active) {
      this.jobs ??= loadLiveLimbJobs().then((jobs) => (this.jobsReady = jobs));
      this.originS = nowS();
      this.unsubscribe = this.feed.subscribe((key, row, receivedMs, clock, postedMs) => this.onRow(key, row, receivedMs, clock, postedMs));
      this.renderModules();
      this.loop();
    } else {
      this.unsubscribe?.();
      this.unsubscribe = undefined;
    }
  }

  /** Segment names (the limb may have changed) and the modules streaming now. */
  renderModules(): void {
    const o = this.options();
    this.segmentNames = o.limb === 'upper' ? ['arm', 'forearm', 'hand'] : ['thigh', 'shank', 'foot'];
    const modules = this.feed.liveModules();
    this.moduleOptions = [['', '—'], ...modules.map((m): [string, string] => [m.key, `${m.name} (${m.linkLabel})`])];
    const before = [...this.chosenKeys];
    this.chosenKeys.forEach((keep, k) => {
      if (!this.moduleOptions.some(([v]) => v === keep)) this.chosenKeys[k] = '';
      // A fresh view picks the modules in the order they appeared.
      if (!this.chosenKeys[k] && modules[k] && !this.chosenKeys.includes(modules[k].key)) this.chosenKeys[k] = modules[k].key;
    });
    // A chosen module gone from the list (or replaced by another): its segment's track would go on
    // with another module's samples, so the tracks and the alignment start again.
    if (before.some((key, k) => key && key !== this.chosenKeys[k])) this.modulesChanged();
    this.render();
    this.emitSteps();
    setHook('limbLiveModules', modules.length);
  }

  private modulesChanged(): void {
    for (const t of this.tracks) t.clear();
    this.autoCapture = true;
    this.reset('modules changed: looking for the still pose again');
  }

  /** The limb, side, height, lengths or facing direction changed: align again from the kept reference
   * pose (and flexions), which were the same movements whatever the settings. */
  settingsChanged(): void {
    this.renderModules();
    // (An input's change event also comes when it loses focus, e.g. to the Refine button.)
    if (!this.hasAlignment || this.state !== 'aligned' || settingsKey(this.options()) === this.alignedWith) return;
    void this.align(
      `Aligned again with the new settings${this.alignedFlexions.length ? ' and one flexion per joint' : ''}.`,
      this.alignedFlexions,
      this.alignedTracks!,
    );
  }

  /** Forget the alignment (the modules changed). */
  reset(reason: string): void {
    const had = this.state !== 'idle';
    this.findEpoch++;
    this.hasAlignment = false;
    this.stopConstrained();
    this.refined = false;
    this.clearFlexions();
    this.stepText = '';
    this.setState('idle');
    if (had) this.status(reason);
  }

  private clearFlexions(): void {
    this.flexionWindows = [undefined, undefined, undefined];
    this.flexionTaken = [false, false, false];
  }

  private chosen(): string[] {
    return this.chosenKeys;
  }

  private onRow(key: string, row: Float32Array, receivedMs: number, clock: readonly number[], postedMs: number): void {
    const ms = Number.isFinite(receivedMs) ? receivedMs : performance.now();
    // (One module may be chosen twice while the user is still choosing.)
    this.chosen().forEach((chosen, k) => {
      if (chosen !== key) return;
      this.tracks[k].push(row, ms / 1000, clock);
      if (ms < this.oldestRowMs) {
        this.oldestRowMs = ms;
        this.oldestRowPostedMs = postedMs;
        this.oldestRowBackMs = performance.now();
      }
    });
  }

  private setState(state: LiveLimbState): void {
    this.state = state;
    this.render();
    setHook('limbLive', state);
    this.emitSteps();
  }

  // ---- the still pose ------------------------------------------------------------------------

  /** Three different modules are chosen. */
  private threeChosen(): boolean {
    const chosen = this.chosen();
    return chosen.every(Boolean) && new Set(chosen).size === 3;
  }

  /** Look for the still pose (again): from now on, in the live buffer. */
  private startReference(): void {
    if (!this.threeChosen()) {
      this.status('choose three different live modules, one per segment (connect them in the Live tab)', true);
      return;
    }
    this.autoCapture = true;
    this.findEpoch++;
    this.captureFromS = nowS();
    this.refined = false;
    this.clearFlexions();
    this.flexionSearchFromS = -Infinity;
    this.stillNote = '';
    this.stepText = `Stand still: ${this.stillPose()}, for ${REFERENCE_S} s…`;
    this.setState('capturing');
  }

  private stillPose(): string {
    const o = this.options();
    return o.limb === 'upper' ? 'the arm hanging, palm forward' : 'upright, foot flat';
  }

  /** While capturing: the still-window detector on the last STILL_SEARCH_S of the three tracks;
   * found → align; else say what is wrong (a module silent, a module moving, not long enough). */
  private async checkReference(): Promise<void> {
    const now = nowS();
    const silent = this.tracks.findIndex((t) => now - t.lastReceivedS > SILENT_S);
    if (silent >= 0) {
      const never = !this.tracks[silent].length;
      this.stillProgress(
        `no samples from the ${this.segmentName(silent)} module${never ? '' : ` for over ${SILENT_S} s`}: is it switched on and streaming?`,
      );
      return;
    }
    const latest = Math.min(...this.tracks.map((t) => t.latestS));
    const from = Math.max(this.captureFromS, latest - STILL_SEARCH_S);
    const t0 = performance.now();
    const windows = this.tracks.map((t) => t.window(from, Infinity)) as Tracks;
    if (windows.some((w) => w.tS.length < 2)) return;
    const found = await this.find('live-find-still', { limb: this.options().limb, tracks: windows }, t0);
    if (found === undefined || this.state !== 'capturing') return;
    if (typeof found === 'string') {
      // The module moving most over the last second, or how long they have been still.
      const rates = this.tracks.map((t) => t.rmsRateRadS(latest - 1, Infinity));
      const k = rates.indexOf(Math.max(...rates));
      this.stillProgress(
        rates[k] >= STILL_RAD_S
          ? `the ${this.segmentName(k)} module is moving (${rates[k].toFixed(2)} rad/s RMS over the last second, still is below ${STILL_RAD_S}): hold still`
          : `holding still… (${REFERENCE_S} s are needed)`,
      );
      return;
    }
    // Still by the gyroscopes, but the filters must have settled too: a pose taken while one
    // still turns towards its accelerometer and magnetometer would be off by what is left.
    const turns = this.tracks.map((t) => t.orientationChangeDeg(found[0], found[1]));
    const settling = turns.findIndex((d) => !(d < SETTLED_DEG));
    if (settling >= 0) {
      // The next search starts later in the still stretch.
      this.captureFromS = (found[0] + found[1]) / 2;
      this.stillProgress(
        `holding still; the ${this.segmentName(settling)} module's orientation is still settling (${turns[settling].toFixed(1)}° over ${REFERENCE_S} s, settled is below ${SETTLED_DEG}°)`,
      );
      return;
    }
    this.stillNote = '';
    this.reference = found;
    this.referenceTracks = this.tracks.map((t) => t.window(found[0], found[1])) as Tracks;
    void this.align('Aligned from the still pose. Now flex each joint alone in turn.', [], this.referenceTracks);
  }

  /** A detector request to the limbs worker (the windows' buffers moved there, not copied);
   * undefined when it failed (said in the status) or the windows were set again meanwhile. */
  private async find<K extends 'live-find-still' | 'live-find-flexions'>(
    type: K,
    body: RequestOf<LimbProtocol, K>,
    t0: number,
  ): Promise<AnswerOf<LimbProtocol, K> | undefined> {
    const epoch = this.findEpoch;
    const transfer = body.tracks.flatMap((w) => [w.tS.buffer, w.quatWxyz.buffer, w.gyrRadS.buffer, w.accMS2.buffer]);
    this.findInFlight = true;
    try {
      const answer = this.client.request(type, body, { transfer });
      this.findPageMs.push(performance.now() - t0);
      const found = await answer;
      this.findMs.push(performance.now() - t0);
      return epoch === this.findEpoch ? found : undefined;
    } catch (e) {
      this.status(`live limb: ${(e as Error).message}`, true);
      return undefined;
    } finally {
      this.findInFlight = false;
    }
  }

  private stillProgress(note: string): void {
    this.stillNote = note;
    this.setStep(`Stand still: ${this.stillPose()}, for ${REFERENCE_S} s. ${note[0].toUpperCase()}${note.slice(1)}.`);
  }

  private segmentName(k: number): string {
    return this.segmentNames[k];
  }

  // ---- the flexions -------------------------------------------------------------------------

  /** Once aligned from the still pose: each joint's lone flexion, by the recorded session's
   * detector on the buffer since the still pose; a joint's window is taken once it is long
   * enough or over; when all three are, the limb is aligned again with them. */
  private async checkFlexions(): Promise<void> {
    if (this.refined || !this.reference || this.flexionTaken.every(Boolean)) return;
    const latest = Math.min(...this.tracks.map((t) => t.latestS));
    const from = Math.max(this.reference[1], this.flexionSearchFromS, latest - FLEXION_SEARCH_S);
    const t0 = performance.now();
    const windows = this.tracks.map((t) => t.window(from, Infinity)) as Tracks;
    if (windows.some((w) => w.tS.length < 2)) return;
    const found = await this.find('live-find-flexions', { limb: this.options().limb, fromS: from, tracks: windows }, t0);
    if (found === undefined || this.state !== 'aligned' || this.refined || !this.reference) return;
    found.forEach((w, k) => {
      if (!w || this.flexionTaken[k]) return;
      this.flexionWindows[k] = w;
      this.flexionTaken[k] = w[1] - w[0] >= FLEXION_ENOUGH_S || latest - w[1] > FLEXION_ENDED_S;
    });
    setHook('limbLiveFlexions', this.flexionTaken.filter(Boolean).length);
    if (this.flexionTaken.every(Boolean)) {
      void this.alignWithFlexions('Aligned from the still pose and one flexion per joint (found by themselves). Move the limb.');
      return;
    }
    this.promptFlexion();
  }

  private promptFlexion(): void {
    const k = this.flexionTaken.indexOf(false);
    if (k < 0) return;
    const joints = this.joints;
    const still = k === 0 ? 'the trunk' : `the ${joints[k - 1]} and above`;
    const done = joints.filter((_, j) => this.flexionTaken[j]);
    const moving = this.flexionWindows[k] ? ' (found: keep going)' : '';
    this.setStep(
      `Flex the ${joints[k]} alone a few times, ${still} still${moving}${done.length ? `; done: ${done.join(', ')}` : ''} (${done.length} of 3).`,
    );
  }

  /** The flexion windows in force, in joint order (all three taken). */
  private takenFlexions(): [number, number][] | undefined {
    return this.flexionTaken.every(Boolean) ? (this.flexionWindows as [number, number][]) : undefined;
  }

  /** Align from the still pose and the three flexion windows (still in the buffer). */
  private async alignWithFlexions(done: string): Promise<void> {
    const flexions = this.takenFlexions()!;
    const first = Math.min(...flexions.map((w) => w[0]));
    const last = Math.max(...flexions.map((w) => w[1]));
    const tracks = this.referenceTracks!.map((r, k) => joinWindows(r, this.tracks[k].window(first, last))) as Tracks;
    await this.align(done, flexions, tracks);
  }

  /** A window dragged on the live timeline (s since the live view opened): the still pose or
   * joint k's flexion, the limb aligned again from it. */
  setWindow(target: WindowTarget, [from, to]: [number, number]): void {
    if (!this.threeChosen() || this.state === 'aligning') return;
    this.findEpoch++;
    const w: [number, number] = [from + this.originS, to + this.originS];
    if (target === 'still') {
      const tracks = this.tracks.map((t) => t.window(w[0], w[1])) as Tracks;
      if (tracks.some((r) => r.tS.length < 2)) {
        this.status('the still pose set is not in the live buffer (the last 90 s)', true);
        return;
      }
      this.reference = w;
      this.referenceTracks = tracks;
    } else {
      if (!this.reference) {
        this.status('set the still pose first', true);
        return;
      }
      this.flexionWindows[target] = w;
      this.flexionTaken[target] = true;
    }
    const flexions = this.takenFlexions();
    if (flexions) void this.alignWithFlexions('Aligned again from the windows set on the timeline.');
    else void this.align('Aligned again from the still pose set on the timeline.', [], this.referenceTracks!);
  }

  /** Align from `tracks` (the reference pose, then the flexion windows if any). */
  private async align(done: string, flexions: [number, number][], tracks: Tracks): Promise<void> {
    const [from, to] = this.reference!;
    const options: LimbOptions = {
      ...this.options(),
      referenceFromS: from,
      referenceToS: to,
      modules: [0, 1, 2],
      flexionsS: flexions.length ? flexions : undefined,
    };
    const wasAligned = this.hasAlignment;
    this.setState('aligning');
    try {
      const alignment = (await this.jobs!).align(options, tracks);
      const quality = alignment.axisQuality
        ? ` (flexion axes explain ${alignment.axisQuality.map((q) => `${(100 * q).toFixed(0)} %`).join(', ')} of the rotation)`
        : '';
      this.stepText = '';
      this.status(done + quality);
      this.hasAlignment = true;
      this.refined = flexions.length > 0;
      this.joints = alignment.jointNames;
      this.alignedFlexions = flexions;
      this.alignedWith = settingsKey(options);
      this.alignedTracks = tracks;
      this.stopConstrained();
      this.constrainAtS = nowS() + CONSTRAIN_AFTER_S;
      this.on.aligned(alignment);
      setHook('limbLiveStillS', `${(from - this.originS).toFixed(2)}:${(to - this.originS).toFixed(2)}`);
      this.setState('aligned');
      if (!this.refined) this.promptFlexion();
    } catch (e) {
      this.stepText = '';
      // The flexions are looked for again (a window that did not fit is dropped).
      if (flexions.length) {
        this.flexionSearchFromS = Math.max(...flexions.map((w) => w[1]));
        this.clearFlexions();
      } else this.autoCapture = wasAligned;
      this.status(`could not align: ${(e as Error).message}${wasAligned ? ' (the previous alignment is kept)' : ''}`, true);
      this.setState(wasAligned ? 'aligned' : 'idle');
    }
  }

  // ---- frames -------------------------------------------------------------------------------

  private loop(): void {
    if (!this.active) return;
    requestAnimationFrame(() => {
      // The next frame first: an error in this one's work (reported on the console) does not stop
      // the live limb.
      this.loop();
      this.frameStartMs = performance.now();
      this.frame++;
      if (this.frame % 30 === 0) this.renderModules();
      if (this.state === 'idle' && this.autoCapture && this.threeChosen()) this.startReference();
      // The detectors run in the limbs worker, one request at a time.
      const find = performance.now() - this.lastFindMs > FIND_EVERY_MS;
      if (find) this.lastFindMs = performance.now();
      if (this.state === 'capturing' && find && !this.findInFlight) void this.checkReference();
      if (this.state === 'aligned') {
        this.checkSilent();
        if (this.state === 'aligned') this.startConstrained();
        this.drawPose();
        if (find && !this.findInFlight) void this.checkFlexions();
      }
      if (find) this.emitTimeline();
      this.updateGait();
    });
  }

  /** The chosen modules' recent |ω| and the windows, for the live timeline. */
  private emitTimeline(): void {
    if (!this.threeChosen()) return;
    const latest = Math.max(...this.tracks.map((t) => t.latestS));
    if (!Number.isFinite(latest)) return;
    const to = Math.ceil(latest / TIMELINE_BIN_S) * TIMELINE_BIN_S;
    const from = to - TIMELINE_S;
    const rel = (w: [number, number] | undefined): [number, number] | undefined => w && [w[0] - this.originS, w[1] - this.originS];
    const n = Math.round(TIMELINE_S / TIMELINE_BIN_S);
    this.on.timeline({
      tS: Float64Array.from({ length: n }, (_, i) => from + (i + 0.5) * TIMELINE_BIN_S - this.originS),
      rateRadS: this.tracks.map((t) => t.rateBins(from, TIMELINE_BIN_S, n)),
      stillS: this.hasAlignment ? rel(this.reference) : undefined,
      flexionsS: this.flexionWindows.map(rel),
    });
  }

  /** A status line of the live limb's own, remembered so that a module's silence, once over, does
   * not hide it. */
  private status(text: string, error = false): void {
    this.lastStatus = { text, error };
    this.on.status(text, error);
  }

  /** A module that stopped sending (switched off, out of range, link lost) is named; the limb
   * keeps its last pose until samples come again. */
  private checkSilent(): void {
    const now = nowS();
    // Silent: nothing reached the page for a while (samples that come late are not silence).
    const silent = this.tracks.findIndex((t) => now - t.lastReceivedS > SILENT_S);
    const was = this.silentSegment;
    this.silentSegment = silent;
    if (silent >= 0 && silent !== was) {
      this.on.status(
        `no samples from the ${this.segmentName(silent)} module for over ${SILENT_S} s (switched off, out of range?): the limb holds its last pose`,
        true,
      );
      setHook('limbLiveSilent', this.segmentName(silent));
    } else if (silent < 0 && was >= 0) {
      // What the status said before (or while) the module was silent stays in view (an alignment
      // that finished meanwhile).
      this.on.status(`every module is sending again${this.lastStatus.text ? `; ${this.lastStatus.text}` : ''}`, this.lastStatus.error);
      setHook('limbLiveSilent', undefined);
    }
  }

  private drawPose(): void {
    const jobs = this.jobsReady;
    if (!jobs || this.tracks.some((t) => !t.length)) return;
    // The three orientations at one time: the newest that every sending module has reached.
    // Modules stream in chunks of several samples, so their newest samples are tens of ms apart,
    // and at a knee's 5 rad/s 50 ms is 14° of joint angle. A silent module's last orientation is
    // held (the others go on).
    const now = nowS();
    const sending = this.tracks.filter((t) => now - t.lastReceivedS < SILENT_S);
    const tS = sending.length ? Math.min(...sending.map((t) => t.latestS)) : Math.max(...this.tracks.map((t) => t.latestS));
    const quats = new Float32Array(12);
    const gyrs = new Float32Array(9);
    for (const [k, t] of this.tracks.entries()) t.quatAt(tS, quats.subarray(4 * k, 4 * k + 4), gyrs.subarray(3 * k, 3 * k + 3));
    const rowMs = this.oldestRowMs;
    const backMs = this.oldestRowBackMs;
    const postedMs = this.oldestRowPostedMs;
    this.oldestRowMs = this.oldestRowBackMs = this.oldestRowPostedMs = Infinity;
    let pose: LiveLimbPose;
    const t0 = performance.now();
    try {
      pose = jobs.heading.started ? jobs.heading.pose(tS, quats, gyrs) : jobs.pose(quats);
    } catch (e) {
      this.status(`live limb: ${(e as Error).message}`, true);
      return;
    }
    const t1 = performance.now();
    this.poseMs.push(t1 - t0);
    this.on.pose(pose, tS);
    this.posesDrawn++;
    const drawnMs = performance.now();
    if (Number.isFinite(rowMs)) {
      this.latenciesMs.push(drawnMs - rowMs);
      this.workerMs.push(backMs - rowMs);
      if (Number.isFinite(postedMs)) {
        this.toPostedMs.push(postedMs - rowMs);
        this.postedToPageMs.push(backMs - postedMs);
      }
      this.frameWaitMs.push(this.frameStartMs - backMs);
      this.drawMs.push(drawnMs - t1);
    }
    for (const list of [
      this.latenciesMs,
      this.poseMs,
      this.workerMs,
      this.toPostedMs,
      this.postedToPageMs,
      this.frameWaitMs,
      this.drawMs,
      this.findMs,
      this.findPageMs,
    ])
      if (list.length > 2000) list.splice(0, 1000);
  }

  // ---- heading from the joints (live-constrained-heading.ts) ---------------------------------

  /** Once the limb has moved for CONSTRAIN_AFTER_S since the alignment: the joints' axes from
   * that movement, and from then on the heading from the joints' constraints. */
  private startConstrained(): void {
    const jobs = this.jobsReady;
    if (!jobs || jobs.heading.started || nowS() < this.constrainAtS || !this.alignedTracks || !this.reference) return;
    const [from, to] = this.reference;
    const tracks = this.alignedTracks.map((a, k) =>
      joinWindows(a, this.tracks[k].window(a.tS[a.tS.length - 1] + 1e-6, Infinity)),
    ) as Tracks;
    const options: LimbOptions = {
      ...this.options(),
      referenceFromS: from,
      referenceToS: to,
      modules: [0, 1, 2],
      flexionsS: this.alignedFlexions.length ? this.alignedFlexions : undefined,
    };
    try {
      const sources = jobs.heading.start(options, tracks);
      this.status(describeSources(sources) + (sources.warnings.length ? ` (${sources.warnings.join('; ')})` : ''));
      setHook('limbLiveHeading', sources.sources.join('|'));
    } catch (e) {
      this.constrainAtS = nowS() + RETRY_AFTER_S;
      this.status(`heading from the joints not yet: ${(e as Error).message} (trying again in ${RETRY_AFTER_S} s)`);
    }
  }

  private stopConstrained(): void {
    this.jobsReady?.heading.stop();
    this.constrainAtS = Infinity;
    setHook('limbLiveHeading', undefined);
  }

  /** Lower limb: the foot's gait over the last minute, every few seconds. */
  private updateGait(): void {
    const o = this.options();
    const foot = this.tracks[2];
    if (o.limb !== 'lower' || this.gaitInFlight || !foot.length || nowS() - this.lastGaitS < GAIT_EVERY_S) return;
    this.lastGaitS = nowS();
    // On the module's own clock: the analysis takes the time stamps as they are.
    const window = foot.moduleClockWindow(foot.latestS - GAIT_WINDOW_S);
    if (window.tS.length < 2) return;
    // Times in the table count from when the view started following the modules.
    for (let k = 0; k < window.tS.length; k++) window.tS[k] -= this.originS;
    this.gaitInFlight = true;
    const footName = this.moduleOptions.find(([v]) => v === this.chosenKeys[2])?.[1] ?? 'foot';
    this.client
      .request('live-gait', { track: window, moduleName: `${footName}, last ${GAIT_WINDOW_S} s` })
      .then((g) => this.on.gait(g))
      .catch((e) => this.on.gait(undefined, (e as Error).message))
      .finally(() => (this.gaitInFlight = false));
  }
}

/** The limbs package on the page, for the live limb's alignment and poses. */
async function loadLiveLimbJobs(): Promise<LiveLimbJobs> {
  const limbs = await import('../wasm-pkg-limbs/wasm_fusion.js');
  await limbs.default();
  return new LiveLimbJobs(limbs);
}
