// Shared set-up for end-to-end tests and browser benchmarks: the app served by Vite's dev server
// (what `npm start` runs) or a production build served by `vite preview` (what `npm run build` +
// `npm run preview` give), and Debian's Chromium driven headless by playwright-core. Every page
// is watched for what the app must never do (`policyProblems`): a Content-Security-Policy
// violation (in the page, its workers or its service worker) or a request to another origin.
// tests/e2e/policy-guard.ts fails the e2e test during which one happened.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { chromium } from 'playwright-core';
import { build, createServer, preview } from 'vite';
import WebSocket, { WebSocketServer } from 'ws';
import { startDeviceBridge } from '../../firmware/qemu/device-bridge.mjs';

export const SCREENSHOT_DIR = join(process.cwd(), 'tests/e2e/screenshots');
const CHROMIUM = process.env.CHROMIUM_PATH ?? '/usr/bin/chromium';
const CONFIG_FILE = 'web/vite.config.ts';
/** Where the served app's policy sends violation reports (the browser POSTs them, from the page,
 * its workers and its service worker alike); the harness's middleware collects them. */
const CSP_REPORT_PATH = '/__csp-report';

/** The apps open now (policy-guard.ts checks each after every test). */
export const openApps = new Set();

/** A Vite plugin for the harness's servers: the policy of every response also reports to
 * CSP_REPORT_PATH, where `onReport` gets each report. */
function cspReports(onReport) {
  const addReportUri = (headers) => {
    if (headers?.['Content-Security-Policy']) headers['Content-Security-Policy'] += `; report-uri ${CSP_REPORT_PATH}`;
  };
  const collect = (req, res, next) => {
    if (req.url !== CSP_REPORT_PATH) return next();
    let body = '';
    req.on('data', (c) => {
      body += c;
    });
    req.on('end', () => {
      try {
        const r = JSON.parse(body)['csp-report'] ?? {};
        onReport(
          `${r['violated-directive'] ?? r['effective-directive']} refused ${r['blocked-uri'] || '(inline)'} in ${r['document-uri']}`,
        );
      } catch {
        onReport(`unreadable report: ${body.slice(0, 200)}`);
      }
      res.statusCode = 204;
      res.end();
    });
  };
  return {
    name: 'e2e-csp-reports',
    configResolved(config) {
      addReportUri(config.server.headers);
      addReportUri(config.preview.headers);
    },
    configureServer: (server) => void server.middlewares.use(collect),
    configurePreviewServer: (server) => void server.middlewares.use(collect),
  };
}

/** Build the app as `npm run build` does into `outDir` (a fresh folder), under `base`.
 * `plugins` are added to the config (a test's marker of a second build). */
export async function buildApp({ outDir, base = '/', plugins = [] }) {
  // Vite builds for production only under NODE_ENV=production (vitest sets "test"; the
  // libraries' development builds would be bundled instead).
  const nodeEnv = process.env.NODE_ENV;
  process.env.NODE_ENV = 'production';
  try {
    await build({
      configFile: CONFIG_FILE,
      base,
      mode: 'production',
      logLevel: 'error',
      plugins,
      build: { outDir: resolve(outDir), emptyOutDir: true },
    });
  } finally {
    process.env.NODE_ENV = nodeEnv;
  }
}

/** Serve: the dev server (no `outDir`), or `vite preview` of the build in `outDir`. */
async function startServer({ outDir, base = '/', port = 0, onReport }) {
  if (!outDir) {
    const server = await createServer({
      configFile: CONFIG_FILE,
      server: { port, strictPort: port !== 0 },
      logLevel: 'error',
      plugins: [cspReports(onReport)],
    });
    await server.listen();
    return { server, port: server.httpServer.address().port, close: () => server.close() };
  }
  const server = await preview({
    configFile: CONFIG_FILE,
    base,
    logLevel: 'error',
    plugins: [cspReports(onReport)],
    build: { outDir: resolve(outDir) },
    preview: { port, strictPort: port !== 0 },
  });
  const closed = new Promise((r) => server.httpServer.once('close', r));
  return {
    server,
    port: server.httpServer.address().port,
    async close() {
      server.httpServer.closeAllConnections?.();
      await server.close();
      await closed;
    },
  };
}

const isLoopback = (url) => ['127.0.0.1', 'localhost', '[::1]'].includes(new URL(url).hostname);

/** Record in `problems` every request of the context's pages and their workers that leaves
 * `origin` (WebSockets to this machine excepted: the virtual modules, which the policy's
 * connect-src allows), and every securitypolicyviolation event of a page. (The service worker's
 * own fetches are not listed by Playwright here, but its policy, served with sw.js, refuses any to
 * another origin, and the browser reports that like every other violation.) */
async function watchPolicy(context, origin, problems) {
  const watchPage = (page) => {
    page.on('request', (request) => {
      const url = request.url();
      if (url.startsWith('data:') || url.startsWith('blob:')) return; // not a request to anyone
      if (new URL(url).origin !== origin) problems.push(`request to another origin: ${request.method()} ${url}`);
    });
    page.on('websocket', (ws) => {
      if (!isLoopback(ws.url())) problems.push(`WebSocket to another host: ${ws.url()}`);
    });
  };
  context.on('page', watchPage);
  for (const page of context.pages()) watchPage(page);
  await context.exposeBinding('__e2ePolicyViolation', (_source, text) => problems.push(`securitypolicyviolation: ${text}`));
  await context.addInitScript(() => {
    document.addEventListener('securitypolicyviolation', (e) =>
      globalThis.__e2ePolicyViolation(`${e.violatedDirective} refused ${e.blockedURI || '(inline)'} at ${e.sourceFile}:${e.lineNumber}`),
    );
  });
}

/** The app in headless Chromium: served by the dev server, or with `{ build: { outDir, base } }`
 * the production build in `outDir` (made by `buildApp` with the same base) by `vite preview`, or
 * with `{ served: { origin, base } }` by a server the test runs (its policy reports go nowhere:
 * violations are seen in the page only). `path` is relative to the base; `beforeLoad(context)`
 * runs before the page is opened (e.g. fakeSerialPort). */
export async function openApp(path = '', { build: built, served: external, beforeLoad } = {}) {
  const problems = [];
  const onReport = (text) => problems.push(`CSP report: ${text}`);
  const base = built?.base ?? external?.base ?? '/';
  let served = external
    ? { server: undefined, port: Number(new URL(external.origin).port), close: async () => {} }
    : await startServer({ outDir: built?.outDir, base, onReport });
  const origin = `http://127.0.0.1:${served.port}`;
  const url = `${origin}${base}${path.replace(/^\//, '')}`;
  const context = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), 'marg-e2e-')), {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1200, height: 760 },
    acceptDownloads: true,
    args: [
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
      '--enable-unsafe-swiftshader',
    ],
  });
  await watchPolicy(context, origin, problems);
  await beforeLoad?.(context);
  const page = context.pages()[0] ?? (await context.newPage());
  const consoleErrors = [];
  page.on('console', (m) => m.type() === 'error' && consoleErrors.push(m.text()));
  page.on('pageerror', (e) => consoleErrors.push(e.message));
  await page.goto(url);
  mkdirSync(SCREENSHOT_DIR, { recursive: true });
  const app = {
    get server() {
      return served.server;
    },
    context,
    page,
    url,
    origin,
    consoleErrors,
    /** Violations and foreign requests since the last call (policy-guard.ts fails the test). */
    takePolicyProblems() {
      return problems.splice(0);
    },
    /** Stop serving (the site is gone: only what the browser keeps still loads). */
    async stopServer() {
      await served?.close();
      served = undefined;
    },
    /** Serve the build in `outDir` at the same origin (a new deployment). */
    async serveBuild(outDir) {
      await app.stopServer();
      served = await startServer({ outDir, base, port: Number(new URL(origin).port), onReport });
    },
    async close() {
      openApps.delete(app);
      await context.close();
      await served?.close();
      const left = problems.splice(0);
      if (left.length) throw new Error(`the page broke its security policy:\n${left.join('\n')}`);
    },
  };
  openApps.add(app);
  return app;
}

/** Drop a file on the page as a user would (a DataTransfer holding it). */
export async function dropFile(page, name, bytes) {
  await dropFiles(page, [{ name, bytes }]);
}

/** Drop several files at once. */
export async function dropFiles(page, files) {
  const transfer = await page.evaluateHandle(
    (list) => {
      const dt = new DataTransfer();
      for (const { name, b64 } of list) dt.items.add(new File([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], name));
      return dt;
    },
    files.map(({ name, bytes }) => ({ name, b64: Buffer.from(bytes).toString('base64') })),
  );
  await page.dispatchEvent('body', 'drop', { dataTransfer: transfer });
}

/** Mean absolute difference of two same-sized PNG screenshots, as decoded by the page's canvas. */
export async function imageDifference(page, a, b) {
  return await page.evaluate(
    async ([a64, b64]) => {
      // (createImageBitmap of a Blob: no image URL, which the page's img-src would refuse.)
      const load = async (src) => {
        const img = await createImageBitmap(new Blob([Uint8Array.from(atob(src), (ch) => ch.charCodeAt(0))], { type: 'image/png' }));
        const c = document.createElement('canvas');
        c.width = img.width;
        c.height = img.height;
        const ctx = c.getContext('2d');
        ctx.drawImage(img, 0, 0);
        return { size: `${c.width}×${c.height}`, data: ctx.getImageData(0, 0, c.width, c.height).data };
      };
      const [a, b] = await Promise.all([load(a64), load(b64)]);
      // (Compared pixel by pixel, images of two sizes would give NaN.)
      if (a.size !== b.size) throw new Error(`imageDifference: the screenshots differ in size (${a.size} and ${b.size})`);
      const [pa, pb] = [a.data, b.data];
      let sum = 0;
      for (let i = 0; i < pa.length; i++) sum += Math.abs(pa[i] - pb[i]);
      return sum / pa.length;
    },
    [a.toString('base64'), b.toString('base64')],
  );
}

/** A local WebSocket "module" playing back a recorded log in real time: from when a client
 * connects, `bytes` in 10 ms slices at the rate that spreads them over `durationS`. Returns the
 * server (its URL is `ws://127.0.0.1:${server.address().port}`). */
export async function startPacedStream(bytes, durationS) {
  const TICK_MS = 10;
  const bytesPerTick = Math.ceil(bytes.length / ((durationS * 1000) / TICK_MS));
  const wss = new WebSocketServer({ host: '127.0.0.1', port: 0 });
  await new Promise((r) => wss.once('listening', r));
  wss.on('connection', (ws) => {
    let off = 0;
    const start = Date.now();
    const timer = setInterval(() => {
      const due = Math.min(bytes.length, Math.round(((Date.now() - start) / TICK_MS) * bytesPerTick));
      if (due > off) ws.send(bytes.subarray(off, due));
      off = due;
      if (off >= bytes.length) clearInterval(timer);
    }, TICK_MS);
    ws.on('close', () => clearInterval(timer));
  });
  return wss;
}

/** Web Serial in the app's pages replaced by one fake USB serial port (Chrome's chooser cannot be
 * driven headless): `requestPort()` grants and returns it, `getPorts()` lists it once granted
 * (from the start with `granted`: a site allowed before), and once opened it plays `bytes` back
 * in real time over `durationS` (as startPacedStream does), from the page itself: no network, so
 * it streams with the browser offline. Writes are taken and dropped. Each `requestPort` and
 * `open` is logged in `window.__e2eSerialCalls` with whether the page had a user gesture at that
 * moment (`navigator.userActivation.isActive`). Call before the page loads the app. */
export async function fakeSerialPort(context, { bytes, durationS, granted = false }) {
  const b64 = Buffer.from(bytes).toString('base64');
  await context.exposeBinding('__e2eSerialBytes', () => b64);
  await context.addInitScript(
    ({ durationS, granted }) => {
      const calls = [];
      globalThis.__e2eSerialCalls = calls;
      let isGranted = granted;
      const TICK_MS = 10;
      class FakePort extends EventTarget {
        readable = null;
        writable = null;
        connected = true;
        getInfo() {
          return { usbVendorId: 0x0403, usbProductId: 0x6001 };
        }
        async open() {
          calls.push({ call: 'open', gesture: navigator.userActivation.isActive });
          if (this.readable) throw new DOMException('The port is already open.', 'InvalidStateError');
          const bytes = Uint8Array.from(atob(await globalThis.__e2eSerialBytes()), (c) => c.charCodeAt(0));
          let timer;
          this.readable = new ReadableStream({
            start(controller) {
              const t0 = performance.now();
              let off = 0;
              timer = setInterval(() => {
                const due = Math.min(bytes.length, Math.round(((performance.now() - t0) / (durationS * 1000)) * bytes.length));
                if (due > off) controller.enqueue(bytes.slice(off, due));
                off = due;
                if (off >= bytes.length) clearInterval(timer);
              }, TICK_MS);
            },
            cancel: () => clearInterval(timer),
          });
          this.writable = new WritableStream({ write() {} });
        }
        async close() {
          this.readable = null;
          this.writable = null;
        }
      }
      const port = new FakePort();
      const serial = new EventTarget();
      serial.requestPort = async () => {
        calls.push({ call: 'requestPort', gesture: navigator.userActivation.isActive });
        isGranted = true;
        return port;
      };
      serial.getPorts = async () => (isGranted ? [port] : []);
      Object.defineProperty(Navigator.prototype, 'serial', { configurable: true, get: () => serial });
    },
    { durationS, granted },
  );
}

/** Send raw link bytes to the device through the `npm run device` bridge, as a second client
 * would (a delimiter first ends whatever partial frame the bridge holds). */
export async function sendToDevice(url, bytes) {
  const ws = new WebSocket(url);
  await new Promise((resolve, reject) => ws.once('open', resolve).once('error', reject));
  ws.send(Buffer.from([0]));
  ws.send(Buffer.from(bytes));
  await new Promise((r) => setTimeout(r, 200));
  ws.close();
}

/** Everything the device sends during `ms` (a listening client; the bridge sends to every client). */
export async function receiveFromDevice(url, ms) {
  const ws = new WebSocket(url);
  const chunks = [];
  ws.on('message', (b) => chunks.push(Buffer.from(b)));
  await new Promise((resolve, reject) => ws.once('open', resolve).once('error', reject));
  await new Promise((r) => setTimeout(r, ms));
  ws.close();
  return new Uint8Array(Buffer.concat(chunks));
}

// Test-only commands of the simulated-sensor firmware (docs/protocol.md): the argument bytes
// for `fusion.encodeCommand(seq, opcode, args)`.

export const SIM_OPCODE = { setMotion: 0x80, setPose: 0x82, setErrorModel: 0x83, setClockPpm: 0x84, setGyrMatrix: 0x85 };
export const SIM_PROFILE = { still: 0, spinZ: 1, rockX: 2, tumble: 3, turn: 4, tap: 5 };

const IDENTITY3 = [1, 0, 0, 0, 1, 0, 0, 0, 1];

/** A 3×3 matrix: 9 numbers, row-major. */
function flat9(m, name) {
  const v = Array.from(m ?? []);
  if (v.length !== 9) throw new Error(`${name}: a 3×3 matrix (9 numbers, row-major), got ${v.length}`);
  return v;
}
function three(v, name) {
  const a = Array.from(v ?? []);
  if (a.length !== 3) throw new Error(`${name}: 3 numbers, got ${a.length}`);
  return a;
}
function f32le(values) {
  const out = new Uint8Array(4 * values.length);
  const view = new DataView(out.buffer);
  values.forEach((x, i) => {
    view.setFloat32(4 * i, x, true);
  });
  return out;
}

/** sim_set_motion (0x80): profile (number or a SIM_PROFILE name) and its rate, °/s (a tap's peak, g). */
export function simMotionArgs(profile, rateDps = 0) {
  const p = typeof profile === 'string' ? SIM_PROFILE[profile] : profile;
  if (p === undefined) throw new Error(`unknown profile ${profile}`);
  const out = new Uint8Array(5);
  out[0] = p;
  new DataView(out.buffer).setFloat32(1, rateDps, true);
  return out;
}

/** sim_set_clock_ppm (0x84): the module's time base runs `ppm` fast (negative: slow), |ppm| ≤ 1000. */
export function simClockPpmArgs(ppm) {
  return f32le([ppm]);
}

/** sim_set_pose (0x82): hold still in this orientation, quaternion [w, x, y, z] sensor-to-NWU
 * (|q| within 1 % of 1, else the device NACKs bad_argument). */
export function simPoseArgs(quat) {
  const q = Array.from(quat);
  if (q.length !== 4) throw new Error(`a quaternion [w, x, y, z], got ${q.length} numbers`);
  return f32le(q);
}

/** sim_set_error_model (0x83): raw = M · ideal + offset, in counts. Omitted parts are ideal
 * (identity, 0), so `simErrorModelArgs()` clears every error. */
export function simErrorModelArgs({
  accMatrix = IDENTITY3,
  accOffset = [0, 0, 0],
  gyrOffset = [0, 0, 0],
  magMatrix = IDENTITY3,
  magOffset = [0, 0, 0],
} = {}) {
  return f32le([
    ...flat9(accMatrix, 'accMatrix'),
    ...three(accOffset, 'accOffset'),
    ...three(gyrOffset, 'gyrOffset'),
    ...flat9(magMatrix, 'magMatrix'),
    ...three(magOffset, 'magOffset'),
  ]);
}

/** sim_set_gyr_matrix (0x85): the simulated gyroscope reads M · ideal + offset (row-major). */
export function simGyrMatrixArgs(matrix) {
  return f32le(flat9(matrix, 'gyrMatrix'));
}

/** Unit quaternion [w, x, y, z] of a rotation by `deg` about `axis` (normalised here). */
export function quatFromAxisAngle(axis, deg) {
  const n = Math.hypot(...axis);
  const h = (deg * Math.PI) / 360;
  const s = Math.sin(h) / n;
  return [Math.cos(h), axis[0] * s, axis[1] * s, axis[2] * s];
}

const H = Math.SQRT1_2;
/** The six static positions of the paper (names of wasm-fusion's `positionNames()`), as poses
 * for sim_set_pose: "X up" = the sensor x axis points up, the accelerometer reads +1 g on x. */
export const SIX_POSES = Object.freeze({
  'Z up': [1, 0, 0, 0],
  'Z down': [0, 1, 0, 0], // half a turn about x
  'Y up': [H, H, 0, 0], // +90° about x
  'Y down': [H, -H, 0, 0],
  'X up': [H, 0, -H, 0], // −90° about y
  'X down': [H, 0, H, 0],
});
/** What an ideal accelerometer reads in each of SIX_POSES, g (the paper's Table I). */
export const SIX_POSE_READINGS_G = Object.freeze({
  'Z up': [0, 0, 1],
  'Z down': [0, 0, -1],
  'Y up': [0, 1, 0],
  'Y down': [0, -1, 0],
  'X up': [1, 0, 0],
  'X down': [-1, 0, 0],
});

const QEMU_ELF = 'firmware/build/arm/marg-qemu.elf';

/** The firmware's QEMU image behind the bridge of `npm run device` (the image is built first if
 * missing); `port` 0 (the default) picks a free one. */
export async function startFirmwareBridge(options = {}) {
  if (!existsSync(QEMU_ELF)) execFileSync('bash', ['firmware/build.sh'], { stdio: 'ignore' });
  return startDeviceBridge({ port: 0, ...options });
}
