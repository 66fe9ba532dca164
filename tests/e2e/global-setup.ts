// The end-to-end suite's set-up: what the tests run besides the app is built once before any
// test — the command-line tools (the simulator and csv_to_log write the recordings several tests
// play) and the firmware's QEMU image (the live, calibration and sessions tests boot it) — so that
// a first build, minutes on a fresh clone, does not run inside one test or hook and its timeout.
import { execFileSync } from 'node:child_process';
import { buildTools } from '../../scripts/run-tool.mjs';

export default function setup(): void {
  buildTools(['body_accuracy', 'csv_to_log']);
  execFileSync('bash', ['firmware/build.sh'], { stdio: ['ignore', 'ignore', 'inherit'] });
}
