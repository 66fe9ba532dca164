import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { type App, dropFile, dropFiles, imageDifference, openApp, SCREENSHOT_DIR } from './harness.mjs';

describe('app in headless Chromium', () => {
  let app: App;
  beforeAll(async () => {
    app = await openApp();
  });
  afterAll(async () => {
    await app?.close();
  });

  it('loads the WASM in a worker, fuses the demo recording and animates the module', async () => {
    const { page } = app;
    await page.waitForSelector('body[data-state=playing]', { timeout: 60_000 });
    expect(await page.getAttribute('body', 'data-wasm-version')).toMatch(/^\d+\.\d+\.\d+$/);
    await expect.poll(async () => await page.textContent('#summary')).toMatch(/11,429 at 95\.\d Hz/);
    expect(await page.textContent('#summary')).toMatch(/module log/);
    expect(await page.textContent('#summary')).toMatch(/battery\s*4\.10 V/);
    expect(await page.textContent('#credit')).toContain('CC BY 4.0');
    // Four plots (accelerometer, gyroscope, magnetometer, Euler angles) were drawn.
    expect(await page.locator('#plots .uplot').count()).toBe(4);

    // Jump into the movement phase, where the board turns.
    await page.$eval('[data-role=speed]', (el) => {
      (el as HTMLSelectElement).value = '8';
      el.dispatchEvent(new Event('change'));
    });
    await page.$eval('[data-role=time]', (el) => {
      (el as HTMLInputElement).value = '30';
      el.dispatchEvent(new Event('input'));
    });
    const view = page.locator('#board-view');
    const first = await view.screenshot({ path: join(SCREENSHOT_DIR, 'board-1.png') });
    const sampleA = Number(await page.getAttribute('body', 'data-sample'));
    await page.waitForTimeout(1500);
    const second = await view.screenshot({ path: join(SCREENSHOT_DIR, 'board-2.png') });
    const sampleB = Number(await page.getAttribute('body', 'data-sample'));
    expect(sampleB).toBeGreaterThan(sampleA);
    // The board moved: the two renders differ clearly (the background alone would give 0).
    expect(await imageDifference(page, first, second)).toBeGreaterThan(0.5);
    const euler = await page.textContent('[data-role=euler]');
    expect(euler).toMatch(/-?\d+\.\d°/);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'app.png') });
    expect(app.consoleErrors).toEqual([]);
  });

  it('switches the orientation source, compares two, and exports the zoomed range as CSV', async () => {
    const { page } = app;
    await page.selectOption('#source', 'madgwick');
    await page.waitForSelector('body[data-source=madgwick]');
    expect(await page.textContent('#plots')).toContain('Euler angles from madgwick');
    await page.selectOption('#compare', 'on-board');
    await page.waitForSelector('body[data-compare=on-board]');
    expect(await page.locator('#plots .uplot').count()).toBe(5);
    // Our Madgwick and the "on-board" one (Madgwick on the same quantised samples) agree closely.
    const mean = Number(await page.getAttribute('#summary', 'data-mean-difference-deg'));
    expect(mean).toBeLessThan(1);
    await expect.poll(async () => await page.textContent('[data-role=error]')).toMatch(/difference to on-board: \d+\.\d°/);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'compare.png'), fullPage: true });
    const exportCsv = async () => {
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export')]);
      expect(download.suggestedFilename()).toBe('DEMO0001-madgwick.csv');
      return readFileSync(await download.path(), 'utf8')
        .trim()
        .split('\n');
    };
    const lines = await exportCsv();
    expect(lines[0]).toMatch(
      /^t_s,q_w,q_x,q_y,q_z,yaw_deg,pitch_deg,roll_deg,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,mag_x,mag_y,mag_z,flags$/,
    );
    expect(lines.length - 1).toBe(11_429);
    // Drag across the first plot from 1/3 to 1/2 of its width: all plots zoom to exactly that part
    // of the time axis drawn (checked to 0.5 % of the span), and export then holds that range. (A
    // drag that lands while the page is busy can be missed, as by a user: drag again. A late zoom
    // of a missed-looking drag changes the axis: the expected range is taken from the axis drawn
    // when each drag starts.)
    const axis = async () => ((await page.getAttribute('#plots', 'data-axis-s')) ?? '').split(':').map(Number);
    let expected: number[] = [];
    for (let attempt = 0; attempt < 3; attempt++) {
      await page.waitForTimeout(300);
      await page.evaluate(() => delete document.body.dataset.zoom);
      const [lo, hi] = await axis();
      expected = [lo + ((hi - lo) * 1) / 3, lo + ((hi - lo) * 1) / 2, hi - lo];
      const box = (await page.locator('#plots .u-over').first().boundingBox())!;
      await page.mouse.move(box.x + box.width / 3, box.y + box.height / 2);
      await page.mouse.down();
      await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2, { steps: 5 });
      await page.mouse.up();
      const zoomed = await page
        .waitForFunction(() => document.body.dataset.zoom !== undefined, undefined, { timeout: 3000 })
        .then(
          () => true,
          () => false,
        );
      if (zoomed) break;
    }
    const [from, to] = ((await page.getAttribute('body', 'data-zoom')) ?? '').split(':').map(Number);
    expect(Math.abs(from - expected[0])).toBeLessThan(0.005 * expected[2]);
    expect(Math.abs(to - expected[1])).toBeLessThan(0.005 * expected[2]);
    expect(await axis()).toEqual([expect.closeTo(from, 1), expect.closeTo(to, 1)]); // the plots show that range
    const zoomed = await exportCsv();
    const times = zoomed.slice(1).map((l) => Number(l.split(',')[0]));
    expect(times[0]).toBeGreaterThanOrEqual(from);
    expect(times[times.length - 1]).toBeLessThanOrEqual(to);
    expect(times.length).toBeGreaterThan(0.9 * (to - from) * 95);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'zoomed.png'), fullPage: true });
  });

  it('opens a dropped log file with damage and reports what was skipped', async () => {
    const { page } = app;
    const bytes = readFileSync('web/public/demo/DEMO0001.BIN');
    const damaged = Buffer.from(bytes.subarray(0, bytes.length - 10));
    damaged[50_000] ^= 0xff;
    await dropFile(page, 'LOG00042.BIN', damaged);
    await expect.poll(async () => await page.textContent('#source-name')).toBe('LOG00042.BIN');
    const damage = await page.textContent('[data-role=damage]');
    expect(damage).toContain(`of ${damaged.length.toLocaleString('en')} bytes could not be read`);
    expect(damage).toMatch(/the file ends inside a frame/);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'damaged-log.png'), fullPage: true });
  });

  it('opens the logs of several modules of one session together, aligned at their starts', async () => {
    const { page } = app;
    const demo = readFileSync('web/public/demo/DEMO0001.BIN');
    const shorter = demo.subarray(0, 400_000); // a module whose log ends earlier
    await dropFiles(page, [
      { name: 'ARM.BIN', bytes: demo },
      { name: 'FOREARM.BIN', bytes: shorter },
      { name: 'HAND.BIN', bytes: demo },
    ]);
    await expect.poll(async () => await page.textContent('#source-name')).toBe('ARM.BIN + FOREARM.BIN + HAND.BIN');
    await page.waitForSelector('body[data-state=playing]'); // the first file's part may play before all are read
    const options = await page.locator('#module option').allTextContents();
    expect(options).toEqual(['ARM.BIN node 1', 'FOREARM.BIN node 1', 'HAND.BIN node 1']);
    expect(await page.isVisible('#module')).toBe(true);
    await page.selectOption('#module', '1');
    await expect.poll(async () => await page.textContent('#summary')).toMatch(/samples\s*[\d,]+ at 95\.\d Hz, (6|7)\d\.\d s/);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'three-files.png') });
  });

  it('reports a file that is not a recording and keeps the current one playing', async () => {
    const { page } = app;
    await page.setInputFiles('#open-file', { name: 'notes.csv', mimeType: 'text/csv', buffer: Buffer.from('hello,world\n1,2\n') });
    await page.waitForSelector('body[data-state=error]');
    expect(await page.textContent('#status')).toMatch(
      /Could not open notes\.csv: the columns are not a layout the app knows, and it cannot be mapped: .*fewer than two rows/,
    );
    const a = Number(await page.getAttribute('body', 'data-sample'));
    await page.waitForTimeout(300);
    expect(Number(await page.getAttribute('body', 'data-sample'))).not.toBe(a);
  });

  it('refuses a 2 GB sparse file picked from disk at once, and keeps the current recording playing', async () => {
    const { page } = app;
    const dir = mkdtempSync(join(tmpdir(), 'marg-2gb-'));
    const path = join(dir, 'CARD.IMG');
    execFileSync('truncate', ['-s', '2G', path]); // 2 GiB of zeros, no disk space used
    try {
      const t0 = Date.now();
      await page.setInputFiles('#open-file', path); // the browser reads it from disk, as a user's pick
      await page.waitForSelector('body[data-state=error]', { timeout: 30_000 });
      const ms = Date.now() - t0;
      expect(await page.textContent('#status')).toMatch(/Could not open CARD\.IMG: the file is neither a module log nor a CSV text file/);
      console.log(`2 GiB sparse file picked: refused in ${ms} ms`);
      expect(ms).toBeLessThan(10_000);
      const a = Number(await page.getAttribute('body', 'data-sample'));
      await page.waitForTimeout(300);
      expect(Number(await page.getAttribute('body', 'data-sample'))).not.toBe(a);
      expect(app.consoleErrors).toEqual([]);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  });
});
