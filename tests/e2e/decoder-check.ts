// The app's CSV export of a log compared with the protocol decoder's own reading of the log's
// frames (wasm-fusion's ProtocolDecoder in Node): one row per SAMPLE, time from the device's µs,
// acceleration from the raw counts and DEVICE_INFO's scale factor.
import { expect } from 'vitest';
import { fusion } from '../web/wasm';

const G = 9.80665;

/** Checks `csvLines` (header first) against `log`; returns the decoded samples. */
export function expectCsvMatchesDecoder(log: Uint8Array, csvLines: string[]): Record<string, unknown>[] {
  const frames = new fusion.ProtocolDecoder().push(log) as Record<string, unknown>[];
  const info = frames.find((m) => m.type === 'device_info')!;
  const samples = frames.filter((m) => m.type === 'sample');
  const rows = csvLines.slice(1).map((l) => l.split(',').map(Number));
  expect(rows).toHaveLength(samples.length);
  const t0 = Number(samples[0].t_us);
  const accScale = (Number(info.acc_mg_per_lsb) / 1000) * G;
  samples.forEach((m, k) => {
    expect(rows[k][0]).toBeCloseTo((Number(m.t_us) - t0) / 1e6, 5);
    const acc = m.acc as number[];
    for (let a = 0; a < 3; a++) expect(rows[k][8 + a]).toBeCloseTo(acc[a] * accScale, 3);
  });
  return samples;
}
