// The wizard's own logic (no WASM): which magnetometer points are kept, and the module's
// calibration block read from a CALIBRATION message and compared after read-back.
import { describe, expect, it } from 'vitest';
import { blockDifferences, blockOfMessage, countScales, IDENTITY_BLOCK } from '../../web/src/calibration/device-block';
import { MAX_MAG_POINTS, MagPoints } from '../../web/src/calibration/mag-points';

describe('MagPoints', () => {
  it('keeps a point only when it moved by 2 % of the field, and never NaN', () => {
    const p = new MagPoints();
    expect(p.add(1000, 0, 0)).toBe(true);
    expect(p.add(1010, 0, 0)).toBe(false); // 1 % of the field: a module held still adds nothing
    expect(p.add(1000, 30, 0)).toBe(true);
    expect(p.add(NaN, 0, 0)).toBe(false);
    expect(p.add(0, Infinity, 0)).toBe(false);
    expect(Array.from(p.points())).toEqual([1000, 0, 0, 1000, 30, 0]);
  });

  it('stops at its capacity', () => {
    const p = new MagPoints();
    for (let i = 0; i < MAX_MAG_POINTS + 100; i++) p.add(1000 * Math.cos(i), 1000 * Math.sin(i), (i % 7) * 100);
    expect(p.count).toBe(MAX_MAG_POINTS);
    expect(p.full).toBe(true);
    p.clear();
    expect(p.count).toBe(0);
  });
});

describe('device block', () => {
  const message = {
    type: 'calibration',
    cal_seq: 4,
    flags: 2,
    acc_x: [1, 0, 0, 0, 1, 0, 0, 0, 1, 0.1, 0.2, 0.3],
    acc_sigma_g: [0.003, 0.003, 0.003],
    gyr_offset: [12, -3, 4],
    gyr_sigma: [3, 3, 3],
    mag_mr: [1, 0, 0, 0, 1, 0, 0, 0, 1],
    mag_mr0: [100, null, 300], // a NaN on the wire arrives as null
  };

  it('is read from a CALIBRATION message in wire order', () => {
    const b = blockOfMessage(message);
    // A format-1 message reads as a format-2 block whose gyroscope matrix G is the identity.
    expect(b.coefficients).toHaveLength(42);
    expect(b.coefficients.slice(33)).toEqual([1, 0, 0, 0, 1, 0, 0, 0, 1]);
    expect(b.coefficients.slice(9, 12)).toEqual([0.1, 0.2, 0.3]);
    expect(b.coefficients.slice(15, 18)).toEqual([12, -3, 4]);
    expect(Number.isNaN(b.coefficients[31])).toBe(true);
    expect([b.flags, b.calSeq]).toEqual([2, 4]);
  });

  it('compares what was read back as the f32 the wire carries, exactly', () => {
    const sent = IDENTITY_BLOCK.coefficients.map((v, i) => v + i * 0.1);
    const back = sent.map(Math.fround);
    expect(blockDifferences(sent, back)).toEqual([]);
    back[7] = Math.fround(back[7] + 1e-6);
    back[20] = NaN;
    expect(blockDifferences(sent, back)).toEqual([7, 20]);
  });

  it('scales of the counts come from DEVICE_INFO', () => {
    const s = countScales({ acc_mg_per_lsb: 0.061, gyr_mdps_per_lsb: 8.75 });
    expect(s.rawPerG).toBeCloseTo(16393.4, 1);
    expect(s.radSPerRaw).toBeCloseTo(1.527e-4, 7);
  });
});
