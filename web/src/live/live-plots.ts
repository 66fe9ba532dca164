// Sliding-window plots of a live module (the paper's Fig. 6 as it happens): accelerometer,
// gyroscope, magnetometer, Euler angles over the last seconds. Fed rows in arrival order; redrawn at a few
// frames per second so six modules at 100 Hz stay cheap. Lines break where samples are missing
// (a restart's marked gap, a link that went away and came back: `windowColumns`).
import { html, render } from 'lit-html';
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { COMPONENT_LEGEND, componentColour } from '../shared/axis-colours';
import { breakColumns, gapBreaks } from '../shared/plot-breaks';
import { followWidth, plotWidth } from '../shared/plot-width';
import { findGaps } from '../shared/time-gaps';

/** A fixed-capacity window of samples: time and 12 channels (acc, gyr, mag x y z; yaw pitch roll). */
export class SampleWindow {
  readonly t: Float64Array;
  readonly ch: Float64Array[];
  length = 0;

  constructor(readonly capacity: number) {
    this.t = new Float64Array(capacity);
    this.ch = Array.from({ length: 12 }, () => new Float64Array(capacity));
  }

  push(tS: number, values: ArrayLike<number>): void {
    if (this.length === this.capacity) {
      // Drop the oldest half at once: amortised O(1) per sample.
      const keep = this.capacity >> 1;
      this.t.copyWithin(0, this.capacity - keep);
      for (const c of this.ch) c.copyWithin(0, this.capacity - keep);
      this.length = keep;
    }
    this.t[this.length] = tS;
    for (let k = 0; k < 12; k++) this.ch[k][this.length] = values[k];
    this.length++;
  }
}

export class LivePlots {
  private plots: uPlot[] = [];

  constructor(
    container: HTMLElement,
    private readonly windowS: number,
  ) {
    const width = plotWidth(container);
    followWidth(container, () => this.plots);
    const charts: [string, string[]][] = [
      ['accelerometer, m/s²', ['x', 'y', 'z']],
      ['gyroscope, °/s', ['x', 'y', 'z']],
      ['magnetometer (µT, or local field when calibrated)', ['x', 'y', 'z']],
      ['Euler angles, ° (yaw, pitch, roll)', ['yaw', 'pitch', 'roll']],
    ];
    for (const [title, names] of charts) {
      this.plots.push(
        new uPlot(
          {
            title,
            width,
            height: 120,
            legend: COMPONENT_LEGEND,
            scales: { x: { time: false } },
            axes: [{ size: 28 }, { size: 48 }],
            series: [{ label: 't, s' }, ...names.map((label) => ({ label, stroke: componentColour(label), width: 1 }))],
          },
          [[], [], [], []],
        ),
      );
    }
    render(
      this.plots.map((p) => html`<div class="plot">${p.root}</div>`),
      container,
    );
  }

  show(w: SampleWindow): void {
    if (w.length === 0) return;
    const charts = windowColumns(w, this.windowS);
    this.plots.forEach((p, k) => {
      p.setData(charts[k] as unknown as uPlot.AlignedData);
    });
  }
}

/** The four charts' columns (time, x y z) of the last `windowS` seconds of `w`, with a null point
 * at every gap (a step longer than 5 median sample periods) so no line is drawn across it. */
export function windowColumns(w: SampleWindow, windowS: number): (ArrayLike<number> | (number | null)[])[][] {
  const n = w.length;
  const t = w.t.subarray(0, n);
  const from = t[n - 1] - windowS;
  const start = t.findIndex((v) => v >= from);
  const sl = (a: Float64Array) => a.subarray(start, n);
  const tw = sl(w.t);
  const breaks = gapBreaks(tw, findGaps(tw));
  return [0, 1, 2, 3].map((k) => breakColumns([tw, sl(w.ch[3 * k]), sl(w.ch[3 * k + 1]), sl(w.ch[3 * k + 2])], breaks));
}
