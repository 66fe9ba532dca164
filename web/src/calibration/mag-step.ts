// Step 3, the magnetometer: points collected while the user turns the module in all directions,
// the ellipsoid fitted every second in the worker, and the figures that must pass (coverage, fit
// error, |B| spread). The picture (mag-cloud-view.ts): the raw points with the ellipsoid, and the
// calibrated points on the unit sphere with the coverage cells.
import { html, nothing } from 'lit-html';
import { setHook } from '../shared/test-hooks';
import { MagCloudView } from './mag-cloud-view';
import { MagPoints } from './mag-points';
import { fmt, MAG_PASS, magFigures, magPasses } from './review-verdict';
import { button, type StepHost, type WizardStep } from './wizard-step';

const MAG_FIT_EVERY_MS = 1000;
const MAG_MIN_POINTS = 60;

export class MagStep implements WizardStep {
  readonly id = 'mag';
  private readonly points = new MagPoints();
  private collecting = false;
  private fittedAt = 0;
  private fittedCount = 0;
  private skipped = false;
  private cloud?: MagCloudView;

  constructor(
    private readonly host: StepHost,
    /** Where the point clouds are drawn (made when the step is first shown). */
    private readonly cloudBox: HTMLElement,
  ) {}

  /** A new calibration. */
  reset(): void {
    this.points.clear();
    this.skipped = this.collecting = false;
  }

  enter(): void {
    if (!this.skipped) this.collecting = true;
    this.cloudView();
  }

  /** Left for the review: collecting stops. */
  leave(): void {
    this.collecting = false;
  }

  sample(_tS: number, _acc: Float32Array, _gyr: Float32Array, mag: Float32Array): void {
    if (this.collecting) this.points.add(mag[0], mag[1], mag[2]);
  }

  async tick(): Promise<void> {
    const now = performance.now();
    const n = this.points.count;
    if (!this.collecting || n < MAG_MIN_POINTS || n === this.fittedCount || now - this.fittedAt < MAG_FIT_EVERY_MS) return;
    this.fittedAt = now;
    this.fittedCount = n;
    const points = this.points.points();
    this.host.session.mag = await this.host.worker.request('mag', { mag: points });
    this.showCloud(points);
    if (this.points.full) this.collecting = false;
    if (magPasses(this.host.session.mag.fit) || !this.collecting) this.host.render();
  }

  skip(): void {
    this.host.session.mag = undefined;
    this.skipped = true;
  }

  act(verb: string): boolean {
    switch (verb) {
      case 'mag-start':
        this.collecting = true;
        break;
      case 'mag-stop':
        this.collecting = false;
        break;
      case 'mag-clear':
        this.points.clear();
        this.host.session.mag = undefined;
        this.fittedCount = 0;
        this.showCloud(new Float64Array());
        break;
      default:
        return false;
    }
    this.host.render();
    return true;
  }

  view() {
    return html`<h2>3. Magnetometer</h2>
        <p>Away from metal and magnets, turn the module slowly in all directions — every face up, every edge towards north — until every figure below passes (coverage ≥ ${MAG_PASS.coveragePct} % of the sphere on the right, fit error, |B| spread). Left: the raw points and the fitted ellipsoid; right: the calibrated points on the unit sphere.</p>
        <p>${this.collecting ? button('mag-stop', 'Pause') : button('mag-start', 'Collect')} ${button('mag-clear', 'Clear points')} ${button('skip', 'Skip (keep the module’s)')} ${button('next', 'Next', !this.host.session.mag?.fit)}</p>`;
  }

  live() {
    const m = this.host.session.mag;
    const cells = m ? m.cells.reduce((s, v) => s + v, 0) : 0;
    const f = m?.fit;
    const verdict = (ok: boolean) => html`<span class=${ok ? 'pass' : 'fail'}>${ok ? 'pass' : 'not yet'}</span>`;
    const pass = magPasses(f);
    setHook('calMagPass', pass);
    // Before the first fit the centre is not known: the coverage is about the points' mean, which
    // a lopsided cloud overstates; from the first fit on it is about the fitted centre.
    const count = html`<p>${this.points.count} points${this.points.full ? ' (enough)' : ''}; coverage ${cells} % of the sphere${f ? '' : " (about the points' mean until the first fit)"}.</p>`;
    if (f) {
      const ok = magFigures(f);
      return html`${count}<table class="coefficients" data-role="mag-figures"><tr><th>figure</th><th>value</th><th>needed</th><th></th></tr>
        <tr><th>coverage</th><td>${fmt(f.coveragePct, 0)} %</td><td>≥ ${MAG_PASS.coveragePct} %</td><td>${verdict(ok.coverage)}</td></tr>
        <tr><th>fit error</th><td>${fmt(f.fitErrorPct, 2)} %</td><td>≤ ${MAG_PASS.fitErrorPct} %</td><td>${verdict(ok.fitError)}</td></tr>
        <tr><th>|B| spread</th><td>${fmt(f.spreadBeforePct, 1)} % → ${fmt(f.spreadAfterPct, 2)} %</td><td>≤ ${MAG_PASS.spreadAfterPct} %</td><td>${verdict(ok.spread)}</td></tr></table>
        <p>Model: ${f.model}${pass ? html`. <strong>Done</strong>: press Next.` : '.'}</p>${f.warnings.map((w) => html`<p class="warning">${w}</p>`)}`;
    }
    return html`${count}${m?.error ? html`<p class="error" data-role="guidance">${m.error}</p>` : nothing}`;
  }

  /** The cloud view, made once, with the coverage cells from the worker. */
  private cloudView(): MagCloudView {
    if (!this.cloud) {
      const cloud = new MagCloudView(this.cloudBox);
      this.cloud = cloud;
      this.host.worker.request('cell-centres', {}).then((c) => {
        cloud.setCellCentres(c);
        if (this.host.session.mag) cloud.setCells(this.host.session.mag.cells);
      });
    }
    return this.cloud;
  }

  private showCloud(points: Float64Array): void {
    const cloud = this.cloudView();
    const fit = this.host.session.mag?.fit;
    if (fit) {
      cloud.setRaw(points, fit.hardIron, fit.field, fit.softIron);
    } else {
      const n = points.length / 3;
      const mean = [0, 1, 2].map((k) => points.reduce((s, v, i) => (i % 3 === k ? s + v / n : s), 0));
      let r = 0;
      for (let i = 0; i < points.length; i += 3) r += Math.hypot(points[i] - mean[0], points[i + 1] - mean[1], points[i + 2] - mean[2]) / n;
      cloud.setRaw(points, mean, r || 1);
    }
    cloud.setCalibrated(fit?.calibrated);
    if (this.host.session.mag) cloud.setCells(this.host.session.mag.cells);
  }
}
