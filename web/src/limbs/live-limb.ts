// The live limb: three modules streaming in the Live tab, one per segment, aligned here from a
// reference pose held still (and, if the user goes on, one flexion per joint), then drawn at
// every frame from the modules' latest orientations. The alignment and the poses are computed here,
// where the limb is drawn, by the limbs package loaded on the page when live mode is first shown
// (a pose is three quaternions through the aligned chain, a few microseconds: a round trip to the
// worker cost more than the pose, and put every frame a frame behind). This class keeps the
// modules' recent samples (on one clock) and leads the user through the steps. From a lower
// limb's foot module the gait of the last minute is re-analysed every few seconds, in the Limbs
// worker.
import { html, render } from 'lit-html';
import type { LiveFeed } from '../live/live-feed';
import { byId } from '../shared/dom';
import { setHook } from '../shared/test-hooks';
import type { WorkerClient } from '../shared/worker-client';
import type { GaitData, LimbOptions, LimbProtocol, LiveLimbAlignment, LiveLimbPose } from './limb-messages';
import { CONSTRAIN_AFTER_S, describeSources, LiveLimbJobs, RETRY_AFTER_S } from './live-limb-jobs';
import { joinWindows, ModuleTrack, type TrackWindow } from './module-track';

/** How long the reference pose is held, s; the modules must be still over it. */
export const REFERENCE_S = 2;
/** RMS angular rate of every module over the reference pose below this, rad/s. */
export const STILL_RAD_S = 0.15;
/** Give up on the reference pose after this long without a still window, s. */
const REFERENCE_TIMEOUT_S = 20;
/** A chosen module silent for longer than this is reported, s. */
const SILENT_S = 1;
/** The gait table covers the foot's last GAIT_WINDOW_S, re-analysed every GAIT_EVERY_S. */
const GAIT_WINDOW_S = 60;
const GAIT_EVERY_S = 3;

export type LiveLimbState = 'idle' | 'capturing' | 'aligning' | 'aligned' | 'refining';

export interface LiveLimbEvents {
  status(text: string, error?: boolean): void;
  aligned(alignment: LiveLimbAlignment): void;
  /** A pose at page time `tS`. */
  pose(pose: LiveLimbPose, tS: number): void;
  gait(gait: GaitData | undefined, error?: string): void;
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
  /** The flexion windows being recorded (refinement, one per Next). */
  private flexions: [number, number][] = [];
  private flexionFromS = 0;
  private lastStatus = { text: '', error: false };
  private captureFromS = 0;
  private captureStartedS = 0;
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
  /** Poses drawn, and for each one showing newer samples than the last: the time from those
   * samples' bytes reaching the page to the drawn limb, ms (read by `npm run bench:live`). */
  posesDrawn = 0;
  readonly latenciesMs: number[] = [];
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
    const busy = this.state === 'capturing' || this.state === 'aligning' || this.state === 'refining';
    render(
      html`<div class="limb-live-modules">${this.segmentNames.map(
        (name, k) =>
          html`<label><span data-role="segment">${name} </span><select id=${`limb-live-module-${k}`} @change=${(e: Event) => this.choose(k, (e.target as HTMLSelectElement).value)} @focus=${() => this.renderModules()}>${this.moduleOptions.map(
            ([v, t]) => html`<option value=${v} ?selected=${v === this.chosenKeys[k]}>${t}</option>`,
          )}</select></label>`,
      )}</div><div class="limb-live-buttons"><button id="limb-live-reference" type="button" ?disabled=${busy} @click=${() => this.startReference()}>Capture reference pose</button><button id="limb-live-refine" type="button" title="flex each joint alone in turn: the alignment then does not depend on the facing direction" ?disabled=${busy || this.state !== 'aligned'} @click=${() => this.startRefinement()}>Refine: flex each joint</button><button id="limb-live-next" type="button" ?hidden=${this.state !== 'refining'} @click=${() => this.nextFlexion()}>Next</button></div><div id="limb-live-step" role="status">${this.stepText}</div>`,
      this.panel,
    );
    // The selections are the model's (an option list that changed keeps them).
    this.chosenKeys.forEach((key, k) => {
      const select = byId(`limb-live-module-${k}`, HTMLSelectElement);
      if (select.value !== key) select.value = key;
    });
  }

  private setStep(text: string): void {
    this.stepText = text;
    this.render();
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
      this.unsubscribe = this.feed.subscribe((key, row, receivedMs, clock) => this.onRow(key, row, receivedMs, clock));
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
    this.chosenKeys.forEach((keep, k) => {
      if (!this.moduleOptions.some(([v]) => v === keep)) this.chosenKeys[k] = '';
      // A fresh view picks the modules in the order they appeared.
      if (!this.chosenKeys[k] && modules[k] && !this.chosenKeys.includes(modules[k].key)) this.chosenKeys[k] = modules[k].key;
    });
    this.render();
    setHook('limbLiveModules', modules.length);
  }

  private modulesChanged(): void {
    for (const t of this.tracks) t.clear();
    this.reset('modules changed: capture the reference pose again');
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
    this.hasAlignment = false;
    this.stopConstrained();
    this.flexions = [];
    this.stepText = '';
    this.setState('idle');
    if (had) this.status(reason);
  }

  private chosen(): string[] {
    return this.chosenKeys;
  }

  private onRow(key: string, row: Float32Array, receivedMs: number, clock: readonly number[]): void {
    const ms = Number.isFinite(receivedMs) ? receivedMs : performance.now();
    // (One module may be chosen twice while the user is still choosing.)
    this.chosen().forEach((chosen, k) => {
      if (chosen !== key) return;
      this.tracks[k].push(row, ms / 1000, clock);
      this.oldestRowMs = Math.min(this.oldestRowMs, ms);
    });
  }

  private setState(state: LiveLimbState): void {
    this.state = state;
    this.render();
    setHook('limbLive', state);
  }

  // ---- reference pose -----------------------------------------------------------------------

  private startReference(): void {
    const chosen = this.chosen();
    if (chosen.some((c) => !c) || new Set(chosen).size !== 3) {
      this.status('choose three different live modules, one per segment (connect them in the Live tab)', true);
      return;
    }
    const o = this.options();
    const pose = o.limb === 'upper' ? 'stand with the arm hanging, palm forward' : 'stand upright, foot flat';
    this.captureStartedS = this.captureFromS = nowS();
    this.flexions = [];
    this.stepText = `Reference pose: ${pose}, facing ${o.facingDeg}° from east, and hold still for ${REFERENCE_S} s…`;
    this.setState('capturing');
  }

  /** While capturing: once every module has REFERENCE_S of samples since the window opened,
   * align if they were all still, else open the window again. */
  private checkReference(): void {
    const from = this.captureFromS;
    const to = from + REFERENCE_S;
    if (this.tracks.some((t) => t.latestS < to)) {
      if (nowS() - this.captureStartedS > REFERENCE_TIMEOUT_S) this.failReference();
      return;
    }
    const moving = this.tracks.map((t) => t.rmsRateRadS(from, to)).findIndex((r) => !(r < STILL_RAD_S));
    if (moving >= 0) {
      this.setStep(`${this.segmentName(moving)} moved (or sent nothing): hold still…`);
      this.captureFromS = nowS();
      if (nowS() - this.captureStartedS > REFERENCE_TIMEOUT_S) this.failReference();
      return;
    }
    this.reference = [from, to];
    this.referenceTracks = this.tracks.map((t) => t.window(from, to)) as Tracks;
    void this.align('Aligned from the reference pose. Move the limb.', [], this.referenceTracks);
  }

  private failReference(): void {
    const silent = this.tracks.findIndex((t) => !t.length);
    this.setState('idle');
    this.status(
      silent >= 0
        ? `no samples from the ${this.segmentName(silent)} module: is it streaming?`
        : `the modules did not stay still for ${REFERENCE_S} s: try again`,
      true,
    );
    this.setStep('');
  }

  private segmentName(k: number): string {
    return this.segmentNames[k];
  }

  // ---- refinement ---------------------------------------------------------------------------

  private startRefinement(): void {
    this.flexions = [];
    this.flexionFromS = nowS();
    this.setState('refining');
    this.promptFlexion();
  }

  private promptFlexion(): void {
    const joints = this.joints;
    const k = this.flexions.length;
    const still = k === 0 ? 'trunk' : `${joints[k - 1]} and above`;
    this.setStep(`Flex the ${joints[k]} alone a few times (${still} still), then press Next (${k + 1} of 3).`);
  }

  private nextFlexion(): void {
    const to = nowS();
    this.flexions.push([this.flexionFromS, to]);
    this.flexionFromS = to;
    if (this.flexions.length < 3) {
      this.promptFlexion();
      return;
    }
    const first = this.flexions[0][0];
    const tracks = this.referenceTracks!.map((r, k) => joinWindows(r, this.tracks[k].window(first, to))) as Tracks;
    void this.align('Aligned from the reference pose and one flexion per joint. Move the limb.', this.flexions, tracks);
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
      this.joints = alignment.jointNames;
      this.alignedFlexions = flexions;
      this.alignedWith = settingsKey(options);
      this.alignedTracks = tracks;
      this.stopConstrained();
      this.constrainAtS = nowS() + CONSTRAIN_AFTER_S;
      this.on.aligned(alignment);
      this.setState('aligned');
    } catch (e) {
      this.flexions = [];
      this.stepText = '';
      this.status(`could not align: ${(e as Error).message}${wasAligned ? ' (the previous alignment is kept)' : ''}`, true);
      this.setState(wasAligned ? 'aligned' : 'idle');
    }
  }

  // ---- frames -------------------------------------------------------------------------------

  private loop(): void {
    if (!this.active) return;
    requestAnimationFrame(() => {
      this.frame++;
      if (this.frame % 30 === 0) this.renderModules();
      if (this.state === 'capturing') this.checkReference();
      if (this.state === 'aligned' || this.state === 'refining') {
        this.checkSilent();
        if (this.state === 'aligned') this.startConstrained();
        this.drawPose();
      }
      this.updateGait();
      this.loop();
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
    const latest = this.tracks.map((t) => t.latestQuat());
    if (!jobs || latest.some((q) => !q)) return;
    const quats = new Float32Array(12);
    latest.forEach((q, k) => {
      quats.set(q!, 4 * k);
    });
    // The pose is as of the newest sample (a silent module's last orientation is held).
    const tS = Math.max(...this.tracks.map((t) => t.latestS));
    const rowMs = this.oldestRowMs;
    this.oldestRowMs = Infinity;
    let pose: LiveLimbPose;
    const t0 = performance.now();
    try {
      pose = jobs.heading.started ? jobs.heading.pose(tS, quats, this.latestGyrs()) : jobs.pose(quats);
    } catch (e) {
      this.status(`live limb: ${(e as Error).message}`, true);
      return;
    }
    this.poseMs.push(performance.now() - t0);
    this.on.pose(pose, tS);
    this.posesDrawn++;
    if (Number.isFinite(rowMs)) this.latenciesMs.push(performance.now() - rowMs);
    for (const list of [this.latenciesMs, this.poseMs]) if (list.length > 2000) list.splice(0, 1000);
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

  private latestGyrs(): Float32Array {
    const g = new Float32Array(9);
    this.tracks.forEach((t, k) => {
      const v = t.latestGyr();
      if (v) g.set(v, 3 * k);
    });
    return g;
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
