// *Record on modules* (web/src/live/module-logging.ts) over the live stack's real connection
// manager, live worker logic and WASM framing, with three modules on their own ports: one
// `start_log_session` each with one session id; a module whose card refuses (why: its answer to
// GET_STATUS, else its last STATUS) and one that does not answer are named with the reason while
// the first logs; Stop reaches only the one logging.
import { afterEach, describe, expect, it } from 'vitest';
import { ModuleRefused } from '../../web/src/live/module-channel';
import { ModuleLinks } from '../../web/src/live/module-links';
import { logFailure, ModuleLogging, newSessionId } from '../../web/src/live/module-logging';
import { serialSource, until } from './fake-link';
import { FakeModule, type FakeModuleOptions } from './fake-module';
import { FakeSerialPort } from './fake-serial-port';
import { InProcessLiveWorker } from './in-process-worker';

const FAST = { handshakeTries: 5, handshakeIntervalMs: 50, retryDelayMs: () => 30, beaconIntervalMs: 100 };
const modules: FakeModule[] = [];
afterEach(() => {
  for (const m of modules.splice(0)) m.stop();
});

async function connect(links: ModuleLinks, name: string, options: FakeModuleOptions) {
  const port = new FakeSerialPort();
  const device = new FakeModule(port, options);
  modules.push(device);
  const link = await links.add(serialSource(port));
  await until(() => link.state === 'streaming');
  return { name, device, link, channel: links.channel(link, 1)! };
}

const sent = (device: FakeModule, command: string) => device.requests.filter((r) => r.type === 'command' && r.command === command);

describe('Record on modules', () => {
  it('starts every module with one session id, names the ones that failed and why, and stops the ones logging', async () => {
    const links = new ModuleLinks(new InProcessLiveWorker(), { changed: () => {}, rows: () => {} }, FAST);
    const thigh = await connect(links, 'thigh', {});
    // The shank's card is full now (its answer to GET_STATUS), whatever its last STATUS said; the
    // hand answers no GET_STATUS, so its last STATUS tells why.
    const shank = await connect(links, 'shank', { refuse: { start_log_session: 10 }, sdState: 4 });
    const foot = await connect(links, 'foot', { unanswered: ['start_log_session'] });
    const hand = await connect(links, 'hand', { refuse: { start_log_session: 10 } });
    const logging = new ModuleLogging(400);
    let changes = 0;
    logging.onChange = () => changes++;

    await logging.start(
      [thigh, shank, foot, hand].map((m) => ({
        name: m.name,
        channel: m.channel,
        sdState: () => (m.name === 'thigh' ? undefined : 'absent'),
      })),
      0x5ec00042,
    );

    for (const m of [thigh, shank, foot, hand]) {
      const starts = sent(m.device, 'start_log_session');
      expect(starts, m.name).toHaveLength(1);
      expect(starts[0].session_id).toBe(0x5ec00042);
    }
    expect(logging.sessionId).toBe(0x5ec00042);
    expect(logging.entries.map((e) => [e.name, e.state])).toEqual([
      ['thigh', 'logging'],
      ['shank', 'failed'],
      ['foot', 'failed'],
      ['hand', 'failed'],
    ]);
    expect(sent(shank.device, 'get_status')).toHaveLength(1);
    expect(sent(foot.device, 'get_status')).toHaveLength(0);
    expect(logging.entries[1].reason).toBe('the SD card refused (card full)');
    expect(logging.entries[2].reason).toBe('no answer from the module within 0.4 s');
    expect(logging.entries[3].reason).toBe('the SD card refused (no SD card)');
    expect(logging.running).toBe(true);
    expect(changes).toBeGreaterThanOrEqual(4); // the start, then each module's answer

    await logging.stop();
    expect(sent(thigh.device, 'stop_log')).toHaveLength(1);
    expect(sent(shank.device, 'stop_log')).toHaveLength(0);
    expect(sent(foot.device, 'stop_log')).toHaveLength(0);
    expect(sent(hand.device, 'stop_log')).toHaveLength(0);
    expect(logging.entries[0].state).toBe('stopped');
    expect(logging.running).toBe(false);
    await links.closeAll();
  });

  it('a link that ends while logging is named; session ids are never 0; refusals read in the user’s words', () => {
    const logging = new ModuleLogging();
    logging.entries = [{ name: 'thigh', state: 'logging', reason: '', module: { name: 'thigh', channel: undefined as never } }];
    logging.linkEnded('thigh', 'the connection was lost');
    expect(logging.entries[0].state).toBe('failed');
    expect(logging.entries[0].reason).toMatch(/the link ended \(the connection was lost\)/);

    const draws = [0, 0, 7];
    expect(newSessionId(() => draws.shift()!)).toBe(7);
    expect(newSessionId(() => 2 ** 32 - 1)).toBe(2 ** 32 - 1);
    expect(logFailure(new ModuleRefused('unknown_command'), undefined)).toMatch(/firmware has no sessions/);
    expect(logFailure(new ModuleRefused('sd_error'), 'full')).toBe('the SD card refused (card full)');
    expect(logFailure(new ModuleRefused('sd_error'), undefined)).toMatch(/no card, a card error or low supply/);
    expect(logFailure(new ModuleRefused('busy'), undefined)).toBe('the module refused (busy)');
  });
});
