// The recorded session's timeline in the guided flow: each limb module's angular rate |ω| over
// the whole recording, with the still pose and each joint's flexion as labelled bands (found by
// the analysis, or set by the user). Dragging across it sets the window chosen above it; the
// view then analyses again with that window typed in.
import { html, render } from 'lit-html';
import uPlot from 'uplot';
import { followWidth, plotWidth } from '../shared/plot-width';
import { setElementHook } from '../shared/test-hooks';
import type { LimbResult } from './limb-messages';
import { SEGMENT_CSS_COLOURS } from './limb-scene';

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
    const plot = new uPlot(
      {
        width: plotWidth(this.container),
        height: HEIGHT_PX,
        legend: { show: true, live: false },
        cursor: { drag: { x: true, y: false, setScale: false } },
        scales: { x: { time: false } },
        axes: [
          { size: 28, label: 't, s', labelSize: 14 },
          { size: 44, label: '|ω|, rad/s', labelSize: 14 },
        ],
        series: [
          { label: 't, s' },
          ...shown.map((m, k) => ({
            label: `${names[k] ?? `module ${m + 1}`} |ω|, rad/s`,
            stroke: SEGMENT_CSS_COLOURS[k],
            width: 1,
          })),
        ],
        hooks: { drawClear: [(u) => this.drawBands(u)], setSelect: [(u) => this.selected(u)] },
      },
      [Array.from(timeline.tS), ...shown.map((m) => Array.from(timeline.rateRadS[m]))] as uPlot.AlignedData,
    );
    this.plot = plot;
    const targets: [WindowTarget, string][] = [
      ['still', 'the still pose'],
      ...jointNames.map((j, k): [WindowTarget, string] => [k as WindowTarget, `the ${j} flexion`]),
    ];
    render(
      html`<div class="timeline-head">${
        limb
          ? html`<span>Timeline of the session: the still pose (green) and each joint’s flexion (orange) were found automatically.</span>
          <label>drag across it to set <select id="limb-window-target" @change=${(e: Event) => this.retarget((e.target as HTMLSelectElement).value)}>${targets.map(
            ([v, t]) => html`<option value=${String(v)} ?selected=${v === this.target}>${t}</option>`,
          )}</select></label>`
          : html`<span>Timeline of the session: each module’s angular rate.</span>`
      }</div>
        <div class="plot">${plot.root}</div>`,
      this.container,
    );
    setElementHook(this.container, 'axisS', `${timeline.tS[0]}:${timeline.tS[timeline.tS.length - 1]}`);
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
