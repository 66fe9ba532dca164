// The calibration wizard's send-and-verify sequence (web/src/calibration/send-and-verify.ts)
// against a fake module channel: CAL_SET → CAL_ACK → CAL_GET compared → save_calibration → the
// live check, and each way it can fail; then once through the live stack (the connection
// manager, the live worker's logic and WASM codec, a serial port whose device answers as the
// firmware does).
import { afterEach, describe, expect, it } from 'vitest';
import { IDENTITY_BLOCK } from '../../web/src/calibration/device-block';
import { sendAndVerify } from '../../web/src/calibration/send-and-verify';
import { ModuleRefused } from '../../web/src/live/module-channel';
import { ModuleLinks } from '../../web/src/live/module-links';
import { FakeChannel, type FakeChannelOptions } from './fake-channel';
import { serialSource, until } from './fake-link';
import { FakeModule } from './fake-module';
import { FakeSerialPort } from './fake-serial-port';
import { InProcessLiveWorker } from './in-process-worker';

const FAST = { liveCheckSamples: 20, liveCheckTimeoutMs: 500, saveTimeoutMs: 500 };
/** A block unlike the module's (every coefficient moved, some not exact in f32). */
const BLOCK = { coefficients: IDENTITY_BLOCK.coefficients.map((v, i) => v + 0.01 * i + 1e-9), flags: 3 };

const channels: FakeChannel[] = [];
const channel = (options?: FakeChannelOptions) => {
  const c = new FakeChannel(options);
  channels.push(c);
  return c;
};
afterEach(() => {
  for (const c of channels.splice(0)) c.close();
});

describe('sendAndVerify', () => {
  it('sets, reads back, saves and checks the live stream, reporting each step', async () => {
    const c = channel();
    const lines: string[] = [];
    const g = await sendAndVerify(c, BLOCK, 4, (l) => lines.push(l), FAST);
    expect(c.requests.map((r) => (r.kind === 'command' ? r.name : r.kind))).toEqual(['cal_set', 'cal_get', 'save_calibration']);
    const set = c.requests[0];
    expect(set.kind === 'cal_set' && [set.calSeq, set.flags, set.coefficients]).toEqual([4, 3, BLOCK.coefficients]);
    // Only this node's calibrated samples count: the module is at rest, 1 g.
    expect(g.mean).toBeCloseTo(1, 5);
    expect(g.sigma).toBeLessThan(1e-6);
    expect(lines[0]).toBe('Sending the coefficients (CAL_SET)…');
    expect(lines).toContain('Read back: all 42 coefficients and the flags are exactly the ones sent.');
    expect(lines).toContain('Saved: the module uses this calibration after a restart too.');
    expect(lines.at(-1)).toMatch(/^The live stream is calibrated: \|a\| = 1\.0000 g \(σ 0\.0000 g over 20 samples\)\.$/);
  });

  it('checks the live stream only in an orientation none of the fit’s poses had', async () => {
    // The module rests z up; a fit with a pose z up (a little tilted) cannot be checked there.
    const tilted = [0, Math.sin(0.1), Math.cos(0.1)];
    await expect(sendAndVerify(channel(), BLOCK, 0, () => {}, FAST, [tilted, [1, 0, 0]])).rejects.toThrow(
      /no still orientation away from the fit's poses within 0.5 s: turn the module to a new orientation/,
    );
    const lines: string[] = [];
    const g = await sendAndVerify(channel(), BLOCK, 0, (l) => lines.push(l), FAST, [
      [1, 0, 0],
      [0, -1, 0],
    ]);
    expect(g.fromPosesDeg).toBeCloseTo(90, 5);
    expect(lines).toContain(
      'Checking the live stream: hold the module still in an orientation none of the 2 poses had (at least 15° from each)…',
    );
    expect(lines.at(-1)).toMatch(/over 20 samples, 90° from the nearest pose of the fit\)\.$/);
  });

  it('says the module was moving when |a| varies', async () => {
    const lines: string[] = [];
    const g = await sendAndVerify(channel({ jitterG: 0.05 }), BLOCK, 0, (l) => lines.push(l), FAST);
    expect(g.sigma).toBeCloseTo(0.05, 3);
    expect(lines.at(-1)).toMatch(/; the module was moving, so \|a\| is not \|g\|\)\.$/);
  });

  it('fails when the block read back differs from the one sent, and does not save it', async () => {
    const c = channel({ readBack: (k) => k.map((v, i) => (i === 7 ? v + 1e-3 : v)) });
    await expect(sendAndVerify(c, BLOCK, 0, () => {}, FAST)).rejects.toThrow(
      'the calibration read back differs from the one sent (coefficients 7)',
    );
    expect(c.requests.map((r) => (r.kind === 'command' ? r.name : r.kind))).toEqual(['cal_set', 'cal_get']);
  });

  it('fails when the flags read back differ', async () => {
    const c = channel({ readBackFlags: (f) => f & ~1 });
    await expect(sendAndVerify(c, BLOCK, 0, () => {}, FAST)).rejects.toThrow(/\(coefficients none, flags\)$/);
  });

  it('fails with the module’s reason when saving is refused', async () => {
    const c = channel({ refuse: { save_calibration: 10 } });
    const failure = sendAndVerify(c, BLOCK, 0, () => {}, FAST);
    await expect(failure).rejects.toBeInstanceOf(ModuleRefused);
    await expect(failure).rejects.toThrow('the module refused the request (10)');
  });

  it('fails when no calibrated samples arrive', async () => {
    const lines: string[] = [];
    await expect(sendAndVerify(channel({ silent: true }), BLOCK, 0, (l) => lines.push(l), FAST)).rejects.toThrow(
      'no calibrated samples arrived within 0.5 s (is the module streaming?)',
    );
    expect(lines.at(-1)).toBe('Checking the live stream…');
  });
});

describe('sendAndVerify through the live stack', () => {
  it('frames CAL_SET in the worker, the module puts it in force, and what it reads back and streams is checked', async () => {
    const links = new ModuleLinks(
      new InProcessLiveWorker(),
      { changed: () => {}, rows: () => {} },
      {
        handshakeTries: 5,
        handshakeIntervalMs: 50,
        retryDelayMs: () => 30,
        beaconIntervalMs: 100,
      },
    );
    const port = new FakeSerialPort();
    const module = new FakeModule(port);
    try {
      const link = await links.add(serialSource(port));
      await until(() => link.state === 'streaming' && link.nodeIds.length > 0);
      const channel = links.channel(link, link.nodeIds[0])!;
      const lines: string[] = [];
      const g = await sendAndVerify(channel, BLOCK, 4, (l) => lines.push(l), { ...FAST, liveCheckTimeoutMs: 3000 });
      const sent = module.requests.filter((m) => m.type === 'cal_set' || m.type === 'cal_get' || m.command === 'save_calibration');
      expect(sent.map((m) => m.command ?? m.type).slice(-3)).toEqual(['cal_set', 'cal_get', 'save_calibration']);
      expect(sent.at(-3)).toMatchObject({ cal_seq: 4, flags: 3, crc_ok: true });
      expect(lines).toContain('Read back: all 42 coefficients and the flags are exactly the ones sent.');
      expect(Number.isFinite(g.mean)).toBe(true);
    } finally {
      module.stop();
      await links.closeAll();
    }
  });
});
