// The contract between the Recordings tab and its worker (fusion-worker.ts): the worker owns
// decoding and fusion; the UI only renders what it receives.

import type { ColumnProposal } from '../shared/column-proposal';

/** An orientation estimate over a module's samples. */
export interface OrientationTrack {
  /** A filter name of wasm-fusion, or "on-board" (the module's own) or "reference" (e.g. optical). */
  source: string;
  /** [w, x, y, z] per sample, sensor-to-ENU. */
  quatWxyz: Float32Array;
  /** [yaw, pitch, roll] per sample, degrees (aerospace ZYX). */
  eulerDeg: Float32Array;
  /** Flag bits per sample (names in `flagNames`); empty for on-board and reference tracks. */
  flags: Uint16Array;
}

/** One module of a recording as the UI needs it: the time axis, the default orientation track;
 * the samples themselves stay in the worker (plots get envelopes, see `PlotData`). */
export interface ModuleData {
  /** The file the module came from. */
  fileName: string;
  /** Node id (logs) or -1 (CSV). */
  nodeId: number;
  /** Time on the session's time base (0 at the session's earliest sample), s. */
  tS: Float64Array;
  /** Magnetometer unit: "uT", "local_field", or "" (no magnetometer). */
  magUnit: string;
  /** Sources this module can show: filters, plus "on-board" and "reference" when the file has them. */
  sources: string[];
  /** The default filter's track; empty when `trackInParts`. */
  track: OrientationTrack;
  /** The track came in the parts sent while the file was read (`LoadedPart`), not repeated here. */
  trackInParts: boolean;
  missingSamples: number;
  /** Times the module's clock started again during the file (a marked gap each). */
  restarts: number;
  rateHz: number;
  /** How the module was put on the session's time base (wasm `alignmentMethod`: "beacons",
   * "sync_events", "start_event", "start_only", "reference"; "" for CSV). */
  alignment: string;
  /** Its first sample on the session's time base, s, and its clock's drift against it, ppm. */
  alignmentOffsetS: number;
  alignmentDriftPpm: number;
  /** Time-sync beacons the alignment used. */
  beacons: number;
  /** The session id in its log header, or -1. */
  sessionId: number;
}

/** What a file says about itself, and what could not be read. */
export interface FileSummary {
  name: string;
  format: 'log' | 'csv';
  /** The other tool's format a text file was read as ("x-IMU3 CSV", …), "" for logs and BROAD CSV. */
  importer: string;
  firmwareVersion?: string;
  serial?: string;
  calibrated: boolean;
  bytesTotal: number;
  bytesSkipped: number;
  /** Damaged stretches: offset, length, offset, length, … (bytes). */
  skippedRanges: number[];
  framesDropped: number;
  truncatedTail: boolean;
  /** The file held more samples than the app keeps: reading stopped at this byte (-1: read whole). */
  stoppedAtByte: number;
  /** Battery: time s, mV, time s, mV, … */
  batteryTimeMv: Float64Array;
}

/** Min/max envelopes for the plots of one time range: each is [t…, channel 0…, channel 1…, …]. */
export interface PlotData {
  fromS: number;
  toS: number;
  /** m/s² */
  acc: Float32Array;
  /** °/s */
  gyr: Float32Array;
  /** in the module's magnetometer unit; empty without a magnetometer */
  mag: Float32Array;
  /** yaw, pitch, roll of `source`, ° */
  euler: Float32Array;
  /** angle between `source` and `compare`, °; empty without a comparison */
  difference: Float32Array;
  /** filter flags of `source` OR-ed per point (empty for on-board/reference) */
  flags: Uint16Array;
  /** gaps in the time axis within the range, s: `[before, after, …]` (`findGaps`: a step longer
   * than 5 median sample periods; a restart's marked gap, lost frames). The plots break their
   * lines there. */
  gaps: Float64Array;
  source: string;
  compare: string;
}

export interface OpenedRecording {
  summary: FileSummary;
  flagNames: string[];
  modules: ModuleData[];
}

/** The recordings worker's requests (`shared/worker-protocol.ts`). */
export interface RecordingsProtocol {
  /** The WASM package's version (answered once it loaded). */
  version: { request: Record<string, never>; answer: string };
  /** Files (or any Blobs) of one session: the worker streams them, so the UI thread never copies
   * their bytes; several files are aligned at their starts. Reports progress. */
  open: {
    /** `mappings`: confirmed column mappings by CSV header line (`ColumnProposal.headerLine`). */
    request: { name: string; files: { name: string; file: Blob }[]; mappings?: Record<string, string> };
    answer: OpenedAnswer | MappingNeeded;
  };
  'open-url': { request: { name: string; url: string }; answer: OpenedAnswer | MappingNeeded };
  /** The session id in each file's LOG_START (`shared/session-groups.ts`: NO_SESSION when none),
   * to open the files of one session together. */
  'session-ids': { request: { files: Blob[] }; answer: number[] };
  /** An orientation track of module `module` from `source`. */
  track: { request: { module: number; source: string }; answer: OrientationTrack };
  /** Plot envelopes of module `module` between `fromS` and `toS` for `buckets` plot columns. */
  plot: { request: { module: number; source: string; compare: string; fromS: number; toS: number; buckets: number }; answer: PlotData };
  /** CSV of a module from `fromS` to `toS` with the orientation of `source`. */
  export: { request: { module: number; source: string; fromS: number; toS: number }; answer: { csv: Blob; rows: number } };
  /** OpenSim's orientation table (.sto, for OpenSense) of every module's track from `source`. */
  'export-sto': { request: { source: string }; answer: { sto: Blob; columns: string[] } };
}

/** A file of the session is a CSV whose columns need mapping: the guess, for the user to confirm. */
export interface MappingNeeded {
  needsMapping: { fileName: string; proposal: ColumnProposal };
}

/** What was read of a log since the last part (`Job.part` of `open`): the worker decodes and fuses
 * the file as it reads it, so the first minutes play while the rest loads. Module k is module k of
 * the opened recording; times are on each module's own clock (s since its first sample) until the
 * answer puts them on the session's time base. */
export interface LoadedPart {
  /** The filter fused while reading (the default source). */
  source: string;
  /** Names of the flag bits (`OpenedRecording.flagNames`). */
  flagNames: string[];
  modules: {
    nodeId: number;
    magUnit: string;
    /** The samples after those of earlier parts. */
    tS: Float64Array;
    quatWxyz: Float32Array;
    eulerDeg: Float32Array;
    flags: Uint16Array;
  }[];
  bytesRead: number;
  bytesTotal: number;
}

export function partBuffers(p: LoadedPart): ArrayBuffer[] {
  return p.modules.flatMap((m) => [m.tS.buffer, m.quatWxyz.buffer, m.eulerDeg.buffer, m.flags.buffer] as ArrayBuffer[]);
}

export interface OpenedAnswer {
  needsMapping?: undefined;
  recording: OpenedRecording;
  elapsedMs: number;
  bytesPerS: number;
}

export function trackBuffers(t: OrientationTrack): ArrayBuffer[] {
  return [t.quatWxyz.buffer, t.eulerDeg.buffer, t.flags.buffer] as ArrayBuffer[];
}

/** Every typed-array buffer of a recording, to transfer instead of copy. */
export function recordingBuffers(rec: OpenedRecording): ArrayBuffer[] {
  const out: ArrayBuffer[] = [rec.summary.batteryTimeMv.buffer as ArrayBuffer];
  for (const m of rec.modules) out.push(m.tS.buffer as ArrayBuffer, ...trackBuffers(m.track));
  return out;
}

export function plotBuffers(p: PlotData): ArrayBuffer[] {
  return [p.acc, p.gyr, p.mag, p.euler, p.difference, p.flags].map((a) => a.buffer as ArrayBuffer);
}
