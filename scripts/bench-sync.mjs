// `npm run bench:sync`: the modules' time base benchmarks. Without `--qemu`, the simulated one
// (wasm-fusion/src/bin/clock_sync.rs: three simulated clocks over a jittered link, 30 min); with
// `--qemu`, the same on three QEMU firmware modules (scripts/bench-sync-qemu.mjs). Other arguments
// go to the one chosen.
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { runTool } from './run-tool.mjs';

const args = process.argv.slice(2);
if (args.includes('--qemu')) {
  const repo = new URL('..', import.meta.url).pathname;
  execFileSync('bash', ['scripts/setup.sh', '--test', '--quiet'], { cwd: repo, stdio: 'inherit' }); // QEMU, the ARM toolchain
  execFileSync('bash', ['firmware/build.sh'], { cwd: repo, stdio: ['ignore', 'ignore', 'inherit'] }); // the QEMU image as the sources say
  if (!existsSync(new URL('../web/src/wasm-pkg/wasm_fusion_bg.wasm', import.meta.url))) {
    execFileSync('bash', ['scripts/build-wasm.sh'], { cwd: repo, stdio: 'inherit' });
  }
  await import('./bench-sync-qemu.mjs');
} else {
  runTool('clock_sync', args, { stdio: 'inherit' });
}
