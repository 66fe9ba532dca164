import type { ExecFileSyncOptions } from 'node:child_process';

/** One of wasm-fusion's command-line tools (src/bin/NAME.rs); stdout as a string when `encoding` is set. */
export function runTool(name: string, args?: string[], options?: ExecFileSyncOptions): string | Buffer;

/** Build these tools without running them (a test suite's global set-up). */
export function buildTools(names: string[]): void;
