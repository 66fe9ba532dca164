// runTool(name, args, options): one of wasm-fusion's command-line tools from Node (benchmarks and
// tests), through scripts/run-tool.sh so the cargo invocation is written once. Returns what
// execFileSync returns (the tool's stdout when options.encoding is set).
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';

const script = fileURLToPath(new URL('./run-tool.sh', import.meta.url));

export function runTool(name, args = [], options = {}) {
  return execFileSync('bash', [script, name, ...args], { stdio: ['ignore', 'ignore', 'inherit'], ...options });
}

/** Build these tools without running them (a test suite's global set-up: the first build of the
 * crate with the tools' features takes minutes, longer than any one test's hook may). */
export function buildTools(names) {
  execFileSync('bash', [script, '--build', ...names], { stdio: ['ignore', 'inherit', 'inherit'] });
}
