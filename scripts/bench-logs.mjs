// `npm run bench:logs`: open an hour-long three-module log (≈ 1.1 M samples, written from a real
// BROAD trial by csv_to_log) in the app in headless Chromium, as a dropped file, and print: time
// until its first part plays (the worker decodes and fuses it as it reads, `state=streaming`) and
// until the whole recording is loaded and playing (`state=playing`); the page's renderer memory
// growth relative to the file size; the longest main-thread task while loading and while playing;
// the frame rate while loading and after.
//   `-- --profile`: also profile the page's main thread while loading (the Chrome DevTools CPU
//   profiler) and print the functions that fill its busy stretches of 50 ms or more.
import { mkdirSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { openApp } from '../tests/e2e/harness.mjs';
import { runTool } from './run-tool.mjs';

const repo = resolve(new URL('..', import.meta.url).pathname);
const dir = join(repo, 'node_modules/.cache/marg-bench');
mkdirSync(dir, { recursive: true });
const file = join(dir, 'LOG3X1H.BIN');
const trial = join(repo, '../shared/broad/06_undisturbed_fast_rotation_A.csv.gz');
// 3 modules × 360 000 samples = one hour at 100 Hz (the trial decimated to ≈ 95 Hz, looped).
runTool('csv_to_log', [trial, file, '--every', '3', '--nodes', '3', '--duration', '3780']);
const fileBytes = statSync(file).size;

/** Summed resident memory of Chromium's renderer processes (the page and its workers), bytes. */
function rendererRss() {
  let total = 0;
  for (const pid of readdirSync('/proc').filter((p) => /^\d+$/.test(p))) {
    try {
      const cmd = readFileSync(`/proc/${pid}/cmdline`, 'utf8');
      if (!cmd.includes('--type=renderer')) continue;
      const kb = /VmRSS:\s+(\d+)/.exec(readFileSync(`/proc/${pid}/status`, 'utf8'))?.[1];
      total += Number(kb ?? 0) * 1024;
    } catch {
      // the process ended meanwhile
    }
  }
  return total;
}

const profiling = process.argv.includes('--profile');

/** The functions (self time) that fill the profile's busy stretches of at least `minMs` (runs of
 * samples without idle; `(program)` is the browser's own work: layout, paint, messages): what a long
 * task is made of, without mapping the profiler's clock onto the page's. */
function busyStretches(profile, minMs = 50) {
  const nodes = new Map(profile.nodes.map((n) => [n.id, n]));
  const idle = (id) => nodes.get(id).callFrame.functionName === '(idle)';
  const stretches = [];
  let run = [];
  let runUs = 0;
  const close = () => {
    if (runUs >= minMs * 1000) stretches.push({ ms: runUs / 1000, samples: run });
    run = [];
    runUs = 0;
  };
  for (const [i, id] of profile.samples.entries()) {
    const dtUs = profile.timeDeltas[i + 1] ?? 0;
    if (idle(id)) {
      close();
      continue;
    }
    run.push([id, dtUs]);
    runUs += dtUs;
  }
  close();
  return stretches.map(({ ms, samples }) => {
    const byFunction = new Map();
    for (const [id, dtUs] of samples) {
      const f = nodes.get(id).callFrame;
      const name = `${f.functionName || '(anonymous)'} ${f.url.split('/').pop()}:${f.lineNumber + 1}`;
      byFunction.set(name, (byFunction.get(name) ?? 0) + dtUs / 1000);
    }
    const top = [...byFunction].sort((a, b) => b[1] - a[1]).slice(0, 6);
    return `${ms.toFixed(0)} ms: ${top.map(([n, t]) => `${n} ${t.toFixed(0)}`).join(', ')}`;
  });
}

const app = await openApp();
const { page } = app;
const cdp = profiling ? await page.context().newCDPSession(page) : undefined;
try {
  await page.waitForSelector('body[data-state=playing]', { timeout: 60_000 }); // the demo
  // Fetch the file into the page first, so the timing starts where a user's drop would.
  await page.evaluate(async (url) => {
    const buf = await (await fetch(url)).arrayBuffer();
    window.__benchFile = new File([buf], 'LOG3X1H.BIN');
  }, `/@fs${file}`);
  await page.waitForTimeout(500);
  const baseline = rendererRss();
  let peak = baseline;
  const sampler = setInterval(() => (peak = Math.max(peak, rendererRss())), 25);
  if (cdp) {
    await cdp.send('Profiler.enable');
    await cdp.send('Profiler.setSamplingInterval', { interval: 500 }); // µs
    await cdp.send('Profiler.start');
  }
  const loading = await page.evaluate(
    () =>
      new Promise((done) => {
        const longTasks = [];
        new PerformanceObserver((list) =>
          list.getEntries().forEach((e) => {
            longTasks.push(e.duration);
            longAt.push(`${e.duration.toFixed(0)} ms at ${(e.startTime - start).toFixed(0)} ms`);
          }),
        ).observe({ type: 'longtask' });
        const longAt = [];
        const start = performance.now();
        let firstMs;
        let frames = 0;
        let framesFromMs;
        const loadedS = [];
        const tick = () => {
          frames++;
          if (firstMs === undefined || document.body.dataset.state === 'streaming') requestAnimationFrame(tick);
        };
        new MutationObserver((_, obs) => {
          const state = document.body.dataset.state;
          if (document.body.dataset.loadedS) loadedS.push(document.body.dataset.loadedS);
          if (firstMs === undefined && (state === 'streaming' || state === 'playing')) {
            firstMs = performance.now() - start;
            framesFromMs = performance.now();
            requestAnimationFrame(tick);
          }
          if (state === 'playing' || state === 'error') {
            obs.disconnect();
            const loadedMs = performance.now() - start;
            const fps = (frames * 1000) / (performance.now() - framesFromMs);
            // Let the first frames render before reading the long tasks.
            setTimeout(
              () =>
                done({
                  firstMs,
                  ms: loadedMs,
                  fps,
                  state,
                  loadedS,
                  longest: Math.max(0, ...longTasks),
                  longAt,
                  status: document.getElementById('status').textContent,
                }),
              300,
            );
          }
        }).observe(document.body, { attributes: true, attributeFilter: ['data-state', 'data-loaded-s'] });
        const dt = new DataTransfer();
        dt.items.add(window.__benchFile);
        document.body.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
      }),
  );
  clearInterval(sampler);
  const profile = cdp ? (await cdp.send('Profiler.stop')).profile : undefined;
  if (loading.state !== 'playing') throw new Error(`the file did not open: ${loading.status}`);
  const summary = await page.textContent('#summary');
  const playing = await page.evaluate(
    () =>
      new Promise((done) => {
        const longTasks = [];
        new PerformanceObserver((list) =>
          list.getEntries().forEach((e) => {
            longTasks.push(e.duration);
          }),
        ).observe({ type: 'longtask' });
        let frames = 0;
        const start = performance.now();
        const tick = () => {
          frames++;
          if (performance.now() - start < 3000) requestAnimationFrame(tick);
          else done({ fps: (frames * 1000) / (performance.now() - start), longest: Math.max(0, ...longTasks) });
        };
        requestAnimationFrame(tick);
      }),
  );
  const samples = /samples\s*([\d,]+)/.exec(summary)?.[1] ?? '?';
  console.log(`bench:logs — ${(fileBytes / 1e6).toFixed(1)} MB log, 3 modules × ${samples} samples, headless Chromium (SwiftShader)\n`);
  console.log('| measure | value | target |');
  console.log('|---|---|---|');
  const extents = loading.loadedS.filter((v) => v !== 'all').map(Number);
  console.log(
    `| drop → first part playing (decoded, fused with robust) | ${(loading.firstMs / 1000).toFixed(2)} s | ≤ 1.0 s (issue #17) |`,
  );
  console.log(`| drop → whole recording loaded, playing | ${(loading.ms / 1000).toFixed(2)} s | |`);
  console.log(
    `| loaded extent while loading | ${extents.length} steps, ${(extents[0] ?? 0).toFixed(0)} s → ${(extents.at(-1) ?? 0).toFixed(0)} s, then all | |`,
  );
  console.log(
    `| renderer memory growth / file size | ${((peak - baseline) / fileBytes).toFixed(2)} × (${((peak - baseline) / 1e6).toFixed(0)} MB) | ≤ 4 × |`,
  );
  console.log(`| longest main-thread task while loading | ${loading.longest.toFixed(0)} ms | ≤ 50 ms |`);
  console.log(`| longest main-thread task while playing (3 s) | ${playing.longest.toFixed(0)} ms | ≤ 50 ms |`);
  console.log(`| frame rate while loading (first part playing) | ${loading.fps.toFixed(0)} fps | |`);
  console.log(`| frame rate while playing | ${playing.fps.toFixed(0)} fps | |`);
  console.log(`\n${loading.status}`);
  if (loading.longAt.length) console.log(`Long tasks while loading (after the drop): ${loading.longAt.join(', ')}`);
  if (profile) {
    console.log('\nMain thread busy ≥ 50 ms while loading (CPU profile; self time ms of the six largest functions):');
    for (const line of busyStretches(profile)) console.log(`* ${line}`);
  }
} finally {
  await app.close();
}
