// The request/answer protocol of the app's request workers (recordings, calibration, limbs): the
// UI thread's `WorkerClient` posts `{ id, type, body }`; the worker's `serveRequests` answers
// `{ id, kind: 'answer', value }` or `{ id, kind: 'error', message }`, and may report
// `{ id, kind: 'progress', stage, fraction }` before. A worker's contract is one interface that
// names each request type with what it takes and what it answers (e.g. `CalibrationProtocol`),
// so both sides are type-checked against it. This file is imported by both sides; it touches no DOM.

/** One request type: what it takes, what it answers. */
export interface RequestSpec {
  request: unknown;
  answer: unknown;
}

/** The shape every worker contract has (an interface of `RequestSpec`s by request type). */
export type Protocol<P> = { [K in keyof P]: RequestSpec };

export type RequestType<P> = keyof P & string;
export type RequestOf<P, K extends keyof P> = P[K] extends RequestSpec ? P[K]['request'] : never;
export type AnswerOf<P, K extends keyof P> = P[K] extends RequestSpec ? P[K]['answer'] : never;

/** UI → worker. */
export type RequestMessage<P> = { [K in RequestType<P>]: { id: number; type: K; body: RequestOf<P, K> } }[RequestType<P>];

/** Worker → UI. */
export type ReplyMessage =
  | { id: number; kind: 'answer'; value: unknown }
  | { id: number; kind: 'progress'; stage: string; fraction: number }
  | { id: number; kind: 'part'; value: unknown }
  | { id: number; kind: 'error'; message: string };

/** What a handler can do besides answering. */
export interface Job {
  /** Report progress of this request (shown while it runs). */
  progress(stage: string, fraction: number): void;
  /** Transfer these buffers with the answer instead of copying them. */
  transfer(...buffers: ArrayBuffer[]): void;
  /** Send part of the answer ahead of it (the first minutes of a recording while the rest is
   * read), its buffers transferred. */
  part(value: unknown, transfer: ArrayBuffer[]): void;
}

export type Handlers<P> = {
  [K in RequestType<P>]: (body: RequestOf<P, K>, job: Job) => AnswerOf<P, K> | Promise<AnswerOf<P, K>>;
};

/** The worker's side: answer every request with its handler, once `ready` (the WASM package's
 * `init()`) has resolved. A handler that throws answers an error with its message. */
export function serveRequests<P extends Protocol<P>>(handlers: Handlers<P>, ready: Promise<unknown> = Promise.resolve()): void {
  const scope = self as unknown as Worker;
  const post = (msg: ReplyMessage, transfer: Transferable[] = []) => scope.postMessage(msg, transfer);
  scope.onmessage = async (event: MessageEvent<RequestMessage<P>>) => {
    const { id, type, body } = event.data;
    const transfer: Transferable[] = [];
    const job: Job = {
      progress: (stage, fraction) => post({ id, kind: 'progress', stage, fraction }),
      transfer: (...buffers) => transfer.push(...buffers),
      part: (value, buffers) => post({ id, kind: 'part', value }, buffers),
    };
    try {
      await ready;
      const handler = handlers[type] as (body: unknown, job: Job) => unknown;
      const value = await handler(body, job);
      post({ id, kind: 'answer', value }, transfer);
    } catch (err) {
      post({ id, kind: 'error', message: err instanceof Error ? err.message : String(err) });
    }
  };
}
