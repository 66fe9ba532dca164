// *Record on modules* (issue #20, docs/protocol.md "Sessions"): one click starts an SD-card log
// on every connected module with one `start_log_session` each and one session id shared by all,
// so that the files of one session are found together when they are dropped on the app; Stop
// sends `stop_log` to every module that logs. Each module's state is listed (logging, or failed
// and why); a module that does not answer is named, and the others keep logging.
import { html, render } from 'lit-html';
import { sessionIdText } from '../shared/session-groups';
import { setHook } from '../shared/test-hooks';
import { ask, type ModuleChannel, ModuleRefused } from './module-channel';
import { sdStateInWords } from './sd-card-state';

/** The module answers at once (the file is opened before the ACK); the link adds its latency
 * (RN-41: up to ≈ 0.1 s, more while the card is slow to open a file). */
export const LOG_ANSWER_TIMEOUT_MS = 3000;
/** How long a refused module is given to answer GET_STATUS (the card's state now, not the
 * once-a-second STATUS's, which may not have come yet). */
const STATUS_ANSWER_TIMEOUT_MS = 1000;

export type ModuleLogState = 'starting' | 'logging' | 'failed' | 'stopping' | 'stopped';

/** One module asked to log. */
export interface LoggingModule {
  /** The name the modules list shows. */
  readonly name: string;
  readonly channel: ModuleChannel;
  /** The module's last STATUS `sd_state` (its name, or its number when it has none), when
   * known: tells why `sd_error` was answered. */
  sdState?(): string | undefined;
}

export interface ModuleLogEntry {
  readonly name: string;
  state: ModuleLogState;
  /** Why it failed (state `failed`). */
  reason: string;
  readonly module: LoggingModule;
}

/** A session id for `start_log_session`: random, never 0 (0 is a plain `start_log`'s file). */
export function newSessionId(random: () => number = () => crypto.getRandomValues(new Uint32Array(1))[0]): number {
  for (;;) {
    const id = random() >>> 0;
    if (id !== 0) return id;
  }
}

/** Why a module did not start (or stop) logging, in the user's words. */
export function logFailure(err: unknown, sdState: string | undefined): string {
  if (err instanceof ModuleRefused) {
    if (err.reason === 'sd_error')
      return `the SD card refused (${sdState !== undefined ? sdStateInWords(sdState) : 'no card, a card error or low supply'})`;
    if (err.reason === 'unknown_command') return 'its firmware has no sessions (protocol revision 1): update it';
    return `the module refused (${err.reason})`;
  }
  return (err as Error).message;
}

/** The logging session on the modules: start on all, stop on all, each module's state. */
export class ModuleLogging {
  /** The id of the session running (or last run); 0 before any. */
  sessionId = 0;
  entries: ModuleLogEntry[] = [];
  /** Called whenever a module's state changes. */
  onChange?: () => void;

  constructor(private readonly timeoutMs = LOG_ANSWER_TIMEOUT_MS) {}

  /** Some module logs (or is being asked to). */
  get running(): boolean {
    return this.entries.some((e) => e.state === 'starting' || e.state === 'logging');
  }

  /** Start a log on every module with one session id (all asked at once: one slow module does
   * not hold up the others' start). Resolves when every module answered or timed out. */
  async start(modules: LoggingModule[], sessionId = newSessionId()): Promise<void> {
    this.sessionId = sessionId;
    this.entries = modules.map((module) => ({ name: module.name, state: 'starting', reason: '', module }));
    this.onChange?.();
    await Promise.all(
      this.entries.map(async (e) => {
        try {
          await ask(e.module.channel, { kind: 'start_log_session', sessionId }, 'ack', this.timeoutMs);
          e.state = 'logging';
        } catch (err) {
          e.state = 'failed';
          e.reason = logFailure(err, await this.sdStateAfter(err, e.module));
        }
        this.onChange?.();
      }),
    );
  }

  /** Why the card refused: after `sd_error` the module is asked for its STATUS (docs/protocol.md:
   * "read STATUS sd_state"), and its last once-a-second STATUS stands in when it does not answer. */
  private async sdStateAfter(err: unknown, module: LoggingModule): Promise<string | undefined> {
    if (err instanceof ModuleRefused && err.reason === 'sd_error') {
      try {
        const status = await ask(
          module.channel,
          { kind: 'command', name: 'get_status' },
          'status',
          Math.min(STATUS_ANSWER_TIMEOUT_MS, this.timeoutMs),
        );
        return String(status.sd_state);
      } catch {
        // No answer: the last STATUS heard, if any.
      }
    }
    return module.sdState?.();
  }

  /** Stop every module that logs (`stop_log`); a module that fails to stop is named. */
  async stop(): Promise<void> {
    const logging = this.entries.filter((e) => e.state === 'logging' || e.state === 'starting');
    for (const e of logging) e.state = 'stopping';
    this.onChange?.();
    await Promise.all(
      logging.map(async (e) => {
        try {
          await ask(e.module.channel, { kind: 'command', name: 'stop_log' }, 'ack', this.timeoutMs);
          e.state = 'stopped';
        } catch (err) {
          e.state = 'failed';
          e.reason = `stopping: ${logFailure(err, await this.sdStateAfter(err, e.module))}`;
        }
        this.onChange?.();
      }),
    );
  }

  /** A module whose link ended while it logged: its card goes on logging by itself, but the app
   * cannot stop it. */
  linkEnded(name: string, reason: string): void {
    for (const e of this.entries) {
      if (e.name === name && (e.state === 'logging' || e.state === 'starting')) {
        e.state = 'failed';
        e.reason = `the link ended (${reason}): the card may go on logging until it is stopped on the module`;
      }
    }
    this.onChange?.();
  }
}

const STATE_TEXT: Record<ModuleLogState, string> = {
  starting: 'starting…',
  logging: 'logging',
  failed: 'failed',
  stopping: 'stopping…',
  stopped: 'stopped',
};

/** The *Record on modules* button and the list of modules with their state. */
export class ModuleLoggingView {
  private busy = false;

  constructor(
    private readonly el: HTMLElement,
    private readonly logging: ModuleLogging,
    /** The modules connected and streaming now. */
    private readonly modules: () => LoggingModule[],
  ) {
    logging.onChange = () => this.render();
    this.render();
  }

  /** Redraw (modules came or went). */
  refresh(): void {
    this.render();
  }

  private async toggle(): Promise<void> {
    this.busy = true;
    this.render();
    try {
      if (this.logging.running) await this.logging.stop();
      else await this.logging.start(this.modules());
    } finally {
      this.busy = false;
      this.render();
      const states = this.logging.entries.map((e) => `${e.name}:${e.state}`).join(',');
      setHook('moduleLogging', `${sessionIdText(this.logging.sessionId)} ${states}`);
    }
  }

  private render(): void {
    const running = this.logging.running;
    const n = this.modules().length;
    const entries = this.logging.entries;
    const failed = entries.filter((e) => e.state === 'failed');
    const logging = entries.filter((e) => e.state === 'logging').length;
    render(
      html`<div class="module-logging">
        <button type="button" data-action="record-on-modules" ?disabled=${this.busy || (!running && n === 0)} @click=${() => void this.toggle()}
          title="Start an SD-card log on every connected module, one session id for all">${running ? 'Stop logging on modules' : 'Record on modules'}</button>
        ${
          entries.length
            ? html`<p role="status" data-module-logging-summary>Session ${sessionIdText(this.logging.sessionId)}: ${logging} of ${entries.length} module${entries.length > 1 ? 's' : ''} logging${
                failed.length ? html`; ${failed.map((e) => e.name).join(', ')} failed` : ''
              }.</p>
              <ul class="checklist">
                ${entries.map(
                  (e) =>
                    html`<li data-module-log=${e.name} data-state=${e.state}><span class="label">${e.name}</span> <span>${STATE_TEXT[e.state]}${e.reason ? `: ${e.reason}` : ''}</span></li>`,
                )}
              </ul>`
            : html``
        }
      </div>`,
      this.el,
    );
  }
}
