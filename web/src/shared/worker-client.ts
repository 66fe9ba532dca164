// The UI thread's side of a request worker (recordings, calibration, limbs; the protocol is
// `worker-protocol.ts`): one promise per request, progress as a callback, cancel (the worker is
// terminated, so a huge file never holds the page, and a new one is started), and a worker that
// crashes fails its pending requests and is started again by the next request. The worker starts
// on the first request, so its WASM package loads only when a tab needs it.
import type { AnswerOf, Protocol, ReplyMessage, RequestMessage, RequestOf, RequestType } from './worker-protocol';

export interface RequestOptions {
  /** Buffers to transfer to the worker instead of copying them. */
  transfer?: Transferable[];
  /** Progress reported by the worker while the request runs. */
  onProgress?: (stage: string, fraction: number) => void;
  /** Parts of the answer the worker sends ahead of it (`Job.part`), in order. */
  onPart?: (value: unknown) => void;
}

interface Pending {
  resolve(value: unknown): void;
  reject(error: Error): void;
  onProgress?: RequestOptions['onProgress'];
  onPart?: RequestOptions['onPart'];
}

export class WorkerClient<P extends Protocol<P>> {
  private worker?: Worker;
  private nextId = 1;
  private readonly pending = new Map<number, Pending>();

  /** `start` makes the worker (`new Worker(new URL(…), { type: 'module' })`, written at the call
   * site so the bundler sees it); `name` is for error messages; `onCrash` is told when the worker
   * failed (its pending requests are rejected as well). */
  constructor(
    private readonly name: string,
    private readonly start: () => Worker,
    private readonly onCrash?: (message: string) => void,
  ) {}

  /** Run a request in the worker; resolves with its answer, rejects with the worker's error. */
  request<K extends RequestType<P>>(type: K, body: RequestOf<P, K>, options: RequestOptions = {}): Promise<AnswerOf<P, K>> {
    this.worker ??= this.open();
    const worker = this.worker;
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, {
        resolve: resolve as (value: unknown) => void,
        reject,
        onProgress: options.onProgress,
        onPart: options.onPart,
      });
      const message = { id, type, body } as RequestMessage<P>;
      worker.postMessage(message, options.transfer ?? []);
    });
  }

  /** Stop whatever the worker is doing: it is terminated and a new one started; pending requests
   * fail with "cancelled". */
  cancel(): void {
    if (!this.worker) return;
    this.worker.terminate();
    this.failPending(new Error('cancelled'));
    this.worker = this.open();
  }

  private failPending(error: Error): void {
    for (const p of this.pending.values()) p.reject(error);
    this.pending.clear();
  }

  private open(): Worker {
    const worker = this.start();
    worker.onmessage = (event: MessageEvent<ReplyMessage>) => {
      const msg = event.data;
      const p = this.pending.get(msg.id);
      if (!p) return;
      if (msg.kind === 'progress') {
        p.onProgress?.(msg.stage, msg.fraction);
        return;
      }
      if (msg.kind === 'part') {
        p.onPart?.(msg.value);
        return;
      }
      this.pending.delete(msg.id);
      if (msg.kind === 'answer') p.resolve(msg.value);
      else p.reject(new Error(msg.message));
    };
    worker.onerror = (event) => {
      event.preventDefault();
      worker.terminate();
      if (this.worker === worker) this.worker = undefined; // the next request starts a new one
      this.failPending(new Error(`the ${this.name} failed: ${event.message}`));
      this.onCrash?.(event.message);
    };
    return worker;
  }
}
