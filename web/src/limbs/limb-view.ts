// The Limbs tab: three modules of a session on arm, forearm and hand (or thigh, shank and foot),
// aligned from a static reference pose; the limb as coloured segments (3D and the sagittal side
// view of the paper's Figs. 7/8) with a trail, the nine joint angles, and — from a foot module —
// the gait table and the foot's frames along the walk (Fig. 9). Analysis runs in its own worker
// (limb-worker.ts → limb-jobs.ts, live-limb-jobs.ts). The source is either a recorded session
// (files, analysed whole, with a player) or three live modules of the Live tab (live-limb.ts:
// aligned from a reference pose, drawn at every frame). A recorded session goes through the
// guided steps (limb-steps.ts): modules on segments (chosen by name), the still pose and the
// flexions found automatically and shown on the session's timeline (session-timeline.ts), where
// dragging sets them. With no files the tab opens a bundled, simulated demo (limb-demo.ts).
import { html, nothing, render } from 'lit-html';
import * as THREE from 'three';
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import type { LiveFeed } from '../live/live-feed';
import { byId } from '../shared/dom';
import { download } from '../shared/download';
import { followWidth, plotWidth } from '../shared/plot-width';
import type { Tab } from '../shared/tab';
import { setHook } from '../shared/test-hooks';
import { WorkerClient } from '../shared/worker-client';
import { FootFramesView, FRAME_STEP_S } from './foot-frames-view';
import { type DemoId, demoFiles, LIMB_DEMOS } from './limb-demo';
import { jointNames as limbJointNames } from './limb-jobs';
import type { GaitData, LimbOptions, LimbProtocol, LimbResult, LiveLimbAlignment, LiveLimbPose } from './limb-messages';
import { LimbScene, TRAIL_S } from './limb-scene';
import { limbSteps, liveLimbSteps, renderSteps } from './limb-steps';
import { LiveLimb } from './live-limb';
import { segmentsPanel } from './segments-panel';
import { SessionTimeline, type WindowTarget } from './session-timeline';

/** The live angle plot shows this many seconds. */
const LIVE_PLOT_S = 10;
const LIVE_PLOT_EVERY_MS = 100;

/** The nine joint angles: a hue per joint (its segment's), three shades for its three angles.
 * Flexion is the strongest shade. */
const ANGLE_COLOURS = ['#ff7f0e', '#ffbb78', '#c76000', '#9467bd', '#c5b0d5', '#5e3c99', '#8c564b', '#c49c94', '#543005'];
/** Stance (heel strike → toe off) on the joint-angle plot. */
const STANCE_FILL = 'rgba(31, 119, 180, 0.10)';

/** The tab's frame in index.html (#limbs-view). */
function frame() {
  const input = (id: string) => byId(id, HTMLInputElement);
  return {
    source: byId('limb-source', HTMLSelectElement),
    demo: byId('limb-demo', HTMLSelectElement),
    refAuto: input('limb-ref-auto'),
    advanced: byId('limb-advanced', HTMLDetailsElement),
    steps: byId('limb-steps'),
    segments: byId('limb-segments'),
    timeline: byId('limb-timeline'),
    limb: byId('limb-kind', HTMLSelectElement),
    side: byId('limb-side', HTMLSelectElement),
    height: input('limb-height'),
    lengths: input('limb-lengths'),
    facing: input('limb-facing'),
    refFrom: input('limb-ref-from'),
    refTo: input('limb-ref-to'),
    flexions: input('limb-flexions'),
    flexionsAuto: input('limb-flexions-auto'),
    modules: input('limb-modules'),
    heading: byId('limb-heading', HTMLSelectElement),
    headingReport: byId('limb-heading-report'),
    gaitSegment: byId('limb-gait-segment', HTMLSelectElement),
    open: input('limb-open'),
    analyse: byId('limb-analyse', HTMLButtonElement),
    bvh: byId('limb-bvh', HTMLButtonElement),
    sto: byId('limb-sto', HTMLButtonElement),
    anglesCsv: byId('limb-angles-csv', HTMLButtonElement),
    eventsCsv: byId('limb-events-csv', HTMLButtonElement),
    orbit: byId('limb-orbit'),
    sideView: byId('limb-side-view'),
    livePanel: byId('limb-live'),
    status: byId('limb-status'),
    readout: byId('limb-readout'),
    play: byId('limb-play', HTMLButtonElement),
    slider: input('limb-time'),
    time: byId('limb-time-label'),
    plot: byId('limb-plot'),
    feet: byId('limb-feet'),
    table: byId('limb-gait-table'),
  };
}

export class LimbView implements Tab {
  private readonly el = frame();
  private readonly worker = new WorkerClient<LimbProtocol>(
    'limbs worker',
    () => new Worker(new URL('./limb-worker.ts', import.meta.url), { type: 'module' }),
  );
  private files: File[] = [];
  private result?: LimbResult;
  private scene?: LimbScene;
  private feet?: FootFramesView;
  private plot?: uPlot;
  private sample = 0;
  private playing = false;
  /** The live limb (when the page has a live view); read by `npm run bench:live`. */
  liveLimb?: LiveLimb;
  private live?: LiveSeries;
  private shown = false;
  private timeline?: SessionTimeline;
  /** The demo open (undefined: the user's files, or nothing yet). */
  private demo?: DemoId;
  /** Files set and not analysed yet (analysed when the tab is shown). */
  private pending = false;
  private busy = false;
  /** Analyses asked for (the latest one's result is shown). */
  private analyses = 0;

  constructor(private readonly feed?: LiveFeed) {
    this.connect();
    followWidth(this.el.plot, () => [this.plot]);
  }

  /** The files of the session open in the Recordings view (analysed when the tab is shown). */
  setFiles(files: File[]): void {
    // A demo's heading source was chosen for the simulation: the user's files get the default.
    if (this.demo) this.el.heading.value = 'joints';
    this.files = files;
    this.result = undefined;
    this.demo = undefined;
    this.pending = files.length > 0;
    const own = this.el.demo.options[this.el.demo.options.length - 1];
    own.disabled = false;
    own.textContent = `your files (${files.length})`;
    this.el.demo.value = 'files';
    setHook('limbDemo', undefined);
    this.status(`${files.length} file${files.length === 1 ? '' : 's'}: ${files.map((f) => f.name).join(', ')}`);
    this.showSteps();
    if (this.shown && !this.isLive()) void this.analyse();
  }

  show(): void {
    this.shown = true;
    this.ensureViews();
    this.liveLimb?.setActive(this.isLive());
    if (this.isLive()) return;
    // A first visit with nothing opened shows the demo; files opened elsewhere are analysed.
    if (!this.files.length && !this.demo) void this.openDemo('upper');
    else if (this.pending) void this.analyse();
  }

  /** Open a bundled (simulated) demo session and analyse it. */
  async openDemo(id: DemoId): Promise<void> {
    const demo = LIMB_DEMOS[id];
    this.demo = id;
    this.el.demo.value = id;
    this.el.limb.value = demo.limb;
    this.el.facing.value = String(demo.facingDeg);
    this.el.heading.value = demo.heading ?? 'joints';
    this.el.modules.value = '1,2,3';
    this.status(`opening the ${demo.label}…`);
    try {
      this.files = await demoFiles(id);
    } catch (e) {
      return this.status((e as Error).message, true);
    }
    // Another demo or files were chosen meanwhile, or live modules (analysed when back).
    if (this.demo !== id || this.isLive()) return;
    setHook('limbDemo', id);
    await this.analyse();
    if (this.demo === id && this.result?.limb && !this.playing && !this.isLive()) this.togglePlay();
  }

  /** The 3D views, made once the tab is shown (three.js needs sized containers). */
  private ensureViews(): void {
    this.scene ??= new LimbScene(this.el.orbit, this.el.sideView);
    this.feet ??= new FootFramesView(this.el.feet);
    this.timeline ??= new SessionTimeline(this.el.timeline, (target, w) => this.windowDragged(target, w));
    this.scene.render();
  }

  /** A window dragged on the timeline: typed in (its "find" unticked) and analysed again. */
  private windowDragged(target: WindowTarget, [from, to]: [number, number]): void {
    if (this.isLive()) {
      this.liveLimb?.setWindow(target, [from, to]);
      return;
    }
    const el = this.el;
    if (target === 'still') {
      el.refAuto.checked = false;
      el.refFrom.value = from.toFixed(2);
      el.refTo.value = to.toFixed(2);
    } else {
      const windows = this.result?.flexionWindowsS?.map((w) => [...w] as [number, number]) ?? [];
      while (windows.length < 3) windows.push([0, 0]);
      windows[target] = [from, to];
      el.flexionsAuto.checked = false;
      el.flexions.disabled = false;
      el.flexions.value = windows.map(([a, b]) => `${a.toFixed(2)}-${b.toFixed(2)}`).join(',');
    }
    void this.analyse();
  }

  private segmentNames(): string[] {
    return this.el.limb.value === 'upper' ? ['arm', 'forearm', 'hand'] : ['thigh', 'shank', 'foot'];
  }

  /** The step bar and the modules-on-segments panel for the result in force. */
  private showSteps(): void {
    const o = this.options();
    const names = this.result?.moduleNames ?? this.files.map((f) => f.name);
    renderSteps(limbSteps(o, this.segmentNames(), limbJointNames(o.limb), this.result, this.busy), this.el.steps);
    render(
      segmentsPanel(o.limb, o.side, this.segmentNames(), names, o.modules, (k, m) => this.moduleChosen(k, m)),
      this.el.segments,
    );
  }

  /** Module `m` (session index) chosen for segment `k`: the other segments keep theirs (one that
   * had `m` takes `k`'s old one). */
  private moduleChosen(k: number, m: number): void {
    const modules = this.options().modules;
    const other = modules.indexOf(m);
    if (other >= 0 && other !== k) modules[other] = modules[k];
    modules[k] = m;
    this.el.modules.value = modules.map((x) => x + 1).join(',');
    void this.analyse();
  }

  /** The tab is hidden: stop following the live modules. */
  hide(): void {
    this.shown = false;
    this.liveLimb?.setActive(false);
  }

  private isLive(): boolean {
    return this.el.source.value === 'live';
  }

  /** Recordings or live modules: each shows its own controls; the views are shared. */
  private sourceChanged(): void {
    const live = this.isLive();
    for (const el of byId('limbs-view').querySelectorAll<HTMLElement>('[data-source]'))
      el.hidden = el.dataset.source !== (live ? 'live' : 'recording');
    this.setPlaying(false);
    this.clearViews();
    if (live) {
      this.status(
        'Live: a module on each segment (the first three streaming are chosen); the still pose and each joint’s flexion are then found by themselves.',
      );
      setHook('limbs', 'live');
    } else {
      setHook('limbs', undefined);
      if (this.files.length) void this.analyse();
      else void this.openDemo('upper');
    }
    this.liveLimb?.setActive(live && this.shown);
  }

  /** The limb, side, height or facing changed: the live limb is aligned again with them. */
  private limbChanged(): void {
    if (this.isLive()) this.liveLimb?.settingsChanged();
    else if (this.files.length) void this.analyse();
    else this.showSteps();
  }

  private clearViews(): void {
    this.result = undefined;
    this.live = undefined;
    this.showPlot(undefined);
    this.timeline?.show(undefined, [], [], [], {});
    render(nothing, this.el.readout);
    this.showGait(undefined);
  }

  private status(text: string, error = false): void {
    this.el.status.textContent = text;
    this.el.status.className = error ? 'error' : '';
  }

  /** The frame's controls. */
  private connect(): void {
    const el = this.el;
    el.source.onchange = () => this.sourceChanged();
    for (const input of [el.limb, el.side, el.height, el.lengths, el.facing]) input.addEventListener('change', () => this.limbChanged());
    el.flexionsAuto.onchange = () => (el.flexions.disabled = el.flexionsAuto.checked);
    el.refAuto.onchange = () => (el.refFrom.disabled = el.refTo.disabled = el.refAuto.checked);
    el.refFrom.disabled = el.refTo.disabled = el.refAuto.checked;
    el.flexions.disabled = el.flexionsAuto.checked;
    el.demo.onchange = () => {
      if (el.demo.value !== 'files') void this.openDemo(el.demo.value as DemoId);
    };
    // The advanced settings close when the pointer goes elsewhere (they cover the views).
    document.addEventListener('pointerdown', (e) => {
      if (el.advanced.open && !el.advanced.contains(e.target as Node)) el.advanced.open = false;
    });
    el.open.onchange = () => this.setFiles(Array.from(el.open.files ?? []));
    el.analyse.onclick = () => this.analyse();
    el.bvh.onclick = () => this.download(this.result?.bvh, 'limb.bvh');
    el.sto.onclick = () => this.download(this.result?.sto, 'limb-orientations.sto');
    el.anglesCsv.onclick = () => this.download(this.result?.anglesCsv, 'joint-angles.csv');
    el.eventsCsv.onclick = () => this.download(this.result?.eventsCsv, 'gait-events.csv');
    el.play.onclick = () => this.togglePlay();
    el.slider.oninput = () => this.showSample(Number(el.slider.value));
    if (this.feed) {
      this.liveLimb = new LiveLimb(el.livePanel, this.feed, this.worker, () => this.options(), {
        status: (text, error) => this.status(text, error),
        aligned: (a) => this.liveAligned(a),
        pose: (p, tS) => this.livePose(p, tS),
        steps: (state) => {
          if (this.isLive()) renderSteps(liveLimbSteps(this.options(), state), this.el.steps);
        },
        timeline: (t) => {
          if (!this.isLive()) return;
          this.ensureViews();
          this.timeline?.showLive(t, this.segmentNames(), limbJointNames(this.el.limb.value as LimbOptions['limb']));
        },
        gait: (g, error) => {
          // While the walk is just starting the analysis says why it has nothing yet.
          this.showGait(g);
          if (error) render(html`<p class="muted" id="limb-live-gait-note">gait of the live foot module: ${error}</p>`, this.el.table);
        },
      });
    } else {
      el.source.closest('label')!.hidden = true;
    }
  }

  private options(): LimbOptions {
    const el = this.el;
    const modules = el.modules.value.split(',').map((s) => Number(s.trim()) - 1);
    return {
      limb: el.limb.value as LimbOptions['limb'],
      side: el.side.value as LimbOptions['side'],
      heightM: Number(el.height.value),
      lengthsM: this.lengths(el.lengths.value),
      facingDeg: Number(el.facing.value),
      referenceFromS: Number(el.refFrom.value),
      referenceToS: Number(el.refTo.value),
      referenceAuto: el.refAuto.checked,
      modules: [modules[0] ?? 0, modules[1] ?? 1, modules[2] ?? 2],
      flexionsS: el.flexionsAuto.checked
        ? 'auto'
        : el.flexions.value
            .split(',')
            .map((w) => w.trim())
            .filter(Boolean)
            .map((w) => w.split('-').map(Number) as [number, number]),
      gaitSegment: el.gaitSegment.value as LimbOptions['gaitSegment'],
      heading: el.heading.value as LimbOptions['heading'],
    };
  }

  /** The lengths in force, as the lengths field's placeholder (what an empty field means). */
  private showLengths(lengthsM: number[]): void {
    this.el.lengths.placeholder = lengthsM.map((m) => (100 * m).toFixed(1)).join(', ');
  }

  /** "33, 26, 19" (cm) → metres; empty → undefined (from the height). Not three positive
   * numbers: the worker reports it (setLengthsM refuses them). */
  private lengths(text: string): [number, number, number] | undefined {
    if (!text.trim()) return undefined;
    const cm = text
      .split(/[,;\s]+/)
      .filter(Boolean)
      .map(Number);
    return [cm[0], cm[1], cm[2]].map((x) => (Number.isFinite(x) ? x / 100 : NaN)) as [number, number, number];
  }

  async analyse(): Promise<void> {
    if (!this.files.length) return this.status('no files: open the session’s module logs first', true);
    this.ensureViews();
    this.pending = false;
    this.busy = true;
    this.setPlaying(false);
    setHook('limbs', 'analysing');
    this.status(this.demo ? `analysing the ${LIMB_DEMOS[this.demo].label}…` : 'analysing…');
    this.showSteps();
    // Only the latest analysis is shown (the settings or the files changed meanwhile).
    const id = ++this.analyses;
    try {
      const result = await this.worker.request('analyse', { files: this.files, options: this.options() });
      // (Live modules chosen meanwhile: the views are theirs; the session is analysed again when
      // the source is back to recordings.)
      if (id !== this.analyses || this.isLive()) return;
      this.result = result;
    } catch (e) {
      if (id !== this.analyses) return;
      setHook('limbs', 'error');
      return this.status((e as Error).message, true);
    } finally {
      if (id === this.analyses) {
        this.busy = false;
        this.showSteps();
      }
    }
    const r = this.result;
    const el = this.el;
    const notes = [this.demo ? LIMB_DEMOS[this.demo].label : `modules: ${r.moduleNames.map((n, i) => `${i + 1} ${n}`).join(', ')}`];
    if (r.limbError) notes.push(`limb: ${r.limbError}`);
    if (r.referenceWindowS) {
      const [a, b] = r.referenceWindowS;
      if (el.refAuto.checked) {
        [el.refFrom.value, el.refTo.value] = [a.toFixed(2), b.toFixed(2)];
        notes.push(`still pose found at ${a.toFixed(1)}–${b.toFixed(1)} s`);
      }
      setHook('limbStillS', `${a.toFixed(2)}:${b.toFixed(2)}`);
    }
    if (r.flexionWindowsS && el.flexionsAuto.checked) {
      const text = r.flexionWindowsS.map(([a, b]) => `${a.toFixed(1)}-${b.toFixed(1)}`).join(',');
      el.flexions.value = text;
      notes.push(`flexions found at ${text.replace(/,/g, ', ')} s`);
    }
    setHook('limbFlexionsS', r.flexionWindowsS?.map(([a, b]) => `${a.toFixed(2)}-${b.toFixed(2)}`).join(','));
    if (r.axisQuality)
      notes.push(`flexion axes explain ${r.axisQuality.map((q) => `${(100 * q).toFixed(0)} %`).join(', ')} of the rotation`);
    if (r.gaitError) notes.push(`gait: ${r.gaitError}`);
    this.status(notes.join(' · '), Boolean(r.limbError));
    this.showHeading(r.heading);
    const o = this.options();
    this.timeline?.show(r, o.modules, this.segmentNames(), limbJointNames(o.limb), {
      stillS: r.moduleNames.length >= 3 ? r.referenceWindowS : undefined,
      flexionsS: r.flexionWindowsS,
    });
    try {
      this.showLimb();
      this.showGait(r.gait);
    } catch (e) {
      setHook('limbs', 'error');
      return this.status(`could not show the result: ${(e as Error).message}`, true);
    }
    setHook('limbs', r.limb ? 'limb' : r.gait ? 'gait' : 'none');
  }

  private setPlaying(playing: boolean): void {
    this.playing = playing;
    this.el.play.textContent = playing ? 'Pause' : 'Play';
  }

  private togglePlay(): void {
    this.setPlaying(!this.playing);
    if (this.playing) this.tick(performance.now());
  }

  /** Per joint where its heading comes from, per module how disturbed its field was (share of
   * the time its filter did not use the magnetometer; the turn the constraint applied), and the
   * warnings of joints whose angles cannot be trusted. */
  private showHeading(h: LimbResult['heading']): void {
    if (!h) {
      render(nothing, this.el.headingReport);
      return;
    }
    const pct = (x: number) => `${(100 * x).toFixed(0)} %`;
    render(
      html`<table class="heading-table">
          <thead><tr><th>joint</th><th>heading from</th><th>axis</th></tr></thead>
          <tbody>${h.joints.map(
            (j) =>
              html`<tr class=${j.trusted ? '' : 'error'}><td>${j.joint}</td><td>${j.heading_source}${j.trusted ? '' : ' (not trusted)'}</td><td>${j.axis_share === null ? '–' : pct(j.axis_share)}</td></tr>`,
          )}</tbody>
        </table>
        <table class="heading-table">
          <thead><tr><th>module</th><th>magnetometer</th><th>field disturbed</th><th>constraint turn RMS °</th></tr></thead>
          <tbody>${h.modules.map(
            (m) =>
              html`<tr><td>${m.segment.replace(/_/g, ' ')}</td><td>${m.magnetometer ? 'yes' : 'no'}</td><td>${m.magnetometer ? pct(m.mag_disturbed_share) : '–'}</td><td>${m.heading_correction_rms_deg === null ? '–' : m.heading_correction_rms_deg.toFixed(1)}</td></tr>`,
          )}</tbody>
        </table>
        ${h.warnings.map((w) => html`<p class="error limb-warning">${w}</p>`)}`,
      this.el.headingReport,
    );
  }

  private showLimb(): void {
    const limb = this.result?.limb;
    this.showPlot(undefined);
    if (!limb || !this.scene) return;
    const n = limb.tS.length;
    this.showLengths(limb.lengthsM);
    this.el.slider.max = String(n - 1);
    const root = new THREE.Vector3(limb.positionsM[0], limb.positionsM[1], limb.positionsM[2]);
    const [min, max] = [new THREE.Vector3(Infinity, Infinity, Infinity), new THREE.Vector3(-Infinity, -Infinity, -Infinity)];
    const p = limb.positionsM;
    for (let i = 0; i + 2 < p.length; i += 3) {
      const v = new THREE.Vector3(p[i], p[i + 1], p[i + 2]);
      min.min(v);
      max.max(v);
    }
    this.scene.fit(root, min, max);
    const data: uPlot.AlignedData = [
      Array.from(limb.tS),
      ...limb.angleNames.map((_, k) => Array.from({ length: n }, (_, i) => limb.anglesDeg[9 * i + k])),
    ];
    const stance = this.result?.gait?.report.strides.map((s): [number, number] => [s.heel_strike_s, s.toe_off_s]) ?? [];
    this.showPlot(
      new uPlot(
        angleplotOptions(
          `joint angles, ° (flexion shown; click a name to show the others)${stance.length ? '; stance of the foot shaded' : ''}`,
          plotWidth(this.el.plot),
          limb.angleNames,
          { draw: [(u) => this.drawCursor(u)], drawClear: [(u) => drawStance(u, stance)] },
        ),
        data,
      ),
    );
    // Open in the middle of the reference pose (the filters' first samples are not settled).
    const [from, to] = this.result?.referenceWindowS ?? [this.options().referenceFromS, this.options().referenceToS];
    const mid = 0.5 * (from + to);
    this.showSample(
      Math.max(
        0,
        limb.tS.findIndex((t) => t >= mid),
      ),
    );
  }

  private drawCursor(u: uPlot): void {
    const t = this.result?.limb?.tS[this.sample];
    if (t === undefined) return;
    const x = u.valToPos(t, 'x', true);
    const ctx = u.ctx;
    ctx.save();
    ctx.strokeStyle = '#333';
    ctx.beginPath();
    ctx.moveTo(x, u.bbox.top);
    ctx.lineTo(x, u.bbox.top + u.bbox.height);
    ctx.stroke();
    ctx.restore();
  }

  private showSample(i: number): void {
    const limb = this.result?.limb;
    if (!limb || !this.scene) return;
    this.sample = Math.max(0, Math.min(limb.tS.length - 1, i));
    const p = limb.positionsM;
    const point = (k: number, j: number) => new THREE.Vector3(p[12 * k + 3 * j], p[12 * k + 3 * j + 1], p[12 * k + 3 * j + 2]);
    // Trail: the distal end over the last TRAIL_S seconds.
    const t = limb.tS[this.sample];
    let from = this.sample;
    while (from > 0 && limb.tS[from - 1] > t - TRAIL_S) from--;
    const step = Math.max(1, Math.ceil((this.sample - from + 1) / 1000));
    const trail: number[] = [];
    for (let k = from; k <= this.sample; k += step) trail.push(p[12 * k + 9], p[12 * k + 10], p[12 * k + 11]);
    this.scene.setPose(
      [0, 1, 2, 3].map((j) => point(this.sample, j)),
      new Float32Array(trail),
    );
    this.el.slider.value = String(this.sample);
    this.el.time.textContent = `${t.toFixed(2)} s`;
    this.showReadout(limb.jointNames, limb.angleNames, limb.anglesDeg.subarray(9 * this.sample, 9 * this.sample + 9));
    setHook('limbSample', this.sample);
    this.plot?.redraw(false, false);
  }

  /** The nine angles by joint: "knee flexion 12.3°, adduction …". */
  private showReadout(jointNames: string[], angleNames: string[], a: ArrayLike<number>): void {
    render(
      jointNames.map(
        (j, k) =>
          html`<div><b>${j}</b> ${[0, 1, 2].map((m) => `${angleNames[3 * k + m].replace(`${j}_`, '').replace(/_/g, ' ')} ${a[3 * k + m].toFixed(1)}°`).join(', ')}</div>`,
      ),
      this.el.readout,
    );
  }

  /** The joint angle plot (a uPlot made detached), or none. */
  private showPlot(plot: uPlot | undefined): void {
    this.plot?.destroy();
    this.plot = plot;
    render(plot ? plot.root : nothing, this.el.plot);
  }

  // ---- live ---------------------------------------------------------------------------------

  private liveAligned(a: LiveLimbAlignment): void {
    this.ensureViews();
    this.showLengths(a.lengthsM);
    this.live = new LiveSeries(a, LIVE_PLOT_S);
    this.live.fitted = false;
    const plot = new uPlot(
      angleplotOptions(
        `joint angles, ° (last ${LIVE_PLOT_S} s; flexion shown; click a name to show the others)`,
        plotWidth(this.el.plot),
        a.angleNames,
        {},
      ),
      this.live.data(),
    );
    this.showPlot(plot);
    setHook('limbs', 'live-limb');
  }

  private livePose(pose: LiveLimbPose, tS: number): void {
    const live = this.live;
    if (!live || !this.scene) return;
    const p = pose.positionsM;
    const point = (j: number) => new THREE.Vector3(p[3 * j], p[3 * j + 1], p[3 * j + 2]);
    if (!live.fitted) {
      // The limb can reach anywhere within its length of the root.
      const reach = live.alignment.lengthsM.reduce((x, y) => x + y, 0);
      const r = new THREE.Vector3(reach, reach, reach);
      this.scene.fit(point(0), point(0).sub(r), point(0).add(r));
      live.fitted = true;
    }
    live.push(tS, pose);
    this.scene.setPose([0, 1, 2, 3].map(point), live.trail(tS - TRAIL_S));
    this.showReadout(live.alignment.jointNames, live.alignment.angleNames, pose.anglesDeg);
    const now = performance.now();
    if (now - live.plottedMs > LIVE_PLOT_EVERY_MS) {
      live.plottedMs = now;
      this.plot?.setData(live.data());
    }
    setHook('limbLivePoses', live.poses);
  }

  private tick(last: number): void {
    if (!this.playing || !this.result?.limb || this.isLive()) return;
    requestAnimationFrame((now) => {
      const limb = this.result!.limb!;
      const t = limb.tS[this.sample] + (now - last) / 1000;
      let i = this.sample;
      while (i + 1 < limb.tS.length && limb.tS[i + 1] <= t) i++;
      if (i + 1 >= limb.tS.length) i = 0;
      this.showSample(i);
      this.tick(now);
    });
  }

  private showGait(g: GaitData | undefined): void {
    if (!g || !this.feet) {
      render(nothing, this.el.table);
      this.el.feet.hidden = true;
      this.feet?.show({
        moduleName: '',
        report: { strides: [], sagittal_axis_sensor: [0, 0, 1], activity: { active_time_s: 0, steps: 0, mean_intensity_m_s2: 0 } },
        tS: new Float64Array(),
        pitchDeg: new Float32Array(),
        quatWxyz: new Float32Array(),
        upSensor: [0, 0, 1],
      });
      return;
    }
    this.el.feet.hidden = this.feet.show(g) === 0;
    const f = (v: number | null, d = 2) => (v === null ? '–' : v.toFixed(d));
    const rows = g.report.strides.map(
      (s, k) =>
        html`<tr><td>${k + 1}</td><td>${f(s.heel_strike_s)}</td><td>${f(s.foot_flat_s)}</td><td>${f(s.heel_off_s)}</td><td>${f(s.toe_off_s)}</td><td>${f(s.stride_time_s)}</td><td>${f(s.cadence_steps_min, 1)}</td><td>${f(s.stance_pct, 1)}</td><td>${f(s.swing_pct, 1)}</td><td>${f(s.pitch_heel_strike_deg, 1)}</td><td>${f(s.pitch_toe_off_deg, 1)}</td><td>${f(s.stride_length_m ?? null)}</td><td>${f(s.speed_m_s ?? null)}</td><td>${s.turn ? 'turn' : ''}</td></tr>`,
    );
    const a = g.report.activity;
    // A shank has no flat phase (those columns are empty) and its angle is its inclination.
    const shank = g.report.segment === 'shank';
    const angle = shank ? 'inclination' : 'pitch';
    const b = this.result?.bilateral;
    // JSON carries a figure that could not be computed (no alternating steps) as null.
    const n = (v: number | null, d: number) => (v === null || !Number.isFinite(v) ? '–' : v.toFixed(d));
    const both = b
      ? html`<p id="limb-bilateral">both feet: ${b.steps.length} steps; step time left ${n(b.mean_step_time_s.left, 2)} s, right ${n(b.mean_step_time_s.right, 2)} s (asymmetry ${n(b.step_time_asymmetry_pct, 1)} %); double support ${n(b.double_support_pct.left, 1)} % / ${n(b.double_support_pct.right, 1)} % of the left / right strides${this.result?.rightGait ? `; right foot: ${this.result.rightGait.report.strides.length} strides` : ''}</p>`
      : nothing;
    // Never silently empty: no strides → the reason; an ambiguous direction and gaps in the
    // time stamps are said too.
    const r = g.report;
    const notes = [
      r.strides.length === 0 ? `no strides: ${r.reason ?? 'none found'}` : '',
      r.swing_direction?.ambiguous ? (r.swing_direction.reason ?? 'the swing direction is ambiguous') : '',
      ...(r.warnings ?? []),
      r.time_gaps && r.time_gaps.count > 0
        ? `${r.time_gaps.count} gap(s) in the time stamps (longest ${(1000 * r.time_gaps.longest_s).toFixed(0)} ms)${r.time_gaps.strides_dropped ? `, ${r.time_gaps.strides_dropped} stride(s) across a gap too long to bridge dropped` : ''}`
        : '',
    ].filter(Boolean);
    const warning = notes.length ? html`<p id="limb-gait-note" class="warning">${notes.join('; ')}</p>` : nothing;
    render(
      html`${warning}${both}<p class="muted">${g.moduleName}${shank ? ' (shank)' : r.placement && r.placement !== 'foot' ? ` (${r.placement.replace('_', ' ')})` : ''}: ${g.report.strides.length} strides; active ${a.active_time_s.toFixed(0)} s, ${a.steps} steps, mean intensity ${a.mean_intensity_m_s2.toFixed(2)} m/s²; ${shank ? 'the shank’s' : 'the foot’s'} frames above every ${FRAME_STEP_S * 1000} ms from the first heel strike, seen from the side (walking to the right): forward <b class="axis-x">x</b>, left <b class="axis-y">y</b>, up <b class="axis-z">z</b></p><table class="gait-table"><thead><tr><th>#</th><th>heel strike s</th><th>foot flat s</th><th>heel off s</th><th>toe off s</th><th>stride s</th><th>cadence /min</th><th>stance %</th><th>swing %</th><th>${angle} HS °</th><th>${angle} TO °</th><th>stride m</th><th>speed m/s</th><th></th></tr></thead><tbody>${rows}</tbody></table>`,
      this.el.table,
    );
  }

  private download(text: string | undefined, name: string): void {
    if (!text) {
      this.status(`nothing to export as ${name} yet`, true);
      return;
    }
    download(new Blob([text], { type: 'text/plain' }), name);
  }
}

/** The live limb's recent poses: angles for the plot, the distal end for the trail. */
class LiveSeries {
  fitted = false;
  plottedMs = 0;
  poses = 0;
  private readonly t: number[] = [];
  private readonly angles: number[][];
  private readonly end: number[] = [];

  constructor(
    readonly alignment: LiveLimbAlignment,
    private readonly keepS: number,
  ) {
    this.angles = alignment.angleNames.map(() => []);
  }

  push(tS: number, pose: LiveLimbPose): void {
    if (this.t.length && tS <= this.t[this.t.length - 1]) return; // no newer sample this frame
    this.poses++;
    this.t.push(tS);
    this.angles.forEach((a, k) => {
      a.push(pose.anglesDeg[k]);
    });
    this.end.push(pose.positionsM[9], pose.positionsM[10], pose.positionsM[11]);
    let drop = 0;
    while (drop < this.t.length && this.t[drop] < tS - this.keepS) drop++;
    if (drop) {
      this.t.splice(0, drop);
      for (const a of this.angles) a.splice(0, drop);
      this.end.splice(0, 3 * drop);
    }
  }

  /** The distal end since `fromS`, 3 per point. */
  trail(fromS: number): Float32Array {
    let k = 0;
    while (k < this.t.length && this.t[k] < fromS) k++;
    return Float32Array.from(this.end.slice(3 * k));
  }

  /** uPlot data: time relative to the newest pose (s, ≤ 0), then the nine angles. */
  data(): uPlot.AlignedData {
    const last = this.t.length ? this.t[this.t.length - 1] : 0;
    return [this.t.map((t) => t - last), ...this.angles] as uPlot.AlignedData;
  }
}

/** The joint-angle plot: a legend naming every angle (click to show or hide; flexion shown at
 * first), time in s and angles in ° on labelled axes. */
function angleplotOptions(title: string, width: number, angleNames: string[], hooks: uPlot.Hooks.Arrays): uPlot.Options {
  return {
    title,
    width,
    height: 200,
    legend: { show: true, live: true },
    scales: { x: { time: false } },
    axes: [
      { size: 30, label: 't, s', labelSize: 14 },
      { size: 48, label: 'angle, °', labelSize: 14 },
    ],
    series: [
      { label: 't, s' },
      ...angleNames.map((label, k) => ({ label: `${label.replace(/_/g, ' ')}, °`, stroke: ANGLE_COLOURS[k], width: 1, show: k % 3 === 0 })),
    ],
    hooks,
  };
}

/** The foot's stance phases (heel strike → toe off, s) as bands behind the angles. */
function drawStance(u: uPlot, stanceS: [number, number][]): void {
  const { top, height } = u.bbox;
  u.ctx.save();
  u.ctx.fillStyle = STANCE_FILL;
  for (const [a, b] of stanceS) {
    const x0 = u.valToPos(a, 'x', true);
    u.ctx.fillRect(x0, top, u.valToPos(b, 'x', true) - x0, height);
  }
  u.ctx.restore();
}
