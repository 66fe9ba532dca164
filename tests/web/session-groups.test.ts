// Files dropped together, grouped by the session id of their LOG_START (web/src/shared/
// session-groups.ts) with the real WASM reader: the shared vectors' log file (written by the
// crate's encoder, session 0x5EC00001), a LOG_START of firmware before sessions, the demo (a
// version-1 log), the same log gzipped, a CSV, a file cut inside its LOG_START.
import { readFileSync } from 'node:fs';
import { gzipSync } from 'node:zlib';
import { describe, expect, it } from 'vitest';
import { groupBySession, NO_SESSION, sessionGroupLabel } from '../../web/src/shared/session-groups';
import { sessionIdOf } from '../../web/src/shared/session-id';
import { fusion } from './wasm';

const vector = (name: string) => Buffer.from(JSON.parse(readFileSync(`tests/vectors/protocol/${name}.json`, 'utf8')).hex as string, 'hex');
const blob = (bytes: Uint8Array) => new Blob([Uint8Array.from(bytes)]);

describe('session ids of dropped files', () => {
  it('reads the id of a log, none of logs without one, of CSV or of a damaged head', async () => {
    const log = vector('log_file');
    expect(await sessionIdOf(fusion, blob(log))).toBe(0x5ec00001);
    expect(await sessionIdOf(fusion, blob(gzipSync(log)))).toBe(0x5ec00001);
    expect(await sessionIdOf(fusion, blob(vector('log_start_revision_0')))).toBe(NO_SESSION);
    expect(await sessionIdOf(fusion, blob(readFileSync('web/public/demo/DEMO0001.BIN')))).toBe(NO_SESSION);
    expect(await sessionIdOf(fusion, blob(new TextEncoder().encode('t_s,acc_x,acc_y,acc_z\n0,0,0,9.81\n')))).toBe(NO_SESSION);
    expect(await sessionIdOf(fusion, blob(log.subarray(0, 12)))).toBe(NO_SESSION);
    expect(await sessionIdOf(fusion, blob(new Uint8Array()))).toBe(NO_SESSION);
    expect(await sessionIdOf(fusion, blob(Uint8Array.from([0x1f, 0x8b, 1, 2, 3])))).toBe(NO_SESSION); // not gzip after all
  });

  it('groups one session’s files together, other sessions apart, and the files without an id last', () => {
    const groups = groupBySession([NO_SESSION, 0x5ec00001, 7, NO_SESSION, 0x5ec00001, 0]);
    expect(groups).toEqual([
      { sessionId: 0x5ec00001, files: [1, 4] },
      { sessionId: 7, files: [2] },
      { sessionId: NO_SESSION, files: [0, 3, 5] },
    ]);
    expect(groups.map(sessionGroupLabel)).toEqual(['session 5ec00001', 'session 00000007', 'files without a session id']);
    expect(groupBySession([NO_SESSION, NO_SESSION])).toEqual([{ sessionId: NO_SESSION, files: [0, 1] }]);
    expect(groupBySession([])).toEqual([]);
  });
});
