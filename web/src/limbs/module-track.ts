// The recent samples of one live module on the page's clock, for the live limb view: each module
// has its own time axis (its clock, from its first sample), so three modules on three links are
// put on one axis before their windows can be compared or handed to the limb analysis: the
// module's clock fitted to its time beacons (offset and drift, docs/protocol.md "Time sync"), or
// for a module without them the time its samples reach the page, less the least link delay seen.
// Each sample keeps its module time too: the gait analysis takes a module's own time stamps (the
// page-clock axis of a module without beacons has the jumps of each re-estimate of the link's
// delay, which a busy machine makes often).
import { LiveRow } from '../live/live-messages';

/** How much of the stream is kept (the longest window the view asks for, with margin). */
export const TRACK_KEEP_S = 90;

/** A window of a track: times (s, page clock) and per-sample values. */
export interface TrackWindow {
  tS: Float64Array;
  /** Filter orientation w x y z, sensor-to-ENU. */
  quatWxyz: Float32Array;
  gyrRadS: Float32Array;
  accMS2: Float32Array;
}

export class ModuleTrack {
  private capacity: number;
  private t: Float64Array;
  /** Module time of each sample, s. */
  private m: Float64Array;
  private q: Float32Array;
  private g: Float32Array;
  private a: Float32Array;
  private start = 0;
  private count = 0;
  /** Page time minus module time, s: the smallest seen (the least-delayed sample). */
  private offsetS = NaN;
  private lastModuleS = -Infinity;
  private receivedS = -Infinity;

  constructor(capacity = 200 * TRACK_KEEP_S) {
    this.capacity = capacity;
    this.t = new Float64Array(capacity);
    this.m = new Float64Array(capacity);
    this.q = new Float32Array(4 * capacity);
    this.g = new Float32Array(3 * capacity);
    this.a = new Float32Array(3 * capacity);
  }

  get length(): number {
    return this.count;
  }

  /** Page time of the newest sample, s (−∞ when empty). */
  get latestS(): number {
    return this.count ? this.t[this.index(this.count - 1)] : -Infinity;
  }

  /** Page time at which the newest sample reached the page, s (−∞ when none has): a module
   * whose samples come late is not silent. */
  get lastReceivedS(): number {
    return this.receivedS;
  }

  /** The orientation at page time `tS` into `out` (w x y z), and the gyroscope (rad/s) into
   * `gyrOut` if given: interpolated between the samples either side (the orientation by
   * normalised linear interpolation on the same hemisphere: samples ≈ 10 ms apart turn little),
   * the newest one after it, the oldest before it. False when the track is empty. */
  quatAt(tS: number, out: Float32Array, gyrOut?: Float32Array): boolean {
    if (!this.count) return false;
    // The first sample at or after tS.
    let lo = 0;
    let hi = this.count;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (this.t[this.index(mid)] < tS) lo = mid + 1;
      else hi = mid;
    }
    const b = this.index(Math.min(lo, this.count - 1));
    const a = this.index(Math.max(lo - 1, 0));
    const span = this.t[b] - this.t[a];
    const f = span > 0 ? Math.min(1, Math.max(0, (tS - this.t[a]) / span)) : 1;
    let dot = 0;
    for (let c = 0; c < 4; c++) dot += this.q[4 * a + c] * this.q[4 * b + c];
    const sb = dot < 0 ? -f : f;
    let norm = 0;
    for (let c = 0; c < 4; c++) {
      out[c] = (1 - f) * this.q[4 * a + c] + sb * this.q[4 * b + c];
      norm += out[c] * out[c];
    }
    norm = Math.sqrt(norm);
    for (let c = 0; c < 4; c++) out[c] /= norm;
    if (gyrOut) for (let c = 0; c < 3; c++) gyrOut[c] = (1 - f) * this.g[3 * a + c] + f * this.g[3 * b + c];
    return true;
  }

  /** Add a live row (LiveRow layout) that reached the page at `receivedS` (page clock, s);
   * `clock`: the module's clock fitted to its beacons ([tRefS, hostRefMs, driftPpm, beacons]), or
   * empty. */
  push(row: ArrayLike<number>, receivedS: number, clock: readonly number[] = []): void {
    const moduleS = row[LiveRow.tS];
    const delay = receivedS - moduleS;
    this.receivedS = receivedS;
    if (moduleS === this.lastModuleS) return; // a repeated sample
    if (clock.length >= 3) {
      // Host (Unix) ms of the sample, then the page's clock: follows the drift continuously.
      const hostMs = clock[1] + (moduleS - clock[0]) * 1000 * (1 - clock[2] * 1e-6);
      this.offsetS = (hostMs - performance.timeOrigin) / 1000 - moduleS;
    }
    // A module that restarted, or a link that was away, starts a new epoch of its clock (the
    // live session continues its axis after a marked gap, which is not the time it was away).
    else if (!Number.isFinite(this.offsetS) || moduleS < this.lastModuleS || delay - this.offsetS > 0.5) this.offsetS = delay;
    else this.offsetS = Math.min(this.offsetS, delay);
    this.lastModuleS = moduleS;
    // A smaller delay after a re-estimate would put the sample before the newest: it follows
    // that one instead (it is kept: the gait analysis needs every sample of the module's clock).
    const tS = this.count ? Math.max(moduleS + this.offsetS, this.latestS + 1e-6) : moduleS + this.offsetS;
    if (this.count === this.capacity) {
      this.start = (this.start + 1) % this.capacity;
      this.count--;
    }
    const i = this.index(this.count++);
    this.t[i] = tS;
    this.m[i] = moduleS;
    for (let k = 0; k < 4; k++) this.q[4 * i + k] = row[LiveRow.filterQuat + k];
    for (let k = 0; k < 3; k++) {
      this.g[3 * i + k] = row[LiveRow.gyr + k];
      this.a[3 * i + k] = row[LiveRow.acc + k];
    }
    while (this.count > 1 && this.t[this.start] < tS - TRACK_KEEP_S) {
      this.start = (this.start + 1) % this.capacity;
      this.count--;
    }
  }

  /** Forget every sample (another module was chosen, or the view restarts). */
  clear(): void {
    this.start = 0;
    this.count = 0;
    this.offsetS = NaN;
    this.lastModuleS = -Infinity;
    this.receivedS = -Infinity;
  }

  /** The samples with `fromS ≤ t < toS` (page clock), copied. */
  window(fromS: number, toS: number): TrackWindow {
    let a = 0;
    while (a < this.count && this.t[this.index(a)] < fromS) a++;
    let b = a;
    while (b < this.count && this.t[this.index(b)] < toS) b++;
    const n = b - a;
    const out: TrackWindow = {
      tS: new Float64Array(n),
      quatWxyz: new Float32Array(4 * n),
      gyrRadS: new Float32Array(3 * n),
      accMS2: new Float32Array(3 * n),
    };
    for (let k = 0; k < n; k++) {
      const i = this.index(a + k);
      out.tS[k] = this.t[i];
      out.quatWxyz.set(this.q.subarray(4 * i, 4 * i + 4), 4 * k);
      out.gyrRadS.set(this.g.subarray(3 * i, 3 * i + 3), 3 * k);
      out.accMS2.set(this.a.subarray(3 * i, 3 * i + 3), 3 * k);
    }
    return out;
  }

  /** The samples with `fromS ≤ t` (page clock) on the module's own clock, for the gait analysis:
   * module times put on the page clock at the newest sample, from the module's last restart (its
   * clock going back) on. A gap in them is a gap in the module's samples (a link away, the live
   * session's marked gap at a restart). */
  moduleClockWindow(fromS: number): TrackWindow {
    const w = this.window(fromS, Infinity);
    const n = w.tS.length;
    if (!n) return w;
    let a = 0;
    for (let k = 0; k < n; k++) w.tS[k] = this.m[this.index(this.count - n + k)];
    for (let k = 1; k < n; k++) if (w.tS[k] < w.tS[k - 1]) a = k;
    const shift = this.latestS - w.tS[n - 1];
    const out: TrackWindow = {
      tS: w.tS.slice(a).map((t) => t + shift),
      quatWxyz: w.quatWxyz.slice(4 * a),
      gyrRadS: w.gyrRadS.slice(3 * a),
      accMS2: w.accMS2.slice(3 * a),
    };
    return out;
  }

  /** RMS angular rate over the samples with `fromS ≤ t < toS`, rad/s (NaN when there are none). */
  rmsRateRadS(fromS: number, toS: number): number {
    let sum = 0;
    let n = 0;
    for (let k = 0; k < this.count; k++) {
      const i = this.index(k);
      if (this.t[i] < fromS || this.t[i] >= toS) continue;
      sum += this.g[3 * i] ** 2 + this.g[3 * i + 1] ** 2 + this.g[3 * i + 2] ** 2;
      n++;
    }
    return n ? Math.sqrt(sum / n) : NaN;
  }

  /** How far the filter's orientation turned over the samples with `fromS ≤ t < toS`: the
   * largest angle from the first one, degrees (0 with fewer than two). The gyroscope may be still
   * while the orientation is not: the filter settling after a movement (its accelerometer and
   * magnetometer correction, a few degrees per second) turns it with no rate to see. */
  orientationChangeDeg(fromS: number, toS: number): number {
    let first = -1;
    let largest = 0;
    for (let k = 0; k < this.count; k++) {
      const i = this.index(k);
      if (this.t[i] < fromS || this.t[i] >= toS) continue;
      if (first < 0) {
        first = i;
        continue;
      }
      let dot = 0;
      for (let c = 0; c < 4; c++) dot += this.q[4 * first + c] * this.q[4 * i + c];
      largest = Math.max(largest, 2 * Math.acos(Math.min(1, Math.abs(dot))));
    }
    return (largest * 180) / Math.PI;
  }

  /** The largest |ω| in each of `n` bins of `binS` from `fromS` (page clock), rad/s; NaN for a bin
   * with no sample (a line break in the plot). */
  rateBins(fromS: number, binS: number, n: number): Float32Array {
    const out = new Float32Array(n).fill(NaN);
    for (let k = 0; k < this.count; k++) {
      const i = this.index(k);
      const b = Math.floor((this.t[i] - fromS) / binS);
      if (b < 0 || b >= n) continue;
      const r = Math.hypot(this.g[3 * i], this.g[3 * i + 1], this.g[3 * i + 2]);
      if (!(out[b] >= r)) out[b] = r;
    }
    return out;
  }

  private index(k: number): number {
    return (this.start + k) % this.capacity;
  }
}

/** `a` then `b` (b's samples after a's last are kept: windows of one track, in time order). */
export function joinWindows(a: TrackWindow, b: TrackWindow): TrackWindow {
  const last = a.tS.length ? a.tS[a.tS.length - 1] : -Infinity;
  let k = 0;
  while (k < b.tS.length && b.tS[k] <= last) k++;
  const cat = <T extends Float32Array | Float64Array>(x: T, y: T, per: number): T => {
    const out = new (x.constructor as { new (n: number): T })(x.length + y.length - per * k);
    out.set(x);
    out.set(y.subarray(per * k), x.length);
    return out;
  };
  return {
    tS: cat(a.tS, b.tS, 1),
    quatWxyz: cat(a.quatWxyz, b.quatWxyz, 4),
    gyrRadS: cat(a.gyrRadS, b.gyrRadS, 3),
    accMS2: cat(a.accMS2, b.accMS2, 3),
  };
}
