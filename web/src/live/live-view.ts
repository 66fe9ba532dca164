// The Live tab: connect modules (Web Serial ports, granted ports in one click, or the virtual
// module of `npm run device`), any number at once, each link with its own decoding session in
// the live worker (transport.ts → module-links.ts → live-worker.ts). The modules list
// (modules-list.ts) names (editable, remembered per serial number) and colours every module; the
// selected one is shown in the view (module-view.ts: 3D board, readouts, plots, device panel).
// A module that goes away gets a banner naming it while the others keep streaming, and is
// reconnected when it comes back. Record writes every link's bytes to IndexedDB
// (live-recorder.ts), listed with recordings-list.ts.
import { html, render } from 'lit-html';
import { byId } from '../shared/dom';
import type { Tab } from '../shared/tab';
import { setHook } from '../shared/test-hooks';
import { FirmwareUpdateView } from './firmware-update-view';
import type { LiveFeed, LiveModuleInfo, LiveRowListener } from './live-feed';
import { LiveRow } from './live-messages';
import { LiveModule, MODULE_COLOURS, moduleKey } from './live-module';
import { LiveRecorder } from './live-recorder';
import type { ModuleChannel } from './module-channel';
import { type LinkSource, type ModuleLink, ModuleLinks } from './module-links';
import { type LoggingModule, ModuleLogging, ModuleLoggingView } from './module-logging';
import { defaultModuleName, ModuleNames } from './module-names';
import { eulerOffset, ModuleView, type OrientationSource } from './module-view';
import { ModulesList } from './modules-list';
import { RecordingsList } from './recordings-list';
import { SelfTestView } from './self-test-view';
import { openSerialLink, openWebSocketLink, portLabel, SPP_SERVICE_CLASS_ID, webSerialAvailable } from './transport';

const RAD_TO_DEG = 180 / Math.PI;
const LIST_REFRESH_MS = 100;

/** The tab's frame in index.html (#live-view). */
function frame() {
  return {
    connectSerial: byId('connect-serial', HTMLButtonElement),
    connectVirtual: byId('connect-virtual', HTMLButtonElement),
    disconnect: byId('disconnect', HTMLButtonElement),
    baud: byId('baud', HTMLSelectElement),
    virtualUrl: byId('virtual-url', HTMLInputElement),
    source: byId('live-source', HTMLSelectElement),
    board: byId('live-board'),
    readout: byId('live-readout'),
    device: byId('live-device'),
    selfTest: byId('live-self-test'),
    status: byId('live-status'),
    nodes: byId('live-nodes'),
    ports: byId('live-ports'),
    banner: byId('live-banner'),
    plots: byId('live-plots'),
    record: byId('live-record', HTMLButtonElement),
    recordings: byId('live-recordings'),
    moduleLogging: byId('live-module-logging'),
    tare: byId('live-tare', HTMLButtonElement),
    firmware: byId('live-firmware'),
  };
}

export class LiveView implements Tab, LiveFeed {
  private readonly el = frame();
  private readonly worker = new Worker(new URL('./live-worker.ts', import.meta.url), { type: 'module' });
  private readonly links: ModuleLinks;
  private readonly names = new ModuleNames();
  private readonly modules = new Map<string, LiveModule>();
  private readonly list: ModulesList;
  private readonly view: ModuleView;
  private readonly recorder = new LiveRecorder();
  private readonly recordings: RecordingsList;
  private readonly firmware: FirmwareUpdateView;
  private readonly selfTest: SelfTestView;
  /** *Record on modules*: SD-card logs on every module, one session id. */
  private readonly moduleLogging = new ModuleLogging();
  private readonly moduleLoggingView: ModuleLoggingView;
  private selected = '';
  private frameRequested = false;
  private lastListMs = 0;
  private oldestUnrendered = Infinity;
  private grantedPorts: SerialPort[] = [];
  private readonly rowListeners = new Set<LiveRowListener>();
  private shown = false;
  /** Bytes-to-frame latencies of recent frames, ms (read by `npm run bench:live`). */
  readonly latenciesMs: number[] = [];
  /** Set by the app: opens recorded files (one session) in the Recordings tab. */
  onOpenRecording?: (files: File[]) => void;

  constructor() {
    const el = this.el;
    this.view = new ModuleView(el);
    this.list = new ModulesList(el.nodes, () => this.modules.values(), {
      select: (m) => this.select(m),
      close: (link) => void this.links.remove(link).then(() => this.renderPorts()),
      rename: (m, name) => this.rename(m, name),
      name: (m) => this.moduleName(m),
    });
    this.recordings = new RecordingsList(el.recordings, this.recorder, (files) => this.onOpenRecording?.(files));
    this.firmware = new FirmwareUpdateView(el.firmware, () => this.firmwareVersions());
    this.selfTest = new SelfTestView(el.selfTest, () => this.channel());
    this.links = new ModuleLinks(this.worker, {
      changed: (link) => this.onLinkChanged(link),
      rows: (link, rows, rowLength, receivedMs, postedMs) => this.onRows(link, rows, rowLength, receivedMs, postedMs),
      bytes: (link, bytes) => {
        if (this.recorder.append(link.id, bytes)) this.askHeader(link);
      },
      messages: (link, messages) => {
        for (const m of messages) {
          if (m.type === 'nack') this.status(`${this.linkName(link)} refused a request: ${String(m.reason)}`);
          if (m.type === 'error') this.status(`Live decoding failed for ${this.linkName(link)}: ${String(m.message)}`);
        }
      },
    });
    this.moduleLoggingView = new ModuleLoggingView(el.moduleLogging, this.moduleLogging, () => this.loggingModules());
    el.connectSerial.disabled = !webSerialAvailable();
    if (!webSerialAvailable()) {
      this.status(
        'This browser has no Web Serial (use Chrome or Edge on a desktop to connect modules). Recorded files and the virtual module still work.',
      );
    }
    el.connectSerial.onclick = () => this.connectNewSerialPort();
    el.connectVirtual.onclick = () => {
      const url = el.virtualUrl.value;
      this.add({ label: `virtual module (${url})`, retry: true, open: (onBytes) => openWebSocketLink(url, onBytes) });
    };
    el.disconnect.onclick = () => this.disconnectAll();
    el.record.onclick = () => this.toggleRecording();
    el.tare.onclick = () => this.tare();
    void this.recordings.render();
    this.recorder.onError = (err) => {
      this.status(
        `The recording could not be stored (${err.message}): it misses the last second(s). Stop it and free space in the browser.`,
      );
      setHook('liveRecordingError', err.message);
    };
    if (webSerialAvailable()) {
      // A granted port that comes back (Chrome fires `connect` for USB and RFCOMM ports): the
      // link it belonged to is reopened; any other granted port is listed for one click.
      navigator.serial.addEventListener('connect', (e) => {
        void this.links.portReturned(e.target as SerialPort).then(() => this.renderPorts());
      });
      navigator.serial.addEventListener('disconnect', () => void this.renderPorts());
      void this.renderPorts();
    }
  }

  /** The tab is shown (three.js needs a sized container). */
  show(): void {
    this.shown = true;
    this.view.shown();
    this.requestRender();
  }

  /** The tab is hidden: the modules keep streaming (other tabs read them), but the board,
   * readouts and plots are not drawn (a WebGL board drawn for nobody slows the shown tab). */
  hide(): void {
    this.shown = false;
  }

  private get source(): OrientationSource {
    return this.el.source.value === 'on-board' ? 'on-board' : 'filter';
  }

  /** What each connected module runs, for the Update firmware panel. */
  private firmwareVersions(): string[] {
    const out: string[] = [];
    for (const m of this.modules.values()) {
      const v = m.link.info?.fw_version;
      if (Array.isArray(v)) out.push(`${this.moduleName(m)} runs ${v.join('.')}`);
    }
    return out;
  }

  private status(text: string): void {
    this.el.status.textContent = text;
  }

  private async connectNewSerialPort(): Promise<void> {
    let port: SerialPort;
    try {
      port = await navigator.serial.requestPort({ allowedBluetoothServiceClassIds: [SPP_SERVICE_CLASS_ID] });
    } catch (err) {
      this.status(`No port chosen (${(err as Error).message}).`);
      return;
    }
    await this.connectSerialPort(port);
  }

  private async connectSerialPort(port: SerialPort): Promise<void> {
    if (this.links.linkOfPort(port)) {
      this.status(`${portLabel(port)} is already connected.`);
      return;
    }
    const baud = Number(this.el.baud.value);
    await this.add({ label: portLabel(port), retry: false, port, open: (onBytes) => openSerialLink(port, baud, onBytes) });
    await this.renderPorts();
  }

  private async add(source: LinkSource): Promise<void> {
    this.status(`Connecting to ${source.label}…`);
    try {
      await this.links.add(source);
    } catch (err) {
      this.status(`Could not connect to ${source.label}: ${(err as Error).message}`);
    }
  }

  private async disconnectAll(): Promise<void> {
    await this.links.closeAll();
    await this.renderPorts();
  }

  /** The modules streaming now, in the order they appeared (LiveFeed). */
  liveModules(): LiveModuleInfo[] {
    return [...this.modules.values()].map((m) => ({ key: m.key, name: this.moduleName(m), linkLabel: m.link.label, colour: m.colour }));
  }

  /** Every decoded sample row of every module (LiveFeed). */
  subscribe(listener: LiveRowListener): () => void {
    this.rowListeners.add(listener);
    return () => this.rowListeners.delete(listener);
  }

  /** One per streaming link, for *Record on modules* (a link is one module's card, whatever
   * node ids it carries). */
  private loggingModules(): LoggingModule[] {
    const out: LoggingModule[] = [];
    for (const link of this.links.all) {
      const channel = link.state === 'streaming' ? this.links.channel(link, link.nodeIds[0] ?? 0) : undefined;
      if (!channel) continue;
      out.push({ name: this.linkName(link), channel, sdState: () => (link.status ? String(link.status.sd_state) : undefined) });
    }
    return out;
  }

  /** The selected module, for the calibration wizard; undefined when none is streaming. */
  channel(): ModuleChannel | undefined {
    const m = this.modules.get(this.selected);
    return m ? this.links.channel(m.link, m.nodeId) : undefined;
  }

  private onLinkChanged(link: ModuleLink): void {
    if (link.state === 'closed') {
      for (const [key, m] of this.modules) if (m.link === link) this.modules.delete(key);
      if (!this.modules.has(this.selected)) this.selected = this.modules.keys().next().value ?? '';
      this.list.setSelected(this.selected);
    }
    this.list.linkChanged(link); // (after DEVICE_INFO: the names it names the serial for)
    this.firmware.refresh();
    this.selfTest.refresh();
    this.moduleLoggingView.refresh();
    if (link.state === 'lost') {
      this.recorder.linkLost(link.id);
      this.moduleLogging.linkEnded(this.linkName(link), link.lostReason);
    }
    if (link.state === 'connecting' && this.recorder.recording) this.recorder.addLink(link.id, this.linkName(link));
    if (link.state === 'silent') {
      this.status(`No answer from ${link.label}: is it one of ours, and is the baud rate right (115200 for the RN-41)?`);
    } else if (link.state === 'streaming') {
      this.status(`Streaming from ${link.label}.`);
    } else if (link.state === 'connecting') {
      this.status(link.reconnects ? `Reconnected to ${link.label}.` : `Connected to ${link.label}. Asking the module who it is…`);
    }
    this.renderBanners();
    this.renderDevice();
    const states = this.links.all.map((l) => l.state);
    setHook('live', states.length === 0 ? 'disconnected' : states.includes('lost') ? 'lost' : 'connected');
  }

  /** The names of a link's modules (or its label before any sample came). */
  private linkName(link: ModuleLink): string {
    const names = [...this.modules.values()].filter((m) => m.link === link).map((m) => this.moduleName(m));
    return names.length ? names.join(', ') : link.label;
  }

  private moduleName(m: LiveModule): string {
    return (m.serial && this.names.get(m.serial, m.nodeId)) || defaultModuleName(m.serial, m.nodeId);
  }

  // ---- modules list -------------------------------------------------------------------------

  private moduleOf(link: ModuleLink, nodeId: number, rowLength: number): LiveModule {
    const key = moduleKey(link.id, nodeId);
    let m = this.modules.get(key);
    if (m) return m;
    m = new LiveModule(key, link, nodeId, MODULE_COLOURS[this.modules.size % MODULE_COLOURS.length], rowLength);
    this.modules.set(key, m);
    if (!this.selected) this.selected = key;
    this.list.setSelected(this.selected);
    return m;
  }

  private select(m: LiveModule): void {
    if (!this.modules.has(m.key) || m.key === this.selected) return;
    this.selected = m.key;
    this.list.setSelected(m.key);
    this.renderDevice();
    this.selfTest.refresh();
    if (m.window.length) this.view.plot(m);
    this.requestRender();
  }

  /** A name typed in the list: kept by serial number and node id; returns the name to show. */
  private rename(m: LiveModule, name: string): string {
    const serial = m.serial;
    if (!serial) return name; // no DEVICE_INFO yet: nothing to remember the name by
    const kept = this.names.set(serial, m.nodeId, name);
    this.renderBanners();
    return kept || defaultModuleName(serial, m.nodeId);
  }

  // ---- granted ports ------------------------------------------------------------------------

  /** Ports this site was granted before and that are not open: one click connects. */
  private async renderPorts(): Promise<void> {
    if (!webSerialAvailable()) return;
    const granted = await navigator.serial.getPorts().catch(() => [] as SerialPort[]);
    this.grantedPorts = granted.filter((p) => !this.links.linkOfPort(p));
    render(
      this.grantedPorts.length
        ? html`<h2>Granted ports</h2>${this.grantedPorts.map(
            (p, i) =>
              html`<div class="readout-row" data-port=${i}><span>${portLabel(p)}</span><button type="button" data-action="connect" @click=${() => this.connectSerialPort(p)}>Connect</button></div>`,
          )}`
        : html``,
      this.el.ports,
    );
  }

  // ---- samples and rendering ----------------------------------------------------------------

  private onRows(link: ModuleLink, rows: Float32Array, rowLength: number, receivedMs: number, postedMs: number): void {
    const now = performance.now();
    const e = eulerOffset(this.source);
    for (let off = 0; off < rows.length; off += rowLength) {
      const row = rows.subarray(off, off + rowLength);
      const m = this.moduleOf(link, row[LiveRow.node], rowLength);
      const tS = row[LiveRow.tS];
      // A reopened link starts a new session (the module may have rebooted): its time restarts.
      if (m.window.length && tS < m.window.t[m.window.length - 1]) m.window.length = 0;
      m.latest.set(row);
      m.arrivals.push(now);
      for (const listener of this.rowListeners) listener(m.key, row, receivedMs, link.clock, postedMs);
      const g = (k: number) => row[LiveRow.gyr + k] * RAD_TO_DEG;
      const mag = (k: number) => row[LiveRow.mag + k];
      m.window.push(tS, [
        row[LiveRow.acc],
        row[LiveRow.acc + 1],
        row[LiveRow.acc + 2],
        g(0),
        g(1),
        g(2),
        mag(0),
        mag(1),
        mag(2),
        row[e],
        row[e + 1],
        row[e + 2],
      ]);
    }
    this.oldestUnrendered = Math.min(this.oldestUnrendered, receivedMs);
    this.requestRender();
  }

  private requestRender(): void {
    if (this.frameRequested) return;
    this.frameRequested = true;
    requestAnimationFrame(() => this.render());
  }

  private render(): void {
    this.frameRequested = false;
    const oldestBytesMs = this.oldestUnrendered;
    this.oldestUnrendered = Infinity;
    const m = this.modules.get(this.selected);
    if (!m) return;
    setHook('liveSamples', m.window.length);
    if (!this.shown) return;
    this.view.draw(m, this.source);
    const now = performance.now();
    if (now - this.lastListMs > LIST_REFRESH_MS) {
      this.lastListMs = now;
      this.view.plot(m);
      this.list.refresh(now);
      setHook('liveRateHz', m.rateHz.toFixed(0));
    }
    // Latency from the bytes reaching the page to the drawn pose, for the oldest bytes this frame shows.
    if (Number.isFinite(oldestBytesMs)) {
      this.latenciesMs.push(performance.now() - oldestBytesMs);
      if (this.latenciesMs.length > 2000) this.latenciesMs.splice(0, 1000);
    }
  }

  /** Heading reset: the selected module's current heading becomes yaw 0 in the views. */
  private tare(): void {
    const m = this.modules.get(this.selected);
    if (!m) return;
    m.tareYawDeg = m.latest[eulerOffset(this.source)];
    setHook('liveTareDeg', m.tareYawDeg.toFixed(1));
  }

  /** One banner line per link that went away, naming its modules. */
  private renderBanners(): void {
    const lost = this.links.all.filter((l) => l.state === 'lost');
    render(
      lost.map((l) => {
        const back = l.source.retry
          ? 'reconnecting when it is back'
          : 'it is reopened when Chrome sees the port again (or connect it from the granted ports)';
        return html`<div data-link=${l.id}>${this.linkName(l)} (${l.label}) disconnected: ${l.lostReason}. The last values stay on screen; ${back}…</div>`;
      }),
      this.el.banner,
    );
    this.el.banner.hidden = lost.length === 0;
  }

  /** Device info and status of the selected module's link. */
  private renderDevice(): void {
    const m = this.modules.get(this.selected);
    this.view.showDevice(m?.link ?? this.links.all[0], m ? this.moduleName(m) : 'Module');
  }

  // ---- recording ----------------------------------------------------------------------------

  /** What reloading the page now would cut short (the update prompt asks first), or undefined. */
  reloadWouldLose(): string | undefined {
    return this.recorder.recording ? 'a live recording is running' : undefined;
  }

  /** Start or stop recording every link (one log file each) into IndexedDB. */
  private async toggleRecording(): Promise<void> {
    if (this.recorder.recording) {
      const done = await this.recorder.stop();
      this.el.record.textContent = 'Record';
      setHook('liveRecording', 'stopped');
      const mb = done.reduce((n, f) => n + f.bytes, 0) / 1e6;
      this.status(
        done.length ? `Recorded ${done.map((f) => f.name).join(', ')}: ${mb.toFixed(2)} MB.` : 'Nothing was recorded (no module streamed).',
      );
      await this.recordings.render();
      return;
    }
    this.recorder.start(new Date().toISOString().replace(/[-:]/g, '').replace('T', '-').slice(0, 15));
    this.el.record.textContent = 'Stop recording';
    setHook('liveRecording', 'recording');
    // Each file must hold its module's scale factors and calibration: ask for them again (on
    // an idle link their answers also mark where the file starts, and are asked for once more).
    for (const link of this.links.all) {
      if (link.state === 'closed') continue;
      this.recorder.addLink(link.id, this.linkName(link));
      if (link.state === 'streaming') await this.askHeader(link);
    }
  }

  /** Ask a link for what a log file needs before its samples: DEVICE_INFO and CALIBRATION. */
  private async askHeader(link: ModuleLink): Promise<void> {
    if (!link.byteLink) return;
    await this.links.request(link, { kind: 'command', name: 'get_info' }).catch(() => {});
    await this.links.request(link, { kind: 'command', name: 'cal_get' }).catch(() => {});
  }
}
