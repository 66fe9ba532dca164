// A recording while the worker still reads it: the parts it sends (`LoadedPart`) appended to
// arrays sized for the whole recording as estimated from the share of the file read (grown when
// the estimate was short), so the page plays the first minutes at once and a part costs it about
// a millisecond.
import type { LoadedPart, ModuleData } from './recording-messages';

class Growing<T extends Float64Array | Float32Array | Uint16Array> {
  private length = 0;
  constructor(private data: T) {}

  /** Append `more`; room for `expected` values in all is made at once (no doubling past it). */
  append(more: T, expected: number): void {
    if (this.length + more.length > this.data.length) {
      const room = Math.max(this.length + more.length, expected > this.data.length ? expected : 2 * this.data.length);
      const bigger = new (this.data.constructor as new (n: number) => T)(room);
      bigger.set(this.data.subarray(0, this.length));
      this.data = bigger;
    }
    this.data.set(more, this.length);
    this.length += more.length;
  }

  /** What is loaded (a view, valid until the next append). */
  get view(): T {
    return this.data.subarray(0, this.length) as T;
  }
}

interface LoadingModule {
  nodeId: number;
  magUnit: string;
  tS: Growing<Float64Array>;
  quat: Growing<Float32Array>;
  euler: Growing<Float32Array>;
  flags: Growing<Uint16Array>;
}

export class LoadingRecording {
  private readonly modules: LoadingModule[] = [];
  source = '';
  bytesRead = 0;
  bytesTotal = 0;

  append(part: LoadedPart): void {
    this.source = part.source;
    this.bytesRead = part.bytesRead;
    this.bytesTotal = part.bytesTotal;
    for (const [k, m] of part.modules.entries()) {
      this.modules[k] ??= {
        nodeId: m.nodeId,
        magUnit: m.magUnit,
        tS: new Growing(new Float64Array(0)),
        quat: new Growing(new Float32Array(0)),
        euler: new Growing(new Float32Array(0)),
        flags: new Growing(new Uint16Array(0)),
      };
      const g = this.modules[k];
      // The whole module's samples, estimated from the share of the file read (+ 5 %).
      const n = g.tS.view.length + m.tS.length;
      const expected = part.bytesRead > 0 ? Math.ceil((1.05 * n * part.bytesTotal) / part.bytesRead) : n;
      g.tS.append(m.tS, expected);
      g.quat.append(m.quatWxyz, 4 * expected);
      g.euler.append(m.eulerDeg, 3 * expected);
      g.flags.append(m.flags, expected);
    }
  }

  get moduleCount(): number {
    return this.modules.length;
  }

  /** Module k as far as it is loaded, as the view shows a module (its own clock, the default
   * source only; the summary's figures come with the whole file). */
  module(k: number, fileName: string): ModuleData {
    const m = this.modules[k];
    const tS = m.tS.view;
    return {
      fileName,
      nodeId: m.nodeId,
      tS,
      magUnit: m.magUnit,
      sources: [this.source],
      trackInParts: true,
      track: this.track(k),
      missingSamples: 0,
      restarts: 0,
      rateHz: tS.length > 1 ? (tS.length - 1) / (tS[tS.length - 1] - tS[0]) : Number.NaN,
      alignment: '',
      alignmentOffsetS: 0,
      alignmentDriftPpm: 0,
      beacons: 0,
      sessionId: -1,
    };
  }

  /** Module k's track as loaded (all of it once the last part is in). */
  track(k: number): ModuleData['track'] {
    const m = this.modules[k];
    return { source: this.source, quatWxyz: m.quat.view, eulerDeg: m.euler.view, flags: m.flags.view };
  }

  /** The whole recording's length, s, estimated from the part read (module k). */
  estimatedDurationS(k: number): number {
    const t = this.modules[k].tS.view;
    const loaded = t.length ? t[t.length - 1] : 0;
    return this.bytesRead > 0 ? Math.max(loaded, (loaded * this.bytesTotal) / this.bytesRead) : loaded;
  }
}
