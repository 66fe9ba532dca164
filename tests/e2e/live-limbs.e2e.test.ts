// The live limb against the real firmware: three QEMU modules (simulated sensors) on an arm,
// forearm and hand, connected in the Live tab, aligned in the Limbs tab from a reference pose held
// still, then moved by the simulator: the forearm rocks about the elbow's flexion axis, so the
// elbow flexes by a known amplitude while the other angles stay where they were.
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { runTool } from '../../scripts/run-tool.mjs';
import { type App, imageDifference, openApp, SCREENSHOT_DIR, startFirmwareBridge, startPacedStream } from './harness.mjs';
import { alignLiveArm, rockAmplitudeDeg as amplitudeDeg, FACING_DEG, poseArm, rock } from './live-arm.mjs';

type Bridge = Awaited<ReturnType<typeof startFirmwareBridge>>;

type Angles = Record<string, number>;

describe('live limb from three QEMU modules', () => {
  let app: App;
  const bridges: Bridge[] = [];

  /** The readout's nine angles ("elbow flexion" → degrees). */
  async function angles(): Promise<Angles> {
    // One line per joint: "elbow flexion 12.3°, abduction -0.4°, pronation 0.1°".
    const lines = await app.page.$$eval('#limb-readout div', (divs) => divs.map((d) => d.textContent ?? ''));
    const out: Angles = {};
    for (const line of lines) {
      const joint = line.split(' ')[0];
      for (const m of line.slice(joint.length).matchAll(/([a-z ]+?) (-?\d+\.\d)°/g)) out[`${joint} ${m[1].trim()}`] = Number(m[2]);
    }
    return out;
  }

  /** Largest |angle| of each readout angle over `ms` (read every 50 ms), and of elbow + wrist flexion. */
  async function extremes(ms: number): Promise<Angles> {
    const max: Angles = {};
    for (const end = Date.now() + ms; Date.now() < end; ) {
      const a = await angles();
      a['elbow + wrist flexion'] = a['elbow flexion'] + a['wrist flexion'];
      for (const [k, v] of Object.entries(a)) max[k] = Math.max(max[k] ?? 0, Math.abs(v));
      await app.page.waitForTimeout(50);
    }
    return max;
  }

  beforeAll(async () => {
    for (let k = 0; k < 3; k++) bridges.push(await startFirmwareBridge({ boardId: k + 1 }));
    await poseArm(bridges);
    app = await openApp();
  }, 120_000);
  afterAll(async () => {
    await app?.close();
    for (const b of bridges) await b.close();
  });

  it('aligns the arm from a still reference pose and follows the elbow as the forearm flexes', async () => {
    const { page } = app;
    await alignLiveArm(page, bridges);
    expect(await page.textContent('#limb-status')).toContain('Aligned from the reference pose');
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
    const movingShot = await views.screenshot({ path: join(SCREENSHOT_DIR, 'live-limbs-moving.png') });
    expect(await imageDifference(page, stillShot, movingShot)).toBeGreaterThan(0.2);
    expect(await page.locator('#limb-plot .uplot').count()).toBe(1);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-limbs.png'), fullPage: true });
    expect(app.consoleErrors).toEqual([]);
  });

  it('with a wrong facing direction the flexion shows as ab/adduction, until one flexion per joint refines the alignment', async () => {
    const { page } = app;
    await page.click('#tab-limbs');
    // Told east instead of north: the elbow's flexion axis is taken for the anterior axis.
    if ((await page.getAttribute('#limb-advanced', 'open')) === null) await page.click('#limb-advanced summary');
    await page.fill('#limb-facing', '0');
    await page.dispatchEvent('#limb-facing', 'change');
    await expect
      .poll(async () => await page.textContent('#limb-status'), { timeout: 10_000 })
      .toContain('Aligned again with the new settings');
    const wrong = await extremes(3000);
    console.log(`live, facing told 0° (true ${FACING_DEG}°), static alignment: ${JSON.stringify(wrong)}`);
    expect(wrong['elbow abduction']).toBeGreaterThan(15);

    // Refine: the arm rocks too (shoulder flexion), then the forearm's relative flexion (it is
    // rocking already, at another rate), then the hand rocks (wrist flexion).
    await page.click('#limb-live-refine');
    await page.waitForSelector('body[data-limb-live=refining]');
    expect(await page.textContent('#limb-live-step')).toContain('Flex the shoulder alone');
    await rock(bridges[0].url, 40);
    await page.waitForTimeout(4000);
    await page.click('#limb-live-next');
    expect(await page.textContent('#limb-live-step')).toContain('Flex the elbow alone');
    await page.waitForTimeout(4000);
    await page.click('#limb-live-next');
    expect(await page.textContent('#limb-live-step')).toContain('Flex the wrist alone');
    await rock(bridges[2].url, 200);
    await page.waitForTimeout(4000);
    await page.click('#limb-live-next');
    await page.waitForSelector('body[data-limb-live=aligned]', { timeout: 30_000 });
    const status = (await page.textContent('#limb-status')) ?? '';
    expect(status).toContain('one flexion per joint');
    const quality = [...status.matchAll(/(\d+) %/g)].map((m) => Number(m[1]));
    expect(quality).toHaveLength(3);
    for (const q of quality) expect(q).toBeGreaterThanOrEqual(90);
    const refined = await extremes(4000);
    console.log(`live refined (facing told 0°, true ${FACING_DEG}°): ${JSON.stringify(refined)}`);
    expect(refined['shoulder flexion']).toBeGreaterThan(amplitudeDeg(40) - 3);
    expect(refined['elbow flexion']).toBeGreaterThan(5);
    for (const name of [
      'shoulder abduction',
      'shoulder internal rotation',
      'elbow abduction',
      'elbow pronation',
      'wrist ulnar deviation',
      'wrist rotation',
    ]) {
      expect(refined[name], name).toBeLessThan(3);
    }
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-limbs-refined.png'), fullPage: true });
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
    // (The browser logs the virtual module's reconnect attempts.)
    expect(app.consoleErrors.filter((e) => !/WebSocket connection to .* failed/.test(e))).toEqual([]);
  });
});
