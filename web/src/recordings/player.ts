// Plays a fused recording in real time (or faster/slower), driving a callback with the sample
// index to show. Time comes from the recording's own timestamps, so any sampling rate works.
// While the file is still read, it plays what is loaded: the time slider spans the whole
// recording's estimated length, a bar beside it shows the part loaded; playing waits at the loaded end, and a
// seek past it stops there with a note.
import { html, nothing, render } from 'lit-html';
import { live } from 'lit-html/directives/live.js';
import { setHook } from '../shared/test-hooks';

const SPEEDS = [0.25, 0.5, 1, 2, 4, 8];

export class Player {
  private playing = false;
  private speed = 1;
  /** Recording time shown, s. */
  private timeS = 0;
  private lastFrameMs = 0;
  /** The whole recording is loaded; else its estimated length, s. */
  private complete = true;
  private estimatedS = 0;
  /** A seek went past what is loaded. */
  private pastLoaded = false;

  constructor(
    private readonly container: HTMLElement,
    private tS: Float64Array,
    private readonly onFrame: (index: number) => void,
  ) {
    this.render();
  }

  /** More of the recording is loaded (`tS`: all of it so far); `estimatedS`: the whole
   * recording's length, s, while it loads; `complete`: nothing more will come. */
  extend(tS: Float64Array, complete: boolean, estimatedS = 0): void {
    this.tS = tS;
    this.complete = complete;
    this.estimatedS = estimatedS;
    if (complete) this.pastLoaded = false;
    this.render();
    setHook('loadedS', complete ? 'all' : this.loadedS.toFixed(1));
  }

  play(): void {
    if (this.playing) return; // one frame loop
    this.playing = true;
    this.lastFrameMs = performance.now();
    this.render();
    requestAnimationFrame(this.tick);
  }

  pause(): void {
    this.playing = false;
    this.render();
  }

  seek(timeS: number): void {
    this.pastLoaded = timeS > this.loadedS;
    this.timeS = Math.min(Math.max(timeS, 0), this.loadedS);
    this.show();
  }

  /** The time shown, s. */
  get currentS(): number {
    return this.timeS;
  }

  /** The end of what is loaded, s. */
  private get loadedS(): number {
    return this.tS[this.tS.length - 1] ?? 0;
  }

  private get durationS(): number {
    return this.complete ? this.loadedS : Math.max(this.estimatedS, this.loadedS);
  }

  private tick = (nowMs: number) => {
    if (!this.playing) return;
    this.timeS += ((nowMs - this.lastFrameMs) / 1000) * this.speed;
    this.lastFrameMs = nowMs;
    if (this.timeS > this.loadedS) this.timeS = this.complete ? 0 : this.loadedS; // loop; or wait for more
    this.show();
    requestAnimationFrame(this.tick);
  };

  private show(): void {
    const i = this.indexAt(this.timeS);
    this.render();
    this.onFrame(i);
  }

  private render(): void {
    const loadedFraction = this.durationS > 0 ? this.loadedS / this.durationS : 0;
    render(
      html`
      <button data-role="play" type="button" @click=${() => (this.playing ? this.pause() : this.play())}>${this.playing ? 'Pause' : 'Play'}</button>
      <input data-role="time" type="range" min="0" step="0.01" aria-label="time" max=${String(this.durationS)} .value=${live(String(this.timeS))}
        @input=${(e: Event) => this.seek(Number((e.target as HTMLInputElement).value))} />
      <span data-role="clock" class="mono">${this.timeS.toFixed(1)} / ${this.complete ? '' : '≈ '}${this.durationS.toFixed(1)} s</span>
      ${
        this.complete
          ? nothing
          : html`<progress data-role="loaded-bar" aria-label="loaded" max="1" .value=${loadedFraction}></progress>
            <span data-role="loaded" class=${this.pastLoaded ? 'warning' : 'muted'}>${
              this.pastLoaded
                ? `loaded up to ${this.loadedS.toFixed(1)} s: the rest is still being read`
                : `loaded ${this.loadedS.toFixed(0)} s`
            }</span>`
      }
      <label>speed <select data-role="speed" .value=${live(String(this.speed))}
        @change=${(e: Event) => (this.speed = Number((e.target as HTMLSelectElement).value))}>
        ${SPEEDS.map((s) => html`<option value=${s} ?selected=${s === this.speed}>${s}×</option>`)}
      </select></label>`,
      this.container,
    );
  }

  /** Last sample at or before `timeS` (binary search). */
  private indexAt(timeS: number): number {
    let lo = 0;
    let hi = this.tS.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (this.tS[mid] <= timeS) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }
}
