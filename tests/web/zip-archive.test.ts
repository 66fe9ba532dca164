// A zip among the opened files (a Sensor Logger export) is replaced by its files, named after the
// zip and their path in it; folders and macOS' extras are left out; other files pass unchanged; a
// damaged zip is an error naming it. Zips made by fflate's writer and by Python's zipfile (stored
// and deflated entries, a folder inside).
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { zipSync } from 'fflate';
import { describe, expect, it } from 'vitest';
import { expandZips } from '../../web/src/shared/zip-archive';

const VECTORS = join(import.meta.dirname, '../vectors/import');
const gyroscope = readFileSync(join(VECTORS, 'sensor-logger-Gyroscope.csv'));

const text = async (b: Blob) => new TextDecoder().decode(await b.arrayBuffer());

describe('expandZips', () => {
  it('replaces a zip by its files and keeps the others', async () => {
    const zip = zipSync({ 'Gyroscope.csv': gyroscope, 'Metadata.csv': new TextEncoder().encode('version\n1\n') });
    const log = new Blob([new Uint8Array([0, 1, 2])]);
    const out = await expandZips([
      { name: 'walk.zip', file: new Blob([zip]) },
      { name: 'foot.BIN', file: log },
    ]);
    expect(out.map((f) => f.name)).toEqual(['walk.zip/Gyroscope.csv', 'walk.zip/Metadata.csv', 'foot.BIN']);
    expect(await text(out[0].file)).toBe(gyroscope.toString());
    expect(out[2].file).toBe(log);
  });

  it("reads Python's zipfile (deflated, a folder, macOS extras left out)", async () => {
    const script = `
import io, sys, zipfile
b = io.BytesIO()
with zipfile.ZipFile(b, "w", zipfile.ZIP_DEFLATED) as z:
    z.writestr("2024-05-01_10-00-00/", "")
    z.writestr("2024-05-01_10-00-00/Gyroscope.csv", open(sys.argv[1]).read())
    z.writestr("__MACOSX/2024-05-01_10-00-00/._Gyroscope.csv", "x")
    z.writestr("2024-05-01_10-00-00/.DS_Store", "x")
sys.stdout.buffer.write(b.getvalue())`;
    const zip = execFileSync('python3', ['-c', script, join(VECTORS, 'sensor-logger-Gyroscope.csv')]);
    const out = await expandZips([{ name: 'export.zip', file: new Blob([new Uint8Array(zip)]) }]);
    expect(out.map((f) => f.name)).toEqual(['export.zip/2024-05-01_10-00-00/Gyroscope.csv']);
    expect(await text(out[0].file)).toBe(gyroscope.toString());
  });

  it('names a damaged zip', async () => {
    const zip = zipSync({ 'Gyroscope.csv': gyroscope });
    const cut = zip.slice(0, zip.length - 30); // the central directory's end is gone
    await expect(expandZips([{ name: 'cut.zip', file: new Blob([cut]) }])).rejects.toThrow(/^cut\.zip: not a zip that can be read/);
    const empty = zipSync({});
    await expect(expandZips([{ name: 'empty.zip', file: new Blob([empty]) }])).rejects.toThrow('empty.zip: the zip holds no files');
  });
});
