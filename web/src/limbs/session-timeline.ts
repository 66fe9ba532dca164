// The session's timeline in the guided flow: each limb module's angular rate |ω| over the whole
// recording (or, live, over the last seconds as they stream), with the still pose and each joint's
// flexion as labelled bands (found by the analysis or the live detectors, or set by the user).
// Dragging across it sets the window chosen above it; the view then analyses (or, live, aligns)
// again with that window.
import { html, render } from 'lit-html';
import uPlot from 'uplot';
import { followWidth, plotWidth } from '../shared/plot-width';
import { setElementHook } from '../shared/test-hooks';
import type { LimbResult } from './limb-messages';
import { SEGMENT_CSS_COLOURS } from './limb-scene';
import type { LiveTimeline } from './live-limb';

/** Which window a drag sets: the still pose, or joint k's flexion (proximal first). */
export type WindowTarget = 'still' | 0 | 1 | 2;

export interface TimelineWindows {
  stillS?: [number, number];
  flexionsS?: [number, number][];
}

const STILL_FILL = 'rgba(44, 160, 44, 0.18)';
const FLEXION_FILL = 'rgba(255, 127, 14, 0.18)';
const HEIGHT_PX = 110;

export class SessionTimeline {
  private plot?: uPlot;
  private windows: TimelineWindows = {};
  private jointNames: string[] = [];
  private target: WindowTarget = 'still';
  /** A limb's timeline: dragging sets a window (a gait session has none). */
  private draggable = false;
  /** The live timeline's series names (its plot is made again only when they change). */
  private liveKey = '';
  /** A drag across the plot is under way: live data waits (a slide of the axis meanwhile would
   * move the window under the pointer, and setData clears the selection being dragged). */
  private dragging = false;
  private pendingLive?: uPlot.AlignedData;

  constructor(
    private readonly container: HTMLElement,
    private readonly onWindow: (target: WindowTarget, windowS: [number, number]) => void,
  ) {
    followWidth(container, () => [this.plot]);
  }

  /** The rates of the three limb modules (`modules`, proximal first) and the windows; nothing
   * when the result has no timeline. */
  show(result: LimbResult | undefined, modules: number[], segmentNames: string[], jointNames: string[], windows: TimelineWindows): void {
    this.plot?.destroy();
    this.plot = undefined;
    this.liveKey = '';
    const timeline = result?.timeline;
    if (!timeline) {
      render(html``, this.container);
      return;
    }
    this.jointNames = jointNames;
    this.windows = windows;
    // A limb's three modules by segment; fewer (gait) each module by its name, with no windows.
    const limb = timeline.rateRadS.length >= 3;
    const shown = limb ? modules.filter((m) => m < timeline.rateRadS.length) : timeline.rateRadS.map((_, m) => m);
    const names = limb ? segmentNames : (result?.moduleNames ?? []);
    if (!limb) this.windows = {};
    this.draggable = limb;
    const plot = new uPlot(this.plotOptions(shown.map((m, k) => names[k] ?? `module ${m + 1}`)), [
      Array.from(timeline.tS),
      ...shown.map((m) => Array.from(timeline.rateRadS[m])),
    ] as uPlot.AlignedData);
    this.plot = plot;
    this.renderHead(
      limb,
      plot,
      'Timeline of the session: the still pose (green) and each joint’s flexion (orange) were found automatically.',
    );
    setElementHook(this.container, 'axisS', `${timeline.tS[0]}:${timeline.tS[timeline.tS.length - 1]}`);
  }

  /** The live modules' last seconds (s since the live view started), the windows found so far;
   * the plot is kept and its data replaced. */
  showLive(live: LiveTimeline, segmentNames: string[], jointNames: string[]): void {
    this.windows = { stillS: live.stillS, flexionsS: live.flexionsS.map((w) => w ?? [NaN, NaN]) };
    this.jointNames = jointNames;
    this.draggable = true;
    const data = [
      Array.from(live.tS),
      ...live.rateRadS.map((r) => Array.from(r, (x) => (Number.isNaN(x) ? null : x))),
    ] as uPlot.AlignedData;
    const key = JSON.stringify([segmentNames, jointNames]);
    if (this.plot && key === this.liveKey) {
      if (this.dragging) this.pendingLive = data;
      else this.plot.setData(data);
      return;
    }
    this.plot?.destroy();
    this.liveKey = key;
    this.dragging = false;
    this.plot = new uPlot(this.plotOptions(segmentNames), data);
    this.holdWhileDragging(this.plot);
    this.renderHead(
      true,
      this.plot,
      'Live timeline (s since the live view opened): the still pose (green) and each joint’s flexion (orange), found as the modules stream.',
    );
  }

  /** Live data waits from a press on the plot until just after its release (after uPlot's own
   * mouseup has turned the selection into the window, on the axis the user saw). */
  private holdWhileDragging(plot: uPlot): void {
    plot.over.addEventListener('mousedown', () => {
      this.dragging = true;
      window.addEventListener(
        'mouseup',
        () =>
          setTimeout(() => {
            this.dragging = false;
            if (this.pendingLive && this.plot === plot) plot.setData(this.pendingLive);
            this.pendingLive = undefined;
          }),
        { once: true },
      );
    });
  }

  private plotOptions(names: string[]): uPlot.Options {
    return {
      width: plotWidth(this.container),
      height: HEIGHT_PX,
      legend: { show: true, live: false },
      cursor: { drag: { x: true, y: false, setScale: false } },
      scales: { x: { time: false } },
      axes: [
        { size: 28, label: 't, s', labelSize: 14 },
        { size: 44, label: '|ω|, rad/s', labelSize: 14 },
      ],
      // (Live, a bin without a sample is a late sample, not a gap: the line spans it.)
      series: [
        { label: 't, s' },
        ...names.map((name, k) => ({ label: `${name} |ω|, rad/s`, stroke: SEGMENT_CSS_COLOURS[k], width: 1, spanGaps: true })),
      ],
      hooks: { drawClear: [(u) => this.drawBands(u)], setSelect: [(u) => this.selected(u)] },
    };
  }

  private renderHead(limb: boolean, plot: uPlot, text: string): void {
    const targets: [WindowTarget, string][] = [
      ['still', 'the still pose'],
      ...this.jointNames.map((j, k): [WindowTarget, string] => [k as WindowTarget, `the ${j} flexion`]),
    ];
    render(
      html`<div class="timeline-head">${
        limb
          ? html`<span>${text}</span>
          <label>drag across it to set <select id="limb-window-target" @change=${(e: Event) => this.retarget((e.target as HTMLSelectElement).value)}>${targets.map(
            ([v, t]) => html`<option value=${String(v)} ?selected=${v === this.target}>${t}</option>`,
          )}</select></label>`
          : html`<span>Timeline of the session: each module’s angular rate.</span>`
      }</div>
        <div class="plot">${plot.root}</div>`,
      this.container,
    );
  }

  private retarget(value: string): void {
    this.target = value === 'still' ? 'still' : (Number(value) as 0 | 1 | 2);
  }

  private selected(u: uPlot): void {
    const { left, width } = u.select;
    if (width < 2 || !this.draggable) return;
    const from = u.posToVal(left, 'x');
    const to = u.posToVal(left + width, 'x');
    u.setSelect({ left: 0, width: 0, top: 0, height: 0 }, false);
    this.onWindow(this.target, [from, to]);
  }

  private drawBands(u: uPlot): void {
    const ctx = u.ctx;
    const { top, height } = u.bbox;
    const band = ([a, b]: [number, number], fill: string, label: string) => {
      if (!Number.isFinite(a) || !Number.isFinite(b)) return; // (a live joint not flexed yet)
      const x0 = u.valToPos(a, 'x', true);
      const x1 = u.valToPos(b, 'x', true);
      ctx.fillStyle = fill;
      ctx.fillRect(x0, top, x1 - x0, height);
      ctx.fillStyle = '#333';
      ctx.font = `${11 * devicePixelRatio}px sans-serif`;
      ctx.fillText(label, x0 + 3 * devicePixelRatio, top + 12 * devicePixelRatio);
    };
    ctx.save();
    if (this.windows.stillS) band(this.windows.stillS, STILL_FILL, 'still');
    this.windows.flexionsS?.forEach((w, k) => {
      band(w, FLEXION_FILL, this.jointNames[k] ?? `joint ${k + 1}`);
    });
    ctx.restore();
  }
}
