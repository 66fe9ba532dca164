// The Recordings tab: open a file (drop, pick, or the bundled demo) in the recordings worker,
// show its summary, replay the motion in 3D with readouts and plots, switch or compare
// orientation sources, export CSV.

import { html, render } from 'lit-html';
import { BoardView } from '../shared/board-view';
import { byId } from '../shared/dom';
import { download } from '../shared/download';
import { OrientationReadout } from '../shared/orientation-readout';
import type { Tab } from '../shared/tab';
import { setElementHook, setHook } from '../shared/test-hooks';
import type { WorkerClient } from '../shared/worker-client';
import { askColumnMapping, rememberedMappings } from './column-mapping-dialog';
import { LoadingRecording } from './loading-recording';
import { Player } from './player';
import type { LoadedPart, ModuleData, OpenedRecording, OrientationTrack, RecordingsProtocol } from './recording-messages';
import { summaryTemplate } from './recording-summary';
import { SensorPlots } from './sensor-plots';

/** The tab's frame in index.html (#recording-view). */
function frame() {
  return {
    title: byId('source-name'),
    module: byId('module', HTMLSelectElement),
    source: byId('source', HTMLSelectElement),
    compare: byId('compare', HTMLSelectElement),
    exportButton: byId('export', HTMLButtonElement),
    exportSto: byId('export-sto', HTMLButtonElement),
    board: byId('board-view'),
    readout: byId('readout'),
    summary: byId('summary'),
    status: byId('status'),
    progress: byId('progress', HTMLProgressElement),
    cancel: byId('cancel', HTMLButtonElement),
    plots: byId('plots'),
    player: byId('player'),
  };
}

export class RecordingsView implements Tab {
  private readonly el = frame();
  private readonly board: BoardView;
  private readonly readout: OrientationReadout;
  private readonly plots: SensorPlots;
  private player?: Player;
  private recording?: OpenedRecording;
  /** The file being read, its first part shown while the rest loads (module 0 of its log). */
  private loading?: { rec: LoadingRecording; name: string; module: ModuleData; flagNames: string[]; plotsAtMs: number };
  private moduleIndex = 0;
  private track?: OrientationTrack;
  private compareTrack?: OrientationTrack;
  private zoomRequests = 0;
  private visible = true;

  constructor(private readonly worker: WorkerClient<RecordingsProtocol>) {
    const el = this.el;
    this.board = new BoardView(el.board);
    this.readout = new OrientationReadout(el.readout);
    this.plots = new SensorPlots(el.plots, (fromS, toS) => this.zoom(fromS, toS));
    el.module.onchange = () => this.showModule(Number(el.module.value));
    el.source.onchange = () => this.refreshTracks();
    el.compare.onchange = () => this.refreshTracks();
    el.exportButton.onclick = () => this.exportCsv();
    el.exportSto.onclick = () => this.exportSto();
    el.cancel.onclick = () => this.worker.cancel();
  }

  /** The tab is hidden: stop playing (no frames drawn for nobody), also for a file still opening. */
  hide(): void {
    this.visible = false;
    this.player?.pause();
  }

  /** The tab is shown again: go on playing. */
  show(): void {
    this.visible = true;
    this.player?.play();
  }

  /** Tell the user the worker failed (its requests fail too). */
  workerFailed(message: string): void {
    this.setStatus(`The fusion worker failed: ${message}. It is started again for the next request.`, true);
  }

  /** Open files of one session (read by the worker) or a URL. */
  async open(name: string, from: { files: { name: string; file: Blob }[] } | { url: string }): Promise<void> {
    setHook('state', 'loading');
    this.setStatus(`Opening ${name}…`);
    this.el.progress.hidden = this.el.cancel.hidden = false;
    this.loading = undefined;
    const fileName = 'files' in from ? (from.files[0]?.name ?? name) : name;
    try {
      const onProgress = (stage: string, fraction: number) => {
        this.el.progress.value = fraction;
        this.setStatus(`Opening ${name}: ${stage}…`);
      };
      const onPart = (part: unknown) => this.showPart(part as LoadedPart, name, fileName);
      let reply =
        'files' in from
          ? await this.worker.request('open', { name, files: from.files, mappings: rememberedMappings() }, { onProgress, onPart })
          : await this.worker.request('open-url', { name, url: from.url }, { onProgress, onPart });
      while (reply.needsMapping && 'files' in from) {
        // A CSV of columns no importer knows: the user confirms the guess (remembered per header).
        const { fileName, proposal } = reply.needsMapping;
        this.setStatus(`${fileName}: which column is what?`);
        if (!(await askColumnMapping(document.body, fileName, proposal))) {
          this.setStatus(`Not opened: ${fileName} needs a column mapping.`, true);
          setHook('state', 'error');
          return;
        }
        reply = await this.worker.request('open', { name, files: from.files, mappings: rememberedMappings() }, { onProgress });
      }
      if (reply.needsMapping) throw new Error(`${reply.needsMapping.fileName} needs a column mapping`);
      const loaded = this.loading as RecordingsView['loading']; // set by the parts meanwhile
      for (const [k, m] of reply.recording.modules.entries()) {
        if (!m.trackInParts) continue;
        m.track = loaded!.rec.track(k); // sent in parts while the file was read
        if (m.track.flags.length !== m.tS.length) throw new Error(`module ${k}: the parts read do not hold its track`);
      }
      this.loading = undefined;
      this.recording = reply.recording;
      const mb = reply.bytesPerS / 1e6;
      this.setStatus(`Decoded and fused in ${reply.elapsedMs.toFixed(0)} ms (worker, ${mb.toFixed(1)} MB/s).`);
      const modules = reply.recording.modules;
      const several = new Set(modules.map((m) => m.fileName)).size > 1;
      render(
        modules.map(
          (m, i) => html`<option value=${i}>${several ? `${m.fileName} ` : ''}${m.nodeId >= 0 ? `node ${m.nodeId}` : 'module'}</option>`,
        ),
        this.el.module,
      );
      this.el.module.selectedIndex = 0;
      this.el.module.hidden = modules.length < 2;
      this.setLoadingControls(false);
      if (loaded) this.completeLoaded();
      else this.showModule(0);
    } catch (err) {
      if (this.loading) this.player?.pause(); // a part was shown: it stays, the file did not open
      this.loading = undefined;
      this.setLoadingControls(false);
      this.setStatus(`Could not open ${name}: ${(err as Error).message}`, true);
      setHook('state', 'error');
    } finally {
      this.el.progress.hidden = this.el.cancel.hidden = true;
    }
  }

  private get module(): ModuleData {
    return this.loading?.module ?? this.recording!.modules[this.moduleIndex];
  }

  private get flagNames(): string[] {
    return this.loading?.flagNames ?? this.recording!.flagNames;
  }

  /** A part of the file being read: the first plays at once (module 0 of the log, the default
   * source), later ones extend it; the plots follow every second (unless zoomed). */
  private showPart(part: LoadedPart, name: string, fileName: string): void {
    const first = !this.loading;
    if (first) {
      this.loading = { rec: new LoadingRecording(), name, module: undefined!, flagNames: part.flagNames, plotsAtMs: performance.now() };
    }
    const l = this.loading!;
    l.rec.append(part);
    l.module = l.rec.module(0, fileName);
    this.track = l.module.track;
    if (first) {
      this.moduleIndex = 0;
      this.el.title.textContent = name;
      this.el.module.hidden = true;
      render(html`<option value=${l.rec.source}>${l.rec.source}</option>`, this.el.source);
      render(html`<option value="">compare with…</option>`, this.el.compare);
      this.compareTrack = undefined;
      this.setLoadingControls(true);
      this.player?.pause();
      this.player = new Player(this.el.player, l.module.tS, (i) => this.showSample(i));
    }
    this.player!.extend(l.module.tS, false, l.rec.estimatedDurationS(0));
    render(
      html`<h2>Recording</h2><div class="readout-row"><span class="label">file</span><span>${name}</span></div>
        <div class="muted" data-role="loading">Read ${(part.bytesRead / 1e6).toFixed(1)} of ${(part.bytesTotal / 1e6).toFixed(1)} MB:
        ${l.rec.moduleCount} module${l.rec.moduleCount === 1 ? '' : 's'} so far; the first ${l.module.tS[l.module.tS.length - 1].toFixed(0)} s
        play. The summary, the other sources, comparisons and export come when the whole file is read.</div>`,
      this.el.summary,
    );
    if (first) {
      this.drawPlots()
        .then(() => {
          if (!this.loading) return; // the whole file came first
          if (this.visible) this.player!.play();
          setHook('state', 'streaming');
        })
        .catch((err) => this.setStatus(`Could not draw the plots: ${(err as Error).message}`, true));
    } else if (performance.now() - l.plotsAtMs > 1000 && !Number.isFinite(this.plots.visibleRange()[0])) {
      l.plotsAtMs = performance.now();
      void this.worker
        .request('plot', this.plotRequest(-Infinity, Infinity))
        .then((plot) => this.loading && this.plots.update(plot))
        .catch(() => {}); // the file was read meanwhile: its plots come with it
    }
  }

  /** While a file is read only its default source plays: no comparison, no export. */
  private setLoadingControls(loading: boolean): void {
    this.el.compare.disabled = this.el.exportButton.disabled = this.el.exportSto.disabled = loading;
  }

  /** The whole file is read: module 0 goes on playing where it is, its plots updated in place
   * (the summary, the other sources and the modules come now). */
  private completeLoaded(): void {
    const m = this.module;
    this.el.title.textContent = this.recording!.summary.name;
    render(summaryTemplate(this.recording!, 0), this.el.summary);
    const option = (s: string) => html`<option value=${s}>${s}</option>`;
    render(m.sources.map(option), this.el.source);
    render(html`<option value="">compare with…</option>${m.sources.map(option)}`, this.el.compare);
    this.el.source.value = m.track.source;
    this.track = m.track;
    this.player!.extend(m.tS, true);
    this.worker
      .request('plot', this.plotRequest(-Infinity, Infinity))
      .then((plot) => {
        if (plot.mag.length && !this.plots.shows('mag')) this.plots.show(plot, m.magUnit, this.flagNames);
        else this.plots.update(plot);
        if (this.visible) this.player!.play(); // (a small file can be read before its first part played)
        setHook('state', 'playing');
      })
      .catch((err) => this.setStatus(`Could not draw the plots: ${(err as Error).message}`, true));
  }

  private showModule(index: number): void {
    this.moduleIndex = index;
    const m = this.module;
    this.el.title.textContent = this.recording!.summary.name;
    render(summaryTemplate(this.recording!, index), this.el.summary);
    const option = (s: string) => html`<option value=${s}>${s}</option>`;
    render(m.sources.map(option), this.el.source);
    render(html`<option value="">compare with…</option>${m.sources.map(option)}`, this.el.compare);
    this.el.source.value = m.track.source;
    this.el.compare.value = '';
    this.track = m.track;
    this.compareTrack = undefined;
    this.player?.pause();
    this.player = new Player(this.el.player, m.tS, (i) => this.showSample(i));
    setHook('loadedS', 'all');
    this.drawPlots()
      .then(() => {
        if (this.visible) this.player!.play();
        setHook('state', 'playing');
      })
      .catch((err) => this.setStatus(`Could not draw the plots: ${(err as Error).message}`, true));
  }

  /** Fetch the chosen source (and comparison) from the worker, then redraw. */
  private async refreshTracks(): Promise<void> {
    const m = this.moduleIndex;
    const source = this.el.source.value;
    const compare = this.el.compare.value;
    try {
      if (this.track?.source !== source) this.track = await this.worker.request('track', { module: m, source });
      this.compareTrack = compare ? await this.worker.request('track', { module: m, source: compare }) : undefined;
      await this.drawPlots();
      setHook('source', source);
      setHook('compare', compare);
    } catch (err) {
      this.setStatus(`Could not compute ${source}: ${(err as Error).message}`, true);
    }
  }

  private plotRequest(fromS: number, toS: number) {
    return {
      module: this.moduleIndex,
      source: this.track!.source,
      compare: this.compareTrack?.source ?? '',
      fromS,
      toS,
      buckets: this.plots.buckets,
    };
  }

  /** New plots for the whole recording (module, source or comparison changed). */
  private async drawPlots(): Promise<void> {
    const plot = await this.worker.request('plot', this.plotRequest(-Infinity, Infinity));
    this.plots.show(plot, this.module.magUnit, this.flagNames);
    if (plot.difference.length) {
      const n = plot.difference.length / 2;
      setElementHook(this.el.summary, 'meanDifferenceDeg', meanFinite(plot.difference.subarray(n)).toFixed(2));
    }
  }

  /** The user zoomed the plots: fetch envelopes for that range (only the latest request counts). */
  private async zoom(fromS: number, toS: number): Promise<void> {
    const request = ++this.zoomRequests;
    try {
      const plot = await this.worker.request('plot', this.plotRequest(fromS, toS));
      if (request !== this.zoomRequests) return;
      this.plots.update(plot);
      setHook('zoom', `${plot.fromS}:${plot.toS}`);
    } catch (err) {
      this.setStatus(`Could not zoom: ${(err as Error).message}`, true);
    }
  }

  private showSample(i: number): void {
    const q = this.track!.quatWxyz.subarray(4 * i, 4 * i + 4);
    this.board.setOrientation(q[0], q[1], q[2], q[3]);
    const other = this.compareTrack?.quatWxyz.subarray(4 * i, 4 * i + 4);
    this.readout.show(
      q,
      this.track!.eulerDeg.subarray(3 * i, 3 * i + 3),
      other && this.compareTrack ? { label: this.compareTrack.source, deg: angleDeg(q, other) } : undefined,
    );
    this.plots.setCursor(this.module.tS[i]);
    setHook('sample', i);
  }

  private async exportCsv(): Promise<void> {
    const [fromS, toS] = this.plots.visibleRange();
    try {
      const source = this.track!.source;
      const reply = await this.worker.request('export', { module: this.moduleIndex, source, fromS, toS });
      download(reply.csv, `${this.recording!.summary.name.replace(/\.[^.]*$/, '')}-${source}.csv`);
      this.setStatus(`Exported ${reply.rows.toLocaleString('en')} rows (${source}).`);
    } catch (err) {
      this.setStatus(`Export failed: ${(err as Error).message}`, true);
    }
  }

  /** OpenSim's orientation table of every module (the source shown), for OpenSense. */
  private async exportSto(): Promise<void> {
    try {
      const source = this.track!.source;
      const reply = await this.worker.request('export-sto', { source });
      download(reply.sto, `${this.recording!.summary.name.replace(/\.[^.]*$/, '')}-${source}-orientations.sto`);
      this.setStatus(`Exported the orientations of ${reply.columns.join(', ')} (${source}) for OpenSim.`);
    } catch (err) {
      this.setStatus(`Export failed: ${(err as Error).message}`, true);
    }
  }

  private setStatus(text: string, error = false): void {
    this.el.status.textContent = text;
    this.el.status.className = error ? 'error' : '';
  }
}

function angleDeg(a: ArrayLike<number>, b: ArrayLike<number>): number {
  const dot = Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
  return (2 * Math.acos(Math.min(1, dot)) * 180) / Math.PI;
}

function meanFinite(a: Float32Array): number {
  let sum = 0;
  let n = 0;
  for (const v of a) {
    if (!Number.isFinite(v)) continue;
    sum += v;
    n++;
  }
  return n ? sum / n : NaN;
}
