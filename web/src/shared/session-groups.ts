// Files dropped (or picked) together, grouped by the session id in their LOG_START (docs/protocol.md,
// "Sessions"; *Record on modules* gives every module of a session one id): the files of one
// session are opened together (and aligned by the log reader), files of other sessions apart.
// Files without an id (a plain `start_log`, older firmware, the app's live recordings, CSV)
// form one group, opened together as before sessions had ids. The id is read in the recordings
// worker (`session-id.ts`); the grouping itself is plain and runs on the UI thread.
/** No session id in the file (`logSessionId`: -1 none, 0 a plain `start_log`). */
export const NO_SESSION = -1;

export interface SessionGroup {
  /** The session id (u32), or NO_SESSION for the files that have none. */
  readonly sessionId: number;
  /** Indices into the files given, in their order. */
  readonly files: number[];
}

/** Group files by their session ids (`ids[i]` of file i): one group per id in the order of its
 * first file, then the files without an id as one group. */
export function groupBySession(ids: number[]): SessionGroup[] {
  const groups = new Map<number, number[]>();
  ids.forEach((id, i) => {
    const key = id > 0 ? id : NO_SESSION;
    const files = groups.get(key) ?? [];
    files.push(i);
    groups.set(key, files);
  });
  const out = [...groups].filter(([id]) => id !== NO_SESSION).map(([sessionId, files]) => ({ sessionId, files }));
  const rest = groups.get(NO_SESSION);
  if (rest) out.push({ sessionId: NO_SESSION, files: rest });
  return out;
}

/** A session id as the app shows it (8 hex digits). */
export const sessionIdText = (id: number) => id.toString(16).padStart(8, '0');

/** How a group is named to the user. */
export function sessionGroupLabel(g: SessionGroup): string {
  return g.sessionId === NO_SESSION ? 'files without a session id' : `session ${sessionIdText(g.sessionId)}`;
}
