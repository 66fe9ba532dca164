// Web Worker for live streams: decodes the link's bytes and fuses every module's samples with
// wasm-fusion (LiveSession); the UI thread gets the sample rows of each chunk of bytes as soon as
// they are fused (the latency from bytes to pose is what users feel), and every other message
// (device info, status, ACK/NACK, calibration) as it arrives.
import init, { LiveSession } from '../wasm-pkg/wasm_fusion.js';
import type { LiveReply, LiveRequest } from './live-messages';

const post = (msg: LiveReply, transfer: Transferable[] = []) => (self as unknown as Worker).postMessage(msg, transfer);
const ready = init();
let session: LiveSession | undefined;

function flush(receivedMs: number) {
  if (!session) return;
  const rows = session.takeSamples();
  if (rows.length) post({ type: 'samples', rows, rowLength: session.rowLength, linkErrors: session.linkErrors, calibrated: session.calibrated, receivedMs }, [rows.buffer as ArrayBuffer]);
}

self.onmessage = async (event: MessageEvent<LiveRequest>) => {
  const req = event.data;
  await ready;
  try {
    switch (req.type) {
      case 'start':
        session?.free();
        session = new LiveSession(req.filter);
        break;
      case 'bytes': {
        if (!session) return;
        const messages = session.push(new Uint8Array(req.bytes)) as Record<string, unknown>[];
        if (messages.length) post({ type: 'messages', messages });
        flush(req.receivedMs);
        break;
      }
      case 'command': {
        session ??= new LiveSession('');
        const r = req.request;
        const bytes = r.kind === 'cal_set' ? session.calSet(r.calSeq, r.flags, Float32Array.from(r.coefficients)) : session.command(r.name);
        post({ type: 'frame', id: req.id, bytes, seq: session.lastSeq }, [bytes.buffer as ArrayBuffer]);
        break;
      }
      case 'stop':
        flush(NaN);
        session?.free();
        session = undefined;
        break;
    }
  } catch (err) {
    post({ type: 'error', message: err instanceof Error ? err.message : String(err) });
  }
};
