// The Limbs view's side of its worker: one promise per request; the worker (and the limbs WASM
// package) start on first use.
import type { LimbOptions, LimbReply, LimbRequest, LimbResult } from './limb-messages';

export class LimbClient {
  private worker?: Worker;
  private nextId = 1;
  private readonly pending = new Map<number, { resolve(v: LimbResult): void; reject(e: Error): void }>();

  analyse(files: File[], options: LimbOptions): Promise<LimbResult> {
    const worker = (this.worker ??= this.start());
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      worker.postMessage({ id, type: 'analyse', files, options } satisfies LimbRequest);
    });
  }

  private start(): Worker {
    const worker = new Worker(new URL('./limb-worker.ts', import.meta.url), { type: 'module' });
    worker.onmessage = (e: MessageEvent<LimbReply>) => {
      const p = this.pending.get(e.data.id);
      this.pending.delete(e.data.id);
      if (e.data.type === 'result') p?.resolve(e.data.value);
      else p?.reject(new Error(e.data.message));
    };
    worker.onerror = (e) => {
      for (const p of this.pending.values()) p.reject(new Error(`the limbs worker failed: ${e.message}`));
      this.pending.clear();
      this.worker = undefined;
    };
    return worker;
  }
}
