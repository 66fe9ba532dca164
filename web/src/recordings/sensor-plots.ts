// Time series of the sensors and the Euler angles (the paper's Fig. 6), with the stretches near
// gimbal lock shaded and the filter's flags (rest, magnetic disturbance) drawn as bands. The data
// are min/max envelopes computed in the worker for the range shown; zooming (drag) asks for the
// envelope of the new range, so an hour-long file keeps its detail and the UI thread stays light.
// Lines break at the gaps of the time axis (restarts, lost frames: `PlotData.gaps`).
import { html, render } from 'lit-html';
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { COMPONENT_LEGEND, componentColour } from '../shared/axis-colours';
import { envelopeColumns, withBreaks } from '../shared/plot-breaks';
import { followWidth, plotWidth } from '../shared/plot-width';
import { setElementHook } from '../shared/test-hooks';
import type { PlotData } from './recording-messages';

interface Band {
  bit: number;
  colour: string;
}

interface Chart {
  key: 'acc' | 'gyr' | 'mag' | 'euler' | 'difference';
  title: string;
  names: string[];
}

export class SensorPlots {
  private plots: uPlot[] = [];
  private keys: Chart['key'][] = [];
  private cursorS = 0;
  /** The canvas column the cursor was drawn at (NaN: draw it again). */
  private cursorColumn = Number.NaN;
  private data?: PlotData;
  private bands: Band[] = [];
  /** Per plot, `data.flags` aligned with its points (a 0 at each inserted gap point). */
  private flags: ArrayLike<number>[] = [];
  private zooming = false;
  /** Columns of the plots: the envelope resolution to ask the worker for. */
  readonly buckets: number;

  constructor(
    private readonly container: HTMLElement,
    /** Called with the new time range (s) when the user zooms, or resets with a double click. */
    private readonly onZoom: (fromS: number, toS: number) => void,
  ) {
    this.buckets = Math.max(200, Math.round(container.clientWidth || 1000));
    followWidth(container, () => this.plots);
  }

  /** Build the plots for a module's data. */
  show(data: PlotData, magUnit: string, flagNames: string[]): void {
    this.cursorColumn = Number.NaN;
    for (const p of this.plots) p.destroy();
    this.plots = [];
    this.data = data;
    const bit = (name: string) => (flagNames.includes(name) ? 1 << flagNames.indexOf(name) : 0);
    this.bands = [
      { bit: bit('near_gimbal_lock'), colour: 'rgba(224, 184, 74, 0.25)' },
      { bit: bit('mag_disturbed'), colour: 'rgba(148, 103, 189, 0.18)' },
      { bit: bit('rest'), colour: 'rgba(44, 160, 44, 0.10)' },
    ];
    const charts: Chart[] = [
      { key: 'acc', title: 'accelerometer, m/s²', names: ['x', 'y', 'z'] },
      { key: 'gyr', title: 'gyroscope, °/s', names: ['x', 'y', 'z'] },
    ];
    if (data.mag.length)
      charts.push({ key: 'mag', title: `magnetometer, ${magUnit === 'uT' ? 'µT' : 'local field'}`, names: ['x', 'y', 'z'] });
    charts.push({ key: 'euler', title: `Euler angles from ${data.source}, ° (yaw, pitch, roll)`, names: ['yaw', 'pitch', 'roll'] });
    if (data.compare) charts.push({ key: 'difference', title: `difference ${data.source} − ${data.compare}, °`, names: ['angle'] });
    this.keys = charts.map((c) => c.key);
    this.flags = [];
    const width = plotWidth(this.container);
    const sync = uPlot.sync('plots');
    for (const [index, chart] of charts.entries()) {
      const opts: uPlot.Options = {
        title: chart.title,
        width,
        height: 130,
        legend: COMPONENT_LEGEND,
        cursor: { drag: { x: true, y: false, setScale: false }, sync: { key: sync.key, setSeries: false } },
        scales: { x: { time: false } },
        axes: [{ size: 28 }, { size: 48 }],
        series: [{ label: 't, s' }, ...chart.names.map((label) => ({ label, stroke: componentColour(label), width: 1 }))],
        hooks: {
          drawClear: [(u) => this.drawBands(u, index)],
          draw: [(u) => drawCursor(u, this.cursorS)],
          setSelect: [(u) => this.zoomFromSelection(u)],
          setScale: [(u, key) => key === 'x' && this.markRange(u)],
        },
      };
      this.plots.push(new uPlot(opts, this.aligned(index, chart.key, data)));
    }
    render(
      this.plots.map((p) => html`<div class="plot" @dblclick=${() => this.onZoom(-Infinity, Infinity)}>${p.root}</div>`),
      this.container,
    );
  }

  /** The time axis drawn (s), on the container: what a drag's pixels map to (read by the e2e tests;
   * every plot shows the same range). */
  private markRange(u: uPlot): void {
    const x = u.scales.x;
    if (x.min !== undefined && x.max !== undefined) setElementHook(this.container, 'axisS', `${x.min}:${x.max}`);
  }

  /** A plot of this channel is shown. */
  shows(key: Chart['key']): boolean {
    return this.keys.includes(key);
  }

  /** New envelopes for the range zoomed to (same plots, same sources). */
  update(data: PlotData): void {
    this.cursorColumn = Number.NaN;
    this.data = data;
    this.zooming = true;
    this.plots.forEach((p, k) => {
      p.setData(this.aligned(k, this.keys[k], data), true);
    });
    this.zooming = false;
  }

  /** The time range shown (s). */
  visibleRange(): [number, number] {
    return this.data ? [this.data.fromS, this.data.toS] : [-Infinity, Infinity];
  }

  /** Move the time cursor (s) without recomputing the plots; they are redrawn only when it moves
   * to another canvas column (an hour over a plot's width moves it a column every few seconds, and
   * four redrawn plots cost a frame tens of ms on a busy machine). */
  setCursor(timeS: number): void {
    this.cursorS = timeS;
    const column = this.plots.length ? Math.round(this.plots[0].valToPos(timeS, 'x', true)) : Number.NaN;
    if (column === this.cursorColumn) return;
    this.cursorColumn = column;
    for (const p of this.plots) p.redraw(false, false);
  }

  /** Plot `index`'s columns: the envelope, with a null point at each gap (no line across it). */
  private aligned(index: number, key: Chart['key'], data: PlotData): uPlot.AlignedData {
    const { columns, breaks } = envelopeColumns(data[key], key === 'difference' ? 1 : 3, data.gaps);
    // The gaps the lines break at, on the container (read by the e2e tests): "before:after …", s.
    if (index === 0)
      setElementHook(
        this.container,
        'gapsS',
        Array.from({ length: data.gaps.length / 2 }, (_, g) => `${data.gaps[2 * g]}:${data.gaps[2 * g + 1]}`).join(' '),
      );
    this.flags[index] = withBreaks(data.flags, data.flags.length ? breaks : [], () => 0);
    return columns as unknown as uPlot.AlignedData;
  }

  private zoomFromSelection(u: uPlot): void {
    if (this.zooming || u.select.width < 5) return;
    const fromS = u.posToVal(u.select.left, 'x');
    const toS = u.posToVal(u.select.left + u.select.width, 'x');
    u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
    this.onZoom(fromS, toS);
  }

  private drawBands(u: uPlot, index: number): void {
    const flags = this.flags[index];
    if (!flags?.length) return;
    const t = u.data[0] as unknown as ArrayLike<number>;
    const ctx = u.ctx;
    const { top, height } = u.bbox;
    for (const band of this.bands) {
      if (band.bit === 0) continue;
      ctx.fillStyle = band.colour;
      let start = -1;
      for (let i = 0; i <= t.length; i++) {
        const on = i < t.length && (flags[i] & band.bit) !== 0;
        if (on && start < 0) start = i;
        if (!on && start >= 0) {
          const x0 = u.valToPos(t[start], 'x', true);
          const x1 = u.valToPos(t[i - 1], 'x', true);
          ctx.fillRect(x0, top, Math.max(1, x1 - x0), height);
          start = -1;
        }
      }
    }
  }
}

function drawCursor(u: uPlot, timeS: number): void {
  const x = u.valToPos(timeS, 'x', true);
  const ctx = u.ctx;
  ctx.strokeStyle = '#333';
  ctx.lineWidth = 1;
  ctx.beginPath();
  ctx.moveTo(x, u.bbox.top);
  ctx.lineTo(x, u.bbox.top + u.bbox.height);
  ctx.stroke();
}
