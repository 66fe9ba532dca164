// Other tools' files in the Recordings tab, in real Chromium: a CSV of column names no importer
// knows asks for a column mapping (the guess preselected), plays once mapped, and opens without
// asking the next time (remembered per header); a CSV that cannot be mapped says why; an x-IMU3
// GUI export opens as such; the OpenSim export is OpenSense's orientation table; the files of a
// Sensor Logger export (one sensor each) dropped together, or as their zip, open as one module,
// and one of them alone says which files it needs.
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { zipSync } from 'fflate';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { type App, dropFile, dropFiles, openApp } from './harness.mjs';

const VECTORS = join(import.meta.dirname, '../vectors/import');
const vector = (name: string) => new Uint8Array(readFileSync(join(VECTORS, name)));

describe('importers and the column-mapping dialog', () => {
  let app: App;
  beforeAll(async () => {
    app = await openApp();
    await app.page.waitForSelector('body[data-state=playing]', { timeout: 60_000 });
  });
  afterAll(async () => {
    await app?.close();
  });

  const opened = async (name: string) => {
    const { page } = app;
    await page.waitForFunction((n) => document.querySelector('#source-name')?.textContent === n, name, { timeout: 30_000 });
    await page.waitForSelector('body[data-state=playing]', { timeout: 30_000 });
  };

  it('asks which column is what, with the guess preselected, and plays the mapped file', async () => {
    const { page } = app;
    await dropFile(page, 'unknown-columns.csv', vector('unknown-columns.csv'));
    await page.waitForSelector('#column-mapping[open]', { timeout: 30_000 });
    const value = (name: string) => page.$eval(`#column-mapping select[name="${name}"]`, (el) => (el as HTMLSelectElement).value);
    expect(await value('time')).toBe('0');
    expect([await value('acc_x'), await value('acc_y'), await value('acc_z')]).toEqual(['1', '2', '3']);
    expect([await value('gyr_x'), await value('gyr_y'), await value('gyr_z')]).toEqual(['4', '5', '6']);
    expect([await value('time_unit'), await value('acc_unit'), await value('gyr_unit')]).toEqual(['ms', 'g', 'deg/s']);
    expect(await value('mag_x')).toBe('');
    // A column chosen twice is refused in the dialog, with the reason.
    await page.selectOption('#column-mapping select[name="gyr_x"]', '1');
    await page.click('#column-mapping-ok');
    expect(await page.textContent('#column-mapping-problem')).toContain('a column is chosen twice');
    await page.selectOption('#column-mapping select[name="gyr_x"]', '4');
    await page.click('#column-mapping-ok');
    await opened('unknown-columns.csv');
    expect(await page.locator('#column-mapping').count()).toBe(0);
    const summary = await page.textContent('#summary');
    expect(summary).toMatch(/CSV with a column mapping/);
    expect(summary).toMatch(/200 at 100\.0 Hz, 2\.0 s/);
    // 0.5 rad/s about z for 2 s: the fused yaw has turned by about 57°.
    const yawAt = async (t: string) => {
      await page.$eval(
        '[data-role=time]',
        (el, v) => {
          (el as HTMLInputElement).value = v;
          el.dispatchEvent(new Event('input'));
        },
        t,
      );
      await page.waitForTimeout(200);
      return await page.textContent('#readout');
    };
    expect(await yawAt('1.9')).not.toBe(await yawAt('0'));
  });

  it('exports the orientations as an OpenSim table', async () => {
    const { page } = app;
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export-sto')]);
    expect(download.suggestedFilename()).toMatch(/^unknown-columns-.*-orientations\.sto$/);
    const text = readFileSync((await download.path())!, 'utf8');
    const lines = text.split('\n');
    expect(lines.slice(0, 5)).toEqual(['DataRate=100.000000', 'DataType=Quaternion', 'version=3', 'OpenSimVersion=4.1', 'endheader']);
    expect(lines[5]).toBe('time\tunknown_columns_imu');
    expect(lines[6]).toMatch(/^0\.000000\t-?[\d.e-]+,-?[\d.e-]+,-?[\d.e-]+,-?[\d.e-]+$/);
    expect(lines.filter((l) => l).length).toBe(6 + 200);
  });

  it('opens a file with the same header without asking again', async () => {
    const { page } = app;
    await dropFile(page, 'unknown-columns-again.csv', vector('unknown-columns.csv'));
    await opened('unknown-columns-again.csv');
    expect(await page.locator('#column-mapping').count()).toBe(0);
    expect(await page.textContent('#summary')).toMatch(/200 at 100\.0 Hz/);
  });

  it('says why a CSV cannot be mapped, without a dialog', async () => {
    const { page } = app;
    await dropFile(page, 'three.csv', new TextEncoder().encode('a,b,c\n1,2,3\n2,3,4\n'));
    await page.waitForSelector('body[data-state=error]', { timeout: 30_000 });
    expect(await page.textContent('#status')).toMatch(
      /Could not open three\.csv: .*cannot be mapped: the file has 3 numeric columns; a recording needs a time column, three accelerometer and three gyroscope axes/,
    );
    expect(await page.locator('#column-mapping').count()).toBe(0);
  });

  it('opens an x-IMU3 GUI export with the units of its header', async () => {
    const { page } = app;
    await dropFile(page, 'Inertial.csv', vector('x-imu3-inertial.csv'));
    await opened('Inertial.csv');
    expect(await page.textContent('#summary')).toMatch(/x-IMU3 CSV/);
    expect(await page.textContent('#summary')).toMatch(/300 at 49\.5 Hz, 6\.0 s/);
  });

  const sensorLogger = ['TotalAcceleration', 'Gyroscope', 'Magnetometer'].map((s) => ({
    name: `${s}.csv`,
    bytes: vector(`sensor-logger-${s}.csv`),
  }));

  it('opens the files of a Sensor Logger export dropped together as one module', async () => {
    const { page } = app;
    const metadata = new TextEncoder().encode(
      'version,device name,recording epoch time,recording time,recording timezone,platform\n3,Pixel,1700000000000,x,UTC,android\n',
    );
    await dropFiles(page, [...sensorLogger, { name: 'Metadata.csv', bytes: metadata }]);
    await opened('TotalAcceleration.csv + Gyroscope.csv + Magnetometer.csv + Metadata.csv');
    const summary = await page.textContent('#summary');
    expect(summary).toMatch(/Sensor Logger CSV/);
    expect(summary).toMatch(/200 at 100\.0 Hz, 2\.0 s/);
    expect(summary).not.toMatch(/Sensor Logger: /); // one module: not listed by name
  });

  it('says which files a Sensor Logger file alone needs', async () => {
    const { page } = app;
    await dropFile(page, 'Gyroscope.csv', vector('sensor-logger-Gyroscope.csv'));
    await page.waitForSelector('body[data-state=error]', { timeout: 30_000 });
    expect(await page.textContent('#status')).toMatch(
      /Could not open Gyroscope\.csv: .*open TotalAcceleration\.csv of the same export together with this \(and Magnetometer\.csv for the heading\)/,
    );
  });

  it("opens a Sensor Logger export's zip", async () => {
    const { page } = app;
    const zip = zipSync(Object.fromEntries(sensorLogger.map((f) => [f.name, f.bytes])));
    await dropFile(page, 'walk.zip', zip);
    await opened('walk.zip');
    const summary = await page.textContent('#summary');
    expect(summary).toMatch(/Sensor Logger CSV/);
    expect(summary).toMatch(/200 at 100\.0 Hz, 2\.0 s/);
    expect(app.consoleErrors).toEqual([]);
  });
});
