// The shape of web/src, checked: one folder per tab plus shared/, no cycles between folders, a tab
// reaching another only through its contracts, and the two sides of every worker kept apart —
// nothing a worker runs touches the DOM, and nothing the UI thread runs imports worker logic
// (a file that imports a WASM package).
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { dirname, join, relative, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';

const SRC = fileURLToPath(new URL('../../web/src/', import.meta.url));
const FOLDERS = ['recordings', 'live', 'calibration', 'limbs', 'shared'];
/** The one exception to WASM only in workers: the live limb aligns once and turns three
 * orientations into a pose every frame on the page (0.1 ms), without a worker round trip per frame
 * (docs/app.md, the live limb's latency), with limb-jobs.ts's helpers (joint names, module tracks,
 * a new limb session), and the heading from the joints' constraints that goes on from it with
 * each frame's samples (live-constrained-heading.ts). Its still-pose and flexion detectors and its
 * gait analysis stay on the limbs worker. */
const PAGE_WASM = ['limbs/live-limb.ts', 'limbs/live-limb-jobs.ts', 'limbs/live-constrained-heading.ts', 'limbs/limb-jobs.ts'];
/** What a tab may import from another: the Live tab's handles on its modules and its row layout. */
const CONTRACTS = ['live/live-messages.ts', 'live/module-channel.ts', 'live/live-feed.ts'];

function sources(dir: string): string[] {
  return readdirSync(dir).flatMap((name) => {
    const path = join(dir, name);
    if (statSync(path).isDirectory()) return name.startsWith('wasm-pkg') ? [] : sources(path);
    return name.endsWith('.ts') ? [relative(SRC, path)] : [];
  });
}

const files = sources(SRC);
const text = new Map(files.map((f) => [f, readFileSync(join(SRC, f), 'utf8')]));

/** Relative imports of a file (type-only ones too), as paths under web/src; packages by name. */
function imports(file: string): string[] {
  const out: string[] = [];
  for (const m of text.get(file)!.matchAll(/(?:^|\n)\s*(?:import|export)\s[^;]*?from\s+'([^']+)'|(?:^|\n)\s*import\s+'([^']+)'/g)) {
    const spec = m[1] ?? m[2];
    if (!spec.startsWith('.')) {
      out.push(spec);
      continue;
    }
    const path = relative(SRC, resolve(SRC, dirname(file), spec));
    out.push(path.startsWith('wasm-pkg') || path.includes('/wasm-pkg') ? path : path.endsWith('.ts') ? path : `${path}.ts`);
  }
  return out;
}

const folder = (file: string) => (file.includes('/') ? file.split('/')[0] : '');

/** Every file reachable from `from` through imports. */
function closure(from: string[]): Set<string> {
  const seen = new Set<string>();
  const todo = [...from];
  while (todo.length) {
    const f = todo.pop()!;
    if (seen.has(f) || !text.has(f)) continue;
    seen.add(f);
    todo.push(...imports(f));
  }
  return seen;
}

const workers = files.filter((f) => f.endsWith('-worker.ts'));
/** Worker logic: runs in a worker, over a WASM package. */
const usesWasm = (f: string) => imports(f).some((i) => i.includes('wasm-pkg'));
const usesDom = (f: string) =>
  /\bdocument\.|\bwindow\.|\bHTMLElement\b/.test(text.get(f)!) || imports(f).some((i) => /^(lit-html|three|uplot)/.test(i));

describe('web/src layout', () => {
  it('has one folder per tab and one for what they share, and main.ts', () => {
    expect(new Set(files.map(folder))).toEqual(new Set(['', ...FOLDERS]));
    expect(files.filter((f) => !folder(f))).toEqual(['main.ts']);
  });

  it('has no import cycle between folders', () => {
    const edges = new Map(FOLDERS.map((d) => [d, new Set<string>()]));
    for (const f of files)
      for (const i of imports(f))
        if (folder(f) && FOLDERS.includes(folder(i)) && folder(i) !== folder(f)) edges.get(folder(f))!.add(folder(i));
    const reaches = (a: string, b: string, seen = new Set<string>()): boolean =>
      [...edges.get(a)!].some((n) => {
        if (n === b) return true;
        if (seen.has(n)) return false;
        seen.add(n);
        return reaches(n, b, seen);
      });
    expect(FOLDERS.filter((d) => reaches(d, d))).toEqual([]);
  });

  it('shares nothing through shared/ that depends on a tab, and a tab reaches another only through its contracts', () => {
    const crossings = files.flatMap((f) =>
      imports(f)
        .filter((i) => FOLDERS.includes(folder(i)) && folder(f) && folder(i) !== folder(f) && folder(i) !== 'shared')
        .filter((i) => folder(f) === 'shared' || !CONTRACTS.includes(i))
        .map((i) => `${f} → ${i}`),
    );
    expect(crossings).toEqual([]);
  });

  it('keeps the DOM out of the workers', () => {
    // recordings, live, calibration, limbs
    expect(workers.length).toBe(4);
    expect([...closure(workers)].filter(usesDom)).toEqual([]);
  });

  it('keeps worker logic out of the UI thread (it talks to the workers through their message contracts)', () => {
    const ui = closure(['main.ts']);
    expect([...ui].filter((f) => (usesWasm(f) && !PAGE_WASM.includes(f)) || workers.includes(f))).toEqual([]);
  });
});
