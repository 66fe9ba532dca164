// The live worker's logic, apart from the worker itself so it can be tested in Node on the real
// WASM build: one LiveSession (decoder + per-node fusion, wasm-fusion) per link, keyed by the
// UI's link id. Replies are tagged with the link they belong to. A link's messages other than
// samples reach the UI at a bounded rate (live-messages.ts's MESSAGES_PER_S): each is handled on the UI thread, and
// a broken or hostile device must not be able to flood it.
import type { LiveSession } from '../wasm-pkg/wasm_fusion.js';
import { type LiveReply, type LiveRequest, MESSAGE_BURST, MESSAGES_PER_S } from './live-messages';

export type PostReply = (msg: LiveReply, transfer?: Transferable[]) => void;

/** A token bucket: MESSAGE_BURST tokens, refilled at MESSAGES_PER_S. */
class MessageBudget {
  private tokens = MESSAGE_BURST;
  dropped = 0;

  constructor(private lastMs: number) {}

  /** How many of `n` messages may pass at `nowMs`; the rest count as dropped. */
  admit(n: number, nowMs: number): number {
    this.tokens = Math.min(MESSAGE_BURST, this.tokens + ((nowMs - this.lastMs) / 1000) * MESSAGES_PER_S);
    this.lastMs = nowMs;
    const passed = Math.min(n, Math.floor(this.tokens));
    this.tokens -= passed;
    this.dropped += n - passed;
    return passed;
  }
}

export class LiveSessions {
  private readonly sessions = new Map<number, LiveSession>();
  private readonly budgets = new Map<number, MessageBudget>();

  constructor(
    private readonly newSession: (filter: string) => LiveSession,
    private readonly post: PostReply,
    /** Clock for the message budget, ms. */
    private readonly nowMs: () => number = () => performance.now(),
  ) {}

  /** Links with a session. */
  get links(): number[] {
    return [...this.sessions.keys()];
  }

  handle(req: LiveRequest): void {
    try {
      switch (req.type) {
        case 'start':
          this.sessions.get(req.link)?.free();
          this.sessions.set(req.link, this.newSession(req.filter));
          this.budgets.set(req.link, new MessageBudget(this.nowMs()));
          break;
        case 'bytes': {
          const session = this.sessions.get(req.link);
          if (!session) return; // bytes still in flight after `stop`
          const messages = session.push(new Uint8Array(req.bytes)) as Record<string, unknown>[];
          if (messages.length) {
            let budget = this.budgets.get(req.link);
            if (!budget) {
              budget = new MessageBudget(this.nowMs());
              this.budgets.set(req.link, budget);
            }
            const passed = budget.admit(messages.length, this.nowMs());
            this.post({ type: 'messages', link: req.link, messages: messages.slice(0, passed), messagesDropped: budget.dropped });
          }
          this.flush(req.link, session, req.receivedMs);
          break;
        }
        case 'command': {
          let session = this.sessions.get(req.link);
          if (!session) {
            session = this.newSession('');
            this.sessions.set(req.link, session);
          }
          const r = req.request;
          try {
            const bytes =
              r.kind === 'cal_set'
                ? session.calSet(r.calSeq, r.flags, Float32Array.from(r.coefficients))
                : r.kind === 'time_beacon'
                  ? session.timeBeacon((performance.timeOrigin + performance.now()) * 1000) // Unix µs, as late as possible
                  : r.kind === 'start_log_session'
                    ? session.startLogSession(r.sessionId)
                    : session.command(r.name);
            this.post({ type: 'frame', link: req.link, id: req.id, bytes, seq: session.lastSeq }, [bytes.buffer as ArrayBuffer]);
          } catch (err) {
            this.post({ type: 'error', link: req.link, id: req.id, message: errorText(err) });
          }
          break;
        }
        case 'stop': {
          const session = this.sessions.get(req.link);
          if (session) this.flush(req.link, session, NaN);
          session?.free();
          this.sessions.delete(req.link);
          this.budgets.delete(req.link);
          break;
        }
      }
    } catch (err) {
      this.post({ type: 'error', link: req.link, message: errorText(err) });
    }
  }

  private flush(link: number, session: LiveSession, receivedMs: number): void {
    const rows = session.takeSamples();
    if (rows.length)
      this.post(
        {
          type: 'samples',
          link,
          rows,
          rowLength: session.rowLength,
          linkErrors: session.linkErrors,
          calibrated: session.calibrated,
          receivedMs,
          postedUnixMs: performance.timeOrigin + performance.now(),
          clock: Array.from(session.clock()),
        },
        [rows.buffer as ArrayBuffer],
      );
  }
}

function errorText(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}
