// The live view against the real firmware: QEMU netduinoplus2 runs the simulated-sensor image
// behind the WebSocket bridge of `npm run device`; the app connects to it as the virtual module.
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import WebSocket from 'ws';
import { fusion } from '../web/wasm';
import { expectCsvMatchesDecoder } from './decoder-check';
import {
  type App,
  imageDifference,
  openApp,
  receiveFromDevice,
  SCREENSHOT_DIR,
  SIM_OPCODE,
  SIX_POSES,
  sendToDevice,
  simMotionArgs,
  simPoseArgs,
  startFirmwareBridge,
} from './harness.mjs';

type Bridge = Awaited<ReturnType<typeof startFirmwareBridge>>;

/** Give the device a node id (set_node_id), repeating until its DEVICE_INFO shows it: right after
 * QEMU starts, the firmware may still be booting and miss a command. */
async function setNodeId(url: string, nodeId: number): Promise<void> {
  const ws = new WebSocket(url);
  await new Promise((resolve, reject) => ws.once('open', resolve).once('error', reject));
  const decoder = new fusion.ProtocolDecoder();
  let done = false;
  ws.on('message', (data: Buffer) => {
    for (const m of decoder.push(new Uint8Array(data)) as Record<string, unknown>[])
      if (m.type === 'device_info' && m.node_id === nodeId) done = true;
  });
  for (let seq = 100; !done; seq += 2) {
    if (seq > 300) throw new Error(`the device at ${url} did not take node id ${nodeId}`);
    ws.send(Buffer.from([0, ...fusion.encodeSetNodeId(seq, nodeId), ...fusion.encodeSimpleCommand(seq + 1, 'get_info')]));
    await new Promise((r) => setTimeout(r, 200));
  }
  ws.close();
}

/** The serial number in the device's DEVICE_INFO (GET_INFO repeated while the firmware boots). */
async function deviceSerial(url: string): Promise<string> {
  const ws = new WebSocket(url);
  await new Promise((resolve, reject) => ws.once('open', resolve).once('error', reject));
  const decoder = new fusion.ProtocolDecoder();
  let serial: string | undefined;
  ws.on('message', (data: Buffer) => {
    for (const m of decoder.push(new Uint8Array(data)) as Record<string, unknown>[])
      if (m.type === 'device_info') serial = m.serial as string;
  });
  for (let seq = 50; serial === undefined; seq++) {
    if (seq > 100) throw new Error(`no DEVICE_INFO from ${url}`);
    ws.send(Buffer.from([0, ...fusion.encodeSimpleCommand(seq, 'get_info')]));
    await new Promise((r) => setTimeout(r, 200));
  }
  ws.close();
  decoder.free();
  return serial;
}

/** Pixels of the first recording plot (accelerometer) in a 3 px column at time `tS` whose colour
 * is near one of its three lines' (not the grid, bands or cursor). */
async function linePixelsAt(page: App['page'], tS: number): Promise<number> {
  return page.evaluate((t) => {
    const plot = document.querySelector('#plots .uplot')!;
    const canvas = plot.querySelector('canvas')!;
    const over = plot.querySelector('.u-over')!.getBoundingClientRect();
    const box = canvas.getBoundingClientRect();
    const [min, max] = (document.querySelector<HTMLElement>('#plots')!.dataset.axisS ?? '').split(':').map(Number);
    const scale = canvas.width / box.width;
    const x = Math.round((over.left - box.left + ((t - min) / (max - min)) * over.width) * scale);
    const y = Math.round((over.top - box.top) * scale);
    const px = canvas.getContext('2d')!.getImageData(x - 1, y, 3, Math.round(over.height * scale)).data;
    const lines = [
      [214, 39, 40],
      [44, 160, 44],
      [31, 119, 180],
    ];
    let n = 0;
    for (let i = 0; i < px.length; i += 4)
      if (lines.some(([r, g, b]) => Math.abs(px[i] - r) + Math.abs(px[i + 1] - g) + Math.abs(px[i + 2] - b) < 90)) n++;
    return n;
  }, tS);
}

describe('live view with the firmware in QEMU', () => {
  let app: App;
  let bridge: Bridge;
  beforeAll(async () => {
    bridge = await startFirmwareBridge();
    app = await openApp();
  });
  afterAll(async () => {
    await app?.close();
    await bridge?.close();
  });

  it('connects to the virtual module, shows its info, streams and turns the board', async () => {
    const { page } = app;
    await page.click('#tab-live');
    // A retry after a failure finds its link already made: connect once (a second link to the same
    // module would make the gap test's recording two files).
    if ((await page.getAttribute('body', 'data-live')) !== 'connected') {
      await page.fill('#virtual-url', bridge.url);
      await page.click('#connect-virtual');
    }
    await page.waitForSelector('body[data-live=connected]');
    await expect.poll(async () => await page.textContent('#live-device'), { timeout: 30_000 }).toContain('simulated sensor');
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-live-samples')), { timeout: 30_000 }).toBeGreaterThan(300);
    const rate = Number(await page.getAttribute('body', 'data-live-rate-hz'));
    expect(rate).toBeGreaterThan(50);
    expect(rate).toBeLessThan(150);
    // Spin the simulated sensor about z at 90 °/s: the board must turn between two screenshots.
    await sendToDevice(bridge.url, fusion.encodeCommand(200, SIM_OPCODE.setMotion, simMotionArgs('spinZ', 90)));
    await page.waitForTimeout(1000);
    const view = page.locator('#live-board');
    const a = await view.screenshot({ path: join(SCREENSHOT_DIR, 'live-1.png') });
    await page.waitForTimeout(1000);
    const b = await view.screenshot({ path: join(SCREENSHOT_DIR, 'live-2.png') });
    expect(await imageDifference(page, a, b)).toBeGreaterThan(0.5);
    expect(await page.textContent('#live-readout [data-role=euler]')).toMatch(/-?\d+\.\d°/);
    expect(await page.locator('#live-plots .uplot').count()).toBe(4);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live.png') });
    expect(app.consoleErrors).toEqual([]);
  });

  it('runs the self-test on the module: the checklist shows the simulated chip passing its own self-test', async () => {
    const { page } = app;
    await page.click('#tab-live');
    if ((await page.getAttribute('body', 'data-live')) !== 'connected') {
      await page.fill('#virtual-url', bridge.url);
      await page.click('#connect-virtual');
    }
    await page.waitForSelector('#live-self-test [data-action=self-test]:not([disabled])', { timeout: 30_000 });
    await page.click('#live-self-test [data-action=self-test]');
    // The QEMU image has no SD slot, no ADC and no RN-41: those items are not checked, none fails.
    await page.waitForSelector('body[data-self-test=passed]', { timeout: 30_000 });
    const items = await page.$$eval('#live-self-test .checklist li', (lis) =>
      lis.map((li) => [li.querySelector('.label')?.textContent ?? '', li.getAttribute('data-result') ?? '', li.textContent ?? '']),
    );
    const item = (label: string) => items.find(([l]) => l.startsWith(label)) ?? [label, 'missing', ''];
    expect(item('Gyroscope die WHO_AM_I')[1]).toBe('pass');
    expect(item('Gyroscope die WHO_AM_I')[2]).toContain('0xD4');
    expect(item('Accelerometer/magnetometer die WHO_AM_I')[2]).toContain('0x49');
    for (const axis of ['x', 'y', 'z']) {
      expect(item(`Accelerometer self-test ${axis}`)[1]).toBe('pass');
      expect(item(`Gyroscope self-test ${axis}`)[1]).toBe('pass');
    }
    // The simulated chip's deflections (firmware/src/sim: 350 mg, 90 °/s) as measured by the firmware.
    expect(Number(/(\d+) mg/.exec(item('Accelerometer self-test x')[2])?.[1])).toBeGreaterThan(300);
    expect(Number(/([\d.]+) °\/s/.exec(item('Gyroscope self-test z')[2])?.[1])).toBeGreaterThan(80);
    expect(item('Magnetometer')[1]).toBe('pass');
    expect(item('SD card')[1]).toBe('not checked');
    expect(item('Battery')[1]).toBe('not checked');
    expect(item('Charger pins')[1]).toBe('pass');
    expect(item('Bluetooth (RN-41) firmware')[1]).toBe('not checked'); // the 20th item (protocol 2, second edition)
    expect(items.filter(([, r]) => r === 'FAIL')).toEqual([]);
    // The module goes on streaming after it.
    const before = Number(await page.getAttribute('body', 'data-live-samples'));
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-live-samples')), { timeout: 10_000 }).not.toBe(before);
    await page.locator('#live-self-test').screenshot({ path: join(SCREENSHOT_DIR, 'live-self-test.png') });
    expect(app.consoleErrors).toEqual([]);
  });

  it('records the live stream into IndexedDB and opens the recording as a log', async () => {
    const { page } = app;
    await page.click('#tab-live'); // a retry after a failure may find the Recordings tab shown
    await page.click('#live-record');
    await page.waitForSelector('body[data-live-recording=recording]');
    await page.waitForTimeout(2500);
    await page.click('#live-record');
    await page.waitForSelector('body[data-live-recording=stopped]');
    await expect.poll(async () => await page.textContent('#live-recordings')).toMatch(/LIVE-\d{8}-\d{6}-MARG-[0-9A-F]{4}\.BIN/);
    await page.click('#live-recordings [data-action=open]');
    await page.waitForSelector('body[data-tab=recording][data-state=playing]', { timeout: 30_000 });
    const summary = (await page.textContent('#summary'))!;
    expect(summary).toMatch(/module log/);
    expect(summary).toMatch(/firmware\s*\d+\.\d+\.\d+, serial 51454d55/); // the QEMU module's DEVICE_INFO
    const samples = Number(/samples\s*([\d,]+)/.exec(summary)![1].replace(/,/g, ''));
    // ≈ 2.5 s at the module's rate; QEMU starved of CPU (this machine's other jobs) samples less
    // often, so the bound is loose: that no frame is missing inside the file is what counts.
    expect(samples).toBeGreaterThan(50);
    expect(summary).not.toMatch(/missing/);
    expect(await page.locator('[data-role=damage]').count()).toBe(0);
    expect(await page.getAttribute('body', 'data-live-recording-error')).toBeNull();
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-recording-opened.png') });
    // The recorded file (Download) read by the protocol decoder = the page's CSV export of it.
    const [csvDownload] = await Promise.all([page.waitForEvent('download'), page.click('#export')]);
    const csv = readFileSync(await csvDownload.path(), 'utf8')
      .trim()
      .split('\n');
    await page.click('#tab-live');
    const [logDownload] = await Promise.all([
      page.waitForEvent('download'),
      page.click('#live-recordings [data-session] [data-action=download]'),
    ]);
    expect(logDownload.suggestedFilename()).toMatch(/^LIVE-\d{8}-\d{6}-MARG-[0-9A-F]{4}\.BIN$/);
    const decoded = expectCsvMatchesDecoder(new Uint8Array(readFileSync(await logDownload.path())), csv);
    expect(decoded.length).toBe(samples);
  });

  it('shows a banner when the module goes away, reconnects when it is back, and the recording marks the gap', async () => {
    const { page } = app;
    await page.click('#tab-live'); // a retry after a failure may find the Recordings tab shown
    const port = bridge.port;
    await page.click('#live-record');
    await page.waitForSelector('body[data-live-recording=recording]');
    await page.waitForTimeout(1500);
    await bridge.close();
    await page.waitForSelector('body[data-live=lost]', { timeout: 10_000 });
    expect(await page.isVisible('#live-banner')).toBe(true);
    expect(await page.textContent('#live-banner')).toMatch(
      /MARG-[0-9A-F]{4} \(virtual module \(ws:.*\)\) disconnected: the virtual module went away/,
    );
    const before = Number(await page.getAttribute('body', 'data-live-samples'));
    // The same module again: the same board id, so the same serial number.
    bridge = await startFirmwareBridge({ port, boardId: bridge.boardId });
    await page.waitForSelector('body[data-live=connected]', { timeout: 30_000 });
    expect(await page.isVisible('#live-banner')).toBe(false);
    await expect.poll(async () => await page.textContent('#live-status'), { timeout: 30_000 }).toMatch(/Streaming/);
    await page.waitForTimeout(2500);
    expect(Number(await page.getAttribute('body', 'data-live-samples'))).toBeGreaterThan(0);
    expect(before).toBeGreaterThan(0);
    // The recording went on across the drop-out: one file, the module's restart a marked gap, no damage.
    await page.click('#live-record');
    await page.waitForSelector('body[data-live-recording=stopped]');
    await expect.poll(async () => await page.textContent('#live-recordings [data-session]')).toMatch(/1 gap/);
    await page.click('#live-recordings [data-session] [data-action=open]'); // the newest session is first
    await page.waitForSelector('body[data-tab=recording][data-state=playing]', { timeout: 30_000 });
    const summary = (await page.textContent('#summary'))!;
    expect(summary).toMatch(/restarted 1×/);
    expect(Number(/samples\s*([\d,]+)/.exec(summary)![1].replace(/,/g, ''))).toBeGreaterThan(150);
    expect(await page.locator('[data-role=damage]').count()).toBe(0);
    // The plots break their lines at the gap: no line pixel in the middle of it, lines beside it.
    const gaps = ((await page.getAttribute('#plots', 'data-gaps-s')) ?? '')
      .split(' ')
      .filter(Boolean)
      .map((g) => g.split(':').map(Number));
    expect(gaps).toHaveLength(1);
    const [gapFrom, gapTo] = gaps[0];
    expect(gapTo - gapFrom).toBeGreaterThan(1.9);
    expect(await linePixelsAt(page, gapFrom - 0.5)).toBeGreaterThan(0);
    expect(await linePixelsAt(page, (gapFrom + gapTo) / 2)).toBe(0);
    expect(await linePixelsAt(page, gapTo + 0.5)).toBeGreaterThan(0);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-recording-with-gap.png'), fullPage: true });
    await page.click('#tab-live');
  });
  it('connects through Web Serial (a fake navigator.serial bridged to the QEMU firmware) and resets the heading', async () => {
    // Chromium has no chooser headless: requestPort() returns a port whose streams are the
    // bridge's WebSocket, so the bytes go through the app's real Web Serial code path.
    const page = await app.context.newPage();
    await page.addInitScript((url: string) => {
      const port = {
        readable: null as ReadableStream<Uint8Array> | null,
        writable: null as WritableStream<Uint8Array> | null,
        ws: null as WebSocket | null,
        getInfo: () => ({ bluetoothServiceClassId: '00001101-0000-1000-8000-00805f9b34fb' }),
        async open() {
          // The browser's WebSocket (this file's `WebSocket` is the Node package's).
          const ws = new (globalThis as unknown as { WebSocket: typeof WebSocket }).WebSocket(url);
          ws.binaryType = 'arraybuffer';
          await new Promise((resolve, reject) => {
            ws.onopen = resolve;
            ws.onerror = reject;
          });
          this.ws = ws;
          this.readable = new ReadableStream({
            start(c) {
              ws.onmessage = (e) => c.enqueue(new Uint8Array(e.data as ArrayBuffer));
              ws.onclose = () => c.error(new DOMException('The device has been lost.', 'NetworkError'));
            },
          });
          this.writable = new WritableStream({ write: (chunk) => ws.send(chunk) });
        },
        async close() {
          this.ws?.close();
          this.readable = this.writable = null;
        },
      };
      const serial = Object.assign(new EventTarget(), { requestPort: async () => port, getPorts: async () => [port] });
      Object.defineProperty(Navigator.prototype, 'serial', { configurable: true, get: () => serial });
      // The module goes out of range (its stream errors, as Chrome's does) and comes back (`connect` at the port).
      Object.assign(window, {
        unplugFakePort: () => port.ws?.close(),
        replugFakePort: () => {
          const e = new Event('connect');
          Object.defineProperty(e, 'target', { value: port });
          serial.dispatchEvent(e);
        },
      });
    }, bridge.url);
    await page.goto(app.url);
    await page.click('#tab-live');
    await page.click('#connect-serial');
    await page.waitForSelector('body[data-live=connected]');
    await expect
      .poll(async () => await page.textContent('#live-status'), { timeout: 30_000 })
      .toMatch(/Streaming from Bluetooth serial port/);
    await expect.poll(async () => Number(await page.getAttribute('body', 'data-live-samples')), { timeout: 30_000 }).toBeGreaterThan(200);
    expect(await page.textContent('#live-device')).toContain('simulated sensor');
    expect(await page.locator('#live-plots .uplot').count()).toBe(4);
    // Heading reset: hold the simulated sensor still, then the yaw reads about 0 after it.
    await sendToDevice(bridge.url, fusion.encodeCommand(201, SIM_OPCODE.setMotion, simMotionArgs('still')));
    await page.waitForTimeout(500);
    await page.click('#live-tare');
    await page.waitForSelector('body[data-live-tare-deg]');
    const yawDeg = async () => Number(/(-?[\d.]+)°/.exec((await page.textContent('#live-readout [data-role=euler]'))!)![1]);
    await expect.poll(async () => Math.abs(await yawDeg())).toBeLessThan(5);
    // Out of range and back: the banner, then Chrome's `connect` event reopens the same link.
    await page.evaluate(() => (window as unknown as { unplugFakePort(): void }).unplugFakePort());
    await page.waitForSelector('body[data-live=lost]');
    expect(await page.textContent('#live-banner')).toMatch(/\(Bluetooth serial port\) disconnected: the connection was lost/);
    await page.evaluate(() => (window as unknown as { replugFakePort(): void }).replugFakePort());
    await page.waitForSelector('body[data-live=connected]');
    await expect
      .poll(async () => await page.textContent('#live-status'), { timeout: 30_000 })
      .toMatch(/Streaming from Bluetooth serial port/);
    expect(await page.isVisible('#live-banner')).toBe(false);
    expect(await page.locator('#live-nodes [data-link]').count()).toBe(1);
    // Disconnected, the port is listed as granted: one click connects it again.
    await page.click('#disconnect');
    await page.waitForSelector('body[data-live=disconnected]');
    await page.click('#live-ports [data-action=connect]');
    await expect
      .poll(async () => await page.textContent('#live-status'), { timeout: 30_000 })
      .toMatch(/Streaming from Bluetooth serial port/);
    expect(await page.locator('#live-ports [data-port]').count()).toBe(0); // in use: no longer offered
    await page.click('#disconnect');
    await page.waitForSelector('body[data-live=disconnected]');
    await page.close();
  });

  it('holds the pose sent by sim_set_pose: "X up" streams +1 g on the accelerometer x axis', async () => {
    await sendToDevice(bridge.url, fusion.encodeSimpleCommand(202, 'start_stream'));
    await sendToDevice(bridge.url, fusion.encodeCommand(203, SIM_OPCODE.setPose, simPoseArgs(SIX_POSES['X up'])));
    const dec = new fusion.ProtocolDecoder();
    const samples = dec.push(await receiveFromDevice(bridge.url, 1000)).filter((m: { type: string }) => m.type === 'sample');
    dec.free();
    expect(samples.length).toBeGreaterThan(20);
    const oneG = 1000 / 0.061; // counts
    const mean = [0, 1, 2].map((k) => samples.reduce((s: number, m: { acc: number[] }) => s + m.acc[k], 0) / samples.length);
    expect(Math.abs(mean[0] - oneG)).toBeLessThan(0.01 * oneG);
    expect(Math.abs(mean[1])).toBeLessThan(0.01 * oneG);
    expect(Math.abs(mean[2])).toBeLessThan(0.01 * oneG);
  });
});

describe('several modules at once, each on its own link (two firmware images in QEMU)', () => {
  let app: App;
  let bridges: Bridge[] = [];
  beforeAll(async () => {
    app = await openApp();
  });
  afterAll(async () => {
    await app?.close();
    await Promise.all(bridges.map((b) => b.close()));
  });

  const row = (node: number) => `#live-nodes [data-module][data-node="${node}"]`;
  const samples = async (node: number) => Number(await app.page.getAttribute(row(node), 'data-samples'));

  it('streams both, names one (remembered after a reload), and one killed leaves the other streaming', async () => {
    const { page } = app;
    // Fresh modules and a fresh page (a retry after a failure starts from scratch).
    await Promise.all(bridges.map((b) => b.close()));
    bridges = await Promise.all([startFirmwareBridge(), startFirmwareBridge()]);
    await page.goto(app.url);
    // Each QEMU module has a serial number of its own (its board id).
    const serials = await Promise.all(bridges.map((b) => deviceSerial(b.url)));
    expect(serials[0]).not.toBe(serials[1]);
    // The second module gets node id 7, as a user sets it (set_node_id) before putting it on a limb.
    await setNodeId(bridges[1].url, 7);
    await page.click('#tab-live');
    for (const b of bridges) {
      await page.fill('#virtual-url', b.url);
      await page.click('#connect-virtual');
    }
    await expect.poll(async () => await page.locator('#live-nodes [data-module]').count(), { timeout: 30_000 }).toBe(2);
    await expect.poll(async () => Math.min(await samples(0), await samples(7)), { timeout: 30_000 }).toBeGreaterThan(200);
    for (const node of [0, 7]) {
      const hz = Number(/(\d+) Hz/.exec((await page.textContent(`${row(node)} [data-role=rate]`))!)![1]);
      // 100 Hz when QEMU gets the CPU; two QEMUs on this shared 2-core machine may sample slower.
      expect(hz).toBeGreaterThan(20);
      expect(hz).toBeLessThan(150);
    }
    // Name the second module; select it: the device panel shows its link.
    await page.fill(`${row(7)} [data-role=name]`, 'left forearm');
    await page.press(`${row(7)} [data-role=name]`, 'Tab');
    await page.click(`${row(7)} [data-role=node]`);
    await expect.poll(async () => await page.textContent('#live-device h2')).toBe('left forearm');
    expect(await page.textContent('#live-device')).toContain(bridges[1].url);
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-two-modules.png'), fullPage: true });

    // Kill the first module's bridge (QEMU stops): its banner, and the second keeps streaming.
    await bridges[0].close();
    await page.waitForSelector('body[data-live=lost]', { timeout: 10_000 });
    const banner = (await page.textContent('#live-banner'))!;
    expect(banner).toMatch(/^MARG-[0-9A-F]{4} \(virtual module \(ws:[^)]*\)\) disconnected: the virtual module went away/);
    expect(banner).not.toMatch(/left forearm/);
    expect(await page.getAttribute('#live-nodes [data-link]:has([data-module][data-node="0"])', 'data-state')).toBe('lost');
    expect(await page.getAttribute('#live-nodes [data-link]:has([data-module][data-node="7"])', 'data-state')).toBe('streaming');
    // Bytes that reached the page before the link ended are still decoded: let them land first.
    await page.waitForTimeout(500);
    const before = await samples(7);
    const lostBefore = await samples(0);
    await page.waitForTimeout(1500);
    expect(await samples(7)).toBeGreaterThan(Math.min(before + 20, 1999)); // the window holds at most 2000
    expect(await samples(0)).toBe(lostBefore); // the last values stay
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'live-one-module-lost.png'), fullPage: true });
    // Chrome logs each refused reconnect attempt of the WebSocket itself; nothing else may fail.
    expect(app.consoleErrors.filter((e) => !/WebSocket connection to .* failed/.test(e))).toEqual([]);

    // The name is kept per serial number and node id: after a reload it is back.
    await page.reload();
    await page.click('#tab-live');
    await page.fill('#virtual-url', bridges[1].url);
    await page.click('#connect-virtual');
    await expect.poll(async () => await page.inputValue(`${row(7)} [data-role=name]`), { timeout: 30_000 }).toBe('left forearm');
    await page.click('#disconnect');
  });
});
