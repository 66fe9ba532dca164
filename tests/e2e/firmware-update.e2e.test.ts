// Update firmware from the page, as a user does it: the Live tab's panel, a .bin chosen, the
// click that opens the USB chooser, erase, write, verify, leave; and the module gone mid-write,
// then a retry that succeeds. Headless Chromium has no USB device, so navigator.usb is injected:
// its one device forwards every call to the AN3156 bootloader model (tests/web/dfuse-device-model.ts)
// running in this test's process, through an exposed binding.
import { readFileSync } from 'node:fs';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { DfuseDeviceModel, usbDeviceFor } from '../web/dfuse-device-model';
import { type App, openApp, SCREENSHOT_DIR, startFirmwareBridge } from './harness.mjs';

const CALIBRATION_STORE_OFFSET = 0xc_0000;
const image = Buffer.from(Array.from({ length: 23_776 }, (_, i) => (i * 7 + (i >> 8)) & 0xff));

describe('Update firmware (WebUSB, DfuSe)', () => {
  let app: App;
  const model = new DfuseDeviceModel(2048, () => Date.now(), 5, 1);
  model.memory.fill(0x5a, CALIBRATION_STORE_OFFSET);
  const usb = usbDeviceFor(model);
  const gestures: boolean[] = [];

  beforeAll(async () => {
    app = await openApp('', {
      beforeLoad: async (context) => {
        await context.exposeBinding('__e2eUsb', async (_source, method: string, args: unknown[]) => {
          const decoded = args.map((a) =>
            a && typeof a === 'object' && 'bytes' in a ? Uint8Array.from((a as { bytes: number[] }).bytes) : a,
          );
          const r = await (usb as unknown as Record<string, (...x: unknown[]) => Promise<unknown>>)[method](...decoded);
          const out = r as { status?: string; data?: DataView } | undefined;
          if (out?.data)
            return { status: out.status, bytes: Array.from(new Uint8Array(out.data.buffer, out.data.byteOffset, out.data.byteLength)) };
          if (method === 'selectConfiguration' || method === 'open') return { configuration: usb.configuration };
          return out ?? null;
        });
        await context.exposeBinding('__e2eUsbGesture', (_source, active: boolean) => {
          gestures.push(active);
        });
        await context.addInitScript(() => {
          type Answer = { configuration?: unknown; status?: string; bytes?: number[] };
          const call = (globalThis as unknown as { __e2eUsb: (m: string, a: unknown[]) => Promise<Answer> }).__e2eUsb;
          const wire = (d: unknown) => (d instanceof Uint8Array ? { bytes: Array.from(d) } : d);
          let configuration: unknown = null;
          const device = {
            productName: 'STM32  BOOTLOADER',
            get configuration() {
              return configuration;
            },
            async open() {
              configuration = (await call('open', [])).configuration;
            },
            async close() {
              await call('close', []);
            },
            async selectConfiguration(v: number) {
              configuration = (await call('selectConfiguration', [v])).configuration;
            },
            claimInterface: (n: number) => call('claimInterface', [n]),
            selectAlternateInterface: (n: number, a: number) => call('selectAlternateInterface', [n, a]),
            async controlTransferIn(setup: unknown, length: number) {
              const r = await call('controlTransferIn', [setup, length]);
              return { status: r.status, data: r.bytes ? new DataView(Uint8Array.from(r.bytes).buffer) : undefined };
            },
            controlTransferOut: (setup: unknown, data: Uint8Array) => call('controlTransferOut', [setup, wire(data)]),
          };
          Object.defineProperty(Navigator.prototype, 'usb', {
            configurable: true,
            get: () => ({
              requestDevice: async () => {
                await (globalThis as unknown as { __e2eUsbGesture: (a: boolean) => Promise<void> }).__e2eUsbGesture(
                  navigator.userActivation.isActive,
                );
                return device;
              },
            }),
          });
        });
      },
    });
  });
  afterAll(async () => {
    await app?.close();
  });

  it('writes and verifies the chosen image, keeps the calibration store, from the click', async () => {
    const { page } = app;
    // The served Permissions-Policy lets this origin use WebUSB (it would throw SecurityError otherwise).
    expect(
      await page.evaluate(() =>
        (document as unknown as { featurePolicy?: { allowsFeature(f: string): boolean } }).featurePolicy?.allowsFeature('usb'),
      ),
    ).toBe(true);
    await page.click('#tab-live');
    await page.click('#live-firmware summary');
    await page.setInputFiles('#live-firmware [data-action=firmware-file]', {
      name: 'marg-hw.bin',
      mimeType: 'application/octet-stream',
      buffer: image,
    });
    await page.click('#live-firmware [data-action=firmware-update]');
    await page.waitForSelector('body[data-firmware-update=done]', { timeout: 60_000 });
    expect(Buffer.from(model.memory.subarray(0, image.length)).equals(image)).toBe(true);
    expect(model.memory.subarray(CALIBRATION_STORE_OFFSET).every((b) => b === 0x5a)).toBe(true);
    expect(model.started).toBe(true);
    expect(gestures).toEqual([true]);
    expect(await page.textContent('#live-firmware [data-firmware-message]')).toMatch(/written and verified/);
    await page.locator('#live-firmware').screenshot({ path: `${SCREENSHOT_DIR}/firmware-update-done.png` });
  });

  it('the module gone mid-write: the page says what to do, and a retry succeeds', async () => {
    const { page } = app;
    model.reconnect();
    model.memory.fill(0xff, 0, image.length);
    model.faults.goneAtBlock = 6;
    await page.click('#live-firmware [data-action=firmware-update]');
    await page.waitForSelector('body[data-firmware-update^=failed]', { timeout: 60_000 });
    const message = await page.textContent('#live-firmware [data-firmware-message]');
    expect(message).toMatch(/Writing failed: the module disconnected during the write of block 5 .*BOOT0 high/);
    await page.locator('#live-firmware').screenshot({ path: `${SCREENSHOT_DIR}/firmware-update-gone.png` });
    model.reconnect();
    await page.click('#live-firmware [data-action=firmware-update]');
    await page.waitForSelector('body[data-firmware-update=done]', { timeout: 60_000 });
    expect(Buffer.from(model.memory.subarray(0, image.length)).equals(image)).toBe(true);
    expect(app.consoleErrors).toEqual([]);
  });

  it('offers the image bundled with the app (web/public/firmware) and writes exactly it', async () => {
    const { page } = app;
    const bundled = readFileSync(new URL('../../web/public/firmware/marg-hw.bin', import.meta.url));
    const about = JSON.parse(readFileSync(new URL('../../web/public/firmware/marg-hw.json', import.meta.url), 'utf8'));
    await page.click(`#live-firmware [data-action=firmware-bundled]`);
    await expect
      .poll(async () => await page.textContent('#live-firmware [data-firmware-image]'))
      .toBe(`Chosen: marg-hw ${about.version} (bundled), ${bundled.length} bytes.`);
    model.reconnect();
    model.memory.fill(0, 0, CALIBRATION_STORE_OFFSET); // what the last test wrote is gone
    await page.evaluate(() => document.body.removeAttribute('data-firmware-update')); // the last test's "done"
    await page.click('#live-firmware [data-action=firmware-update]');
    await page.waitForSelector('body[data-firmware-update=done]', { timeout: 60_000 });
    expect(Buffer.from(model.memory.subarray(0, bundled.length)).equals(bundled)).toBe(true);
  });

  it('shows the version before the update and, once the module is connected again, the version after', async () => {
    const { page } = app;
    // The version the firmware build gives both images (the QEMU one and the bundled one).
    const { version } = JSON.parse(readFileSync(new URL('../../web/public/firmware/marg-hw.json', import.meta.url), 'utf8'));
    const runs = `runs ${String(version).replaceAll('.', '\\.')}`;
    // The module (the firmware in QEMU) streams, then goes into its bootloader: its link ends.
    const bridge = await startFirmwareBridge();
    try {
      await page.fill('#virtual-url', bridge.url);
      await page.click('#connect-virtual');
      await expect
        .poll(async () => await page.textContent('#live-firmware'), { timeout: 30_000 })
        .toMatch(new RegExp(`Connected now: .* ${runs}`));
      await page.click('#disconnect');
      await page.waitForSelector('body[data-live=disconnected]');
      model.reconnect();
      await page.evaluate(() => document.body.removeAttribute('data-firmware-update'));
      await page.click('#live-firmware [data-action=firmware-update]');
      await page.waitForSelector('body[data-firmware-update=done]', { timeout: 60_000 });
      expect(await page.textContent('#live-firmware [data-firmware-before]')).toMatch(
        new RegExp(`Before the update: MARG-[0-9A-F]{4} ${runs}`),
      );
      expect(await page.textContent('#live-firmware [data-firmware-after]')).toMatch(/connect the module again/);
      // Back from the bootloader: the same module (QEMU runs the same image) answers again.
      await page.click('#connect-virtual');
      await expect
        .poll(async () => await page.textContent('#live-firmware [data-firmware-after]'), { timeout: 30_000 })
        .toMatch(new RegExp(`After the update: MARG-[0-9A-F]{4} ${runs}`));
      await page.locator('#live-firmware').screenshot({ path: `${SCREENSHOT_DIR}/firmware-update-versions.png` });
      expect(app.consoleErrors).toEqual([]);
    } finally {
      await page.click('#disconnect');
      await bridge.close();
    }
  });
});
