// Step 4, the review: the verdict in plain words (review-verdict.ts), the figures before and after,
// and the module's coefficient block as it will be sent, group by group (device-block.ts's layout).
import { html, nothing } from 'lit-html';
import { type BlockSection, blockSection } from './device-block';
import { fmt, reviewVerdict, type Verdict } from './review-verdict';
import { button, type StepHost, type WizardStep } from './wizard-step';

export class ReviewStep implements WizardStep {
  readonly id = 'review';
  /** A log or file is being read: the review has nothing to show yet. */
  loading = false;

  constructor(private readonly host: StepHost) {}

  /** The verdict on what is under review. */
  verdict(): Verdict {
    const s = this.host.session;
    return reviewVerdict({
      gyro: s.gyro,
      gyroRadSPerRaw: s.scales?.radSPerRaw ?? 0,
      accel: s.accel,
      mag: s.mag?.fit,
      sections: s.block?.sections,
    });
  }

  view() {
    const { block: b, accel, mag } = this.host.session;
    if (this.loading) return html`<h2>4. Review</h2>`;
    if (!b) return html`<h2>4. Review</h2><p class="error" data-role="guidance">Nothing was calibrated, so there is nothing to send.</p>`;
    const v = this.verdict();
    const kept = (i: number) => (b.sections[i] ? nothing : html` <span class="muted">(kept from the module)</span>`);
    const k = (section: BlockSection) => blockSection(b.coefficients, section);
    const before = accel
      ? accel.method === 'poses'
        ? html`<p>|g| error at the ${accel.windowsUsed} poses: ${fmt(accel.gErrorBeforePct, 2)} % before → ${fmt(accel.gErrorAfterPct, 3)} % after; worst over all directions: ${fmt(accel.worstPct, 3)} % after.</p>`
        : html`<p>|g| error, worst face: ${fmt(accel.gErrorBeforePct, 2)} % before → ${fmt(accel.gErrorAfterPct, 3)} % after.</p>`
      : nothing;
    const magBefore = mag?.fit
      ? html`<p>|B| spread: ${fmt(mag.fit.spreadBeforePct, 2)} % before → ${fmt(mag.fit.spreadAfterPct, 2)} % after.</p>`
      : nothing;
    const connected = this.host.connected();
    return html`<h2>4. Review</h2>
      <p class="verdict ${v.ok ? 'pass' : 'fail'}" data-role="verdict">${v.text}</p>${before}${magBefore}
      <div class="tables">
      ${table(html`ACC (X, 4×3: rows x, y, z, 1; g per count, offsets g)${kept(0)}`, rowsOf(k('accX'), 3), 5)}
      ${table(html`Gyroscope offset and σ, counts${kept(1)}`, [k('gyrOffset'), k('gyrSigma')], 4)}
      ${table(html`MR (soft iron, 3×3)${kept(2)}`, rowsOf(k('magMr'), 3), 5)}
      ${table('MR0 (hard iron, counts)', [k('magMr0')], 5)}
      </div>
      <p>${button('send', 'Send to module', !connected)} ${button('export', 'Export JSON')} ${button('restart', 'Calibrate again', !connected)}</p>`;
  }
}

function table(title: unknown, rows: number[][], digits: number, heads = ['x', 'y', 'z']) {
  return html`<table class="coefficients"><caption>${title}</caption><tr><th></th>${heads.map((h) => html`<th>${h}</th>`)}</tr>${rows.map(
    (r, i) => html`<tr><th>${i + 1}</th>${r.map((v) => html`<td>${v.toPrecision(digits)}</td>`)}</tr>`,
  )}</table>`;
}

const rowsOf = (values: number[], width: number) =>
  Array.from({ length: values.length / width }, (_, i) => values.slice(i * width, (i + 1) * width));
