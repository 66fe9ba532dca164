// The SD card state reads the same in the self-test checklist (wire number) and in Record on
// modules (the STATUS decoder's name).
import { describe, expect, it } from 'vitest';
import { sdStateInWords } from '../../web/src/live/sd-card-state';
import { selfTestRows } from '../../web/src/live/self-test-view';

describe('sdStateInWords', () => {
  it('names a state by its wire number or its decoded name alike', () => {
    expect(sdStateInWords(0)).toBe('no SD card');
    expect(sdStateInWords('absent')).toBe('no SD card');
    expect(sdStateInWords(4)).toBe('card full');
    expect(sdStateInWords('full')).toBe('card full');
  });
  it('shows a state a newer module may send as itself', () => {
    expect(sdStateInWords(7)).toBe('sd_state 7');
    expect(sdStateInWords('sleeping')).toBe('sd_state sleeping');
  });
  it('is what the self-test checklist shows', () => {
    const rows = selfTestRows({ sd_state: 3, sd_state_result: 2 });
    expect(rows).toEqual([{ label: 'SD card', result: 2, value: 'card error' }]);
  });
});
