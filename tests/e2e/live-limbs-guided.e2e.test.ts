// The guided live limb, from connect to the limb drawn with nothing typed and no step clicked
// through. Against the real firmware, three QEMU modules (simulated sensors) on an arm, forearm and
// hand: the Limbs tab's live source chooses the first three modules streaming, says a third is
// missing, refuses the still pose while the forearm rocks (naming it), finds it once all are
// still and draws the limb; a drag on the live timeline sets the still pose again. Each joint's
// lone flexion needs the modules of the segments beyond it to move in phase (within ≈ 80 ms at the
// simulator's 0.5 Hz), which three emulators on a busy machine did not keep: the flexion step is
// tested on the live jobs in Node (tests/web/live-limb.test.ts, a growing buffer of the crate's
// simulated leg), not here.
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { type App, openApp, SCREENSHOT_DIR, startFirmwareBridge } from './harness.mjs';
import { poseArm, rockTogether } from './live-arm.mjs';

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

  it('finds the still pose by itself, saying what is wrong until it can, and draws the limb', async () => {
    const { page } = app;
    // Two modules first: the modules step says a third is missing.
    await connect(0);
    await connect(1);
    await page.click('#tab-limbs');
    await page.selectOption('#limb-source', 'live');
    await expect.poll(() => stepText(2), { timeout: 10_000 }).toContain('2 modules streaming: connect three');
    await shot('1-two-modules');

    // The third, with the forearm rocking (for whole periods, so that it stops where it began):
    // the still pose is not found, and the step says why.
    const rocking = rockTogether(bridges, [1], 60, 6);
    await connect(2);
    await page.click('#tab-limbs');
    await expect.poll(() => stepText(3), { timeout: 20_000 }).toContain('the forearm module is moving');
    // The modules were chosen in the order they came: arm, forearm, hand.
    expect(await stepText(2)).toMatch(/arm: MARG-0001.*forearm: MARG-0002.*hand: MARG-0003/);
    await shot('2-forearm-moving');

    // Still: found by itself, the limb drawn; the flexions asked for.
    await rocking;
    await page.waitForSelector('body[data-limb-live=aligned]', { timeout: 30_000 });
    expect(await stepText(3)).toMatch(/Stand still ✓.*found at/);
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-limb-live-poses')), { timeout: 10_000 }).toBeGreaterThan(30);
    expect(await page.textContent('#limb-live-step')).toContain('Flex the shoulder alone');
    // In the still pose every angle is zero.
    const still = await extremes(1000);
    for (const [name, v] of Object.entries(still)) expect(v, name).toBeLessThan(2);
    await shot('3-still-found');
    expect(app.consoleErrors).toEqual([]);
  });

  it('sets the still pose again by a drag on the live timeline', async () => {
    const { page } = app;
    await poseArm(bridges);
    await page.waitForTimeout(3000);
    // The last 2 s of the 40 s timeline: the modules are still there.
    const box = (await page.locator('#limb-timeline .u-over').boundingBox())!;
    const before = await page.getAttribute('body', 'data-limb-live-still-s');
    expect(await page.inputValue('#limb-window-target')).toBe('still');
    await page.mouse.move(box.x + box.width * 0.95, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.995, box.y + box.height / 2, { steps: 5 });
    await page.mouse.up();
    await expect.poll(async () => await page.getAttribute('body', 'data-limb-live-still-s'), { timeout: 10_000 }).not.toBe(before);
    await page.waitForSelector('body[data-limb-live=aligned]');
    const [from, to] = (await page.getAttribute('body', 'data-limb-live-still-s'))!.split(':').map(Number);
    expect(to - from).toBeGreaterThan(1);
    const still = await extremes(1000);
    for (const [name, v] of Object.entries(still)) expect(v, name).toBeLessThan(2);
    await shot('4-still-dragged');
    expect(app.consoleErrors).toEqual([]);
  });
});
