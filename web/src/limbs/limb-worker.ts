// Web Worker of the Limbs view: opens the session's files and runs the body API of the limbs
// package (loaded only here, so the app's own package stays small).
import init, * as limbs from '../wasm-pkg-limbs/wasm_fusion.js';
import { byteStream, readRecording } from '../worker/recording-jobs';
import { analyseSession } from './limb-jobs';
import type { LimbReply, LimbRequest } from './limb-messages';

const ready = init();

self.onmessage = async (e: MessageEvent<LimbRequest>) => {
  const { id, files, options } = e.data;
  const reply = (r: LimbReply) => (self as unknown as Worker).postMessage(r);
  try {
    await ready;
    // The files of one session, modules listed by file (as the Recordings view does).
    const fusion = limbs as unknown as Parameters<typeof readRecording>[0];
    let rec: limbs.RecordingJs | undefined;
    for (const file of files) {
      const one = (await readRecording(fusion, await byteStream(file))) as unknown as limbs.RecordingJs;
      one.setFileName(file.name);
      if (rec) rec.absorb(one);
      else rec = one;
    }
    if (!rec) throw new Error('no files');
    try {
      reply({ id, type: 'result', value: analyseSession(limbs, rec, options) });
    } finally {
      rec.free();
    }
  } catch (err) {
    reply({ id, type: 'error', message: (err as Error).message });
  }
};
