// Log files of several sessions dropped at once, written by the firmware's own code (app,
// simulated sensor, sd_log.c, the FAT32 driver on the host, as in firmware-logs.e2e.test.ts):
// two modules started with one `start_log_session` id, one of another session, one of a plain
// `start_log` and a CSV. The page opens the two of one session together (one time base, in the
// Recordings and the Limbs tab), lists every session of the drop, and opens another on a click.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { buildSdLogSession, firmwareLog } from './firmware-log';
import { type App, dropFiles, openApp, SCREENSHOT_DIR } from './harness.mjs';

describe('log files of several sessions dropped at once', () => {
  let app: App;
  let dir: string;
  const files: { name: string; bytes: Uint8Array }[] = [];
  beforeAll(async () => {
    dir = mkdtempSync(join(tmpdir(), 'marg-sessions-'));
    const tool = buildSdLogSession(dir);
    // In drop order: the unrelated files first, so the session is found by its id and not by its place.
    files.push({ name: 'PLAIN.BIN', bytes: firmwareLog(dir, tool, 'PLAIN.BIN', 4) });
    files.push({ name: 'THIGH.BIN', bytes: firmwareLog(dir, tool, 'THIGH.BIN', 6, '5ec00001') });
    files.push({ name: 'OTHER.BIN', bytes: firmwareLog(dir, tool, 'OTHER.BIN', 5, '5ec00002') });
    files.push({
      name: 'notes.csv',
      bytes: new TextEncoder().encode('t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,0,0,9.81,0,0,0\n0.01,0,0,9.81,0,0,0\n'),
    });
    files.push({ name: 'SHANK.BIN', bytes: firmwareLog(dir, tool, 'SHANK.BIN', 6, '5ec00001') });
    app = await openApp();
  });
  afterAll(async () => {
    await app?.close();
    rmSync(dir, { recursive: true, force: true });
  });

  it('opens the files of one session together, lists the others, and opens another session on a click', async () => {
    const { page } = app;
    await page.waitForSelector('body[data-state=playing]', { timeout: 60_000 }); // the demo first
    await dropFiles(page, files);
    await expect
      .poll(async () => await page.getAttribute('body', 'data-dropped-sessions'), { timeout: 30_000 })
      .toBe('5ec00001:THIGH.BIN+SHANK.BIN 5ec00002:OTHER.BIN none:PLAIN.BIN+notes.csv');
    await expect.poll(async () => await page.textContent('#source-name'), { timeout: 30_000 }).toBe('THIGH.BIN + SHANK.BIN');
    await page.waitForSelector('body[data-state=playing]', { timeout: 30_000 });
    const summary = (await page.textContent('#summary'))!;
    // Both modules on one time base, their file's session named.
    expect(summary).toContain('session 5ec00001');
    expect(summary).not.toContain('5ec00002');
    expect(await page.locator('#module option').count()).toBe(2);
    const listed = await page.$$eval('#dropped-sessions [data-session]', (rows) =>
      rows.map((r) => `${r.getAttribute('data-session')} ${r.textContent?.replace(/\s+/g, ' ').trim()}`),
    );
    expect(listed).toEqual([
      '5ec00001 session 5ec00001: THIGH.BIN, SHANK.BIN shown',
      '5ec00002 session 5ec00002: OTHER.BIN Open',
      'none files without a session id: PLAIN.BIN, notes.csv Open',
    ]);
    // The Limbs tab loads the same session.
    expect(await page.textContent('#limb-status')).toContain('2 files: THIGH.BIN, SHANK.BIN');
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'session-files.png'), fullPage: true });

    await page.click('#dropped-sessions [data-session="5ec00002"] [data-action=open-session]');
    await expect.poll(async () => await page.textContent('#source-name'), { timeout: 30_000 }).toBe('OTHER.BIN');
    await page.waitForSelector('body[data-state=playing]', { timeout: 30_000 });
    expect(await page.textContent('#summary')).toContain('session 5ec00002');
    expect(await page.textContent('#limb-status')).toContain('1 file: OTHER.BIN');
    expect(app.consoleErrors).toEqual([]);
  });
});
