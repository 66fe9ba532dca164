// Web Worker of the Limbs view: opens the session's files and runs the body API of the limbs
// package (loaded here, so the app's own package stays small; the live limb's alignment and
// poses are computed on the page, live-limb.ts); for the live limb, the still-pose and flexion
// detectors on the modules' recent tracks and the live foot module's gait.

import { byteStream, readRecording } from '../shared/read-recording';
import { serveRequests } from '../shared/worker-protocol';
import { expandZips } from '../shared/zip-archive';
import init, * as limbs from '../wasm-pkg-limbs/wasm_fusion.js';
import { analyseSession } from './limb-jobs';
import type { LimbOptions, LimbProtocol, LimbResult } from './limb-messages';
import { LiveLimbJobs } from './live-limb-jobs';

const ready = init();
const live = new LiveLimbJobs(limbs);

async function analyseFiles(files: File[], options: LimbOptions): Promise<LimbResult> {
  // The files of one session, modules listed by file (as the Recordings view does).
  const fusion = limbs as unknown as Parameters<typeof readRecording>[0];
  let rec: limbs.RecordingJs | undefined;
  for (const { name, file } of await expandZips(files.map((file) => ({ name: file.name, file })))) {
    const one = (await readRecording(fusion, await byteStream(file))) as unknown as limbs.RecordingJs;
    one.setFileName(name);
    if (rec) rec.absorb(one);
    else rec = one;
  }
  if (!rec) throw new Error('no files');
  try {
    // A Sensor Logger export's files joined into one module; the limb's modules on one time base
    // (beacons, sync events, or the starts).
    rec.completeSession();
    return analyseSession(limbs, rec, options);
  } finally {
    rec.free();
  }
}

serveRequests<LimbProtocol>(
  {
    analyse: (r) => analyseFiles(r.files, r.options),
    'live-gait': (r) => live.gait(r.track, r.moduleName),
    'live-find-still': (r) => live.findStill(r.limb, r.tracks),
    'live-find-flexions': (r) => live.findFlexions(r.limb, r.fromS, r.tracks),
  },
  ready,
);
