// What other views (the live limb) read from the live view: the modules streaming now, and every
// sample row as it is decoded. Rows are in the LiveRow layout (live-messages.ts); a
// listener gets a view into a shared buffer and copies what it keeps.

export interface LiveModuleInfo {
  /** Stable while the module streams: its link and node id. */
  key: string;
  /** The module's name (as edited in the modules list) and its link. */
  name: string;
  linkLabel: string;
  colour: string;
}

/** `receivedMs`: when the row's bytes reached the page (performance.now()); `clock`: the
 * module's clock fitted to its time beacons ([tRefS, hostRefMs, driftPpm, beacons],
 * `LiveSession.clock`), empty when it has none; `postedMs`: when the live worker posted the row
 * back (performance.now() of the page). */
export type LiveRowListener = (
  moduleKey: string,
  row: Float32Array,
  receivedMs: number,
  clock: readonly number[],
  postedMs: number,
) => void;

export interface LiveFeed {
  liveModules(): LiveModuleInfo[];
  /** Returns the function that ends the subscription. */
  subscribe(listener: LiveRowListener): () => void;
}
