// A large log plays before it is loaded: the recordings worker decodes and fuses it as it reads
// it and sends the first part ahead; the loaded extent grows to the end, a seek past it stops at
// it with a note, and the whole recording then plays with its summary.
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { runTool } from '../../scripts/run-tool.mjs';
import { type App, openApp } from './harness.mjs';

const trial = fileURLToPath(new URL('../../../shared/broad/06_undisturbed_fast_rotation_A.csv.gz', import.meta.url));

describe('a large log, loaded progressively', () => {
  let app: App;
  let bytes: Uint8Array;
  beforeAll(async () => {
    // Three modules × 40 min (BROAD trial 06 at ≈ 95 Hz, looped): 40 MB.
    const file = join(mkdtempSync(join(tmpdir(), 'progressive-')), 'LOG3X40M.BIN');
    runTool('csv_to_log', [trial, file, '--every', '3', '--nodes', '3', '--duration', '2400']);
    bytes = new Uint8Array(readFileSync(file));
    app = await openApp();
  }, 120_000);
  afterAll(async () => {
    await app?.close();
  });

  it('plays the first part while the rest loads, and the loaded extent grows to the end', async () => {
    const { page } = app;
    await page.waitForSelector('body[data-state=playing]', { timeout: 60_000 }); // the demo
    await page.evaluate(async (b64) => {
      const buf = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      (window as unknown as { __file: File }).__file = new File([buf], 'LOG3X40M.BIN');
    }, Buffer.from(bytes).toString('base64'));
    const seen = await page.evaluate(
      () =>
        new Promise<{ states: string[]; extents: string[]; note: string; clampedS: number; endS: number }>((done) => {
          const states: string[] = [];
          const extents: string[] = [];
          let note = '';
          let clampedS = Number.NaN;
          let endS = Number.NaN;
          new MutationObserver((_, obs) => {
            const { state, loadedS } = document.body.dataset;
            if (states.at(-1) !== state) states.push(state ?? '');
            if (loadedS && extents.at(-1) !== loadedS) extents.push(loadedS);
            if (state === 'streaming' && !note) {
              // Seek to the estimated end: it stops at what is loaded, with a note.
              const slider = document.querySelector('[data-role=time]') as HTMLInputElement;
              endS = Number(slider.max);
              slider.value = slider.max;
              slider.dispatchEvent(new Event('input'));
              note = document.querySelector('[data-role=loaded]')?.textContent ?? '';
              clampedS = Number(slider.value);
            }
            if (state === 'playing' || state === 'error') {
              obs.disconnect();
              done({ states, extents, note, clampedS, endS });
            }
          }).observe(document.body, { attributes: true, attributeFilter: ['data-state', 'data-loaded-s'] });
          const dt = new DataTransfer();
          dt.items.add((window as unknown as { __file: File }).__file);
          document.body.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
        }),
    );
    expect(seen.states).toEqual(['loading', 'streaming', 'playing']);
    expect(seen.note).toMatch(/loaded up to [\d.]+ s: the rest is still being read/);
    expect(seen.clampedS).toBeLessThan(seen.endS - 60); // stopped well before the estimated end
    // The extent grew while loading, then the whole recording ("all") was in.
    const numbers = seen.extents.filter((e) => e !== 'all').map(Number);
    expect(numbers.length).toBeGreaterThanOrEqual(2);
    for (let k = 1; k < numbers.length; k++) expect(numbers[k]).toBeGreaterThanOrEqual(numbers[k - 1]);
    expect(numbers[0]).toBeLessThan(1200);
    expect(numbers.at(-1)).toBeGreaterThan(2000);
    expect(seen.extents.at(-1)).toBe('all');
    // The estimated length the slider spanned was the recording's (within 5 %).
    expect(seen.endS).toBeGreaterThan(2400 * 0.95 - 60);
    expect(seen.endS).toBeLessThan(2400 * 1.05);
    // Once loaded: the summary of the whole file, all modules, and playing goes on.
    expect(await page.textContent('#summary')).toMatch(/samples\s*2[23]\d,\d{3} at 95\.\d Hz/);
    expect(await page.locator('#module option').count()).toBe(3);
    const a = Number(await page.getAttribute('body', 'data-sample'));
    await page.waitForTimeout(500);
    expect(Number(await page.getAttribute('body', 'data-sample'))).not.toBe(a);
    expect(app.consoleErrors).toEqual([]);
  }, 120_000);
});
