// The live limb against the real firmware: three QEMU modules (simulated sensors) on an arm,
// forearm and hand, connected in the Live tab, aligned in the Limbs tab from a reference pose held
// still (the facing direction typed in), then moved by the simulator: the forearm rocks about the
// elbow's flexion axis, so the elbow flexes by a known amplitude while the other angles stay where
// they were; the gait of a live foot module; a module going away. The guided session (still pose
// and flexions found by themselves, nothing typed) is live-limbs-guided.e2e.test.ts.
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { runTool } from '../../scripts/run-tool.mjs';
import { type App, type DeviceBridge, imageDifference, openApp, SCREENSHOT_DIR, startPacedStream } from './harness.mjs';
import {
  alignLiveArm,
  rockAmplitudeDeg as amplitudeDeg,
  poseArm,
  readoutAngles,
  readoutExtremes,
  rock,
  startArmModules,
} from './live-arm.mjs';

type Angles = Record<string, number>;

describe('live limb from three QEMU modules', () => {
  let app: App;
  let bridges: DeviceBridge[] = [];

  /** Largest |angle| of each readout angle over `ms`, and of elbow + wrist flexion. */
  const extremes = (ms: number): Promise<Angles> =>
    readoutExtremes(app.page, ms, (a: Angles) => ({ ...a, 'elbow + wrist flexion': a['elbow flexion'] + a['wrist flexion'] }));

  beforeAll(async () => {
    bridges = await startArmModules();
    app = await openApp();
  }, 120_000);
  afterAll(async () => {
    await app?.close();
    for (const b of bridges) await b.close();
  });

  it('aligns the arm from a still reference pose and follows the elbow as the forearm flexes', async () => {
    const { page } = app;
    // Still in the arm poses first: a retry comes after the forearm rocked.
    await poseArm(bridges);
    await alignLiveArm(page, bridges);
    expect(await page.textContent('#limb-status')).toContain('Aligned from the still pose');
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-limb-live-poses')), { timeout: 10_000 }).toBeGreaterThan(30);
    // In the reference pose every angle is zero.
    const still = await extremes(1000);
    for (const [name, v] of Object.entries(still)) expect(v, name).toBeLessThan(1.5);
    const views = page.locator('.limb-main');
    const stillShot = await views.screenshot({ path: join(SCREENSHOT_DIR, 'live-limbs-reference.png') });

    // The forearm rocks about its flexion axis; the hand stays still in space, so the wrist
    // flexes the other way by as much.
    const rateDps = 120;
    await rock(bridges[1].url, rateDps);
    await page.waitForTimeout(1000);
    const moving = await extremes(4500);
    const amp = amplitudeDeg(rateDps);
    console.log(
      `live elbow: amplitude ${moving['elbow flexion'].toFixed(1)}° (simulated ${amp.toFixed(1)}°); largest other angles: ${JSON.stringify(moving)}`,
    );
    expect(moving['elbow flexion']).toBeGreaterThan(amp - 3);
    expect(moving['elbow flexion']).toBeLessThan(amp + 2);
    expect(moving['wrist flexion']).toBeGreaterThan(amp - 3);
    expect(moving['elbow + wrist flexion']).toBeLessThan(2);
    for (const name of [
      'shoulder flexion',
      'shoulder abduction',
      'shoulder internal rotation',
      'elbow abduction',
      'elbow pronation',
      'wrist ulnar deviation',
      'wrist rotation',
    ]) {
      expect(moving[name], name).toBeLessThan(2);
    }
    // The moving view is taken near a turning point of the rocking (the forearm passes through its
    // reference pose twice a period, where it looks as it did in the still view).
    await expect
      .poll(async () => Math.abs((await readoutAngles(page))['elbow flexion'] ?? 0), { timeout: 5000, interval: 20 })
      .toBeGreaterThan(0.7 * amp);
    const movingShot = await views.screenshot({ path: join(SCREENSHOT_DIR, 'live-limbs-moving.png') });
    expect(await imageDifference(page, stillShot, movingShot)).toBeGreaterThan(0.2);
    expect(await page.locator('#limb-plot .uplot').count()).toBe(1);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-limbs.png'), fullPage: true });
    expect(app.consoleErrors).toEqual([]);
  });

  it('shows the gait of a walking foot module while it walks', async () => {
    const { page } = app;
    // The crate's simulated walk (normal speed: strides of 1.08 s ± 3 %) written as a module log
    // and played back in real time as a fourth live module.
    const dir = mkdtempSync(join(tmpdir(), 'live-gait-'));
    runTool('body_accuracy', ['--walk-csv', join(dir, 'walk.csv'), '100', 'normal'], { stdio: 'ignore' });
    runTool('csv_to_log', [join(dir, 'walk.csv'), join(dir, 'WALK.BIN')], { stdio: 'ignore' });
    const rows100Hz = readFileSync(join(dir, 'walk.csv'), 'utf8').trim().split('\n').length - 1;
    const durationS = rows100Hz / 100;
    const walk = await startPacedStream(readFileSync(join(dir, 'WALK.BIN')), durationS);
    try {
      const url = `ws://127.0.0.1:${(walk.address() as { port: number }).port}`;
      await page.click('#tab-live');
      await page.fill('#virtual-url', url);
      await page.click('#connect-virtual');
      await page.click('#tab-limbs');
      await page.selectOption('#limb-source', 'live');
      await page.selectOption('#limb-kind', 'lower');
      await page.dispatchEvent('#limb-kind', 'change');
      await expect
        .poll(
          async () =>
            await page.$eval(
              '#limb-live-module-2',
              (s, u) => [...(s as HTMLSelectElement).options].some((o) => o.text.includes(u as string)),
              url,
            ),
          { timeout: 20_000 },
        )
        .toBe(true);
      const value = await page.$eval(
        '#limb-live-module-2',
        (s, u) => [...(s as HTMLSelectElement).options].find((o) => o.text.includes(u as string))!.value,
        url,
      );
      await page.selectOption('#limb-live-module-2', value);
      // Re-analysed every 3 s over the last minute: strides appear as the walk goes on.
      await expect
        .poll(async () => await page.locator('#limb-gait-table tbody tr').count(), { timeout: 40_000, interval: 1000 })
        .toBeGreaterThanOrEqual(8);
      const rows = await page.$$eval('#limb-gait-table tbody tr', (trs) =>
        trs.map((tr) => [...tr.querySelectorAll('td')].map((td) => Number(td.textContent))),
      );
      const strideS = rows.map((r) => r[5]).filter(Number.isFinite);
      const heelStrikes = rows.map((r) => r[1]);
      console.log(`live gait: ${rows.length} strides, stride times ${strideS.map((x) => x.toFixed(2)).join(' ')} s`);
      expect(heelStrikes.every((t, i) => i === 0 || t > heelStrikes[i - 1])).toBe(true);
      for (const t of strideS) {
        expect(t).toBeGreaterThan(1.08 * 0.9);
        expect(t).toBeLessThan(1.08 * 1.1);
      }
      expect(await page.textContent('#limb-gait-table')).toContain('last 60 s');
      await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-limbs-gait.png'), fullPage: true });
      expect(app.consoleErrors).toEqual([]);
    } finally {
      walk.close();
    }
  });

  it('names a module that goes away and holds the last pose', async () => {
    const { page } = app;
    await page.click('#tab-limbs');
    // Still again (rocking at 0 °/s), aligned again, then the hand's module stops.
    await Promise.all(bridges.map((b) => rock(b.url, 0)));
    await alignLiveArm(page, bridges);
    await bridges[2].close();
    await page.waitForSelector('body[data-limb-live-silent=hand]', { timeout: 10_000 });
    expect(await page.textContent('#limb-status')).toMatch(/no samples from the hand module/);
    // The other two go on: the pose count still grows (the hand's last orientation is held).
    const poses = Number(await page.getAttribute('body', 'data-limb-live-poses'));
    await page.waitForTimeout(1000);
    expect(Number(await page.getAttribute('body', 'data-limb-live-poses'))).toBeGreaterThan(poses);
    // Disconnected in the Live tab, the modules leave the list: the live limb starts again (its
    // tracks would otherwise go on with whichever module is chosen next).
    await page.click('#tab-live');
    await page.click('#disconnect');
    await page.click('#tab-limbs');
    await page.waitForSelector('body[data-limb-live=idle]', { timeout: 10_000 });
    expect(await page.textContent('#limb-status')).toContain('modules changed');
    // (The browser logs the virtual module's reconnect attempts.)
    expect(app.consoleErrors.filter((e) => !/WebSocket connection to .* failed/.test(e))).toEqual([]);
  });
});
