// `npm run bench:live`: six modules at ≈ 100 Hz streamed in real time to the app's live view in
// headless Chromium, and measured there: frame rate and the latency from a chunk of bytes
// reaching the page to the drawn pose showing it. Two set-ups, each measured in turn:
//   * six modules on one link (node ids 1–6 interleaved on one virtual module);
//   * six links (six virtual modules, one module each, node ids 1–6), as six Bluetooth ports.
// `--links 1` or `--links 6` measures one of them only.
// `--limb`: the live limb instead — three modules on an arm, aligned in the Limbs tab, moving:
// frame rate, limb poses drawn per second and the latency from a chunk of bytes reaching the page
// to the limb drawn from it. The modules are the crate's simulated arm session (a still reference
// pose, then every joint moving; looped) written as logs and paced like the streams above;
// `--limb-qemu` uses three QEMU firmware modules instead (the forearm rocking), which on this
// 2-core machine also measures the emulators taking the CPU from the browser.
// The streams are a real BROAD trial written by csv_to_log, paced at their own byte rate (so ≈ 95
// samples/s per module) by local WebSocket servers.
import { mkdirSync, readFileSync } from 'node:fs';
import { loadavg } from 'node:os';
import { join, resolve } from 'node:path';
import { openApp, SCREENSHOT_DIR, startFirmwareBridge, startPacedStream } from '../tests/e2e/harness.mjs';
import { alignLiveArm, poseArm, rock, simulatedArmLogs } from '../tests/e2e/live-arm.mjs';
import { runTool } from './run-tool.mjs';

const repo = resolve(new URL('..', import.meta.url).pathname);
const dir = join(repo, 'node_modules/.cache/marg-bench');
mkdirSync(dir, { recursive: true });
const MODULES = 6;
const DURATION_S = 40;
const LIMB_DURATION_S = 60;
const MEASURE_MS = 10_000;
const arg = process.argv.indexOf('--links');
const setups = arg > 0 ? [Number(process.argv[arg + 1])] : [1, MODULES];

function makeLog(name, extra) {
  const file = join(dir, name);
  runTool('csv_to_log', [
    join(repo, '../shared/broad/06_undisturbed_fast_rotation_A.csv.gz'),
    file,
    '--every',
    '3',
    '--duration',
    String(DURATION_S),
    ...extra,
  ]);
  return readFileSync(file);
}

async function measure(links) {
  const streams =
    links === 1
      ? [makeLog('LIVE6X.BIN', ['--nodes', String(MODULES)])]
      : Array.from({ length: MODULES }, (_, k) => makeLog(`LIVE1N${k + 1}.BIN`, ['--node', String(k + 1)]));
  const servers = await Promise.all(streams.map((stream) => startPacedStream(stream, DURATION_S)));
  const app = await openApp();
  const { page } = app;
  try {
    await page.click('#tab-live');
    for (const wss of servers) {
      await page.fill('#virtual-url', `ws://127.0.0.1:${wss.address().port}`);
      await page.click('#connect-virtual');
    }
    await page.waitForFunction(
      (n) => document.querySelectorAll('#live-nodes [data-module]').length === n && Number(document.body.dataset.liveSamples ?? 0) > 300,
      MODULES,
      { timeout: 30_000 },
    );
    const result = await page.evaluate(
      (ms) =>
        new Promise((done) => {
          const live = window.margLive;
          live.latenciesMs.length = 0;
          let frames = 0;
          const start = performance.now();
          const tick = () => {
            frames++;
            if (performance.now() - start < ms) requestAnimationFrame(tick);
            else {
              const l = [...live.latenciesMs].sort((a, b) => a - b);
              const q = (p) => l[Math.min(l.length - 1, Math.floor(p * l.length))];
              const modules = document.querySelectorAll('#live-nodes [data-module]').length;
              const linkCount = document.querySelectorAll('#live-nodes [data-link]').length;
              const rates = [...document.querySelectorAll('#live-nodes [data-module] [data-role=rate]')].map((e) => e.textContent);
              done({
                fps: (frames * 1000) / (performance.now() - start),
                median: q(0.5),
                p95: q(0.95),
                count: l.length,
                modules,
                linkCount,
                rates,
              });
            }
          };
          requestAnimationFrame(tick);
        }),
      MEASURE_MS,
    );
    await page.screenshot({ path: join(SCREENSHOT_DIR, `bench-live-${links}-link${links > 1 ? 's' : ''}.png`) });
    console.log(
      `\nbench:live — ${result.modules} modules on ${result.linkCount} link${result.linkCount > 1 ? 's' : ''} (${result.rates.join(', ')}), ${MEASURE_MS / 1000} s in headless Chromium (SwiftShader)\n`,
    );
    console.log('| measure | value | target |');
    console.log('|---|---|---|');
    console.log(`| frame rate | ${result.fps.toFixed(1)} fps | ≥ 55 fps |`);
    console.log(`| bytes reach the page → pose drawn, median | ${result.median.toFixed(1)} ms | ≤ 25 ms |`);
    console.log(`| same, 95th percentile | ${result.p95.toFixed(1)} ms | |`);
    console.log(`| frames measured | ${result.count} | |`);
  } finally {
    await app.close();
    for (const wss of servers) wss.close();
  }
}

/** Frames, limb poses and their latencies over `ms` in the page. */
async function measureLimb(qemu) {
  const bridges = [];
  const servers = [];
  let app;
  try {
    if (qemu) {
      for (let k = 0; k < 3; k++) bridges.push(await startFirmwareBridge({ boardId: k + 1 }));
      await poseArm(bridges);
    } else {
      for (const log of simulatedArmLogs(join(dir, 'arm'), LIMB_DURATION_S)) {
        const wss = await startPacedStream(log, LIMB_DURATION_S);
        servers.push(wss);
        bridges.push({ url: `ws://127.0.0.1:${wss.address().port}` });
      }
    }
    app = await openApp();
    const { page } = app;
    await alignLiveArm(page, bridges);
    if (qemu) await rock(bridges[1].url, 120);
    // (The paced session is past its 13 s of reference pose and moving by then.)
    await page.waitForTimeout(qemu ? 2000 : 14_000);
    const result = await page.evaluate(
      (ms) =>
        new Promise((done) => {
          const limb = window.margLimbs.liveLimb;
          const parts = [
            'latenciesMs',
            'poseMs',
            'workerMs',
            'toPostedMs',
            'postedToPageMs',
            'frameWaitMs',
            'drawMs',
            'findMs',
            'findPageMs',
          ];
          for (const p of parts) limb[p].length = 0;
          const poses0 = limb.posesDrawn;
          let frames = 0;
          const start = performance.now();
          const tick = () => {
            frames++;
            if (performance.now() - start < ms) return requestAnimationFrame(tick);
            const s = (performance.now() - start) / 1000;
            const l = [...limb.latenciesMs].sort((a, b) => a - b);
            const q = (p) => l[Math.min(l.length - 1, Math.floor(p * l.length))];
            // The modules' rates from the limb's own tracks (the Live tab's list is not drawn while hidden).
            const rates = limb.tracks.map((t) => `${(t.window(t.latestS - 2, Infinity).tS.length / 2).toFixed(0)} Hz`);
            const median = (list) => {
              const x = [...list].sort((a, b) => a - b);
              return x[Math.floor(x.length / 2)] ?? NaN;
            };
            done({
              parts: Object.fromEntries(parts.map((p) => [p, median(limb[p])])),
              findMax: Math.max(...limb.findMs),
              findPageMax: Math.max(...limb.findPageMs),
              fps: frames / s,
              posesPerS: (limb.posesDrawn - poses0) / s,
              median: q(0.5),
              p95: q(0.95),
              count: l.length,
              rates,
            });
          };
          requestAnimationFrame(tick);
        }),
      MEASURE_MS,
    );
    await page.screenshot({ path: join(SCREENSHOT_DIR, 'bench-live-limb.png') });
    const what = qemu
      ? 'three QEMU modules on an arm, the forearm rocking'
      : 'the simulated arm session as three paced module logs, every joint moving';
    console.log(
      `\nbench:live --limb${qemu ? '-qemu' : ''} — ${what} (${result.rates.join(', ')}), ${MEASURE_MS / 1000} s in headless Chromium (SwiftShader), load average ${loadavg()[0].toFixed(1)} at ${new Date().toISOString().slice(11, 16)} UTC\n`,
    );
    console.log('| measure | value | target |');
    console.log('|---|---|---|');
    console.log(`| frame rate | ${result.fps.toFixed(1)} fps | ≥ 55 fps |`);
    console.log(`| limb poses drawn | ${result.posesPerS.toFixed(1)} /s | |`);
    console.log(`| bytes reach the page → limb drawn, median | ${result.median.toFixed(1)} ms | ≤ 25 ms |`);
    console.log(`| same, 95th percentile | ${result.p95.toFixed(1)} ms | |`);
    const p = result.parts;
    console.log(`| of which: live worker (bytes → frames → samples → orientation, and back), median | ${p.workerMs.toFixed(1)} ms | |`);
    console.log(`|   bytes → the worker posts the rows (hop there, decoding, fusion), median | ${p.toPostedMs.toFixed(1)} ms | |`);
    console.log(`|   posted → the page takes them (hop back, page busy meanwhile), median | ${p.postedToPageMs.toFixed(1)} ms | |`);
    console.log(`| of which: waiting for the next animation frame, median | ${p.frameWaitMs.toFixed(1)} ms | |`);
    console.log(`| of which: computing the pose on the page, median | ${p.poseMs.toFixed(2)} ms | |`);
    console.log(`| of which: drawing the limb (3D, side view, readout, plot), median | ${p.drawMs.toFixed(1)} ms | |`);
    console.log(
      `| still/flexion detectors (every 0.4 s, in the limbs worker): request → answer, median / max | ${p.findMs.toFixed(1)} / ${result.findMax.toFixed(1)} ms | |`,
    );
    console.log(
      `| of which on the page (windows copied out and posted), median / max | ${p.findPageMs.toFixed(2)} / ${result.findPageMax.toFixed(1)} ms | |`,
    );
    console.log(`| poses measured | ${result.count} | |`);
  } finally {
    await app?.close();
    for (const b of bridges) await b.close?.();
    for (const wss of servers) wss.close();
  }
}

if (process.argv.includes('--limb')) await measureLimb(false);
else if (process.argv.includes('--limb-qemu')) await measureLimb(true);
else for (const links of setups) await measure(links);
