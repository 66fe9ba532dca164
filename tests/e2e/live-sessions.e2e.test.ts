// Sessions on live modules against the real firmware: three QEMU modules (simulated sensors)
// connected in the Live tab. *Record on modules* sends one `start_log_session` to each with one
// session id; the QEMU image has no SD card, so every module refuses and is named with the
// reason, and a module that does not answer (its QEMU stopped) is named too. Then the live
// clock: one module's time base runs 40 ppm fast (`sim_set_clock_ppm`), and the time base the
// page maps its samples to follows it: the fitted drift is the module's, and the samples' lag
// behind the page clock stays within a few milliseconds over the run (with MARG_E2E_LIVE_CLOCK=1,
// on a machine where three QEMUs keep real time: see the test).
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import WebSocket from 'ws';
import { fusion } from '../web/wasm';
import { type App, openApp, SCREENSHOT_DIR, SIM_OPCODE, simClockPpmArgs, startFirmwareBridge } from './harness.mjs';
import { simCommandAcked } from './live-arm.mjs';

type Bridge = Awaited<ReturnType<typeof startFirmwareBridge>>;

const FAST_PPM = 40;
/** Long enough for the fit's drift (ClockFitSettings::min_drift_span_s = 60 s of beacons) and a
 * stretch after it. */
const RUN_S = 90;

/** Every message the device sends while listening (the bridge sends its output to every client). */
function listen(url: string): { messages: Record<string, unknown>[]; close(): void } {
  const ws = new WebSocket(url);
  const decoder = new fusion.ProtocolDecoder();
  const messages: Record<string, unknown>[] = [];
  ws.on('message', (data: Buffer) => {
    for (const m of decoder.push(new Uint8Array(data)) as Record<string, unknown>[]) messages.push(m);
  });
  return { messages, close: () => ws.close() };
}

describe('sessions on three QEMU modules', () => {
  let app: App;
  const bridges: Bridge[] = [];
  beforeAll(async () => {
    for (let k = 0; k < 3; k++) bridges.push(await startFirmwareBridge({ boardId: k + 1 }));
    // The second module's crystal runs fast from the start, as a real one would.
    await simCommandAcked(bridges[1].url, SIM_OPCODE.setClockPpm, simClockPpmArgs(FAST_PPM));
    app = await openApp();
    const { page } = app;
    await page.click('#tab-live');
    for (const b of bridges) {
      await page.fill('#virtual-url', b.url);
      await page.click('#connect-virtual');
    }
    await page.waitForFunction(() => document.querySelectorAll('#live-nodes .module').length >= 3, undefined, { timeout: 60_000 });
  }, 180_000);
  afterAll(async () => {
    await app?.close();
    for (const b of bridges) await b.close();
  });

  it('Record on modules asks each module once with one session id and names each that failed and why', async () => {
    const { page } = app;
    const heard = bridges.map((b) => listen(b.url));
    await page.waitForTimeout(300);
    // The third module hangs: its QEMU is stopped until every answer is in.
    process.kill(bridges[2].qemuPid!, 'SIGSTOP');
    try {
      await page.click('[data-action=record-on-modules]');
      await page.waitForSelector('body[data-module-logging]', { timeout: 20_000 });
    } finally {
      process.kill(bridges[2].qemuPid!, 'SIGCONT');
    }
    const hook = (await page.getAttribute('body', 'data-module-logging'))!;
    expect(hook).toMatch(/^[0-9a-f]{8} /);
    const states = await page.$$eval('[data-module-log]', (items) =>
      items.map((li) => [li.getAttribute('data-state'), li.textContent ?? '']),
    );
    console.log(`Record on modules: ${hook}; ${JSON.stringify(states)}`);
    expect(states).toHaveLength(3);
    expect(states.map((s) => s[0])).toEqual(['failed', 'failed', 'failed']);
    // No SD card in the QEMU image: the card refused, and STATUS said why.
    expect(states[0][1]).toContain('the SD card refused (no SD card)');
    expect(states[1][1]).toContain('the SD card refused (no SD card)');
    expect(states[2][1]).toMatch(/no answer from the module within 3 s/);
    expect(await page.textContent('[data-module-logging-summary]')).toMatch(/0 of 3 modules logging; .+ failed/);
    await page.screenshot({ path: `${SCREENSHOT_DIR}/record-on-modules.png`, fullPage: true });
    await page.waitForTimeout(500);
    for (const h of heard) h.close();
    // One start_log_session each (opcode 0x0C), answered by NACK sd_error by the two running.
    const refusals = heard.map((h) => h.messages.filter((m) => m.type === 'nack' && m.opcode === 0x0c));
    expect(refusals[0]).toHaveLength(1);
    expect(refusals[1]).toHaveLength(1);
    expect(refusals[0][0].reason).toBe('sd_error');
    // The stopped one got it too and answered once running again (after the page gave up).
    expect(refusals[2].length).toBeLessThanOrEqual(1);
  });

  // QEMU's guest clock (SysTick interrupts) keeps the host's time only while QEMU gets the CPU it
  // needs: on this 2-core machine at load 12.9, with three QEMUs, Chromium and builds, the first
  // module's clock ran at 38 % of real time (fitted drift −619 494 ppm) and samples reached the page
  // seconds late, so no clock fit can follow it. The test runs where three QEMUs keep real time
  // (MARG_E2E_LIVE_CLOCK=1); it checks that they did before asserting the fit's figures.
  it.runIf(process.env.MARG_E2E_LIVE_CLOCK === '1')(
    'the live clock follows a module 40 ppm fast: its drift is fitted and its samples stay within a few ms of the page clock',
    async () => {
      const { page } = app;
      // Per module and second: the least lag of a sample behind the page clock, on the time base
      // the page maps it to (`LiveSession.clock`), and the drift that time base had.
      await page.evaluate(() => {
        const w = window as unknown as {
          margLive: { subscribe(l: (key: string, row: Float32Array, receivedMs: number, clock: readonly number[]) => void): () => void };
          lags: Record<string, Record<number, number>>;
          drifts: Record<string, number[]>;
          spans: Record<string, number[]>;
        };
        w.lags = {};
        w.drifts = {};
        w.spans = {};
        w.margLive.subscribe((key, row, receivedMs, clock) => {
          if (clock.length < 4) return;
          const [tRefS, hostRefMs, driftPpm] = clock;
          const hostMs = hostRefMs + (row[1] - tRefS) * 1000 * (1 - driftPpm * 1e-6);
          const lagMs = performance.timeOrigin + receivedMs - hostMs;
          const second = Math.floor(performance.now() / 1000);
          w.spans[key] ??= [row[1], performance.now(), row[1], performance.now()];
          const span = w.spans[key];
          span[2] = row[1];
          span[3] = performance.now();
          w.lags[key] ??= {};
          const lags = w.lags[key];
          lags[second] = Math.min(lags[second] ?? Infinity, lagMs);
          w.drifts[key] = [driftPpm, clock[3]];
        });
      });
      await page.waitForTimeout(RUN_S * 1000);
      const { lags, drifts, spans, names } = await page.evaluate(() => {
        const w = window as unknown as {
          margLive: { liveModules(): { key: string; linkLabel: string }[] };
          lags: Record<string, Record<number, number>>;
          drifts: Record<string, number[]>;
          spans: Record<string, number[]>;
        };
        return { lags: w.lags, drifts: w.drifts, spans: w.spans, names: w.margLive.liveModules() };
      });
      const keyOf = (b: Bridge) => names.find((m) => m.linkLabel.includes(b.url))!.key;
      // Each QEMU kept real time: module seconds per page second over the run, within 0.1 %
      // (40 ppm is 0.004 %; a starved QEMU is off by percents).
      for (const b of bridges) {
        const [t0S, page0Ms, t1S, page1Ms] = spans[keyOf(b)];
        const rate = (t1S - t0S) / ((page1Ms - page0Ms) / 1000);
        expect(Math.abs(rate - 1), `${b.url}: QEMU's clock ran at ${(rate * 100).toFixed(2)} % of real time (machine load)`).toBeLessThan(
          1e-3,
        );
      }
      const report: string[] = [];
      const spreadMs: number[] = [];
      const driftPpm: number[] = [];
      const leastLagMs: number[] = [];
      for (const b of bridges) {
        const key = keyOf(b);
        // After the drift is fitted (60 s of beacons), the last 20 s: the least lag of each second.
        const perSecond = Object.entries(lags[key])
          .sort((x, y) => Number(x[0]) - Number(y[0]))
          .map(([, v]) => v)
          .slice(-20);
        const spread = Math.max(...perSecond) - Math.min(...perSecond);
        spreadMs.push(spread);
        leastLagMs.push(...perSecond);
        driftPpm.push(drifts[key][0]);
        report.push(
          `${b.url}: drift ${drifts[key][0].toFixed(1)} ppm (${drifts[key][1]} beacons), least lag ${Math.min(...perSecond).toFixed(1)}–${Math.max(...perSecond).toFixed(1)} ms`,
        );
      }
      console.log(`live clock over ${RUN_S} s, module 2 at +${FAST_PPM} ppm:\n  ${report.join('\n  ')}`);
      // QEMU's clock runs at the host's rate: the modules' fitted drifts differ by the 40 ppm set.
      // (The fit's error is the beacons' latency jitter over 60 s: a few ppm on an idle machine,
      // more under load; 15 ppm still tells 40 from 0.)
      expect(driftPpm[1] - driftPpm[0]).toBeGreaterThan(FAST_PPM - 15);
      expect(driftPpm[1] - driftPpm[0]).toBeLessThan(FAST_PPM + 15);
      expect(Math.abs(driftPpm[2] - driftPpm[0])).toBeLessThan(15);
      // Lag: the link's latency plus the page's own (a loaded machine adds its scheduling delays).
      // The mapped time is the page's less the beacons' least latency, so a sample's least lag is
      // that latency and its own, near 0 on a local socket.
      for (const s of spreadMs) expect(s).toBeLessThan(10);
      for (const lag of leastLagMs) expect(Math.abs(lag)).toBeLessThan(15);
      expect(app.consoleErrors).toEqual([]);
    },
  );
});
