// The connection manager: every link the live view has open (one per serial port or virtual
// module; a link may carry several modules told apart by node id), each with its own decoding
// session in the live worker, its own handshake, status and reconnect. A link that goes away
// is marked lost and reopened when it can be (the virtual module by retrying, a serial port
// when Chrome's `connect` event says it is back); the other links are not affected.
import type { LiveReply, LiveRequest, ModuleRequest } from './live-messages';
import type { ModuleChannel, ModuleListener } from './module-channel';
import type { ByteLink } from './transport';

/** How to (re)open one link. */
export interface LinkSource {
  /** Shown until the module has said who it is. */
  readonly label: string;
  open(onBytes: (bytes: Uint8Array) => void): Promise<ByteLink>;
  /** Retry by itself after the link is lost (a WebSocket can be retried; a serial port that
   * went away comes back with a `connect` event instead). */
  readonly retry: boolean;
  /** The Web Serial port behind the link, to match `connect` events and granted ports. */
  readonly port?: SerialPort;
}

/** `connecting`: opened, waiting for DEVICE_INFO; `streaming`: it answered and streams;
 * `silent`: open but no DEVICE_INFO after every try; `lost`: went away, waiting to reopen;
 * `closed`: closed by the user. */
export type LinkState = 'connecting' | 'streaming' | 'silent' | 'lost' | 'closed';

export interface LinkEvents {
  /** State, device info or status of a link changed. */
  changed(link: ModuleLink): void;
  /** Fused sample rows of a link (layout `LiveRow`); `receivedMs` of the oldest bytes in them,
   * `postedMs` when the live worker posted them (both performance.now() of the page). */
  rows(link: ModuleLink, rows: Float32Array, rowLength: number, receivedMs: number, postedMs: number): void;
  /** Raw bytes as read (for the recorder), before decoding. */
  bytes?(link: ModuleLink, bytes: Uint8Array): void;
  /** Decoded messages other than samples. */
  messages?(link: ModuleLink, messages: Record<string, unknown>[]): void;
}

/** The live worker, or anything that answers its messages the same way (tests run its logic in-process). */
export interface LiveWorkerPort {
  postMessage(msg: LiveRequest, transfer?: Transferable[]): void;
  onmessage: ((event: MessageEvent<LiveReply>) => void) | null;
}

export interface LinkTiming {
  /** DEVICE_INFO requests before a link is reported silent, and the wait after each. */
  handshakeTries: number;
  handshakeIntervalMs: number;
  /** Wait before reopen attempt `n` (1, 2, …) of a lost link. */
  retryDelayMs(attempt: number): number;
  /** Between two time beacons while streaming. */
  beaconIntervalMs: number;
}

export const DEFAULT_TIMING: LinkTiming = {
  handshakeTries: 20, // a module may still be booting (≈ 2 s in QEMU)
  handshakeIntervalMs: 500,
  retryDelayMs: (attempt) => Math.min(5000, 500 * attempt),
  beaconIntervalMs: 1000,
};

/** One link and what is known about the module(s) on it. */
export class ModuleLink {
  state: LinkState = 'connecting';
  byteLink?: ByteLink;
  info?: Record<string, unknown>;
  status?: Record<string, unknown>;
  linkErrors = 0;
  /** Messages other than samples dropped for coming too fast (a broken or hostile device). */
  messagesDropped = 0;
  calibrated = false;
  /** The module's clock on the host's (`LiveSession.clock`: [tRefS, hostRefMs, driftPpm,
   * beacons]), empty until its time beacons are answered. */
  clock: number[] = [];
  /** Why the link was lost (while `lost`). */
  lostReason = '';
  /** Times the link came back after being lost. */
  reconnects = 0;
  /** Node ids heard on this link, in order of first sample. */
  readonly nodeIds: number[] = [];
  readonly listeners = new Set<ModuleListener>();
  /** +1 on every open: callbacks of an older open are ignored. */
  generation = 0;

  constructor(
    readonly id: number,
    public source: LinkSource,
  ) {}

  get label(): string {
    return this.byteLink?.label ?? this.source.label;
  }
}

const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));

export class ModuleLinks {
  private readonly links = new Map<number, ModuleLink>();
  private nextLinkId = 1;
  private nextRequestId = 1;
  private readonly framed = new Map<number, { resolve(f: { bytes: Uint8Array; seq: number }): void; reject(e: Error): void }>();

  constructor(
    private readonly worker: LiveWorkerPort,
    private readonly events: LinkEvents,
    private readonly timing: LinkTiming = DEFAULT_TIMING,
  ) {
    worker.onmessage = (e) => this.onWorker(e.data);
  }

  get all(): ModuleLink[] {
    return [...this.links.values()];
  }

  get(id: number): ModuleLink | undefined {
    return this.links.get(id);
  }

  /** Open a new link; resolves once it is open (the handshake goes on), rejects if it cannot be opened. */
  async add(source: LinkSource): Promise<ModuleLink> {
    const link = new ModuleLink(this.nextLinkId++, source);
    this.links.set(link.id, link); // before opening: the first bytes' replies must find it
    try {
      await this.open(link);
    } catch (err) {
      this.links.delete(link.id); // the link never existed
      this.worker.postMessage({ type: 'stop', link: link.id });
      throw err;
    }
    this.events.changed(link);
    void this.handshake(link, link.generation);
    return link;
  }

  /** Close a link for good (the user's choice). */
  async remove(link: ModuleLink): Promise<void> {
    if (link.state === 'closed') return;
    const byteLink = link.byteLink;
    link.state = 'closed';
    link.generation++;
    link.byteLink = undefined;
    if (byteLink) {
      await this.request(link, { kind: 'command', name: 'stop_stream' }, byteLink).catch(() => {});
      await byteLink.close().catch(() => {});
    }
    for (const l of [...link.listeners]) l.closed?.('closed by the user');
    this.worker.postMessage({ type: 'stop', link: link.id });
    this.links.delete(link.id);
    this.events.changed(link);
  }

  async closeAll(): Promise<void> {
    await Promise.all(this.all.map((l) => this.remove(l)));
  }

  /** A serial port is back (Chrome's `connect` event): reopen the lost link that used it. */
  async portReturned(port: SerialPort): Promise<ModuleLink | undefined> {
    const link = this.all.find((l) => l.source.port === port && l.state === 'lost');
    if (link) await this.reopen(link);
    return link;
  }

  /** The link that reads this port, if any. */
  linkOfPort(port: SerialPort): ModuleLink | undefined {
    return this.all.find((l) => l.source.port === port);
  }

  /** Frame a request in the worker and write it; resolves with its sequence number. */
  async request(link: ModuleLink, request: ModuleRequest, byteLink = link.byteLink): Promise<number> {
    if (!byteLink) throw new Error(`${link.label} is not connected`);
    const id = this.nextRequestId++;
    const frame = await new Promise<{ bytes: Uint8Array; seq: number }>((resolve, reject) => {
      this.framed.set(id, { resolve, reject });
      this.worker.postMessage({ type: 'command', link: link.id, id, request });
    });
    await byteLink.write(frame.bytes);
    return frame.seq;
  }

  /** A handle on one module of a link (calibration wizard); lasts as long as the link's current open. */
  channel(link: ModuleLink, nodeId: number): ModuleChannel | undefined {
    const byteLink = link.byteLink;
    const info = link.info;
    if (!byteLink || !info || link.state !== 'streaming') return undefined;
    return {
      label: byteLink.label,
      nodeId,
      info,
      send: (request) =>
        link.byteLink === byteLink ? this.request(link, request, byteLink) : Promise.reject(new Error('the module is no longer connected')),
      subscribe: (listener) => {
        link.listeners.add(listener);
        return () => link.listeners.delete(listener);
      },
    };
  }

  private async open(link: ModuleLink): Promise<void> {
    const generation = ++link.generation;
    // A fresh session: after a gap the module may have rebooted, and frames cut by the gap must not join.
    this.worker.postMessage({ type: 'start', link: link.id, filter: '' });
    const byteLink = await link.source.open((bytes) => {
      if (link.generation === generation) this.onBytes(link, bytes);
    });
    if (link.generation !== generation) {
      await byteLink.close(); // closed by the user while opening
      return;
    }
    link.byteLink = byteLink;
    link.info = undefined;
    link.state = 'connecting';
    byteLink.closed.then((reason) => this.onClosed(link, generation, reason));
  }

  /** Ask for DEVICE_INFO until it answers (a module may still be booting), then start streaming. */
  private async handshake(link: ModuleLink, generation: number): Promise<void> {
    const current = () => link.generation === generation && link.state === 'connecting';
    for (let i = 0; i < this.timing.handshakeTries && current() && !link.info; i++) {
      try {
        await link.byteLink!.write(new Uint8Array([0])); // resynchronise the module's decoder
        await this.request(link, { kind: 'command', name: 'get_info' });
      } catch {
        return; // the link ended while writing: onClosed handles it
      }
      await sleep(this.timing.handshakeIntervalMs);
    }
    if (!current()) return;
    if (!link.info) {
      link.state = 'silent';
      this.events.changed(link);
      return;
    }
    try {
      await this.request(link, { kind: 'command', name: 'cal_get' }); // samples are raw counts: the calibration in force converts them
      await this.request(link, { kind: 'command', name: 'start_stream' });
    } catch {
      return;
    }
    if (link.generation !== generation) return;
    link.state = 'streaming';
    this.events.changed(link);
    void this.sendBeacons(link, generation);
  }

  /** A time beacon a second while the link streams, to modules that know them (protocol revision
   * 1): the live clock and the module's SD log get the pairs (docs/protocol.md, "Time sync"). */
  private async sendBeacons(link: ModuleLink, generation: number): Promise<void> {
    if (Number(link.info?.protocol_revision ?? 0) < 1) return;
    while (link.generation === generation && link.state === 'streaming') {
      try {
        await this.request(link, { kind: 'time_beacon' });
      } catch {
        return; // the link ended: a new open starts again
      }
      await sleep(this.timing.beaconIntervalMs);
    }
  }

  private onClosed(link: ModuleLink, generation: number, reason: string): void {
    if (link.generation !== generation || link.state === 'closed') return;
    link.byteLink = undefined;
    link.state = 'lost';
    link.lostReason = reason;
    for (const l of [...link.listeners]) l.closed?.(reason);
    this.events.changed(link);
    if (link.source.retry) void this.retry(link);
  }

  private async retry(link: ModuleLink): Promise<void> {
    for (let attempt = 1; link.state === 'lost'; attempt++) {
      await sleep(this.timing.retryDelayMs(attempt));
      if (link.state !== 'lost') return;
      if (await this.reopen(link)) return;
    }
  }

  /** Reopen a lost link; false when it cannot be opened (yet). */
  private async reopen(link: ModuleLink): Promise<boolean> {
    try {
      await this.open(link);
    } catch {
      return false;
    }
    if (link.state === 'closed') return true;
    link.reconnects++;
    this.events.changed(link);
    void this.handshake(link, link.generation);
    return true;
  }

  private onBytes(link: ModuleLink, bytes: Uint8Array): void {
    this.events.bytes?.(link, bytes);
    const copy = bytes.slice().buffer;
    this.worker.postMessage({ type: 'bytes', link: link.id, bytes: copy, receivedMs: performance.now() }, [copy]);
  }

  private onWorker(msg: LiveReply): void {
    if (msg.type === 'frame' || (msg.type === 'error' && msg.id !== undefined)) {
      const pending = this.framed.get(msg.id!);
      this.framed.delete(msg.id!);
      if (msg.type === 'frame') pending?.resolve(msg);
      else pending?.reject(new Error(msg.message));
      return;
    }
    const link = this.links.get(msg.link);
    if (!link || link.state === 'closed') return;
    if (msg.type === 'messages') {
      let changed = msg.messagesDropped !== link.messagesDropped;
      link.messagesDropped = msg.messagesDropped;
      for (const m of msg.messages) {
        for (const l of link.listeners) l.message?.(m);
        if (m.type === 'device_info') {
          link.info = m;
          changed = true;
        } else if (m.type === 'status') {
          link.status = m;
          changed = true;
        }
      }
      this.events.messages?.(link, msg.messages);
      if (changed) this.events.changed(link);
    } else if (msg.type === 'samples') {
      link.linkErrors = msg.linkErrors;
      link.calibrated = msg.calibrated;
      link.clock = msg.clock;
      for (let off = 0; off < msg.rows.length; off += msg.rowLength) {
        const node = msg.rows[off];
        if (!link.nodeIds.includes(node)) link.nodeIds.push(node);
      }
      this.events.rows(link, msg.rows, msg.rowLength, msg.receivedMs, msg.postedUnixMs - performance.timeOrigin);
      for (const l of link.listeners) l.rows?.(msg.rows, msg.rowLength);
    } else {
      link.lostReason = msg.message;
      this.events.messages?.(link, [{ type: 'error', message: msg.message }]);
    }
  }
}
