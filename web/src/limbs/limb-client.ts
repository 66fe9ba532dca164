// The Limbs view's side of its worker: one promise per request; the worker (and the limbs WASM
// package) start on first use.
import type { LimbOptions, LimbRequest, LimbResult } from './limb-messages';
import { RequestWorker } from '../worker/request-worker';

export class LimbClient {
  private readonly worker = new RequestWorker(() => new Worker(new URL('./limb-worker.ts', import.meta.url), { type: 'module' }), 'limbs worker');

  analyse(files: File[], options: LimbOptions): Promise<LimbResult> {
    return this.worker.call<LimbResult>({ type: 'analyse', files, options } satisfies Omit<LimbRequest, 'id'>);
  }
}
