// A zip among the opened files (Sensor Logger exports its sensors' CSV files as one zip) is
// replaced by the files in it, named `<zip name>/<path in the zip>`, so the reader sees them as
// if they had been opened together. fflate (small, well kept) inflates; the workers call this,
// off the UI thread.
import { unzipSync } from 'fflate';

export interface NamedFile {
  name: string;
  file: Blob;
}

/** A zip's local-file-header signature, "PK\x03\x04" (an empty zip starts with "PK\x05\x06"). */
async function isZip(file: Blob): Promise<boolean> {
  const head = new Uint8Array(await file.slice(0, 4).arrayBuffer());
  return head[0] === 0x50 && head[1] === 0x4b && (head[2] === 3 || head[2] === 5) && head[3] === head[2] + 1;
}

/** Entries that are not a recording's files: folders, macOS resource forks, Finder's index. */
function skipped(path: string): boolean {
  return path.endsWith('/') || path.startsWith('__MACOSX/') || /(^|\/)\.DS_Store$/.test(path);
}

/** The files, each zip replaced by its entries (in the zip's order). A damaged zip is an error
 * naming it. */
export async function expandZips(files: NamedFile[]): Promise<NamedFile[]> {
  const out: NamedFile[] = [];
  for (const f of files) {
    if (!(await isZip(f.file))) {
      out.push(f);
      continue;
    }
    let entries: Record<string, Uint8Array>;
    try {
      entries = unzipSync(new Uint8Array(await f.file.arrayBuffer()), { filter: (e) => !skipped(e.name) });
    } catch (err) {
      throw new Error(`${f.name}: not a zip that can be read (${(err as Error).message})`);
    }
    const names = Object.keys(entries);
    if (!names.length) throw new Error(`${f.name}: the zip holds no files`);
    for (const path of names) out.push({ name: `${f.name}/${path}`, file: new Blob([entries[path] as BlobPart]) });
  }
  return out;
}
