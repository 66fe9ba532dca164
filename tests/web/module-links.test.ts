// The connection manager (web/src/live/module-links.ts) with the live worker's real logic and
// WASM decoder, over Web Serial ports whose device side answers as the firmware does: several
// links at once, each decoded on its own; handshake; a link lost and reopened (retry, or the
// port's `connect` event) while the others keep streaming; a silent device; ask() answers.
import { afterEach, describe, expect, it } from 'vitest';
import { LiveRow } from '../../web/src/live/live-messages';
import { ask, ModuleRefused } from '../../web/src/live/module-channel';
import { type ModuleLink, ModuleLinks } from '../../web/src/live/module-links';
import { serialSource, until } from './fake-link';
import { FakeModule } from './fake-module';
import { FakeSerialPort } from './fake-serial-port';
import { InProcessLiveWorker } from './in-process-worker';

const FAST = { handshakeTries: 5, handshakeIntervalMs: 50, retryDelayMs: () => 30, beaconIntervalMs: 100 };

/** What the manager reported, per link. */
class EventLog {
  readonly rows = new Map<number, number>();
  readonly nodes = new Map<number, Set<number>>();
  readonly states: string[] = [];
  readonly bytes = new Map<number, number>();
  changed(link: ModuleLink) {
    this.states.push(`${link.id}:${link.state}`);
  }
  addRows(link: ModuleLink, rows: Float32Array, rowLength: number) {
    this.rows.set(link.id, (this.rows.get(link.id) ?? 0) + rows.length / rowLength);
    const set = this.nodes.get(link.id) ?? new Set();
    for (let off = 0; off < rows.length; off += rowLength) set.add(rows[off + LiveRow.node]);
    this.nodes.set(link.id, set);
  }
}

function setUp() {
  const events = new EventLog();
  const links = new ModuleLinks(
    new InProcessLiveWorker(),
    {
      changed: (l) => events.changed(l),
      rows: (l, r, n) => events.addRows(l, r, n),
      bytes: (l, b) => events.bytes.set(l.id, (events.bytes.get(l.id) ?? 0) + b.length),
    },
    FAST,
  );
  return { events, links };
}

const modules: FakeModule[] = [];
const module = (port: FakeSerialPort, options?: ConstructorParameters<typeof FakeModule>[1]) => {
  const m = new FakeModule(port, options);
  modules.push(m);
  return m;
};
afterEach(() =>
  modules.splice(0).forEach((m) => {
    m.stop();
  }),
);

describe('ModuleLinks', () => {
  it('streams two links at once, each with its own session, and one lost link leaves the other streaming', async () => {
    const { events, links } = setUp();
    const [pa, pb] = [new FakeSerialPort(), new FakeSerialPort()];
    module(pa);
    const mb = module(pb);
    const a = await links.add(serialSource(pa));
    const b = await links.add(serialSource(pb));
    await until(() => a.state === 'streaming' && b.state === 'streaming');
    expect(a.info?.serial).toBeTypeOf('string');
    // The handshake: resynchronise, DEVICE_INFO, then the calibration in force, then stream.
    expect(mb.requests.map((r) => r.command ?? r.type).slice(-3)).toEqual(['get_info', 'cal_get', 'start_stream']);
    await until(() => (events.rows.get(a.id) ?? 0) > 50 && (events.rows.get(b.id) ?? 0) > 50);
    expect([...events.nodes.get(a.id)!]).toEqual([1]);
    expect(a.nodeIds).toEqual([1]);

    pb.unplug();
    mb.stop();
    await until(() => b.state === 'lost');
    expect(b.lostReason).toMatch(/device has been lost/);
    const aRows = events.rows.get(a.id)!;
    const bRows = events.rows.get(b.id)!;
    await new Promise((r) => setTimeout(r, 200));
    expect(events.rows.get(a.id)!).toBeGreaterThan(aRows + 10); // the other link keeps streaming
    expect(events.rows.get(b.id)).toBe(bRows);
    expect(b.state).toBe('lost'); // a serial port is not retried: it waits for `connect`

    // The port comes back (Chrome's `connect` event): the same link is reopened and streams again.
    module(pb);
    expect(await links.portReturned(pb as unknown as SerialPort)).toBe(b);
    await until(() => b.state === 'streaming');
    expect(b.reconnects).toBe(1);
    await until(() => events.rows.get(b.id)! > bRows + 20);
    expect(links.all).toHaveLength(2);
    await links.closeAll();
    expect(links.all).toHaveLength(0);
    expect(pa.readable).toBeNull();
    expect(events.states).toContain(`${a.id}:closed`);
  });

  it('retries a lost link that can be retried until it opens again', async () => {
    const { links } = setUp();
    const port = new FakeSerialPort();
    module(port);
    const link = await links.add(serialSource(port, true));
    await until(() => link.state === 'streaming');
    port.failOpen = true; // gone for a while: the first reopen attempts fail
    port.unplug();
    await until(() => link.state === 'lost');
    const opensBefore = port.opened;
    await new Promise((r) => setTimeout(r, 150));
    expect(link.state).toBe('lost');
    port.failOpen = false;
    module(port);
    await until(() => link.state === 'streaming');
    expect(port.opened).toBe(opensBefore + 1);
    await links.closeAll();
  });

  it('reports a device that never answers as silent, and refuses a link that cannot open', async () => {
    const { links } = setUp();
    const port = new FakeSerialPort();
    const m = module(port, { silent: true });
    const link = await links.add(serialSource(port));
    await until(() => link.state === 'silent');
    expect(m.requests.filter((r) => r.command === 'get_info')).toHaveLength(FAST.handshakeTries);
    const gone = new FakeSerialPort();
    gone.failOpen = true;
    await expect(links.add(serialSource(gone))).rejects.toThrow(/Failed to open/);
    expect(links.all).toEqual([link]);
    await links.closeAll();
  });
});

describe('ask() over a module channel', () => {
  it('resolves on the ACK of its request, rejects on NACK, on timeout and when the link ends', async () => {
    const { links } = setUp();
    const port = new FakeSerialPort();
    module(port, { refuse: { start_log: 10 } });
    const link = await links.add(serialSource(port));
    await until(() => link.state === 'streaming');
    const channel = links.channel(link, 1)!;
    expect(channel.nodeId).toBe(1);
    expect(channel.info.serial).toBe(link.info!.serial);

    const ack = await ask(channel, { kind: 'command', name: 'save_calibration' }, 'ack');
    expect(ack).toMatchObject({ type: 'ack', opcode: 7 });
    const info = await ask(channel, { kind: 'command', name: 'get_info' }, 'device_info');
    expect(info.serial).toBe(link.info!.serial);
    const refused = await ask(channel, { kind: 'command', name: 'start_log' }, 'ack').catch((e) => e);
    expect(refused).toBeInstanceOf(ModuleRefused);
    expect(refused.reason).toBe('sd_error');
    // An unknown command fails in the worker (it has no frame): the request rejects at once.
    await expect(ask(channel, { kind: 'command', name: 'self_destruct' }, 'ack')).rejects.toThrow(/unknown command/);
    // get_status: the fake module does not answer it.
    await expect(ask(channel, { kind: 'command', name: 'get_status' }, 'status', 200)).rejects.toThrow(
      /no answer from the module within 0.2 s/,
    );

    const pending = ask(channel, { kind: 'command', name: 'get_status' }, 'status', 5000);
    port.unplug();
    await expect(pending).rejects.toThrow(/the link ended: the connection was lost/);
    await expect(channel.send({ kind: 'command', name: 'get_info' })).rejects.toThrow(/no longer connected/);
    expect(links.channel(link, 1)).toBeUndefined();
    await links.closeAll();
  });
});
