// The wizard's side of the calibration worker: one promise per request.
import type { CalibrationReply, CalibrationRequest } from './calibration-messages';

type Request = CalibrationRequest extends infer R ? (R extends { id: number } ? Omit<R, 'id'> : never) : never;

export class CalibrationClient {
  private worker?: Worker;
  private nextId = 1;
  private readonly pending = new Map<number, { resolve(v: unknown): void; reject(e: Error): void }>();

  /** Run a request in the worker (started on first use: the wizard's WASM loads only then). */
  call<T>(request: Request, transfer: Transferable[] = []): Promise<T> {
    const worker = (this.worker ??= this.start());
    const id = this.nextId++;
    return new Promise<T>((resolve, reject) => {
      this.pending.set(id, { resolve: resolve as (v: unknown) => void, reject });
      worker.postMessage({ ...request, id }, transfer);
    });
  }

  private start(): Worker {
    const worker = new Worker(new URL('./calibration-worker.ts', import.meta.url), { type: 'module' });
    worker.onmessage = (e: MessageEvent<CalibrationReply>) => {
      const p = this.pending.get(e.data.id);
      this.pending.delete(e.data.id);
      if (e.data.type === 'result') p?.resolve(e.data.value);
      else p?.reject(new Error(e.data.message));
    };
    worker.onerror = (e) => {
      for (const p of this.pending.values()) p.reject(new Error(`the calibration worker failed: ${e.message}`));
      this.pending.clear();
      this.worker = undefined;
    };
    return worker;
  }
}
