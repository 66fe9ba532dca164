// The work the fusion worker does, as plain functions over a loaded wasm-fusion module so the
// same code runs in the worker and in Node tests. The samples and every orientation track stay
// in WASM memory (RecordingJs); the UI receives the time axis, one track, and plot envelopes.

import { findGaps, gapsIn } from '../shared/time-gaps';
import type * as WasmFusion from '../wasm-pkg/wasm_fusion.js';
import type { ModuleData, OpenedRecording, OrientationTrack, PlotData } from './recording-messages';

type Fusion = typeof WasmFusion;
type RecordingJs = WasmFusion.RecordingJs;

export const ONBOARD = 'on-board';
export const REFERENCE = 'reference';
const RAD_TO_DEG = 180 / Math.PI;

/** An opened file, kept in the worker for further tracks, plots and exports. */
export class RecordingSession {
  /** Per module, the gaps of its time axis (`findGaps`: restarts, lost frames), found once. */
  private readonly gaps: Float64Array[] = [];

  private constructor(private readonly rec: RecordingJs) {}

  /** Wrap an opened recording and fuse every module with the default filter (the crate's first);
   * modules before `tracksSent` get no copy of it (the page has it from the parts it was sent,
   * `ModuleData.trackInParts`). */
  static open(
    fusion: Fusion,
    name: string,
    rec: RecordingJs,
    onModule?: (i: number, n: number) => void,
    tracksSent = 0,
  ): { session: RecordingSession; recording: OpenedRecording } {
    const session = new RecordingSession(rec);
    const modules: ModuleData[] = [];
    for (let i = 0; i < rec.moduleCount; i++) {
      onModule?.(i, rec.moduleCount);
      const sources = rec.sources(i);
      const tS = rec.tS(i);
      session.gaps.push(findGaps(tS));
      modules.push({
        fileName: rec.fileName(i),
        nodeId: rec.nodeId(i),
        tS,
        magUnit: rec.magUnit(i),
        sources,
        track: i < tracksSent ? emptyTrack(sources[0]) : session.track(i, sources[0]),
        trackInParts: i < tracksSent,
        missingSamples: rec.missingSamples(i),
        restarts: rec.restarts(i),
        rateHz: rec.rateHz(i),
        ...alignmentOf(rec, i),
      });
    }
    const recording: OpenedRecording = {
      summary: {
        name,
        format: rec.format as 'log' | 'csv',
        importer: rec.importer,
        firmwareVersion: rec.firmwareVersion,
        serial: rec.serial,
        calibrated: rec.calibrated,
        bytesTotal: rec.bytesTotal,
        bytesSkipped: rec.bytesSkipped,
        skippedRanges: Array.from(rec.skippedRanges()),
        framesDropped: rec.framesDropped,
        truncatedTail: rec.truncatedTail,
        stoppedAtByte: rec.stoppedAt,
        batteryTimeMv: rec.batteryTimeMv(),
      },
      flagNames: fusion.flagNames(),
      modules,
    };
    return { session, recording };
  }

  /** The orientation of module `i` from `source` (computed once in WASM; this is a copy). */
  track(i: number, source: string): OrientationTrack {
    return {
      source,
      quatWxyz: this.rec.trackQuaternions(i, source),
      eulerDeg: this.rec.trackEulerDeg(i, source),
      flags: this.rec.trackFlags(i, source),
    };
  }

  /** Plot envelopes of module `i` for a time range. */
  plot(i: number, source: string, compare: string, fromS: number, toS: number, buckets: number): PlotData {
    return plotData(
      (channel) => this.rec.plot(i, channel, fromS, toS, buckets),
      { fromS, toS, source, compare, hasMag: this.rec.magUnit(i) !== '' },
      this.rec.plotFlags(i, source, fromS, toS, buckets),
      gapsIn(this.gaps[i] ?? new Float64Array(), fromS, toS),
    );
  }

  /** CSV (readable again by the app) of module `i` between `fromS` and `toS`. */
  exportCsv(i: number, source: string, fromS: number, toS: number): { csv: Blob; rows: number } {
    const t = this.rec.tS(i);
    const [acc, gyr, mag] = [this.rec.accMS2(i), this.rec.gyrRadS(i), this.rec.mag(i)];
    const track = this.track(i, source);
    const magCols = mag.length ? ',mag_x,mag_y,mag_z' : '';
    const parts: string[] = [`t_s,q_w,q_x,q_y,q_z,yaw_deg,pitch_deg,roll_deg,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z${magCols},flags\n`];
    let rows = 0;
    let chunk: string[] = [];
    for (let k = 0; k < t.length; k++) {
      if (t[k] < fromS || t[k] > toS) continue;
      const q = track.quatWxyz.subarray(4 * k, 4 * k + 4);
      const e = track.eulerDeg.subarray(3 * k, 3 * k + 3);
      const v = (a: Float32Array) => `${a[3 * k]},${a[3 * k + 1]},${a[3 * k + 2]}`;
      chunk.push(
        `${t[k].toFixed(6)},${q[0].toFixed(7)},${q[1].toFixed(7)},${q[2].toFixed(7)},${q[3].toFixed(7)},` +
          `${e[0].toFixed(3)},${e[1].toFixed(3)},${e[2].toFixed(3)},${v(acc)},${v(gyr)}${mag.length ? `,${v(mag)}` : ''},${track.flags[k] ?? 0}`,
      );
      rows++;
      if (chunk.length === 10_000) {
        parts.push(`${chunk.join('\n')}\n`);
        chunk = [];
      }
    }
    if (chunk.length) parts.push(`${chunk.join('\n')}\n`);
    return { csv: new Blob(parts, { type: 'text/csv' }), rows };
  }

  /** OpenSim's orientation table of every module's track from `source` (wasm `openSimSto`). */
  exportSto(source: string): { sto: Blob; columns: string[] } {
    const text = this.rec.openSimSto(source);
    const header = text.split('\n').find((l) => l.startsWith('time\t')) ?? '';
    return { sto: new Blob([text], { type: 'text/plain' }), columns: header.split('\t').slice(1) };
  }

  free(): void {
    this.rec.free();
  }
}

function emptyTrack(source: string): OrientationTrack {
  return { source, quatWxyz: new Float32Array(), eulerDeg: new Float32Array(), flags: new Uint16Array() };
}

/** The plots of a time range from `envelope(channel)` (wasm `plot`): gyroscope in °/s. */
export function plotData(
  envelope: (channel: string) => Float32Array,
  r: { fromS: number; toS: number; source: string; compare: string; hasMag: boolean },
  flags: Uint16Array,
  gaps: Float64Array,
): PlotData {
  const gyr = envelope('gyr');
  const points = gyr.length / 4;
  for (let k = points; k < gyr.length; k++) gyr[k] *= RAD_TO_DEG;
  return {
    fromS: r.fromS,
    toS: r.toS,
    acc: envelope('acc'),
    gyr,
    mag: r.hasMag ? envelope('mag') : new Float32Array(),
    euler: envelope(`euler:${r.source}`),
    difference: r.compare ? envelope(`difference:${r.source}:${r.compare}`) : new Float32Array(),
    flags,
    gaps,
    source: r.source,
    compare: r.compare,
  };
}

/** What module i's time base rests on (after `completeSession`). */
function alignmentOf(rec: RecordingJs, i: number) {
  const [offsetS, driftPpm, beacons] = rec.alignment(i);
  return {
    alignment: rec.alignmentMethod(i),
    alignmentOffsetS: offsetS ?? 0,
    alignmentDriftPpm: driftPpm ?? 0,
    beacons: beacons ?? 0,
    sessionId: rec.sessionId(i),
  };
}
