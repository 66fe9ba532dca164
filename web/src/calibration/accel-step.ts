// Step 2, the accelerometer: still poses in any orientation, at least 12 spread over the sphere
// (wasm-fusion's norm fit, accelerometer_poses.rs: no face has to be level). Each pose is recorded
// by itself once the module has rested long enough in an orientation not recorded yet (the worker
// finds the static windows); the fit runs from the twelfth pose on, again with every new one. The
// step shows which directions (faces, corners) no pose has come near yet; a 3D hint shows the
// next one. The gyroscope samples of the whole step are kept too: the turns between the poses
// give the gyroscope's sensitivity and misalignment G (gyroscope_rotations.rs), fitted with the
// accelerometer and sent in the same block.
import { html, nothing } from 'lit-html';
import { BoardView } from '../shared/board-view';
import { setHook } from '../shared/test-hooks';
import type { CalibrationProtocol, PoseCoverage, PositionBlock, WindowsResult } from './calibration-messages';
import { fmt } from './review-verdict';
import { RollingSamples } from './rolling-samples';
import { button, type StepHost, type WizardStep } from './wizard-step';

/** A pose is recorded after the module has rested in it this long, s. */
export const POSE_HOLD_S = 1.5;
/** Fewest poses the fit is run with (the norm fit's 9 unknowns and a margin to see a bad pose). */
export const MIN_POSES = 12;
/** A rest within this angle of a recorded pose is that pose again, °. */
const SAME_POSE_DEG = 15;
const ACC_BUFFER_S = 2.5;
/** The gyroscope record of the step is kept this long (the turns between all poses), s. */
const GYR_RECORD_S = 600;

type V3 = [number, number, number];
const unit = (v: readonly number[]): V3 => {
  const n = Math.hypot(v[0], v[1], v[2]) || 1;
  return [v[0] / n, v[1] / n, v[2] / n];
};
const angleDeg = (a: V3, b: V3) => (Math.acos(Math.max(-1, Math.min(1, a[0] * b[0] + a[1] * b[1] + a[2] * b[2]))) * 180) / Math.PI;

function meanOf(xyz: Float64Array): V3 {
  const m: V3 = [0, 0, 0];
  const n = xyz.length / 3;
  for (let i = 0; i < xyz.length; i += 3) for (let k = 0; k < 3; k++) m[k] += xyz[i + k] / n;
  return m;
}

/** Sensor-to-ENU quaternion [w, x, y, z] that puts the sensor direction `d` up (the hint). */
function upQuaternion(d: V3): [number, number, number, number] {
  // The shortest rotation taking d onto z: axis d × z, half-angle form.
  const w = 1 + d[2];
  if (w < 1e-6) return [0, 1, 0, 0];
  const q: [number, number, number, number] = [w, d[1], -d[0], 0];
  const n = Math.hypot(...q);
  return q.map((v) => v / n) as [number, number, number, number];
}

export class AccelStep implements WizardStep {
  readonly id = 'accel';
  private readonly samples = new RollingSamples();
  private poses: PositionBlock[] = [];
  /** Unit direction of each pose's mean reading (raw counts; nominal within a few degrees). */
  private directions: V3[] = [];
  /** The module still rests in the pose just recorded. */
  private holdingRecorded = -1;
  private coverage?: PoseCoverage;
  private error = '';
  private board?: BoardView;
  /** Every gyroscope sample of the step (raw counts) and its time, for the turns. */
  private gyrT: number[] = [];
  private gyr: number[] = [];
  /** Each pose's first and last sample time. */
  private poseTimes: [number, number][] = [];
  private gainError = '';

  constructor(
    private readonly host: StepHost,
    /** Where the 3D hint is drawn (made when the step is first shown). */
    private readonly boardBox: HTMLElement,
  ) {}

  /** A new calibration. */
  reset(): void {
    this.samples.clear();
    this.poses = [];
    this.directions = [];
    this.holdingRecorded = -1;
    this.coverage = undefined;
    this.error = '';
    this.gyrT = [];
    this.gyr = [];
    this.poseTimes = [];
    this.gainError = '';
  }

  enter(): void {
    this.board ??= new BoardView(this.boardBox);
    if (!this.coverage) void this.updateCoverage();
  }

  sample(tS: number, acc: Float32Array, gyr: Float32Array): void {
    this.samples.push(tS, acc[0], acc[1], acc[2]);
    if (this.gyrT.length && tS <= this.gyrT[this.gyrT.length - 1]) return;
    this.gyrT.push(tS);
    this.gyr.push(gyr[0], gyr[1], gyr[2]);
    if (tS - this.gyrT[0] > GYR_RECORD_S) {
      this.gyrT.splice(0, 1000);
      this.gyr.splice(0, 3000);
    }
  }

  async tick(): Promise<void> {
    const b = this.samples;
    b.keepLast(ACC_BUFFER_S);
    const { scales } = this.host.session;
    if (!scales || b.t.length < 20) return;
    const t = Float64Array.from(b.t);
    const acc = Float64Array.from(b.xyz);
    let found: WindowsResult;
    try {
      found = await this.host.worker.request('windows', { t, acc, scales });
    } catch {
      // No static window in the buffer: the module is moving.
      found = { windows: [], names: [] };
    }
    const w = found.windows.find((w) => w.end === t.length);
    const held = w ? t[w.end - 1] - t[w.start] : 0;
    if (!w || held < 0.3) {
      this.holdingRecorded = -1;
      this.host.note = `Turn the module to a new orientation and hold it still for ${POSE_HOLD_S} s.`;
      return;
    }
    const block = { position: -1, t: t.slice(w.start, w.end), acc: acc.slice(w.start * 3, w.end * 3) };
    const d = unit(meanOf(block.acc));
    const same = this.directions.findIndex((r) => angleDeg(r, d) < SAME_POSE_DEG);
    if (same >= 0 && same === this.holdingRecorded) {
      this.host.note = `Pose ${same + 1} recorded. ${this.nextHint()}`;
      return;
    }
    if (same >= 0) {
      this.host.note = `This orientation is already recorded (pose ${same + 1}): turn the module at least ${SAME_POSE_DEG}° further.`;
      return;
    }
    if (held < POSE_HOLD_S) {
      this.host.note = `Hold still… ${held.toFixed(1)} of ${POSE_HOLD_S} s`;
      return;
    }
    this.poses.push(block);
    this.poseTimes.push([block.t[0], block.t[block.t.length - 1]]);
    this.directions.push(d);
    this.holdingRecorded = this.poses.length - 1;
    this.host.note = `Pose ${this.poses.length} recorded.`;
    await this.updateCoverage();
    await this.fitIfEnough();
    this.host.render();
  }

  private nextHint(): string {
    const missing = this.coverage?.missing ?? [];
    if (this.poses.length >= MIN_POSES && missing.length === 0) return 'Enough poses; more still improve the fit.';
    return missing.length
      ? `Next: ${missing[0]} (or any orientation not recorded yet).`
      : 'Turn the module to another orientation not recorded yet.';
  }

  private async updateCoverage(): Promise<void> {
    try {
      this.coverage = await this.host.worker.request('pose-coverage', { means: this.directions.flat() });
    } catch (err) {
      this.host.note = (err as Error).message;
    }
  }

  private async fitIfEnough(): Promise<void> {
    this.host.session.accel = undefined;
    this.error = '';
    const { scales } = this.host.session;
    if (this.poses.length < MIN_POSES || !scales) return;
    try {
      this.host.session.accel = await this.host.worker.request('accel', { blocks: this.poses, scales });
    } catch (err) {
      this.error = (err as Error).message;
    }
    await this.fitGain();
  }

  /** G from the turns between consecutive poses the accelerometer fit kept (an outlier's turn
   * joins the next: the rotation from the pose before it to the pose after it). Each turn is
   * integrated from the middle of the pose before to the middle of the pose after: a static
   * window takes in the slow end of a turn (a hand settling, below the detector's 12 mg), which
   * integrating from the window's edge would miss (≈ 0.5 % of a 100° turn); the fit then cuts
   * each turn's still ends by the gyroscope's own rate (trim_to_motion), and takes the offset left
   * after the start-up from every kept pose's samples (residual_offset): integrated over 2–4 s a
   * turn, the start-up offset's error was the fit's largest systematic error. */
  private async fitGain(): Promise<void> {
    const s = this.host.session;
    s.gyroGain = undefined;
    this.gainError = '';
    if (!s.accel || !s.gyro) return;
    const kept = this.poses.map((_, i) => i).filter((i) => !s.accel?.outliers?.includes(i));
    const index = (t: number) => {
      // First sample at or after t (the record is in time order).
      let lo = 0;
      let hi = this.gyrT.length;
      while (lo < hi) {
        const mid = (lo + hi) >> 1;
        if (this.gyrT[mid] < t) lo = mid + 1;
        else hi = mid;
      }
      return lo;
    };
    const turns: CalibrationProtocol['gyro-gain']['request']['turns'] = [];
    for (let k = 1; k < kept.length; k++) {
      const [a, b] = [kept[k - 1], kept[k]];
      const middle = (i: number) => (this.poseTimes[i][0] + this.poseTimes[i][1]) / 2;
      const from = Math.max(1, index(middle(a)));
      const to = index(middle(b)) + 1;
      if (to - from < 2 || to > this.gyrT.length) continue;
      turns.push({ from, to, accBefore: meanOf(this.poses[a].acc), accAfter: meanOf(this.poses[b].acc) });
    }
    const still = kept
      .map((i) => ({ from: index(this.poseTimes[i][0]), to: Math.min(index(this.poseTimes[i][1]) + 1, this.gyrT.length) }))
      .filter((p) => p.to > p.from);
    try {
      s.gyroGain = await this.host.worker.request('gyro-gain', {
        t: Float64Array.from(this.gyrT),
        gyr: Float64Array.from(this.gyr),
        turns,
        still,
      });
    } catch (err) {
      this.gainError = `Gyroscope sensitivity not fitted: ${(err as Error).message}`;
    }
  }

  skip(): void {
    this.host.session.accel = undefined;
    this.host.session.gyroGain = undefined;
  }

  act(verb: string, arg: string): boolean {
    if (verb !== 'remove-pose') return false;
    const i = Number(arg);
    this.poses.splice(i, 1);
    this.poseTimes.splice(i, 1);
    this.directions.splice(i, 1);
    this.holdingRecorded = -1;
    this.host.session.accel = undefined;
    this.error = '';
    void this.updateCoverage()
      .then(() => this.fitIfEnough())
      .then(() => this.host.render());
    return true;
  }

  /** G from the turns: each gyroscope axis's sensitivity error and misalignment. */
  private gainView() {
    const g = this.host.session.gyroGain;
    setHook('calGyroGain', g ? g.sensitivityPct.map((v) => v.toFixed(3)).join(' ') : '');
    if (!g) return this.gainError ? html`<p class="warning" data-role="gyro-gain">${this.gainError}</p>` : nothing;
    return html`<p>Gyroscope, from the ${g.turns} turns between the poses: gravity's direction after each turn is predicted within ${fmt(g.residualAfterDeg, 2)}° rms (${fmt(g.residualBeforeDeg, 2)}° with the nominal sensitivity).</p>
      <table class="coefficients" data-role="gyro-gain"><tr><th></th><th>x</th><th>y</th><th>z</th></tr>
      <tr><th>sensitivity error, %</th>${g.sensitivityPct.map((v) => html`<td>${fmt(v, 2)}</td>`)}</tr>
      <tr><th>misalignment, °</th>${g.misalignmentDeg.map((v) => html`<td>${fmt(v, 2)}</td>`)}</tr></table>`;
  }

  view() {
    const done = this.poses.length;
    setHook('calPoses', done);
    const a = this.host.session.accel;
    const missing = this.coverage?.missing ?? [];
    const next = this.coverage?.missingDirections[0];
    if (next) this.board?.setOrientation(...upQuaternion(next));
    const residual = (i: number) => (a?.residualsMg?.[i] !== undefined ? `${fmt(a.residualsMg[i], 1)} mg` : '');
    const left = (i: number) => (a?.outliers?.includes(i) ? html` <strong class="warning">left out</strong>` : nothing);
    return html`<h2>2. Accelerometer: still poses</h2>
        <p>Hold the module still in at least ${MIN_POSES} different orientations, ${POSE_HOLD_S} s each, spread over all directions: each face up and down, and each corner up. Nothing has to be level or square: the fit only uses that gravity is 1 g. The 3D hint shows a direction still missing: the side pointing up.</p>
        <p class="progress-count"><strong data-role="poses">${done}/${MIN_POSES}</strong> poses${missing.length ? `; no pose yet near: ${missing.join(', ')}` : '; every direction covered'}</p>
        <ol class="positions">${this.poses.map(
          (_, i) => html`<li class="done">${residual(i)}${left(i)} ${button(`remove-pose:${i}`, 'Remove')}</li>`,
        )}</ol>
        ${
          a
            ? html`<p data-role="accel-result">Fitted from ${a.windowsUsed} poses: residual ${fmt(a.residualRmsMg, 2)} mg rms; |g| error at the poses ${fmt(a.gErrorBeforePct, 2)} % before, ${fmt(a.gErrorAfterPct, 3)} % after; <strong>worst over all directions ${fmt(a.worstPct, 3)} %</strong>.</p>${a.warnings.map((w) => html`<p class="warning">${w}</p>`)}`
            : nothing
        }
        ${this.gainView()}
        ${this.error ? html`<p class="error" data-role="guidance">${this.error}</p>` : nothing}
        <p>${button('skip', 'Skip (keep the module’s)')} ${button('next', 'Next', !a)}</p>`;
  }
}
