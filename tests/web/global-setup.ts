// The unit suite's set-up: the command-line tools its tests run (simulated-sessions.ts runs the
// simulator) are built once before any test, so that the first build of the crate with the tools'
// features — minutes on a fresh clone — does not run inside one test's hook and its timeout.
import { buildTools } from '../../scripts/run-tool.mjs';

export default function setup(): void {
  buildTools(['body_accuracy', 'csv_to_log']);
}
