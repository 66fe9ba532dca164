// The Calibrate tab: the calibration wizard. Five steps, one file each — the gyroscope at rest
// (gyro-step.ts), the accelerometer's still poses and the gyroscope's turns between them
// (accel-step.ts), the magnetometer turned
// through all directions (mag-step.ts), a review (review-step.ts, its verdict review-verdict.ts),
// and the coefficients sent to the module, read back, compared and saved to its flash
// (send-step.ts, send-and-verify.ts). Fits run in the calibration worker (wasm-fusion); this class
// starts a calibration (from the connected module, a recorded log, a file, or the history),
// feeds the module's raw counts to the step shown, moves between steps and draws the panel.

import { html, nothing, render } from 'lit-html';
import { LiveRow } from '../live/live-messages';
import { ask, type ModuleChannel } from '../live/module-channel';
import { byId } from '../shared/dom';
import { download } from '../shared/download';
import type { Tab } from '../shared/tab';
import { setHook } from '../shared/test-hooks';
import { WorkerClient } from '../shared/worker-client';
import { AccelStep } from './accel-step';
import { CalibrationHistory, type HistoryEntry } from './calibration-history';
import type { BlockResult, CalibrationProtocol } from './calibration-messages';
import { blockOfMessage, countScales, IDENTITY_BLOCK } from './device-block';
import { GyroStep } from './gyro-step';
import { MagStep } from './mag-step';
import { ReviewStep } from './review-step';
import { sendAndVerify } from './send-and-verify';
import { SendStep } from './send-step';
import { STEPS, type StepHost, type StepId, WizardSession, type WizardStep } from './wizard-step';

const TICK_MS = 250;
/** A calibration file is about 2 kB; a larger one is refused before it is read (it would be read
 * whole, on this thread). */
const MAX_CALIBRATION_JSON_BYTES = 1 << 20;

/** The tab's frame in index.html (#calibration-view). */
function frame() {
  return {
    module: byId('cal-module'),
    start: byId('cal-start', HTMLButtonElement),
    logInput: byId('cal-log', HTMLInputElement),
    importInput: byId('cal-import', HTMLInputElement),
    steps: byId('cal-steps'),
    board: byId('cal-board'),
    cloud: byId('cal-cloud'),
    panel: byId('cal-panel'),
    history: byId('cal-history'),
  };
}

/** The step before any calibration started. */
const IDLE: WizardStep = {
  id: 'idle',
  view: () =>
    html`<p>The wizard measures the gyroscope offset, calibrates the accelerometer from at least 12 still poses in any orientation (and the gyroscope's sensitivity from the turns between them) and the magnetometer from turns in all directions, then stores the result on the module.</p>`,
};

export class CalibrationWizard implements Tab, StepHost {
  private readonly el = frame();
  readonly worker = new WorkerClient<CalibrationProtocol>(
    'calibration worker',
    () => new Worker(new URL('./calibration-worker.ts', import.meta.url), { type: 'module' }),
  );
  private readonly history = new CalibrationHistory();
  session = new WizardSession();
  note = '';
  private channel?: ModuleChannel;
  private stopListening?: () => void;
  private readonly gyro = new GyroStep(this);
  private readonly accel = new AccelStep(this, this.el.board);
  private readonly mag = new MagStep(this, this.el.cloud);
  private readonly review = new ReviewStep(this);
  private readonly sending = new SendStep(this);
  private readonly steps: Record<StepId, WizardStep> = {
    idle: IDLE,
    gyro: this.gyro,
    accel: this.accel,
    mag: this.mag,
    review: this.review,
    send: this.sending,
  };
  private step: WizardStep = IDLE;
  private timer?: ReturnType<typeof setInterval>;
  private busy = false;
  /** The history entry of the calibration under review. */
  private entry?: HistoryEntry;

  constructor(
    /** The connected module (the live view's selection), if any. */
    private readonly module: () => ModuleChannel | undefined,
  ) {
    const el = this.el;
    el.start.onclick = () => this.start();
    el.logInput.onchange = () => {
      const file = el.logInput.files?.[0];
      el.logInput.value = '';
      if (file) this.fromLog(file);
    };
    el.importInput.onchange = () => {
      const file = el.importInput.files?.[0];
      el.importInput.value = '';
      if (file) this.importJson(file);
    };
    el.panel.onclick = (e) => {
      const action = (e.target as HTMLElement).closest<HTMLElement>('[data-action]')?.dataset.action;
      if (action) this.act(action);
    };
    el.history.onclick = (e) => {
      const b = (e.target as HTMLElement).closest<HTMLElement>('[data-history]');
      if (b) this.fromHistory(Number(b.dataset.history), b.dataset.action === 'download');
    };
    this.render();
  }

  /** The tab is shown: which module would be calibrated. */
  show(): void {
    const m = this.module();
    this.el.module.textContent = m
      ? `Module: ${m.label}, node ${m.nodeId}, serial ${String(m.info.serial)}`
      : 'No module connected: connect one in the Live tab (or calibrate from a recorded log, or import a calibration file).';
    this.el.start.disabled = !m;
    if (m) this.renderHistory(String(m.info.serial));
  }

  /** Hidden: a calibration under way goes on (the module keeps streaming). */
  hide(): void {}

  connected(): boolean {
    return this.module() !== undefined;
  }

  // ---- starting points -------------------------------------------------------------------

  private async start(): Promise<void> {
    const channel = this.module();
    if (!channel) return this.show();
    this.reset();
    this.attach(channel);
    this.session.origin = 'wizard';
    this.note = 'Reading the calibration in force…';
    this.go('gyro');
    try {
      this.session.current = blockOfMessage(await ask(channel, { kind: 'command', name: 'cal_get' }, 'calibration'));
      this.note = '';
    } catch (err) {
      this.note = `Could not read the module's calibration (${(err as Error).message}); sensors you skip get the default calibration.`;
      this.session.current = IDENTITY_BLOCK;
    }
    this.render();
  }

  private attach(channel: ModuleChannel): void {
    this.stopListening?.();
    this.channel = channel;
    const s = this.session;
    s.serial = String(channel.info.serial);
    s.scales = countScales(channel.info);
    s.ranges = {
      accG: Number(channel.info.acc_range_g),
      gyrDps: Number(channel.info.gyr_range_dps),
      magGauss: Number(channel.info.mag_range_gauss),
    };
    this.stopListening = channel.subscribe({
      rows: (rows, length) => this.onRows(rows, length),
      closed: (reason) => {
        this.note = `The module went away (${reason}). What was collected is kept; reconnect it in the Live tab and go on.`;
        this.channel = undefined;
        this.render();
      },
    });
    this.renderHistory(s.serial);
  }

  private async fromLog(file: File): Promise<void> {
    this.reset();
    const s = this.session;
    s.origin = `log ${file.name}`;
    this.note = `Reading ${file.name}…`;
    this.review.loading = true;
    this.go('review', false);
    try {
      const r = await this.worker.request('log', { bytes: await file.arrayBuffer(), nodeId: null });
      s.serial = r.serial;
      s.scales = r.scales;
      s.gyro = r.gyro;
      s.accel = r.accel;
      s.mag = r.mag;
      this.note = `${file.name}: ${r.samples} samples of node ${r.nodeId} (serial ${r.serial}).${r.problems.length ? ` ${r.problems.join(' ')}` : ''}`;
      const m = this.module();
      if (m && String(m.info.serial) === r.serial) {
        this.attach(m);
        s.current = blockOfMessage(await ask(m, { kind: 'command', name: 'cal_get' }, 'calibration'));
      }
      await this.toReview();
    } catch (err) {
      this.note = `Could not calibrate from ${file.name}: ${(err as Error).message}`;
    } finally {
      this.review.loading = false;
    }
    this.render();
  }

  private async importJson(file: File): Promise<void> {
    this.reset();
    const s = this.session;
    s.origin = `import ${file.name}`;
    try {
      if (file.size > MAX_CALIBRATION_JSON_BYTES)
        throw new Error(`it is ${(file.size / 2 ** 20).toFixed(0)} MiB, and a calibration file is a few kB`);
      const m = this.module();
      if (m) this.attach(m);
      const block = await this.worker.request('import', {
        json: await file.text(),
        current: s.current.coefficients,
        currentFlags: s.current.flags,
      });
      s.serial ||= block.deviceId;
      await this.showBlock(block, `Imported ${file.name} (made for ${block.deviceId || 'an unnamed module'}).`);
    } catch (err) {
      this.note = `Could not import ${file.name}: ${(err as Error).message}`;
      this.go('idle');
    }
  }

  private async fromHistory(id: number, asFile: boolean): Promise<void> {
    const entry = await this.history.get(id);
    if (!entry) return;
    if (asFile) return this.downloadJson(entry.json, entry.serial, entry.createdMs);
    this.reset();
    const m = this.module();
    if (m) this.attach(m);
    const s = this.session;
    s.origin = `history ${new Date(entry.createdMs).toISOString()}`;
    const block = await this.worker.request('import', { json: entry.json, current: s.current.coefficients, currentFlags: s.current.flags });
    await this.showBlock(block, `Calibration of ${new Date(entry.createdMs).toLocaleString()} (${entry.origin}).`);
  }

  /** A new calibration: nothing measured, no module listened to. */
  private reset(): void {
    this.stopListening?.();
    this.stopListening = undefined;
    this.channel = undefined;
    this.session = new WizardSession();
    this.entry = undefined;
    this.note = '';
    this.gyro.reset();
    this.accel.reset();
    this.mag.reset();
    this.sending.lines = [];
    void this.worker.request('reset', {});
  }

  // ---- samples in ------------------------------------------------------------------------

  private onRows(rows: Float32Array, length: number): void {
    const node = this.channel?.nodeId;
    const sample = this.step.sample?.bind(this.step);
    if (!sample) return;
    for (let r = 0; r < rows.length; r += length) {
      if (rows[r + LiveRow.node] !== node) continue;
      const xyz = (k: number) => rows.subarray(r + k, r + k + 3);
      sample(rows[r + LiveRow.tS], xyz(LiveRow.rawAcc), xyz(LiveRow.rawGyr), xyz(LiveRow.rawMag));
    }
  }

  private async tick(): Promise<void> {
    if (this.busy) return;
    this.busy = true;
    try {
      await this.step.tick?.();
    } finally {
      this.busy = false;
    }
    this.render();
  }

  // ---- review and send -------------------------------------------------------------------

  /** Make the module's block of what was fitted (the sensors not fitted keep the module's
   * coefficients), and review it. */
  private async toReview(): Promise<void> {
    const s = this.session;
    if (!s.gyro && !s.accel && !s.mag?.fit) {
      s.block = undefined;
      this.go('review');
      return;
    }
    const block = await this.worker.request('block', {
      serial: s.serial,
      ranges: s.ranges,
      current: s.current.coefficients,
      currentFlags: s.current.flags,
    });
    await this.showBlock(block, this.note);
  }

  private async showBlock(block: BlockResult, note: string): Promise<void> {
    const s = this.session;
    s.block = block;
    this.note = note;
    // Kept locally at once: a calibration that cannot be sent is not lost.
    const entry = {
      serial: s.serial || block.deviceId,
      createdMs: Date.now(),
      origin: s.origin,
      json: block.json,
      coefficients: block.coefficients,
      flags: block.flags,
      state: 'not sent',
      verdict: this.review.verdict().text,
    };
    try {
      this.entry = { id: await this.history.add(entry), ...entry };
    } catch (err) {
      this.note += ` (Not kept in this browser: ${(err as Error).message}.)`;
    }
    this.renderHistory(entry.serial);
    this.go('review');
  }

  private async send(): Promise<void> {
    const s = this.session;
    const block = s.block;
    const channel = this.channel ?? this.module();
    this.sending.lines = [];
    this.go('send');
    const log = (line: string) => this.sending.log(line);
    let state = 'sent';
    try {
      if (!block) throw new Error('there is no calibration to send');
      if (!channel) throw new Error('no module is connected (connect it in the Live tab; the calibration is kept in this browser)');
      if (s.serial && String(channel.info.serial) !== s.serial)
        log(`Note: this calibration was made for module ${s.serial}; sending it to ${String(channel.info.serial)}.`);
      if (channel !== this.channel) this.attach(channel);
      const g = await sendAndVerify(channel, block, s.current.calSeq, log, undefined, s.accel?.poseDirections);
      setHook('calLiveG', g.mean.toFixed(5));
    } catch (err) {
      state = `not sent: ${(err as Error).message}`;
      log(
        `Failed: ${(err as Error).message}. The calibration is kept in this browser (history below); you can export it or send it again.`,
      );
    }
    setHook('calSent', state === 'sent' ? 'ok' : 'failed');
    if (this.entry) {
      this.entry.state = state;
      await this.history.update(this.entry).catch(() => {});
      this.renderHistory(this.entry.serial);
    }
    this.render();
  }

  private downloadJson(json: string, serial: string, createdMs: number): void {
    const stamp = new Date(createdMs).toISOString().slice(0, 19).replace(/[-:]/g, '');
    download(new Blob([json], { type: 'application/json' }), `calibration-${serial || 'module'}-${stamp}.json`);
  }

  // ---- navigation ------------------------------------------------------------------------

  private act(action: string): void {
    const [verb, arg] = action.split(':');
    switch (verb) {
      case 'next':
        return void this.next();
      case 'skip': {
        // The module keeps its own coefficients for this sensor: drop what was fitted.
        const sensor = this.step.id === 'gyro' ? 'gyro' : this.step.id === 'accel' ? 'accel' : 'mag';
        this.step.skip?.();
        void this.worker.request('forget', { sensor });
        return void this.next();
      }
      case 'send':
        return void this.send();
      case 'export':
        if (this.session.block) this.downloadJson(this.session.block.json, this.session.serial, Date.now());
        return;
      case 'restart':
        return void this.start();
      default:
        this.step.act?.(verb, arg);
    }
  }

  private async next(): Promise<void> {
    const id = this.step.id;
    if (id === 'gyro') this.go('accel');
    else if (id === 'accel') this.go('mag');
    else if (id === 'mag') {
      this.step.leave?.();
      await this.toReview();
    }
  }

  /** Show a step; a live one (gyroscope, accelerometer, magnetometer) ticks until left. */
  private go(id: StepId, live = true): void {
    if (id !== this.step.id && live) this.note = '';
    this.step = this.steps[id];
    clearInterval(this.timer);
    if (live && this.step.tick) this.timer = setInterval(() => this.tick(), TICK_MS);
    this.el.board.hidden = id !== 'accel';
    this.el.cloud.hidden = id !== 'mag';
    this.step.enter?.();
    this.render();
  }

  // ---- rendering -------------------------------------------------------------------------

  /** The step bar and the step's panel: text, figures and buttons, then the note and what changes with every batch. */
  render(): void {
    const id = this.step.id;
    setHook('calStep', id);
    render(
      STEPS.map(([k, name], i) => html`<li data-step=${k} aria-current=${k === id ? 'step' : nothing}>${i + 1}. ${name}</li>`),
      this.el.steps,
    );
    render(
      html`${this.step.view()}<div data-role="live" class="live-note">${this.note ? html`<p data-role="note">${this.note}</p>` : nothing}${this.step.live?.() ?? nothing}</div>`,
      this.el.panel,
    );
  }

  private async renderHistory(serial: string): Promise<void> {
    if (!serial) return;
    try {
      const list = await this.history.list(serial);
      render(
        list.length
          ? html`<h2>Calibrations of module ${serial}</h2>${list.slice(0, 10).map(
              (
                e,
              ) => html`<div class="readout-row"><span>${new Date(e.createdMs).toLocaleString()} · ${e.origin} · <span class=${e.state === 'sent' ? 'pass' : 'muted'}>${e.state}</span></span>
              <span><button type="button" data-history=${e.id} data-action="load">Load</button> <button type="button" data-history=${e.id} data-action="download">JSON</button></span></div>`,
            )}`
          : nothing,
        this.el.history,
      );
    } catch (err) {
      render(html`The calibration history is not available in this browser: ${(err as Error).message}`, this.el.history);
    }
  }
}
