// A module behind a `ModuleChannel` (web/src/live/module-channel.ts), for the calibration's
// send-and-verify sequence without a link, a worker or a DOM: it answers requests the way the
// firmware does (docs/protocol.md) — CAL_SET with CAL_ACK (putting the block in force), cal_get
// with CALIBRATION, other commands with ACK or NACK — and streams sample rows (LiveRow layout) of
// a module at rest, flagged calibrated once a block is in force.
import { BLOCK_LAYOUT, IDENTITY_BLOCK } from '../../web/src/calibration/device-block';
import { LiveRow } from '../../web/src/live/live-messages';
import type { ModuleChannel, ModuleListener, ModuleRequest } from '../../web/src/live/module-channel';

const ROW_LENGTH = 36;
// Types and opcodes of docs/protocol.md, for the fields that name the request an answer answers.
const COMMAND = 0x10;
const CAL_GET = 0x20;
const CAL_SET = 0x21;
const OPCODES: Record<string, number> = { start_stream: 1, stop_stream: 2, save_calibration: 7, get_info: 9, get_status: 10 };

/** The fields of a version-2 answer to the request framed with `seq`. */
function answering(seq: number, reqType: number, opcode: number): Record<string, number> {
  return { version: 2, req_seq: seq, req_type: reqType, opcode };
}
const STANDARD_GRAVITY_M_S2 = 9.80665;

export interface FakeChannelOptions {
  /** Commands answered by NACK with this reason code. */
  refuse?: Record<string, number>;
  /** Change the block read back (a module that stored something else). */
  readBack?: (coefficients: number[]) => number[];
  /** Stream no samples. */
  silent?: boolean;
  /** Change the flags read back. */
  readBackFlags?: (flags: number) => number;
  /** |a| of the streamed samples once calibrated alternates by ± this, g (a moving module). */
  jitterG?: number;
}

export class FakeChannel implements ModuleChannel {
  readonly label = 'fake module';
  readonly nodeId = 3;
  readonly info = { type: 'device_info', serial: '00C0FFEE', acc_mg_per_lsb: 0.061, gyr_mdps_per_lsb: 8.75 };
  /** The requests received, in order. */
  readonly requests: ModuleRequest[] = [];
  coefficients = [...IDENTITY_BLOCK.coefficients];
  flags = IDENTITY_BLOCK.flags;
  calSeq = 0;
  calibrated = false;
  private crc = 0x1234abcd;
  private seq = 0;
  private batches = 0;
  private readonly listeners = new Set<ModuleListener>();
  private readonly timer: ReturnType<typeof setInterval>;

  constructor(private readonly options: FakeChannelOptions = {}) {
    this.timer = setInterval(() => this.stream(), 10);
  }

  close(): void {
    clearInterval(this.timer);
  }

  subscribe(listener: ModuleListener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  async send(request: ModuleRequest): Promise<number> {
    const seq = this.seq++;
    this.requests.push(request);
    setTimeout(() => this.answer(request, seq), 5);
    return seq;
  }

  private emit(message: Record<string, unknown>): void {
    for (const l of [...this.listeners]) l.message?.(message);
  }

  private answer(request: ModuleRequest, seq: number): void {
    if (request.kind === 'cal_set') {
      this.coefficients = request.coefficients.map(Math.fround);
      this.flags = request.flags;
      this.calSeq = request.calSeq; // kept as sent until a save numbers it (docs/protocol.md)
      this.crc = (this.crc * 31 + request.coefficients.length) >>> 0;
      this.calibrated = true;
      this.emit({ type: 'cal_ack', ...answering(seq, CAL_SET, 0), cal_seq: this.calSeq, crc: this.crc });
      return;
    }
    if (request.kind === 'time_beacon' || request.kind === 'start_log_session') return; // the calibration wizard sends none
    const request_ = answering(seq, request.name === 'cal_get' ? CAL_GET : COMMAND, OPCODES[request.name] ?? 0);
    const refused = this.options.refuse?.[request.name];
    if (refused !== undefined) {
      this.emit({ type: 'nack', ...request_, reason: refused });
      return;
    }
    if (request.name === 'cal_get') {
      const k = this.options.readBack?.(this.coefficients) ?? this.coefficients;
      const flags = this.options.readBackFlags?.(this.flags) ?? this.flags;
      const message: Record<string, unknown> = { type: 'calibration', ...request_, cal_seq: this.calSeq, flags, crc: this.crc };
      for (const [at, length, field] of Object.values(BLOCK_LAYOUT)) message[field] = k.slice(at, at + length);
      this.emit(message);
      return;
    }
    this.emit({ type: 'ack', ...request_ });
  }

  /** A batch of rows: this module at rest (z up) and a module of another node. */
  private stream(): void {
    if (this.options.silent) return;
    const rows = new Float32Array(2 * ROW_LENGTH);
    const jitter = (this.batches++ % 2 ? 1 : -1) * (this.options.jitterG ?? 0);
    const g = (this.calibrated ? 1 + jitter : 1.02) * STANDARD_GRAVITY_M_S2;
    for (const [r, node] of [
      [0, this.nodeId],
      [1, this.nodeId + 1],
    ]) {
      const o = r * ROW_LENGTH;
      rows[o + LiveRow.node] = node;
      rows[o + LiveRow.acc + 2] = node === this.nodeId ? g : 2 * g; // the other node must not count
      rows[o + LiveRow.rawAcc + 2] = 16_393; // z up, in counts of ±2 g
      rows[o + LiveRow.sampleFlags] = this.calibrated ? 1 : 0;
    }
    for (const l of [...this.listeners]) l.rows?.(rows, ROW_LENGTH);
  }
}
