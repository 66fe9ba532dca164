// The live view: connect to modules (Web Serial, or the virtual module of `npm run device`),
// see each one's orientation in 3D, its readouts and plots, its status; a module that goes away
// gets a banner and is reconnected when it comes back.
import { BoardView } from '../views/board-view';
import { OrientationReadout } from '../views/orientation-readout';
import { LivePlots, SampleWindow } from '../views/live-plots';
import { LiveRow, type LiveReply, type ModuleRequest } from '../worker/live-messages';
import type { ModuleChannel, ModuleListener } from './module-channel';
import { openSerialLink, openWebSocketLink, requestSerialLink, webSerialAvailable, type ByteLink } from './transport';
import { LiveRecorder } from './live-recorder';

const NODE_COLOURS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b'];
const WINDOW_S = 10;
const RAD_TO_DEG = 180 / Math.PI;

interface NodeState {
  nodeId: number;
  colour: string;
  latest: Float32Array;
  window: SampleWindow;
  /** Arrival times (ms) of recent samples, for the measured rate. */
  arrivals: number[];
  /** Heading taken as zero (tare), degrees. */
  tareYawDeg: number;
}

export interface LiveViewElements {
  connectSerial: HTMLButtonElement;
  connectVirtual: HTMLButtonElement;
  disconnect: HTMLButtonElement;
  baud: HTMLSelectElement;
  virtualUrl: HTMLInputElement;
  source: HTMLSelectElement;
  board: HTMLElement;
  readout: HTMLElement;
  device: HTMLElement;
  status: HTMLElement;
  nodes: HTMLElement;
  banner: HTMLElement;
  plots: HTMLElement;
  record: HTMLButtonElement;
  recordings: HTMLElement;
  tare: HTMLButtonElement;
}

export class LiveView {
  private readonly worker = new Worker(new URL('../worker/live-worker.ts', import.meta.url), { type: 'module' });
  private board?: BoardView;
  private readout: OrientationReadout;
  private plots?: LivePlots;
  private link?: ByteLink;
  private reconnect?: () => Promise<ByteLink>;
  private nodes = new Map<number, NodeState>();
  private selected = -1;
  private nextCommandId = 1;
  private readonly framed = new Map<number, (frame: { bytes: Uint8Array; seq: number }) => void>();
  private readonly listeners = new Set<ModuleListener>();
  private info?: Record<string, unknown>;
  private status?: Record<string, unknown>;
  private linkErrors = 0;
  private calibrated = false;
  private userClosed = false;
  private frameRequested = false;
  private lastPlotMs = 0;
  private readonly recorder = new LiveRecorder();
  private oldestUnrendered = Infinity;
  /** Bytes-to-frame latencies of recent frames, ms (read by `npm run bench:live`). */
  readonly latenciesMs: number[] = [];

  constructor(private readonly el: LiveViewElements) {
    this.readout = new OrientationReadout(el.readout);
    this.worker.onmessage = (e: MessageEvent<LiveReply>) => this.onWorker(e.data);
    el.connectSerial.disabled = !webSerialAvailable();
    if (!webSerialAvailable()) {
      el.status.textContent = 'This browser has no Web Serial (use Chrome or Edge on a desktop to connect modules). Recorded files and the virtual module still work.';
    }
    el.connectSerial.onclick = () => this.connect(() => requestSerialLink(Number(el.baud.value), (b) => this.onBytes(b)), true);
    el.connectVirtual.onclick = () => this.connect(() => openWebSocketLink(el.virtualUrl.value, (b) => this.onBytes(b)), false);
    el.disconnect.onclick = () => this.disconnect();
    el.record.onclick = () => this.toggleRecording();
    el.tare.onclick = () => this.tare();
    el.recordings.onclick = (e) => {
      const id = (e.target as HTMLElement).closest<HTMLElement>('[data-recording]')?.dataset.recording;
      if (id !== undefined) this.downloadRecording(Number(id), (e.target as HTMLElement).dataset.action === 'open');
    };
    this.renderRecordings();
    el.nodes.onclick = (e) => {
      const id = (e.target as HTMLElement).closest<HTMLElement>('[data-node]')?.dataset.node;
      if (id !== undefined) this.selected = Number(id);
    };
    // A granted port that comes back (Chrome fires `connect` for USB and RFCOMM ports).
    if (webSerialAvailable()) {
      navigator.serial.addEventListener('connect', (e) => {
        if (this.link || this.userClosed) return;
        const port = e.target as SerialPort;
        this.connect(() => openSerialLink(port, Number(el.baud.value), (b) => this.onBytes(b)), true);
      });
    }
  }

  /** Called when the view becomes visible (three.js needs a sized container). */
  activate(): void {
    this.board ??= new BoardView(this.el.board);
    this.plots ??= new LivePlots(this.el.plots, WINDOW_S);
  }

  private async connect(open: () => Promise<ByteLink>, serial: boolean): Promise<void> {
    await this.disconnect();
    this.userClosed = false;
    this.setBanner('');
    this.el.status.textContent = 'Connecting…';
    try {
      this.worker.postMessage({ type: 'start', filter: '' });
      this.link = await open();
      this.reconnect = serial ? undefined : open;
    } catch (err) {
      this.el.status.textContent = `Could not connect: ${(err as Error).message}`;
      return;
    }
    document.body.dataset.live = 'connected';
    this.el.status.textContent = `Connected to ${this.link.label}. Asking the module who it is…`;
    this.link.closed.then((reason) => this.onClosed(reason));
    await this.handshake();
  }

  /** Ask for device info until it answers (a module may still be booting), then start streaming. */
  private async handshake(): Promise<void> {
    const link = this.link!;
    for (let i = 0; i < 20 && !this.info && this.link === link; i++) {
      await link.write(new Uint8Array([0])); // resynchronise the module's decoder
      await this.send(link, 'get_info');
      await new Promise((r) => setTimeout(r, 500));
    }
    if (this.link !== link) return;
    if (!this.info) {
      this.el.status.textContent = 'No answer from the module: is it one of ours, and is the baud rate right (115200 for the RN-41)?';
      return;
    }
    await this.send(link, 'cal_get'); // samples are raw counts: the calibration in force converts them
    await this.send(link, 'start_stream');
  }

  /** Frame a command in the worker (the protocol lives in wasm-fusion) and write it. */
  private send(link: ByteLink, name: string): Promise<number> {
    return this.request(link, { kind: 'command', name });
  }

  /** Frame a request in the worker and write it; resolves with its sequence number. */
  private async request(link: ByteLink, request: ModuleRequest): Promise<number> {
    const id = this.nextCommandId++;
    const frame = await new Promise<{ bytes: Uint8Array; seq: number }>((resolve) => {
      this.framed.set(id, resolve);
      this.worker.postMessage({ type: 'command', id, request });
    });
    await link.write(frame.bytes);
    return frame.seq;
  }

  /** The selected module, for the calibration wizard; undefined when none is streaming. */
  channel(): ModuleChannel | undefined {
    const link = this.link;
    const info = this.info;
    if (!link || !info || !this.nodes.has(this.selected)) return undefined;
    return {
      label: link.label,
      nodeId: this.selected,
      info,
      send: (request) => (this.link === link ? this.request(link, request) : Promise.reject(new Error('the module is no longer connected'))),
      subscribe: (listener) => {
        this.listeners.add(listener);
        return () => this.listeners.delete(listener);
      },
    };
  }

  private async disconnect(): Promise<void> {
    this.userClosed = true;
    const link = this.link;
    this.link = undefined;
    this.info = undefined;
    this.nodes.clear();
    this.el.nodes.innerHTML = '';
    if (link) {
      await this.send(link, 'stop_stream').catch(() => {});
      await link.close();
    }
    this.worker.postMessage({ type: 'stop' });
    document.body.dataset.live = 'disconnected';
  }

  private onClosed(reason: string): void {
    for (const l of [...this.listeners]) l.closed?.(reason);
    if (this.userClosed || !this.link) return;
    this.link = undefined;
    this.info = undefined;
    document.body.dataset.live = 'lost';
    this.setBanner(`Module disconnected: ${reason}. The last values stay on screen; reconnecting when it is back…`);
    if (this.reconnect) this.retry(this.reconnect);
  }

  private async retry(open: () => Promise<ByteLink>): Promise<void> {
    for (let attempt = 1; !this.userClosed && !this.link; attempt++) {
      await new Promise((r) => setTimeout(r, Math.min(5000, 500 * attempt)));
      if (this.userClosed || this.link) return;
      try {
        this.link = await open();
      } catch {
        continue;
      }
      this.setBanner('');
      document.body.dataset.live = 'connected';
      this.el.status.textContent = `Reconnected to ${this.link.label}.`;
      this.link.closed.then((reason) => this.onClosed(reason));
      await this.handshake();
    }
  }

  /** Heading reset: the selected module's current heading becomes yaw 0 in the views. */
  private tare(): void {
    const node = this.nodes.get(this.selected);
    if (!node) return;
    const e = this.el.source.value === 'on-board' ? LiveRow.onboardEuler : LiveRow.filterEuler;
    node.tareYawDeg = node.latest[e];
    document.body.dataset.liveTareDeg = node.tareYawDeg.toFixed(1);
  }

  /** Start or stop recording the link (all modules) into IndexedDB. */
  private async toggleRecording(): Promise<void> {
    if (this.recorder.recording) {
      const done = await this.recorder.stop();
      this.el.record.textContent = 'Record';
      document.body.dataset.liveRecording = 'stopped';
      this.el.status.textContent = done ? `Recorded ${done.name}: ${(done.bytes / 1e6).toFixed(2)} MB.` : '';
      await this.renderRecordings();
      return;
    }
    const stamp = new Date().toISOString().replace(/[-:]/g, '').replace('T', '-').slice(0, 15);
    await this.recorder.start(`LIVE-${stamp}.BIN`);
    this.el.record.textContent = 'Stop recording';
    document.body.dataset.liveRecording = 'recording';
    // The recording must hold the module's scale factors and calibration: ask for them again.
    if (this.link) {
      await this.send(this.link, 'get_info');
      await this.send(this.link, 'cal_get');
    }
  }

  private async renderRecordings(): Promise<void> {
    try {
      const list = await this.recorder.list();
      this.el.recordings.innerHTML = list.length
        ? `<h2>Recordings in this browser</h2>${list
            .reverse()
            .map((r) => `<div class="readout-row" data-recording="${r.id}"><span>${r.name} (${(r.bytes / 1e6).toFixed(2)} MB)</span>
              <span><button type="button" data-action="open">Open</button> <button type="button" data-action="download">Download</button></span></div>`)
            .join('')}`
        : '';
    } catch (err) {
      this.el.recordings.textContent = `Recordings are not available in this browser: ${(err as Error).message}`;
    }
  }

  /** Download a recording, or open it in the Recordings tab. */
  private async downloadRecording(id: number, open: boolean): Promise<void> {
    const file = await this.recorder.file(id);
    if (open) {
      this.onOpenRecording?.(file);
      return;
    }
    const a = document.createElement('a');
    a.href = URL.createObjectURL(file);
    a.download = file.name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
  }

  /** Set by the app: opens a recorded file in the Recordings view. */
  onOpenRecording?: (file: File) => void;

  private onBytes(bytes: Uint8Array): void {
    this.recorder.append(bytes);
    const copy = bytes.slice().buffer;
    this.worker.postMessage({ type: 'bytes', bytes: copy, receivedMs: performance.now() }, [copy]);
  }

  private onWorker(msg: LiveReply): void {
    if (msg.type === 'messages') {
      for (const m of msg.messages) {
        for (const l of this.listeners) l.message?.(m);
        if (m.type === 'device_info') {
          this.info = m;
          this.renderDevice();
        } else if (m.type === 'status') {
          this.status = m;
          this.renderDevice();
        } else if (m.type === 'nack') {
          this.el.status.textContent = `The module refused a request: ${String(m.reason)}`;
        }
      }
    } else if (msg.type === 'samples') {
      this.linkErrors = msg.linkErrors;
      this.calibrated = msg.calibrated;
      const now = performance.now();
      for (let off = 0; off < msg.rows.length; off += msg.rowLength) this.onRow(msg.rows.subarray(off, off + msg.rowLength), now);
      for (const l of this.listeners) l.rows?.(msg.rows, msg.rowLength);
      this.oldestUnrendered = Math.min(this.oldestUnrendered, msg.receivedMs);
      if (!this.frameRequested) {
        this.frameRequested = true;
        requestAnimationFrame(() => this.render());
      }
    } else if (msg.type === 'frame') {
      this.framed.get(msg.id)?.(msg);
      this.framed.delete(msg.id);
    } else {
      this.el.status.textContent = `Live decoding failed: ${msg.message}`;
    }
  }

  private onRow(row: Float32Array, nowMs: number): void {
    const id = row[LiveRow.node];
    let node = this.nodes.get(id);
    if (!node) {
      node = { nodeId: id, colour: NODE_COLOURS[this.nodes.size % NODE_COLOURS.length], latest: new Float32Array(row.length), window: new SampleWindow(WINDOW_S * 200), arrivals: [], tareYawDeg: 0 };
      this.nodes.set(id, node);
      if (this.selected < 0) this.selected = id;
    }
    node.latest.set(row);
    node.arrivals.push(nowMs);
    const e = this.el.source.value === 'on-board' ? LiveRow.onboardEuler : LiveRow.filterEuler;
    const euler = row.subarray(e, e + 3);
    const g = (k: number) => row[LiveRow.gyr + k] * RAD_TO_DEG;
    const m = (k: number) => row[LiveRow.mag + k];
    node.window.push(row[LiveRow.tS], [row[LiveRow.acc], row[LiveRow.acc + 1], row[LiveRow.acc + 2], g(0), g(1), g(2), m(0), m(1), m(2), euler[0], euler[1], euler[2]]);
  }

  private render(): void {
    this.frameRequested = false;
    const oldestBytesMs = this.oldestUnrendered;
    this.oldestUnrendered = Infinity;
    const node = this.nodes.get(this.selected);
    if (!node) return;
    const onboard = this.el.source.value === 'on-board';
    const at = onboard ? LiveRow.onboardQuat : LiveRow.filterQuat;
    const e = onboard ? LiveRow.onboardEuler : LiveRow.filterEuler;
    const q = headingReset(node.latest.subarray(at, at + 4), node.tareYawDeg);
    this.board?.setOrientation(q[0], q[1], q[2], q[3]);
    const euler = node.latest.slice(e, e + 3);
    euler[0] = wrapDeg(euler[0] - node.tareYawDeg);
    this.readout.show(q, euler);
    const now = performance.now();
    if (now - this.lastPlotMs > 100) {
      this.lastPlotMs = now;
      this.plots?.show(node.window);
      this.renderNodes(now);
    }
    document.body.dataset.liveSamples = String(node.window.length);
    // Latency from the bytes reaching the page to the drawn pose, for the oldest bytes this frame shows.
    if (Number.isFinite(oldestBytesMs)) {
      this.latenciesMs.push(performance.now() - oldestBytesMs);
      if (this.latenciesMs.length > 2000) this.latenciesMs.splice(0, 1000);
    }
  }

  private renderNodes(nowMs: number): void {
    this.el.nodes.innerHTML = [...this.nodes.values()]
      .map((n) => {
        n.arrivals = n.arrivals.filter((t) => t > nowMs - 2000);
        const rate = n.arrivals.length / 2;
        return `<button type="button" data-node="${n.nodeId}" class="node${n.nodeId === this.selected ? ' selected' : ''}" style="border-color:${n.colour}">
          <span style="color:${n.colour}">■</span> node ${n.nodeId} <span class="muted" data-role="rate">${rate.toFixed(0)} Hz</span></button>`;
      })
      .join('');
    const sel = this.nodes.get(this.selected);
    if (sel) document.body.dataset.liveRateHz = (sel.arrivals.length / 2).toFixed(0);
  }

  private renderDevice(): void {
    const i = this.info;
    const s = this.status;
    const rows: [string, string][] = [];
    if (i) {
      rows.push(['firmware', `${(i.fw_version as number[]).join('.')}${Number(i.hw_flags) & 1 ? ' (simulated sensor)' : ''}`], ['serial', String(i.serial)]);
      rows.push(['ranges', `±${i.acc_range_g} g, ±${i.gyr_range_dps} °/s, ±${i.mag_range_gauss} gauss`]);
      rows.push(['calibration', this.calibrated ? 'the module’s stored calibration' : 'none stored (nominal scale factors)']);
    }
    if (s) {
      rows.push(['battery', `${(Number(s.battery_mv) / 1000).toFixed(2)} V${s.charging ? ', charging' : ''}${s.power_good ? ', external power' : ''}`]);
      rows.push(['SD card', String(s.sd_state)], ['rate', `${s.rate_hz} Hz`], ['dropped', `${s.samples_dropped} samples on the module`]);
    }
    rows.push(['link errors', `${this.linkErrors} frames`]);
    this.el.device.innerHTML = `<h2>Module</h2>${rows.map(([k, v]) => `<div class="readout-row"><span class="label">${k}</span><span>${v}</span></div>`).join('')}`;
    this.el.status.textContent = this.link ? `Streaming from ${this.link.label}.` : this.el.status.textContent;
  }

  private setBanner(text: string): void {
    this.el.banner.textContent = text;
    this.el.banner.hidden = !text;
  }
}

/** The orientation turned about the earth's vertical by −`yawDeg` (heading reset). */
function headingReset(q: ArrayLike<number>, yawDeg: number): [number, number, number, number] {
  const h = (-yawDeg * Math.PI) / 360;
  const [c, s] = [Math.cos(h), Math.sin(h)];
  // [c, 0, 0, s] ⊗ q
  return [c * q[0] - s * q[3], c * q[1] - s * q[2], c * q[2] + s * q[1], c * q[3] + s * q[0]];
}

function wrapDeg(a: number): number {
  return ((((a + 180) % 360) + 360) % 360) - 180;
}
