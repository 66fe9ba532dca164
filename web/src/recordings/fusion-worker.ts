// Web Worker of the Recordings tab: loads wasm-fusion once, then decodes and fuses recordings off
// the UI thread. A log is fused as it is read (`fuseWhileReading`), and what was read is sent
// ahead of the answer (`LoadedPart`), so the first minutes play while the rest loads. It keeps the
// last opened file so further orientation sources, plots and exports are cheap.

import { byteStream, ColumnMappingNeeded, readRecording } from '../shared/read-recording';
import { sessionIdOf } from '../shared/session-id';
import { type Job, serveRequests } from '../shared/worker-protocol';
import { expandZips } from '../shared/zip-archive';
import * as fusion from '../wasm-pkg/wasm_fusion.js';
import init, { version } from '../wasm-pkg/wasm_fusion.js';
import { plotData, RecordingSession } from './recording-jobs';
import {
  type LoadedPart,
  type MappingNeeded,
  type OpenedAnswer,
  partBuffers,
  plotBuffers,
  type RecordingsProtocol,
  recordingBuffers,
  trackBuffers,
} from './recording-messages';

let session: RecordingSession | undefined;
/** The file being read: what it has loaded can be plotted meanwhile. */
let reading: fusion.RecordingReaderJs | undefined;

/** A part is sent at most this often while reading (the first as soon as there is one): each
 * costs the page a few ms, and minutes of recording arrive per part. */
const PART_INTERVAL_MS = 250;

/** Send what `reader` fused since the last part (`sent`: samples sent per module). */
function sendPart(reader: fusion.RecordingReaderJs, source: string, sent: number[], bytesTotal: number, job: Job): void {
  const part: LoadedPart = { source, flagNames: fusion.flagNames(), modules: [], bytesRead: reader.bytesRead, bytesTotal };
  for (let k = 0; k < reader.loadedModules; k++) {
    const from = sent[k] ?? 0;
    part.modules.push({
      nodeId: reader.loadedNodeId(k),
      magUnit: reader.loadedMagUnit(k),
      tS: reader.loadedTS(k, from),
      quatWxyz: reader.loadedQuaternions(k, from),
      eulerDeg: reader.loadedEulerDeg(k, from),
      flags: reader.loadedFlags(k, from),
    });
    sent[k] = from + part.modules[k].flags.length;
  }
  job.part(part, partBuffers(part));
}

/** Read the files of one session and fuse every module with the default filter as it is read
 * (progress: bytes read); the first file's log sends what it has read ahead (`LoadedPart`). */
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
  const source = fusion.filterNames()[0]; // the default filter
  let done = 0;
  let tracksSent = 0; // modules whose default track the page has from the parts
  let rec: fusion.RecordingJs | undefined;
  for (const [index, f] of list.entries()) {
    let next: fusion.RecordingJs;
    const sent: number[] = [];
    let lastPartMs = -Infinity;
    const onRead = async (reader: fusion.RecordingReaderJs, last: boolean) => {
      reading = reader;
      const now = performance.now();
      // The last part completes the tracks on the page (the answer does not repeat them).
      if (index > 0 || reader.loadedModules === 0 || (!last && now - lastPartMs < PART_INTERVAL_MS)) return;
      lastPartMs = now;
      sendPart(reader, source, sent, f.file.size, job);
      // A file's bytes come faster than tasks: let the page's requests (the plots of this part) in.
      await new Promise((resume) => setTimeout(resume, 0));
    };
    try {
      next = await readRecording(
        fusion,
        await byteStream(f.file),
        (n) => job.progress(`reading ${f.name}, ${(n / 1e6).toFixed(1)} MB`, Math.min(1, (done + n) / total)),
        (header) => mappings[header],
        { filter: source, onRead },
      );
    } catch (err) {
      rec?.free();
      if (err instanceof ColumnMappingNeeded) return { needsMapping: { fileName: f.name, proposal: err.proposal } };
      throw new Error(list.length > 1 ? `${f.name}: ${(err as Error).message}` : (err as Error).message);
    } finally {
      reading = undefined;
    }
    next.setFileName(f.name);
    if (index === 0) tracksSent = sent.length;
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
  // Modules fused while read keep their tracks; the others (CSV) are fused here.
  const opened = RecordingSession.open(fusion, name, rec!, (i, n) => job.progress(`fusing module ${i + 1} of ${n}`, i / n), tracksSent);
  session = opened.session;
  const elapsedMs = performance.now() - start;
  job.transfer(...recordingBuffers(opened.recording));
  return { recording: opened.recording, elapsedMs, bytesPerS: (total / elapsedMs) * 1000 };
}

/** Plot envelopes of what the file being read has loaded (the default source, no comparison;
 * the time axis's gaps are found once the file is read). */
function plotWhileReading(reader: fusion.RecordingReaderJs, r: RecordingsProtocol['plot']['request']) {
  const { module: k, fromS, toS, buckets } = r;
  return plotData(
    (channel) => reader.plot(k, channel, fromS, toS, buckets),
    { fromS, toS, source: r.source, compare: '', hasMag: reader.loadedMagUnit(k) !== '' },
    reader.plotFlags(k, fromS, toS, buckets),
    new Float64Array(),
  );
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
      const plot = reading ? plotWhileReading(reading, r) : need(session).plot(r.module, r.source, r.compare, r.fromS, r.toS, r.buckets);
      job.transfer(...plotBuffers(plot));
      return plot;
    },
    export: (r) => need(session).exportCsv(r.module, r.source, r.fromS, r.toS),
    'export-sto': (r) => need(session).exportSto(r.source),
  },
  init(),
);
