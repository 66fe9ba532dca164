// Web Worker of the Recordings tab: loads wasm-fusion once, then decodes and fuses recordings off
// the UI thread (the modules of a session in parallel, `parallel-fusion.ts`). It keeps the last opened file so further orientation sources, plots and exports
// are cheap.

import { byteStream, ColumnMappingNeeded, readRecording } from '../shared/read-recording';
import { sessionIdOf } from '../shared/session-id';
import { type Job, serveRequests } from '../shared/worker-protocol';
import { expandZips } from '../shared/zip-archive';
import * as fusion from '../wasm-pkg/wasm_fusion.js';
import init, { version } from '../wasm-pkg/wasm_fusion.js';
import { fuseModulesInParallel } from './parallel-fusion';
import { RecordingSession } from './recording-jobs';
import {
  type MappingNeeded,
  type OpenedAnswer,
  plotBuffers,
  type RecordingsProtocol,
  recordingBuffers,
  trackBuffers,
} from './recording-messages';

let session: RecordingSession | undefined;

/** Read the files of one session (progress: first half), then fuse every module (second half). */
async function open(
  name: string,
  files: () => Promise<{ name: string; file: Blob }[]>,
  job: Job,
  mappings: Record<string, string> = {},
): Promise<OpenedAnswer | MappingNeeded> {
  const start = performance.now();
  session?.free();
  session = undefined;
  const list = await expandZips(await files()); // a zip (a Sensor Logger export): its files
  const total = list.reduce((n, f) => n + f.file.size, 0);
  let done = 0;
  let rec: fusion.RecordingJs | undefined;
  for (const f of list) {
    let next: fusion.RecordingJs;
    try {
      next = await readRecording(
        fusion,
        await byteStream(f.file),
        (n) => job.progress(`decoding ${f.name}, ${(n / 1e6).toFixed(1)} MB`, Math.min(0.5, (0.5 * (done + n)) / total)),
        (header) => mappings[header],
      );
    } catch (err) {
      rec?.free();
      if (err instanceof ColumnMappingNeeded) return { needsMapping: { fileName: f.name, proposal: err.proposal } };
      throw new Error(list.length > 1 ? `${f.name}: ${(err as Error).message}` : (err as Error).message);
    }
    next.setFileName(f.name);
    done += f.file.size;
    if (rec) rec.absorb(next);
    else rec = next;
  }
  try {
    // Once all files are in: a Sensor Logger export's files (one sensor each) joined into one
    // module, then every module on the session's time base.
    rec!.completeSession();
  } catch (err) {
    rec!.free();
    throw err;
  }
  const fusedInHelpers = await fuseModulesInParallel(rec!, navigator.hardwareConcurrency ?? 2, (done, n) =>
    job.progress(`fused ${done} of ${n} modules`, 0.5 + (0.5 * done) / n),
  );
  const opened = RecordingSession.open(fusion, name, rec!, (i, n) => job.progress(`fusing module ${i + 1} of ${n}`, 0.5 + (0.5 * i) / n));
  session = opened.session;
  const elapsedMs = performance.now() - start;
  job.transfer(...recordingBuffers(opened.recording));
  return { recording: opened.recording, elapsedMs, bytesPerS: (total / elapsedMs) * 1000, fusedInHelpers };
}

function need(s: RecordingSession | undefined): RecordingSession {
  if (!s) throw new Error('no file is open');
  return s;
}

async function fetchBlob(url: string): Promise<Blob> {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`could not load ${url}: HTTP ${res.status}`);
  return await res.blob();
}

serveRequests<RecordingsProtocol>(
  {
    version: () => version(),
    open: (r, job) => open(r.name, async () => r.files, job, r.mappings),
    'session-ids': (r) => Promise.all(r.files.map((f) => sessionIdOf(fusion, f))),
    'open-url': (r, job) => open(r.name, async () => [{ name: r.name, file: await fetchBlob(r.url) }], job),
    track: (r, job) => {
      const track = need(session).track(r.module, r.source);
      job.transfer(...trackBuffers(track));
      return track;
    },
    plot: (r, job) => {
      const plot = need(session).plot(r.module, r.source, r.compare, r.fromS, r.toS, r.buckets);
      job.transfer(...plotBuffers(plot));
      return plot;
    },
    export: (r) => need(session).exportCsv(r.module, r.source, r.fromS, r.toS),
    'export-sto': (r) => need(session).exportSto(r.source),
  },
  init(),
);
