// The session id of a recorded file, read from its first bytes (gunzipped first) with
// wasm-fusion's `logSessionId` (docs/protocol.md, "Sessions"): worker logic, for the recordings
// worker to group files dropped together (`session-groups.ts`).
import type * as WasmFusion from '../wasm-pkg/wasm_fusion.js';
import { byteStream } from './read-recording';
import { NO_SESSION } from './session-groups';

type Fusion = Pick<typeof WasmFusion, 'logSessionId' | 'logSessionIdHeadLength'>;

/** The session id of a file from its first bytes (gunzipped first): NO_SESSION when it has none. */
export async function sessionIdOf(fusion: Fusion, file: Blob): Promise<number> {
  const want = fusion.logSessionIdHeadLength();
  const reader = (await byteStream(file)).getReader();
  const head = new Uint8Array(want);
  let n = 0;
  try {
    while (n < want) {
      const { value, done } = await reader.read();
      if (done) break;
      const take = Math.min(value.length, want - n);
      head.set(value.subarray(0, take), n);
      n += take;
    }
  } catch {
    return NO_SESSION; // a damaged .gz: the reader says what is wrong with it when it is opened
  } finally {
    void reader.cancel().catch(() => {});
  }
  const id = fusion.logSessionId(head.subarray(0, n));
  return id > 0 ? id : NO_SESSION;
}
