// The guided live limb, from connect to the limb drawn with nothing typed and no step clicked
// through. Against the real firmware, three QEMU modules (simulated sensors) on an arm, forearm and
// hand: the Limbs tab's live source chooses the first three modules streaming, says a third is
// missing, refuses the still pose while the forearm rocks (naming it), finds it once all are
// still and draws the limb; a drag on the live timeline sets the still pose again; then each
// joint flexed alone (the simulator rocking the segments beyond the joint together) is found by
// itself and the limb aligned from the three flexions. A joint's lone flexion needs the modules
// beyond it to move in phase (within ≈ 80 ms at the simulator's 0.5 Hz: the other joints' rate
// under a quarter of the flexing one's): the QEMU image counts time on TIM2, which QEMU computes
// from the host's clock, so the emulators keep real time on a busy machine, and the rocking
// starts from one command sent to all of them at once (`rockTogether`).
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { type App, type DeviceBridge, openApp, SCREENSHOT_DIR } from './harness.mjs';
import { poseArm, readoutExtremes, rockAmplitudeDeg, rockTogether, startArmModules } from './live-arm.mjs';

describe('guided live limb from three QEMU modules', () => {
  let app: App;
  let bridges: DeviceBridge[] = [];
  const shot = (name: string) => app.page.screenshot({ path: join(SCREENSHOT_DIR, `live-limbs-guided-${name}.png`), fullPage: true });
  const stepText = async (n: number) => (await app.page.textContent(`#limb-steps li[data-step="${n}"]`)) ?? '';

  const extremes = (ms: number): Promise<Record<string, number>> => readoutExtremes(app.page, ms);

  /** Connect a module as a virtual module and wait until the Live tab lists it. */
  async function connect(k: number): Promise<void> {
    const { page } = app;
    await page.click('#tab-live');
    await page.fill('#virtual-url', bridges[k].url);
    await page.click('#connect-virtual');
    await page.waitForFunction((n) => document.querySelectorAll('#live-nodes .module').length >= n, k + 1, { timeout: 30_000 });
  }

  beforeAll(async () => {
    bridges = await startArmModules();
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

  it('finds each joint flexed alone by itself and aligns the limb from the three flexions', async () => {
    const { page } = app;
    const step = async () => (await page.textContent('#limb-live-step')) ?? '';
    await expect.poll(step, { timeout: 10_000 }).toContain('Flex the shoulder alone');
    // The shoulder: the whole arm turns; the elbow: the forearm and the hand; the wrist: the hand.
    const rateDps = 60;
    const beyond = [[0, 1, 2], [1, 2], [2]];
    for (const [k, joint] of ['shoulder', 'elbow', 'wrist'].entries()) {
      // As a user would: flexed again when the step did not take it (on CI's load a burst of
      // late samples once cut the elbow's rocking so that no lone flexion was found in it).
      const done = new RegExp(`done: .*${joint}.*\\(${k + 1} of 3\\)`);
      for (let attempt = 1; ; attempt++) {
        await rockTogether(bridges, beyond[k], rateDps, 3);
        if (k === 2) break;
        try {
          await expect.poll(step, { timeout: 15_000 }).toMatch(done);
          break;
        } catch (e) {
          if (attempt === 2) throw e;
          console.log(`${joint}: not found after the first rocking (${await step()}); rocked again`);
        }
      }
      await shot(`${5 + k}-${joint}-flexed`);
    }
    await expect.poll(() => page.textContent('#limb-status'), { timeout: 15_000 }).toContain('one flexion per joint (found by themselves)');
    expect(await page.getAttribute('body', 'data-limb-live-flexions')).toBe('3');
    await page.waitForSelector('body[data-limb-live=aligned]');

    // Aligned from the flexions: the elbow flexing reads as the rocking's amplitude, every other
    // angle stays near zero (the hand turns with the forearm).
    const rocking = rockTogether(bridges, [1, 2], rateDps, 3);
    await page.waitForTimeout(1500);
    const moving = await extremes(3000);
    await rocking;
    const amp = rockAmplitudeDeg(rateDps);
    console.log(
      `guided live elbow: ${moving['elbow flexion'].toFixed(1)}° (simulated ${amp.toFixed(1)}°); largest angles: ${JSON.stringify(moving)}`,
    );
    expect(moving['elbow flexion']).toBeGreaterThan(amp - 3);
    expect(moving['elbow flexion']).toBeLessThan(amp + 2);
    for (const [name, v] of Object.entries(moving)) if (name !== 'elbow flexion') expect(v, name).toBeLessThan(3);
    await shot('8-aligned-from-flexions');
    expect(app.consoleErrors).toEqual([]);
  });
});
