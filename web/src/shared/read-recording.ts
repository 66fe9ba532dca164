// Reading a recorded file into wasm-fusion's RecordingReaderJs, in chunks as the bytes arrive (so a
// large file is never copied whole, and one refused from its head is not read further): the
// recordings worker's and the limbs worker's. Plain functions over a loaded wasm-fusion package
// (the app's or the limbs package, which has the same reader), so Node tests run the same code.
import type * as WasmFusion from '../wasm-pkg/wasm_fusion.js';
import type { ColumnProposal } from './column-proposal';

export type { ColumnProposal };

type Fusion = typeof WasmFusion;
type RecordingJs = WasmFusion.RecordingJs;
type RecordingReaderJs = WasmFusion.RecordingReaderJs;

/** Fuse a log's modules with `filter` as they are read (`RecordingReaderJs.fuseWhileReading`),
 * and show what was read: `onRead` is called after each piece of the stream with the reader, and
 * once more with `last` when everything is read (before the reader is finished). */
export interface ReadWhileFusing {
  filter: string;
  onRead: (reader: RecordingReaderJs, last: boolean) => void | Promise<void>;
}

/** Bytes handed to WASM at a time: large files are never copied whole. */
const CHUNK_BYTES = 4 << 20;

/** The bytes of a file, gunzipped when they are gzip (.gz), as a stream of chunks. */
export async function byteStream(file: Blob): Promise<ReadableStream<Uint8Array>> {
  const head = new Uint8Array(await file.slice(0, 2).arrayBuffer());
  const raw = file.stream();
  return head[0] === 0x1f && head[1] === 0x8b ? raw.pipeThrough(new DecompressionStream('gzip')) : raw;
}

/** A CSV needs a column mapping the caller has not given: ask the user (the guess is in `proposal`). */
export class ColumnMappingNeeded extends Error {
  constructor(readonly proposal: ColumnProposal) {
    super('the columns of this CSV need a mapping');
  }
}

/** Feed a stream into a recording reader; `onBytes` gets the running count. A CSV no importer
 * knows is read with `mappingFor(its header line)`; without one it throws `ColumnMappingNeeded`
 * (or, when `mappingFor` is not given or the file cannot be mapped, the reader's error saying why). */
export async function readRecording(
  fusion: Fusion,
  stream: ReadableStream<Uint8Array>,
  onBytes?: (n: number) => void,
  mappingFor?: (headerLine: string) => string | undefined,
  whileFusing?: ReadWhileFusing,
): Promise<RecordingJs> {
  const reader = new fusion.RecordingReaderJs();
  try {
    if (whileFusing) reader.fuseWhileReading(whileFusing.filter);
    const source = stream.getReader();
    for (;;) {
      const { done, value } = await source.read();
      if (done) break;
      for (let off = 0; off < value.length; off += CHUNK_BYTES) reader.push(value.subarray(off, off + CHUNK_BYTES));
      onBytes?.(reader.bytesRead);
      await whileFusing?.onRead(reader, false);
      if (reader.done) {
        // Refused from its head, or the sample budget is spent: the rest of a huge file is not read.
        await source.cancel();
        break;
      }
    }
    await whileFusing?.onRead(reader, true);
    const json = mappingFor ? reader.columnProposal() : undefined;
    if (json && mappingFor) {
      const proposal = JSON.parse(json) as ColumnProposal;
      const mapping = mappingFor(proposal.headerLine);
      if (mapping) return reader.finishWithMapping(mapping);
      if (!proposal.problem) throw new ColumnMappingNeeded(proposal);
    }
    return reader.finish();
  } finally {
    reader.free();
  }
}
