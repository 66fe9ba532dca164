// Messages between the UI thread and the live worker. The worker holds one decoding and fusion
// session per link (`link`: the UI's id of the link), so modules on separate ports are decoded
// independently: each port has its own frame boundaries, DEVICE_INFO and calibration.

/** A request to a module: a command without arguments by name ("get_info", "start_stream",
 * "save_calibration", "cal_get", …), or new calibration coefficients (CAL_SET; the 33 values of a format-1 block or the 42 of a format-2 one, in
 * the wire order of docs/protocol.md). */
export type ModuleRequest =
  | { kind: 'command'; name: string }
  | { kind: 'cal_set'; calSeq: number; flags: number; coefficients: number[] }
  /** A time beacon carrying the host's clock now (Unix µs), framed when the worker gets it. */
  | { kind: 'time_beacon' }
  /** Start an SD-card log whose LOG_START carries `sessionId` (u32; *Record on modules*). */
  | { kind: 'start_log_session'; sessionId: number };

/** Messages other than samples the worker passes on per link and second, after a first burst of
 * MESSAGE_BURST; the rest are dropped and counted (`messagesDropped`): each is handled on the UI
 * thread, and a broken or hostile device must not flood it. The firmware sends a few a second per
 * module (STATUS once a second, the answers to the app's requests). */
export const MESSAGES_PER_S = 100;
export const MESSAGE_BURST = 200;

export type LiveRequest =
  /** A new (or reopened) link: forget what the link's session knew; fuse with `filter` ("" = default). */
  | { type: 'start'; link: number; filter: string }
  /** Bytes read from the link, in any chunks; `receivedMs` is when they reached the page
   * (performance.now() of the UI thread), echoed back with their samples to measure latency. */
  | { type: 'bytes'; link: number; bytes: ArrayBuffer; receivedMs: number }
  /** Frame a request for the link. */
  | { type: 'command'; link: number; id: number; request: ModuleRequest }
  /** The link is gone for good: free its session. */
  | { type: 'stop'; link: number };

export type LiveReply =
  /** Sample rows (layout: LiveSession.rowLength, see `LiveRow`), in arrival order. */
  | {
      type: 'samples';
      link: number;
      rows: Float32Array;
      rowLength: number;
      linkErrors: number;
      calibrated: boolean;
      receivedMs: number;
      /** When the worker posted these rows, Unix ms (performance.timeOrigin + now() in the
       * worker: its now() counts from another origin than the page's). */
      postedUnixMs: number;
      /** The module's clock fitted to its time beacons (`LiveSession.clock`): [tRefS, hostRefMs,
       * driftPpm, beacons], or empty before the first TIME_SYNC. */
      clock: number[];
    }
  /** Decoded messages other than samples (fields as in docs/protocol.md, `type` lower case);
   * `messagesDropped`: how many this link's session dropped so far, for coming faster than
   * MESSAGES_PER_S. */
  | { type: 'messages'; link: number; messages: Record<string, unknown>[]; messagesDropped: number }
  /** The frame of a `command` request, to write to the link; `seq` is its sequence number,
   * which every answer of the device carries as `req_seq`. */
  | { type: 'frame'; link: number; id: number; bytes: Uint8Array; seq: number }
  /** A request failed (`id` set for a `command`: its frame will not come). */
  | { type: 'error'; link: number; id?: number; message: string };

/** Offsets in a sample row. */
export const LiveRow = {
  node: 0,
  tS: 1,
  acc: 2,
  gyr: 5,
  mag: 8,
  filterQuat: 11,
  onboardQuat: 15,
  filterFlags: 19,
  sampleFlags: 20,
  filterEuler: 21,
  onboardEuler: 24,
  /** The SAMPLE's raw counts: acc x y z, gyr x y z, mag x y z. */
  rawAcc: 27,
  rawGyr: 30,
  rawMag: 33,
} as const;
