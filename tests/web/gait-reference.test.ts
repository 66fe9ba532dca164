// Gait events and stride lengths from real foot-mounted IMUs against motion capture
// (scripts/gait-reference.mjs: gaitmap's example walks, fetched from PyPI): every reference event
// of each foot found, the events and stride lengths as close as measured when this test was
// written (docs/body.md), the placement found from the data, and never an empty report — so a
// change that makes the gait detection worse on real data fails here even if the synthetic walks
// still pass. Datasets that are not fetched from a registry (IPOL 2023) are not required here.
import { execFileSync } from 'node:child_process';
import { beforeAll, describe, expect, it } from 'vitest';

type Match = { reference: number; matched: number; missed: number; extra: number; medianAbsMs: number; meanMs: number; maxAbsMs: number };
type Dataset = {
  name: string;
  unavailable?: string;
  failures: unknown[];
  ambiguous: number;
  placementsFound: Record<string, number>;
  perRecording: { id: string; placement: string; heelStrike: Match; toeOff?: Match }[];
  strides?: { reference: number; matched: number; lengthMedianAbsPct: number; lengthMedianAbsCm: number; speedMedianAbsPct: number };
};

describe('gait on real walks against motion capture', () => {
  let results: Dataset[] = [];
  beforeAll(() => {
    results = JSON.parse(
      execFileSync('node', ['scripts/gait-reference.mjs', '--json'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] }),
    ) as Dataset[];
  }, 600_000);
  const dataset = (name: string) => {
    const d = results.find((r) => r.name === name);
    if (!d || d.unavailable) throw new Error(`${name}: ${d?.unavailable ?? 'not in the benchmark'}`);
    return d;
  };

  it('lateral shoe (gaitmap example walk): every heel strike and toe off of both feet, within 30 ms (median), placement found', () => {
    const d = dataset('gaitmap-lateral');
    expect(d.perRecording).toHaveLength(2);
    expect(d.failures).toEqual([]);
    expect(d.ambiguous).toBe(0);
    for (const r of d.perRecording) {
      expect(r.placement, r.id).toBe('lateral');
      for (const [name, m] of [
        ['heel strike', r.heelStrike],
        ['toe off', r.toeOff],
      ] as const) {
        if (!m) throw new Error(`${r.id}: no ${name} reference`);
        expect(m.reference, `${r.id} ${name}`).toBeGreaterThan(25);
        expect(m.missed, `${r.id} ${name} missed`).toBe(0);
        expect(m.extra, `${r.id} ${name} extra`).toBeLessThanOrEqual(1);
        expect(m.medianAbsMs, `${r.id} ${name} median error`).toBeLessThan(30);
      }
    }
  });

  it('lateral shoe: stride length within 3 % or 4 cm and speed within 3 % of the heel marker (medians)', () => {
    const s = dataset('gaitmap-lateral').strides;
    if (!s) throw new Error('no reference strides');
    expect(s.reference).toBeGreaterThan(50);
    expect(s.matched).toBeGreaterThanOrEqual(s.reference - 2);
    expect(Math.min(s.lengthMedianAbsPct / 3, s.lengthMedianAbsCm / 4)).toBeLessThanOrEqual(1);
    expect(s.speedMedianAbsPct).toBeLessThanOrEqual(3);
  });

  it('4 × 10 m walk (gaitmap): every motion-capture heel strike found, as a foot', () => {
    const d = dataset('gaitmap-4x10');
    expect(d.failures).toEqual([]);
    expect(d.placementsFound.shank ?? 0).toBe(0);
    for (const r of d.perRecording) {
      expect(r.heelStrike.reference, r.id).toBeGreaterThan(8);
      expect(r.heelStrike.missed, `${r.id} missed`).toBe(0);
      expect(r.heelStrike.medianAbsMs, `${r.id} median error`).toBeLessThan(30);
    }
  });
});
