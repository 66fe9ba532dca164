// `npm run bench:heldout [-- --filter ONLINE[:k=v;…] --filter OFFLINE[:k=v;…]]`: the robust filters against VQF on
// the BROAD trials that are NOT in ../shared/broad (the data no setting was chosen on), grouped by kind of motion.
//
// Data: BROAD (D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD—A Benchmark for Robust Inertial Orientation
// Estimation", Data 6(7):72, 2021; CC BY 4.0), the dataset's own repository https://github.com/dlaidig/broad.
// Nothing of it is committed: a clone is made once into node_modules/.cache/broad/repo (or BROAD_REPO names an
// existing clone, bare or not), scripts/broad_trials.py converts each trial to the CSV layout of
// ../shared/broad/README.md in node_modules/.cache/broad and measures VQF and offline VQF on it with the `vqf`
// package (PyPI, installed with numpy and scipy into a virtual environment in that cache). Then
// `bench_accuracy --compare` (scripts/run-tool.sh) prints the table. A second run reuses the cache and takes seconds.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { runTool } from './run-tool.mjs';

const repo = resolve(new URL('..', import.meta.url).pathname);
const cache = join(repo, 'node_modules/.cache/broad');
const venv = join(cache, 'venv');
const python = join(venv, 'bin/python');
/** The Python packages the conversion and the reference need, pinned (VQF 2.1.2 made the README's figures). */
const PACKAGES = ['vqf==2.1.2', 'numpy==2.4.6', 'scipy==1.17.1'];
const shared = resolve(repo, '../shared/broad');

function run(cmd, args, opts = {}) {
  execFileSync(cmd, args, { stdio: ['ignore', 'inherit', 'inherit'], ...opts });
}

function pythonPackages() {
  if (existsSync(join(venv, '.packages-ok'))) return;
  mkdirSync(cache, { recursive: true });
  run('python3', ['-m', 'venv', venv]);
  run(python, ['-m', 'pip', 'install', '--quiet', ...PACKAGES]);
  run('touch', [join(venv, '.packages-ok')]);
}

function broadClone() {
  if (process.env.BROAD_REPO) return process.env.BROAD_REPO;
  const dir = join(cache, 'repo');
  if (!existsSync(join(dir, '.git')) && !existsSync(join(dir, 'HEAD'))) {
    try {
      run('git', ['clone', '--quiet', '--depth', '1', 'https://github.com/dlaidig/broad', dir]);
    } catch (e) {
      throw new Error(`could not clone BROAD (set BROAD_REPO to an existing clone): ${e.message}`);
    }
  }
  return dir;
}

pythonPackages();
run(python, [join(repo, 'scripts/broad_trials.py'), broadClone(), cache]);
const sharedNames = new Set(readdirSync(shared).filter((f) => f.endsWith('.csv.gz')));
const heldOut = readdirSync(cache)
  .filter((f) => f.endsWith('.csv.gz') && !sharedNames.has(f))
  .sort()
  .map((f) => join(cache, f));
if (heldOut.length === 0) throw new Error(`no held-out trials in ${cache}`);
runTool('bench_accuracy', ['--compare', '--reference', join(cache, 'vqf_reference.json'), ...process.argv.slice(2), ...heldOut], {
  stdio: ['ignore', 'inherit', 'inherit'],
});
