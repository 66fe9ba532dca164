// A log fused while it is read (the recordings worker's progressive loading): the parts shown
// while reading, put together, are the tracks of the finished recording, and those are the tracks
// of the same file read whole and fused after reading — bit for bit, whatever the chunking, with
// a damaged stretch in the middle reported at its offset.
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { runTool } from '../../scripts/run-tool.mjs';
import { readRecording } from '../../web/src/shared/read-recording';
import type * as WasmFusion from '../../web/src/wasm-pkg/wasm_fusion.js';
import { fusion } from './wasm';

const trial = fileURLToPath(new URL('../../../shared/broad/06_undisturbed_fast_rotation_A.csv.gz', import.meta.url));

/** A three-module log of 3 min (BROAD trial 06 at ≈ 95 Hz, by csv_to_log). */
function threeModuleLog(): Uint8Array {
  const file = join(mkdtempSync(join(tmpdir(), 'streamed-')), 'LOG3.BIN');
  runTool('csv_to_log', [trial, file, '--every', '3', '--nodes', '3', '--duration', '180']);
  return new Uint8Array(readFileSync(file));
}

/** `bytes` as a stream of `chunk`-byte pieces. */
function piecesOf(bytes: Uint8Array, chunk: number): ReadableStream<Uint8Array> {
  let at = 0;
  return new ReadableStream({
    pull(c) {
      if (at >= bytes.length) c.close();
      else c.enqueue(bytes.slice(at, at + chunk));
      at += chunk;
    },
  });
}

/** What the page receives while the file is read: per module, the parts concatenated. */
interface Shown {
  tS: number[];
  quat: number[];
  euler: number[];
  flags: number[];
}

async function readWhileFusing(bytes: Uint8Array, chunk: number, source: string) {
  const shown: Shown[] = [];
  const extents: number[] = [];
  const onRead = (reader: WasmFusion.RecordingReaderJs) => {
    for (let k = 0; k < reader.loadedModules; k++) {
      shown[k] ??= { tS: [], quat: [], euler: [], flags: [] };
      const s = shown[k];
      const from = s.flags.length;
      s.tS.push(...reader.loadedTS(k, from));
      s.quat.push(...reader.loadedQuaternions(k, from));
      s.euler.push(...reader.loadedEulerDeg(k, from));
      s.flags.push(...reader.loadedFlags(k, from));
    }
    if (shown.length) extents.push(shown[0].flags.length);
  };
  const rec = await readRecording(fusion, piecesOf(bytes, chunk), undefined, undefined, { filter: source, onRead });
  return { rec, shown, extents };
}

describe('a log fused while it is read', () => {
  const bytes = threeModuleLog();
  // A damaged stretch in the middle: 300 bytes of noise.
  const at = Math.floor(bytes.length / 2);
  for (let i = 0; i < 300; i++) bytes[at + i] = (i * 37 + 11) & 0xff;
  const source = fusion.filterNames()[0];

  it('shows parts that grow to the tracks of the whole file read and fused after reading', async () => {
    const whole = fusion.openRecording(bytes); // one piece, nothing fused while reading
    whole.completeSession();
    expect(whole.moduleCount).toBe(3);
    expect(whole.bytesSkipped).toBeGreaterThanOrEqual(300);
    for (const chunk of [4096, 65_537, 1 << 20]) {
      const { rec, shown, extents } = await readWhileFusing(bytes, chunk, source);
      rec.completeSession();
      // The damage is reported where it is, as when the file is read whole.
      expect(Array.from(rec.skippedRanges())).toEqual(Array.from(whole.skippedRanges()));
      expect(rec.framesDropped).toBe(whole.framesDropped);
      expect(extents.length).toBeGreaterThan(chunk < 1 << 20 ? 20 : 2); // it grew while reading
      for (let k = 0; k < 3; k++) {
        const n = whole.tS(k).length;
        expect(shown[k].flags.length, `module ${k}, chunks of ${chunk}`).toBe(n);
        const wholeQuat = whole.trackQuaternions(k, source); // fused now, after reading
        expect(Float32Array.from(shown[k].quat)).toEqual(wholeQuat);
        expect(Float32Array.from(shown[k].euler)).toEqual(whole.trackEulerDeg(k, source));
        expect(Uint16Array.from(shown[k].flags)).toEqual(whole.trackFlags(k, source));
        // The finished recording keeps the tracks fused while reading: the same.
        expect(rec.trackQuaternions(k, source)).toEqual(wholeQuat);
        // Its time axis: the module's own clock while reading, the session's once read.
        const clock = Float64Array.from(shown[k].tS);
        expect(clock[0]).toBe(0);
        const session = rec.tS(k);
        expect(session).toEqual(whole.tS(k));
        expect(session[n - 1] - session[0]).toBeCloseTo(clock[n - 1], 3);
      }
      rec.free();
    }
    whole.free();
  });

  it('plots what it has read while reading, the default source only', async () => {
    let checked = false;
    const onRead = (reader: WasmFusion.RecordingReaderJs) => {
      if (checked || reader.loadedModules < 3 || reader.loadedLength(2) < 1000) return;
      checked = true;
      const acc = reader.plot(2, 'acc', -Infinity, Infinity, 100); // t, x, y, z: min and max per bucket
      expect(acc.length).toBe(4 * 200);
      const last = acc[199];
      expect(last).toBeCloseTo(reader.loadedTS(2, reader.loadedLength(2) - 1)[0], 6); // up to what is read
      const euler = reader.plot(2, `euler:${source}`, 0, 5, 50);
      expect(euler.length).toBe(4 * 100);
      expect(reader.plotFlags(2, 0, 5, 50).length).toBe(100);
      expect(() => reader.plot(2, 'euler:madgwick', 0, 5, 50)).toThrow(/once the whole file is read/);
    };
    const rec = await readRecording(fusion, piecesOf(bytes, 65_536), undefined, undefined, { filter: source, onRead });
    expect(checked).toBe(true);
    rec.free();
  });
});
