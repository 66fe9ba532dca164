// The Limbs tab as a newcomer meets it: a fresh page opens the bundled (simulated) demo by
// itself, plays it with the joint-angle plot filled, and fits 1280 × 720 with nothing cut off;
// the guided steps find the still pose and the flexions without typing, say what is wrong when
// the still pose is dragged onto a movement, and show the walk's gait. Screenshots of each step
// at 1280 × 720 and 1440 × 900 go to SCREENSHOT_DIR.
import { join } from 'node:path';
import type { Page } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { type App, openApp, SCREENSHOT_DIR } from './harness.mjs';

const SIZES = [
  { width: 1280, height: 720 },
  { width: 1440, height: 900 },
];

/** Elements of the Limbs tab reaching past the window's right edge, and whether the page scrolls
 * sideways. */
async function overflow(page: Page): Promise<{ scrolls: boolean; outside: string[] }> {
  return page.evaluate(() => {
    const width = document.documentElement.clientWidth;
    const outside = [...document.querySelectorAll<HTMLElement>('#limbs-view *')]
      .filter((el) => el.offsetParent !== null && el.getBoundingClientRect().right > width + 0.5)
      .filter((el) => !el.closest('.limb-advanced-panel'))
      .map(
        (el) =>
          `${el.closest('[id]')?.id} > ${el.tagName.toLowerCase()}.${el.className} (${Math.round(el.getBoundingClientRect().right)} px of ${width})`,
      );
    return { scrolls: document.documentElement.scrollWidth > width, outside };
  });
}

async function shoot(page: Page, name: string): Promise<void> {
  for (const size of SIZES) {
    await page.setViewportSize(size);
    await page.waitForTimeout(300);
    await page.screenshot({ path: join(SCREENSHOT_DIR, `limbs-${name}-${size.width}x${size.height}.png`) });
  }
}

describe('the Limbs tab, guided, in headless Chromium', () => {
  let app: App;
  beforeAll(async () => {
    app = await openApp();
  });
  afterAll(async () => {
    await app?.close();
  });

  it('opens the simulated arm demo by itself, plays it, and fits 1280 × 720', async () => {
    const { page } = app;
    await page.setViewportSize(SIZES[0]);
    await page.click('#tab-limbs');
    await page.waitForSelector('body[data-limbs=limb][data-limb-demo=upper]', { timeout: 90_000 });
    expect(await page.textContent('#limb-status')).toContain('simulated');
    // Playing: the sample shown moves on.
    const first = Number(await page.getAttribute('body', 'data-limb-sample'));
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-limb-sample')), { timeout: 10_000 }).not.toBe(first);
    expect(await page.textContent('#limb-play')).toBe('Pause');
    // The joint-angle plot has data and a legend naming the angles with their unit.
    const plot = page.locator('#limb-plot .uplot');
    expect(await plot.count()).toBe(1);
    expect(await plot.locator('.u-legend').textContent()).toContain('elbow flexion, °');
    // Still pose and flexions found without typing, inside the simulated protocol (still 0–3 s,
    // then each joint flexed alone for 3 s in turn).
    const [a, b] = (await page.getAttribute('body', 'data-limb-still-s'))!.split(':').map(Number);
    expect(a).toBeGreaterThanOrEqual(0.5);
    expect(b).toBeLessThanOrEqual(3.1);
    expect(b - a).toBeGreaterThanOrEqual(2);
    const flexions = (await page.getAttribute('body', 'data-limb-flexions-s'))!.split(',').map((w) => w.split('-').map(Number));
    expect(flexions).toHaveLength(3);
    flexions.forEach(([from, to], k) => {
      expect(from).toBeGreaterThanOrEqual(3 + 3 * k - 0.2);
      expect(to).toBeLessThanOrEqual(6 + 3 * k + 0.2);
    });
    // The steps say so, and the timeline shows the windows.
    const steps = await page.locator('#limb-steps li').allTextContents();
    expect(steps).toHaveLength(5);
    expect(steps[2]).toMatch(/Stand still ✓found at \d\.\d–\d\.\d s/);
    expect(steps[3]).toMatch(/Flex each joint ✓shoulder/);
    expect(await page.locator('#limb-timeline .uplot').count()).toBe(1);
    // Nothing reaches past the window's edge at either size.
    for (const size of SIZES) {
      await page.setViewportSize(size);
      await page.waitForTimeout(300);
      expect(await overflow(page)).toEqual({ scrolls: false, outside: [] });
    }
    await shoot(page, '1-demo-arm');
    await page.click('#limb-advanced summary');
    await shoot(page, '2-advanced');
    await page.mouse.click(5, 5);
    expect(await page.locator('.limb-advanced-panel').isVisible()).toBe(false);
    expect(app.consoleErrors).toEqual([]);
  });

  it('says which module moved when the still pose is dragged onto a movement', async () => {
    const { page } = app;
    await page.setViewportSize(SIZES[0]);
    await page.click('#limb-play'); // pause
    // Drag across 7–8 s on the timeline (the elbow's flexion): the still pose is set there.
    const over = page.locator('#limb-timeline .u-over');
    const box = (await over.boundingBox())!;
    const [t0, t1] = (await page.getAttribute('#limb-timeline', 'data-axis-s'))!.split(':').map(Number);
    const x = (t: number) => box.x + ((t - t0) / (t1 - t0)) * box.width;
    await page.mouse.move(x(7), box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(x(8), box.y + box.height / 2, { steps: 5 });
    await page.mouse.up();
    await page.waitForSelector('body[data-limbs=limb]', { timeout: 60_000 });
    const dragged = async () => (await page.getAttribute('body', 'data-limb-still-s'))!.split(':').map(Number);
    await expect.poll(async () => Math.abs((await dragged())[0] - 7), { timeout: 60_000 }).toBeLessThan(0.1);
    expect(Math.abs((await dragged())[1] - 8)).toBeLessThan(0.1);
    const still = (await page.locator('#limb-steps li').nth(2).textContent())!;
    expect(still).toMatch(/the (forearm|hand) module moved during the still pose/);
    expect(await page.isChecked('#limb-ref-auto')).toBe(false);
    await shoot(page, '3-still-pose-moving');
    // Found again when asked to.
    await page.click('#limb-advanced summary');
    await page.check('#limb-ref-auto');
    await page.click('#limb-analyse');
    await expect.poll(() => page.getAttribute('body', 'data-limb-still-s'), { timeout: 60_000 }).toMatch(/^[0-2]\.\d+:[1-3]\.\d+$/);
  });

  it('opens the simulated leg and walk demos: the gait table and the foot frames filled', async () => {
    const { page } = app;
    await page.selectOption('#limb-demo', 'lower');
    await page.waitForSelector('body[data-limbs=limb][data-limb-demo=lower]', { timeout: 90_000 });
    expect(await page.inputValue('#limb-kind')).toBe('lower');
    expect(await page.locator('#limb-segments select').count()).toBe(3);
    expect(await page.textContent('#limb-segments')).toContain('top of the foot');
    await shoot(page, '4-demo-leg');
    await page.selectOption('#limb-demo', 'walk');
    await page.waitForSelector('body[data-limbs=gait][data-limb-demo=walk]', { timeout: 90_000 });
    const rows = await page.locator('#limb-gait-table tbody tr').count();
    expect(rows).toBeGreaterThan(10);
    expect(await page.locator('#limb-feet').isVisible()).toBe(true);
    expect((await page.locator('#limb-steps li').nth(1).textContent())!).toContain('1 module in the session: a limb needs three');
    await page.locator('#limb-gait').scrollIntoViewIfNeeded();
    await shoot(page, '5-demo-walk');
    expect(await overflow(page)).toEqual({ scrolls: false, outside: [] });
    expect(app.consoleErrors).toEqual([]);
  });
});
