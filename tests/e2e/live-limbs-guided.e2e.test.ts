// The guided live limb against the real firmware, from connect to the limb drawn with nothing
// typed and no step clicked through: three QEMU modules (simulated sensors) on an arm, forearm and
// hand. The Limbs tab's live source chooses the first three modules streaming, finds the still
// pose by itself (saying which module moves while one does), then each joint's lone flexion as
// the simulator flexes them in turn (all three modules rocking in phase: the shoulder; forearm
// and hand: the elbow; the hand: the wrist), aligns again from them — the facing direction left
// at its default, 90° off the truth, which only the flexions correct — and follows the elbow.
// The windows are shown on the live timeline, where a drag sets the still pose again.
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { type App, openApp, SCREENSHOT_DIR, startFirmwareBridge } from './harness.mjs';
import { rockAmplitudeDeg as amplitudeDeg, poseArm, rock, rockTogether } from './live-arm.mjs';

type Bridge = Awaited<ReturnType<typeof startFirmwareBridge>>;

describe('guided live limb from three QEMU modules', () => {
  let app: App;
  const bridges: Bridge[] = [];
  const shot = (name: string) => app.page.screenshot({ path: join(SCREENSHOT_DIR, `live-limbs-guided-${name}.png`), fullPage: true });
  const stepText = async (n: number) => (await app.page.textContent(`#limb-steps li[data-step="${n}"]`)) ?? '';

  /** Largest |angle| of each readout angle over `ms` (read every 50 ms). */
  async function extremes(ms: number): Promise<Record<string, number>> {
    const max: Record<string, number> = {};
    for (const end = Date.now() + ms; Date.now() < end; ) {
      const lines = await app.page.$$eval('#limb-readout div', (divs) => divs.map((d) => d.textContent ?? ''));
      for (const line of lines) {
        const joint = line.split(' ')[0];
        for (const m of line.slice(joint.length).matchAll(/([a-z ]+?) (-?\d+\.\d)°/g)) {
          const k = `${joint} ${m[1].trim()}`;
          max[k] = Math.max(max[k] ?? 0, Math.abs(Number(m[2])));
        }
      }
      await app.page.waitForTimeout(50);
    }
    return max;
  }

  /** Connect a module as a virtual module and wait until the Live tab lists it. */
  async function connect(k: number): Promise<void> {
    const { page } = app;
    await page.click('#tab-live');
    await page.fill('#virtual-url', bridges[k].url);
    await page.click('#connect-virtual');
    await page.waitForFunction((n) => document.querySelectorAll('#live-nodes .module').length >= n, k + 1, { timeout: 30_000 });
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

  it('finds the still pose and each joint’s flexion by itself, and draws the limb', async () => {
    const { page } = app;
    // Two modules first: the modules step says a third is missing.
    await connect(0);
    await connect(1);
    await page.click('#tab-limbs');
    await page.selectOption('#limb-source', 'live');
    await expect.poll(() => stepText(2), { timeout: 10_000 }).toContain('2 modules streaming: connect three');
    await shot('1-two-modules');

    // The third, with the forearm moving: the still pose is not found, and the step says why.
    await rock(bridges[1].url, 60);
    await connect(2);
    await page.click('#tab-limbs');
    await expect.poll(() => stepText(3), { timeout: 20_000 }).toContain('the forearm module is moving');
    // The modules were chosen in the order they came: arm, forearm, hand.
    expect(await stepText(2)).toMatch(/arm: .*8765|arm: MARG/);
    await shot('2-forearm-moving');

    // Still: found by itself, the limb drawn.
    await poseArm(bridges);
    await page.waitForSelector('body[data-limb-live=aligned]', { timeout: 30_000 });
    expect(await page.textContent('#limb-status')).toContain('Aligned from the still pose');
    expect(await stepText(3)).toMatch(/Stand still ✓.*found at/);
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-limb-live-poses')), { timeout: 10_000 }).toBeGreaterThan(30);
    expect(await page.textContent('#limb-live-step')).toContain('Flex the shoulder alone');
    await shot('3-still-found');

    // Each joint flexed alone in turn, with pauses: found one after the other.
    await rockTogether(bridges, [0, 1, 2], 40);
    await page.waitForTimeout(1500);
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-limb-live-flexions')), { timeout: 10_000 }).toBe(1);
    expect(await page.textContent('#limb-live-step')).toContain('Flex the elbow alone');
    await shot('4-shoulder-found');
    await rockTogether(bridges, [1, 2], 90);
    await page.waitForTimeout(1500);
    await rockTogether(bridges, [2], 150);
    await page.waitForSelector('body[data-limb-live-flexions="3"]', { timeout: 15_000 });
    await expect.poll(async () => await page.textContent('#limb-status'), { timeout: 15_000 }).toContain('one flexion per joint');
    const status = (await page.textContent('#limb-status')) ?? '';
    const quality = [...status.matchAll(/(\d+) %/g)].map((m) => Number(m[1]));
    console.log(`live guided: ${status}; steps: ${await page.textContent('#limb-steps')}`);
    expect(quality).toHaveLength(3);
    for (const q of quality) expect(q).toBeGreaterThanOrEqual(90);
    expect(await stepText(4)).toMatch(/Flex each joint ✓.*shoulder .*elbow .*wrist/);
    await shot('5-flexions-found');

    // The forearm rocks, the hand still in space: the elbow flexes, the wrist the other way, and
    // nothing else moves — although the facing direction was never typed (0°, the truth 90°).
    const rateDps = 120;
    await rock(bridges[1].url, rateDps);
    await page.waitForTimeout(1000);
    const moving = await extremes(4500);
    const amp = amplitudeDeg(rateDps);
    console.log(
      `live guided, elbow: amplitude ${moving['elbow flexion'].toFixed(1)}° (simulated ${amp.toFixed(1)}°): ${JSON.stringify(moving)}`,
    );
    expect(moving['elbow flexion']).toBeGreaterThan(amp - 3);
    expect(moving['elbow flexion']).toBeLessThan(amp + 3);
    for (const name of [
      'shoulder flexion',
      'shoulder abduction',
      'elbow abduction',
      'elbow pronation',
      'wrist ulnar deviation',
      'wrist rotation',
    ])
      expect(moving[name], name).toBeLessThan(3);
    expect(await page.locator('#limb-plot .uplot').count()).toBe(1);
    await shot('6-watching');
    expect(app.consoleErrors).toEqual([]);
  });

  it('sets the still pose again by a drag on the live timeline', async () => {
    const { page } = app;
    await poseArm(bridges);
    await page.waitForTimeout(3000);
    // The last 2 s of the 40 s timeline: the modules are still there.
    const box = (await page.locator('#limb-timeline .u-over').boundingBox())!;
    expect(await page.inputValue('#limb-window-target')).toBe('still');
    await page.mouse.move(box.x + box.width * 0.95, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.995, box.y + box.height / 2, { steps: 5 });
    await page.mouse.up();
    await expect
      .poll(async () => await page.textContent('#limb-status'), { timeout: 10_000 })
      .toContain('Aligned again from the windows set on the timeline');
    await page.waitForSelector('body[data-limb-live=aligned]');
    const still = await extremes(1000);
    for (const [name, v] of Object.entries(still)) expect(v, name).toBeLessThan(2);
    await shot('7-still-dragged');
    expect(app.consoleErrors).toEqual([]);
  });
});
