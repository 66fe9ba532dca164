// A recording while the worker still reads it: the parts it sends (`LoadedPart`) appended to
// arrays that grow by doubling (one copy of what came before per doubling, a part itself copied
// once), so the page plays the first minutes at once and a part costs it about a millisecond.
import type { LoadedPart, ModuleData } from './recording-messages';

class Growing<T extends Float64Array | Float32Array | Uint16Array> {
  private length = 0;
  constructor(private data: T) {}

  append(more: T): void {
    if (this.length + more.length > this.data.length) {
      const bigger = new (this.data.constructor as new (n: number) => T)(Math.max(2 * this.data.length, this.length + more.length));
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
      g.tS.append(m.tS);
      g.quat.append(m.quatWxyz);
      g.euler.append(m.eulerDeg);
      g.flags.append(m.flags);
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
      track: { source: this.source, quatWxyz: m.quat.view, eulerDeg: m.euler.view, flags: m.flags.view },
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

  /** The whole recording's length, s, estimated from the part read (module k). */
  estimatedDurationS(k: number): number {
    const t = this.modules[k].tS.view;
    const loaded = t.length ? t[t.length - 1] : 0;
    return this.bytesRead > 0 ? Math.max(loaded, (loaded * this.bytesTotal) / this.bytesRead) : loaded;
  }
}
