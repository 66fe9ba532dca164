// A log file written by the firmware's own code, dropped on the page: the whole device (app,
// simulated sensor, sd_log.c, the FAT32 driver) runs on the host and logs onto a mkfs.fat image
// (tests/e2e/firmware/sd-log-session.c); fsck.fat must find the image clean and mtools takes
// LOG00001.BIN out, as a user copies it off the card. The page's summary, replay and CSV export
// are checked against the protocol decoder's own reading of the file's frames.
// (The QEMU image has no SD card — its start_log answers NACK sd_error — so its recordings are
// the app's recordings of its stream, checked in live.e2e.test.ts.)
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { fusion } from '../web/wasm';
import { expectCsvMatchesDecoder } from './decoder-check';
import { buildSdLogSession, firmwareLog } from './firmware-log';
import { type App, dropFile, openApp, SCREENSHOT_DIR } from './harness.mjs';

const SECONDS = 8;

describe('a log written by the firmware onto a FAT32 image', () => {
  let app: App;
  let dir: string;
  let log: Uint8Array;
  beforeAll(async () => {
    dir = mkdtempSync(join(tmpdir(), 'marg-fwlog-'));
    log = firmwareLog(dir, buildSdLogSession(dir), 'LOG00001.BIN', SECONDS);
    app = await openApp();
  });
  afterAll(async () => {
    await app?.close();
    rmSync(dir, { recursive: true, force: true });
  });

  it('opens with the right summary, plays, and exports the decoder’s samples as CSV', async () => {
    // What the protocol decoder reads in the file.
    const frames = new fusion.ProtocolDecoder().push(log) as Record<string, unknown>[];
    expect(frames.slice(0, 3).map((m) => m.type)).toEqual(['log_start', 'device_info', 'calibration']);
    const info = frames[1];
    const samples = frames.filter((m) => m.type === 'sample');
    expect(samples.length).toBeGreaterThan(SECONDS * 100 - 5);

    const { page } = app;
    await page.waitForSelector('body[data-state=playing]', { timeout: 60_000 }); // the demo first
    await dropFile(page, 'LOG00001.BIN', log);
    await expect.poll(async () => await page.textContent('#source-name'), { timeout: 30_000 }).toBe('LOG00001.BIN');
    await page.waitForSelector('body[data-state=playing]', { timeout: 30_000 });
    const summary = (await page.textContent('#summary'))!;
    expect(summary).toMatch(/module log/);
    expect(summary).toContain(`firmware${(info.fw_version as number[]).join('.')}, serial ${info.serial}`);
    expect(summary).toContain(`${samples.length.toLocaleString('en')} at 100.0 Hz`);
    expect(summary).not.toMatch(/missing|gaps/);
    // A STATUS every second in the log (docs/protocol.md): the summary shows the battery track.
    expect(frames.filter((m) => m.type === 'status').length).toBeGreaterThanOrEqual(2);
    expect(summary).toMatch(/battery\s*3\.90 V → 3\.90 V/);
    expect(await page.locator('[data-role=damage]').count()).toBe(0);

    // Play: the replay moves on.
    const sampleA = Number(await page.getAttribute('body', 'data-sample'));
    await page.waitForTimeout(1000);
    expect(Number(await page.getAttribute('body', 'data-sample'))).toBeGreaterThan(sampleA);
    // Scrub into the spin, then export the module's own (on-board) orientation.
    await page.$eval('[data-role=time]', (el) => {
      (el as HTMLInputElement).value = '6';
      el.dispatchEvent(new Event('input'));
    });
    await page.selectOption('#source', 'on-board');
    await page.waitForSelector('body[data-source=on-board]');
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'firmware-log.png'), fullPage: true });
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export')]);
    expect(download.suggestedFilename()).toBe('LOG00001-on-board.csv');
    const lines = readFileSync(await download.path(), 'utf8')
      .trim()
      .split('\n');
    expect(lines[0]).toBe('t_s,q_w,q_x,q_y,q_z,yaw_deg,pitch_deg,roll_deg,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,mag_x,mag_y,mag_z,flags');
    const rows = lines.slice(1).map((l) => l.split(',').map(Number));
    expect(rows).toHaveLength(samples.length);

    // Row by row against the decoder: time and acceleration, then the on-board quaternion
    // (sensor-to-NWU in the file) turned into ENU.
    expectCsvMatchesDecoder(log, lines);
    const [c, s] = [Math.SQRT1_2, Math.SQRT1_2]; // q_ENU = [cos 45°, 0, 0, sin 45°] ⊗ q_NWU
    samples.forEach((m, k) => {
      const r = rows[k];
      const q = m.quat_wxyz as number[];
      const enu = [c * q[0] - s * q[3], c * q[1] - s * q[2], c * q[2] + s * q[1], c * q[3] + s * q[0]];
      const sign = Math.sign(enu[0] * r[1] + enu[1] * r[2] + enu[2] * r[3] + enu[3] * r[4]) || 1;
      for (let a = 0; a < 4; a++) expect(r[1 + a]).toBeCloseTo(sign * enu[a], 5);
    });
    // The simulated sensor spun about z at 45 °/s after 2 s: the on-board yaw follows.
    const yawAt = (tS: number) => rows.find((r) => r[0] >= tS)![5];
    const turned = (((yawAt(7) - yawAt(4) + 540) % 360) - 180 + 360) % 360; // 3 s × 45 °/s = 135°
    expect(turned).toBeGreaterThan(125);
    expect(turned).toBeLessThan(145);
    expect(app.consoleErrors).toEqual([]);
  });
});
